//! One command from capture to robot (issue 15): `mmm retarget` of a C3D, TRC or BVH file fits
//! the reference model first, as `mmm convert` does, then retargets. Each robot motion is checked
//! for physical sense against the fitted human (`mmm convert` of the same capture): upright on
//! the floor, the robot's path along the human's, its feet on the same floor, no limit broken;
//! and its report holds both stages.

use std::path::{Path, PathBuf};

mod common;
use common::journey::{assert_robot_follows, assert_upright_on_the_floor, read, run, stderr};
use common::s;

/// The retarget report's own fields, at the top level whatever the input.
const RETARGET_FIELDS: [&str; 4] = ["robot", "frames", "limit_violations", "tcp_error_mm_mean"];

/// The shipped MuJoCo Menagerie G1, given as a file (not by name) with the G1 profile (the
/// profile beside it names the robot `g1_mjcf`, the MJCF model itself `g1_29dof_rev_1_0`).
const G1_MJCF: &str = "robots/models/g1_mjcf/g1.xml";
const G1_PROFILE: &str = "robots/models/g1_mjcf/profile.toml";

fn report(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).expect("report")).expect("json")
}

/// Both stages in one report: the retarget fields at the top, the fit's under `fit`.
fn assert_both_stages(path: &Path, marker_set: &str) {
    let r = report(path);
    for field in RETARGET_FIELDS {
        assert!(r.get(field).is_some(), "{field} missing: {r}");
    }
    let fit = &r["fit"];
    assert_eq!(fit["marker_set"], marker_set, "{fit}");
    assert_eq!(fit["frames"], r["frames"], "both stages see every frame");
    assert!(fit["rms_mm_mean"].as_f64().is_some() && fit["warnings"].is_object());
}

/// The warning kind of a motion whose feet never stand still (a treadmill, a glide): the feet
/// are not pinned.
const FEET_NOT_PINNED: &str = "warning[data_dropped]";

/// How a retargeting of a motion must end: exit 0, or exit 3 with the feet-not-pinned warning.
#[derive(Clone, Copy, PartialEq)]
enum Stance {
    Found,
    NeverStill,
}

/// `mmm retarget INPUT…`, ending as `stance` says.
fn run_retarget(args: &[&str], stance: Stance) {
    match stance {
        Stance::Found => {
            run(args, &[0]);
        }
        Stance::NeverStill => {
            let out = run(args, &[3]);
            assert!(stderr(&out).contains(FEET_NOT_PINNED), "{}", stderr(&out));
        }
    }
}

/// `mmm retarget CAPTURE` to each robot, checked against the human `mmm convert` fits from the
/// same capture with the same flags (exit 0).
fn capture_to_robots(capture: &Path, flags: &[&str], marker_set: &str, stance: Stance) {
    let dir = tempfile::tempdir().expect("tmp");
    let human = dir.path().join("human.xml");
    run(
        &[&["convert", s(capture), "-o", s(&human)], flags].concat(),
        &[0],
    );
    let path = assert_upright_on_the_floor(&human);
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (model, profile) = (repo.join(G1_MJCF), repo.join(G1_PROFILE));
    let robots: [(&str, Vec<&str>); 3] = [
        ("g1", vec!["g1"]),
        ("h1", vec!["h1"]),
        ("g1_mjcf", vec![s(&model), "--profile", s(&profile)]),
    ];
    for (name, robot) in robots {
        let xml = dir.path().join(format!("{name}.xml"));
        let json = dir.path().join(format!("{name}.json"));
        let args = [
            &retarget(capture, &xml, &robot)[..],
            &["--report", s(&json)],
            flags,
        ]
        .concat();
        run_retarget(&args, stance);
        run(&["validate", s(&xml)], &[0]);
        assert_both_stages(&json, marker_set);
        assert_robot_follows(name, &xml, &json, &path);
        // The robot motion of the fitted file is the same: one fit, one code path.
        let again = dir.path().join(format!("{name}-again.xml"));
        run_retarget(&retarget(&human, &again, &robot), stance);
        assert_same_robot_motion(&xml, &again);
    }
}

/// `mmm retarget INPUT -o OUTPUT --robot ROBOT…`.
fn retarget<'a>(input: &'a Path, output: &'a Path, robot: &[&'a str]) -> Vec<&'a str> {
    let head = ["retarget", s(input), "-o", s(output), "--robot"];
    [&head[..], robot].concat()
}

