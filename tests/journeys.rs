//! Journeys a user makes across the commands, on real files of `../shared/corpus`: capture → fit
//! → retarget → exports, each output read back by our own reader and converted on. Every step is
//! checked for physical sense, not only for its exit code: the subject upright (head above pelvis
//! above ankles along z), the pelvis at a human height, feet on the floor z = 0; the robot's path
//! along the human's, its feet on the same floor, no joint limit broken.

use std::path::{Path, PathBuf};

mod common;
use common::journey::{
    assert_robot_follows, assert_upright_on_the_floor, human, read, run, stderr,
};
use common::s;

const PIG: &str = "c3d/pig/PiG_Motion-FlatFoot-Full.c3d";
const OPENSIM_WALK: &str =
    "text/opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc";
const OPENSIM_SET: &str = "fit/marker_sets/opensim-gait10dof18musc.toml";
const ROBOTS: [&str; 5] = ["g1", "h1", "atlas_v4", "jvrc1", "armar3"];
/// Every export a motion supports, each read back by our reader.
fn assert_exports_read_back(xml: &Path, dir: &Path, tag: &str) {
    for ext in ["bvh", "trc", "c3d", "mcap"] {
        let out = dir.join(format!("{tag}.{ext}"));
        run(&["convert", s(xml), "-o", s(&out)], &[0]);
        match ext {
            // Our BVH is in metres, which the file cannot say.
            "bvh" => drop(run(&["info", s(&out), "--bvh-unit", "m"], &[0])),
            "mcap" => {}
            _ => drop(run(&["info", s(&out)], &[0])),
        }
    }
    for csv in ["angles", "joint-positions", "virtual-markers"] {
        let out = dir.join(format!("{tag}-{csv}.csv"));
        run(&["convert", s(xml), "-o", s(&out), "--csv", csv], &[0]);
        let text = std::fs::read_to_string(&out).expect("csv");
        assert!(text.lines().count() > 10, "{tag} {csv}");
    }
}

fn corpus(rel: &str) -> Option<PathBuf> {
    mmm_testdata::corpus(rel)
}

/// The PiG walk fitted with the Plug-in Gait set, in a fresh folder (`None`: no corpus here).
fn fitted_pig_walk() -> Option<(tempfile::TempDir, PathBuf)> {
    let pig = corpus(PIG)?;
    let dir = tempfile::tempdir().expect("tmp");
    let walk = dir.path().join("walk.xml");
    let args = [
        "convert",
        s(&pig),
        "-o",
        s(&walk),
        "--marker-set",
        "plug-in-gait",
    ];
    run(&args, &[0]);
    Some((dir, walk))
}

#[test]
fn a_vicon_walk_is_fitted_retargeted_to_every_robot_and_exported() {
    let Some((dir, walk)) = fitted_pig_walk() else {
        return;
    };
    run(&["validate", s(&walk)], &[0]);
    let path = assert_upright_on_the_floor(&walk);
    // The subject walks about 3.5 m along +x.
    assert!(path[path.len() - 1][0] - path[0][0] > 3000.0);
    assert_exports_read_back(&walk, dir.path(), "walk");
    for robot in ROBOTS {
        let (xml, report) = (
            dir.path().join(format!("{robot}.xml")),
            dir.path().join(format!("{robot}.json")),
        );
        let args = ["retarget", s(&walk), "--robot", robot, "-o", s(&xml)];
        run(&[&args[..], &["--report", s(&report)]].concat(), &[0]);
        run(&["validate", s(&xml)], &[0]);
        assert_robot_follows(robot, &xml, &report, &path);
        assert_exports_read_back(&xml, dir.path(), robot);
        let csv = dir.path().join(format!("{robot}.csv"));
        run(
            &["retarget", s(&walk), "--robot", robot, "-o", s(&csv)],
            &[0],
        );
        let text = std::fs::read_to_string(&csv).expect("csv");
        let header = text.lines().next().expect("header");
        let floating = robot != "armar3" || header.contains("root_x");
        assert!(header.starts_with("time,"), "{header}");
        if floating {
            assert!(
                header.starts_with("time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz,"),
                "{header}"
            );
        }
    }
}

