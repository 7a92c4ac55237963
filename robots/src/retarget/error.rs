//! Why retargeting failed.

use mmm::solve::SolveError;

/// Why a retargeting could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RetargetError {
    #[error("profile: {0}")]
    Profile(String),
    #[error("the motion has no frames")]
    NoFrames,
    #[error("solver: {0}")]
    Solve(#[from] SolveError),
    #[error("attaching TCP points: {0}")]
    Tree(#[from] mmm::kinematics::TreeError),
    /// The trajectory QP of [`Retargeter::retarget`] with smoothing failed.
    #[error(transparent)]
    Smooth(#[from] crate::smooth::SmoothError),
}