/// Two robot motions whose joint values and root positions agree (within 1e-6 rad and 1e-3 mm:
/// the fitted motion's MMM file rounds nothing the retargeting notices).
fn assert_same_robot_motion(a: &Path, b: &Path) {
    let (a, b) = (read(a), read(b));
    let (ta, tb) = (
        a.motions[0].joint_trajectory(),
        b.motions[0].joint_trajectory(),
    );
    assert_eq!(ta.joints, tb.joints);
    assert_eq!(ta.values.len(), tb.values.len());
    let worst = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    let joints = worst(&ta.values, &tb.values);
    assert!(joints < 1e-6, "robot joints differ by {joints} rad");
    let root = |t: &mmm::JointTrajectory| -> Vec<f64> {
        t.root_position_mm
            .iter()
            .flatten()
            .flatten()
            .copied()
            .collect()
    };
    let root_mm = worst(&root(&ta), &root(&tb));
    assert!(root_mm < 1e-3, "robot roots differ by {root_mm} mm");
}

fn corpus(rel: &str) -> Option<PathBuf> {
    mmm_testdata::corpus(rel)
}

#[test]
fn a_vicon_c3d_goes_to_g1_and_h1_in_one_command() {
    let Some(c3d) = corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    capture_to_robots(&c3d, &[], "plug-in-gait", Stance::Found);
}

/// OpenSim's subject01 walk: the physical checks with the 31 markers its Gait10dof18musc IK
/// tracks (the arm markers of the full Gait2392 set, chosen without the flag, lift its feet to
/// 29 mm above the floor, the H1's to 30 mm: at the checks' 30 mm tolerance).
#[test]
fn an_opensim_trc_goes_to_g1_and_h1() {
    let Some(trc) =
        corpus("text/opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc")
    else {
        return;
    };
    let set = "opensim-gait10dof18musc";
    // The subject walks on a treadmill (its standing heels move at 1.1 m/s in the TRC itself):
    // no contact to pin, which the retargeting says.
    capture_to_robots(&trc, &["--marker-set", set], set, Stance::NeverStill);
    let dir = tempfile::tempdir().expect("tmp");
    let (xml, json) = (dir.path().join("g1.xml"), dir.path().join("g1.json"));
    let args = ["retarget", s(&trc), "--robot", "g1", "-o", s(&xml)];
    run_retarget(
        &[&args[..], &["--report", s(&json)]].concat(),
        Stance::NeverStill,
    );
    assert_both_stages(&json, "opensim-gait2392");
}

#[test]
fn a_cmu_bvh_goes_to_g1_and_h1_with_its_joint_centres() {
    let Some(bvh) = corpus("bvh/pybvh__cmu_12_01_walk.bvh") else {
        return;
    };
    capture_to_robots(&bvh, &["--bvh-unit", "cmu"], "cmu-bvh", Stance::Found);
    // Without the unit it is guessed: the same motion, with a warning and exit 3.
    let dir = tempfile::tempdir().expect("tmp");
    let xml = dir.path().join("g1.xml");
    let out = run(&["retarget", s(&bvh), "--robot", "g1", "-o", s(&xml)], &[3]);
    assert!(
        stderr(&out).contains("warning[guessed]:"),
        "{}",
        stderr(&out)
    );
    assert!(stderr(&out).contains("BVH axes y up"), "{}", stderr(&out));
}

/// A Mixamo-named BVH (y up, cm, `mixamorig:` prefixes) of a subject gliding 30 cm forward (+z,
/// MMM's +y) over 30 frames, arms down: no file of `../shared` needed.
fn mixamo_glide_bvh() -> String {
    // (name, parent, offset cm); the right side mirrors the left (+x is the subject's left).
    let mut joints: Vec<(String, Option<usize>, [f64; 3])> = Vec::new();
    let mut add = |name: &str, parent: Option<usize>, offset: [f64; 3]| {
        joints.push((format!("mixamorig:{name}"), parent, offset));
        joints.len() - 1
    };
    let hips = add("Hips", None, [0.0, 100.0, 0.0]);
    let mut spine = hips;
    for (name, up) in [("Spine", 10.0), ("Spine1", 12.0), ("Spine2", 13.0)] {
        spine = add(name, Some(spine), [0.0, up, 0.0]);
    }
    let neck = add("Neck", Some(spine), [0.0, 15.0, 0.0]);
    let head = add("Head", Some(neck), [0.0, 10.0, 0.0]);
    add("HeadTop_End", Some(head), [0.0, 18.0, 0.0]);
    for (side, x) in [("Left", 1.0), ("Right", -1.0)] {
        let shoulder = add(
            &format!("{side}Shoulder"),
            Some(spine),
            [6.0 * x, 10.0, 0.0],
        );
        let arm = add(&format!("{side}Arm"), Some(shoulder), [12.0 * x, 0.0, 0.0]);
        let fore = add(&format!("{side}ForeArm"), Some(arm), [0.0, -30.0, 0.0]);
        add(&format!("{side}Hand"), Some(fore), [0.0, -25.0, 0.0]);
        let up = add(&format!("{side}UpLeg"), Some(hips), [9.0 * x, -7.0, 0.0]);
        let leg = add(&format!("{side}Leg"), Some(up), [0.0, -44.0, 0.0]);
        let foot = add(&format!("{side}Foot"), Some(leg), [0.0, -43.0, 0.0]);
        add(&format!("{side}ToeBase"), Some(foot), [0.0, -5.0, 13.0]);
    }
    let mut text = String::from("HIERARCHY\n");
    write_joint(&joints, 0, 0, &mut text);
    let frames = 30;
    text += &format!("MOTION\nFrames: {frames}\nFrame Time: 0.0333333\n");
    let rotations = vec!["0"; 3 * (joints.len() - 1)].join(" ");
    for f in 0..frames {
        text += &format!("0 100 {} 0 0 0 {rotations}\n", f as f64);
    }
    text
}

