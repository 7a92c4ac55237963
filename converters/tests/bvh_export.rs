//! BVH: our export of MMM motions reimported by our reader reproduces the model's joint positions;
//! the reader on the shared corpus (CMU, Z-up, minimal); parse → write → parse is exact.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm::kinematics::{KinematicTree, ModelPose};
use mmm::{KinematicSensor, ModelPoseSensor, Motion, Sensor};
use mmm_converters::bvh::{self, ExportOptions, UpAxis};
use mmm_converters::LengthUnit;
use nalgebra::Vector3;

/// A motion moving every joint of `tree` through its range (sines with distinct phases) and the
/// root along a turning path, 30 frames at 100 Hz.
fn sweep_motion(tree: &KinematicTree) -> Motion {
    let frames = 30;
    let joints: Vec<String> = tree.joint_names().map(str::to_string).collect();
    let lo = tree.lower_limits();
    let hi = tree.upper_limits();
    let mut positions = Vec::new();
    let mut pose = ModelPoseSensor::default();
    for f in 0..frames {
        let s = f as f64 / frames as f64;
        for (k, _) in joints.iter().enumerate() {
            let (a, b) = (lo[k].max(-3.0), hi[k].min(3.0));
            let u = 0.5 + 0.5 * (6.0 * s + k as f64).sin();
            positions.push(a + (b - a) * u);
        }
        pose.timesteps_s.push(f as f64 * 0.01);
        pose.root_position_mm
            .push([300.0 * s, -50.0 * s, 900.0 + 20.0 * s]);
        pose.root_rotation_rpy_rad
            .push([0.2 * s, -0.3 * s, 1.5 + 2.0 * s]);
    }
    let kinematic = KinematicSensor {
        joints,
        timesteps_s: pose.timesteps_s.clone(),
        positions,
        ..KinematicSensor::default()
    };
    Motion {
        name: "sweep".into(),
        sensors: vec![Sensor::ModelPose(pose), Sensor::Kinematic(kinematic)],
        ..Motion::default()
    }
}

/// Largest distance (mm) between the reimported BVH joints and the model's FK of the same nodes.
fn round_trip_error_mm(motion: &Motion, tree: &KinematicTree, options: ExportOptions) -> f64 {
    let export = bvh::from_motion(motion, tree, options);
    let mut text = Vec::new();
    bvh::write(&export.bvh, &mut text).unwrap();
    let back = bvh::parse(std::str::from_utf8(&text).unwrap()).unwrap();
    assert_eq!(back.joints.len(), export.sources.len());
    let (markers, warnings) = back.to_marker_motion(bvh::ImportOptions {
        unit: Some(options.unit),
        up: options.up,
    });
    assert!(warnings.is_empty());
    let t = motion.joint_trajectory();
    let mut ws = tree.workspace();
    let mut q = vec![0.0; tree.dof_count()];
    let mut worst: f64 = 0.0;
    for f in 0..t.frames() {
        for (name, v) in t.joints.iter().zip(t.frame(f)) {
            if let Some(k) = tree.joint_index(name) {
                q[k] = *v;
            }
        }
        let pose = ModelPose::new(
            t.root_position_mm.as_ref().unwrap()[f],
            t.root_rotation_rpy_rad.as_ref().unwrap()[f],
        );
        tree.forward(&pose, &q, &mut ws);
        for (j, source) in export.sources.iter().enumerate() {
            let got = Vector3::from(markers.position_mm(f, j).unwrap());
            worst = worst.max((got - source.world_mm(&ws)).norm());
        }
    }
    worst
}

#[test]
fn exported_reference_model_reimports_within_0_1_mm() {
    let tree = mmm::scaled_reference_model(1.75, 70.0);
    let motion = sweep_motion(&tree);
    for (up, unit) in [(UpAxis::Y, LengthUnit::M), (UpAxis::Z, LengthUnit::Mm)] {
        let err = round_trip_error_mm(&motion, &tree, ExportOptions { up, unit });
        eprintln!("{up:?} {unit:?}: max joint position error {err:e} mm");
        assert!(err < 0.1, "{up:?} {unit:?}: {err} mm");
        assert!(
            err < 1e-6,
            "{up:?} {unit:?}: {err} mm (expected float rounding only)"
        );
    }
}

#[test]
fn body_channels_follow_the_model_chain_order() {
    let tree = mmm::scaled_reference_model(1.75, 70.0);
    let motion = sweep_motion(&tree);
    let names = |up| {
        let e = bvh::from_motion(
            &motion,
            &tree,
            ExportOptions {
                up,
                unit: LengthUnit::M,
            },
        );
        let find = |n: &str| {
            let j = e.bvh.joints.iter().find(|j| j.name == n).expect(n);
            j.channels
                .iter()
                .map(|c| c.name())
                .collect::<Vec<_>>()
                .join(" ")
        };
        (find("root"), find("BP"), find("LS"), find("LE"))
    };
    let (root, bp, ls, le) = names(UpAxis::Z);
    assert_eq!(
        root,
        "Xposition Yposition Zposition Zrotation Yrotation Xrotation"
    );
    assert_eq!(bp, "Xrotation Zrotation Yrotation");
    assert_eq!(ls, "Xrotation Zrotation Yrotation");
    assert_eq!(le, "Xrotation Zrotation Yrotation");
    // Y up: MMM x, y, z are BVH X, Z, Y.
    let (root, bp, _, _) = names(UpAxis::Y);
    assert_eq!(
        root,
        "Xposition Yposition Zposition Yrotation Zrotation Xrotation"
    );
    assert_eq!(bp, "Xrotation Yrotation Zrotation");
}

