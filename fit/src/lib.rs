#![warn(missing_docs)]
//! # mmm-fit — recorded markers in, the MMM reference model's motion out
//!
//! Marker fitting: marker trajectories (an [`mmm::MarkerSensor`], mm) → an MMM motion of the
//! reference model (root pose + joint angles per frame), the job of MMMTools' motion converter.
//! The capture readers of `mmm-converters` make the sensor (`MarkerMotion::subject` for one
//! subject of a capture, `MarkerMotion::to_marker_sensor` for all its markers); an MMM file's
//! `MoCapMarker` sensor is fitted as it is.
//!
//! Pipeline of [`fit`]:
//! 1. **Marker set** ([`marker_set`]): labels (without `Subject:` prefix) are matched to a
//!    built-in set (KIT 53, Plug-in Gait full/lower, CMU 41) or a TOML file; unknown labels are
//!    listed, not fatal.
//! 2. **Subject scaling** ([`scaling`]): the given height ([`FitOptions::height_m`], e.g. the
//!    input's `ModelProcessorConfig`), else one estimated from the markers by fitting a few frames
//!    at candidate heights.
//! 3. **Calibration** ([`calibrate`], optional): marker offsets on their segments re-estimated from
//!    the data, alternating with pose fits; or, with [`calibrate_on`], on a static trial of the
//!    subject, giving a calibrated [`MarkerSet`] to fit its other trials with.
//! 4. **Per-frame fit** ([`solver`]): weighted least squares over the root pose (6) and the 44 body
//!    joints plus the clavicles (48; fingers held at 0), joint limits as hard bounds, by the
//!    projected, active-set Levenberg–Marquardt of [`mmm::solve::BoundedLm`] with the analytic
//!    Jacobians of [`mmm::kinematics`]; warm start from the previous frame (moved on by the last
//!    frame-to-frame change), restart from a rigidly aligned zero pose when there is none or the
//!    error jumps. Joints the used markers cannot observe are held at 0 (the report's
//!    `locked_joints`). Frames with fewer than [`solver::MIN_MARKERS`] visible markers are
//!    interpolated between fitted neighbours and reported (`fitted_frames` < `frames`, and a
//!    warning).
//! 5. **Output**: [`Fit::to_motion`] gives the MMM 2.0 motion (ModelPose + Kinematic + the recorded
//!    markers, `ModelProcessorConfig` Winter with the height and mass used); [`FitReport`] the RMS
//!    figures.
//!
//! [`Subject`] wraps this for one subject as `mmm convert CAPTURE -o OUT.xml` fits it: the
//! input's height and mass, the recorded markers and the events kept in the fitted motion.
//!
//! The markers of the repo's example motion (the reference model's own KIT markers, 1.75 m),
//! fitted back:
//!
//! ```
//! use mmm_fit::{fit, FitOptions, MarkerSet};
//!
//! let file = mmm::xml::read("../tests/fixtures/wave.xml")?;
//! let markers = file.motions[0].markers().ok_or("no markers")?;
//! let options = FitOptions {
//!     marker_set: MarkerSet::builtin("kit"),
//!     height_m: Some(1.75),
//!     ..FitOptions::default()
//! };
//! let result = fit(markers, &options)?;
//! assert_eq!(result.report.fitted_frames, markers.frames());
//! assert!(result.report.rms_mm_mean < 5.0, "{} mm", result.report.rms_mm_mean);
//! let motion = result.to_motion("wave", None);
//! assert_eq!(motion.kinematic_sensors().count(), 1);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]

pub mod calibrate;
#[doc(hidden)]
pub mod fuzz;
pub mod marker_set;
mod observed;
pub mod report;
pub mod scaling;
pub mod solver;
pub mod subject;

use std::path::PathBuf;
use std::time::Instant;

use mmm::kinematics::{AttachedPoint, KinematicTree, ROOT_COLUMNS};
use mmm::{
    KinematicSensor, MarkerSensor, ModelPoseSensor, ModelProcessorConfig, ModelRef, Motion, Sensor,
    SensorInfo,
};
use nalgebra::Vector3;

