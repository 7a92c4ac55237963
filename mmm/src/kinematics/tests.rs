use nalgebra::{DMatrix, Point3, Rotation3, Translation3, Unit, Vector3};

use super::*;

fn iso(t: [f64; 3], axis: Vector3<f64>, angle: f64) -> RigidTransform {
    RigidTransform::from_parts(
        Translation3::from(Vector3::from(t)),
        Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle),
    )
}

fn node(
    name: &str,
    parent: Option<usize>,
    pre: RigidTransform,
    joint: JointKind,
    limits: Limits,
) -> Node {
    Node {
        pre_transform_mm: pre,
        joint,
        limits,
        ..Node::fixed(name, parent)
    }
}

fn revolute(axis: Vector3<f64>) -> JointKind {
    JointKind::Revolute {
        axis: Unit::new_normalize(axis),
    }
}

/// A small tree with every feature: coordinate and skew axes, a rotated pre-transform, a
/// prismatic joint, a fixed link, a mimic joint on another branch.
fn sample_tree() -> KinematicTree {
    let lim = Limits { lo: -2.0, hi: 2.0 };
    let nodes = vec![
        node(
            "root",
            None,
            iso([0.0; 3], Vector3::z(), 0.0),
            revolute(Vector3::z()),
            lim,
        ),
        node(
            "a",
            Some(0),
            iso([10.0, 0.0, 5.0], Vector3::new(1.0, 1.0, 0.0), 0.3),
            revolute(Vector3::x()),
            lim,
        ),
        node(
            "b",
            Some(1),
            iso([0.0, 20.0, 0.0], Vector3::z(), 0.0),
            revolute(Vector3::new(0.2, -0.5, 1.0)),
            lim,
        ),
        node(
            "slide",
            Some(2),
            iso([0.0, 0.0, 7.0], Vector3::y(), -0.4),
            JointKind::Prismatic {
                axis: Vector3::y_axis(),
            },
            Limits { lo: 0.0, hi: 50.0 },
        ),
        node(
            "tip",
            Some(3),
            iso([3.0, 4.0, 5.0], Vector3::x(), 1.0),
            JointKind::Fixed,
            Limits::LOCKED,
        ),
        node(
            "c",
            Some(0),
            iso([-10.0, 0.0, 0.0], Vector3::z(), 0.0),
            revolute(Vector3::y()),
            lim,
        ),
        Node {
            mimic: Some(Mimic {
                source: 1,
                multiplier: -0.5,
                offset: 0.1,
            }),
            ..node(
                "mimic",
                Some(5),
                iso([0.0, 0.0, -30.0], Vector3::z(), 0.0),
                revolute(Vector3::z()),
                lim,
            )
        },
    ];
    let points = vec![
        AttachedPoint {
            name: "P_tip".into(),
            node: 4,
            offset_mm: Vector3::new(1.0, 2.0, 3.0),
        },
        AttachedPoint {
            name: "P_mimic".into(),
            node: 6,
            offset_mm: Vector3::new(5.0, 0.0, 1.0),
        },
        AttachedPoint {
            name: "P_root".into(),
            node: 0,
            offset_mm: Vector3::new(0.0, 8.0, 0.0),
        },
    ];
    KinematicTree::new(nodes, points).expect("valid tree")
}

/// FK written the slow, obvious way, as a reference.
fn naive_fk(tree: &KinematicTree, root: &ModelPose, q: &[f64]) -> Vec<RigidTransform> {
    let mut world: Vec<RigidTransform> = Vec::new();
    for (i, n) in tree.nodes().iter().enumerate() {
        let value = match (tree.node_dof(i), n.mimic) {
            (Some(d), _) => q[d],
            (None, Some(m)) => {
                m.multiplier * q[tree.node_dof(m.source).expect("source dof")] + m.offset
            }
            (None, None) => 0.0,
        };
        let parent = n.parent.map_or_else(|| root.transform(), |p| world[p]);
        world.push(parent * n.pre_transform_mm * joint_transform(&n.joint, value));
    }
    world
}

