//! A robot: its kinematic tree (mm, rad), link names, joint and velocity limits, and where it
//! came from.

use std::path::PathBuf;

use nalgebra::{Matrix3, Vector3};

use mmm::kinematics::{
    AttachedPoint, FkWorkspace, JointKind, KinematicTree, ModelPose, RigidTransform, TreeError,
};

/// Where a robot model was loaded from.
#[derive(Debug, Clone, PartialEq)]
pub enum RobotSource {
    /// A file on disk.
    File(PathBuf),
    /// A model shipped in the binary, by its path inside `robots/models/`.
    Embedded(PathBuf),
    /// Built in code (the MMM reference model as a robot).
    BuiltIn(String),
}

impl RobotSource {
    /// The path to write as the `Model` of a robot motion.
    pub fn model_path(&self) -> String {
        match self {
            RobotSource::File(p) => p.display().to_string(),
            RobotSource::Embedded(p) => format!("robots/models/{}", p.display()),
            RobotSource::BuiltIn(name) => name.clone(),
        }
    }
}

/// A robot ready for kinematics. Lengths are mm inside (the `mmm` kinematics convention); the
/// FK report converts to metres.
///
/// The root link is fixed in the tree; a floating base is the [`ModelPose`] passed to FK.
#[derive(Debug, Clone)]
pub struct Robot {
    name: String,
    source: RobotSource,
    tree: KinematicTree,
    /// (link name, node index) in file order.
    links: Vec<(String, usize)>,
    /// Per DoF: rad/s (revolute) or mm/s (prismatic); infinite when the file gives none.
    velocity_limits: Vec<f64>,
    /// Per DoF: rad/s² or mm/s²; infinite when not given (URDF 1.2 `acceleration`, profile default).
    acceleration_limits: Vec<f64>,
    /// The 6-DoF joint of the file that places the root (MJCF `<freejoint>`), if any.
    floating_base: Option<FloatingBase>,
    /// How many of the last `links` are sites (MJCF), not bodies.
    site_links: usize,
}

/// A floating base the model file declares as a joint (MJCF `<freejoint>`): its value is the root
/// transform passed to FK ([`Robot::link_poses_from`]), not a DoF of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct FloatingBase {
    /// The joint's key: its name, or `#<joint id>` when the file gives none.
    pub joint: String,
    /// The root's pose in the world when the file's joints are at rest (MJCF `qpos0`: the body's
    /// `pos` and orientation), translation in mm.
    pub rest_mm: RigidTransform,
}

/// A link's world pose: position in metres and rotation matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPose {
    /// The link frame's origin in the world frame, m.
    pub position_m: Vector3<f64>,
    /// The link frame's orientation: columns are its axes in world coordinates.
    pub rotation: Matrix3<f64>,
}

impl Robot {
    pub(crate) fn new(
        name: String,
        source: RobotSource,
        tree: KinematicTree,
        links: Vec<(String, usize)>,
        velocity_limits: Vec<f64>,
    ) -> Self {
        let acceleration_limits = vec![f64::INFINITY; velocity_limits.len()];
        Robot {
            name,
            source,
            tree,
            links,
            velocity_limits,
            acceleration_limits,
            floating_base: None,
            site_links: 0,
        }
    }

    /// A robot from any kinematic tree (every node is a link), e.g. the MMM reference model.
    pub fn from_tree(name: impl Into<String>, source: RobotSource, tree: KinematicTree) -> Self {
        let links = tree
            .nodes()
            .iter()
            .enumerate()
            .map(|(i, n)| (n.name.clone(), i))
            .collect();
        let velocity_limits = vec![f64::INFINITY; tree.dof_count()];
        Robot::new(name.into(), source, tree, links, velocity_limits)
    }

    /// The robot's name (URDF `<robot name>`, Simox `Type`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Where the robot was loaded from.
    pub fn source(&self) -> &RobotSource {
        &self.source
    }

    /// The kinematic tree: lengths in mm, angles in rad.
    pub fn tree(&self) -> &KinematicTree {
        &self.tree
    }

    /// Degrees of freedom (movable joints that are not mimics).
    pub fn dof_count(&self) -> usize {
        self.tree.dof_count()
    }

