//! FK of the three MuJoCo Menagerie humanoids in ../shared/corpus/mjcf/ against MuJoCo's own
//! poses in ../shared/oracle/mjcf/ (21 configurations each: `qpos0` and 20 random ones), every
//! body and site, through the same [`Configuration`] path as `mmm robots fk`; plus the joints'
//! names, order, types and ranges against MuJoCo's compiled model.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use mmm_robots::mjcf::{self, MjcfModel};
use mmm_robots::{Configuration, JointValue, MimicMode};
use serde_json::Value;

const TOLERANCE: f64 = 1e-9;

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Joints (names, keys, types, ranges, qpos addresses), bodies and sites as MuJoCo compiled them.
fn check_model(name: &str, model: &MjcfModel, oracle: &Value) {
    let joints = oracle["joints"].as_array().unwrap();
    assert_eq!(model.joints.len(), joints.len(), "{name}: joint count");
    for (ours, theirs) in model.joints.iter().zip(joints) {
        assert_eq!(ours.name, theirs["name"].as_str().unwrap(), "{name}");
        assert_eq!(ours.key, theirs["key"].as_str().unwrap(), "{name}");
        assert_eq!(
            ours.kind.as_str(),
            theirs["type"].as_str().unwrap(),
            "{name}"
        );
        assert_eq!(ours.body, theirs["body"].as_str().unwrap(), "{name}");
        assert_eq!(ours.qposadr as u64, theirs["qposadr"].as_u64().unwrap());
        match (&ours.range, &theirs["range"]) {
            (None, Value::Null) => {}
            (Some([lo, hi]), r) => {
                let r = numbers(r);
                assert!(
                    (lo - r[0]).abs() < 1e-12 && (hi - r[1]).abs() < 1e-12,
                    "{name}"
                );
            }
            (ours, theirs) => panic!("{name}: range {ours:?} vs {theirs}"),
        }
    }
    assert_eq!(
        model.nq as u64,
        oracle["nq"].as_u64().unwrap(),
        "{name}: nq"
    );
    let bodies: Vec<&str> = oracle["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b.as_str().unwrap())
        .collect();
    assert_eq!(model.bodies, bodies, "{name}: bodies");
    let sites: Vec<(&str, &str)> = oracle["sites"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["key"].as_str().unwrap(), s["body"].as_str().unwrap()))
        .collect();
    let ours: Vec<(&str, &str)> = model
        .sites
        .iter()
        .map(|s| (s.key.as_str(), s.body.as_str()))
        .collect();
    assert_eq!(ours, sites, "{name}: sites");
    // Every hinge is a DoF, in MuJoCo order; the free joint is the floating base.
    let hinges: Vec<&str> = model
        .joints
        .iter()
        .filter(|j| j.kind != mjcf::MjcfJointKind::Free)
        .map(|j| j.key.as_str())
        .collect();
    assert_eq!(model.robot.joint_names().collect::<Vec<_>>(), hinges);
    let free = model
        .joints
        .iter()
        .find(|j| j.kind == mjcf::MjcfJointKind::Free);
    assert_eq!(
        model.robot.floating_base().map(|b| b.joint.as_str()),
        free.map(|j| j.key.as_str())
    );
}

