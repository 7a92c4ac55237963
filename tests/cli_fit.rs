//! End-to-end tests of marker fitting: `mmm convert CAPTURE|MARKERS.xml -o OUT.xml` with
//! `--marker-set`, `--height`, `--mass`, `--calibrate`, `--smoothness`, `--motion`, `--report`.

use std::path::Path;

use mmm::kinematics::ModelPose;

mod common;
use common::{mmm, s};

const CUT: &str = "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml";
const PIG: &str = "c3d/pig/PiG_Motion-FlatFoot-Full.c3d";

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).expect("report")).expect("JSON report")
}

/// `mmm convert INPUT -o DIR/out.xml FLAGS… --report DIR/r.json`, which must succeed: the output
/// path and the report.
fn fit_ok(dir: &Path, input: &Path, flags: &[&str]) -> (std::path::PathBuf, serde_json::Value) {
    let (xml, json) = (dir.join("out.xml"), dir.join("r.json"));
    let mut args = vec!["convert", s(input), "-o", s(&xml)];
    args.extend_from_slice(flags);
    args.extend(["--report", s(&json)]);
    let out = mmm(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    (xml, report(&json))
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A TRC (y up, as OpenSim writes it) of the reference model's 53 markers (1.75 m subject) moving
/// its legs and arms for `frames` frames; `label` renames markers, `cell` may blank a sample (frame, marker).
fn synthetic_trc(
    path: &Path,
    frames: usize,
    label: impl Fn(&str) -> String,
    blank: impl Fn(usize, usize) -> bool,
) {
    let tree = mmm::model::scaled_reference_model(1.75, 70.0);
    let mut ws = tree.workspace();
    let names: Vec<String> = tree.points().iter().map(|p| label(&p.name)).collect();
    let mut text = format!(
        "PathFileType\t4\t(X/Y/Z)\tsynthetic.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n100\t100\t{frames}\t{}\tmm\t100\t1\t{frames}\nFrame#\tTime",
        names.len()
    );
    for n in &names {
        text += &format!("\t{n}\t\t");
    }
    text += "\n\t";
    for k in 1..=names.len() {
        text += &format!("\tX{k}\tY{k}\tZ{k}");
    }
    text += "\n";
    for f in 0..frames {
        let t = f as f64 / 100.0;
        let mut q = vec![0.0; tree.dof_count()];
        for (joint, value) in [
            ("LHx_joint", 0.4 * (4.0 * t).sin()),
            ("RHx_joint", -0.4 * (4.0 * t).sin()),
            ("LKx_joint", -0.5 - 0.4 * (4.0 * t).cos()),
            ("RKx_joint", -0.5 + 0.4 * (4.0 * t).cos()),
            ("LEx_joint", 0.8),
            ("REx_joint", 0.6 + 0.3 * t),
            ("LSx_joint", 0.3 * (4.0 * t).sin()),
        ] {
            q[tree.joint_index(joint).expect("joint")] = value;
        }
        let pose = ModelPose::new([800.0 * t, 50.0, 900.0], [0.0, 0.0, 0.3 + t]);
        tree.forward(&pose, &q, &mut ws);
        text += &format!("{}\t{t}", f + 1);
        for k in 0..names.len() {
            let p = ws.point_world_mm(k);
            if blank(f, k) {
                text += "\t\t\t";
            } else {
                // OpenSim's y-up axes: MMM (x, y, z) is written (−x, z, y).
                text += &format!("\t{:.3}\t{:.3}\t{:.3}", -p.x, p.z, p.y);
            }
        }
        text += "\n";
    }
    std::fs::write(path, text).expect("write TRC");
}

#[test]
fn trc_of_kit_markers_is_fitted_with_a_report() {
    let dir = tempfile::tempdir().expect("tmp");
    let trc = dir.path().join("walk.trc");
    synthetic_trc(&trc, 40, |n| format!("Sub:{n}"), |_, _| false);
    let (xml, json) = (dir.path().join("walk.xml"), dir.path().join("r.json"));
    let out = mmm(&[
        "convert",
        s(&trc),
        "-o",
        s(&xml),
        "--height",
        "1.75",
        "--mass",
        "65",
        "--report",
        s(&json),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r = report(&json);
    assert_eq!(r["frames"], 40);
    assert_eq!(r["fitted_frames"], 40);
    assert_eq!(r["markers_used"].as_array().map(Vec::len), Some(53));
    assert_eq!(r["height_m"], 1.75);
    assert_eq!(r["limit_violations"], 0);
    for key in [
        "rms_mm_mean",
        "rms_mm_median",
        "rms_mm_p95",
        "frames_per_second",
    ] {
        assert!(r[key].as_f64().is_some(), "{key}");
    }
    assert!(r["rms_mm_mean"].as_f64().expect("rms") < 1.0, "{r}");
    assert!(r["per_marker_rms_mm"]["LTOE"].as_f64().is_some());
    let file = mmm::xml::read(&xml).expect("valid MMM");
    let motion = &file.motions[0];
    assert_eq!(motion.height_m(), Some(1.75));
    assert_eq!(motion.mass_kg(), Some(65.0));
    assert!(motion.model_pose().is_some());
    let k = motion.kinematic_sensors().next().expect("Kinematic");
    assert_eq!(k.frames(), 40);
    let knee = k
        .joints
        .iter()
        .position(|j| j == "LKx_joint")
        .expect("knee");
    // LKx = −0.5 − 0.4·cos(0) in frame 0.
    assert!((k.frame(0)[knee] + 0.9).abs() < 0.01);
    assert_eq!(motion.markers().expect("markers kept").labels.len(), 53);
}

#[test]
fn smoothness_is_taken_reported_and_checked() {
    let dir = tempfile::tempdir().expect("tmp");
    let trc = dir.path().join("walk.trc");
    synthetic_trc(&trc, 20, str::to_owned, |_, _| false);
    let (_, r) = fit_ok(
        dir.path(),
        &trc,
        &["--height", "1.75", "--smoothness", "1e3"],
    );
    assert_eq!(r["smoothness"], 1000.0);
    assert!(r["rms_mm_mean"].as_f64().expect("rms") < 2.0, "{r}");
    let xml = dir.path().join("bad.xml");
    let out = mmm(&["convert", s(&trc), "-o", s(&xml), "--smoothness=-1"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("smoothness"), "{}", stderr(&out));
    assert!(!xml.exists());
}

#[test]
fn a_toml_marker_set_maps_foreign_labels() {
    let dir = tempfile::tempdir().expect("tmp");
    let trc = dir.path().join("lab.trc");
    synthetic_trc(&trc, 10, |n| format!("lab.{n}"), |_, _| false);
    let set = dir.path().join("lab.toml");
    let mut toml = String::from("name = \"lab\"\n");
    for label in mmm::model::reference_marker_labels() {
        toml += &format!("[[marker]]\nlabel = \"lab.{label}\"\nmodel = \"{label}\"\n");
    }
    std::fs::write(&set, toml).expect("toml");
    let (xml, json) = (dir.path().join("lab.xml"), dir.path().join("r.json"));
    let out = mmm(&[
        "convert",
        s(&trc),
        "-o",
        s(&xml),
        "--marker-set",
        s(&set),
        "--report",
        s(&json),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r = report(&json);
    assert_eq!(r["marker_set"], "lab");
    // No height given: estimated from the markers.
    assert_eq!(r["height_source"], "estimated");
    let h = r["height_m"].as_f64().expect("height");
    assert!((h - 1.75).abs() < 0.03, "{h}");
}

#[test]
fn missing_markers_and_empty_frames_warn_with_exit_code_3() {
    let dir = tempfile::tempdir().expect("tmp");
    let trc = dir.path().join("gaps.trc");
    // Marker 5 never visible; frame 7 has no markers at all.
    synthetic_trc(&trc, 20, str::to_owned, |f, k| k == 5 || f == 7);
    let (xml, json) = (dir.path().join("gaps.xml"), dir.path().join("r.json"));
    let out = mmm(&[
        "convert",
        s(&trc),
        "-o",
        s(&xml),
        "--height",
        "1.75",
        "--report",
        s(&json),
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("never visible"), "{err}");
    assert!(err.contains("interpolated"), "{err}");
    let r = report(&json);
    assert_eq!(r["fitted_frames"], 19);
    assert_eq!(r["markers_used"].as_array().map(Vec::len), Some(52));
    let file = mmm::xml::read(&xml).expect("valid MMM");
    let k = file.motions[0]
        .kinematic_sensors()
        .next()
        .expect("Kinematic");
    assert!(k.positions.iter().all(|v| v.is_finite()));
}

#[test]
fn unusable_inputs_fail_clearly_and_write_nothing() {
    let dir = tempfile::tempdir().expect("tmp");
    let trc = dir.path().join("other.trc");
    synthetic_trc(&trc, 5, |n| format!("X{n}Y"), |_, _| false);
    let xml = dir.path().join("out.xml");
    let out = mmm(&["convert", s(&trc), "-o", s(&xml)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("no usable markers"),
        "{}",
        stderr(&out)
    );
    assert!(!xml.exists());
    let out = mmm(&["convert", s(&trc), "-o", s(&xml), "--marker-set", "vicon"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("unknown marker set"),
        "{}",
        stderr(&out)
    );
    let blank = dir.path().join("blank.trc");
    synthetic_trc(&blank, 5, str::to_owned, |_, _| true);
    let out = mmm(&["convert", s(&blank), "-o", s(&xml)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("no usable markers"),
        "{}",
        stderr(&out)
    );
    assert!(!xml.exists());
    // An MMM motion without markers, with a fitting flag.
    let mut file = mmm::xml::read(mmm_testdata::fixture("wave.xml")).expect("fixture");
    file.motions[0]
        .sensors
        .retain(|x| !matches!(x, mmm::Sensor::MoCapMarker(_)));
    let bare = dir.path().join("bare.xml");
    let mut bytes = Vec::new();
    mmm::xml::write(&file, &mut bytes, mmm::Format::V2).expect("write");
    std::fs::write(&bare, bytes).expect("write");
    let json = dir.path().join("r.json");
    let out = mmm(&["convert", s(&bare), "-o", s(&xml), "--report", s(&json)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("MoCapMarker"), "{}", stderr(&out));
    assert!(!xml.exists() && !json.exists());
}

#[test]
fn an_mmm_motion_with_markers_is_refitted_on_request() {
    let wave = mmm_testdata::fixture("wave.xml");
    let dir = tempfile::tempdir().expect("tmp");
    let (xml, json) = (dir.path().join("wave.xml"), dir.path().join("r.json"));
    // Without a fitting flag an MMM file is only converted.
    let out = mmm(&["convert", s(&wave), "-o", s(&xml)]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!stderr(&out).contains("fitted"));
    let out = mmm(&["convert", s(&wave), "-o", s(&xml), "--report", s(&json)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let r = report(&json);
    assert_eq!(r["height_m"], 1.75); // from the file's ModelProcessorConfig
    assert_eq!(r["fitted_frames"], 101);
    let original = mmm::xml::read(&wave).expect("fixture");
    let fitted = mmm::xml::read(&xml).expect("valid MMM");
    let (a, b) = (&original.motions[0], &fitted.motions[0]);
    assert!(
        b.kinematic_sensors()
            .next()
            .expect("Kinematic")
            .joints
            .len()
            >= 44
    );
    assert_eq!(
        a.markers().map(|m| m.frames()),
        b.markers().map(|m| m.frames())
    );
    eprintln!("wave refit: RMS mean {} mm", r["rms_mm_mean"]);
}

#[test]
fn kit_bimanual_markers_fit_calibrated_within_12_mm() {
    let Some(path) = mmm_testdata::corpus(CUT) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let flags = ["--motion", "true_1723", "--calibrate"];
    let (xml, r) = fit_ok(dir.path(), &path, &flags);
    assert!(r["rms_mm_mean"].as_f64().expect("rms") <= 12.0, "{r}");
    assert_eq!(r["limit_violations"], 0);
    assert_eq!(r["height_m"], 1.68);
    let file = mmm::xml::read(&xml).expect("valid MMM");
    let input = mmm::xml::read(&path).expect("corpus file");
    assert_eq!(file.motions.len(), input.motions.len());
    let human = file.motion("true_1723").expect("fitted motion");
    assert_eq!(human.mass_kg(), Some(62.0));
    assert_eq!(human.kinematic_sensors().count(), 1);
    assert_eq!(human.markers().expect("markers").frames(), 107);
}

#[test]
fn plug_in_gait_walk_is_fitted_with_the_height_and_mass_it_states() {
    let Some(path) = mmm_testdata::corpus(PIG) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let (_, r) = fit_ok(
        dir.path(),
        &path,
        &["--marker-set", "plug-in-gait", "--calibrate"],
    );
    // 35 markers in the capture; RBAK (weight 0, an asymmetry marker only) is not fitted.
    assert_eq!(r["markers_used"].as_array().map(Vec::len), Some(34));
    assert_eq!(r["markers_not_fitted"], serde_json::json!(["RBAK"]));
    assert!(r["rms_mm_mean"].as_f64().expect("rms") <= 20.0, "{r}");
    assert_eq!(r["limit_violations"], 0);
    // Issue 13: PROCESSING:Height 1505 mm and Bodymass 47.5 kg of the file.
    assert_eq!(r["height_source"], "file");
    assert!(
        (r["height_m"].as_f64().expect("height") - 1.505).abs() < 1e-9,
        "{r}"
    );
    assert_eq!(r["mass_kg"], 47.5);
    assert_eq!(r["mass_source"], "file");
    assert!(r["unknown_labels"].as_array().is_some_and(|u| u.len() > 10));
    // Given values win; without any, the height is estimated from the markers: 1.525 m, the
    // head markers' height (converters/tests/fit_corpus.rs, implied_height_m).
    let (_, r) = fit_ok(
        dir.path(),
        &path,
        &[
            "--marker-set",
            "plug-in-gait",
            "--height",
            "1.6",
            "--mass",
            "50",
        ],
    );
    assert_eq!(
        (&r["height_source"], &r["mass_source"]),
        (&serde_json::json!("given"), &serde_json::json!("given"))
    );
}

#[test]
fn the_height_of_a_static_trial_says_so() {
    let dir = tempfile::tempdir().expect("tmp");
    let (walk, stat) = (dir.path().join("walk.trc"), dir.path().join("static.trc"));
    synthetic_trc(&walk, 20, |n| n.to_string(), |_, _| false);
    synthetic_trc(&stat, 10, |n| n.to_string(), |_, _| false);
    let (_, r) = fit_ok(dir.path(), &walk, &["--calibrate", s(&stat)]);
    assert_eq!(r["height_source"], "static-trial", "{r}");
    assert_eq!(r["mass_source"], "default");
    let (_, r) = fit_ok(
        dir.path(),
        &walk,
        &["--calibrate", s(&stat), "--height", "1.75"],
    );
    assert_eq!(r["height_source"], "given", "{r}");
    let (_, r) = fit_ok(dir.path(), &walk, &[]);
    assert_eq!(r["height_source"], "estimated", "{r}");
}

#[test]
fn plug_in_gait_walk_is_fitted_with_offsets_from_its_static_trial() {
    let (Some(path), Some(stat)) = (
        mmm_testdata::corpus(PIG),
        mmm_testdata::corpus("c3d/pig/PiG_Calibration-FlatFoot-Full.c3d"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let flags = ["--marker-set", "plug-in-gait", "--calibrate", s(&stat)];
    let (_, r) = fit_ok(dir.path(), &path, &flags);
    eprintln!("static-calibrated walk: RMS mean {} mm", r["rms_mm_mean"]);
    assert!(r["rms_mm_mean"].as_f64().expect("rms") <= 20.0, "{r}");
    assert_eq!(r["calibrated"], true);
    assert_eq!(r["limit_violations"], 0);
    let missing = dir.path().join("missing.c3d");
    let out = mmm(&[
        "convert",
        s(&path),
        "-o",
        s(&dir.path().join("x.xml")),
        "--calibrate",
        s(&missing),
    ]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("missing.c3d"), "{}", stderr(&out));
}