fn sample_q(tree: &KinematicTree, seed: f64) -> Vec<f64> {
    (0..tree.dof_count())
        .map(|d| {
            let (lo, hi) = (tree.lower_limits()[d], tree.upper_limits()[d]);
            lo + (hi - lo) * (0.5 + 0.45 * (seed * (d as f64 + 1.3)).sin())
        })
        .collect()
}

#[test]
fn dof_order_skips_fixed_and_mimic_nodes() {
    let tree = sample_tree();
    assert_eq!(tree.dof_count(), 5);
    assert_eq!(
        tree.joint_names().collect::<Vec<_>>(),
        ["root", "a", "b", "slide", "c"]
    );
    assert_eq!(tree.joint_index("c"), Some(4));
    assert_eq!(
        tree.joint_indices(["c", "tip", "a"]),
        [Some(4), None, Some(1)]
    );
    assert_eq!(tree.joint_index("tip"), None);
    assert_eq!(tree.joint_index("mimic"), None);
    assert_eq!(tree.point_index("P_mimic"), Some(1));
    assert_eq!(tree.lower_limits()[3], 0.0);
}

#[test]
fn fk_matches_naive_composition() {
    let tree = sample_tree();
    let mut ws = tree.workspace();
    for k in 0..20 {
        let q = sample_q(&tree, k as f64);
        let root = ModelPose::new(
            [k as f64, -3.0, 100.0],
            [0.1 * k as f64, -0.3, 2.0 - 0.2 * k as f64],
        );
        tree.forward(&root, &q, &mut ws);
        let expected = naive_fk(&tree, &root, &q);
        for (i, e) in expected.iter().enumerate() {
            let got = ws.node_world(i);
            assert!(
                (got.to_homogeneous() - e.to_homogeneous()).amax() < 1e-9,
                "node {i}"
            );
        }
        let c = tree.joint_index("c").expect("c");
        assert_eq!(ws.joint_centre_mm(&tree, c), ws.node_origin_mm(5));
        for (p, point) in tree.points().iter().enumerate() {
            let e = expected[point.node] * Point3::from(point.offset_mm);
            assert!((ws.point_world_mm(p) - e).norm() < 1e-9, "point {p}");
        }
    }
}

