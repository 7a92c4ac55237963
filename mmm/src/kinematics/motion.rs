//! Forward kinematics over a motion's frames: one loop for every export and view, with an explicit
//! [`Missing`] policy for the values a frame lacks.
//!
//! A frame lacks a value when a joint of the trajectory that the tree has is NaN (a sensor has no
//! sample at that time) or not finite, or when a root pose component is; a trajectory may also have
//! no root pose at all (no `ModelPose` sensor). Joints of the trajectory that the tree lacks are
//! ignored ([`joints_not_in`] names them); tree joints the trajectory lacks stay at 0.
//!
//! ```
//! use mmm::kinematics::motion::{MotionFk, Missing};
//! use mmm::JointTrajectory;
//!
//! let tree = mmm::model::scaled_reference_model(1.75, 70.0);
//! let t = JointTrajectory {
//!     joints: vec!["LKx_joint".into()],
//!     timesteps_s: vec![0.0, 0.01],
//!     values: vec![-0.5, f64::NAN],
//!     ..Default::default()
//! };
//! let mut evaluated = Vec::new();
//! let missing = MotionFk::new(&tree, &t, Missing::Origin).for_each(|frame| {
//!     evaluated.push(frame.fk.is_some());
//! });
//! assert_eq!(evaluated, [true, false]); // the second frame has no knee value
//! assert_eq!((missing.values, missing.frames), (1, 1));
//! ```

use super::{FkWorkspace, KinematicTree, ModelPose};
use crate::motion::{JointTrajectory, MarkerSensor, Motion, SensorInfo};

/// What FK over a motion does with a missing value (NaN or not finite) and with an absent root
/// pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Missing {
    /// A frame with a missing joint or root value is skipped (no FK); so is every frame of a
    /// trajectory without a root pose. For outputs that leave a gap (virtual marker sensors, CSV).
    Skip,
    /// A frame with a missing joint or root value is skipped (no FK); a trajectory without a root
    /// pose has its root at the world origin, unrotated (a skeleton is still worth seeing).
    Origin,
    /// A missing joint or root value is 0, an absent root pose is the origin; every frame gets FK.
    /// For formats that cannot hold a gap (BVH).
    Zero,
    /// A missing joint or root value keeps the previous frame's value (0 before the first); an
    /// absent root pose is the origin; every frame gets FK. For robots, whose joints should not
    /// jump to 0.
    Hold,
}

impl Missing {
    /// The root pose of a trajectory that has none: NaN (so the frame counts as incomplete) when
    /// such frames are skipped, else the origin.
    fn absent_root(self) -> [f64; 3] {
        match self {
            Missing::Skip => [f64::NAN; 3],
            Missing::Origin | Missing::Zero | Missing::Hold => [0.0; 3],
        }
    }

    /// Puts `value` into `slot` as the policy says; returns whether the value was missing.
    fn apply(self, slot: &mut f64, value: f64) -> bool {
        let finite = value.is_finite();
        match self {
            // The frame is skipped anyway: the slot may take the NaN.
            Missing::Skip | Missing::Origin => *slot = value,
            Missing::Zero => *slot = if finite { value } else { 0.0 },
            Missing::Hold if finite => *slot = value,
            Missing::Hold => {}
        }
        !finite
    }

    /// Whether a frame with a missing value is skipped rather than filled in.
    fn skips(self) -> bool {
        matches!(self, Missing::Skip | Missing::Origin)
    }
}

/// How many values FK over a motion found missing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MissingCount {
    /// Missing joint and root values (an absent root pose counts 6 per frame under
    /// [`Missing::Skip`], none otherwise).
    pub values: usize,
    /// Frames with at least one missing value: skipped, zero-filled or held, by the policy.
    pub frames: usize,
}

/// One frame of FK over a motion.
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// The frame index in the trajectory.
    pub index: usize,
    /// The joint vector (tree DoF order) FK ran with, missing values filled in by the policy
    /// (NaN in a skipped frame).
    pub q: &'a [f64],
    /// The workspace after FK; `None` when the policy skipped the frame.
    pub fk: Option<&'a FkWorkspace>,
}

/// Forward kinematics of a tree over a joint trajectory, frame by frame.
#[derive(Debug, Clone, Copy)]
pub struct MotionFk<'a> {
    tree: &'a KinematicTree,
    trajectory: &'a JointTrajectory,
    missing: Missing,
    points_only: bool,
}

impl<'a> MotionFk<'a> {
    /// FK of `tree` over `trajectory` with the `missing` policy, every node evaluated.
    pub fn new(tree: &'a KinematicTree, trajectory: &'a JointTrajectory, missing: Missing) -> Self {
        MotionFk {
            tree,
            trajectory,
            missing,
            points_only: false,
        }
    }

    /// Evaluate only what the attached points need ([`KinematicTree::forward_points`]): faster for
    /// virtual markers; transforms of the skipped nodes are not up to date.
    pub fn points_only(self) -> Self {
        MotionFk {
            points_only: true,
            ..self
        }
    }

