//! The FK program of a tree, compiled once when the tree is built: one specialised step per
//! node and the joint angles whose sines and cosines the steps use. [`super::fk`] runs it.

use nalgebra::{Matrix3, Vector3};

use super::node::{JointKind, Node};

/// How a node's joint value is obtained from the DoF vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum ValueSource {
    None,
    Dof(usize),
    Mimic {
        dof: usize,
        multiplier: f64,
        offset: f64,
    },
}

/// One precompiled FK step per node, in node order.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Step {
    pub(super) parent: Option<usize>,
    /// For prismatic joints (rotations take their angle from [`Program::angles`]).
    pub(super) value: ValueSource,
    pub(super) kind: StepKind,
}

/// The FK program of a tree: its steps, and the source of every joint angle whose sine and cosine
/// the steps use (`StepKind` variants name their angle by slot in this list).
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct Program {
    pub(super) steps: Vec<Step>,
    pub(super) angles: Vec<ValueSource>,
    /// Steps that some attached point depends on (its node and the node's ancestors), in order.
    pub(crate) point_steps: Vec<usize>,
    /// The angles of those steps take the slots `0..point_angles`, so that point-only FK computes
    /// one contiguous run of sines and cosines.
    pub(super) point_angles: usize,
}

/// The node's transform, specialised: in the MMM model 30 segments only translate and 79 of 94
/// joints turn about a coordinate axis right after a translation, so most steps skip the general
/// matrix product.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum StepKind {
    /// A fixed link whose pre-transform only translates.
    Translate(Vector3<f64>),
    /// A revolute joint about x, y or z with no pre-transform; its angle slot.
    RotX(usize),
    RotY(usize),
    RotZ(usize),
    /// A revolute joint about x, y or z after a translation-only pre-transform.
    TranslateRotX(Vector3<f64>, usize),
    TranslateRotY(Vector3<f64>, usize),
    TranslateRotZ(Vector3<f64>, usize),
    /// Anything else: rotated pre-transforms, skew axes, prismatic joints.
    General(Box<GeneralStep>),
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct GeneralStep {
    pub(super) pre_rotation: Matrix3<f64>,
    pub(super) pre_translation_mm: Vector3<f64>,
    pub(super) motion: Motion,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Motion {
    None,
    RotX(usize),
    RotY(usize),
    RotZ(usize),
    Rot(Vector3<f64>, usize),
    Slide(Vector3<f64>),
}

/// `point_nodes`: the nodes that carry attached points.
pub(crate) fn compile(
    nodes: &[Node],
    node_dofs: &[Option<usize>],
    point_nodes: &[usize],
) -> Program {
    let needed = needed_by_points(nodes, point_nodes);
    let revolute = |n: &Node| matches!(n.joint, JointKind::Revolute { .. });
    // Angle slots: first the revolute joints that points depend on, then the others.
    let mut slots = vec![usize::MAX; nodes.len()];
    let mut angles = Vec::new();
    for pass in [true, false] {
        for (i, node) in nodes.iter().enumerate() {
            if revolute(node) && needed[i] == pass {
                slots[i] = angles.len();
                angles.push(value_source(node, node_dofs[i], node_dofs));
            }
        }
    }
    let point_angles = nodes
        .iter()
        .zip(&needed)
        .filter(|(n, &k)| k && revolute(n))
        .count();
    let steps = nodes
        .iter()
        .enumerate()
        .map(|(i, node)| Step {
            parent: node.parent,
            value: value_source(node, node_dofs[i], node_dofs),
            kind: step_kind(node, slots[i]),
        })
        .collect();
    let point_steps = (0..nodes.len()).filter(|&i| needed[i]).collect();
    Program {
        steps,
        angles,
        point_steps,
        point_angles,
    }
}

/// Which nodes the attached points depend on: their nodes and every ancestor.
fn needed_by_points(nodes: &[Node], point_nodes: &[usize]) -> Vec<bool> {
    let mut needed = vec![false; nodes.len()];
    for &start in point_nodes {
        let mut node = Some(start);
        while let Some(i) = node.filter(|&i| i < nodes.len() && !needed[i]) {
            needed[i] = true;
            node = nodes[i].parent;
        }
    }
    needed
}

fn value_source(node: &Node, own_dof: Option<usize>, node_dofs: &[Option<usize>]) -> ValueSource {
    let mimic_dof = node
        .mimic
        .and_then(|m| node_dofs.get(m.source).copied().flatten().map(|d| (d, m)));
    match (own_dof, mimic_dof) {
        (Some(dof), _) => ValueSource::Dof(dof),
        (None, Some((dof, m))) => ValueSource::Mimic {
            dof,
            multiplier: m.multiplier,
            offset: m.offset,
        },
        (None, None) => ValueSource::None,
    }
}

/// The specialised step of `node`; `slot` is its angle slot if it is revolute.
fn step_kind(node: &Node, slot: usize) -> StepKind {
    let rotation = *node.pre_transform_mm.rotation.matrix();
    let t = node.pre_transform_mm.translation.vector;
    let translation_only = rotation == Matrix3::identity();
    let coordinate_axis = match node.joint {
        JointKind::Revolute { axis } => [Vector3::x(), Vector3::y(), Vector3::z()]
            .iter()
            .position(|a| *a == *axis),
        _ => None,
    };
    match (
        translation_only,
        &node.joint,
        coordinate_axis,
        t == Vector3::zeros(),
    ) {
        (true, JointKind::Fixed, _, _) => StepKind::Translate(t),
        (true, _, Some(0), true) => StepKind::RotX(slot),
        (true, _, Some(1), true) => StepKind::RotY(slot),
        (true, _, Some(2), true) => StepKind::RotZ(slot),
        (true, _, Some(0), false) => StepKind::TranslateRotX(t, slot),
        (true, _, Some(1), false) => StepKind::TranslateRotY(t, slot),
        (true, _, Some(2), false) => StepKind::TranslateRotZ(t, slot),
        _ => {
            let motion = match (node.joint, coordinate_axis) {
                (JointKind::Fixed, _) => Motion::None,
                (JointKind::Revolute { .. }, Some(0)) => Motion::RotX(slot),
                (JointKind::Revolute { .. }, Some(1)) => Motion::RotY(slot),
                (JointKind::Revolute { .. }, Some(2)) => Motion::RotZ(slot),
                (JointKind::Revolute { axis }, _) => Motion::Rot(axis.into_inner(), slot),
                (JointKind::Prismatic { axis }, _) => Motion::Slide(axis.into_inner()),
            };
            StepKind::General(Box::new(GeneralStep {
                pre_rotation: rotation,
                pre_translation_mm: t,
                motion,
            }))
        }
    }
}