/// One joint of [`mixamo_glide_bvh`] and its children, as BVH text.
fn write_joint(
    joints: &[(String, Option<usize>, [f64; 3])],
    j: usize,
    depth: usize,
    out: &mut String,
) {
    let pad = "  ".repeat(depth);
    let (name, parent, [x, y, z]) = &joints[j];
    let kind = if parent.is_none() { "ROOT" } else { "JOINT" };
    let channels = if parent.is_none() {
        "6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
    } else {
        "3 Zrotation Xrotation Yrotation"
    };
    *out += &format!(
        "{pad}{kind} {name}\n{pad}{{\n{pad}  OFFSET {x} {y} {z}\n{pad}  CHANNELS {channels}\n"
    );
    let children: Vec<usize> = (0..joints.len())
        .filter(|&c| joints[c].1 == Some(j))
        .collect();
    for &c in &children {
        write_joint(joints, c, depth + 1, out);
    }
    if children.is_empty() {
        *out += &format!("{pad}  End Site\n{pad}  {{\n{pad}    OFFSET 0 5 0\n{pad}  }}\n");
    }
    *out += &format!("{pad}}}\n");
}

/// Without `../shared`: a Mixamo BVH in one command to the G1, both stages in the report, the
/// robot upright on the floor, walking where the subject glides.
#[test]
fn a_mixamo_bvh_fixture_goes_to_the_g1() {
    let dir = tempfile::tempdir().expect("tmp");
    let bvh = dir.path().join("glide.bvh");
    std::fs::write(&bvh, mixamo_glide_bvh()).expect("write");
    let (human, xml, json) = (
        dir.path().join("human.xml"),
        dir.path().join("g1.xml"),
        dir.path().join("g1.json"),
    );
    run(
        &["convert", s(&bvh), "-o", s(&human), "--bvh-unit", "cm"],
        &[0],
    );
    let path = assert_upright_on_the_floor(&human);
    assert!(
        path[path.len() - 1][1] - path[0][1] > 250.0,
        "glides along +y"
    );
    let args = [
        "retarget",
        s(&bvh),
        "--robot",
        "g1",
        "-o",
        s(&xml),
        "--report",
        s(&json),
    ];
    // A glide: the feet never stand still, so they are not pinned (exit 3 with that warning).
    run_retarget(
        &[&args[..], &["--bvh-unit", "cm"]].concat(),
        Stance::NeverStill,
    );
    assert_both_stages(&json, "mixamo");
    assert_eq!(report(&json)["frames"], 30);
    assert_robot_follows("g1", &xml, &json, &path);
    // Its unit guessed (cm, from the 1.8 m rest pose): the same, with a warning.
    let out = run(&args, &[3]);
    assert!(
        stderr(&out).contains("warning[guessed]:"),
        "{}",
        stderr(&out)
    );
    // `mmm batch retarget` takes captures too (it shares the options).
    let batch = dir.path().join("batch");
    let args = [
        "batch",
        "retarget",
        s(&bvh),
        "--robot",
        "g1",
        "-o",
        s(&batch),
    ];
    // (-q: the summary line only, which counts the file "with warnings": exit 3.)
    run(&[&args[..], &["--bvh-unit", "cm", "-q"]].concat(), &[3]);
    assert_robot_follows("g1", &batch.join("glide.xml"), &json, &path);
}
