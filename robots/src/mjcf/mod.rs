//! MuJoCo MJCF models (`<mujoco>`) as robots: the body tree and its joints become a
//! [`KinematicTree`](mmm::kinematics::KinematicTree) in mm and rad, without MuJoCo and without
//! opening mesh files.
//!
//! # Supported
//! - `<compiler angle="degree|radian" eulerseq autolimits>`: MJCF's default angle unit is
//!   **degree** (joint ranges of hinges, `axisangle`, `euler`); `autolimits` (default true) makes a
//!   joint with a `range` limited unless it says `limited="false"`.
//! - `<default>` classes, nested; `class` on elements and `childclass` on bodies and frames,
//!   inherited down. An attribute comes from the element, else its class (which inherits from its
//!   parent classes), else the nearest `childclass`, else the top-level default (`main`).
//! - Bodies under `<worldbody>` with `pos` and one orientation: `quat` (w x y z, normalised),
//!   `axisangle`, `euler` (with `eulerseq`: lower-case axes rotate with the frame, upper-case axes
//!   stay fixed), `xyaxes`, `zaxis`; `<frame>`s, whose transform composes into their children.
//! - `<include file>`, relative to the main model's folder, up to [`MAX_INCLUDE_DEPTH`] levels.
//! - Joints: `hinge` (the default type) and `slide` with `axis`, `pos` (the anchor) and `ref`
//!   (joint values are MuJoCo's `qpos`: a hinge turns by `qpos − ref`); several joints in one body
//!   become a chain of nodes. Ranges are converted to rad (hinge) or mm (slide).
//! - `<freejoint/>` and `type="free"` on a top-level body: the floating base
//!   ([`crate::FloatingBase`]). That body is the root of the tree and its world pose is the base
//!   transform given to FK (at rest: the body's `pos`/`quat`). Without a free joint the root is
//!   the fixed `world` body.
//! - `<equality><joint joint1 joint2 polycoef>` with a linear polynomial: `joint1` becomes a
//!   [`Mimic`](mmm::kinematics::Mimic) of `joint2` (multiplier `polycoef[1]`, offset
//!   `polycoef[0]`, shifted by the joints' `ref`s) under [`MimicMode::Enforce`].
//! - Sites: fixed nodes on their body with their full pose, listed as links after the bodies, so
//!   FK reports them and TCP profiles can name them. Geoms are kept as plain data
//!   ([`MjcfGeom`]) for drawing; mesh files are never opened.
//!
//! # Refused (a typed [`MjcfError`], never a silent fix)
//! `ball` joints (our kinematics has 1-DoF joints only), free joints not on a top-level body or
//! beside other joints of their body, more than one free joint, bodies or sites on the world
//! beside a floating base, `<replicate>`, `<attach>`, `<composite>`, `<flexcomp>`, joints inside a
//! `<frame>`, `compiler coordinate="global"`, joint equalities with non-zero quadratic or higher
//! coefficients or without `joint2`, unknown classes, missing includes, malformed numbers.
//!
//! Limits: files of at most [`mmm::file::MAX_MODEL_BYTES`], elements nested at most
//! [`mmm::dom::MAX_DEPTH`] deep over the main file and its includes, includes at most
//! [`MAX_INCLUDE_DEPTH`] deep; any input gives a model or an error, never a panic (the `mjcf` fuzz
//! target checks this). Units: the tree is in mm and rad like every robot here; [`MjcfJoint`]
//! ranges and references are MuJoCo's (rad, m).
//!
//! Names: every joint, body and site has a key, its name or `#<id>` (MuJoCo's id: bodies count
//! `world` as 0, joints and sites from 0 in MuJoCo order) when unnamed. Nodes are named by the
//! joint key for joints, else the body key, else the site key; a body or site whose key collides
//! with a joint's gets a `body:` or `site:` prefix. Joint order is MuJoCo's `qpos` order
//! (bodies depth-first in document order, each body's joints in document order).
//!
//! Errors name the file and the element by its path, e.g.
//! `mujoco/worldbody/body[pelvis]/joint[2]` (a name in brackets, else the 0-based index among the
//! parent's elements of that type, nothing for the only one), or the byte offset for XML errors.
//! Elements of included files are named by their place in the merged document, with the
//! included file as the file.
//!
//! ```
//! let xml = r#"<mujoco model="arm"><worldbody>
//!   <body name="upper" pos="0 0 1"><joint name="shoulder" axis="0 1 0" range="-90 90"/>
//!     <body name="lower" pos="0 0 -0.5"><site name="tip" pos="0 0 -0.5"/></body>
//!   </body></worldbody></mujoco>"#;
//! let model = mmm_robots::mjcf::read_str(xml, mmm_robots::MimicMode::Enforce)?;
//! let robot = &model.robot;
//! assert_eq!(robot.tree().upper_limits(), [std::f64::consts::FRAC_PI_2]); // degrees by default
//! let mut ws = robot.tree().workspace();
//! let poses = robot.link_poses(&mmm::ModelPose::IDENTITY, &[std::f64::consts::FRAC_PI_2], &mut ws);
//! let tip = poses.iter().find(|(n, _)| n == "tip").expect("site").1;
//! assert!((tip.position_m - nalgebra::Vector3::new(-1.0, 0.0, 1.0)).norm() < 1e-12);
//! # Ok::<(), mmm_robots::mjcf::MjcfError>(())
//! ```