pub use marker_set::{MarkerDef, MarkerSet, SlideAxis, Target, BUILTIN_SETS};
use observed::ObservedJoints;
pub use report::FitReport;
use solver::{FrameFit, FrameSolver, MIN_MARKERS};
pub use subject::{FittedSubject, Subject};

/// Mass written when none is given (kinematics does not depend on it), kg.
pub const DEFAULT_MASS_KG: f64 = 70.0;

/// Why a fit cannot run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// The marker-set argument is neither a built-in set name nor a `.toml` path or existing file.
    #[error("unknown marker set `{0}` (built in: kit, plug-in-gait, plug-in-gait-lower, cmu, cmu-bvh, mixamo, lafan1, opensim-gait2392, opensim-gait10dof18musc, opensim-rajagopal; or a .toml file)")]
    UnknownMarkerSet(String),
    #[error("{}: marker set: {what}", path.display())]
    /// A marker-set file could not be read, or its TOML is invalid.
    MarkerSetFile {
        /// The file given.
        path: PathBuf,
        /// What is wrong: the I/O error, or the TOML line or marker entry at fault.
        what: String,
    },
    /// A marker of the set is placed on a model marker or node the MMM reference model does not
    /// have (a typo in a marker-set file, usually).
    #[error("marker set `{set}`: marker `{label}` refers to `{target}`, which the MMM model does not have")]
    UnknownTarget {
        /// Name of the marker set.
        set: String,
        /// The capture label of the marker at fault (empty for an internal model error).
        label: String,
        /// The model marker or node name that was not found (or the model error).
        target: String,
    },
    #[error("no usable markers: {matched} label(s) of the capture match marker set `{set}` and are ever visible, at least {needed} are needed (capture labels: {labels}); choose another marker set")]
    /// Too few capture labels match the marker set (and are ever visible) to fit anything: most
    /// likely the wrong marker set.
    NoUsableMarkers {
        /// Name of the marker set tried.
        set: String,
        /// Capture labels that match a set entry with weight > 0 and are visible in some frame.
        matched: usize,
        /// Markers needed ([`solver::MIN_MARKERS`]).
        needed: usize,
        /// The first 12 capture labels, comma-separated (`…` when there are more).
        labels: String,
    },
    #[error("no frame has {needed} or more visible markers of the set: nothing to fit")]
    /// The set's markers are in the capture, but no single frame shows enough of them at once.
    NoFittableFrames {
        /// Visible markers a frame needs: [`solver::MIN_MARKERS`], or a third of the used
        /// markers when that is more.
        needed: usize,
    },
    /// The marker motion has zero frames.
    #[error("the capture has no frames")]
    NoFrames,
    /// The marker sensor's samples do not fill its frames × labels (`positions_mm` and `present`
    /// must each hold one entry per frame and label).
    #[error("the marker sensor is inconsistent: {frames} frames × {labels} labels, but {positions} positions and {present} presence flags")]
    InconsistentSensor {
        /// Frames (timesteps) of the sensor.
        frames: usize,
        /// Labels of the sensor.
        labels: usize,
        /// Positions it holds.
        positions: usize,
        /// Presence flags it holds.
        present: usize,
    },
    #[error("{name} must be a positive finite number, got {value}")]
    /// [`FitOptions::height_m`] or [`FitOptions::mass_kg`] is zero, negative, infinite or NaN.
    InvalidOption {
        /// `"height"` or `"mass"`.
        name: &'static str,
        /// The value given (m or kg).
        value: f64,
    },
    /// [`FitOptions::smoothness`] is negative, infinite or NaN (the value given).
    #[error("smoothness must be a finite number ≥ 0, got {0}")]
    InvalidSmoothness(f64),
}