#[test]
fn channel_values_are_the_joint_angles_in_degrees() {
    let tree = mmm::scaled_reference_model(1.75, 70.0);
    let motion = sweep_motion(&tree);
    let e = bvh::from_motion(
        &motion,
        &tree,
        ExportOptions {
            up: UpAxis::Z,
            unit: LengthUnit::M,
        },
    );
    let t = motion.joint_trajectory();
    let mut first = 0;
    for j in &e.bvh.joints {
        if j.name == "BP" {
            break;
        }
        first += j.channels.len();
    }
    let frame = e.bvh.frame(7);
    for (k, joint) in ["BPx_joint", "BPz_joint", "BPy_joint"].iter().enumerate() {
        let rad = t.frame(7)[t.joint_index(joint).unwrap()];
        assert!(
            (frame[first + k] - rad.to_degrees()).abs() < 1e-9,
            "{joint}"
        );
    }
}

#[test]
fn wave_fixture_exports_and_reimports() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/wave.xml");
    let file = mmm::xml::read(&path).unwrap();
    let motion = &file.motions[0];
    let tree = mmm::scaled_reference_model(motion.height_m().unwrap(), 70.0);
    let err = round_trip_error_mm(motion, &tree, ExportOptions::default());
    assert!(err < 0.1, "{err} mm");
}

#[test]
fn kitml_corpus_motion_reimports_within_0_1_mm() {
    let Some(path) = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml") else {
        return;
    };
    let file = mmm::xml::read(&path).unwrap();
    let motion = &file.motions[0];
    let tree = mmm::scaled_reference_model(motion.height_m().unwrap_or(1.82), 70.0);
    let err = round_trip_error_mm(motion, &tree, ExportOptions::default());
    assert!(err < 0.1, "{err} mm");
}

fn corpus_bvh(name: &str) -> Option<bvh::Bvh> {
    let path = mmm_testdata::corpus(&format!("bvh/{name}"))?;
    Some(bvh::read(&path).unwrap())
}

/// parse → write → parse gives identical joints and bit-identical values.
fn assert_round_trips(b: &bvh::Bvh) {
    let mut out = Vec::new();
    bvh::write(b, &mut out).unwrap();
    let again = bvh::parse(std::str::from_utf8(&out).unwrap()).unwrap();
    assert_eq!(&again, b);
}

#[test]
fn corpus_test_simple() {
    let Some(b) = corpus_bvh("bvh_anim__test_simple.bvh") else {
        return;
    };
    assert_eq!(b.joints.len(), 3);
    assert_eq!((b.frames, b.channel_count()), (2, 9));
    assert_round_trips(&b);
}

#[test]
fn corpus_cmu_walk() {
    let Some(b) = corpus_bvh("pybvh__cmu_12_01_walk.bvh") else {
        return;
    };
    assert_eq!(b.frames, 524);
    assert_eq!(b.frame_time_s, 0.0083333);
    assert_eq!(b.joints[0].name, "Hips");
    assert_eq!(b.joints[0].channels.len(), 6);
    assert_round_trips(&b);
    // Y up, in CMU/cgspeed units (1/0.45 inch, which the guess picks): the figure is ~24 units
    // tall; the feet stay near the lowest point and the head above the hips in every frame.
    let (m, warnings) = b.to_marker_motion(Default::default());
    assert_eq!(warnings.len(), 1, "unit guessed");
    let head = m.labels.iter().position(|l| l == "Head").unwrap();
    let hips = 0;
    for f in (0..m.frames).step_by(50) {
        assert!(m.position_mm(f, head).unwrap()[2] > m.position_mm(f, hips).unwrap()[2]);
    }
    // The subject walks: the hips travel.
    let a = m.position_mm(0, hips).unwrap();
    let z = m.position_mm(m.frames - 1, hips).unwrap();
    assert!(((a[0] - z[0]).powi(2) + (a[1] - z[1]).powi(2)).sqrt() > 100.0);
}

#[test]
fn corpus_standard_skeleton_z_up() {
    let Some(b) = corpus_bvh("pybvh__standard_skeleton.bvh") else {
        return;
    };
    assert_round_trips(&b);
    // Z-up file: its height shows along z, not y.
    assert!(b.rest_height(UpAxis::Z) > 2.0 * b.rest_height(UpAxis::Y));
    let (m, _) = b.to_marker_motion(bvh::ImportOptions {
        unit: Some(LengthUnit::Inch),
        up: UpAxis::Z,
    });
    let head = m.labels.iter().position(|l| l == "Head").unwrap();
    assert!(m.position_mm(0, head).unwrap()[2] > 0.0);
    // Read as a capture, without an up axis given: the rest pose says z, and a note says so.
    let path = mmm_testdata::corpus("bvh/pybvh__standard_skeleton.bvh").unwrap();
    let capture = mmm_converters::capture::read(&path).unwrap();
    let m = &capture.markers;
    let hips = m.labels.iter().position(|l| l == "Hips").unwrap();
    assert!(m.position_mm(0, head).unwrap()[2] > m.position_mm(0, hips).unwrap()[2] + 100.0);
    assert!(
        capture.notes.iter().any(|n| n.contains("BVH axes z up")),
        "{:?}",
        capture.notes
    );
}
