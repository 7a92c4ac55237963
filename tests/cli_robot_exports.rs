//! End-to-end tests of robot motions in the exports: `mmm retarget wave.xml --robot g1`, then
//! `mmm convert robot.xml -o robot.mcap` (checked by the independent Python reader when it is
//! installed, required under `CI`) and `mmm view robot.xml -o robot.html`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{mmm, s};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// G1 links the exports must name.
const G1_LINKS: &[&str] = &["pelvis", "left_wrist_yaw_link", "right_ankle_roll_link"];

/// The fixture retargeted to G1 in `dir`.
fn g1_motion(dir: &Path) -> PathBuf {
    let robot = dir.join("robot.xml");
    let wave = root().join("tests/fixtures/wave.xml");
    let out = mmm(&["retarget", s(&wave), "--robot", "g1", "-o", s(&robot)]);
    assert!(matches!(out.status.code(), Some(0 | 3)), "{}", stderr(&out));
    robot
}

/// Child frame ids and their parents on `/tf` of the first message, `child<parent` per line.
const TF_FRAMES: &str = r#"
import sys
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
with open(sys.argv[1], "rb") as f:
    for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/tf"]):
        for t in msg.transforms:
            print(t.child_frame_id + "<" + t.parent_frame_id)
        break
"#;

#[test]
fn g1_motion_to_mcap_has_urdf_link_transforms_and_joint_states() {
    let dir = tempfile::tempdir().unwrap();
    let robot = g1_motion(dir.path());
    let a = dir.path().join("a.mcap");
    let b = dir.path().join("b.mcap");
    for p in [&a, &b] {
        let out = mmm(&["convert", s(&robot), "-o", s(p)]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let bytes = std::fs::read(&a).unwrap();
    assert_eq!(&bytes[..8], b"\x89MCAP0\r\n");
    assert_eq!(bytes, std::fs::read(&b).unwrap(), "MCAP not deterministic");
    let Some(python) = mmm_testdata::mcap_python() else {
        return;
    };
    let out = Command::new(&python)
        .arg(root().join("tools/check_mcap.py"))
        .arg(&a)
        .args(["--expect-topics", "/robot_description,/tf,/joint_states"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", stderr(&out));
    assert!(text.contains("g1.urdf"), "{text}");
    let out = Command::new(&python)
        .args(["-c", TF_FRAMES])
        .arg(&a)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let frames = String::from_utf8_lossy(&out.stdout);
    assert!(frames.lines().any(|l| l == "pelvis<world"), "{frames}");
    assert!(
        frames
            .lines()
            .any(|l| l == "left_wrist_yaw_link<left_wrist_pitch_link"),
        "{frames}"
    );
    for link in G1_LINKS {
        assert!(
            frames.lines().any(|l| l.starts_with(&format!("{link}<"))),
            "{link}: {frames}"
        );
    }
}

#[test]
fn g1_motion_to_html_draws_the_robot_links() {
    let dir = tempfile::tempdir().unwrap();
    let robot = g1_motion(dir.path());
    let html = dir.path().join("robot.html");
    let out = mmm(&["view", s(&robot), "-o", s(&html)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let page = std::fs::read_to_string(&html).unwrap();
    for link in G1_LINKS {
        assert!(
            page.contains(&format!("\"{link}\"")),
            "{link} not on the page"
        );
    }
}

#[test]
fn fitting_and_retargeting_reports_plot_per_frame_errors() {
    let dir = tempfile::tempdir().unwrap();
    let wave = mmm_testdata::fixture("wave.xml");
    let (robot, robot_report) = (dir.path().join("g1.xml"), dir.path().join("g1.json"));
    let out = common::mmm(&[
        "retarget",
        common::s(&wave),
        "--robot",
        "g1",
        "-o",
        common::s(&robot),
        "--report",
        common::s(&robot_report),
    ]);
    assert!(out.status.success(), "{out:?}");
    let (fitted, fit_report) = (dir.path().join("fit.xml"), dir.path().join("fit.json"));
    let out = common::mmm(&[
        "convert",
        common::s(&wave),
        "-o",
        common::s(&fitted),
        "--marker-set",
        "kit",
        "--report",
        common::s(&fit_report),
    ]);
    assert!(out.status.success(), "{out:?}");
    for (report, curve) in [
        (&robot_report, "left_hand_error_mm"),
        (&fit_report, "rms_mm"),
    ] {
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(report).unwrap()).unwrap();
        let values = json["per_frame"][curve].as_array().expect(curve);
        assert_eq!(values.len(), 101, "{curve}: one value per frame");
        let svg = dir.path().join("errors.svg");
        let out = common::mmm(&["plot", common::s(report), "-o", common::s(&svg)]);
        assert!(out.status.success(), "{out:?}");
        assert!(std::fs::read_to_string(&svg).unwrap().contains(curve));
    }
}