/// How to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// `None`: the built-in set matching most labels.
    pub marker_set: Option<MarkerSet>,
    /// Subject height, m; `None`: estimated from the markers.
    pub height_m: Option<f64>,
    /// Subject mass, kg; `None`: [`DEFAULT_MASS_KG`].
    pub mass_kg: Option<f64>,
    /// Re-estimate marker offsets on their segments from the data.
    pub calibrate: bool,
    /// Joint-velocity penalty weight (mm² of marker error per rad² of joint change between frames);
    /// 0 turns it off. Useful for noisy markerless data.
    pub smoothness: f64,
    /// Worker threads (chunks of frames, warm start within a chunk); 0 = all cores.
    pub threads: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            marker_set: None,
            height_m: None,
            mass_kg: None,
            calibrate: false,
            smoothness: 0.0,
            threads: 1,
        }
    }
}

/// How the height was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeightSource {
    /// From [`FitOptions::height_m`].
    Given,
    /// Estimated from the markers by fitting a few frames at candidate heights ([`scaling`]).
    Estimated,
}

/// A fitted motion.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The subject model used: scaled, fingers fixed, points = the used markers (calibrated
    /// offsets with `calibrate`).
    pub tree: KinematicTree,
    /// Body height the reference model was scaled to, m.
    pub height_m: f64,
    /// Whether `height_m` was given or estimated.
    pub height_source: HeightSource,
    /// Body mass written to the motion's `ModelProcessorConfig`, kg (given, else
    /// [`DEFAULT_MASS_KG`]).
    pub mass_kg: f64,
    /// Per frame `[root position mm, rpy rad, q]` (root pose in the capture's world frame, `q`
    /// in rad in the DoF order of `tree`); interpolated where not `fitted`.
    pub x: Vec<Vec<f64>>,
    /// Per frame: `true` if it was solved, `false` if it had too few visible markers and its
    /// `x` was interpolated between fitted neighbours.
    pub fitted: Vec<bool>,
    /// Seconds of each frame.
    pub times_s: Vec<f64>,
    /// Error figures and provenance of the fit (what `mmm convert --report` writes).
    pub report: FitReport,
    /// Things the caller should hear about (data dropped, frames interpolated; exit code 3 in the
    /// CLI).
    pub warnings: Vec<mmm::Warning>,
}

/// The used markers of a capture: capture point index and set definition index, in set order.
struct Matched {
    capture_points: Vec<usize>,
    defs: Vec<usize>,
    unknown: Vec<String>,
    never_seen: Vec<String>,
    /// In the capture, but weight 0 in the set.
    not_fitted: Vec<String>,
}