#[test]
fn an_opensim_trc_is_read_y_up_and_its_export_reads_back() {
    let Some(trc) = corpus(OPENSIM_WALK) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let walk = dir.path().join("os.xml");
    run(
        &[
            "convert",
            s(&trc),
            "-o",
            s(&walk),
            "--marker-set",
            OPENSIM_SET,
        ],
        &[0],
    );
    assert_upright_on_the_floor(&walk);
    // Our own TRC export (y up, OpenSim's frame) and C3D export read back and fit the same way.
    for ext in ["trc", "c3d"] {
        let exported = dir.path().join(format!("markers.{ext}"));
        run(&["convert", s(&walk), "-o", s(&exported)], &[0]);
        let again = dir.path().join(format!("again-{ext}.xml"));
        run(
            &[
                "convert",
                s(&exported),
                "-o",
                s(&again),
                "--marker-set",
                OPENSIM_SET,
            ],
            &[0],
        );
        assert_upright_on_the_floor(&again);
        let (a, b) = (read(&walk), read(&again));
        let (a, b) = (
            human(&a).markers().expect("m"),
            human(&b).markers().expect("m"),
        );
        for (p, q) in a.positions_mm.iter().zip(&b.positions_mm) {
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() <= 1e-6 * p[k].abs().max(1.0), "{ext}");
            }
        }
    }
    let g1 = dir.path().join("g1.xml");
    let report = dir.path().join("g1.json");
    // The subject walks in a frame that moves with it: its standing heel (75 mm up) moves at
    // 1.1 m/s in the TRC itself, so no foot stands still on the floor; the feet are not pinned,
    // which is a `data_dropped` warning (exit 3).
    let out = run(
        &[
            "retarget",
            s(&walk),
            "--robot",
            "g1",
            "-o",
            s(&g1),
            "--report",
            s(&report),
        ],
        &[3],
    );
    assert!(
        stderr(&out).contains("warning[data_dropped]"),
        "{}",
        stderr(&out)
    );
    let file = read(&g1);
    let pose = file.motions[0].model_pose().expect("floating base");
    assert!(
        pose.root_position_mm.iter().all(|p| p[2] > 500.0),
        "G1 under the floor"
    );
}

#[test]
fn a_wrong_up_axis_given_is_a_warning() {
    let Some(trc) = corpus(OPENSIM_WALK) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("lying.xml");
    let args = [
        "convert",
        s(&trc),
        "-o",
        s(&out),
        "--marker-set",
        OPENSIM_SET,
    ];
    let result = run(&[&args[..], &["--up", "z"]].concat(), &[3]);
    assert!(
        stderr(&result).contains("warning[contradicted]:"),
        "{}",
        stderr(&result)
    );
    // Given rightly, no warning.
    run(&[&args[..], &["--up", "y"]].concat(), &[0]);
}