    /// Joint names in DoF order.
    pub fn joint_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.tree.joint_names()
    }

    /// Velocity limits per DoF (rad/s or mm/s; infinite when not given).
    pub fn velocity_limits(&self) -> &[f64] {
        &self.velocity_limits
    }

    /// Link names and their node indices, in file order.
    pub fn links(&self) -> &[(String, usize)] {
        &self.links
    }

    /// The links that are bodies, in file order: every link, less the sites of an MJCF model
    /// (MuJoCo's body order without `world` for a floating base; URDF link order).
    pub fn body_links(&self) -> &[(String, usize)] {
        &self.links[..self.links.len() - self.site_links]
    }

    /// Per DoF: whether the joint is prismatic (its values in mm here, m in other tools' files).
    pub fn prismatic_dofs(&self) -> Vec<bool> {
        let tree = &self.tree;
        tree.dof_nodes()
            .iter()
            .map(|&n| matches!(tree.nodes()[n].joint, JointKind::Prismatic { .. }))
            .collect()
    }

    /// The node index of a link (URDF link name, Simox node name).
    pub fn link_node(&self, name: &str) -> Option<usize> {
        self.links
            .iter()
            .find(|(n, _)| n == name)
            .map(|&(_, i)| i)
            .or_else(|| self.tree.node_index(name))
    }

    /// The tree with a point at every link origin, named by the link: a robot's "virtual
    /// markers", as the exports of markers (TRC, C3D, CSV, MCAP) write them for a robot motion.
    pub fn link_point_tree(&self) -> Result<KinematicTree, TreeError> {
        let points = self
            .links
            .iter()
            .map(|(name, node)| AttachedPoint {
                name: name.clone(),
                node: *node,
                offset_mm: Vector3::zeros(),
            })
            .collect();
        Ok(self.with_points(points)?.tree)
    }

    /// The same robot with `points` attached (TCPs for retargeting).
    pub fn with_points(&self, points: Vec<AttachedPoint>) -> Result<Robot, TreeError> {
        let tree = KinematicTree::new(self.tree.nodes().to_vec(), points)?;
        Ok(Robot {
            tree,
            ..self.clone()
        })
    }

    /// World poses of every link at base pose `base` and joint values `q` (DoF order).
    ///
    /// # Panics
    /// When `q.len() != self.dof_count()`.
    pub fn link_poses(
        &self,
        base: &ModelPose,
        q: &[f64],
        ws: &mut FkWorkspace,
    ) -> Vec<(String, LinkPose)> {
        self.link_poses_from(&base.transform(), q, ws)
    }

    /// Like [`Robot::link_poses`], with the base pose as a rigid transform (translation in mm),
    /// e.g. a [`FloatingBase`] value.
    ///
    /// # Panics
    /// When `q.len() != self.dof_count()`.
    pub fn link_poses_from(
        &self,
        base_mm: &RigidTransform,
        q: &[f64],
        ws: &mut FkWorkspace,
    ) -> Vec<(String, LinkPose)> {
        self.tree.forward_from(base_mm, q, ws);
        self.links
            .iter()
            .map(|(name, node)| {
                let tf = ws.node_world(*node);
                let pose = LinkPose {
                    position_m: tf.translation.vector / 1000.0,
                    rotation: *tf.rotation.matrix(),
                };
                (name.clone(), pose)
            })
            .collect()
    }
}

impl Robot {
    pub(crate) fn set_velocity_limits(&mut self, limits: Vec<f64>) {
        self.velocity_limits = limits;
    }

    pub(crate) fn set_acceleration_limits(&mut self, limits: Vec<f64>) {
        self.acceleration_limits = limits;
    }

    /// Acceleration limits per DoF (rad/s² or mm/s²; infinite when not given).
    pub fn acceleration_limits(&self) -> &[f64] {
        &self.acceleration_limits
    }

    /// The last `count` links are sites (MJCF), not bodies.
    pub(crate) fn set_site_links(&mut self, count: usize) {
        self.site_links = count.min(self.links.len());
    }

    pub(crate) fn set_floating_base(&mut self, base: Option<FloatingBase>) {
        self.floating_base = base;
    }

    /// The floating base the file declares (MJCF `<freejoint>`); `None` for a fixed base and for
    /// URDF and Simox robots, whose floating base is the pose given to FK.
    pub fn floating_base(&self) -> Option<&FloatingBase> {
        self.floating_base.as_ref()
    }
}

impl Robot {
    /// The same robot under another name.
    pub fn renamed(mut self, name: &str) -> Robot {
        self.name = name.to_owned();
        self
    }
}