/// Fit the reference model to `markers` (one subject, mm; `Subject:` prefixes of the labels are
/// ignored). Every label is taken for a recorded marker: leave model outputs (angles, forces…) out
/// of the sensor.
pub fn fit(markers: &MarkerSensor, options: &FitOptions) -> Result<Fit, FitError> {
    let started = Instant::now();
    check_positive("height", options.height_m)?;
    check_positive("mass", options.mass_kg)?;
    if !(options.smoothness.is_finite() && options.smoothness >= 0.0) {
        return Err(FitError::InvalidSmoothness(options.smoothness));
    }
    check_shape(markers)?;
    let set = match &options.marker_set {
        Some(s) => s.clone(),
        None => MarkerSet::best_builtin(markers.labels.iter().map(String::as_str)),
    };
    let matched = match_labels(markers, &set)?;
    let mut warnings = Vec::new();
    let found = matched.defs.len() + matched.never_seen.len() + matched.not_fitted.len();
    if 2 * found < set.markers.len() {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::Contradicted,
            format!(
            "only {found} of the {} markers of set `{}` are in the capture: is it the right set?",
            set.markers.len(),
            set.name
        ),
        ));
    }
    if !matched.never_seen.is_empty() {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::DataDropped,
            format!("markers never visible: {}", matched.never_seen.join(", ")),
        ));
    }
    let normalised = fitting_model(&set, &matched.defs)?;
    let observed_joints = ObservedJoints::of(&normalised).map_err(|e| model_error(&set, e))?;
    let weights: Vec<f64> = matched
        .defs
        .iter()
        .map(|&d| set.markers[d].weight)
        .collect();
    let lines: Vec<Option<Vector3<f64>>> = matched
        .defs
        .iter()
        .map(|&d| set.markers[d].slide.map(SlideAxis::direction))
        .collect();
    // Each frame's observations are made when it is fitted: a frames × markers copy of the
    // capture (32 bytes a sample) was as large as the capture itself.
    let observed = |f: usize| observation(markers, f, &matched.capture_points);
    let points = matched.defs.len();
    let needed = MIN_MARKERS.max(points.div_ceil(3));
    let usable: Vec<usize> = (0..markers.frames())
        .filter(|&f| {
            matched
                .capture_points
                .iter()
                .filter(|&&p| visible(markers, f, p).is_some())
                .count()
                >= needed
        })
        .collect();
    if usable.is_empty() {
        return Err(FitError::NoFittableFrames { needed });
    }
    let (height_m, height_source) = match options.height_m {
        Some(h) => (h, HeightSource::Given),
        None => (
            scaling::estimate_height_of(
                &observed_joints.tree,
                &weights,
                &lines,
                &observed,
                &usable,
            ),
            HeightSource::Estimated,
        ),
    };
    let mass_kg = options.mass_kg.unwrap_or(DEFAULT_MASS_KG);
    let mut fitted_tree = observed_joints.tree.scaled(height_m, mass_kg);
    if options.calibrate {
        fitted_tree = calibrate::calibrate_of(&fitted_tree, &weights, &lines, &observed, &usable);
    }
    // The written motion has every body joint; the calibrated offsets carry over (same points).
    let tree = KinematicTree::new(
        normalised.scaled(height_m, mass_kg).nodes().to_vec(),
        fitted_tree.points().to_vec(),
    )
    .map_err(|e| model_error(&set, e))?;
    let solve_started = Instant::now();
    let mask: Vec<bool> = {
        let mut m = vec![false; markers.frames()];
        usable.iter().for_each(|&f| m[f] = true);
        m
    };
    let (mut frames, errors) =
        fit_frames(&fitted_tree, &weights, &lines, options, &observed, &mask);
    for fit in frames.iter_mut().flatten() {
        fit.x = observed_joints.expand(&fit.x, tree.dof_count());
    }
    let solve_s = solve_started.elapsed().as_secs_f64();
    let fitted: Vec<bool> = frames.iter().map(Option::is_some).collect();
    let skipped = fitted.iter().filter(|f| !**f).count();
    if skipped > 0 {
        warnings.push(mmm::Warning::new(mmm::WarningKind::ValueClamped, format!(
            "{skipped} frame(s) with fewer than {needed} visible markers were not fitted but interpolated from their neighbours"
        )));
    }
    let labels: Vec<String> = matched
        .defs
        .iter()
        .map(|&d| set.markers[d].label.clone())
        .collect();
    let mut report = report::build(&frames, &errors, &labels, points, &tree, &[]);
    // The per-marker errors are in the report now: free them before the gaps are filled, and
    // move each fitted frame's parameters instead of copying them.
    drop(errors);
    let x = fill_gaps(frames.into_iter().map(|f| f.map(|fit| fit.x)).collect());
    report.limit_violations = report::limit_violations(&tree, &x);
    report.height_m = height_m;
    report.height_source = match height_source {
        HeightSource::Given => "given",
        HeightSource::Estimated => "estimated",
    };
    report.mass_kg = mass_kg;
    report.mass_source = if options.mass_kg.is_some() {
        "given"
    } else {
        "default"
    };
    report.marker_set = set.name.clone();
    report.unknown_labels = matched.unknown;
    report.markers_not_fitted = matched.not_fitted;
    report.calibrated = options.calibrate;
    report.locked_joints = observed_joints.locked;
    report.smoothness = options.smoothness;
    report.seconds_solve = solve_s;
    report.seconds_total = started.elapsed().as_secs_f64();
    report.frames_per_second = report.fitted_frames as f64 / report.seconds_total.max(1e-9);
    if report.limit_violations > 0 {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::ValueClamped,
            format!(
                "{} joint values outside their limits",
                report.limit_violations
            ),
        ));
    }
    Ok(Fit {
        tree,
        height_m,
        height_source,
        mass_kg,
        x,
        fitted,
        times_s: markers.timesteps_s.clone(),
        report,
        warnings,
    })
}

