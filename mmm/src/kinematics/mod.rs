//! One kinematic-tree type for the MMM reference model and for robots, with forward kinematics
//! into a reusable workspace and analytic Jacobians.
//!
//! - [`KinematicTree`]: flat arrays of [`Node`]s in topological order (parent index < child
//!   index), each with a pre-joint [`RigidTransform`] (mm), a [`JointKind`] (fixed, revolute,
//!   prismatic), [`Limits`] (rad or mm), an optional [`Mimic`] relation, mass and CoM; plus
//!   [`AttachedPoint`]s (virtual markers, TCPs) with offsets in their node's frame.
//! - Degrees of freedom are the movable, non-mimic nodes in node order; `q` vectors are indexed by
//!   [`KinematicTree::joint_index`].
//! - [`KinematicTree::forward`] fills an [`FkWorkspace`] with the world transform of every node and
//!   the world position of every point, without allocating. The root pose is a [`ModelPose`]
//!   (position mm, roll-pitch-yaw rad with `R = Rz·Ry·Rx`), applied before the root's
//!   pre-transform.
//! - [`KinematicTree::points_jacobian`] writes position Jacobians with respect to the 6 root-pose
//!   parameters and the DoFs into a caller-provided matrix (layout in [`jacobian`]).
//! - [`motion`]: FK over a motion's frames with one policy for missing values, and the virtual
//!   markers of a model over a motion.
//!
//! ```
//! use mmm::kinematics::{KinematicTree, ModelPose};
//! use mmm::model::reference_model;
//!
//! // The built-in model scaled to a 1.75 m, 70 kg subject, standing with the hips at 0.530 · 1750 mm.
//! let tree: KinematicTree = reference_model().scaled(1.75, 70.0);
//! let mut ws = tree.workspace();
//! let mut q = vec![0.0; tree.dof_count()];
//! let pose = ModelPose::new([0.0, 0.0, 927.5], [0.0, 0.0, 0.0]);
//! tree.forward(&pose, &q, &mut ws);
//! let ltoe = tree.point_index("LTOE").expect("marker");
//! let standing_mm = ws.point_world_mm(ltoe);
//! assert!((standing_mm.z - 32.0).abs() < 0.1); // the toe marker sits 32 mm above the floor
//!
//! // Raise the left leg: flex the hip (x axis) by 0.5 rad.
//! q[tree.joint_index("LHx_joint").expect("joint")] = 0.5;
//! tree.forward(&pose, &q, &mut ws);
//! let raised_mm = ws.point_world_mm(ltoe);
//! assert!(raised_mm.z > standing_mm.z + 50.0 && raised_mm.y > standing_mm.y);
//! ```

mod fk;
pub mod jacobian;
pub mod motion;
mod node;
mod pose;
mod program;
mod tree;
mod trig;

pub use fk::FkWorkspace;
pub use jacobian::ROOT_COLUMNS;
pub use node::{
    joint_transform, rigid_from_matrix, AttachedPoint, JointKind, Limits, Mimic, Node,
    RigidTransform,
};
pub use pose::{rpy_matrix, ModelPose};
pub use tree::{KinematicTree, TreeError};

#[cfg(test)]
mod tests;
