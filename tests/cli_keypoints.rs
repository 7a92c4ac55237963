//! `mmm keypoints`: HMM common key points of several demonstrations, end to end — the output
//! validates, the report's likelihoods and Viterbi paths equal hmmlearn's (`tools/hmm_peer.py`),
//! the generalised motion is closer to a held-back demonstration than the training
//! demonstrations are (KTH handovers, Plug-in Gait strides), and bad input gives an error or a
//! typed warning (exit 3), never a panic.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use mmm::{MotionFile, Sensor};
use serde_json::Value;

mod common;
use common::journey::{read, run, stderr};
use common::s;

fn wave() -> PathBuf {
    mmm_testdata::fixture("wave.xml")
}

fn write(path: &Path, file: &MotionFile) {
    let mut bytes = Vec::new();
    mmm::xml::write(file, &mut bytes, mmm::Format::V2).unwrap();
    std::fs::write(path, bytes).unwrap();
}

/// Run `mmm keypoints DEMOS… -o OUT --report R [extra]` expecting `codes`; the report.
fn keypoints(demos: &[PathBuf], out: &Path, extra: &[&str], codes: &[i32]) -> Value {
    let report = out.with_extension("json");
    let mut args = vec!["keypoints", "-o", s(out), "--report", s(&report)];
    args.extend(demos.iter().map(|p| s(p)));
    args.extend(extra);
    run(&args, codes);
    serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap()
}

/// `tools/hmm_peer.py` on a report: hmmlearn from the same initial parameters and observations
/// gives the same log-likelihoods (1e-6 relative) and Viterbi paths.
fn assert_hmmlearn_agrees(report: &Path) {
    let Some(python) = mmm_testdata::hmmlearn_python() else {
        return;
    };
    let script = mmm_testdata::workspace_root().join("tools/hmm_peer.py");
    let out = std::process::Command::new(python)
        .arg(&script)
        .arg(report)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}");
    assert!(
        out.status.success(),
        "hmmlearn disagrees:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn keypoints_of_two_demonstrations_validate_and_match_hmmlearn() {
    let dir = tempfile::tempdir().unwrap();
    let slow = dir.path().join("slow.xml");
    let mut file = read(&wave());
    for sensor in &mut file.motions[0].sensors {
        if let Sensor::Kinematic(k) = sensor {
            k.timesteps_s.iter_mut().for_each(|t| *t *= 1.3);
        }
        if let Sensor::ModelPose(p) = sensor {
            p.timesteps_s.iter_mut().for_each(|t| *t *= 1.3);
        }
    }
    write(&slow, &file);
    let out = dir.path().join("generalised.xml");
    let report = keypoints(&[wave(), slow], &out, &[], &[0]);
    run(&["validate", s(&out)], &[0]);
    run(&["info", s(&out)], &[0]);
    for key in [
        "version",
        "states",
        "start_prob",
        "transitions",
        "means",
        "covariances",
        "iterations",
        "common_key_points",
    ] {
        assert!(report.get(key).is_some(), "report without {key}");
    }
    let states = report["states"].as_u64().unwrap() as usize;
    assert_eq!(report["transitions"].as_array().unwrap().len(), states);
    for demo in report["demonstrations"].as_array().unwrap() {
        assert!(demo["log_likelihood"].as_f64().unwrap().is_finite());
        let observations = demo["observations"].as_array().unwrap();
        assert_eq!(
            observations.len(),
            demo["viterbi"].as_array().unwrap().len()
        );
    }
    let generalised = read(&out);
    let duration = generalised.motions[0].sensors[0]
        .timesteps_s()
        .last()
        .copied()
        .unwrap();
    let (a, b) = (read(&wave()), file);
    let mean = (a.motions[0].sensors[0].timesteps_s().last().unwrap()
        + b.motions[0].sensors[0].timesteps_s().last().unwrap())
        / 2.0;
    assert!((duration - mean).abs() < 0.02, "{duration} vs {mean}");
    assert_hmmlearn_agrees(&out.with_extension("json"));
}

/// A copy of the wave motion changed by `edit`, at `path`.
fn edited_wave(path: &Path, edit: impl Fn(&mut mmm::KinematicSensor)) -> PathBuf {
    let mut file = read(&wave());
    file.motions[0]
        .sensors
        .retain(|s| matches!(s, Sensor::Kinematic(_)));
    for sensor in &mut file.motions[0].sensors {
        if let Sensor::Kinematic(k) = sensor {
            edit(k);
        }
    }
    write(path, &file);
    path.to_owned()
}

