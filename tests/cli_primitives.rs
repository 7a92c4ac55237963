//! `mmm primitives learn | reproduce | segment` end to end: what learn writes reproduce reads,
//! what reproduce writes `mmm validate` and `mmm info` accept; bad inputs are errors or
//! warnings (exit 1 or 3), never panics, and leave no output.
#![allow(clippy::unwrap_used)]

mod common;

use std::path::{Path, PathBuf};

use common::{mmm, s};

fn wave() -> PathBuf {
    mmm_testdata::fixture("wave.xml")
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn ok(out: &std::process::Output) {
    assert_eq!(out.status.code(), Some(0), "{}", stderr(out));
}

/// Exit 3 with warnings of `kind` (`value_clamped`, …) and no others.
fn warned(out: &std::process::Output, kind: &str) {
    assert_eq!(out.status.code(), Some(3), "{}", stderr(out));
    let text = stderr(out);
    let kinds: Vec<&str> = text
        .lines()
        .filter_map(|l| l.strip_prefix("warning[")?.split(']').next())
        .collect();
    assert!(
        !kinds.is_empty() && kinds.iter().all(|k| *k == kind),
        "{text}"
    );
}

/// `mmm primitives reproduce PRIM -o OUT` with `extra` options.
fn reproduce(prim: &Path, output: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["primitives", "reproduce", s(prim), "-o", s(output)];
    args.extend(extra);
    mmm(&args)
}

fn learn(dir: &Path, inputs: &[&Path], extra: &[&str]) -> (PathBuf, std::process::Output) {
    let prim = dir.join("prim.json");
    let mut args = vec!["primitives", "learn"];
    args.extend(inputs.iter().map(|p| s(p)));
    args.extend(["-o", s(&prim)]);
    args.extend(extra);
    (prim.clone(), mmm(&args))
}

#[test]
fn learned_markers_reproduce_into_a_valid_motion() {
    let dir = tempfile::tempdir().unwrap();
    let (prim, out) = learn(dir.path(), &[&wave()], &["--markers", "LSHO,RSHO"]);
    ok(&out);
    let xml = dir.path().join("out.xml");
    ok(&reproduce(&prim, &xml, &[]));
    ok(&mmm(&["validate", s(&xml)]));
    // A robot is retargeted from joint angles: markers alone are an error, with no output.
    let robot = dir.path().join("robot.xml");
    let out = reproduce(&prim, &robot, &["--robot", "g1"]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(!robot.exists());
    let info = mmm(&["info", s(&xml)]);
    ok(&info);
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        text.contains("MoCapMarker: 201 frames, 2 s, 100 Hz, 2 markers"),
        "{text}"
    );
    // The reproduced shoulder ends where the recorded one does (mm, world frame).
    let recorded = mmm::xml::read(wave()).unwrap();
    let reproduced = mmm::xml::read(&xml).unwrap();
    let (a, b) = (
        recorded.motions[0].markers().unwrap(),
        reproduced.motions[0].markers().unwrap(),
    );
    let la = a.label_index("LSHO").unwrap();
    let end_a = a.position_mm(a.frames() - 1, la).unwrap();
    let end_b = b.position_mm(b.frames() - 1, 0).unwrap();
    for k in 0..3 {
        assert!((end_a[k] - end_b[k]).abs() < 1.0, "{end_a:?} {end_b:?}");
    }
}

#[test]
fn joints_reproduce_to_xml_and_csv_and_onto_a_robot() {
    let dir = tempfile::tempdir().unwrap();
    let (prim, out) = learn(dir.path(), &[&wave()], &[]);
    ok(&out);
    let file = mmm_primitives::dmp::read_primitive(&std::fs::read(&prim).unwrap()).unwrap();
    assert_eq!(file.0.channels.len(), 44 + 6, "44 joints and the root pose");
    // The knees sit on their limit; the reproduction overshoots it by about 1 mrad, clamped.
    let xml = dir.path().join("out.xml");
    warned(&reproduce(&prim, &xml, &[]), "value_clamped");
    ok(&mmm(&["validate", s(&xml)]));
    let motion = &mmm::xml::read(&xml).unwrap().motions[0];
    assert_eq!(motion.kind(), mmm::MotionKind::Human);
    assert!(motion.model_pose().is_some());
    let csv = dir.path().join("out.csv");
    let out = reproduce(&prim, &csv, &["--rate", "25", "--duration", "4"]);
    warned(&out, "value_clamped");
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    assert_eq!(header[1], "BLNx_joint");
    assert_eq!(text.lines().count(), 1 + 101, "4 s at 25 Hz");
    // wave.xml holds BLNx_joint at 0 throughout: a constant joint is a flat primitive.
    assert!(text
        .lines()
        .skip(1)
        .all(|l| l.split(',').nth(1) == Some("0")));
    let robot = dir.path().join("g1.xml");
    let out = reproduce(&prim, &robot, &["--robot", "g1"]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", stderr(&out));
    ok(&mmm(&["validate", s(&robot)]));
    let robot_motion = &mmm::xml::read(&robot).unwrap().motions[0];
    assert_eq!(robot_motion.kind(), mmm::MotionKind::Robot);
}

#[test]
fn a_goal_outside_the_limits_is_clamped_and_reached() {
    let dir = tempfile::tempdir().unwrap();
    let (prim, out) = learn(dir.path(), &[&wave()], &["--joints", "RSx_joint,LSy_joint"]);
    ok(&out);
    let goal = dir.path().join("goal.json");
    std::fs::write(&goal, r#"{"LSy_joint": 9.0, "RSx_joint": -0.5}"#).unwrap();
    let csv = dir.path().join("out.csv");
    let out = reproduce(&prim, &csv, &["--goal", s(&goal), "--settle", "1"]);
    warned(&out, "value_clamped");
    let text = std::fs::read_to_string(&csv).unwrap();
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((last[1] + 0.5).abs() < 1e-3, "RSx ends at {}", last[1]);
    assert!(
        (last[2] - 2.79253).abs() < 1e-3,
        "LSy at its upper limit: {}",
        last[2]
    );
    // A channel the primitive does not have is an error, and nothing is written.
    std::fs::write(&goal, r#"{"NoSuch_joint": 0.1}"#).unwrap();
    let other = dir.path().join("other.csv");
    let out = reproduce(&prim, &other, &["--goal", s(&goal)]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(!other.exists());
}

/// wave.xml with its text changed by `edit`.
fn edited(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, edit(std::fs::read_to_string(wave()).unwrap())).unwrap();
    path
}

/// wave.xml with only its first `frames` frames in every sensor.
fn first_frames(dir: &Path, frames: usize) -> PathBuf {
    let mut file = mmm::xml::read(wave()).unwrap();
    for sensor in &mut file.motions[0].sensors {
        match sensor {
            mmm::Sensor::Kinematic(k) => {
                let n = k.joints.len();
                k.timesteps_s.truncate(frames);
                k.positions.truncate(frames * n);
                k.velocities = None;
                k.accelerations = None;
            }
            mmm::Sensor::ModelPose(p) => {
                p.timesteps_s.truncate(frames);
                p.root_position_mm.truncate(frames);
                p.root_rotation_rpy_rad.truncate(frames);
            }
            mmm::Sensor::MoCapMarker(m) => {
                let n = m.labels.len();
                m.timesteps_s.truncate(frames);
                m.positions_mm.truncate(frames * n);
                m.present.truncate(frames * n);
            }
            mmm::Sensor::Other(_) => {}
        }
    }
    let path = dir.join(format!("first_{frames}.xml"));
    let mut bytes = Vec::new();
    mmm::xml::write(&file, &mut bytes, mmm::Format::V2).unwrap();
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn bad_demonstrations_are_errors_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let one_frame = first_frames(dir.path(), 1);
    let (prim, out) = learn(dir.path(), &[&one_frame], &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("frame"), "{}", stderr(&out));
    assert!(!prim.exists());
    // A NaN joint value (the first JointPosition's first value).
    let nan = edited(dir.path(), "nan.xml", |text| {
        let at = text.find("<JointPosition>").unwrap() + "<JointPosition>".len();
        format!(
            "{}NaN {}",
            &text[..at],
            &text[at..].split_once(' ').unwrap().1
        )
    });
    let (prim, out) = learn(dir.path(), &[&nan], &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(!prim.exists());
    // Demonstrations of different joint sets.
    let (prim, out) = learn(dir.path(), &[&wave()], &["--joints", "RSx_joint"]);
    ok(&out);
    std::fs::remove_file(&prim).unwrap();
    let mut file = mmm::xml::read(wave()).unwrap();
    if let mmm::Sensor::Kinematic(k) = &mut file.motions[0].sensors[1] {
        k.joints[0] = "Renamed_joint".into();
    }
    let renamed = dir.path().join("renamed.xml");
    let mut bytes = Vec::new();
    mmm::xml::write(&file, &mut bytes, mmm::Format::V2).unwrap();
    std::fs::write(&renamed, bytes).unwrap();
    let (prim, out) = learn(dir.path(), &[&wave(), &renamed], &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("channels"), "{}", stderr(&out));
    assert!(!prim.exists());
    // A two-frame motion is enough; a constant joint is a flat primitive.
    let two = first_frames(dir.path(), 2);
    let (_, out) = learn(dir.path(), &[&two], &["--joints", "RSx_joint"]);
    ok(&out);
}

#[test]
fn a_primitive_file_with_a_bad_field_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let (prim, out) = learn(dir.path(), &[&wave()], &["--joints", "RSx_joint"]);
    ok(&out);
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&prim).unwrap()).unwrap();
    json["channels"][0]["unit"] = "deg".into();
    std::fs::write(&prim, serde_json::to_vec(&json).unwrap()).unwrap();
    let csv = dir.path().join("out.csv");
    let out = reproduce(&prim, &csv, &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("$.channels[0].unit"),
        "{}",
        stderr(&out)
    );
    assert!(!csv.exists());
}

#[test]
fn a_motion_is_segmented_into_primitives() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("segments.json");
    let out = mmm(&[
        "primitives",
        "segment",
        s(&wave()),
        "--joints",
        "RSx_joint,RSy_joint,REx_joint",
        "-o",
        s(&out_path),
    ]);
    ok(&out);
    let seg = mmm_primitives::dmp::read_segments(&std::fs::read(&out_path).unwrap()).unwrap();
    assert!(!seg.segments.is_empty());
    // The segments tile the motion: each starts where the one before ends.
    assert_eq!(seg.segments[0].start_frame, 0);
    for pair in seg.segments.windows(2) {
        assert_eq!(pair[0].end_frame, pair[1].start_frame);
    }
    assert_eq!(seg.segments[seg.segments.len() - 1].end_frame, 100);
}

#[test]
fn kit_handover_trials_learn_as_one_cartesian_primitive() {
    let Some(dir) = mmm_testdata::corpus("handover/kth_stl_handovers/learning_data") else {
        return;
    };
    // KTH trials are capture CSVs: converted to MMM first, as a user would.
    let scratch = tempfile::tempdir().unwrap();
    let mut motions = Vec::new();
    for trial in [
        "P1_S1_handover_10.csv",
        "P1_S1_handover_11.csv",
        "P1_S1_handover_12.csv",
    ] {
        let xml = scratch.path().join(trial.replace(".csv", ".xml"));
        let out = mmm(&[
            "convert",
            s(&dir.join(trial)),
            "-o",
            s(&xml),
            "--markers-only",
        ]);
        assert!(matches!(out.status.code(), Some(0 | 3)), "{}", stderr(&out));
        motions.push(xml);
    }
    let inputs: Vec<&Path> = motions.iter().map(PathBuf::as_path).collect();
    let (prim, out) = learn(
        scratch.path(),
        &inputs,
        &["--motion", "taker", "--markers", "RHand"],
    );
    ok(&out);
    let (primitive, _) =
        mmm_primitives::dmp::read_primitive(&std::fs::read(&prim).unwrap()).unwrap();
    assert_eq!(primitive.demonstrations, 3);
    assert!(primitive.channels[0].spread.iter().any(|s| *s > 0.0));
    let xml = scratch.path().join("hand.xml");
    ok(&reproduce(&prim, &xml, &[]));
    ok(&mmm(&["validate", s(&xml)]));
}

#[test]
fn a_reproduced_kit_walk_stays_upright_and_walks_the_same_way() {
    let Some(walk) = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (prim, out) = learn(dir.path(), &[&walk], &[]);
    warned(&out, "data_dropped"); // the walk's first frame jumps
    let xml = dir.path().join("walk.xml");
    let out = reproduce(&prim, &xml, &[]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", stderr(&out));
    let original = common::journey::assert_upright_on_the_floor(&walk);
    let reproduced = common::journey::assert_upright_on_the_floor(&xml);
    let turn = common::journey::angle_between(
        common::journey::heading(&original),
        common::journey::heading(&reproduced),
    );
    assert!(
        turn.to_degrees() < 2.0,
        "heading off by {:.1}°",
        turn.to_degrees()
    );
    // A new goal for the whole body: the walk ends 300 mm further along x.
    let goal = dir.path().join("goal.json");
    let (p, _) = mmm_primitives::dmp::read_primitive(&std::fs::read(&prim).unwrap()).unwrap();
    let root_x = &p.channels[p.channel_index("root_x").unwrap()];
    std::fs::write(&goal, format!(r#"{{"root_x": {}}}"#, root_x.goal + 300.0)).unwrap();
    let further = dir.path().join("further.xml");
    let out = reproduce(&prim, &further, &["--goal", s(&goal), "--settle", "1.5"]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", stderr(&out));
    let path = common::journey::assert_upright_on_the_floor(&further);
    let end = path[path.len() - 1][0];
    assert!(
        (end - reproduced[reproduced.len() - 1][0] - 300.0).abs() < 5.0,
        "{end}"
    );
}
