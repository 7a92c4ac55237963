//! MCAP export: deterministic bytes, readable by the `mcap` crate, and validated by an independent
//! reader (PyPI `mcap` + protobuf/ROS 2 decoders, `tools/check_mcap.py`) when Python has it; under
//! CI (`CI` set) a missing validator fails the test, since `.ci/run` installs it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Command;

use mmm_converters::mcap::{
    self as mcap_export, JointStates, LocalTransform, RobotDescription, Scene, TransformTrack,
};
use nalgebra::{Matrix3, Rotation3, Vector3};

fn wave_scene() -> Scene {
    let file = mmm::xml::read(root().join("tests/fixtures/wave.xml")).unwrap();
    let motion = &file.motions[0];
    let tree = mmm::scaled_reference_model(motion.height_m().unwrap(), 70.0);
    let (mut scene, warnings) = Scene::from_motion(motion, &tree);
    assert!(warnings.is_empty(), "{warnings:?}");
    let markers = mmm::kinematics::motion::virtual_markers(motion, &tree);
    let markers = mmm_converters::MarkerMotion::from_marker_sensor(&markers, None);
    scene.markers = Some(Scene::markers_track(&markers));
    scene
}

/// A two-link arm: a URDF, link transforms and one joint, as the robots crate would hand them over.
fn robot_scene() -> Scene {
    let urdf = r#"<robot name="arm"><link name="base"/><link name="upper"/>
<joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
<origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let times_s: Vec<f64> = (0..10).map(|f| f as f64 * 0.1).collect();
    let mut local = Vec::new();
    let mut positions = Vec::new();
    for (f, _) in times_s.iter().enumerate() {
        let angle = 0.1 * f as f64;
        local.push(LocalTransform::new(Vector3::zeros(), &Matrix3::identity()));
        let r = Rotation3::from_axis_angle(&Vector3::y_axis(), angle);
        local.push(LocalTransform::new(Vector3::new(0.0, 0.0, 0.5), r.matrix()));
        positions.push(angle);
    }
    Scene {
        transforms: Some(TransformTrack {
            frames: vec!["base".into(), "upper".into()],
            parents: vec![None, Some(0)],
            times_s: times_s.clone(),
            local,
        }),
        joint_states: Some(JointStates {
            names: vec!["shoulder".into()],
            times_s,
            positions,
        }),
        robot: Some(RobotDescription {
            name: "arm".into(),
            urdf: urdf.into(),
        }),
        metadata: BTreeMap::from([("motion".to_string(), "arm".to_string())]),
        ..Scene::default()
    }
}

fn bytes(scene: &Scene) -> Vec<u8> {
    let mut out = Vec::new();
    mcap_export::write(scene, &mut out).unwrap();
    out
}

#[test]
fn same_input_gives_byte_identical_files() {
    let a = bytes(&wave_scene());
    let b = bytes(&wave_scene());
    assert_eq!(a, b);
    assert_eq!(bytes(&robot_scene()), bytes(&robot_scene()));
}

#[test]
fn the_mcap_crate_reads_every_message_back() {
    let data = bytes(&wave_scene());
    let mut topics: BTreeMap<String, usize> = BTreeMap::new();
    let mut last = 0;
    for message in mcap::MessageStream::new(&data).unwrap() {
        let message = message.unwrap();
        assert!(message.log_time >= last, "log times never decrease");
        last = message.log_time;
        *topics.entry(message.channel.topic.clone()).or_default() += 1;
    }
    let frames = 101;
    let expected: BTreeMap<String, usize> = ["/joint_states", "/markers", "/skeleton", "/tf"]
        .into_iter()
        .map(|t| (t.to_string(), frames))
        .collect();
    assert_eq!(topics, expected);
    assert_eq!(last, 2_000_000_000); // 101 frames at 50 Hz: the last at 2 s
}

#[test]
fn inconsistent_tracks_are_refused() {
    let mut scene = robot_scene();
    scene.transforms.as_mut().unwrap().local.pop();
    assert!(mcap_export::write(&scene, &mut Vec::new()).is_err());
}

/// A Python with `mcap`, `mcap_protobuf` and `mcap_ros2`: `$MMM_PYTHON`, the CI venv, `python3`.
/// The workspace root, from this crate's manifest (not the test-data crate's, which a shared
/// build cache may have compiled elsewhere).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn check(python: &PathBuf, file: &std::path::Path, topics: &str) -> (bool, String) {
    let script = root().join("tools/check_mcap.py");
    let out = Command::new(python)
        .arg(script)
        .arg(file)
        .args(["--expect-topics", topics])
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    (out.status.success(), text)
}

#[test]
fn independent_python_reader_validates_human_and_robot_files() {
    let Some(python) = mmm_testdata::mcap_python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let human = dir.path().join("wave.mcap");
    std::fs::write(&human, bytes(&wave_scene())).unwrap();
    let (ok, text) = check(&python, &human, "/tf,/skeleton,/markers,/joint_states");
    assert!(ok, "{text}");
    let robot = dir.path().join("arm.mcap");
    std::fs::write(&robot, bytes(&robot_scene())).unwrap();
    let (ok, text) = check(&python, &robot, "/robot_description,/tf,/joint_states");
    assert!(ok, "{text}");
    assert!(text.contains("arm.urdf"), "{text}");
    // The checker is not a rubber stamp: a flipped byte inside a chunk fails the CRC check.
    let mut corrupt = bytes(&wave_scene());
    let k = corrupt.len() / 2;
    corrupt[k] ^= 0xFF;
    let bad = dir.path().join("corrupt.mcap");
    std::fs::write(&bad, corrupt).unwrap();
    let (ok, text) = check(&python, &bad, "/tf");
    assert!(!ok, "corrupt file accepted: {text}");
}
