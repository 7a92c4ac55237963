//! FK of every robot in ../shared/corpus/urdf/ against the pinocchio references in
//! ../shared/oracle/urdf/ (20 random in-limit configurations each, hand and foot frames).
//!
//! Mimic joints: the reference files say which convention they used (`model.mimic`). With
//! `"mimic": true` (JVRC-1, NAO) the oracle overwrote each mimic joint with
//! `multiplier · source + offset` before FK, which is exactly [`MimicMode::Enforce`]: we feed only
//! the non-mimic values and the tree derives the mimics. With `"mimic": false` every joint is
//! independent ([`MimicMode::Independent`]), pinocchio's default.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm::ModelPose;
use mmm_robots::{urdf, MimicMode};
use serde_json::Value;

const TOLERANCE_M: f64 = 1e-9;

fn check(oracle_name: &str) -> f64 {
    let Some(oracle_path) = mmm_testdata::oracle(&format!("urdf/{oracle_name}")) else {
        return 0.0;
    };
    let oracle: Value =
        serde_json::from_str(&std::fs::read_to_string(&oracle_path).unwrap()).unwrap();
    let model = &oracle["model"];
    let urdf_file = model["urdf"].as_str().unwrap();
    let mode = if model["mimic"].as_bool().unwrap() {
        MimicMode::Enforce
    } else {
        MimicMode::Independent
    };
    let path = mmm_testdata::corpus(&format!("urdf/{urdf_file}")).expect("corpus beside oracle");
    let robot = urdf::load_file(&path, mode).unwrap();
    let mut ws = robot.tree().workspace();
    let mut worst: f64 = 0.0;
    let results = oracle["results"].as_array().unwrap();
    assert_eq!(results.len(), 20);
    for result in results {
        let q_named = result["q"].as_object().unwrap();
        let q: Vec<f64> = robot
            .joint_names()
            .map(|j| q_named.get(j).and_then(Value::as_f64).unwrap_or(0.0))
            .collect();
        robot.tree().forward(&ModelPose::IDENTITY, &q, &mut ws);
        for (frame, pose) in result["frames"].as_object().unwrap() {
            let node = robot
                .link_node(frame)
                .unwrap_or_else(|| panic!("{oracle_name}: no link {frame}"));
            let tf = ws.node_world(node);
            let p: Vec<f64> = pose["p"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            for (ours_mm, theirs_m) in tf.translation.vector.iter().zip(&p) {
                worst = worst.max((ours_mm / 1000.0 - theirs_m).abs());
            }
            let r = pose["R"].as_array().unwrap();
            for (i, row) in r.iter().enumerate() {
                for (j, v) in row.as_array().unwrap().iter().enumerate() {
                    let d = (tf.rotation.matrix()[(i, j)] - v.as_f64().unwrap()).abs();
                    assert!(d < 1e-9, "{oracle_name}: {frame} R[{i}][{j}] off by {d}");
                }
            }
        }
    }
    eprintln!("{oracle_name}: max |Δp| = {worst:.1e} m over 20 configurations");
    assert!(worst < TOLERANCE_M, "{oracle_name}: max |Δp| {worst:e} m");
    worst
}

#[test]
fn g1_matches_pinocchio() {
    check("g1_29dof_rev_1_0.json");
}

#[test]
fn g1_floating_base_at_identity_matches_pinocchio() {
    check("g1_29dof_rev_1_0_floating.json");
}

#[test]
fn h1_matches_pinocchio() {
    check("h1.json");
}

#[test]
fn atlas_v4_matches_pinocchio() {
    check("atlas_v4.json");
}

#[test]
fn erd_human_matches_pinocchio() {
    check("erd_human.json");
}

#[test]
fn jvrc1_with_enforced_mimics_matches_pinocchio() {
    check("jvrc1_mimic.json");
}

#[test]
fn nao_with_enforced_cross_branch_mimics_matches_pinocchio() {
    check("nao_V33_mimic.json");
}

#[test]
fn malformed_bullet_humanoid_names_the_spherical_joint() {
    let Some(path) = mmm_testdata::corpus("urdf/pybullet_humanoid_malformed.urdf") else {
        return;
    };
    let err = urdf::load_file(&path, MimicMode::Enforce).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("pybullet_humanoid_malformed.urdf"), "{text}");
    assert!(text.contains("spherical"), "{text}");
    assert!(text.contains("joint `"), "{text}");
}