mod build;
mod source;
mod spatial;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use mmm::kinematics::RigidTransform;

use crate::robot::{Robot, RobotSource};
use crate::MimicMode;

/// Deepest `<include>` nesting followed (an include of an include … of the main file).
pub const MAX_INCLUDE_DEPTH: usize = 8;

/// Why an MJCF model could not be loaded. Every variant names the file (or `<string>`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MjcfError {
    /// The file (or an included file) could not be read, is no well-formed XML (or nests deeper
    /// than [`mmm::dom::MAX_DEPTH`]) or has no `<mujoco>` root.
    #[error(transparent)]
    File(#[from] crate::FileError),
    /// An `<include>` that cannot be followed: no `file`, a missing file, too deep, or in a model
    /// read from a string.
    #[error("{file}: {place}: {problem}")]
    Include {
        /// The file holding the `<include>`.
        file: String,
        /// The element path of the `<include>`.
        place: String,
        /// What is wrong.
        problem: String,
    },
    /// An attribute whose value is not what it should be (a number, a count of numbers, a keyword).
    #[error("{file}: {place}: attribute `{attribute}=\"{value}\"`: {problem}")]
    Attribute {
        /// The file of the element.
        file: String,
        /// The element path.
        place: String,
        /// The attribute's name.
        attribute: String,
        /// Its value as written (or inherited from a class), first 80 characters.
        value: String,
        /// What is wrong.
        problem: String,
    },
    /// A `class` or `childclass` naming no `<default>` class.
    #[error("{file}: {place}: unknown default class `{class}`")]
    UnknownClass {
        /// The file of the element.
        file: String,
        /// The element path.
        place: String,
        /// The class as written.
        class: String,
    },
    /// A feature our kinematics cannot represent or this loader does not read (see the module
    /// docs); refused rather than guessed.
    #[error("{file}: {place}: unsupported: {what}")]
    Unsupported {
        /// The file of the element.
        file: String,
        /// The element path.
        place: String,
        /// What is not supported.
        what: String,
    },
    /// Anything else wrong with the model: a duplicate class or name, a missing required
    /// attribute, an equality naming no joint, a tree the kinematics rejects.
    #[error("{file}: {place}: {problem}")]
    Model {
        /// The file of the element.
        file: String,
        /// The element path (`mujoco` for the model as a whole).
        place: String,
        /// What is wrong.
        problem: String,
    },
}

/// The kind of an MJCF joint this loader accepts (`ball` is refused).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MjcfJointKind {
    /// 6 DoF, `qpos` = `[x, y, z, qw, qx, qy, qz]`: the floating base.
    Free,
    /// A slide (prismatic) joint, `qpos` in m.
    Slide,
    /// A hinge (revolute) joint, `qpos` in rad.
    Hinge,
}

impl MjcfJointKind {
    /// MuJoCo's name of the type (`free`, `slide`, `hinge`).
    pub fn as_str(self) -> &'static str {
        match self {
            MjcfJointKind::Free => "free",
            MjcfJointKind::Slide => "slide",
            MjcfJointKind::Hinge => "hinge",
        }
    }
}

/// One joint of the model, in MuJoCo order.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfJoint {
    /// The name as written, empty when the file gives none.
    pub name: String,
    /// The name, or `#<joint id>` when unnamed: the joint's name in the robot's tree (a DoF, a
    /// mimic node, or the [`crate::FloatingBase`]).
    pub key: String,
    /// Its type.
    pub kind: MjcfJointKind,
    /// The key of the body it moves.
    pub body: String,
    /// `[lo, hi]` in rad (hinge) or m (slide) when the joint is limited, as MuJoCo compiles it.
    pub range: Option<[f64; 2]>,
    /// `ref`: the `qpos` at which the joint is in the file's pose (rad or m).
    pub reference: f64,
    /// Index of its first value in MuJoCo's `qpos` vector.
    pub qposadr: usize,
}

