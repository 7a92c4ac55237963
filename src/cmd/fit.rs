//! `mmm convert CAPTURE|MARKERS.xml -o OUT.xml`: fit the reference model to recorded markers
//! (`mmm_fit`), writing an MMM 2.0 motion and optionally a JSON report. A capture's subject is
//! made a `MoCapMarker` sensor (mm) once and fitted; an MMM file's sensor is fitted as it is.

use std::path::{Path, PathBuf};

use anyhow::Context;
use mmm::{Motion, MotionFile};
use mmm_fit::{self as fit, Calibration, FitOptions, FittedSubject, MarkerSet, Subject};

use crate::exit::Outcome;
use crate::output::write_atomically;

/// The fitting flags of `mmm convert`: how to fit, and where to report.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct FitArgs {
    #[command(flatten)]
    pub fitting: FitFlags,
    /// Fitting: write the fit statistics (RMS per frame: mean, median, p95; per marker; frames/s;
    /// limit violations) as JSON to this file.
    #[arg(long, value_name = "REPORT.json")]
    pub report: Option<PathBuf>,
}

/// How to fit, shared by `mmm convert` and `mmm retarget` (which fits a capture input first).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct FitFlags {
    /// Fitting: the capture's marker set (kit, plug-in-gait, plug-in-gait-lower, cmu; the BVH
    /// skeletons cmu-bvh, mixamo, lafan1; opensim-gait2392, opensim-gait10dof18musc,
    /// opensim-rajagopal) or a TOML mapping file (see the README). Default: the built-in set
    /// matching most labels.
    #[arg(long, value_name = "SET|FILE.toml")]
    pub marker_set: Option<String>,
    /// Fitting: subject mass in kg, written to ModelProcessorConfig (default: the input MMM file's,
    /// else 70).
    #[arg(long, value_name = "KG", allow_negative_numbers = true)]
    pub mass: Option<f64>,
    /// Fitting: calibrate the marker offsets on their segments before fitting: on the static trial
    /// STATIC (a capture or MMM file of the same subject) if given, else on the fitted data itself.
    /// Put it after the input (or give STATIC) so the input is not taken for STATIC.
    #[arg(long, value_name = "STATIC", num_args = 0..=1)]
    pub calibrate: Option<Option<PathBuf>>,
    /// Fitting: joint-velocity penalty, in mm² of marker error per rad² of joint change between
    /// frames (default 0, off). For noisy markers, e.g. markerless capture: 1e3–1e4 (with
    /// σ = 10 mm marker noise, 1e4 halves the joint-angle jitter; much more makes the motion lag).
    #[arg(long, value_name = "WEIGHT", allow_negative_numbers = true)]
    pub smoothness: Option<f64>,
}

impl FitArgs {
    /// Whether any fitting flag was given (an MMM input is then fitted instead of converted).
    pub fn requested(&self) -> bool {
        let f = &self.fitting;
        f.marker_set.is_some()
            || f.mass.is_some()
            || f.calibrate.is_some()
            || f.smoothness.is_some()
            || self.report.is_some()
    }
}

/// A fit to do: where from and to, which subject, the height given and the fitting flags.
#[derive(Clone, Copy)]
pub struct Job<'a> {
    pub input: &'a Path,
    pub output: &'a Path,
    /// `--motion`: the subject (a `Subject:` prefix) or motion to fit.
    pub motion: Option<&'a str>,
    /// `--height`, m.
    pub height_m: Option<f64>,
    pub args: &'a FitFlags,
    /// `--report` of the fit (`None` for a fit that another command reports).
    pub report: Option<&'a Path>,
}

/// What a fit did: its outcome, and its RMS (mm, mean over the frames) for `mmm batch`.
pub struct Fitted {
    pub outcome: Outcome,
    pub rms_mm_mean: f64,
}

/// A capture's subject fitted and not yet written: the motion file, the fit's report, its
/// warnings (the reader's first, then the fit's) and notes.
pub struct FittedCapture {
    pub file: MotionFile,
    pub report: fit::FitReport,
    pub warnings: Vec<mmm::Warning>,
    pub notes: Vec<String>,
}

