//! The files RL trainers load (issue 15): `mmm retarget`/`mmm convert` to the BeyondMimic / mjlab
//! motion `.npz` and the Unitree LAFAN1 CSV, and both back to MMM robot motions; numpy and MuJoCo
//! check the npz (`tools/check_npz.py`, skipped without a Python with numpy and mujoco, a failure
//! under CI).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;
use std::process::Command;

use common::{mmm, s};
use mmm_converters::{npz, unitree_csv};

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn run(args: &[&str], code: i32) {
    let out = mmm(args);
    assert_eq!(out.status.code(), Some(code), "{args:?}: {}", stderr(&out));
}

/// `mmm retarget wave.xml --robot ROBOT -o OUT EXTRA…`, expecting exit `code`.
fn retarget_wave(robot: &str, out: &Path, extra: &[&str], code: i32) {
    let wave = wave();
    let args = ["retarget", &wave, "--robot", robot, "-o", s(out)];
    run(&[&args[..], extra].concat(), code);
}

fn wave() -> String {
    mmm_testdata::fixture("wave.xml").display().to_string()
}

fn read_npz(path: &Path) -> npz::MotionNpz {
    npz::read(std::fs::File::open(path).unwrap()).unwrap()
}

fn kinematic(path: &Path) -> mmm::KinematicSensor {
    let file = mmm::xml::read(path).unwrap();
    file.motions[0]
        .sensors
        .iter()
        .find_map(|s| match s {
            mmm::Sensor::Kinematic(k) => Some(k.clone()),
            _ => None,
        })
        .unwrap()
}

/// The same motion as MMM and as npz: the npz's joints are the MMM file's (float32), its body 0
/// is the base, and the npz read back to MMM gives the joints again.
#[test]
fn a_retargeted_motion_as_npz_holds_the_joints_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let (xml, npz_path, back) = (
        dir.path().join("g1.xml"),
        dir.path().join("g1.npz"),
        dir.path().join("back.xml"),
    );
    retarget_wave("g1", &xml, &[], 0);
    run(&["convert", s(&xml), "-o", s(&npz_path)], 0);
    let arrays = read_npz(&npz_path);
    let k = kinematic(&xml);
    assert_eq!(arrays.joint_names, k.joints);
    assert_eq!(arrays.frames, k.timesteps_s.len());
    let rate = (k.timesteps_s.len() - 1) as f64 / k.timesteps_s.last().unwrap();
    assert!((arrays.fps - rate).abs() < 1e-6, "{} vs {rate}", arrays.fps);
    for (a, b) in arrays.joint_pos.iter().zip(&k.positions) {
        assert!((f64::from(*a) - b).abs() < 1e-6);
    }
    assert_eq!(arrays.body_names[0], "pelvis");
    run(
        &["convert", s(&npz_path), "-o", s(&back), "--robot", "g1"],
        0,
    );
    let again = kinematic(&back);
    assert_eq!(again.joints, k.joints);
    for (a, b) in again.positions.iter().zip(&k.positions) {
        assert!((a - b).abs() < 1e-6);
    }
    // Read back onto another model with the same joints (the G1 with a thigh 5 cm longer), the
    // npz's bodies are not where that model's FK puts them: a `contradicted` warning, exit 3.
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/models/g1/g1_29dof_rev_1_0.urdf");
    let longer = std::fs::read_to_string(urdf).unwrap().replace(
        r#"<origin xyz="-0.078273 0.0021489 -0.17734" rpy="0 0.1749 0"/>"#,
        r#"<origin xyz="-0.078273 0.0021489 -0.22734" rpy="0 0.1749 0"/>"#,
    );
    let other = dir.path().join("g1_longer.urdf");
    std::fs::write(&other, longer).unwrap();
    let out = mmm(&[
        "convert",
        s(&npz_path),
        "-o",
        s(&back),
        "--robot",
        s(&other),
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("warning[contradicted]"),
        "{}",
        stderr(&out)
    );
    // What `mmm retarget -o X.npz` writes is the same file as the conversion's.
    let direct = dir.path().join("direct.npz");
    retarget_wave("g1", &direct, &[], 0);
    assert_eq!(read_npz(&direct), arrays);
}