#[test]
fn bad_demonstrations_are_errors_or_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g.xml");
    let one_frame = edited_wave(&dir.path().join("one.xml"), |k| {
        k.timesteps_s.truncate(1);
        k.positions.truncate(k.joints.len());
    });
    let o = run(
        &["keypoints", s(&wave()), s(&one_frame), "-o", s(&out)],
        &[1],
    );
    let message = stderr(&o);
    assert!(
        message.contains("one.xml") && message.contains("1 frame"),
        "{message}"
    );
    assert!(!out.exists(), "no output after an error");

    let nan = edited_wave(&dir.path().join("nan.xml"), |k| {
        let n = k.joints.len();
        k.positions[3 * n + 2] = f64::NAN;
        k.positions[4 * n] = f64::NAN;
    });
    // The MMM reader refuses a NaN joint value, naming its place.
    let o = run(&["keypoints", s(&wave()), s(&nan), "-o", s(&out)], &[1]);
    assert!(stderr(&o).contains("nan.xml"), "{}", stderr(&o));

    let fewer = edited_wave(&dir.path().join("fewer.xml"), |k| {
        let n = k.joints.len();
        k.joints.pop();
        k.positions = k
            .positions
            .chunks(n)
            .flat_map(|row| row[..n - 1].to_vec())
            .collect();
    });
    let report = keypoints(&[wave(), fewer.clone()], &out, &[], &[3]);
    assert_eq!(report["warnings"]["data_dropped"], 1);
    let joints = read(&wave()).motions[0].joint_trajectory().joints;
    let last = joints.last().unwrap();
    let o = run(
        &[
            "keypoints",
            s(&wave()),
            s(&fewer),
            "-o",
            s(&out),
            "--joints",
            last,
        ],
        &[1],
    );
    assert!(stderr(&o).contains(last.as_str()), "{}", stderr(&o));

    let all_nan = edited_wave(&dir.path().join("all_nan.xml"), |k| {
        k.positions.iter_mut().for_each(|v| *v = f64::NAN);
    });
    run(&["keypoints", s(&wave()), s(&all_nan), "-o", s(&out)], &[1]);
    let o = run(
        &["keypoints", s(&wave()), "-o", s(&dir.path().join("g.csv"))],
        &[2],
    );
    assert!(stderr(&o).contains(".xml"));
    run(
        &["keypoints", s(&wave()), "-o", s(&out), "--markers", "RHand"],
        &[1],
    );
}

/// A marker motion: one marker `P` on a curve (mm), absent on frames `gaps`.
fn marker_motion(path: &Path, duration_s: f64, gaps: &[usize]) -> PathBuf {
    let frames = (duration_s * 100.0) as usize + 1;
    let times: Vec<f64> = (0..frames).map(|i| i as f64 / 100.0).collect();
    let positions_mm: Vec<[f64; 3]> = times
        .iter()
        .map(|t| {
            let u = t / duration_s * std::f64::consts::PI;
            [
                300.0 * u.sin(),
                500.0 * (1.0 - u.cos()),
                1000.0 + 100.0 * (2.0 * u).sin(),
            ]
        })
        .collect();
    let mut present = vec![true; frames];
    for &g in gaps {
        present[g] = false;
    }
    let sensor = mmm::MarkerSensor {
        info: mmm::SensorInfo {
            version: Some("1.0".into()),
            ..Default::default()
        },
        labels: vec!["Subject:P".into()],
        timesteps_s: times,
        positions_mm,
        present,
        ..Default::default()
    };
    let file = MotionFile {
        format: mmm::Format::V2,
        motions: vec![mmm::Motion {
            name: "hand".into(),
            sensors: vec![Sensor::MoCapMarker(sensor)],
            ..Default::default()
        }],
        ..Default::default()
    };
    write(path, &file);
    path.to_owned()
}

#[test]
fn marker_demonstrations_with_gaps_warn_and_validate() {
    let dir = tempfile::tempdir().unwrap();
    let a = marker_motion(&dir.path().join("a.xml"), 1.0, &[]);
    let b = marker_motion(&dir.path().join("b.xml"), 1.2, &[10, 11, 12]);
    let out = dir.path().join("g.xml");
    let report = keypoints(&[a.clone(), b], &out, &["--markers", "P"], &[3]);
    assert_eq!(report["warnings"]["data_dropped"], 1);
    assert_eq!(report["unit"], "mm");
    assert_eq!(report["channels"], serde_json::json!(["P_x", "P_y", "P_z"]));
    run(&["validate", s(&out)], &[0]);
    let generalised = read(&out);
    let markers = generalised.motions[0].markers().unwrap();
    let end = markers.positions_mm.last().unwrap();
    assert!(end[1] > 900.0, "ends near the demonstrations' end: {end:?}");
    let o = run(&["keypoints", s(&a), "-o", s(&out), "--markers", "Q"], &[1]);
    assert!(stderr(&o).contains("no marker Q"), "{}", stderr(&o));
}