/// Marker offsets calibrated on a static trial (or any capture of the subject), to fit other trials
/// of the same subject with: [`calibrate_on`].
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The set with every marker seen in the static trial moved to its calibrated place on its
    /// segment (a [`Target::Segment`], normalised mm); the others as they were.
    pub marker_set: MarkerSet,
    /// The height used for the static trial (given or estimated), m.
    pub height_m: f64,
    /// The static trial's fit with the calibrated offsets.
    pub report: FitReport,
}

/// Calibrate the marker offsets on a static trial: fit `static_markers` with `calibrate` on (the
/// other options as given; `None` marker set: the best built-in one), then return the set with the
/// calibrated offsets. Fit the motion trial with [`Calibration::options`] (or its marker set and
/// height in your own [`FitOptions`], `calibrate` off).
///
/// ```no_run
/// use mmm_fit::{calibrate_on, fit, FitOptions, MarkerSet};
/// // Every marker of a capture (model outputs left out), mm.
/// let read = |p: &str| {
///     mmm_converters::capture::read(p.as_ref()).map(|c| c.markers.to_marker_sensor())
/// };
/// let options = FitOptions {
///     marker_set: Some(MarkerSet::builtin("plug-in-gait").expect("built in")),
///     ..FitOptions::default()
/// };
/// let calibration = calibrate_on(&read("static.c3d")?, &options)?;
/// let walk = fit(&read("walk.c3d")?, &calibration.options(&options))?;
/// println!("mean RMS {:.1} mm", walk.report.rms_mm_mean);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn calibrate_on(
    static_markers: &MarkerSensor,
    options: &FitOptions,
) -> Result<Calibration, FitError> {
    let static_fit = fit(
        static_markers,
        &FitOptions {
            calibrate: true,
            ..options.clone()
        },
    )?;
    let set = match &options.marker_set {
        Some(s) => s.clone(),
        None => MarkerSet::best_builtin(static_markers.labels.iter().map(String::as_str)),
    };
    let tree = &static_fit.tree;
    let markers = set
        .markers
        .iter()
        .map(|def| {
            let Some(p) = tree.point_index(&def.label) else {
                return def.clone();
            };
            let point = tree.point(p);
            MarkerDef {
                target: Target::Segment {
                    node: tree.nodes()[point.node].name.clone(),
                    offset_mm: (point.offset_mm / static_fit.height_m).into(),
                },
                ..def.clone()
            }
        })
        .collect();
    Ok(Calibration {
        marker_set: MarkerSet {
            name: format!("{} (calibrated)", set.name),
            markers,
        },
        height_m: static_fit.height_m,
        report: static_fit.report,
    })
}

impl Calibration {
    /// `options` for fitting a trial of the calibrated subject: this marker set, `calibrate` off,
    /// and the static trial's height unless `options` gives one.
    pub fn options(&self, options: &FitOptions) -> FitOptions {
        FitOptions {
            marker_set: Some(self.marker_set.clone()),
            height_m: options.height_m.or(Some(self.height_m)),
            calibrate: false,
            ..options.clone()
        }
    }
}

/// A sensor with frames, and samples for every frame and label (indexing them cannot fail).
fn check_shape(markers: &MarkerSensor) -> Result<(), FitError> {
    let frames = markers.frames();
    if frames == 0 {
        return Err(FitError::NoFrames);
    }
    let samples = frames * markers.labels.len();
    if markers.positions_mm.len() != samples || markers.present.len() != samples {
        return Err(FitError::InconsistentSensor {
            frames,
            labels: markers.labels.len(),
            positions: markers.positions_mm.len(),
            present: markers.present.len(),
        });
    }
    Ok(())
}