/// The largest difference (m, and per rotation-matrix entry) over every body and site of every
/// result.
fn check(folder: &str, file: &str) -> Option<f64> {
    let oracle_path = mmm_testdata::oracle(&format!("mjcf/{folder}.json"))?;
    let oracle: Value =
        serde_json::from_str(&std::fs::read_to_string(&oracle_path).unwrap()).unwrap();
    let path = mmm_testdata::corpus(&format!("mjcf/{folder}/{file}")).expect("corpus");
    let model = mjcf::read_file(&path, MimicMode::Enforce).unwrap();
    assert_eq!(
        model.robot.name(),
        oracle["model"]["name"].as_str().unwrap()
    );
    check_model(folder, &model, &oracle["model"]);
    let robot = &model.robot;
    let mut ws = robot.tree().workspace();
    let results = oracle["results"].as_array().unwrap();
    assert_eq!(results.len(), 21);
    let mut worst: f64 = 0.0;
    let mut compare = |what: &str, ours: &mmm_robots::LinkPose, theirs: &Value| {
        let p = numbers(&theirs["p"]);
        for (ours, theirs) in ours.position_m.iter().zip(&p) {
            worst = worst.max((ours - theirs).abs());
        }
        for (i, row) in theirs["R"].as_array().unwrap().iter().enumerate() {
            for (j, v) in numbers(row).iter().enumerate() {
                worst = worst.max((ours.rotation[(i, j)] - v).abs());
            }
        }
        assert!(worst < TOLERANCE, "{folder}: {what} off by {worst}");
    };
    for result in results {
        let values: Vec<(&str, JointValue)> = result["qpos_by_joint"]
            .as_object()
            .unwrap()
            .iter()
            .map(|(k, v)| {
                let value = match v {
                    Value::Array(_) => JointValue::Numbers(numbers(v)),
                    _ => JointValue::Number(v.as_f64().unwrap()),
                };
                (k.as_str(), value)
            })
            .collect();
        let config = Configuration::new(robot, values).unwrap();
        let poses = robot.link_poses_from(&config.base_mm, &config.q, &mut ws);
        let pose = |link: &str| {
            poses
                .iter()
                .find(|(n, _)| n == link)
                .map(|(_, p)| *p)
                .unwrap_or_else(|| panic!("{folder}: no link {link}"))
        };
        for (body, theirs) in result["bodies"].as_object().unwrap() {
            if body == "world" && robot.floating_base().is_some() {
                // Not a link of a floating-base robot: the world frame is the identity.
                assert_eq!(numbers(&theirs["p"]), [0.0; 3]);
                continue;
            }
            compare(body, &pose(body), theirs);
        }
        for site in &model.sites {
            compare(&site.key, &pose(&site.link), &result["sites"][&site.key]);
        }
    }
    eprintln!("{folder}: max FK difference {worst:e} over 21 configurations");
    Some(worst)
}

#[test]
fn unitree_g1_matches_mujoco() {
    check("unitree_g1", "g1.xml");
}

#[test]
fn unitree_h1_matches_mujoco() {
    check("unitree_h1", "h1.xml");
}

#[test]
fn booster_t1_matches_mujoco() {
    check("booster_t1", "t1.xml");
}

/// `load_robot` recognises an MJCF file by its `<mujoco>` root, whatever its extension says.
#[test]
fn load_robot_reads_mjcf() {
    let Some(path) = mmm_testdata::corpus("mjcf/unitree_h1/h1.xml") else {
        return;
    };
    let robot = mmm_robots::load_robot(&path.to_string_lossy(), MimicMode::Enforce).unwrap();
    assert_eq!((robot.name(), robot.dof_count()), ("h1", 19));
    assert_eq!(robot.floating_base().map(|b| b.joint.as_str()), Some("#0"));
}

/// The shipped MJCF G1 and H1 are the shipped URDF robots: the same joints (MJCF H1 names drop
/// `_joint`), and at the same configuration every URDF link has the MJCF body's world pose.
#[test]
fn shipped_mjcf_robots_match_their_urdf_robots() {
    use mmm_robots::models::shipped;
    use mmm_robots::MimicMode::Enforce;
    for (urdf, mjcf) in [("g1", "g1_mjcf"), ("h1", "h1_mjcf")] {
        let urdf = shipped(urdf).unwrap().load(Enforce).unwrap();
        let mjcf = shipped(mjcf).unwrap().load(Enforce).unwrap();
        assert_eq!(urdf.dof_count(), mjcf.dof_count());
        let q: Vec<f64> = (0..urdf.dof_count())
            .map(|d| 0.1 * (d as f64 % 5.0 - 2.0))
            .collect();
        let by_name: Vec<f64> = mjcf
            .joint_names()
            .map(|name| {
                let urdf_name = urdf
                    .joint_names()
                    .position(|n| n == name || n == format!("{name}_joint"))
                    .unwrap_or_else(|| panic!("{name} not in the URDF"));
                q[urdf_name]
            })
            .collect();
        let pose = mmm::ModelPose::IDENTITY;
        let mjcf_links: std::collections::HashMap<String, mmm_robots::LinkPose> = mjcf
            .link_poses(&pose, &by_name, &mut mjcf.tree().workspace())
            .into_iter()
            .collect();
        let mut compared = 0;
        for (name, ours) in urdf.link_poses(&pose, &q, &mut urdf.tree().workspace()) {
            let Some(theirs) = mjcf_links.get(&name) else {
                continue;
            };
            let d = (ours.position_m - theirs.position_m).norm();
            let r = (ours.rotation - theirs.rotation).abs().max();
            // Menagerie writes the URDF's rpy as quaternions rounded to ~7 digits.
            assert!(d < 1e-6 && r < 1e-5, "{name}: {d} m, {r}");
            compared += 1;
        }
        assert!(compared > 15, "{compared} links compared");
    }
}
