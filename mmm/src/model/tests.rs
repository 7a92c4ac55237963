use super::*;
use crate::kinematics::ModelPose;

/// Zero-pose marker positions relative to `root_joint`, normalised mm, as tabulated in the
/// reference-model documentation (§7; one decimal, some rows rounded further): label, x, y, z,
/// tolerance.
const ZERO_POSE: &[(&str, f64, f64, f64, f64)] = &[
    ("C7", 0.0, -38.9, 309.3, 0.1),
    ("CLAV", -0.2, 51.9, 294.0, 0.1),
    ("L3", 0.0, -50.0, 62.3, 0.1),
    ("STRN", -0.2, 60.7, 207.5, 0.1),
    ("T10", 0.0, -62.5, 176.2, 0.1),
    ("LBAK", -46.8, -51.4, 295.1, 0.1),
    ("RBAK", 26.0, -60.7, 239.9, 0.1),
    ("LFHD", -28.5, 32.0, 419.7, 0.1),
    ("RFHD", 28.5, 32.0, 419.7, 0.1),
    ("LBHD", -28.5, -33.0, 419.7, 0.1),
    ("RBHD", 28.5, -33.0, 419.7, 0.1),
    ("LSHO", -121.0, -1.1, 294.4, 0.1),
    ("RSHO", 121.0, -1.1, 294.4, 0.1),
    ("LUPA", -129.9, 2.6, 226.5, 0.1),
    ("RUPA", 129.9, 2.6, 226.5, 0.1),
    ("LAEL", -111.5, -17.5, 97.8, 0.1),
    ("RAEL", 111.5, -17.5, 97.8, 0.1),
    ("LAOL", -97.5, -15.5, 98.1, 0.1),
    ("RAOL", 97.5, -15.5, 98.1, 0.1),
    ("LFRA", -125.4, 0.9, 18.5, 0.1),
    ("RFRA", 125.4, 0.9, 18.5, 0.1),
    ("LWTS", -112.4, 14.4, -44.8, 0.1),
    ("RWTS", 112.4, 14.4, -44.8, 0.1),
    ("LWPS", -112.4, -16.0, -44.8, 0.1),
    ("RWPS", 112.4, -16.0, -44.8, 0.1),
    ("LHTS", -120.0, 14.0, -83.5, 1.1),
    ("RHTS", 120.0, 14.0, -83.5, 1.1),
    ("LHPS", -119.0, -22.0, -75.0, 1.5),
    ("RHPS", 119.0, -22.0, -75.0, 1.5),
    ("LIFD", -117.6, 13.7, -138.0, 0.6),
    ("RIFD", 117.6, 13.7, -138.0, 0.6),
    ("LASI", -67.8, 44.0, 35.0, 0.1),
    ("RASI", 67.8, 44.0, 35.0, 0.1),
    ("LPSI", -27.5, -60.0, 35.0, 0.1),
    ("RPSI", 27.5, -60.0, 35.0, 0.1),
    ("LHIP", -97.2, 0.0, 0.0, 0.1),
    ("RHIP", 97.2, 0.0, 0.0, 0.1),
    ("LTHI", -84.8, 0.0, -183.7, 0.1),
    ("RTHI", 91.8, 0.0, -104.5, 0.1),
    ("LKNE", -78.8, 0.0, -243.4, 0.1),
    ("RKNE", 78.8, 0.0, -243.4, 0.1),
    ("LTIP", -64.8, 18.7, -387.2, 0.3),
    ("RTIP", 64.8, 18.7, -313.1, 0.3),
    ("LANK", -74.9, 0.0, -509.3, 0.1),
    ("RANK", 74.9, 0.0, -509.3, 0.1),
    ("LHEE", -51.5, -33.3, -506.5, 0.1),
    ("RHEE", 51.5, -33.3, -506.5, 0.1),
    ("LMT1", -25.6, 73.2, -508.2, 0.1),
    ("RMT1", 25.6, 73.2, -508.2, 0.1),
    ("LMT5", -80.2, 73.2, -511.0, 0.1),
    ("RMT5", 80.2, 73.2, -511.0, 0.1),
    ("LTOE", -36.9, 113.8, -511.7, 0.1),
    ("RTOE", 36.9, 113.8, -511.7, 0.1),
];

fn zero_pose_fk(tree: &KinematicTree) -> crate::kinematics::FkWorkspace {
    let mut ws = tree.workspace();
    tree.forward(&ModelPose::IDENTITY, &vec![0.0; tree.dof_count()], &mut ws);
    ws
}

#[test]
fn counts_match_the_model_file() {
    let tree = reference_model();
    assert_eq!(tree.node_count(), 125);
    assert_eq!(tree.point_count(), 53);
    assert_eq!(tree.dof_count(), 94);
    let fingers = |side: &str| tree.joint_names().filter(|n| n.starts_with(side)).count();
    assert_eq!(fingers("LeftFinger"), 22);
    assert_eq!(fingers("RightFinger"), 22);
    assert_eq!(tree.joint_index(ROOT_NODE), None, "the root is not a DoF");
    assert_eq!(
        tree.joint_index("BLNsegment_joint"),
        None,
        "segments are fixed links"
    );
    assert_eq!(reference_marker_labels().len(), 53);
}

