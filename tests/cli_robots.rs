//! End-to-end tests of `mmm robots`, `mmm robots fk` and `mmm retarget`.

use std::path::Path;

mod common;
use common::{json, mmm, s};

/// The contact fields, after `joint_term_mean`, for robots with feet (not ARMAR-III).
const CONTACT_FIELDS: [&str; 4] = [
    "foot_skate_mm_per_s",
    "ground_penetration_mm_max",
    "float_mm_max",
    "contact_share",
];

const REPORT_FIELDS: [&str; 9] = [
    "robot",
    "frames",
    "dofs",
    "limit_violations",
    "velocity_limit_violations",
    "tcp_error_mm_mean",
    "tcp_error_mm_p95",
    "joint_term_mean",
    "frames_per_second",
];

fn fixture_motion() -> std::path::PathBuf {
    mmm_testdata::fixture("wave.xml")
}

#[test]
fn robots_lists_the_shipped_models_with_dof_and_licence() {
    let out = mmm(&["robots"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for (name, dof, licence) in [
        ("g1", "29", "BSD-3-Clause"),
        ("h1", "19", "BSD-3-Clause"),
        ("atlas_v4", "30", "MIT"),
        ("jvrc1", "34", "Apache-2.0"),
        ("armar3", "53", "LGPL-2.1"),
    ] {
        let line = text
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("{name} missing:\n{text}"));
        assert!(line.contains(dof) && line.contains(licence), "{line}");
    }
}

/// `mmm robots fk` on the first configuration of a pinocchio reference file.
fn fk_matches_oracle(oracle: &str, robot: &Path, mimic: &str) {
    let Some(path) = mmm_testdata::oracle(&format!("urdf/{oracle}")) else {
        return;
    };
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("oracle")).expect("json");
    let first = &doc["results"][0];
    let dir = tempfile::tempdir().expect("tmp");
    let q = dir.path().join("q.json");
    std::fs::write(&q, first["q"].to_string()).expect("write q");
    let out = mmm(&[
        "robots",
        "fk",
        s(robot),
        "--config",
        s(&q),
        "--mimic",
        mimic,
    ]);
    // Enforced mimics ignore the values the reference gives for mimic joints (exit 3 warns).
    assert!(
        matches!(out.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fk: serde_json::Value = serde_json::from_slice(&out.stdout).expect("fk json");
    for (frame, pose) in first["frames"].as_object().expect("frames") {
        let ours = &fk["frames"][frame];
        for k in 0..3 {
            let d = (ours["p"][k].as_f64().expect("p") - pose["p"][k].as_f64().expect("p")).abs();
            assert!(d < 1e-9, "{oracle} {frame}: |Δp| = {d}");
            for c in 0..3 {
                let d = (ours["R"][k][c].as_f64().expect("R")
                    - pose["R"][k][c].as_f64().expect("R"))
                .abs();
                assert!(d < 1e-9, "{oracle} {frame}: |ΔR| = {d}");
            }
        }
    }
}

#[test]
fn fk_of_the_cli_matches_pinocchio_for_g1_and_nao() {
    if let Some(g1) = mmm_testdata::corpus("urdf/g1_29dof_rev_1_0.urdf") {
        fk_matches_oracle("g1_29dof_rev_1_0.json", &g1, "independent");
    }
    if let Some(nao) = mmm_testdata::corpus("urdf/nao_V33.urdf") {
        fk_matches_oracle("nao_V33_mimic.json", &nao, "enforce");
    }
}

#[test]
fn fk_of_a_shipped_robot_by_name_gives_every_link() {
    let dir = tempfile::tempdir().expect("tmp");
    let q = dir.path().join("q.json");
    std::fs::write(&q, r#"{"left_elbow_joint": 0.5}"#).expect("write");
    let doc = json(&mmm(&["robots", "fk", "g1", "--config", s(&q)]));
    let frames = doc["frames"].as_object().expect("frames");
    assert!(frames.contains_key("pelvis") && frames.contains_key("left_wrist_yaw_link"));
    assert_eq!(frames["pelvis"]["p"], serde_json::json!([0.0, 0.0, 0.0]));
    std::fs::write(&q, r#"{"no_such_joint": 0.5}"#).expect("write");
    let out = mmm(&["robots", "fk", "g1", "--config", s(&q)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_joint"));
}

#[test]
fn fk_outside_the_limits_is_computed_with_a_warning() {
    let dir = tempfile::tempdir().expect("tmp");
    let q = dir.path().join("q.json");
    // The G1 knee bends from -0.087 to 2.88 rad.
    std::fs::write(&q, r#"{"left_knee_joint": 3.5}"#).expect("write");
    let out = mmm(&["robots", "fk", "g1", "--config", s(&q)]);
    assert_eq!(out.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&out.stderr).contains("left_knee_joint"));
    assert!(serde_json::from_slice::<serde_json::Value>(&out.stdout).is_ok());
}

#[test]
fn malformed_urdf_is_a_clear_error() {
    let Some(bad) = mmm_testdata::corpus("urdf/pybullet_humanoid_malformed.urdf") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let q = dir.path().join("q.json");
    std::fs::write(&q, "{}").expect("write");
    let out = mmm(&["robots", "fk", s(&bad), "--config", s(&q)]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("pybullet_humanoid_malformed.urdf")
            && err.contains("`chest`")
            && err.contains("spherical"),
        "{err}"
    );
    let output = dir.path().join("out.xml");
    let out = mmm(&[
        "retarget",
        s(&fixture_motion()),
        "--robot",
        s(&bad),
        "-o",
        s(&output),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!output.exists());
}

#[test]
fn retarget_the_fixture_to_every_shipped_robot() {
    let dir = tempfile::tempdir().expect("tmp");
    for robot in [
        "g1", "h1", "g1_mjcf", "h1_mjcf", "atlas_v4", "jvrc1", "armar3",
    ] {
        let output = dir.path().join(format!("{robot}.xml"));
        let report = dir.path().join(format!("{robot}.json"));
        let out = mmm(&[
            "retarget",
            s(&fixture_motion()),
            "--robot",
            robot,
            "--smooth",
            "-o",
            s(&output),
            "--report",
            s(&report),
        ]);
        assert!(
            matches!(out.status.code(), Some(0 | 3)),
            "{robot}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
        let keys: Vec<&str> = doc
            .as_object()
            .expect("object")
            .keys()
            .map(String::as_str)
            .collect();
        // The issue's fields in its order, then the per-frame curves for `mmm plot`.
        let mut expected = REPORT_FIELDS.to_vec();
        if robot != "armar3" {
            expected.splice(8..8, CONTACT_FIELDS);
        }
        assert_eq!(keys[..keys.len() - 1], expected, "{robot}");
        assert_eq!(keys.last(), Some(&"per_frame"), "{robot}");
        assert_eq!(doc["robot"], robot);
        assert_eq!(doc["limit_violations"], 0, "{robot}");
        assert_eq!(doc["velocity_limit_violations"], 0, "{robot}");
        let written = mmm::xml::read(&output).expect("robot motion reads back");
        let motion = &written.motions[0];
        assert_eq!(motion.kind(), mmm::MotionKind::Robot);
        assert!(motion
            .model
            .as_ref()
            .expect("model")
            .path
            .starts_with("robots/models/"));
        assert!(motion.model_pose().is_some(), "{robot}: floating base");
        let kinematic = motion.kinematic_sensors().next().expect("kinematic");
        assert_eq!(
            kinematic.joints.len() as u64,
            doc["dofs"].as_u64().expect("dofs")
        );
    }
}

/// `mmm retarget` of the fixture onto the G1 with `--ground mode`, writing `output` and `report`.
fn retarget_fixture_on_the_ground(
    mode: &str,
    output: &Path,
    report: &Path,
) -> std::process::Output {
    let fixture = fixture_motion();
    let args = ["retarget", s(&fixture), "--robot", "g1", "--ground", mode];
    mmm(&[&args[..], &["-o", s(output), "--report", s(report)]].concat())
}

#[test]
fn retarget_places_the_feet_by_the_ground_mode_and_reports_contact() {
    let dir = tempfile::tempdir().expect("tmp");
    let output = dir.path().join("g1.xml");
    let report = dir.path().join("r.json");
    for mode in ["keep", "lowest", "per-contact"] {
        let out = retarget_fixture_on_the_ground(mode, &output, &report);
        assert!(
            out.status.success(),
            "{mode}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
        let field = |name: &str| doc[name].as_f64().unwrap_or(f64::NAN);
        // The fixture stands: both feet in contact throughout, none sunk into the floor.
        assert!(field("contact_share") > 0.95, "{mode}");
        if mode != "keep" {
            assert!(field("ground_penetration_mm_max") < 5.0, "{mode}");
        }
        assert!(field("foot_skate_mm_per_s") >= 0.0 && field("float_mm_max") >= 0.0);
        mmm::xml::read(&output).expect("robot motion reads back");
    }
    let out = retarget_fixture_on_the_ground("floor", &output, &report);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn retarget_the_corpus_walk_to_g1_as_csv() {
    let Some(walk) = mmm_testdata::corpus("mmm/legacy_kitml/00001_mmm.xml") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let csv = dir.path().join("g1.csv");
    let tcp = dir.path().join("tcp.csv");
    let report = dir.path().join("r.json");
    let out = mmm(&[
        "retarget",
        s(&walk),
        "--robot",
        "g1",
        "-o",
        s(&csv),
        "--report",
        s(&report),
        "--tcp-errors",
        s(&tcp),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).expect("csv");
    let header = text.lines().next().expect("header");
    assert!(
        header.starts_with(
            "time,root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz,left_hip_pitch_joint"
        ),
        "{header}"
    );
    assert_eq!(text.lines().count(), 379);
    let tcp_header = std::fs::read_to_string(&tcp).expect("tcp csv");
    assert!(tcp_header.starts_with("time,left_hand_error_mm,right_hand_error_mm"));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
    assert_eq!(doc["frames"], 378);
    assert_eq!(doc["limit_violations"], 0);
    let tcp_mean = doc["tcp_error_mm_mean"].as_f64().expect("mean");
    assert!(tcp_mean > 0.0 && tcp_mean < 100.0, "{tcp_mean}");
}

#[test]
fn a_bad_profile_fails_without_output() {
    let dir = tempfile::tempdir().expect("tmp");
    let profile = dir.path().join("p.toml");
    let output = dir.path().join("out.xml");
    let cases = [
        (
            "[[joint]]\nmmm = \"LSx_joint\"\nrobot = \"not_a_joint\"\n",
            "g1",
            "not_a_joint",
        ),
        ("", "g1", "nothing to retarget"),
        ("", "no_such_robot", "g1"),
    ];
    for (text, robot, needle) in cases {
        std::fs::write(&profile, text).expect("write");
        let out = mmm(&[
            "retarget",
            s(&fixture_motion()),
            "--robot",
            robot,
            "--profile",
            s(&profile),
            "-o",
            s(&output),
        ]);
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{needle}: {err}");
        assert!(!output.exists());
    }
}

/// `mmm robots fk` on an MJCF model: the free joint takes `[x, y, z, qw, qx, qy, qz]`, bodies and
/// sites are reported, and the result matches MuJoCo's (the oracle's second configuration).
#[test]
fn fk_of_an_mjcf_model_with_a_floating_base() {
    let (Some(model), Some(oracle)) = (
        mmm_testdata::corpus("mjcf/unitree_h1/h1.xml"),
        mmm_testdata::oracle("mjcf/unitree_h1.json"),
    ) else {
        return;
    };
    let oracle: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(oracle).expect("oracle")).expect("json");
    let result = &oracle["results"][1];
    let dir = tempfile::tempdir().expect("tmp");
    let q = dir.path().join("q.json");
    std::fs::write(&q, result["qpos_by_joint"].to_string()).expect("write");
    let doc = json(&mmm(&["robots", "fk", s(&model), "--config", s(&q)]));
    let frames = doc["frames"].as_object().expect("frames");
    for (name, theirs) in result["bodies"]
        .as_object()
        .expect("bodies")
        .iter()
        .chain(result["sites"].as_object().expect("sites"))
    {
        if name == "world" {
            continue;
        }
        let ours = &frames[name]["p"];
        for i in 0..3 {
            let d = ours[i].as_f64().expect("p") - theirs["p"][i].as_f64().expect("p");
            assert!(d.abs() < 1e-9, "{name}: {ours} vs {}", theirs["p"]);
        }
    }
    std::fs::write(&q, r##"{"#0": [0, 0, 1]}"##).expect("write");
    let out = mmm(&["robots", "fk", s(&model), "--config", s(&q)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("7 numbers"));
}

/// The same robot read from its MJCF and from its URDF retargets alike with the shipped G1
/// profile (joint and link names agree), and the MJCF robot motion is an input of view and MCAP.
#[test]
fn retarget_to_the_mjcf_g1_agrees_with_the_urdf_g1() {
    let Some(model) = mmm_testdata::corpus("mjcf/unitree_g1/g1.xml") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let human = fixture_motion();
    let profile = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/models/g1/profile.toml");
    let report = |robot: &str, profile: Option<&Path>, name: &str| {
        let (out, json_path) = (
            dir.path().join(format!("{name}.xml")),
            dir.path().join(name),
        );
        let mut args = vec!["retarget", s(&human), "--robot", robot, "-o", s(&out)];
        args.extend(["--report", s(&json_path)]);
        if let Some(p) = profile {
            args.extend(["--profile", s(p)]);
        }
        let run = mmm(&args);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let text = std::fs::read_to_string(&json_path).expect("report");
        (
            out,
            serde_json::from_str::<serde_json::Value>(&text).expect("json"),
        )
    };
    let (mjcf_motion, mjcf) = report(s(&model), Some(&profile), "mjcf");
    let (_, urdf) = report("g1", None, "urdf");
    assert_eq!(mjcf["dofs"], urdf["dofs"]);
    assert_eq!(mjcf["limit_violations"], 0);
    let tcp = |r: &serde_json::Value| r["tcp_error_mm_mean"].as_f64().expect("tcp");
    assert!((tcp(&mjcf) - tcp(&urdf)).abs() < 0.01, "{mjcf} vs {urdf}");
    for output in ["g1.html", "g1.mcap"] {
        let out = dir.path().join(output);
        let args = match output {
            "g1.html" => vec!["view", s(&mjcf_motion), "-o", s(&out)],
            _ => vec!["convert", s(&mjcf_motion), "-o", s(&out)],
        };
        let run = mmm(&args);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    let page = std::fs::read_to_string(dir.path().join("g1.html")).expect("page");
    assert!(page.contains(r#""robots":[{"name":"g1_29dof_rev_1_0""#));
}

/// The worked profile of robots/models/README.md ("Writing a profile") on a robot we do not ship:
/// the Booster T1 from the corpus follows the wave within the guide's figures and converts on.
#[test]
fn retarget_to_the_booster_t1_with_the_worked_profile() {
    let Some(model) = mmm_testdata::corpus("mjcf/booster_t1/t1.xml") else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let profile =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/models/examples/booster_t1.toml");
    let (out, json) = (dir.path().join("t1.xml"), dir.path().join("t1.json"));
    let human = fixture_motion();
    let run = mmm(&[
        "retarget",
        s(&human),
        "--robot",
        s(&model),
        "--profile",
        s(&profile),
        "-o",
        s(&out),
        "--report",
        s(&json),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("report")).expect("json");
    assert_eq!(report["robot"], "T1");
    assert_eq!(report["limit_violations"], 0);
    let tcp_mean = report["tcp_error_mm_mean"].as_f64().expect("tcp mean");
    assert!(tcp_mean < 2.0, "T1 hand error {tcp_mean} mm: {report}");
    let mcap = dir.path().join("t1.mcap");
    let run = mmm(&["convert", s(&out), "-o", s(&mcap)]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}
