//! `mmm keypoints`: HMM common key points of several demonstrations, end to end — the output
//! validates, the report's likelihoods and Viterbi paths equal hmmlearn's (`tools/hmm_peer.py`),
//! the generalised motion is closer to a held-back demonstration than the training
//! demonstrations are (KTH handovers, Plug-in Gait strides), and bad input gives an error or a
//! typed warning (exit 3), never a panic.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use mmm::{MotionFile, Sensor};
use mmm_primitives::keypoints::time_normalised_rms;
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

/// The report's channel names.
fn report_channels(report: &Value) -> Vec<String> {
    report["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap().to_owned())
        .collect()
}

/// `(times, frames × channels)` of a file's motion (`motion` or the first) on `channels`: joint
/// names, or `<marker>_x|_y|_z` of recorded markers.
fn channel_samples(path: &Path, motion: Option<&str>, channels: &[String]) -> (Vec<f64>, Vec<f64>) {
    let file = read(path);
    let m = match motion {
        Some(name) => file.motion(name).unwrap(),
        None => &file.motions[0],
    };
    if let Some(markers) = m.markers().filter(|_| channels[0].ends_with("_x")) {
        let mut values = Vec::new();
        for f in 0..markers.frames() {
            for c in channels.chunks(3) {
                let label = c[0].trim_end_matches("_x");
                let i = mmm_fit::marker_set::label_column(&markers.labels, label).unwrap();
                values.extend(markers.position_mm(f, i).unwrap());
            }
        }
        return (markers.timesteps_s.clone(), values);
    }
    let trajectory = m.joint_trajectory();
    let columns: Vec<usize> = channels
        .iter()
        .map(|j| trajectory.joint_index(j).unwrap())
        .collect();
    let values = (0..trajectory.frames())
        .flat_map(|f| columns.iter().map(move |&c| (f, c)))
        .map(|(f, c)| trajectory.frame(f)[c])
        .collect();
    (trajectory.timesteps_s, values)
}

/// Leave each demonstration out in turn, learn from the others, and measure the time-normalised
/// RMS distance of the held-back demonstration to the generalised motion and to each training
/// demonstration. Returns the means over the folds: (generalised, average training demonstration).
fn leave_one_out(demos: &[PathBuf], args: &[&str], motion: Option<&str>, dir: &Path) -> (f64, f64) {
    let (mut generalised_sum, mut training_sum) = (0.0, 0.0);
    for k in 0..demos.len() {
        let training: Vec<PathBuf> = demos
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, p)| p.clone())
            .collect();
        let out = dir.join(format!("generalised_{k}.xml"));
        let report = keypoints(&training, &out, args, &[0, 3]);
        let channels = report_channels(&report);
        let n = channels.len();
        let held = channel_samples(&demos[k], motion, &channels);
        let g = channel_samples(&out, None, &channels);
        let to_generalised = time_normalised_rms((&g.0, &g.1), (&held.0, &held.1), n, 100);
        let to_training: Vec<f64> = training
            .iter()
            .map(|p| {
                let t = channel_samples(p, motion, &channels);
                time_normalised_rms((&t.0, &t.1), (&held.0, &held.1), n, 100)
            })
            .collect();
        let mean_training = to_training.iter().sum::<f64>() / to_training.len() as f64;
        println!(
            "held back {}: generalised {to_generalised:.4}, training demonstrations {mean_training:.4} \
             (common key points {})",
            demos[k].file_name().unwrap().to_string_lossy(),
            report["common_key_points"].as_array().unwrap().len()
        );
        generalised_sum += to_generalised;
        training_sum += mean_training;
    }
    let n = demos.len() as f64;
    (generalised_sum / n, training_sum / n)
}

/// KTH handovers of one pair (P2, session 1): the receiver's (taker's) right hand marker.
#[test]
fn handover_receiver_hand_generalises_over_trials() {
    let Some(kth) = mmm_testdata::corpus("handover/kth_stl_handovers/learning_data") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut csvs: Vec<PathBuf> = std::fs::read_dir(&kth)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("P2_S1_")
        })
        .collect();
    csvs.sort();
    let demos: Vec<PathBuf> = csvs
        .iter()
        .take(10)
        .map(|csv| {
            let xml = dir
                .path()
                .join(csv.file_name().unwrap())
                .with_extension("xml");
            run(&["convert", s(csv), "-o", s(&xml), "--markers-only"], &[0]);
            xml
        })
        .collect();
    let args = ["--motion", "taker", "--markers", "RHand"];
    let report = keypoints(&demos, &dir.path().join("all.xml"), &args, &[0]);
    run(&["validate", s(&dir.path().join("all.xml"))], &[0]);
    assert_hmmlearn_agrees(&dir.path().join("all.json"));
    assert!(!report["common_key_points"].as_array().unwrap().is_empty());
    let (generalised, training) = leave_one_out(&demos, &args, Some("taker"), dir.path());
    println!(
        "KTH P2_S1 taker RHand, {} trials, leave-one-out: generalised {generalised:.1} mm, \
         average training trial {training:.1} mm",
        demos.len()
    );
    assert!(generalised < training, "{generalised} vs {training}");
}