fn check_positive(name: &'static str, value: Option<f64>) -> Result<(), FitError> {
    match value {
        Some(v) if !(v.is_finite() && v > 0.0) => Err(FitError::InvalidOption { name, value: v }),
        _ => Ok(()),
    }
}

/// Match capture labels to the set; those no set entry knows are `unknown`, those it gives
/// weight 0 `not_fitted`.
fn match_labels(markers: &MarkerSensor, set: &MarkerSet) -> Result<Matched, FitError> {
    let mut by_def: Vec<Option<usize>> = vec![None; set.markers.len()];
    let mut unknown = Vec::new();
    for (p, label) in markers.labels.iter().enumerate() {
        match set.find(label) {
            Some(d) if by_def[d].is_none() => by_def[d] = Some(p),
            Some(_) => {} // a repeated label: the first one wins
            None => unknown.push(marker_set::without_subject(label).to_owned()),
        }
    }
    let mut matched = Matched {
        capture_points: Vec::new(),
        defs: Vec::new(),
        unknown,
        never_seen: Vec::new(),
        not_fitted: Vec::new(),
    };
    for (d, p) in by_def.iter().enumerate() {
        let Some(p) = *p else { continue };
        if set.markers[d].weight <= 0.0 {
            matched.not_fitted.push(set.markers[d].label.clone());
            continue;
        }
        let seen = (0..markers.frames()).any(|f| visible(markers, f, p).is_some());
        if seen {
            matched.capture_points.push(p);
            matched.defs.push(d);
        } else {
            matched.never_seen.push(set.markers[d].label.clone());
        }
    }
    if matched.defs.len() < MIN_MARKERS {
        let mut labels: Vec<&str> = markers.labels.iter().map(String::as_str).take(12).collect();
        if markers.labels.len() > 12 {
            labels.push("…");
        }
        return Err(FitError::NoUsableMarkers {
            set: set.name.clone(),
            matched: matched.defs.len(),
            needed: MIN_MARKERS,
            labels: labels.join(", "),
        });
    }
    Ok(matched)
}

/// A sample in mm if present and finite.
fn visible(markers: &MarkerSensor, f: usize, p: usize) -> Option<[f64; 3]> {
    markers
        .position_mm(f, p)
        .filter(|v| v.iter().all(|c| c.is_finite()))
}

/// The observations of frame `f`: the used points, mm.
fn observation(markers: &MarkerSensor, f: usize, points: &[usize]) -> Vec<Option<[f64; 3]>> {
    points.iter().map(|&p| visible(markers, f, p)).collect()
}

/// Frame `f`'s observations, made on demand (shared by the fitting threads).
pub(crate) type Observed<'a> = dyn Fn(usize) -> Vec<Option<[f64; 3]>> + Sync + 'a;

/// The normalised reference model with the fingers and locked joints fixed at 0 and the used
/// markers as its points (in `defs` order).
fn fitting_model(set: &MarkerSet, defs: &[usize]) -> Result<KinematicTree, FitError> {
    let reference = mmm::model::reference_model();
    let body = reference
        .with_fixed_joints(
            |n| n.name.contains("Finger") || n.limits.lo == n.limits.hi,
            |_| 0.0,
        )
        .map_err(|e| model_error(set, e))?;
    let points: Vec<AttachedPoint> = defs
        .iter()
        .map(|&d| set.attach(d, &reference))
        .collect::<Result<_, _>>()?;
    KinematicTree::new(body.nodes().to_vec(), points).map_err(|e| model_error(set, e))
}

/// A tree the built-in model and a checked marker set cannot fail to give; reported as a target
/// error rather than a panic should that ever change.
fn model_error(set: &MarkerSet, e: mmm::kinematics::TreeError) -> FitError {
    FitError::UnknownTarget {
        set: set.name.clone(),
        label: String::new(),
        target: e.to_string(),
    }
}

/// A fitted frame (`None`: not fitted).
pub(crate) type FrameResult = Option<FrameFit>;

