//! Why retargeting failed.

use mmm::solve::SolveError;

/// Why a retargeting could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RetargetError {
    /// The retargeting profile does not fit the robot or the human model (e.g. it names a joint,
    /// link or frame that does not exist); the message says which entry.
    #[error("profile: {0}")]
    Profile(String),
    /// The human motion to retarget has no frames.
    #[error("the motion has no frames")]
    NoFrames,
    /// The per-frame least-squares solver failed.
    #[error("solver: {0}")]
    Solve(#[from] SolveError),
    /// Adding the profile's TCP points to the robot or human tree made it invalid (e.g. a
    /// duplicate point name).
    #[error("attaching TCP points: {0}")]
    Tree(#[from] mmm::kinematics::TreeError),
    /// The trajectory QP of [`Retargeter::retarget`](super::Retargeter::retarget) with smoothing
    /// failed.
    #[error(transparent)]
    Smooth(#[from] crate::smooth::SmoothError),
}