/// The strides of the Plug-in Gait walk (right foot strike to right foot strike), fitted.
#[test]
fn walk_strides_generalise() {
    let Some(c3d) = mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let fitted = dir.path().join("walk.xml");
    run(
        &[
            "convert",
            s(&c3d),
            "-o",
            s(&fitted),
            "--marker-set",
            "plug-in-gait",
        ],
        &[0],
    );
    let file = read(&fitted);
    let human = common::journey::human(&file);
    let strikes: Vec<f64> = human
        .events()
        .unwrap()
        .events
        .iter()
        .filter(|e| e.label == "Foot Strike" && e.context == "Right")
        .map(|e| e.time_s)
        .collect();
    assert!(strikes.len() >= 4, "{strikes:?}");
    let demos: Vec<PathBuf> = strikes
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let path = dir.path().join(format!("stride_{i}.xml"));
            write(&path, &stride(&file, human, w[0], w[1]));
            path
        })
        .collect();
    assert_hmmlearn_agrees(&{
        let out = dir.path().join("all.xml");
        keypoints(&demos, &out, &[], &[0]);
        run(&["validate", s(&out)], &[0]);
        out.with_extension("json")
    });
    let (generalised, training) = leave_one_out(&demos, &[], None, dir.path());
    println!(
        "Plug-in Gait walk, {} strides, leave-one-out: generalised {generalised:.4} rad, \
         average training stride {training:.4} rad",
        demos.len()
    );
    assert!(generalised < training, "{generalised} vs {training}");
}

/// The joint angles of `human` from `from_s` to `to_s`, as a motion starting at 0 s.
fn stride(file: &MotionFile, human: &mmm::Motion, from_s: f64, to_s: f64) -> MotionFile {
    let k = human.kinematic_sensors().next().unwrap();
    let n = k.joints.len();
    let frames: Vec<usize> = (0..k.frames())
        .filter(|&f| k.timesteps_s[f] >= from_s - 1e-9 && k.timesteps_s[f] <= to_s + 1e-9)
        .collect();
    let sensor = mmm::KinematicSensor {
        info: k.info.clone(),
        joints: k.joints.clone(),
        timesteps_s: frames.iter().map(|&f| k.timesteps_s[f] - from_s).collect(),
        positions: frames
            .iter()
            .flat_map(|&f| k.positions[f * n..(f + 1) * n].to_vec())
            .collect(),
        ..Default::default()
    };
    MotionFile {
        format: file.format,
        motions: vec![mmm::Motion {
            name: human.name.clone(),
            model: human.model.clone(),
            sensors: vec![Sensor::Kinematic(sensor)],
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// The KIT bimanual motions: the recorded subject of a cut (`true_1723`) and the motion a
/// generator made for it (`pred_1723`), 10 Hz, as two demonstrations; and the KIT legacy motion
/// with them (a different action: the common key points are still computed, the joints all
/// three have). The generalised motion lies between the two cut motions: closer to each than
/// they are to each other.
#[test]
fn kit_motions_generalise_and_match_hmmlearn() {
    let Some(cut) = mmm_testdata::corpus(
        "mmm/mmm2_bimanual/Cut_files_motions_3021_Cut1_c_0_05cm_03__0000000000.xml",
    ) else {
        return;
    };
    let legacy = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let file = read(&cut);
    let demos: Vec<PathBuf> = ["true_1723", "pred_1723"]
        .iter()
        .map(|name| {
            let motion = file.motion(name).unwrap().clone();
            let path = dir.path().join(format!("{name}.xml"));
            let one = MotionFile {
                format: file.format,
                motions: vec![motion],
                ..Default::default()
            };
            write(&path, &one);
            path
        })
        .collect();
    let out = dir.path().join("cut.xml");
    let report = keypoints(&demos, &out, &[], &[0, 3]);
    run(&["validate", s(&out)], &[0]);
    assert_hmmlearn_agrees(&out.with_extension("json"));
    let channels = report_channels(&report);
    let n = channels.len();
    let [a, b] = [&demos[0], &demos[1]].map(|p| channel_samples(p, None, &channels));
    let g = channel_samples(&out, None, &channels);
    let between = time_normalised_rms((&a.0, &a.1), (&b.0, &b.1), n, 100);
    let to_a = time_normalised_rms((&g.0, &g.1), (&a.0, &a.1), n, 100);
    let to_b = time_normalised_rms((&g.0, &g.1), (&b.0, &b.1), n, 100);
    println!(
        "KIT cut: recorded vs generated {between:.4} rad; generalised to recorded {to_a:.4}, \
         to generated {to_b:.4} rad ({} common key points)",
        report["common_key_points"].as_array().unwrap().len()
    );
    assert!(to_a < between && to_b < between);
    let mixed = dir.path().join("mixed.xml");
    let mut all = demos.clone();
    all.push(legacy);
    keypoints(&all, &mixed, &[], &[0, 3]);
    run(&["validate", s(&mixed)], &[0]);
    assert_hmmlearn_agrees(&mixed.with_extension("json"));
}
