//! The Simox loader on the shared corpus: the MMM model file against the built-in model, the
//! ARMAR-III robot with its includes, and the object models.

use mmm::kinematics::{KinematicTree, ModelPose};
use mmm::model::{reference_model, simox};

/// A small deterministic generator for reproducible random poses.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

fn random_q(tree: &KinematicTree, rng: &mut Lcg) -> Vec<f64> {
    (0..tree.dof_count())
        .map(|d| rng.range(tree.lower_limits()[d], tree.upper_limits()[d]))
        .collect()
}

fn random_root(rng: &mut Lcg) -> ModelPose {
    let pi = std::f64::consts::PI;
    ModelPose::new(
        [
            rng.range(-3000.0, 3000.0),
            rng.range(-3000.0, 3000.0),
            rng.range(0.0, 1500.0),
        ],
        [
            rng.range(-pi, pi),
            rng.range(-pi / 2.0, pi / 2.0),
            rng.range(-pi, pi),
        ],
    )
}

/// The loaded file's joint vector for the built-in model's `q`: same values by name, the file's
/// extra joints (the prismatic segments and the locked root) at 0.
fn map_q(built_in: &KinematicTree, loaded: &KinematicTree, q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; loaded.dof_count()];
    for (d, name) in built_in.joint_names().enumerate() {
        out[loaded.joint_index(name).expect(name)] = q[d];
    }
    out
}

/// Largest marker distance (mm) between the two models over `poses` random poses.
fn max_marker_difference(built_in: &KinematicTree, loaded: &KinematicTree, poses: usize) -> f64 {
    let (mut a, mut b) = (built_in.workspace(), loaded.workspace());
    let mut rng = Lcg(42);
    let mut worst: f64 = 0.0;
    for _ in 0..poses {
        let q = random_q(built_in, &mut rng);
        let root = random_root(&mut rng);
        built_in.forward(&root, &q, &mut a);
        loaded.forward(&root, &map_q(built_in, loaded, &q), &mut b);
        for (i, p) in built_in.points().iter().enumerate() {
            let j = loaded.point_index(&p.name).expect(&p.name);
            worst = worst.max((a.point_world_mm(i) - b.point_world_mm(j)).norm());
        }
    }
    worst
}

#[test]
fn mmm_xml_gives_the_same_fk_as_the_built_in_model() {
    let Some(path) = mmm_testdata::corpus("mmm/model_original/mmm.xml") else {
        return;
    };
    let loaded = simox::load_file(&path).expect("mmm.xml loads");
    let built_in = reference_model();
    assert_eq!(loaded.node_count(), 125);
    assert_eq!(loaded.point_count(), 53);
    // 94 revolute DoFs + 30 prismatic segments + the locked root joint.
    assert_eq!(loaded.dof_count(), 125);
    let worst = max_marker_difference(&built_in, &loaded, 100);
    assert!(worst < 1e-6, "markers differ by up to {worst} mm");
    let (s_built, s_loaded) = (built_in.scaled(1.82, 100.0), loaded.scaled(1.82, 100.0));
    let worst = max_marker_difference(&s_built, &s_loaded, 20);
    assert!(worst < 1e-6, "scaled markers differ by up to {worst} mm");
    assert!((loaded.total_mass_kg() - built_in.total_mass_kg()).abs() < 1e-12);
}

/// The L2P variant (doc §9) edits five translations by hand; its FK must not pass for the original.
#[test]
fn the_l2p_variant_is_told_apart() {
    let Some(path) = mmm_testdata::corpus("mmm/model_original/mmm.xml") else {
        return;
    };
    let original = std::fs::read_to_string(&path).expect("readable");
    let variant = edit_segment(
        &edit_segment(&original, "BPSegment_joint", "c4='40'", "c4='80'"),
        "BLNsegment_joint",
        "c4='22'",
        "c4='44'",
    );
    let loaded = simox::load_str(&variant).expect("variant loads");
    let worst = max_marker_difference(&reference_model(), &loaded, 5);
    assert!(worst > 20.0, "the variant must differ, worst {worst} mm");
}

/// Replaces `from` by `to` inside the first `Transform` of node `node`.
fn edit_segment(xml: &str, node: &str, from: &str, to: &str) -> String {
    let start = xml.find(&format!("<RobotNode name='{node}'>")).expect(node);
    let end = start + xml[start..].find("</Transform>").expect("transform");
    let edited = xml[start..end].replacen(from, to, 1);
    assert_ne!(edited, xml[start..end], "{node}: {from} not found");
    format!("{}{}{}", &xml[..start], edited, &xml[end..])
}

#[test]
fn armar3_loads_with_its_includes() {
    let Some(path) = mmm_testdata::corpus("mmm/robot_armar3/ArmarIII.xml") else {
        return;
    };
    let tree = simox::load_file(&path).expect("ArmarIII loads");
    let names: Vec<&str> = tree.joint_names().collect();
    for joint in [
        "Yaw_Platform",
        "Hip Pitch",
        "Hip Roll",
        "Hip Yaw",
        "Shoulder 1 L",
        "Wrist 2 R",
        "Neck_1_Pitch",
        "Thumb L J0",
        "Pinky R J1",
    ] {
        assert!(tree.joint_index(joint).is_some(), "{joint} in {names:?}");
    }
    let arm_l = [
        "Shoulder 1 L",
        "Shoulder 2 L",
        "Upperarm L",
        "Elbow L",
        "Underarm L",
        "Wrist 1 L",
        "Wrist 2 L",
    ];
    assert!(arm_l.iter().all(|j| tree.joint_index(j).is_some()));
    assert!(
        names.iter().filter(|n| n.contains(' ')).count() > 30,
        "names with spaces"
    );
    // Platform yaw 1 + hip 3 + head 13 + arms 2 × 7 + hands 2 × 11 (mmm-format.md §6.2).
    assert_eq!(tree.dof_count(), 1 + 3 + 13 + 2 * 7 + 2 * 11, "{names:?}");
    let mut ws = tree.workspace();
    tree.forward(&ModelPose::IDENTITY, &vec![0.0; tree.dof_count()], &mut ws);
    let tcp_l = ws.node_origin_mm(tree.node_index("TCP L").expect("TCP L"));
    let tcp_r = ws.node_origin_mm(tree.node_index("TCP R").expect("TCP R"));
    // The two hands mirror each other across the robot's sagittal plane.
    assert!((tcp_l - tcp_r).norm() > 300.0, "{tcp_l} {tcp_r}");
    assert!((tcp_l.z - tcp_r.z).abs() < 1.0, "{tcp_l} {tcp_r}");
}

#[test]
fn armar3_with_platform_joints_has_prismatic_platform() {
    let Some(path) = mmm_testdata::corpus("mmm/robot_armar3/ArmarIII_withPlatformJoints.xml")
    else {
        return;
    };
    let tree = simox::load_file(&path).expect("loads");
    let x = tree.node(tree.node_index("X_Platform").expect("X_Platform"));
    assert!(matches!(
        x.joint,
        mmm::kinematics::JointKind::Prismatic { .. }
    ));
}

#[test]
fn object_models_load() {
    for (file, markers) in [("banana1.xml", 3), ("banana2.xml", 3), ("floor.xml", 0)] {
        let Some(path) = mmm_testdata::corpus(&format!("mmm/objects/{file}")) else {
            return;
        };
        let tree = simox::load_file(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(
            (tree.node_count(), tree.point_count()),
            (1, markers),
            "{file}"
        );
    }
}