#[test]
fn qualisys_and_bvh_captures_come_out_z_up() {
    let (Some(tsv), Some(bvh)) = (
        corpus("text/reiv27-biomechanics/data/Measurement1.tsv"),
        corpus("bvh/pybvh__cmu_12_01_walk.bvh"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    for input in [&tsv, &bvh] {
        let xml = dir.path().join("markers.xml");
        run(
            &[
                "convert",
                s(input),
                "-o",
                s(&xml),
                "--markers-only",
                "--bvh-unit",
                "in",
            ],
            &[0],
        );
        run(&["validate", s(&xml)], &[0]);
        let file = read(&xml);
        let m = file.motions[0].markers().expect("markers");
        let up = mmm_converters::axes::detect(&mmm_converters::MarkerMotion::from_marker_sensor(
            m, None,
        ));
        assert_eq!(up, Some(mmm_converters::axes::Up::Z), "{}", input.display());
    }
}

#[test]
fn duplicate_capture_labels_get_unique_names_and_valid_outputs() {
    let files = [
        "c3d/c3d.org/sample_00/Motion_Analysis_Corporation/Walk1.c3d",
        "c3d/c3d.org/sample_00/Motion_Analysis_Corporation/Sample_Jump2.c3d",
        "c3d/c3d.org/sample_06/MACsample.c3d",
    ];
    let dir = tempfile::tempdir().expect("tmp");
    for rel in files {
        let Some(c3d) = corpus(rel) else { return };
        let xml = dir.path().join("dup.xml");
        // MACsample's header and POINT:SCALE disagree: a scale_conflict warning, exit 3.
        let out = run(
            &["convert", s(&c3d), "-o", s(&xml), "--markers-only"],
            &[0, 3],
        );
        assert!(stderr(&out).contains("renamed"), "{rel}: {}", stderr(&out));
        run(&["validate", s(&xml)], &[0]);
        let page = dir.path().join("dup.html");
        run(&["view", s(&xml), "-o", s(&page)], &[0]);
        let file = read(&xml);
        let labels: Vec<&str> = file
            .motions
            .iter()
            .flat_map(|m| m.markers().map(|s| s.labels.iter().map(String::as_str)))
            .flatten()
            .collect();
        assert!(labels.iter().any(|l| l.contains('#')), "{rel}: {labels:?}");
    }
}

#[test]
fn a_robot_motion_whose_model_is_missing_is_a_clear_error() {
    let Some((dir, walk)) = fitted_pig_walk() else {
        return;
    };
    let g1 = dir.path().join("g1.xml");
    run(&["retarget", s(&walk), "--robot", "g1", "-o", s(&g1)], &[0]);
    let text = std::fs::read_to_string(&g1).expect("xml");
    let moved = dir.path().join("lost.xml");
    let model = read(&g1).motions[0].model.clone().expect("model").path;
    std::fs::write(&moved, text.replace(&model, "no_such_robot.urdf")).expect("write");
    let out = run(
        &["convert", s(&moved), "-o", s(&dir.path().join("lost.bvh"))],
        &[1],
    );
    assert!(stderr(&out).contains("not found"), "{}", stderr(&out));
    assert!(!dir.path().join("lost.bvh").exists());
}

#[test]
fn output_extensions_a_command_cannot_write_are_usage_errors() {
    let dir = tempfile::tempdir().expect("tmp");
    let wave = Path::new("tests/fixtures/wave.xml");
    let out = run(
        &[
            "retarget",
            s(wave),
            "--robot",
            "g1",
            "-o",
            s(&dir.path().join("g1.bvh")),
        ],
        &[2],
    );
    assert!(stderr(&out).contains(".xml"), "{}", stderr(&out));
    let db = dir.path().join("db.mmmdb");
    let recv = dir.path().join("recv.csv");
    let out = run(
        &["handover", "synthesize", s(&db), s(wave), "-o", s(&recv)],
        &[2],
    );
    assert!(stderr(&out).contains(".xml"), "{}", stderr(&out));
    assert!(!recv.exists());
}

#[test]
fn every_corpus_capture_written_as_mmm_validates_and_converts_on() {
    let (Some(c3d), Some(text)) = (corpus("c3d"), corpus("text")) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out");
    // Malformed corpus files fail (exit 1); every file that is written must be valid.
    run(
        &[
            "batch",
            "convert",
            s(&c3d),
            s(&text),
            "-o",
            s(&out),
            "--markers-only",
            "--quiet",
        ],
        &[0, 1, 3],
    );
    let mut written = Vec::new();
    let mut stack = vec![out];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).expect("dir").flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "xml") {
                written.push(p);
            }
        }
    }
    assert!(written.len() >= 60, "only {} outputs", written.len());
    let args: Vec<&str> = std::iter::once("validate")
        .chain(written.iter().map(|p| s(p)))
        .collect();
    run(&args, &[0]);
    for xml in written.iter().step_by(7) {
        let csv = xml.with_extension("csv");
        let has_markers = read(xml).motions.iter().any(|m| m.markers().is_some());
        if has_markers {
            run(
                &["convert", s(xml), "-o", s(&csv), "--csv", "markers"],
                &[0],
            );
            run(
                &["convert", s(xml), "-o", s(&xml.with_extension("trc"))],
                &[0],
            );
        }
    }
}

/// The files of a folder with this extension, sorted.
fn files_with(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("dir")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    out.sort();
    out
}