/// Central differences of the point positions against the analytic Jacobian, all 6 + n columns.
fn check_jacobian(tree: &KinematicTree, root: &ModelPose, q: &[f64], points: &[usize]) {
    let mut ws = tree.workspace();
    tree.forward(root, q, &mut ws);
    let mut jac = DMatrix::zeros(3 * points.len(), ROOT_COLUMNS + tree.dof_count());
    tree.points_jacobian(root, &ws, points, &mut jac);
    let h = 1e-6;
    let positions = |root: &ModelPose, q: &[f64], ws: &mut FkWorkspace| {
        tree.forward(root, q, ws);
        points
            .iter()
            .map(|&p| ws.point_world_mm(p))
            .collect::<Vec<_>>()
    };
    for col in 0..jac.ncols() {
        let (mut r_plus, mut r_minus) = (*root, *root);
        let (mut q_plus, mut q_minus) = (q.to_vec(), q.to_vec());
        match col {
            0..=2 => {
                r_plus.root_position_mm[col] += h;
                r_minus.root_position_mm[col] -= h;
            }
            3..=5 => {
                r_plus.root_rotation_rpy_rad[col - 3] += h;
                r_minus.root_rotation_rpy_rad[col - 3] -= h;
            }
            _ => {
                q_plus[col - ROOT_COLUMNS] += h;
                q_minus[col - ROOT_COLUMNS] -= h;
            }
        }
        let plus = positions(&r_plus, &q_plus, &mut ws);
        let minus = positions(&r_minus, &q_minus, &mut ws);
        for k in 0..points.len() {
            let fd = (plus[k] - minus[k]) / (2.0 * h);
            let analytic = jac.fixed_view::<3, 1>(3 * k, col);
            let scale = 1.0 + fd.norm();
            assert!(
                (fd - analytic).amax() < 1e-6 * scale,
                "point {k} column {col}: fd {fd} vs {analytic}"
            );
        }
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    let tree = sample_tree();
    let all: Vec<usize> = (0..tree.point_count()).collect();
    for k in 0..10 {
        let root = ModelPose::new(
            [5.0, 6.0, -7.0],
            [0.3 * k as f64 - 1.0, 0.2 - 0.1 * k as f64, 0.7 * k as f64],
        );
        check_jacobian(&tree, &root, &sample_q(&tree, k as f64 * 0.7), &all);
    }
}

#[test]
fn reference_model_jacobian_matches_finite_differences() {
    let tree = crate::model::scaled_reference_model(1.8, 80.0);
    let points: Vec<usize> = ["LTOE", "RHTS", "C7", "LIFD", "RBAK"]
        .iter()
        .filter_map(|l| tree.point_index(l))
        .collect();
    assert_eq!(points.len(), 5);
    let root = ModelPose::new([100.0, -200.0, 950.0], [0.2, -0.4, 1.6]);
    check_jacobian(&tree, &root, &sample_q(&tree, 0.9), &points);
}

#[test]
fn node_point_jacobian_of_a_joint_centre() {
    let tree = sample_tree();
    let root = ModelPose::new([1.0, 2.0, 3.0], [0.1, 0.2, 0.3]);
    let q = sample_q(&tree, 2.0);
    let mut ws = tree.workspace();
    tree.forward(&root, &q, &mut ws);
    let mut jac = DMatrix::zeros(3, ROOT_COLUMNS + tree.dof_count());
    tree.node_point_jacobian(&root, &ws, 4, &Vector3::new(1.0, 2.0, 3.0), &mut jac);
    let mut expected = DMatrix::zeros(3, ROOT_COLUMNS + tree.dof_count());
    tree.points_jacobian(&root, &ws, &[0], &mut expected);
    assert!((jac - expected).amax() < 1e-12, "same point as P_tip");
}

#[test]
fn batch_fk_equals_frame_by_frame() {
    let tree = sample_tree();
    let roots: Vec<ModelPose> = (0..4)
        .map(|k| ModelPose::new([k as f64; 3], [0.0, 0.1 * k as f64, 0.0]))
        .collect();
    let q: Vec<f64> = (0..4).flat_map(|k| sample_q(&tree, k as f64)).collect();
    let mut ws = tree.workspace();
    let mut out = vec![[0.0; 3]; 4 * tree.point_count()];
    tree.forward_batch(&roots, &q, &mut ws, &mut out);
    for (k, root) in roots.iter().enumerate() {
        tree.forward(root, &sample_q(&tree, k as f64), &mut ws);
        for p in 0..tree.point_count() {
            let e = ws.point_world_mm(p);
            assert_eq!(out[k * tree.point_count() + p], [e.x, e.y, e.z]);
        }
    }
}

#[test]
fn unordered_nodes_are_sorted_depth_first() {
    let mut nodes = vec![
        Node::fixed("leaf", Some(2)),
        Node::fixed("root", None),
        Node {
            joint: revolute(Vector3::x()),
            limits: Limits { lo: -1.0, hi: 1.0 },
            ..Node::fixed("mid", Some(1))
        },
    ];
    nodes[0].joint = JointKind::Prismatic {
        axis: Vector3::z_axis(),
    };
    nodes[0].mimic = Some(Mimic {
        source: 2,
        multiplier: 2.0,
        offset: 0.0,
    });
    let points = vec![AttachedPoint {
        name: "p".into(),
        node: 0,
        offset_mm: Vector3::x(),
    }];
    let tree = KinematicTree::from_unordered(nodes, points).expect("sortable");
    let names: Vec<&str> = tree.nodes().iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ["root", "mid", "leaf"]);
    assert_eq!(tree.node(2).mimic.map(|m| m.source), Some(1));
    assert_eq!(tree.point(0).node, 2);
}

