//! The physical-sense checks of the journeys (`tests/journeys.rs`, `tests/cli_capture_to_robot.rs`):
//! run `mmm` expecting an exit code, then check a fitted human upright on the floor and a robot
//! following its path on the same floor, without limit violations.

use std::path::Path;
use std::process::Output;

use mmm::kinematics::motion::{Missing, MotionFk};
use mmm::kinematics::{KinematicTree, ModelPose};
use mmm::{Motion, MotionFile, MotionKind};
use mmm_robots::MimicMode;

use super::mmm;

/// Feet closer to the floor than this (mm) at contact.
pub const FLOOR_MM: f64 = 30.0;

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Run `mmm`, which must end with one of `codes`.
pub fn run(args: &[&str], codes: &[i32]) -> Output {
    let out = mmm(args);
    let code = out.status.code().unwrap_or(-1);
    assert!(
        codes.contains(&code),
        "mmm {}: exit {code}, expected {codes:?}\n{}",
        args.join(" "),
        stderr(&out)
    );
    out
}

pub fn read(path: &Path) -> MotionFile {
    mmm::xml::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The only human motion of a file.
pub fn human(file: &MotionFile) -> &Motion {
    file.motions
        .iter()
        .find(|m| m.kind() == MotionKind::Human)
        .expect("a human motion")
}

/// Node world positions (mm) per frame after FK of `tree` over `motion`.
pub fn node_paths(tree: &KinematicTree, motion: &Motion, nodes: &[&str]) -> Vec<Vec<[f64; 3]>> {
    let index: Vec<usize> = nodes
        .iter()
        .map(|n| tree.node_index(n).unwrap_or_else(|| panic!("node {n}")))
        .collect();
    let t = motion.joint_trajectory();
    let mut out = vec![Vec::new(); nodes.len()];
    MotionFk::new(tree, &t, Missing::Origin).for_each(|frame| {
        let ws = frame.fk.expect("complete frame");
        for (k, &n) in index.iter().enumerate() {
            let p = ws.node_origin_mm(n);
            out[k].push([p.x, p.y, p.z]);
        }
    });
    out
}

/// The height (mm) of each node of `nodes` in `tree`'s standing pose: its root at `root_mm`,
/// every joint at 0 clamped into its limits.
pub fn standing_heights(tree: &KinematicTree, root_mm: f64, nodes: &[&str]) -> Vec<f64> {
    let (lo, hi) = (tree.lower_limits(), tree.upper_limits());
    let q: Vec<f64> = (0..tree.dof_count())
        .map(|d| 0.0f64.clamp(lo[d], hi[d]))
        .collect();
    let mut ws = tree.workspace();
    tree.forward(&ModelPose::new([0.0, 0.0, root_mm], [0.0; 3]), &q, &mut ws);
    nodes
        .iter()
        .map(|n| ws.node_origin_mm(tree.node_index(n).expect("node")).z)
        .collect()
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Per frame, the lower foot's sole height above the floor (mm): each ankle's height less its
/// height when standing, so a flat foot on the floor is at 0.
pub fn lower_sole_mm(ankles: &[Vec<[f64; 3]>], standing: &[f64]) -> Vec<f64> {
    (0..ankles[0].len())
        .map(|f| {
            ankles
                .iter()
                .zip(standing)
                .map(|(path, stand)| path[f][2] - stand)
                .fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// What a fitted human motion must look like: upright in every frame, the pelvis at 0.45–0.65
/// of the body height, a foot on the floor (median of the lower sole within 30 mm of z = 0).
/// Returns the root's path (mm) for the robot checks.
pub fn assert_upright_on_the_floor(xml: &Path) -> Vec<[f64; 3]> {
    let file = read(xml);
    let motion = human(&file);
    let height_m = motion.height_m().expect("fitted height");
    let tree = mmm::model::scaled_reference_model(height_m, 70.0);
    let nodes = ["BUNx_joint", "BPx_joint", "LAx_joint", "RAx_joint"];
    let paths = node_paths(&tree, motion, &nodes);
    let name = xml.display();
    for (f, head) in paths[0].iter().enumerate() {
        let head = head[2];
        let [pelvis, la, ra] = [1, 2, 3].map(|k| paths[k][f][2]);
        assert!(
            head > pelvis && pelvis > la.max(ra),
            "{name} frame {f}: not upright (head {head:.0}, pelvis {pelvis:.0}, ankles {la:.0} {ra:.0} mm)"
        );
        let ratio = pelvis / (height_m * 1000.0);
        assert!(
            (0.45..=0.65).contains(&ratio),
            "{name} frame {f}: pelvis at {ratio:.2} of the body height"
        );
    }
    let hip_mm = mmm::model::NORMALISED_HIP_HEIGHT_MM * height_m;
    let standing = standing_heights(&tree, hip_mm, &nodes[2..]);
    let sole = median(lower_sole_mm(&paths[2..], &standing));
    eprintln!("{name}: lower foot median {sole:.1} mm above the floor");
    assert!(
        sole.abs() <= FLOOR_MM,
        "{name}: the lower foot is {sole:.0} mm above the floor"
    );
    paths[1].clone()
}

/// Heading (rad) of the horizontal displacement from the first to the last point.
pub fn heading(path: &[[f64; 3]]) -> f64 {
    let (a, b) = (path[0], path[path.len() - 1]);
    (b[1] - a[1]).atan2(b[0] - a[0])
}

pub fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// A retargeted robot motion: its path along the human's (within 10°), its lower foot on the
/// floor (median within 30 mm), no limit violation in the report.
pub fn assert_robot_follows(robot_name: &str, xml: &Path, report: &Path, human_path: &[[f64; 3]]) {
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report).expect("report")).expect("json");
    assert_eq!(r["limit_violations"], 0, "{robot_name}: {r}");
    let shipped = mmm_robots::models::shipped(robot_name).expect("shipped");
    let robot = shipped.load(MimicMode::Enforce).expect("robot");
    let profile = shipped.load_profile().expect("profile");
    let file = read(xml);
    let motion = &file.motions[0];
    let tree = robot.tree();
    let root = tree.nodes()[0].name.clone();
    let feet: Vec<String> = profile
        .tcps
        .iter()
        .filter(|t| t.name.contains("foot"))
        .map(|t| t.robot.clone())
        .collect();
    let mut nodes = vec![root.as_str()];
    let foot_nodes: Vec<String> = feet
        .iter()
        .map(|l| {
            let node = robot.link_node(l).expect("foot link");
            tree.nodes()[node].name.clone()
        })
        .collect();
    nodes.extend(foot_nodes.iter().map(String::as_str));
    let paths = node_paths(tree, motion, &nodes);
    let robot_path = &paths[0];
    let turn = angle_between(heading(robot_path), heading(human_path)).to_degrees();
    eprintln!("{robot_name}: path {turn:.2}° from the human's");
    assert!(
        turn <= 10.0,
        "{robot_name}: its path turns {turn:.1}° from the human's"
    );
    if let (false, Some(base_m)) = (feet.is_empty(), profile.base_height_m) {
        let standing = standing_heights(tree, base_m * 1000.0, &nodes[1..]);
        let sole = median(lower_sole_mm(&paths[1..], &standing));
        eprintln!("{robot_name}: lower foot median {sole:.1} mm above the floor");
        assert!(
            sole.abs() <= FLOOR_MM,
            "{robot_name}: the lower foot is {sole:.0} mm above the floor"
        );
    } else {
        // A wheeled base (ARMAR-III) stands on the floor.
        assert!(robot_path.iter().all(|p| p[2].abs() < 1.0), "{robot_name}");
    }
}
