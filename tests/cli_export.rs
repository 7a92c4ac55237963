//! End-to-end tests of the exports: `mmm convert MOTION.xml -o OUT.bvh|.mcap|.trc|.c3d`, BVH input
//! (`mmm convert IN.bvh -o OUT.csv|.trc|.xml`, `mmm info IN.bvh`), errors and atomic outputs.
//! The Blender import check runs when `blender` is on PATH (see the README).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{json, mmm, s};

fn wave() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/wave.xml")
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn motion_to_bvh_reimports_as_joint_positions() {
    let dir = tempfile::tempdir().unwrap();
    let bvh = dir.path().join("wave.bvh");
    let out = mmm(&["convert", s(&wave()), "-o", s(&bvh)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&bvh).unwrap();
    assert!(text.starts_with("HIERARCHY\nROOT root\n{\n"));
    // Blender's rules: every frame on one line after `Frame Time:`.
    let frames: Vec<&str> = text
        .split("Frame Time: ")
        .nth(1)
        .unwrap()
        .lines()
        .skip(1)
        .collect();
    assert_eq!(frames.len(), 101);
    // Reimported joint positions through the BVH reader: `mmm info` sees one point per joint.
    let info = json(&mmm(&["info", "--json", s(&bvh), "--bvh-unit", "m"]));
    assert_eq!(info["format"], "bvh");
    assert_eq!(info["frames"], 101);
    assert_eq!(info["rate_hz"], 50.0);
    let csv = dir.path().join("joints.csv");
    let out = mmm(&["convert", s(&bvh), "-o", s(&csv), "--bvh-unit", "m"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let header = std::fs::read_to_string(&csv).unwrap();
    assert!(
        header.starts_with("frame,time,root_x,root_y,root_z,BP_x"),
        "{}",
        &header[..80]
    );
}

#[test]
fn motion_to_mcap_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.mcap");
    let b = dir.path().join("b.mcap");
    for p in [&a, &b] {
        let out = mmm(&["convert", s(&wave()), "-o", s(p)]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    let bytes = std::fs::read(&a).unwrap();
    assert_eq!(&bytes[..8], b"\x89MCAP0\r\n");
    assert_eq!(bytes, std::fs::read(&b).unwrap());
}

#[test]
fn motion_to_trc_writes_virtual_markers_y_up_or_z_up() {
    let dir = tempfile::tempdir().unwrap();
    let trc = dir.path().join("wave.trc");
    let out = mmm(&["convert", s(&wave()), "-o", s(&trc), "--up", "z"]);
    assert!(out.status.success(), "{}", stderr(&out));
    // Written z up: read back z up.
    let info = json(&mmm(&["info", "--json", s(&trc), "--up", "z"]));
    assert_eq!(info["format"], "trc");
    assert_eq!(info["points"], 53);
    assert_eq!(info["frames"], 101);
    // Z up: the head markers are about 1.7 m above the floor in z; y up: in y.
    let z_up = std::fs::read_to_string(&trc).unwrap();
    let y_trc = dir.path().join("wave_y.trc");
    let out = mmm(&["convert", s(&wave()), "-o", s(&y_trc)]);
    assert!(out.status.success(), "{}", stderr(&out));
    let y_up = std::fs::read_to_string(&y_trc).unwrap();
    let first_row = |t: &str| -> Vec<f64> {
        t.lines()
            .nth(6)
            .unwrap()
            .split('\t')
            .map(|c| c.parse().unwrap())
            .collect()
    };
    let (z, y) = (first_row(&z_up), first_row(&y_up));
    assert_eq!((y[2], y[3], y[4]), (-z[2], z[4], z[3]));
}

#[test]
fn motion_to_c3d_of_virtual_markers() {
    let dir = tempfile::tempdir().unwrap();
    let c3d = dir.path().join("wave.c3d");
    let out = mmm(&["convert", s(&wave()), "-o", s(&c3d), "--virtual-markers"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let info = json(&mmm(&["info", "--json", s(&c3d)]));
    assert_eq!(info["points"], 53);
    assert_eq!(info["frames"], 101);
}

#[test]
fn corpus_bvh_converts_to_trc_csv_mcap_and_markers_xml() {
    let Some(walk) = mmm_testdata::corpus("bvh/pybvh__cmu_12_01_walk.bvh") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for ext in ["trc", "csv", "mcap", "c3d"] {
        let out_path = dir.path().join(format!("walk.{ext}"));
        let out = mmm(&["convert", s(&walk), "-o", s(&out_path), "--bvh-unit", "in"]);
        assert!(out.status.success(), "{ext}: {}", stderr(&out));
    }
    let info = json(&mmm(&["info", "--json", s(&dir.path().join("walk.trc"))]));
    assert_eq!(
        (info["points"].as_u64(), info["frames"].as_u64()),
        (Some(38), Some(524))
    );
    // Without --bvh-unit the unit is guessed: a warning, exit 3.
    let xml = dir.path().join("walk.xml");
    let out = mmm(&["convert", s(&walk), "-o", s(&xml), "--markers-only"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(stderr(&out).contains("--bvh-unit"));
    let info = json(&mmm(&["info", "--json", s(&xml)]));
    assert_eq!(info["motions"][0]["sensors"][0]["type"], "MoCapMarker");
}

#[test]
fn broken_bvh_names_file_and_line_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.bvh");
    std::fs::write(
        &bad,
        "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n",
    )
    .unwrap();
    let out_path = dir.path().join("out.trc");
    let out = mmm(&["convert", s(&bad), "-o", s(&out_path)]);
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(
        e.contains("bad.bvh") && e.contains("line 11") && e.contains("truncated"),
        "{e}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "only the input remains");
}

/// A BVH chain of `depth` nested joints (ROOT is level 1) and an end site, one frame, written
/// without indentation (so the file itself stays linear in the depth).
fn chain_bvh(depth: usize) -> String {
    let mut t = String::from("HIERARCHY\n");
    for k in 0..depth {
        let kind = if k == 0 { "ROOT" } else { "JOINT" };
        t.push_str(&format!(
            "{kind} j{k}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
        ));
    }
    t.push_str("End Site\n{\nOFFSET 0 1 0\n}\n");
    t.push_str(&"}\n".repeat(depth));
    t.push_str("MOTION\nFrames: 1\nFrame Time: 0.01\n");
    t.push_str(&vec!["1"; 3 * depth].join(" "));
    t.push('\n');
    t
}

/// Issue 19 point 7: a 100,000-deep chain is refused at once (its export indented with depth and
/// asked for 8 GB), naming the line and the cap, leaving no output or temporary file; a chain at
/// the cap converts and reads back.
#[test]
fn bvh_nesting_is_capped_and_a_chain_at_the_cap_still_converts() {
    let dir = tempfile::tempdir().unwrap();
    let deep = dir.path().join("deep.bvh");
    std::fs::write(&deep, chain_bvh(100_000)).unwrap();
    let started = std::time::Instant::now();
    let out = mmm(&["convert", s(&deep), "-o", s(&dir.path().join("out.bvh"))]);
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(
        e.contains("deep.bvh") && e.contains("line 4098") && e.contains("1024 levels"),
        "{e}"
    );
    assert!(started.elapsed() < std::time::Duration::from_secs(20));
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "only the input remains");

    let at_cap = dir.path().join("cap.bvh");
    std::fs::write(&at_cap, chain_bvh(1024)).unwrap();
    let bvh_out = dir.path().join("cap_out.bvh");
    let out = mmm(&["convert", s(&at_cap), "-o", s(&bvh_out), "--bvh-unit", "mm"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let back = mmm(&["info", s(&bvh_out), "--json", "--bvh-unit", "mm"]);
    assert!(back.status.success(), "{}", stderr(&back));
    assert_eq!(json(&back)["points"], 1025, "1024 joints and the end site");
}

#[test]
fn capture_cannot_become_bvh_without_fitting() {
    let dir = tempfile::tempdir().unwrap();
    let trc = dir.path().join("m.trc");
    let out = mmm(&["convert", s(&wave()), "-o", s(&trc)]);
    assert!(out.status.success());
    let out = mmm(&["convert", s(&trc), "-o", s(&dir.path().join("m.bvh"))]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("skeleton"), "{}", stderr(&out));
    let mcap = dir.path().join("m.mcap");
    let out = mmm(&["convert", s(&trc), "-o", s(&mcap)]);
    assert!(out.status.success(), "{}", stderr(&out));
}

/// Blender's BVH importer on our export, headless, when `blender` is installed:
/// `blender -b --factory-startup --python tools/blender_import_bvh.py -- FILE.bvh JOINTS.csv`:
/// the armature imports, has every frame, and its bone heads sit where our reader puts the joints.
#[test]
fn blender_imports_our_bvh_when_installed() {
    let found = Command::new("blender")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        eprintln!("skipping: blender not installed (apt-get install blender)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bvh = dir.path().join("wave.bvh");
    assert!(mmm(&["convert", s(&wave()), "-o", s(&bvh)])
        .status
        .success());
    // Our reader's joint positions, which Blender's bone heads must match.
    let joints = dir.path().join("joints.csv");
    let out = mmm(&["convert", s(&bvh), "-o", s(&joints), "--bvh-unit", "m"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/blender_import_bvh.py");
    let out = Command::new("blender")
        .args(["-b", "--factory-startup", "--python"])
        .arg(&script)
        .arg("--")
        .arg(&bvh)
        .arg(&joints)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("BVH-IMPORT-OK"),
        "{text}\n{}",
        stderr(&out)
    );
}
