//! A stable-Rust mutation fuzzer over the same target functions as `fuzz/` (libFuzzer needs
//! nightly). Seeds: the crate's own generated fixtures plus, when present, the shared corpus.
//! Ignored by default; run with
//! `MMM_FUZZ_ITERS=200000 cargo test -p mmm-converters --release --test fuzz_smoke -- --ignored --nocapture`.

use mmm_converters::{c3d, fuzz, npz, MarkerMotion, PointKind, Positions};
use mmm_testdata::fuzz::{mutate, run, shared, Rng};

fn fixture_c3d() -> Vec<u8> {
    let n = 4;
    let frames = 6;
    let m = MarkerMotion {
        labels: (0..n).map(|i| format!("S:M{i}")).collect(),
        kinds: vec![PointKind::Marker; n],
        rate_hz: 100.0,
        frames,
        positions: Positions::F32((0..n * frames).map(|i| [i as f32, 1.5, -2.0]).collect()),
        present: (0..n * frames).map(|i| i % 5 != 0).collect(),
        ..MarkerMotion::default()
    };
    let mut out = Vec::new();
    c3d::write(&m, &mut out).expect("fixture");
    out
}

const TRC: &str = "PathFileType\t4\t(X/Y/Z)\tf.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
100\t100\t3\t2\tmm\nFrame#\tTime\tA\t\t\tB\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n1\t0\t1\t2\t3\t4\t5\t6\n\
2\t0.01\t1\t2\t3\t\t\t\n3\t0.02\t1\tNaN\t3\t4\t5\t6\n";
const TSV: &str = "NO_OF_FRAMES\t2\nFREQUENCY\t100\nMARKER_NAMES\tA\tB\nFrame\tTime\tA X\tA Y\tA Z\tB X\tB Y\tB Z\n\
1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t\t\t\n";
const VICON: &str =
    "Trajectories\n100\n,,S:A,,,S:B,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n\
1,0,1,2,3,4,5,6\n2,0,1,2,3,,,\n\nDevices\n1000\n";
const MOTIVE: &str = "Format Version,1.23,Export Frame Rate,120,Length Units,Meters\n\n,Type,Marker,Marker,Marker\n\
,Name,H,H,H\n,ID,1,1,1\n,,Position,Position,Position\nFrame,Time (Seconds),X,Y,Z\n0,0,0.1,0.2,0.3\n1,0.01,,,\n";
const KTH: &str =
    "time,x_taker_RHand,y_taker_RHand,z_taker_RHand,dx_taker_RHand,dy_taker_RHand,dz_taker_RHand\n\
0,0.1,0.2,0.3,1,0,0\n0.0416666666666667,0.2,0.2,0.3,0,0,0\n0.0833333333333333,0.2,0.2,0.3,0,0,0\n";

const BVH: &str = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition \
Zrotation Xrotation Yrotation\n\tJOINT Spine\n\t{\n\t\tOFFSET 0 10 0\n\t\tCHANNELS 3 Zrotation Xrotation \
Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 5 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: .0083333\n\
0 90 0 0 0 0 10 20 30\n1 91 2 -5 3 0 11 21 31\n";

#[test]
#[ignore = "fuzzing smoke run; see the module docs"]
fn c3d_mutations_never_panic() {
    let mut seeds = vec![fixture_c3d()];
    seeds.extend(shared("c3d", &["c3d"], 400_000));
    run("c3d", seeds, fuzz::c3d_target);
}

#[test]
#[ignore = "fuzzing smoke run; see the module docs"]
fn text_mutations_never_panic() {
    let mut seeds: Vec<Vec<u8>> = [TRC, TSV, VICON, MOTIVE, KTH]
        .iter()
        .map(|s| s.as_bytes().to_vec())
        .collect();
    seeds.extend(shared("text", &["trc", "tsv"], 100_000));
    run("text", seeds, fuzz::text_target);
}

#[test]
#[ignore = "fuzzing smoke run; see the module docs"]
fn bvh_mutations_never_panic() {
    let mut seeds = vec![BVH.as_bytes().to_vec()];
    seeds.extend(shared("bvh", &["bvh"], 10_000));
    run("bvh", seeds, fuzz::bvh_target);
}

/// A two-frame motion npz as `mmm retarget -o X.npz` writes it, and a Unitree CSV.
fn fixture_npz() -> Vec<u8> {
    let npz = npz::MotionNpz {
        fps: 30.0,
        joint_names: vec!["knee".into()],
        body_names: vec!["pelvis".into()],
        frames: 2,
        joints: 1,
        bodies: 1,
        joint_pos: vec![0.1, 0.2],
        joint_vel: vec![3.0, 3.0],
        body_pos_w: vec![0.0, 0.0, 0.8, 0.1, 0.0, 0.8],
        body_quat_w: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        body_lin_vel_w: vec![3.0, 0.0, 0.0, 3.0, 0.0, 0.0],
        body_ang_vel_w: vec![0.0; 6],
    };
    let mut out = Vec::new();
    npz::write(&npz, &mut out).expect("fixture");
    out
}

const UNITREE: &str = "0,0,0.79,0,0,0,1,0.1,-0.2\n0.01,0,0.79,0,0,0.01,0.99995,0.1,-0.2\n";

#[test]
#[ignore = "fuzzing smoke run; see the module docs"]
fn npz_mutations_never_panic() {
    run(
        "npz",
        vec![fixture_npz(), UNITREE.as_bytes().to_vec()],
        fuzz::npz_target,
    );
}

/// A few hundred mutations in every normal test run, so a regression shows without `--ignored`.
#[test]
fn quick_mutation_pass() {
    let mut rng = Rng(7);
    let c3d = fixture_c3d();
    let npz = fixture_npz();
    for _ in 0..300 {
        fuzz::c3d_target(&mutate(&mut rng, &c3d));
        let t = [TRC, TSV, VICON, MOTIVE, KTH][rng.below(5)];
        fuzz::text_target(&mutate(&mut rng, t.as_bytes()));
        fuzz::bvh_target(&mutate(&mut rng, BVH.as_bytes()));
        fuzz::npz_target(&mutate(&mut rng, &npz));
        fuzz::npz_target(&mutate(&mut rng, UNITREE.as_bytes()));
    }
}
