//! Errors of the Simox model loader: which file, where in it, what is wrong.

use std::path::PathBuf;

use crate::error::Location;
use crate::kinematics::TreeError;

/// Error of loading a Simox robot or object model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimoxError {
    /// The model file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file that was being read.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The document is malformed or describes something the loader cannot build.
    #[error("{location}: {problem}")]
    Invalid {
        /// Where: file, line, column and element path.
        location: Box<Location>,
        /// What is wrong.
        problem: SimoxProblem,
    },
}

impl SimoxError {
    /// The problem, for [`SimoxError::Invalid`].
    pub fn problem(&self) -> Option<&SimoxProblem> {
        match self {
            SimoxError::Invalid { problem, .. } => Some(problem),
            SimoxError::Io { .. } => None,
        }
    }

    /// The location, for [`SimoxError::Invalid`].
    pub fn location(&self) -> Option<&Location> {
        match self {
            SimoxError::Invalid { location, .. } => Some(location),
            SimoxError::Io { .. } => None,
        }
    }
}

/// What is wrong in a Simox document.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimoxProblem {
    /// The text is not well-formed XML; holds what is wrong.
    #[error("malformed XML: {0}")]
    Syntax(String),
    /// The root element is not `<Robot>`; holds the root's name.
    #[error("root element is <{0}>, expected <Robot>")]
    NotRobot(String),
    /// A required attribute is absent; holds its name.
    #[error("missing attribute `{0}`")]
    MissingAttribute(&'static str),
    /// A required element is absent (e.g. `TranslationDirection` of a prismatic joint); holds its
    /// name.
    #[error("missing element <{0}>")]
    MissingElement(&'static str),
    /// An attribute that must be a number does not parse as one.
    #[error("attribute `{attribute}`: `{value}` is not a number")]
    NotANumber {
        /// The attribute's name.
        attribute: String,
        /// Its value as written.
        value: String,
    },
    /// A `unit`/`units*` attribute names no unit the loader knows; holds it as written.
    #[error("unknown unit `{0}`")]
    UnknownUnit(String),
    /// A unit of the wrong quantity, e.g. an angle unit on a translation.
    #[error("unit `{unit}` is not a unit of {expected}")]
    WrongUnitKind {
        /// The unit as written.
        unit: String,
        /// The quantity the element needs (`length`, `angle`, …).
        expected: &'static str,
    },
    /// A `<Joint type>` other than revolute, prismatic or fixed; holds the type as written.
    #[error("unsupported joint type `{0}` (expected revolute, prismatic or fixed)")]
    UnsupportedJoint(String),
    /// An element the loader does not know where it stands (visualisation and other ignored
    /// elements are not this error); holds its name.
    #[error("unsupported element <{0}>")]
    UnsupportedElement(String),
    /// A once-only element of a `RobotNode` (`Transform`, `Joint`, `Physics`) appears twice; holds
    /// its name.
    #[error("element <{0}> given twice")]
    Repeated(String),
    /// A node transform is not a rigid motion (off by more than 1e-4), or a `Quaternion` is zero.
    #[error("the transform is not rigid (rotation not orthonormal, or bottom row not 0 0 0 1)")]
    NotRigid,
    /// A joint axis or translation direction is the zero vector.
    #[error("the joint axis has zero length")]
    ZeroAxis,
    /// A joint's lower limit is above its upper limit.
    #[error("joint limits {lo}..{hi} are not ordered")]
    Limits {
        /// Lower limit, rad (revolute) or mm (prismatic).
        lo: f64,
        /// Upper limit, in the same unit.
        hi: f64,
    },
    /// Two `RobotNode`s share a name; holds it.
    #[error("two RobotNodes are named `{0}`")]
    DuplicateNode(String),
    /// A `<Child name>` names no node of the robot; holds the name.
    #[error("child `{0}` is not a RobotNode of this robot")]
    UnknownChild(String),
    /// A node is listed as the child of two nodes; holds its name.
    #[error("node `{0}` is a child of two nodes")]
    TwoParents(String),
    /// The `RootNode` attribute names no node of the robot; holds the name.
    #[error("RootNode `{0}` is not defined")]
    UnknownRoot(String),
    /// A node is not connected to the root (not reached through `<Child>` links); holds its name.
    #[error("node `{0}` is not reachable from the root node")]
    Unreachable(String),
    /// A `PropagateJointValue` target is unknown, not movable, or part of a cycle; holds its name.
    #[error("PropagateJointValue: `{0}` is not a movable joint of this robot, or the propagation is circular")]
    Propagation(String),
    /// A `ChildFromRobot` in a model read from a string, where there is no directory to resolve
    /// the included file against.
    #[error("ChildFromRobot needs the including file's path; load the model from a file")]
    IncludeWithoutFile,
    /// A file includes itself, directly or through other files; holds the file.
    #[error("ChildFromRobot includes {} recursively", .0.display())]
    IncludeCycle(PathBuf),
    /// `ChildFromRobot` includes nest deeper than the loader allows; holds that limit.
    #[error("ChildFromRobot includes nest deeper than {0} files")]
    IncludeTooDeep(usize),
    /// One file is included twice; holds the file.
    #[error("{} is included twice (its RobotNodes would be defined twice)", .0.display())]
    IncludedTwice(PathBuf),
    /// The model with its includes has more nodes than the loader allows; holds that limit.
    #[error("more than {0} RobotNodes with the included files")]
    TooManyNodes(usize),
    /// An included file could not be read.
    #[error("cannot read included file {}: {message}", path.display())]
    Include {
        /// The included file, resolved against the including file's directory.
        path: PathBuf,
        /// Why it could not be read.
        message: String,
    },
    /// The nodes do not make a valid kinematic tree.
    #[error("{0}")]
    Tree(#[from] TreeError),
}