#[test]
fn zero_pose_reproduces_the_documented_marker_table() {
    let tree = reference_model();
    let ws = zero_pose_fk(&tree);
    assert_eq!(ZERO_POSE.len(), 53);
    for &(label, x, y, z, tol) in ZERO_POSE {
        let p = ws.point_world_mm(tree.point_index(label).expect(label));
        let err = (p.coords - Vector3::new(x, y, z)).amax();
        assert!(err <= tol, "{label}: {p} vs ({x}, {y}, {z})");
    }
}

#[test]
fn hips_are_530_above_the_floor_plane_of_the_feet() {
    let tree = reference_model();
    let ws = zero_pose_fk(&tree);
    for foot in ["LeftFootHeight_joint", "RightFootHeight_joint"] {
        let z = ws.node_origin_mm(tree.node_index(foot).expect(foot)).z;
        assert!(
            (z + NORMALISED_HIP_HEIGHT_MM).abs() < 1e-9,
            "{foot} at z = {z}"
        );
    }
    for hip in ["LHx_joint", "RHx_joint"] {
        assert!(ws.node_origin_mm(tree.node_index(hip).expect(hip)).z.abs() < 1e-12);
    }
}

/// The vertical segment chain of the official table (floor → ankle → knee → hip → pelvis → torso
/// → collar → lower neck → upper neck → head top) sums to the body height. The L2P variant
/// (BPSegment 80, BTSegment 120, BLNsegment 44) does not: this is the guard against shipping it.
#[test]
fn vertical_segment_chain_sums_to_body_height() {
    let tree = reference_model();
    let z = |name: &str| {
        tree.node(tree.node_index(name).expect(name))
            .pre_transform_mm
            .translation
            .z
    };
    let legs = -(z("LeftFootHeight_joint") + z("LAsegment_joint") + z("LKsegment_joint"));
    let trunk = [
        "BPSegment_joint",
        "BTSegment_joint",
        "collarSegment_joint",
        "BLNsegment_joint",
    ];
    let head = ["BUNsegment_joint", "HeadSegment_joint"];
    let up: f64 = trunk.iter().chain(&head).map(|n| z(n)).sum();
    assert!(
        (legs + up - NORMALISED_HEIGHT_MM).abs() < 1e-9,
        "chain sums to {}",
        legs + up
    );
    assert_eq!(
        [
            z("BPSegment_joint"),
            z("BTSegment_joint"),
            z("BLNsegment_joint")
        ],
        [40.0, 60.0, 22.0]
    );
    let shoulder_x = |n: &str| {
        tree.node(tree.node_index(n).expect(n))
            .pre_transform_mm
            .translation
            .x
    };
    assert_eq!(
        [shoulder_x("LSsegment_joint"), shoulder_x("RSsegment_joint")],
        [-23.0, 23.0]
    );
    let l2p_up = up - 40.0 - 60.0 - 22.0 + 80.0 + 120.0 + 44.0;
    assert!((legs + l2p_up - NORMALISED_HEIGHT_MM).abs() > 100.0);
}

#[test]
fn masses_sum_to_one_and_scale_with_the_subject() {
    let tree = reference_model();
    assert!(
        (tree.total_mass_kg() - 1.0).abs() < 1e-9,
        "{}",
        tree.total_mass_kg()
    );
    let subject = scaled_reference_model(1.82, 100.0);
    assert!((subject.total_mass_kg() - 100.0).abs() < 1e-9);
    let ws = zero_pose_fk(&subject);
    let ankle = ws.node_origin_mm(subject.node_index("LeftFootHeight_joint").expect("foot"));
    assert!(
        (ankle.z + 964.6).abs() < 1e-9,
        "hip height for 1.82 m is 964.6 mm, got {}",
        -ankle.z
    );
    let toe = subject.point_index("LTOE").expect("LTOE");
    let normalised = zero_pose_fk(&tree).point_world_mm(toe);
    assert!((ws.point_world_mm(toe).coords - normalised.coords * 1.82).amax() < 1e-9);
}

#[test]
fn joint_limits_and_axes_follow_the_model() {
    let tree = reference_model();
    let lsy = tree.joint_index("LSy_joint").expect("LSy");
    assert_eq!(
        (tree.lower_limits()[lsy], tree.upper_limits()[lsy]),
        (0.0, 2.79253)
    );
    let lscx = tree.joint_index("LSCx_joint").expect("LSCx");
    assert_eq!(
        (tree.lower_limits()[lscx], tree.upper_limits()[lscx]),
        (0.0, 0.0),
        "locked"
    );
    // The finger letter is not the local axis: 11y turns about local x.
    let f = tree.node(tree.node_index("LeftFingerJoint11y_joint").expect("finger"));
    assert_eq!(f.joint.axis().map(|a| a.into_inner()), Some(Vector3::x()));
}

#[test]
fn kit_body_joints_are_movable_joints_of_the_model() {
    let tree = reference_model();
    for joint in KIT_BODY_JOINTS {
        assert!(tree.joint_index(joint).is_some(), "{joint}");
    }
    let unique: std::collections::BTreeSet<_> = KIT_BODY_JOINTS.iter().collect();
    assert_eq!(unique.len(), 44);
}

#[test]
fn every_marker_is_carried_by_the_root_and_by_its_own_node() {
    let tree = reference_model();
    let counts = tree.subtree_point_counts();
    let head = tree.point(tree.point_index("LFHD").expect("LFHD")).node;
    let root = tree.ancestors(head).last().expect("a root");
    assert!(tree.node(root).parent.is_none());
    assert_eq!(counts[root], tree.point_count());
    assert_eq!(counts[head], 4); // LFHD, RFHD, LBHD, RBHD
}