#[test]
fn the_unitree_csv_is_30_fps_without_header_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, back, npz_path) = (
        dir.path().join("g1.csv"),
        dir.path().join("back.xml"),
        dir.path().join("back.npz"),
    );
    retarget_wave("g1", &csv, &["--csv", "unitree"], 0);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = unitree_csv::parse(&text).unwrap();
    assert_eq!(rows.joints, 29);
    let k = {
        let xml = dir.path().join("g1.xml");
        retarget_wave("g1", &xml, &[], 0);
        kinematic(&xml)
    };
    let duration = k.timesteps_s.last().unwrap();
    assert_eq!(rows.frames(), (duration * 30.0 + 1e-6).floor() as usize + 1);
    for q in &rows.root_quat_xyzw {
        let norm: f64 = q.iter().map(|v| v * v).sum();
        assert!((norm - 1.0).abs() < 1e-9);
    }
    // One hemisphere: the loaders slerp between consecutive rows.
    for pair in rows.root_quat_xyzw.windows(2) {
        let dot: f64 = pair[0].iter().zip(&pair[1]).map(|(a, b)| a * b).sum();
        assert!(dot > 0.0);
    }
    // The file gives no rate: 30 fps is a guess, exit 3, unless --fps says it.
    let args = [
        "convert",
        s(&csv),
        "--csv",
        "unitree",
        "--robot",
        "g1",
        "-o",
    ];
    run(&[&args[..], &[s(&back)]].concat(), 3);
    run(&[&args[..], &[s(&back), "--fps", "30"]].concat(), 0);
    let again = kinematic(&back);
    assert_eq!(again.timesteps_s.len(), rows.frames());
    assert!((again.timesteps_s[1] - 1.0 / 30.0).abs() < 1e-12);
    for (a, b) in again.positions.iter().zip(&rows.joint_pos) {
        assert!((a - b).abs() < 1e-12);
    }
    run(&[&args[..], &[s(&npz_path), "--fps", "30"]].concat(), 0);
    assert_eq!(read_npz(&npz_path).frames, rows.frames());
}

/// Resampled to 50 fps; numpy loads the npz with the layout trainers expect, and MuJoCo's FK of
/// the shipped MJCF G1 at qpos = (body 0's pose, joint_pos) reproduces every body's pose within
/// 1e-5.
#[test]
fn resampled_to_50_fps_numpy_and_mujoco_accept_the_npz() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g1.npz");
    retarget_wave("g1_mjcf", &out, &["--fps", "50"], 0);
    let arrays = read_npz(&out);
    assert_eq!(arrays.fps, 50.0);
    let xml = dir.path().join("g1.xml");
    retarget_wave("g1_mjcf", &xml, &[], 0);
    let duration = kinematic(&xml).timesteps_s.last().copied().unwrap();
    assert_eq!(arrays.frames, (duration * 50.0 + 1e-6).floor() as usize + 1);
    assert_eq!(arrays.bodies, 30, "the MuJoCo G1's bodies");
    check_with_mujoco(&out);
}

#[test]
fn options_that_do_not_apply_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (xml, npz_path) = (dir.path().join("g1.xml"), dir.path().join("g1.npz"));
    retarget_wave("g1", &xml, &["--fps", "50"], 2);
    assert!(!xml.exists(), "refused before any work");
    retarget_wave("g1", &xml, &["--csv", "unitree"], 2);
    retarget_wave("g1", &npz_path, &[], 0);
    // An npz names no robot: --robot is needed, and its rate is its own.
    let back = dir.path().join("back.xml");
    run(&["convert", s(&npz_path), "-o", s(&back)], 2);
    run(
        &[
            "convert",
            s(&npz_path),
            "-o",
            s(&back),
            "--robot",
            "g1",
            "--fps",
            "50",
        ],
        2,
    );
    // A human motion has to be retargeted first; nothing is written.
    run(&["convert", &wave(), "-o", s(&dir.path().join("h.npz"))], 1);
    assert!(!back.exists() && !dir.path().join("h.npz").exists());
    // A broken npz is an error naming the file.
    let broken = dir.path().join("broken.npz");
    std::fs::write(&broken, b"PK\x03\x04 not a zip").unwrap();
    let out = mmm(&["convert", s(&broken), "-o", s(&back), "--robot", "g1"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("broken.npz"), "{}", stderr(&out));
}

