//! End-to-end tests of the `mmm` binary: the command-line contract other tools rely on.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{json, mmm, s};

fn text(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn wave() -> PathBuf {
    mmm_testdata::fixture("wave.xml")
}

#[test]
fn info_json_describes_motions_and_sensors() {
    let info = json(&mmm(&["info", s(&wave()), "--json"]));
    assert_eq!(info["format"], "mmm-2.0");
    let motion = &info["motions"][0];
    assert_eq!(motion["name"], "wave");
    assert_eq!(motion["kind"], "human");
    assert_eq!(motion["model"], "mmm.xml");
    assert_eq!(motion["height_m"], 1.75);
    assert_eq!(motion["mass_kg"], 70.0);
    let sensors = motion["sensors"].as_array().expect("sensors");
    let types: Vec<&str> = sensors
        .iter()
        .map(|s| s["type"].as_str().expect("type"))
        .collect();
    assert_eq!(types, ["ModelPose", "Kinematic", "MoCapMarker"]);
    assert_eq!(sensors[1]["frames"], 101);
    assert_eq!(sensors[1]["duration_s"], 2.0);
    assert_eq!(sensors[1]["rate_hz"], 50.0);
    assert_eq!(sensors[1]["joints"].as_array().map(Vec::len), Some(44));
    assert_eq!(sensors[2]["markers"].as_array().map(Vec::len), Some(53));
}

#[test]
fn info_reads_the_real_legacy_file() {
    let Some(path) = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml") else {
        return;
    };
    let info = json(&mmm(&["info", s(&path), "--json"]));
    assert_eq!(info["format"], "mmm-legacy");
    assert_eq!(info["motions"][0]["sensors"][1]["frames"], 378);
    assert_eq!(info["motions"][0]["sensors"][1]["rate_hz"], 100.0);
    let plain = text(&mmm(&["info", s(&path)]));
    assert!(
        plain.contains("subject_id_4") && plain.contains("100 Hz"),
        "{plain}"
    );
}

#[test]
fn validate_reports_every_problem_with_its_place() {
    let dir = tempfile::tempdir().expect("tmp");
    let broken = dir.path().join("broken.xml");
    let good = std::fs::read_to_string(wave()).expect("fixture");
    let bad = good
        .replacen("<RootPosition>", "<RootPosition>1 ", 1)
        .replacen("<JointPosition>0 ", "<JointPosition>zero ", 1);
    std::fs::write(&broken, bad).expect("write");
    let out = mmm(&["validate", s(&wave()), s(&broken)]);
    assert_eq!(out.status.code(), Some(1));
    let report = text(&out);
    let lines: Vec<&str> = report
        .lines()
        .filter(|l| l.contains("broken.xml:"))
        .collect();
    assert_eq!(lines.len(), 2, "{report}");
    assert!(
        lines[0].contains("Sensor[1]/Data/Measurement[1]/RootPosition")
            && lines[0].contains("expected 3 values, found 4"),
        "{report}"
    );
    assert!(
        lines[1].contains("Sensor[2]/Data/Measurement[1]/JointPosition")
            && lines[1].contains("`zero`"),
        "{report}"
    );
    assert!(report.contains("wave.xml: ok"), "{report}");
    assert_eq!(mmm(&["validate", s(&wave())]).status.code(), Some(0));
}

#[test]
fn convert_legacy_and_back_keeps_the_motion() {
    let dir = tempfile::tempdir().expect("tmp");
    let legacy = dir.path().join("wave_legacy.xml");
    let back = dir.path().join("wave_back.xml");
    let out = mmm(&["convert", s(&wave()), "-o", s(&legacy), "--legacy"]);
    // Legacy files cannot hold markers: finished with a warning.
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("MoCapMarker sensor dropped"));
    assert!(mmm(&["convert", s(&legacy), "-o", s(&back)])
        .status
        .success());
    let original = mmm::xml::read(wave()).expect("read");
    let round = mmm::xml::read(&back).expect("read");
    let (a, b) = (&original.motions[0], &round.motions[0]);
    assert_eq!(a.model_pose(), b.model_pose());
    assert_eq!(a.kinematic_sensors().next(), b.kinematic_sensors().next());
    assert_eq!(a.height_m(), b.height_m());
}

