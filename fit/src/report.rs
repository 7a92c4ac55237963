//! The fit report (`--report REPORT.json`): RMS over the used markers per frame, then mean,
//! median and 95th percentile over the fitted frames; per-marker RMS over the frames each marker
//! was seen in; joint-limit violations of the written motion. A marker's error is its distance from
//! its model point, or for a marker that slides along a line on its segment (`slide`, e.g.
//! Plug-in Gait's thigh and tibia wands) its distance from that line.

use std::collections::BTreeMap;

use mmm::kinematics::{KinematicTree, ROOT_COLUMNS};
use serde::Serialize;

use super::{seen as is_seen, FrameErrors, FrameResult};

/// What `--report` writes (field names are the JSON keys).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct FitReport {
    /// Frames of the capture (fitted and interpolated).
    pub frames: usize,
    /// Frames solved (the others were interpolated).
    pub fitted_frames: usize,
    /// Labels of the markers fitted, in marker-set order.
    pub markers_used: Vec<String>,
    /// Body height the model was scaled to, m.
    pub height_m: f64,
    /// `given` (option), `file` (the capture or MMM file states it), `static-trial` (from
    /// `--calibrate STATIC`) or `estimated` (from the markers).
    pub height_source: &'static str,
    /// Body mass written to the motion, kg.
    pub mass_kg: f64,
    /// `given` (option), `file` (the input states it) or `default` (70 kg).
    pub mass_source: &'static str,
    /// Name of the marker set used ([`super::MarkerSet::name`]).
    pub marker_set: String,
    /// Whether the marker offsets were calibrated, on this capture (`calibrate`) or on a static
    /// trial.
    pub calibrated: bool,
    /// Joints the used markers cannot observe: held at 0, not fitted.
    pub locked_joints: Vec<String>,
    /// The joint-velocity penalty used (0 = none).
    pub smoothness: f64,
    /// Mean over the fitted frames of the per-frame RMS marker error (unweighted), mm.
    pub rms_mm_mean: f64,
    /// Median over the fitted frames of the per-frame RMS marker error, mm.
    pub rms_mm_median: f64,
    /// 95th percentile over the fitted frames of the per-frame RMS marker error, mm.
    pub rms_mm_p95: f64,
    /// Per marker: RMS of its error (the distance from its line for a `slide` marker).
    pub per_marker_rms_mm: BTreeMap<String, f64>,
    /// Fitted frames per second of wall-clock time of the whole fit (incl. height estimation and
    /// calibration).
    pub frames_per_second: f64,
    /// Joint values outside the model's limits, over all frames and joints.
    pub limit_violations: usize,
    /// Capture labels no marker-set entry knows.
    pub unknown_labels: Vec<String>,
    /// Capture labels the marker set knows but gives weight 0 (e.g. Plug-in Gait's RBAK): not
    /// fitted, not in `markers_used`.
    pub markers_not_fitted: Vec<String>,
    /// Mean LM trial steps per fitted frame (of the start that was kept).
    pub lm_iterations_mean: f64,
    /// Wall-clock time of the per-frame fits, s (without height estimation and calibration).
    pub seconds_solve: f64,
    /// Wall-clock time of the whole fit, s.
    pub seconds_total: f64,
    /// Curves over the frames, for `mmm plot REPORT.json`.
    pub per_frame: PerFrame,
}

/// Per-frame figures of the fit (JSON `null` for a frame that was interpolated, not fitted).
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct PerFrame {
    /// RMS over the used markers of each frame.
    pub rms_mm: Vec<Option<f64>>,
}

/// Statistics of the fitted frames; `x` = every frame's parameters (after gap filling).
pub(crate) fn build(
    frames: &[FrameResult],
    errors: &FrameErrors,
    labels: &[String],
    points: usize,
    tree: &KinematicTree,
    x: &[Vec<f64>],
) -> FitReport {
    let rms_per_frame: Vec<Option<f64>> = frames
        .iter()
        .map(|f| f.as_ref().map(|f| f.rms_mm))
        .collect();
    let mut rms: Vec<f64> = rms_per_frame.iter().flatten().copied().collect();
    let mut sum_sq = vec![0.0; points];
    let mut seen = vec![0usize; points];
    let fitted = frames.iter().enumerate().filter(|(_, f)| f.is_some());
    for (f, _) in fitted {
        let row = &errors[f * points..(f + 1) * points];
        for (k, &e) in row.iter().enumerate() {
            if is_seen(e) {
                sum_sq[k] += e * e;
                seen[k] += 1;
            }
        }
    }
    let per_marker_rms_mm = labels
        .iter()
        .enumerate()
        .filter(|(k, _)| seen[*k] > 0)
        .map(|(k, l)| (l.clone(), (sum_sq[k] / seen[k] as f64).sqrt()))
        .collect();
    rms.sort_by(f64::total_cmp);
    let limit_violations = limit_violations(tree, x);
    FitReport {
        frames: frames.len(),
        fitted_frames: rms.len(),
        markers_used: labels.to_vec(),
        rms_mm_mean: mmm::stats::mean(&rms),
        rms_mm_median: mmm::stats::quantile_sorted(&rms, 0.5),
        rms_mm_p95: mmm::stats::quantile_sorted(&rms, 0.95),
        per_marker_rms_mm,
        limit_violations,
        lm_iterations_mean: mmm::stats::mean(
            &frames
                .iter()
                .flatten()
                .map(|f| f.iterations as f64)
                .collect::<Vec<_>>(),
        ),
        per_frame: PerFrame {
            rms_mm: rms_per_frame,
        },
        ..FitReport::default()
    }
}

/// Joint values of `x` (every frame's parameters) outside the limits of `tree`.
pub(crate) fn limit_violations(tree: &KinematicTree, x: &[Vec<f64>]) -> usize {
    let (lo, hi) = (tree.lower_limits(), tree.upper_limits());
    x.iter()
        .flat_map(|x| x.iter().skip(ROOT_COLUMNS).enumerate())
        .filter(|(j, v)| !(lo[*j] - 1e-9 <= **v && **v <= hi[*j] + 1e-9))
        .count()
}