impl FittedCapture {
    /// The report as `--report` writes it: the fit's fields, its warnings by kind and its notes.
    pub fn report_json(&self) -> anyhow::Result<serde_json::Value> {
        report_json(&self.report, &self.warnings, &self.notes)
    }
}

/// Fit the markers of a capture and write the fitted motion (and the report) where `job` says.
pub fn from_capture(capture: mmm_converters::Capture, job: &Job) -> anyhow::Result<Fitted> {
    let fitted = fit_capture(capture, job)?;
    write_outputs(
        job,
        &fitted.file,
        &fitted.report,
        &fitted.warnings,
        &fitted.notes,
    )?;
    Ok(Fitted {
        rms_mm_mean: fitted.report.rms_mm_mean,
        outcome: Outcome::Warnings(fitted.warnings),
    })
}

/// Fit the markers of a capture (one subject: `--motion` picks a `Subject:` prefix). Only that
/// subject's `MoCapMarker` sensor is made (what `to_motion_file` would give it), the capture is
/// dropped, and the sensor's samples are lent to the fit and then kept in the motion: one copy of
/// the markers instead of four.
pub fn fit_capture(
    mut capture: mmm_converters::Capture,
    job: &Job,
) -> anyhow::Result<FittedCapture> {
    let Job {
        input,
        motion,
        height_m,
        args,
        ..
    } = *job;
    // Nothing below reads C3D residuals.
    capture.markers.residuals = None;
    let captured = capture.markers.subject(motion, input)?;
    if motion.is_none() && captured.of > 1 {
        crate::log::note(format!(
            "fitting subject '{}' of {} (choose with --motion)",
            captured.name, captured.of
        ));
    }
    let subject = Subject::new(captured.name, captured.sensor)
        .with_events(captured.events)
        .with_body(captured.height_m, captured.mass_kg);
    let reader_warnings = std::mem::take(&mut capture.warnings);
    let notes: Vec<String> = mmm_converters::export::analog_not_in_mmm(&capture)
        .into_iter()
        .collect();
    drop(capture);
    let mut fitted = run(subject, input, height_m, args)?;
    let report = std::mem::take(&mut fitted.report);
    let mut warnings = reader_warnings;
    warnings.append(&mut fitted.warnings);
    for note in &notes {
        crate::log::note(note);
    }
    Ok(FittedCapture {
        file: fitted.into_motion_file(),
        report,
        warnings,
        notes,
    })
}

/// Fit the MoCapMarker sensor of a motion in an MMM file; the other motions are kept and the
/// fitted motion replaces the input one (its joint and pose sensors, its model's scaling).
pub fn from_motion_file(file: &MotionFile, job: &Job) -> anyhow::Result<Fitted> {
    let source: &Motion = crate::cmd::input::select(file, job.motion, job.input)?;
    let subject = Subject::of_motion(source).with_context(|| {
        format!(
            "{}: motion '{}' has no MoCapMarker data to fit",
            job.input.display(),
            source.name
        )
    })?;
    let FittedSubject {
        motion: fitted,
        report,
        warnings,
    } = run(subject, job.input, job.height_m, job.args)?;
    let out = FittedSubject::replace_in(file, source, fitted);
    write_outputs(job, &out, &report, &warnings, &[])?;
    Ok(Fitted {
        rms_mm_mean: report.rms_mm_mean,
        outcome: Outcome::Warnings(warnings),
    })
}

