//! Export speed on a typical motion: KIT-ML `00001_mmm.xml` (378 frames at 100 Hz, 44 joints,
//! reference model with fingers), and BVH read speed on CMU `12_01` (524 frames, 38 joints).
//! `cargo bench -p mmm-converters --bench exports`. Everything runs from memory (no disk).
//! `npz_write/g1_378`: a trainer's motion npz of the G1's size (378 frames, 29 joints, 30 bodies).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use mmm_converters::bvh::{self, ExportOptions};
use mmm_converters::mcap::{self as mcap_export, Scene};
use mmm_converters::{trc, MarkerMotion};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("exports");
    g.sample_size(20);
    g.warm_up_time(std::time::Duration::from_secs(1));
    g.measurement_time(std::time::Duration::from_secs(3));
    if let Some(path) = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml") {
        let file = mmm::xml::read(&path).expect("KIT-ML motion");
        let motion = &file.motions[0];
        let tree = mmm::scaled_reference_model(motion.height_m().unwrap_or(1.82), 70.0);
        let frames = motion.joint_trajectory().frames() as u64;
        g.throughput(Throughput::Elements(frames));
        g.bench_function("bvh_from_motion_and_write/00001", |b| {
            b.iter(|| {
                let e = bvh::from_motion(motion, &tree, ExportOptions::default());
                let mut out = Vec::with_capacity(1 << 20);
                bvh::write(&e.bvh, &mut out).expect("bvh");
                out
            })
        });
        g.bench_function("mcap_from_motion_and_write/00001", |b| {
            b.iter(|| {
                let (scene, _) = Scene::from_motion(motion, &tree);
                let mut out = Vec::with_capacity(8 << 20);
                mcap_export::write(&scene, &mut out).expect("mcap");
                out
            })
        });
        g.bench_function("trc_virtual_markers/00001", |b| {
            b.iter(|| {
                let sensor = mmm::kinematics::motion::virtual_markers(motion, &tree);
                let m = MarkerMotion::from_marker_sensor(&sensor, None);
                let mut out = Vec::with_capacity(1 << 20);
                trc::write(&m, "00001.trc", Default::default(), &mut out).expect("trc");
                out
            })
        });
    }
    let npz = g1_sized_npz(378);
    g.throughput(Throughput::Elements(npz.frames as u64));
    g.bench_function("npz_write/g1_378", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(1 << 20);
            mmm_converters::npz::write(&npz, &mut out).expect("npz");
            out
        })
    });
    if let Some(path) = mmm_testdata::corpus("bvh/pybvh__cmu_12_01_walk.bvh") {
        let text = std::fs::read_to_string(&path).expect("BVH");
        let parsed = bvh::parse(&text).expect("BVH parses");
        g.throughput(Throughput::Bytes(text.len() as u64));
        g.bench_function("bvh_parse/cmu_12_01", |b| {
            b.iter(|| bvh::parse(&text).expect("BVH parses"))
        });
        g.throughput(Throughput::Elements(parsed.frames as u64));
        g.bench_function("bvh_joint_positions/cmu_12_01", |b| {
            b.iter(|| parsed.to_marker_motion(Default::default()))
        });
    }
    g.finish();
}

/// A motion npz with the G1's 29 joints and 30 bodies, values varying per element.
fn g1_sized_npz(frames: usize) -> mmm_converters::npz::MotionNpz {
    let (joints, bodies) = (29, 30);
    let values = |n: usize| {
        (0..n)
            .map(|i| (i as f32 * 0.001).sin())
            .collect::<Vec<f32>>()
    };
    mmm_converters::npz::MotionNpz {
        fps: 100.0,
        joint_names: (0..joints).map(|j| format!("joint_{j}")).collect(),
        body_names: (0..bodies).map(|b| format!("body_{b}")).collect(),
        frames,
        joints,
        bodies,
        joint_pos: values(frames * joints),
        joint_vel: values(frames * joints),
        body_pos_w: values(frames * bodies * 3),
        body_quat_w: values(frames * bodies * 4),
        body_lin_vel_w: values(frames * bodies * 3),
        body_ang_vel_w: values(frames * bodies * 3),
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