/// Per-marker errors of every frame, frames × points, mm ([`UNSEEN`]: not seen, or the frame not
/// fitted). One allocation for all frames, so that freeing it gives the memory back (a small
/// vector per frame, 0.1 GB for 176,851 frames, stayed resident in the allocator's arenas), at
/// 8 bytes a sample (an `Option<f64>` takes 16).
pub(crate) type FrameErrors = Vec<f64>;

/// The error slot of a marker not seen: a NaN no arithmetic makes (a NaN error stays a NaN).
pub(crate) const UNSEEN: f64 = f64::from_bits(0x7ff4_0000_dead_beef);

/// Whether an error slot holds an error.
pub(crate) fn seen(e: f64) -> bool {
    e.to_bits() != UNSEEN.to_bits()
}

/// Fit every frame marked in `mask`, in contiguous chunks on `options.threads` threads.
fn fit_frames(
    tree: &KinematicTree,
    weights: &[f64],
    lines: &[Option<Vector3<f64>>],
    options: &FitOptions,
    observed: &Observed<'_>,
    mask: &[bool],
) -> (Vec<FrameResult>, FrameErrors) {
    let frames = mask.len();
    let points = tree.point_count();
    let threads = match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .clamp(1, frames.max(1));
    let chunk = frames.div_ceil(threads).max(1);
    let mut errors: FrameErrors = vec![UNSEEN; frames * points];
    let run = |range: std::ops::Range<usize>, errors: &mut [f64]| {
        fit_range(
            tree,
            weights,
            lines,
            options.smoothness,
            observed,
            mask,
            range,
            errors,
        )
    };
    if threads == 1 || points == 0 {
        let fits = run(0..frames, &mut errors);
        return (fits, errors);
    }
    let fits = std::thread::scope(|scope| {
        let handles: Vec<_> = errors
            .chunks_mut(chunk * points)
            .enumerate()
            .map(|(k, errors)| {
                let range = k * chunk..((k + 1) * chunk).min(frames);
                (range.len(), scope.spawn(move || run(range, errors)))
            })
            .collect();
        // A chunk whose thread panicked (a bug) counts as not fitted rather than shifting frames.
        handles
            .into_iter()
            .flat_map(|(len, h)| h.join().unwrap_or_else(|_| vec![None; len]))
            .collect()
    });
    (fits, errors)
}

/// Fit `range` frame after frame, warm-starting from the last fitted frame; each fitted frame's
/// per-marker errors go to its row of `errors` (`range.len()` × points).
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit_range(
    tree: &KinematicTree,
    weights: &[f64],
    lines: &[Option<Vector3<f64>>],
    smoothness: f64,
    observed: &Observed<'_>,
    mask: &[bool],
    range: std::ops::Range<usize>,
    errors: &mut [f64],
) -> Vec<FrameResult> {
    let points = tree.point_count();
    let start = range.start;
    let mut solver = FrameSolver::new(tree, weights, smoothness).with_lines(lines);
    let mut previous: Option<FrameFit> = None;
    // Parameter change between the two last fitted frames, when they are consecutive.
    let mut velocity: Option<Vec<f64>> = None;
    range
        .map(|f| {
            let fit = mask[f]
                .then(|| {
                    let obs = observed(f);
                    solver.fit_tracking(&obs, previous.as_ref(), velocity.as_deref())
                })
                .flatten();
            velocity = match (&fit, &previous) {
                (Some(now), Some(before)) => {
                    Some(now.x.iter().zip(&before.x).map(|(a, b)| a - b).collect())
                }
                _ => None,
            };
            previous.clone_from(&fit);
            let e = solver.errors_mm(fit.as_ref()?);
            let row = &mut errors[(f - start) * points..(f - start + 1) * points];
            for (slot, e) in row.iter_mut().zip(e) {
                *slot = e.unwrap_or(UNSEEN);
            }
            fit
        })
        .collect()
}

