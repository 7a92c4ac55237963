//! The parts of a kinematic tree: nodes with their joints, limits and mimics, points attached to
//! them, and rigid transforms.

use nalgebra::{IsometryMatrix3, Matrix3, Matrix4, Rotation3, Translation3, Unit, Vector3};

/// A rigid transform stored as a rotation matrix and a translation in mm.
///
/// A matrix (not a quaternion) keeps numbers read from model files exact and makes composition in
/// the FK loop cheap.
pub type RigidTransform = IsometryMatrix3<f64>;

/// How a node moves relative to its pre-joint frame.
///
/// A URDF `continuous` joint is a [`JointKind::Revolute`] with infinite limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// No motion: the node is a fixed link carrying its pre-joint transform.
    Fixed,
    /// Rotation by the joint value (rad) about `axis`, given in the node's pre-joint frame.
    Revolute {
        /// Unit rotation axis in the pre-joint frame; positive values turn right-handed about it.
        axis: Unit<Vector3<f64>>,
    },
    /// Translation by the joint value (mm) along `axis`, given in the node's pre-joint frame.
    Prismatic {
        /// Unit translation direction in the pre-joint frame.
        axis: Unit<Vector3<f64>>,
    },
}

impl JointKind {
    /// Revolute or prismatic.
    pub fn is_movable(&self) -> bool {
        !matches!(self, JointKind::Fixed)
    }

    /// The joint axis in the node's pre-joint frame, if the joint moves.
    pub fn axis(&self) -> Option<Unit<Vector3<f64>>> {
        match self {
            JointKind::Fixed => None,
            JointKind::Revolute { axis } | JointKind::Prismatic { axis } => Some(*axis),
        }
    }
}

/// A joint driven by another one: `value = multiplier · value(source) + offset`.
///
/// A mimic joint is not a degree of freedom of its own; its limits are informational.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mimic {
    /// Node index of the driving joint; it must be movable and not itself a mimic.
    pub source: usize,
    /// Factor applied to the source joint's value (dimensionless when both joints are of the
    /// same kind).
    pub multiplier: f64,
    /// rad for a revolute mimic joint, mm for a prismatic one.
    pub offset: f64,
}

/// Joint limits: rad for revolute joints, mm for prismatic joints; `lo == hi` locks the joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower bound, rad or mm; may be `-∞`.
    pub lo: f64,
    /// Upper bound, rad or mm; may be `+∞`; never below `lo` in a valid tree.
    pub hi: f64,
}

impl Limits {
    /// `0..0`: the joint cannot move (used for fixed links and frozen joints).
    pub const LOCKED: Limits = Limits { lo: 0.0, hi: 0.0 };
    /// `-∞..+∞`: no limits (URDF `continuous` joints).
    pub const UNBOUNDED: Limits = Limits {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `value` clamped into `[lo, hi]`.
    pub fn clamp(&self, value: f64) -> f64 {
        value.max(self.lo).min(self.hi)
    }

    /// Whether `value` lies in `[lo, hi]` (bounds included; `false` for NaN).
    pub fn contains(&self, value: f64) -> bool {
        self.lo <= value && value <= self.hi
    }
}

/// One node (link + the joint that moves it) of a [`KinematicTree`](super::KinematicTree).
///
/// World pose: `world(parent) · pre_transform_mm · joint(value)`; the root's parent frame is the
/// model pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Node (and joint) name, unique within the tree; motions refer to joints by it.
    pub name: String,
    /// Index of the parent node; `None` only for the root (index 0).
    pub parent: Option<usize>,
    /// Pre-joint transform relative to the parent node's frame, translation in mm.
    pub pre_transform_mm: RigidTransform,
    /// The joint that moves this node relative to its pre-joint frame.
    pub joint: JointKind,
    /// Joint limits, rad or mm; [`Limits::LOCKED`] for fixed nodes.
    pub limits: Limits,
    /// Set when this joint follows another one instead of being a DoF of its own.
    pub mimic: Option<Mimic>,
    /// Segment mass, kg; `None` when the model gives none.
    pub mass_kg: Option<f64>,
    /// Centre of mass in the node frame, mm.
    pub com_mm: Option<Vector3<f64>>,
}

impl Node {
    /// A fixed node with identity transform and no mass.
    pub fn fixed(name: impl Into<String>, parent: Option<usize>) -> Self {
        Node {
            name: name.into(),
            parent,
            pre_transform_mm: RigidTransform::identity(),
            joint: JointKind::Fixed,
            limits: Limits::LOCKED,
            mimic: None,
            mass_kg: None,
            com_mm: None,
        }
    }
}

/// A point fixed in a node frame: a virtual marker, a TCP, a sensor position.
#[derive(Debug, Clone, PartialEq)]
pub struct AttachedPoint {
    /// Point name, unique among the tree's points (e.g. the marker label).
    pub name: String,
    /// Index of the node the point is fixed to.
    pub node: usize,
    /// Position in that node's frame, mm.
    pub offset_mm: Vector3<f64>,
}

/// The transform a joint adds at value `value` (rad or mm).
pub fn joint_transform(joint: &JointKind, value: f64) -> RigidTransform {
    match joint {
        JointKind::Fixed => RigidTransform::identity(),
        JointKind::Revolute { axis } => RigidTransform::from_parts(
            Translation3::identity(),
            Rotation3::from_axis_angle(axis, value),
        ),
        JointKind::Prismatic { axis } => RigidTransform::from_parts(
            Translation3::from(axis.into_inner() * value),
            Rotation3::identity(),
        ),
    }
}

/// The rigid transform nearest to a homogeneous 4×4 matrix whose rotation part is orthonormal to
/// within `tolerance` (max |RᵀR − I|), or `None` when it is not rigid: bottom row not (0, 0, 0, 1),
/// a reflection, shear or scale, or non-finite numbers.
///
/// Model files write rotations with 4–6 digits; projecting them onto the nearest rotation keeps
/// the analytic Jacobians exact.
pub fn rigid_from_matrix(m: &Matrix4<f64>, tolerance: f64) -> Option<RigidTransform> {
    if m.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let bottom = m.fixed_view::<1, 4>(3, 0);
    if (bottom - nalgebra::RowVector4::new(0.0, 0.0, 0.0, 1.0)).amax() > tolerance {
        return None;
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    if (r.transpose() * r - Matrix3::identity()).amax() > tolerance || r.determinant() <= 0.0 {
        return None;
    }
    let rotation = nearest_rotation(&r)?;
    let t = Vector3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Some(RigidTransform::from_parts(Translation3::from(t), rotation))
}

/// Polar decomposition: the rotation `U·Vᵀ` of the SVD `R = U·Σ·Vᵀ`.
fn nearest_rotation(r: &Matrix3<f64>) -> Option<Rotation3<f64>> {
    if *r == Matrix3::identity() {
        return Some(Rotation3::identity());
    }
    let svd = r.svd(true, true);
    let rot = svd.u? * svd.v_t?;
    (rot.determinant() > 0.0).then(|| Rotation3::from_matrix_unchecked(rot))
}