/// Fit the subject (`height_m`: --height) and print a summary line and notes.
fn run(
    subject: Subject,
    input: &Path,
    height_m: Option<f64>,
    args: &FitFlags,
) -> anyhow::Result<FittedSubject> {
    let marker_set = args
        .marker_set
        .as_deref()
        .map(MarkerSet::by_name_or_file)
        .transpose()?;
    let options = FitOptions {
        marker_set,
        height_m,
        mass_kg: args.mass,
        calibrate: args.calibrate.is_some(),
        smoothness: args.smoothness.unwrap_or(0.0),
        threads: 0,
    };
    let calibration = match &args.calibrate {
        Some(Some(path)) => Some(calibrate_on_static(path, &subject.options(&options))?),
        _ => None,
    };
    let name = subject.name.clone();
    let fitted = subject.fit(&options, calibration.as_ref()).map_err(|e| {
        // The library names no flags; the user's way to choose a set is --marker-set.
        let hint = match &e {
            fit::FitError::NoUsableMarkers { .. } => " (choose it with --marker-set)",
            _ => "",
        };
        anyhow::Error::new(e).context(format!(
            "{}: fitting motion '{name}'{hint}",
            input.display()
        ))
    })?;
    let r = &fitted.report;
    crate::log::note(format!(
        "fitted '{}': {} of {} frames, {} markers of set {}, height {:.3} m ({}), mass {} kg ({}), RMS mean {:.1} mm, median {:.1} mm, p95 {:.1} mm, {:.0} frames/s",
        name,
        r.fitted_frames,
        r.frames,
        r.markers_used.len(),
        r.marker_set,
        r.height_m,
        r.height_source,
        r.mass_kg,
        r.mass_source,
        r.rms_mm_mean,
        r.rms_mm_median,
        r.rms_mm_p95,
        r.frames_per_second
    ));
    if r.mass_source == "default" {
        crate::log::note(format!(
            "no mass given (--mass, or the input's ModelProcessorConfig): {} kg written; the fit does not depend on it",
            r.mass_kg
        ));
    }
    if !r.unknown_labels.is_empty() {
        crate::log::note(format!(
            "{} label(s) not in marker set {}, not fitted: {}",
            r.unknown_labels.len(),
            r.marker_set,
            r.unknown_labels.join(", ")
        ));
    }
    if !r.markers_not_fitted.is_empty() {
        crate::log::note(format!(
            "marker(s) with weight 0 in set {}, not fitted: {}",
            r.marker_set,
            r.markers_not_fitted.join(", ")
        ));
    }
    Ok(fitted)
}

/// Calibrate on the static trial at `path` (a capture, or an MMM file's first motion with markers)
/// with the subject's `options`.
fn calibrate_on_static(path: &Path, options: &FitOptions) -> anyhow::Result<Calibration> {
    let is_mmm = mmm::io::extension(path).as_deref() == Some("xml");
    let markers = if is_mmm {
        let file = mmm::xml::read(path)?;
        let sensor = file
            .motions
            .iter()
            .find_map(|m| m.markers().filter(|s| s.frames() > 0))
            .with_context(|| format!("{}: no MoCapMarker data to calibrate on", path.display()))?;
        sensor.clone()
    } else {
        // Every marker of the static trial (all subjects, as labelled), in mm.
        super::capture::read(path, None, None)?
            .markers
            .to_marker_sensor()
    };
    let calibration = fit::calibrate_on(&markers, options)
        .with_context(|| format!("{}: calibrating on the static trial", path.display()))?;
    crate::log::note(format!(
        "calibrated {} markers on static trial {} ({} frames, height {:.3} m, RMS {:.1} mm)",
        calibration.report.markers_used.len(),
        path.display(),
        calibration.report.fitted_frames,
        calibration.height_m,
        calibration.report.rms_mm_mean
    ));
    Ok(calibration)
}

/// The motion file, then the report (so a failed motion write leaves neither).
fn write_outputs(
    job: &Job,
    file: &MotionFile,
    report: &fit::FitReport,
    warnings: &[mmm::Warning],
    notes: &[String],
) -> anyhow::Result<()> {
    write_atomically(job.output, |w| {
        Ok(mmm::xml::write(file, w, mmm::Format::V2)?)
    })?;
    if let Some(path) = job.report {
        let json = serde_json::to_vec_pretty(&report_json(report, warnings, notes)?)?;
        write_atomically(path, |w| {
            w.write_all(&json)?;
            Ok(())
        })?;
    }
    Ok(())
}

/// The fit report's JSON: its fields, then the warnings by kind and the notes.
fn report_json(
    report: &fit::FitReport,
    warnings: &[mmm::Warning],
    notes: &[String],
) -> anyhow::Result<serde_json::Value> {
    let mut doc = serde_json::to_value(report)?;
    doc["warnings"] = crate::batch::by_kind(warnings);
    doc["notes"] = serde_json::json!(notes);
    Ok(doc)
}