fn csv(kind: &str, input: &Path, extra: &[&str]) -> (Vec<String>, usize) {
    let dir = tempfile::tempdir().expect("tmp");
    let out_path = dir.path().join("out.csv");
    let mut args = vec!["convert", s(input), "-o", s(&out_path), "--csv", kind];
    args.extend_from_slice(extra);
    let out = mmm(&args);
    assert!(
        out.status.success(),
        "{kind}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let body = std::fs::read_to_string(&out_path).expect("csv");
    let mut lines = body.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    (header, lines.count())
}

#[test]
fn csv_tables_have_the_documented_columns() {
    let (angles, rows) = csv("angles", &wave(), &[]);
    assert_eq!(
        &angles[..7],
        [
            "time",
            "root_x",
            "root_y",
            "root_z",
            "root_roll",
            "root_pitch",
            "root_yaw"
        ]
    );
    assert_eq!(angles.len(), 7 + 44);
    assert_eq!(rows, 101);
    let (joints, _) = csv("joint-positions", &wave(), &[]);
    assert_eq!(
        &joints[..4],
        ["time", "BLNx_joint_x", "BLNx_joint_y", "BLNx_joint_z"]
    );
    assert_eq!(joints.len(), 1 + 3 * 44);
    let (virtual_markers, _) = csv("virtual-markers", &wave(), &[]);
    assert_eq!(virtual_markers.len(), 1 + 3 * 53);
    let (markers, rows) = csv("markers", &wave(), &[]);
    assert_eq!(markers.len(), 1 + 3 * 53);
    assert_eq!(rows, 101);
}

#[test]
fn virtual_markers_of_the_fixture_reproduce_its_markers() {
    let dir = tempfile::tempdir().expect("tmp");
    let (v, m) = (dir.path().join("v.csv"), dir.path().join("m.csv"));
    assert!(mmm(&[
        "convert",
        s(&wave()),
        "-o",
        s(&v),
        "--csv",
        "virtual-markers"
    ])
    .status
    .success());
    assert!(
        mmm(&["convert", s(&wave()), "-o", s(&m), "--csv", "markers"])
            .status
            .success()
    );
    let read = |p: &Path| -> Vec<Vec<f64>> {
        let body = std::fs::read_to_string(p).expect("csv");
        body.lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().expect("number")).collect())
            .collect()
    };
    for (a, b) in read(&v).iter().zip(read(&m)) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 0.005 + 1e-9, "{x} vs {y}");
        }
    }
}

#[test]
fn motion_is_chosen_by_name_in_multi_motion_files() {
    let Some(path) = mmm_testdata::corpus(
        "mmm/mmm2_bimanual/Pour_files_motions_2967_Pour1_cs_ms_0_20l_04__0000000000.xml",
    ) else {
        return;
    };
    let (header, rows) = csv("markers", &path, &["--motion", "true_cup_small"]);
    assert_eq!(header.len(), 1 + 3 * 4);
    assert_eq!(rows, 78);
    let dir = tempfile::tempdir().expect("tmp");
    let out = mmm(&[
        "convert",
        s(&path),
        "-o",
        s(&dir.path().join("x.csv")),
        "--csv",
        "angles",
        "--motion",
        "nobody",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("true_1480"));
}

#[test]
fn failed_conversion_leaves_no_output_and_keeps_the_input() {
    let dir = tempfile::tempdir().expect("tmp");
    let input = dir.path().join("in.xml");
    let output = dir.path().join("out.xml");
    std::fs::write(&input, "<MMM version=\"2.0\"><Motion name=\"a\">").expect("write");
    let out = mmm(&["convert", s(&input), "-o", s(&output)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("in.xml:1:"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!output.exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert_eq!(leftovers.len(), 1, "only the input remains");
    assert_eq!(
        std::fs::read_to_string(&input).expect("input"),
        "<MMM version=\"2.0\"><Motion name=\"a\">"
    );
    let same = mmm(&["convert", s(&wave()), "-o", s(&wave())]);
    assert_eq!(
        same.status.code(),
        Some(2),
        "refuses to overwrite its input (a usage error, before any work)"
    );
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(mmm(&["convert"]).status.code(), Some(2));
    assert_eq!(mmm(&["frobnicate"]).status.code(), Some(2));
}

#[test]
fn demo_writes_every_output() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = mmm(&["demo", "-o", s(dir.path())]);
    assert!(out.status.success());
    for name in [
        "wave.xml",
        "wave_legacy.xml",
        "wave_angles.csv",
        "wave_joint_positions.csv",
        "wave_virtual_markers.csv",
    ] {
        assert!(dir.path().join(name).is_file(), "{name}");
    }
}

#[test]
fn heights_that_are_no_body_height_are_usage_errors() {
    let dir = tempfile::tempdir().expect("tmp");
    let wave = mmm_testdata::fixture("wave.xml");
    let out = dir.path().join("j.csv");
    for bad in ["nan", "inf", "1e308", "0", "-1.75", "abc"] {
        let result = mmm(&[
            "convert",
            s(&wave),
            "-o",
            s(&out),
            "--csv",
            "joint-positions",
            "--height",
            bad,
        ]);
        assert_eq!(result.status.code(), Some(2), "--height {bad}");
        assert!(!out.exists(), "--height {bad}");
        let page = dir.path().join("p.html");
        let result = mmm(&["view", s(&wave), "-o", s(&page), "--height", bad]);
        assert_eq!(result.status.code(), Some(2), "view --height {bad}");
    }
}
