//! One module per subcommand.

pub mod batch;
pub mod capture;
pub mod convert;
pub mod demo;
pub mod export;
pub mod fit;
pub mod handover;
pub mod info;
pub mod input;
pub mod model;
pub mod plot;
pub mod retarget;
pub mod robot_motion;
pub mod robots;
pub mod tracking;
pub mod validate;
pub mod view;

use crate::exit::Outcome;

/// What one conversion did, for `mmm batch`.
pub struct Converted {
    pub outcome: Outcome,
    /// Frames of the input (the longest motion or the capture), when known.
    pub frames: Option<usize>,
    /// For a fit: its RMS (mm, mean over the frames).
    pub rms_mm_mean: Option<f64>,
}
