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
pub mod keypoints;
pub mod model;
pub mod plot;
pub mod primitives;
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

/// A number of `text`, finite, above 0 and at most `max`; else an error saying `what` (after the
/// text) and the range.
pub fn positive_number(text: &str, max: f64, what: &str) -> Result<f64, String> {
    let v: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is no number"))?;
    if v.is_finite() && v > 0.0 && v <= max {
        Ok(v)
    } else {
        Err(format!("{text} {what}, more than 0 and at most {max}"))
    }
}