#[test]
fn what_the_demo_writes_is_read_back_and_converts_on() {
    let dir = tempfile::tempdir().expect("tmp");
    run(&["demo", "-o", s(dir.path())], &[0, 3]);
    let motions = files_with(dir.path(), "xml");
    assert!(motions.len() >= 4, "{motions:?}");
    let args: Vec<&str> = std::iter::once("validate")
        .chain(motions.iter().map(|p| s(p)))
        .collect();
    run(&args, &[0]);
    for xml in &motions {
        let stem = xml
            .file_stem()
            .expect("stem")
            .to_string_lossy()
            .into_owned();
        let out = dir.path().join("again");
        std::fs::create_dir_all(&out).expect("dir");
        for ext in ["bvh", "trc", "mcap"] {
            let target = out.join(format!("{stem}.{ext}"));
            run(&["convert", s(xml), "-o", s(&target)], &[0]);
        }
        let csv = out.join(format!("{stem}.csv"));
        run(&["convert", s(xml), "-o", s(&csv), "--csv", "angles"], &[0]);
    }
    for file in files_with(dir.path(), "bvh") {
        run(&["info", s(&file), "--bvh-unit", "m"], &[0]);
    }
    for file in files_with(dir.path(), "trc") {
        run(&["info", s(&file)], &[0]);
    }
}

#[test]
fn a_synthesised_receiver_validates_and_converts_on() {
    let Some(kth) = corpus("handover/kth_stl_handovers") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let db = dir.path().join("kth.mmmdb");
    let train: Vec<PathBuf> = files_with(&kth.join("learning_data"), "csv")
        .into_iter()
        .take(40)
        .collect();
    let mut args = vec!["handover", "build", "-o", s(&db), "--passer", "giver"];
    args.extend(["--receiver", "taker"]);
    args.extend(train.iter().map(|p| s(p)));
    run(&args, &[0]);
    let observed = &files_with(&kth.join("validation_data"), "csv")[0];
    let receiver = dir.path().join("taker.xml");
    let report = dir.path().join("report.json");
    run(
        &[
            "handover",
            "synthesize",
            s(&db),
            s(observed),
            "-o",
            s(&receiver),
            "--report",
            s(&report),
        ],
        &[0],
    );
    run(&["validate", s(&receiver)], &[0]);
    run(&["info", s(&receiver)], &[0]);
    let csv = dir.path().join("taker.csv");
    run(
        &["convert", s(&receiver), "-o", s(&csv), "--csv", "markers"],
        &[0],
    );
    let trc = dir.path().join("taker.trc");
    run(&["convert", s(&receiver), "-o", s(&trc)], &[0]);
    run(&["info", s(&trc)], &[0]);
}

#[test]
fn a_robot_motion_of_a_user_model_beside_it_exports() {
    let dir = tempfile::tempdir().expect("tmp");
    let root = mmm_testdata::workspace_root();
    let urdf = dir.path().join("my_g1.urdf");
    std::fs::copy(root.join("robots/models/g1/g1_29dof_rev_1_0.urdf"), &urdf).expect("copy");
    let profile = root.join("robots/models/g1/profile.toml");
    let wave = mmm_testdata::fixture("wave.xml");
    let robot_motion = dir.path().join("mine.xml");
    run(
        &[
            "retarget",
            s(&wave),
            "--robot",
            s(&urdf),
            "--profile",
            s(&profile),
            "-o",
            s(&robot_motion),
        ],
        // The g1 profile names robot `g1`: a warning for the user's copy.
        &[3],
    );
    run(&["validate", s(&robot_motion)], &[0]);
    assert_exports_read_back(&robot_motion, dir.path(), "mine");
}

#[test]
fn what_mmm_cannot_hold_is_a_note_and_exit_0() {
    let (Some(pig), Some(kth)) = (
        corpus(PIG),
        corpus("handover/kth_stl_handovers/learning_data"),
    ) else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let (xml, report) = (dir.path().join("w.xml"), dir.path().join("r.json"));
    let args = [
        "convert",
        s(&pig),
        "-o",
        s(&xml),
        "--marker-set",
        "plug-in-gait",
    ];
    let out = run(&[&args[..], &["--report", s(&report)]].concat(), &[0]);
    assert!(
        stderr(&out).contains("note: 38 analog channels"),
        "{}",
        stderr(&out)
    );
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).expect("report")).expect("json");
    assert_eq!(r["notes"].as_array().map(Vec::len), Some(1), "{r}");
    assert_eq!(r["warnings"], serde_json::json!({}), "{r}");
    // The KTH clips' padded rows are trimmed with a note.
    let clip = &files_with(&kth, "csv")[0];
    let out = run(&["info", s(clip)], &[0]);
    assert!(stderr(&out).contains("rows trimmed"), "{}", stderr(&out));
}
