//! The example motion shipped in the repo, `tests/fixtures/wave.xml`: written by this project with
//! the reference model (no third-party data), so it can be redistributed freely.
//!
//! A 1.75 m, 70 kg subject stands, shifts its weight and waves the right hand for two seconds at
//! 50 Hz. The file holds a `ModelPose`, a `Kinematic` sensor with the 44 KIT body joints and a
//! `MoCapMarker` sensor with the 53 virtual markers (mm, rounded to 0.01 mm) from forward kinematics.
//!
//! Regenerate it with `cargo test --release --test fixture_wave -- --ignored`.

use mmm::kinematics::ModelPose;
use mmm::{
    KinematicSensor, MarkerSensor, ModelPoseSensor, ModelProcessorConfig, ModelRef, Motion,
    MotionFile, Sensor, SensorInfo,
};

const HEIGHT_M: f64 = 1.75;
const MASS_KG: f64 = 70.0;
const RATE_HZ: f64 = 50.0;
const FRAMES: usize = 101;

/// Joint angle (rad) of `joint` at time `t` (s): a weight shift and a right-hand wave, inside the
/// model's limits.
fn angle(joint: &str, t: f64) -> f64 {
    let wave = (2.0 * std::f64::consts::PI * 1.5 * t).sin();
    let sway = (std::f64::consts::PI * t).sin();
    let raise = (t / 0.5).min(1.0); // the arm comes up during the first half second
    match joint {
        "RSx_joint" => 2.4 * raise,               // shoulder flexion: arm raised
        "RSy_joint" => -0.35 * raise,             // abduction (right side: negative)
        "REx_joint" => 0.6 + 0.35 * wave * raise, // elbow: the wave
        "RWx_joint" => 0.15 * wave * raise,
        "BTz_joint" => 0.1 * sway,
        "BPy_joint" => 0.05 * sway,
        "LHy_joint" => 0.04 * sway.max(0.0),
        "RHy_joint" => -0.04 * (-sway).max(0.0),
        "LKx_joint" => -0.1 * (1.0 + sway) / 2.0,
        "RKx_joint" => -0.1 * (1.0 - sway) / 2.0,
        "BUNx_joint" => 0.1 * raise, // looks up at the hand
        "LEx_joint" => 0.15,
        _ => 0.0,
    }
}

fn round_to(x: f64, step: f64) -> f64 {
    let r = (x / step).round() * step;
    // Shortest decimal text of the rounded value, so the file reads cleanly.
    format!("{r:.2}").parse().unwrap_or(r)
}

fn wave_motion() -> MotionFile {
    let tree = mmm::model::scaled_reference_model(HEIGHT_M, MASS_KG);
    let joints: Vec<String> = mmm::model::KIT_BODY_JOINTS
        .iter()
        .map(|j| j.to_string())
        .collect();
    let times: Vec<f64> = (0..FRAMES).map(|i| i as f64 / RATE_HZ).collect();
    let hip_mm = 0.530 * HEIGHT_M * 1000.0;
    let mut pose = ModelPoseSensor {
        info: version(),
        timesteps_s: times.clone(),
        ..Default::default()
    };
    let mut kinematic = KinematicSensor {
        info: version(),
        joints: joints.clone(),
        timesteps_s: times.clone(),
        ..Default::default()
    };
    let labels: Vec<String> = tree.points().iter().map(|p| p.name.clone()).collect();
    let mut markers = MarkerSensor {
        info: version(),
        labels,
        timesteps_s: times.clone(),
        ..Default::default()
    };
    let mut ws = tree.workspace();
    let mut q = vec![0.0; tree.dof_count()];
    for &t in &times {
        let root = ModelPose::new(
            [
                round_to(15.0 * (std::f64::consts::PI * t).sin(), 0.01),
                0.0,
                round_to(hip_mm - 4.0, 0.01),
            ],
            [0.0, 0.0, 0.0],
        );
        pose.root_position_mm.push(root.root_position_mm);
        pose.root_rotation_rpy_rad.push(root.root_rotation_rpy_rad);
        for j in &joints {
            let value = round_to(angle(j, t), 1e-6);
            kinematic.positions.push(value);
            q[tree.joint_index(j).expect("KIT-ML joint in the model")] = value;
        }
        tree.forward(&root, &q, &mut ws);
        for p in ws.points_world_mm() {
            markers
                .positions_mm
                .push([p.x, p.y, p.z].map(|v| round_to(v, 0.01)));
            markers.present.push(true);
        }
    }
    let processor = ModelProcessorConfig {
        kind: "Winter".into(),
        height_m: Some(HEIGHT_M),
        mass_kg: Some(MASS_KG),
        ..Default::default()
    };
    let model = ModelRef {
        path: "mmm.xml".into(),
        processor: Some(processor),
        ..Default::default()
    };
    let motion = Motion {
        name: "wave".into(),
        model: Some(model),
        sensors: vec![
            Sensor::ModelPose(pose),
            Sensor::Kinematic(kinematic),
            Sensor::MoCapMarker(markers),
        ],
        ..Default::default()
    };
    MotionFile {
        motions: vec![motion],
        ..Default::default()
    }
}

fn version() -> SensorInfo {
    SensorInfo {
        version: Some("1.0".into()),
        ..Default::default()
    }
}

fn fixture_path() -> std::path::PathBuf {
    mmm_testdata::fixture("wave.xml")
}

#[test]
#[ignore = "regenerates tests/fixtures/wave.xml"]
fn regenerate_wave_fixture() {
    let mut out = Vec::new();
    mmm::xml::write(&wave_motion(), &mut out, mmm::Format::V2).expect("write");
    std::fs::write(fixture_path(), out).expect("write fixture");
}

#[test]
fn shipped_wave_fixture_is_what_the_generator_makes() {
    let shipped = mmm::xml::read(fixture_path()).expect("fixture reads");
    assert_eq!(shipped, wave_motion(), "regenerate with --ignored");
}

#[test]
fn wave_fixture_is_inside_the_joint_limits() {
    let tree = mmm::model::reference_model();
    for j in mmm::model::KIT_BODY_JOINTS {
        let dof = tree.joint_index(j).expect("joint");
        for i in 0..FRAMES {
            let v = angle(j, i as f64 / RATE_HZ);
            assert!(
                v >= tree.lower_limits()[dof] && v <= tree.upper_limits()[dof],
                "{j} = {v}"
            );
        }
    }
}