/// One `<site>`: a named frame on a body.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfSite {
    /// The name, or `#<site id>` when unnamed.
    pub key: String,
    /// The key of its body.
    pub body: String,
    /// Its link name in the robot (the key, or `site:` + key when a joint or body has that name).
    pub link: String,
    /// Its pose in the body frame, translation in mm.
    pub local_mm: RigidTransform,
}

/// One `<geom>`, kept for drawing (nothing of it enters the kinematics).
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfGeom {
    /// The name, empty when unnamed.
    pub name: String,
    /// The key of its body (`world` for geoms of the world body).
    pub body: String,
    /// `type` (`sphere` when not given): `plane`, `sphere`, `capsule`, `box`, `mesh`, ….
    pub kind: String,
    /// `size` as written (m; meaning depends on the type), after `fromto` (which sets the
    /// half-length of capsules and cylinders) is applied.
    pub size: Vec<f64>,
    /// Its pose in the body frame, translation in mm (`fromto` applied: centred, z along it).
    pub local_mm: RigidTransform,
    /// The `mesh` asset's name for mesh geoms.
    pub mesh: Option<String>,
    /// The mesh asset's `file` as written (never opened).
    pub mesh_file: Option<String>,
}

/// A loaded MJCF model: the robot plus what MuJoCo knows beyond the kinematic tree.
#[derive(Debug, Clone)]
pub struct MjcfModel {
    /// The robot (name from `<mujoco model>`); links are the bodies (with `world` when the base
    /// is fixed) in MuJoCo order, then the sites.
    pub robot: Robot,
    /// Every joint in MuJoCo order (the free joint too).
    pub joints: Vec<MjcfJoint>,
    /// Body keys in MuJoCo body-id order, `world` first.
    pub bodies: Vec<String>,
    /// Every site in MuJoCo order.
    pub sites: Vec<MjcfSite>,
    /// Every geom in document order.
    pub geoms: Vec<MjcfGeom>,
    /// MuJoCo's `nq`: the length of `qpos`.
    pub nq: usize,
}

/// Loads an MJCF file as a robot.
pub fn load_file(path: impl AsRef<Path>, mimic: MimicMode) -> Result<Robot, MjcfError> {
    read_file(path, mimic).map(|m| m.robot)
}

/// Loads an MJCF document as a robot; errors name `<string>`; `<include>` is refused (there is no
/// folder to resolve it in).
pub fn load_str(xml: &str, mimic: MimicMode) -> Result<Robot, MjcfError> {
    read_str(xml, mimic).map(|m| m.robot)
}

/// Reads an MJCF file (following its includes) into a model.
pub fn read_file(path: impl AsRef<Path>, mimic: MimicMode) -> Result<MjcfModel, MjcfError> {
    let path = path.as_ref();
    let read = |p: &Path| mmm::file::read_regular(p, mmm::file::MAX_MODEL_BYTES);
    let doc = source::Document::load(path, &read)?;
    build::build(&doc, mimic, RobotSource::File(path.to_path_buf()))
}

/// An MJCF model whose files `read` gives (a shipped model's, compiled in), as `source`.
pub(crate) fn read_with(
    path: &Path,
    read: &source::ReadFn<'_>,
    mimic: MimicMode,
    robot_source: RobotSource,
) -> Result<MjcfModel, MjcfError> {
    let doc = source::Document::load(path, read)?;
    build::build(&doc, mimic, robot_source)
}

/// Reads an MJCF document into a model, like [`load_str`].
pub fn read_str(xml: &str, mimic: MimicMode) -> Result<MjcfModel, MjcfError> {
    let doc = source::Document::from_str(xml)?;
    build::build(&doc, mimic, RobotSource::Embedded(PathBuf::new()))
}

/// Whether the file's first element is `<mujoco>` (reads at most 4 KiB; `false` when unreadable).
pub fn is_mjcf_file(path: impl AsRef<Path>) -> bool {
    use std::io::Read;
    let mut head = Vec::with_capacity(4096);
    let read = std::fs::File::open(path.as_ref()).and_then(|f| f.take(4096).read_to_end(&mut head));
    read.is_ok() && source::first_element(&head).as_deref() == Some("mujoco")
}