/// Parameters of every frame: fitted ones as they are (moved, not copied), the others linearly
/// interpolated between the nearest fitted frames (held constant before the first and after the
/// last). Angles are interpolated along the shorter way round.
fn fill_gaps(mut frames: Vec<Option<Vec<f64>>>) -> Vec<Vec<f64>> {
    let fitted: Vec<usize> = (0..frames.len()).filter(|&f| frames[f].is_some()).collect();
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(frames.len());
    let mut next = 0; // index into `fitted` of the first fitted frame ≥ f
    for f in 0..frames.len() {
        while next < fitted.len() && fitted[next] < f {
            next += 1;
        }
        let after = fitted.get(next).copied();
        let before = next.checked_sub(1).map(|i| fitted[i]);
        // A fitted frame before `f` is in `out` already; one after it still in `frames`.
        let x = match (before, after) {
            (_, Some(a)) if a == f => frames[f].take().unwrap_or_default(),
            (Some(b), Some(a)) => {
                let t = (f - b) as f64 / (a - b) as f64;
                let (xb, xa) = (&out[b], frames[a].as_deref().unwrap_or_default());
                xb.iter()
                    .zip(xa)
                    .enumerate()
                    .map(|(i, (u, v))| {
                        let d = if (3..ROOT_COLUMNS).contains(&i) {
                            wrap_angle(v - u)
                        } else {
                            v - u
                        };
                        u + t * d
                    })
                    .collect()
            }
            (Some(b), None) => out[b].clone(),
            (None, Some(a)) => frames[a].clone().unwrap_or_default(),
            (None, None) => Vec::new(),
        };
        out.push(x);
    }
    out
}

fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    a - two_pi * (a / two_pi).round()
}

impl Fit {
    /// The MMM 2.0 motion: ModelPose, Kinematic (the fitted joints), the given recorded markers,
    /// and the reference model scaled by `ModelProcessorConfig` Winter with the height and mass.
    pub fn to_motion(&self, name: &str, markers: Option<MarkerSensor>) -> Motion {
        let info = || SensorInfo {
            version: Some("1.0".into()),
            ..SensorInfo::default()
        };
        let pose = ModelPoseSensor {
            info: info(),
            timesteps_s: self.times_s.clone(),
            root_position_mm: self.x.iter().map(|x| [x[0], x[1], x[2]]).collect(),
            root_rotation_rpy_rad: self.x.iter().map(|x| [x[3], x[4], x[5]]).collect(),
            ..ModelPoseSensor::default()
        };
        let dofs = self.output_joint_order();
        let names: Vec<&str> = self.tree.joint_names().collect();
        let kinematic = KinematicSensor {
            info: info(),
            joints: dofs.iter().map(|&d| names[d].to_owned()).collect(),
            timesteps_s: self.times_s.clone(),
            positions: self
                .x
                .iter()
                .flat_map(|x| dofs.iter().map(|&d| x[ROOT_COLUMNS + d]))
                .collect(),
            ..KinematicSensor::default()
        };
        let mut sensors = vec![Sensor::ModelPose(pose), Sensor::Kinematic(kinematic)];
        if let Some(m) = markers {
            sensors.push(Sensor::MoCapMarker(m));
        }
        Motion {
            name: name.to_owned(),
            model: Some(ModelRef {
                path: "mmm.xml".into(),
                processor: Some(ModelProcessorConfig {
                    kind: "Winter".into(),
                    height_m: Some(self.height_m),
                    mass_kg: Some(self.mass_kg),
                    ..ModelProcessorConfig::default()
                }),
                ..ModelRef::default()
            }),
            sensors,
            ..Motion::default()
        }
    }
}

impl Fit {
    /// DoF indices of `tree` in the order the motion lists them: KIT's 44 body joints in the KIT
    /// database's order, then the others fitted (the clavicles) in model order.
    fn output_joint_order(&self) -> Vec<usize> {
        let kit = mmm::model::KIT_BODY_JOINTS
            .iter()
            .filter_map(|j| self.tree.joint_index(j));
        let others = self
            .tree
            .joint_names()
            .enumerate()
            .filter(|(_, j)| !mmm::model::KIT_BODY_JOINTS.contains(j))
            .map(|(d, _)| d);
        kit.chain(others).collect()
    }
}

#[cfg(test)]
mod tests;
