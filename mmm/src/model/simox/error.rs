//! Errors of the Simox model loader: which file, where in it, what is wrong.

use std::path::PathBuf;

use crate::error::Location;
use crate::kinematics::TreeError;

/// Error of loading a Simox robot or object model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimoxError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The document is malformed or describes something the loader cannot build.
    #[error("{location}: {problem}")]
    Invalid {
        location: Box<Location>,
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
    #[error("malformed XML: {0}")]
    Syntax(String),
    #[error("root element is <{0}>, expected <Robot>")]
    NotRobot(String),
    #[error("missing attribute `{0}`")]
    MissingAttribute(&'static str),
    #[error("missing element <{0}>")]
    MissingElement(&'static str),
    #[error("attribute `{attribute}`: `{value}` is not a number")]
    NotANumber { attribute: String, value: String },
    #[error("unknown unit `{0}`")]
    UnknownUnit(String),
    #[error("unit `{unit}` is not a unit of {expected}")]
    WrongUnitKind {
        unit: String,
        expected: &'static str,
    },
    #[error("unsupported joint type `{0}` (expected revolute, prismatic or fixed)")]
    UnsupportedJoint(String),
    #[error("unsupported element <{0}>")]
    UnsupportedElement(String),
    #[error("element <{0}> given twice")]
    Repeated(String),
    #[error("the transform is not rigid (rotation not orthonormal, or bottom row not 0 0 0 1)")]
    NotRigid,
    #[error("the joint axis has zero length")]
    ZeroAxis,
    #[error("joint limits {lo}..{hi} are not ordered")]
    Limits { lo: f64, hi: f64 },
    #[error("two RobotNodes are named `{0}`")]
    DuplicateNode(String),
    #[error("child `{0}` is not a RobotNode of this robot")]
    UnknownChild(String),
    #[error("node `{0}` is a child of two nodes")]
    TwoParents(String),
    #[error("RootNode `{0}` is not defined")]
    UnknownRoot(String),
    #[error("node `{0}` is not reachable from the root node")]
    Unreachable(String),
    #[error("PropagateJointValue: `{0}` is not a movable joint of this robot, or the propagation is circular")]
    Propagation(String),
    #[error("ChildFromRobot needs the including file's path; load the model from a file")]
    IncludeWithoutFile,
    #[error("ChildFromRobot includes {} recursively", .0.display())]
    IncludeCycle(PathBuf),
    #[error("ChildFromRobot includes nest deeper than {0} files")]
    IncludeTooDeep(usize),
    #[error("{} is included twice (its RobotNodes would be defined twice)", .0.display())]
    IncludedTwice(PathBuf),
    #[error("more than {0} RobotNodes with the included files")]
    TooManyNodes(usize),
    #[error("cannot read included file {}: {message}", path.display())]
    Include { path: PathBuf, message: String },
    #[error("{0}")]
    Tree(#[from] TreeError),
}