    /// Runs FK frame by frame, calling `visit` after each frame, and counts the missing values.
    pub fn for_each(self, mut visit: impl FnMut(Frame<'_>)) -> MissingCount {
        let (tree, t) = (self.tree, self.trajectory);
        let columns: Vec<Option<usize>> = t.joints.iter().map(|j| tree.joint_index(j)).collect();
        let mut ws = tree.workspace();
        let mut q = vec![0.0; tree.dof_count()];
        let mut root = [0.0; 6]; // position (mm), then rotation (rpy rad)
        let mut count = MissingCount::default();
        for index in 0..t.frames() {
            let mut missing = self.root_at(index, &mut root);
            for (&value, column) in t.frame(index).iter().zip(&columns) {
                if let Some(dof) = column {
                    missing += usize::from(self.missing.apply(&mut q[*dof], value));
                }
            }
            count.values += missing;
            count.frames += usize::from(missing > 0);
            let skipped = missing > 0 && self.missing.skips();
            if !skipped {
                self.forward(&root, &q, &mut ws);
            }
            let fk = (!skipped).then_some(&ws);
            visit(Frame { index, q: &q, fk });
        }
        count
    }

    /// Puts the root pose of frame `i` into `root` by the policy; returns the missing components.
    fn root_at(&self, i: usize, root: &mut [f64; 6]) -> usize {
        let t = self.trajectory;
        let absent = self.missing.absent_root();
        let position = t.root_position_mm.as_ref().map_or(absent, |p| p[i]);
        let rotation = t.root_rotation_rpy_rad.as_ref().map_or(absent, |r| r[i]);
        root.iter_mut()
            .zip(position.iter().chain(&rotation))
            .map(|(slot, &value)| usize::from(self.missing.apply(slot, value)))
            .sum()
    }

    fn forward(&self, root: &[f64; 6], q: &[f64], ws: &mut FkWorkspace) {
        let pose = ModelPose::new([root[0], root[1], root[2]], [root[3], root[4], root[5]]);
        if self.points_only {
            self.tree.forward_points(&pose, q, ws);
        } else {
            self.tree.forward(&pose, q, ws);
        }
    }
}

/// The joints of `trajectory` that `tree` does not have (FK over the motion ignores them).
pub fn joints_not_in<'t>(tree: &KinematicTree, trajectory: &'t JointTrajectory) -> Vec<&'t str> {
    trajectory
        .joints
        .iter()
        .filter(|j| tree.joint_index(j).is_none())
        .map(String::as_str)
        .collect()
}

/// The world position (mm) of every joint of the motion that `tree` has, over the motion's
/// frames: the joint names and frames × joints positions, NaN in frames with a missing root or
/// joint value ([`Missing::Skip`]); the columns of `mmm convert --csv joint-positions`.
pub fn joint_positions(motion: &Motion, tree: &KinematicTree) -> (Vec<String>, Vec<[f64; 3]>) {
    let t = motion.joint_trajectory();
    let nodes: Vec<(String, usize)> = t
        .joints
        .iter()
        .filter_map(|j| tree.node_index(j).map(|n| (j.clone(), n)))
        .collect();
    let mut positions_mm = Vec::with_capacity(t.frames() * nodes.len());
    MotionFk::new(tree, &t, Missing::Skip).for_each(|frame| {
        positions_mm.extend(nodes.iter().map(|(_, node)| {
            frame
                .fk
                .map_or([f64::NAN; 3], |ws| ws.node_origin_mm(*node).coords.into())
        }));
    });
    (
        nodes.into_iter().map(|(name, _)| name).collect(),
        positions_mm,
    )
}

/// The virtual markers of `tree` (already scaled to the subject) over the motion's frames, as a
/// `MoCapMarker` sensor: what a capture of the model would record. Frames with a missing root or
/// joint value, and every frame of a motion without a root pose, have no marker samples
/// ([`Missing::Skip`]).
pub fn virtual_markers(motion: &Motion, tree: &KinematicTree) -> MarkerSensor {
    let t = motion.joint_trajectory();
    let labels: Vec<String> = tree.points().iter().map(|p| p.name.clone()).collect();
    let n = labels.len();
    let mut positions_mm = Vec::with_capacity(t.frames() * n);
    let mut present = Vec::with_capacity(t.frames() * n);
    MotionFk::new(tree, &t, Missing::Skip).for_each(|frame| {
        match frame.fk {
            Some(ws) => positions_mm.extend(ws.points_world_mm().iter().map(|p| [p.x, p.y, p.z])),
            None => positions_mm.extend(std::iter::repeat_n([f64::NAN; 3], n)),
        }
        present.extend(std::iter::repeat_n(frame.fk.is_some(), n));
    });
    let info = SensorInfo {
        version: Some("1.0".into()),
        ..Default::default()
    };
    MarkerSensor {
        info,
        labels,
        timesteps_s: t.timesteps_s,
        positions_mm,
        present,
        ..Default::default()
    }
}