#[test]
fn invalid_trees_are_rejected() {
    let root = || Node::fixed("root", None);
    let err = |nodes: Vec<Node>, points: Vec<AttachedPoint>| {
        KinematicTree::new(nodes, points).expect_err("invalid")
    };
    assert_eq!(err(vec![], vec![]), TreeError::Empty);
    assert!(matches!(
        err(vec![root(), Node::fixed("x", None)], vec![]),
        TreeError::Root { .. }
    ));
    assert!(matches!(
        err(vec![root(), Node::fixed("x", Some(1))], vec![]),
        TreeError::NotTopological { .. }
    ));
    assert!(matches!(
        err(vec![root(), Node::fixed("root", Some(0))], vec![]),
        TreeError::DuplicateNode(_)
    ));
    let p = |node| AttachedPoint {
        name: "p".into(),
        node,
        offset_mm: Vector3::zeros(),
    };
    assert!(matches!(
        err(vec![root()], vec![p(3)]),
        TreeError::PointNode { .. }
    ));
    assert!(matches!(
        err(vec![root()], vec![p(0), p(0)]),
        TreeError::DuplicatePoint(_)
    ));
    let bad_limits = Node {
        joint: revolute(Vector3::x()),
        limits: Limits { lo: 1.0, hi: 0.0 },
        ..Node::fixed("j", Some(0))
    };
    assert!(matches!(
        err(vec![root(), bad_limits], vec![]),
        TreeError::Limits { .. }
    ));
    let bad_mimic = Node {
        joint: revolute(Vector3::x()),
        mimic: Some(Mimic {
            source: 0,
            multiplier: 1.0,
            offset: 0.0,
        }),
        ..Node::fixed("m", Some(0))
    };
    assert!(matches!(
        err(vec![root(), bad_mimic], vec![]),
        TreeError::MimicSource { .. }
    ));
    let nan = Node {
        mass_kg: Some(f64::NAN),
        ..Node::fixed("n", Some(0))
    };
    assert!(matches!(
        err(vec![root(), nan], vec![]),
        TreeError::NotFinite { .. }
    ));
    let cyclic = vec![root(), Node::fixed("a", Some(2)), Node::fixed("b", Some(1))];
    assert!(matches!(
        KinematicTree::from_unordered(cyclic, vec![]),
        Err(TreeError::Unreachable { .. })
    ));
}

#[test]
fn fixing_joints_keeps_the_fk() {
    let tree = sample_tree();
    let q = sample_q(&tree, 1.0);
    let frozen = tree
        .with_fixed_joints(
            |n| n.name == "a" || n.name == "slide",
            |n| q[tree.joint_index(&n.name).expect("dof")],
        )
        .expect("valid");
    assert_eq!(frozen.dof_count(), 3);
    assert!(
        frozen
            .node(frozen.node_index("mimic").expect("mimic"))
            .mimic
            .is_none(),
        "mimic of a frozen joint"
    );
    let q_rest: Vec<f64> = frozen
        .joint_names()
        .map(|n| q[tree.joint_index(n).expect("dof")])
        .collect();
    let (mut a, mut b) = (tree.workspace(), frozen.workspace());
    tree.forward(&ModelPose::IDENTITY, &q, &mut a);
    frozen.forward(&ModelPose::IDENTITY, &q_rest, &mut b);
    for p in 0..tree.point_count() {
        assert!((a.point_world_mm(p) - b.point_world_mm(p)).norm() < 1e-9);
    }
}

