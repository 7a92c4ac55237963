//! MMM XML on the real files of the shared corpus: read, write, read again.

use mmm::{xml, Format, MotionFile, Sensor};
use std::path::PathBuf;

const FILES: &[&str] = &[
    "mmm/legacy_kitml/00001_mmm.xml",
    "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml",
    "mmm/mmm2_bimanual/Pour_files_motions_2967_Pour1_cs_ms_0_20l_04__0000000000.xml",
];

fn corpus_files() -> Vec<PathBuf> {
    FILES
        .iter()
        .filter_map(|f| mmm_testdata::corpus(f))
        .collect()
}

fn round_trip(file: &MotionFile, format: Format) -> MotionFile {
    let mut out = Vec::new();
    xml::write(file, &mut out, format).expect("write");
    xml::from_bytes(&out).unwrap_or_else(|e| panic!("re-read: {e}"))
}

/// NaN-aware equality is not needed: corpus files have no NaN, so `PartialEq` is exact.
#[test]
fn every_corpus_file_round_trips_in_its_own_format() {
    for path in corpus_files() {
        let file = xml::read(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(round_trip(&file, file.format), file, "{}", path.display());
    }
}

#[test]
fn legacy_file_has_the_documented_shape() {
    let Some(path) = mmm_testdata::corpus(FILES[0]) else {
        return;
    };
    let file = xml::read(path).expect("read");
    assert_eq!(file.format, Format::Legacy);
    let motion = &file.motions[0];
    assert_eq!(motion.name, "subject_id_4");
    assert_eq!(motion.height_m(), Some(1.82));
    assert_eq!(motion.mass_kg(), Some(100.0));
    let k = motion.kinematic_sensors().next().expect("kinematic");
    assert_eq!(k.joints.len(), 44);
    assert_eq!(k.frames(), 378);
    assert_eq!(k.timesteps_s[377], 3.77);
    assert_eq!(k.frame(0)[1], 0.0476239);
    let pose = motion.model_pose().expect("pose");
    assert_eq!(pose.root_position_mm[0], [1142.97, -252.854, 973.526]);
    assert_eq!(
        pose.root_rotation_rpy_rad[0],
        [-0.0735726, -0.0238353, 1.64312]
    );
}

#[test]
fn v2_files_keep_motions_sensors_and_markers() {
    let Some(path) = mmm_testdata::corpus(FILES[2]) else {
        return;
    };
    let file = xml::read(path).expect("read");
    assert_eq!(file.format, Format::V2);
    assert_eq!(file.motions.len(), 7);
    let human = file.motion("true_1480").expect("human");
    assert_eq!(human.height_m(), Some(1.79));
    assert_eq!(human.kind(), mmm::MotionKind::Human);
    let sizes: Vec<usize> = human.kinematic_sensors().map(|k| k.joints.len()).collect();
    assert_eq!(sizes, [44, 19, 19]);
    let markers = human.markers().expect("markers");
    assert_eq!(markers.labels.len(), 53);
    assert!(markers.present.iter().all(|&p| p));
    let merged = human.joint_trajectory();
    assert_eq!(merged.joints.len(), 82);
    assert_eq!(
        merged.frames(),
        human.model_pose().expect("pose").timesteps_s.len()
    );
    assert!(merged.values.iter().all(|v| v.is_finite()));
    let cup = file.motion("true_cup_small").expect("cup");
    assert_eq!(cup.kind(), mmm::MotionKind::Object);
    assert!(cup.sensors.iter().all(|s| !matches!(s, Sensor::Other(_))));
}

#[test]
fn legacy_to_v2_and_back_keeps_every_value() {
    let Some(path) = mmm_testdata::corpus(FILES[0]) else {
        return;
    };
    let legacy = xml::read(path).expect("read");
    let v2 = round_trip(&mmm::convert::to_v2(&legacy), Format::V2);
    let back = mmm::convert::to_legacy(&v2);
    assert!(back.warnings.is_empty(), "{:?}", back.warnings);
    let again = round_trip(&back.file, Format::Legacy);
    // The 2.0 detour adds sensor versions; everything else is the same.
    let strip = |f: &MotionFile| {
        let mut f = f.clone();
        for m in &mut f.motions {
            for s in &mut m.sensors {
                match s {
                    Sensor::Kinematic(k) => k.info.version = None,
                    Sensor::ModelPose(p) => p.info.version = None,
                    _ => {}
                }
            }
        }
        f
    };
    assert_eq!(strip(&again), strip(&legacy));
}

#[test]
fn v2_to_legacy_merges_hands_into_one_joint_list() {
    let Some(path) = mmm_testdata::corpus(FILES[1]) else {
        return;
    };
    let file = xml::read(path).expect("read");
    let legacy = mmm::convert::to_legacy(&file);
    assert!(legacy
        .warnings
        .iter()
        .any(|w| w.kind == mmm::WarningKind::DataDropped));
    let again = round_trip(&legacy.file, Format::Legacy);
    let human = again
        .motions
        .iter()
        .find(|m| m.name.starts_with("true_") && m.kinematic_sensors().next().is_some())
        .expect("human");
    assert_eq!(
        human.kinematic_sensors().next().expect("k").joints.len(),
        82
    );
}