/// A KIT walk (MMM) and the CMU walk (BVH, fitted and retargeted in one command) from the corpus
/// to the MuJoCo G1's npz at 50 fps, as trainers get them.
#[test]
fn corpus_walks_become_the_npz_trainers_load() {
    let (Some(kit), Some(cmu)) = (
        mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml"),
        mmm_testdata::corpus("bvh/pybvh__cmu_12_01_walk.bvh"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let human = dir.path().join("cmu_human.xml");
    run(
        &["convert", s(&cmu), "-o", s(&human), "--bvh-unit", "cmu"],
        0,
    );
    for (input, human, extra) in [
        (&kit, &kit, &[][..]),
        (&cmu, &human, &["--bvh-unit", "cmu"][..]),
    ] {
        let out = dir.path().join("walk_g1.npz");
        let args = ["retarget", s(input), "--robot", "g1_mjcf", "-o", s(&out)];
        run(&[&args[..], &["--fps", "50"], extra].concat(), 0);
        assert_walks_like_the_human(&read_npz(&out), human);
        check_with_mujoco(&out);
    }
}

/// The journey checks on an npz: upright in every frame (torso above pelvis above both ankles), a
/// foot on the floor (the lower ankle's median height within 30 mm of its height when the robot
/// stands at its profile's base height), walking the human's way (pelvis heading within 10° of
/// the human root's in the MMM file `human`).
fn assert_walks_like_the_human(a: &npz::MotionNpz, human: &Path) {
    let body = |name: &str| a.body_names.iter().position(|n| n == name).unwrap();
    let z = |f: usize, b: usize| f64::from(a.body_pos_w[(f * a.bodies + b) * 3 + 2]);
    let (pelvis, torso) = (body("pelvis"), body("torso_link"));
    let ankles = [body("left_ankle_roll_link"), body("right_ankle_roll_link")];
    for f in 0..a.frames {
        let high = ankles.iter().map(|&b| z(f, b)).fold(f64::MIN, f64::max);
        assert!(
            z(f, torso) > z(f, pelvis) && z(f, pelvis) > high,
            "{}: frame {f}: not upright",
            human.display()
        );
    }
    let standing_ankle_m = standing_ankle_height_m();
    let mut lower: Vec<f64> = (0..a.frames)
        .map(|f| ankles.iter().map(|&b| z(f, b)).fold(f64::MAX, f64::min))
        .collect();
    lower.sort_by(f64::total_cmp);
    let median = lower[lower.len() / 2];
    assert!(
        (median - standing_ankle_m).abs() <= 0.030,
        "{}: the lower ankle is at {median:.3} m, standing {standing_ankle_m:.3} m",
        human.display()
    );
    let path = |f: usize| {
        let i = (f * a.bodies + pelvis) * 3;
        [a.body_pos_w[i], a.body_pos_w[i + 1]].map(f64::from)
    };
    let (first, last) = (path(0), path(a.frames - 1));
    let robot_heading = (last[1] - first[1]).atan2(last[0] - first[0]);
    let file = mmm::xml::read(human).unwrap();
    let motion = file
        .motions
        .iter()
        .find(|m| m.kind() == mmm::MotionKind::Human)
        .unwrap();
    let root = motion.joint_trajectory().root_position_mm.unwrap();
    let (h0, h1) = (root[0], root[root.len() - 1]);
    let human_heading = (h1[1] - h0[1]).atan2(h1[0] - h0[0]);
    let turn = (robot_heading - human_heading).rem_euclid(std::f64::consts::TAU);
    let turn = turn.min(std::f64::consts::TAU - turn).to_degrees();
    assert!(
        turn <= 10.0,
        "{}: the robot's path turns {turn:.1}° from the human's",
        human.display()
    );
}

/// The G1's ankle roll links above the floor when it stands straight at its profile's base
/// height (m).
fn standing_ankle_height_m() -> f64 {
    let shipped = mmm_robots::models::shipped("g1_mjcf").unwrap();
    let robot = shipped.load(mmm_robots::MimicMode::Enforce).unwrap();
    let base_m = shipped.load_profile().unwrap().base_height_m.unwrap();
    let mut ws = robot.tree().workspace();
    let q = vec![0.0; robot.dof_count()];
    let poses = robot.link_poses(&mmm::ModelPose::IDENTITY, &q, &mut ws);
    let (_, ankle) = poses
        .iter()
        .find(|(n, _)| n == "left_ankle_roll_link")
        .unwrap();
    base_m + ankle.position_m.z
}

/// `tools/check_npz.py` on `npz` with the shipped MuJoCo G1; skipped without the Python.
fn check_with_mujoco(npz: &Path) {
    let Some(python) = mmm_testdata::mujoco_python() else {
        return;
    };
    let root = mmm_testdata::workspace_root();
    let out = Command::new(python)
        .arg(root.join("tools/check_npz.py"))
        .arg(npz)
        .arg(root.join("robots/models/g1_mjcf/g1.xml"))
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{report}{}", stderr(&out));
    let report: serde_json::Value = serde_json::from_str(&report).unwrap();
    assert_eq!(report["ok"], true);
    assert_eq!(report["bodies"], 30);
    assert!(report["max_position_error_m"].as_f64().unwrap() <= 1e-5);
}