#[test]
fn scaling_scales_lengths_and_masses() {
    let mut nodes = vec![Node::fixed("root", None)];
    nodes.push(Node {
        pre_transform_mm: iso([0.0, 0.0, 100.0], Vector3::z(), 0.0),
        joint: JointKind::Prismatic {
            axis: Vector3::x_axis(),
        },
        limits: Limits {
            lo: -10.0,
            hi: 10.0,
        },
        mass_kg: Some(0.5),
        com_mm: Some(Vector3::new(0.0, 0.0, 50.0)),
        ..Node::fixed("s", Some(0))
    });
    let points = vec![AttachedPoint {
        name: "p".into(),
        node: 1,
        offset_mm: Vector3::new(0.0, 10.0, 0.0),
    }];
    let tree = KinematicTree::new(nodes, points)
        .expect("valid")
        .scaled(2.0, 80.0);
    let s = tree.node(1);
    assert_eq!(s.pre_transform_mm.translation.z, 200.0);
    assert_eq!((s.limits.lo, s.limits.hi), (-20.0, 20.0));
    assert_eq!(
        (tree.lower_limits()[0], tree.upper_limits()[0]),
        (-20.0, 20.0)
    );
    assert_eq!(s.com_mm, Some(Vector3::new(0.0, 0.0, 100.0)));
    assert_eq!(tree.total_mass_kg(), 40.0);
    assert_eq!(tree.point(0).offset_mm.y, 20.0);
}

#[test]
fn rigid_from_matrix_projects_and_rejects() {
    let mut m = iso([1.0, 2.0, 3.0], Vector3::new(0.3, 0.2, 1.0), 0.7).to_homogeneous();
    m[(0, 0)] += 1e-6;
    let r = rigid_from_matrix(&m, 1e-4).expect("nearly rigid");
    let rot = r.rotation.matrix();
    assert!((rot.transpose() * rot - nalgebra::Matrix3::identity()).amax() < 1e-14);
    assert_eq!(r.translation.vector, Vector3::new(1.0, 2.0, 3.0));
    let mut scaled = m;
    scaled[(1, 1)] *= 2.0;
    assert!(rigid_from_matrix(&scaled, 1e-4).is_none(), "scale");
    let mirror = nalgebra::Matrix4::from_diagonal(&nalgebra::Vector4::new(-1.0, 1.0, 1.0, 1.0));
    assert!(rigid_from_matrix(&mirror, 1e-4).is_none(), "reflection");
    let mut projective = m;
    projective[(3, 0)] = 0.5;
    assert!(rigid_from_matrix(&projective, 1e-4).is_none(), "bottom row");
}

#[test]
fn limits_clamp_and_contain() {
    let l = Limits { lo: -1.0, hi: 2.0 };
    assert_eq!(
        (l.clamp(-3.0), l.clamp(0.5), l.clamp(9.0)),
        (-1.0, 0.5, 2.0)
    );
    assert!(l.contains(2.0) && !l.contains(2.1));
    assert!(Limits::UNBOUNDED.contains(1e300));
}

#[test]
fn model_pose_from_a_sensor_frame() {
    let sensor = crate::ModelPoseSensor {
        root_position_mm: vec![[1.0, 2.0, 3.0]],
        root_rotation_rpy_rad: vec![[0.1, 0.2, 0.3]],
        ..Default::default()
    };
    assert_eq!(
        ModelPose::from_sensor(&sensor, 0),
        Some(ModelPose::new([1.0, 2.0, 3.0], [0.1, 0.2, 0.3]))
    );
    assert_eq!(ModelPose::from_sensor(&sensor, 1), None);
}

#[test]
fn point_only_fk_places_every_point_like_full_fk() {
    let tree = crate::model::scaled_reference_model(1.8, 75.0);
    let (mut full, mut points_only) = (tree.workspace(), tree.workspace());
    for seed in 0..20 {
        let q = sample_q(&tree, seed as f64);
        let root = ModelPose::new(
            [seed as f64 * 10.0, -5.0, 900.0],
            [0.1, -0.2, seed as f64 * 0.3],
        );
        tree.forward(&root, &q, &mut full);
        tree.forward_points(&root, &q, &mut points_only);
        for (a, b) in full
            .points_world_mm()
            .iter()
            .zip(points_only.points_world_mm())
        {
            assert!((a - b).norm() < 1e-9, "{a} vs {b}");
        }
    }
    // The fingers and eyes carry no marker: point-only FK skips them.
    assert!(tree.program.point_steps.len() < tree.node_count() - 44);
}

