#![warn(missing_docs)]
//! # mmm — the Master Motor Map core
//!
//! - [`motion`]: the in-memory motion model ([`MotionFile`], [`Motion`], typed sensors).
//! - [`element`]: the owned XML element in which the model keeps what it does not type, verbatim.
//! - [`xml`]: MMM motion XML, legacy and 2.0, read and written losslessly.
//! - [`model`]: the MMM reference model built in, Winter scaling, Simox model XML.
//! - [`kinematics`]: one kinematic-tree type, forward kinematics and Jacobians.
//! - [`events`]: a motion's labelled instants (gait events) and capture start, as an `Events` sensor.
//! - [`stats`]: mean and quantiles, one definition for every report.
//! - [`io`]: outputs written atomically (temporary file, rename), and file-system facts about paths.
//! - [`solve`]: bounded (box-constrained) Levenberg–Marquardt shared by fitting and retargeting.
//!
//! Units are in names: `_mm`, `_m`, `_rad`, `_s`. Positions are in the world frame unless a name says
//! otherwise.

pub mod convert;
pub mod dom;
pub mod element;
pub mod error;
pub mod events;
pub mod file;
pub mod io;
pub mod kinematics;
pub mod model;
pub mod motion;
pub mod solve;
pub mod stats;
pub mod summary;
pub mod warning;
pub mod xml;

pub use error::{Error, Location, Problem, ProblemKind, Result};
pub use kinematics::{FkWorkspace, KinematicTree, ModelPose};
pub use model::{reference_model, scaled_reference_model};
pub use motion::{
    ExtraAttribute, Format, JointTrajectory, KinematicSensor, MarkerSensor, MeasurementExtras,
    ModelPoseSensor, ModelProcessorConfig, ModelRef, Motion, MotionFile, MotionKind, Sensor,
    SensorInfo,
};
pub use solve::{BoundedLm, Bounds, LeastSquares, SolveError};
pub use warning::{Warning, WarningKind};