/// Two frames of the knee: the second lacks the knee value and the root's x.
fn gappy_trajectory(with_root: bool) -> crate::JointTrajectory {
    let root = |x: f64| vec![[x, 0.0, 900.0], [f64::NAN, 0.0, 900.0]];
    crate::JointTrajectory {
        joints: vec!["LKx_joint".into(), "not_in_the_model".into()],
        timesteps_s: vec![0.0, 0.01],
        values: vec![-0.5, 1.0, f64::NAN, 1.0],
        root_position_mm: with_root.then(|| root(10.0)),
        root_rotation_rpy_rad: with_root.then(|| vec![[0.0; 3]; 2]),
    }
}

/// Per frame: (FK ran, knee value, root pose x recovered from the root node, rounded to µm).
fn policy_run(
    t: &crate::JointTrajectory,
    missing: motion::Missing,
) -> (Vec<(bool, f64, f64)>, motion::MissingCount) {
    let tree = crate::model::scaled_reference_model(1.75, 70.0);
    let knee = tree.joint_index("LKx_joint").expect("knee");
    let mut rest = tree.workspace();
    tree.forward(
        &ModelPose::IDENTITY,
        &vec![0.0; tree.dof_count()],
        &mut rest,
    );
    let rest_x = rest.node_world(0).translation.x;
    let mut seen = Vec::new();
    let count = motion::MotionFk::new(&tree, t, missing).for_each(|frame| {
        let x = frame
            .fk
            .map_or(f64::NAN, |ws| ws.node_world(0).translation.x - rest_x);
        seen.push((frame.fk.is_some(), frame.q[knee], (x * 1e3).round() / 1e3));
    });
    (seen, count)
}

#[test]
fn motion_fk_skips_frames_with_missing_values() {
    let (seen, count) = policy_run(&gappy_trajectory(true), motion::Missing::Skip);
    assert_eq!((seen[0].0, seen[0].1, seen[0].2), (true, -0.5, 10.0));
    assert!(!seen[1].0);
    assert_eq!((count.values, count.frames), (2, 1));
    // Without a root pose every frame is skipped (6 root values each, plus the knee).
    let (seen, count) = policy_run(&gappy_trajectory(false), motion::Missing::Skip);
    assert!(seen.iter().all(|s| !s.0));
    assert_eq!((count.values, count.frames), (13, 2));
}

#[test]
fn motion_fk_origin_places_an_absent_root_at_the_origin() {
    let (seen, count) = policy_run(&gappy_trajectory(false), motion::Missing::Origin);
    assert_eq!((seen[0].0, seen[0].2), (true, 0.0));
    assert!(!seen[1].0);
    assert_eq!((count.values, count.frames), (1, 1));
}

#[test]
fn motion_fk_zero_and_hold_fill_missing_values() {
    let t = gappy_trajectory(true);
    let (zero, count) = policy_run(&t, motion::Missing::Zero);
    assert_eq!((zero[1].0, zero[1].1, zero[1].2), (true, 0.0, 0.0));
    assert_eq!((count.values, count.frames), (2, 1));
    let (hold, count) = policy_run(&t, motion::Missing::Hold);
    assert_eq!((hold[1].0, hold[1].1, hold[1].2), (true, -0.5, 10.0));
    assert_eq!((count.values, count.frames), (2, 1));
}

#[test]
fn joints_not_in_names_the_joints_the_tree_lacks() {
    let tree = crate::model::reference_model();
    let t = gappy_trajectory(true);
    assert_eq!(motion::joints_not_in(&tree, &t), ["not_in_the_model"]);
}
