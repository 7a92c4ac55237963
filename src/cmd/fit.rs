//! `mmm convert CAPTURE|MARKERS.xml -o OUT.xml`: fit the reference model to recorded markers
//! (`mmm_converters::fit`), writing an MMM 2.0 motion and optionally a JSON report.

use std::path::{Path, PathBuf};

use anyhow::Context;
use mmm::{MarkerSensor, Motion, MotionFile};
use mmm_converters::fit::{self, FitOptions, MarkerSet};
use mmm_converters::MarkerMotion;

use crate::exit::Outcome;
use crate::output::write_atomically;

/// The fitting flags of `mmm convert`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct FitArgs {
    /// Fitting: the capture's marker set (kit, plug-in-gait, plug-in-gait-lower, cmu) or a TOML
    /// mapping file (see the README). Default: the built-in set matching most labels.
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
    /// Fitting: write the fit statistics (RMS per frame: mean, median, p95; per marker; frames/s;
    /// limit violations) as JSON to this file.
    #[arg(long, value_name = "REPORT.json")]
    pub report: Option<PathBuf>,
}

impl FitArgs {
    /// Whether any fitting flag was given (an MMM input is then fitted instead of converted).
    pub fn requested(&self) -> bool {
        self.marker_set.is_some()
            || self.mass.is_some()
            || self.calibrate.is_some()
            || self.smoothness.is_some()
            || self.report.is_some()
    }
}

/// What the fit is told about the subject besides the flags.
struct Subject {
    name: String,
    height_m: Option<f64>,
    /// `given` (--height) or `file` (the input states it), when `height_m` is set.
    height_source: &'static str,
    /// The input's mass (`file`); --mass wins over it.
    mass_kg: Option<f64>,
    /// The recorded markers: fitted, then passed through into the output.
    sensor: MarkerSensor,
}

/// What a fit did: its outcome, and its RMS (mm, mean over the frames) for `mmm batch`.
pub struct Fitted {
    pub outcome: Outcome,
    pub rms_mm_mean: f64,
}

/// Fit the markers of a capture (one subject: `--motion` picks a `Subject:` prefix). Only that
/// subject's `MoCapMarker` sensor is made (what `to_motion_file` would give it), the capture is
/// dropped, and the sensor's samples are lent to the fit and then written out: one copy of the
/// markers instead of four.
pub fn from_capture(
    mut capture: mmm_converters::Capture,
    input: &Path,
    output: &Path,
    motion: Option<&str>,
    height_m: Option<f64>,
    args: &FitArgs,
) -> anyhow::Result<Fitted> {
    // Nothing below reads C3D residuals.
    capture.markers.residuals = None;
    let groups = capture.markers.subject_groups();
    // The motions `to_motion_file` would make, without their data, to choose from.
    let names = MotionFile {
        motions: groups
            .iter()
            .map(|(name, _)| Motion {
                name: name.clone(),
                ..Motion::default()
            })
            .collect(),
        ..MotionFile::default()
    };
    let source = crate::cmd::input::select(&names, motion, input)?;
    if motion.is_none() && names.motions.len() > 1 {
        crate::log::note(format!(
            "fitting subject '{}' of {} (choose with --motion)",
            source.name,
            names.motions.len()
        ));
    }
    let index = names
        .motions
        .iter()
        .position(|m| std::ptr::eq(m, source))
        .unwrap_or_default();
    let points = &groups[index].1;
    let name = match source.name.as_str() {
        "markers" => input
            .file_stem()
            .map_or("subject".into(), |s| s.to_string_lossy().into_owned()),
        n => n.to_owned(),
    };
    let sensor = capture.markers.subject_sensor(points);
    let subject_prefix = MarkerMotion::subject_prefix(&capture.markers.labels[points[0]]);
    let events = capture.markers.event_sensor(subject_prefix);
    let reader_warnings = std::mem::take(&mut capture.warnings);
    let notes = super::capture::not_in_mmm(&capture);
    // The capture's own subject data (C3D `PROCESSING:Height`, `Bodymass`) unless given.
    let (file_height_m, file_mass_kg) = (
        capture.markers.subject_height_m,
        capture.markers.subject_mass_kg,
    );
    drop(capture);
    let subject = Subject {
        name,
        height_m: height_m.or(file_height_m),
        height_source: if height_m.is_some() { "given" } else { "file" },
        mass_kg: file_mass_kg,
        sensor,
    };
    let (mut fitted, report, fit_warnings) = run(subject, input, args)?;
    fitted.sensors.extend(events.map(|e| e.to_sensor()));
    let out = MotionFile {
        motions: vec![fitted],
        ..MotionFile::default()
    };
    // The reader's warnings (cut-off frames, a contradicted up axis) first, then the fit's.
    let mut warnings = reader_warnings;
    warnings.extend(fit_warnings);
    for note in &notes {
        crate::log::note(note);
    }
    write_outputs(output, &out, args, &report, &warnings, &notes)?;
    Ok(Fitted {
        outcome: Outcome::Warnings(warnings),
        rms_mm_mean: report.rms_mm_mean,
    })
}

/// Fit the MoCapMarker sensor of a motion in an MMM file; the other motions are kept and the
/// fitted motion replaces the input one (its joint and pose sensors, its model's scaling).
pub fn from_motion_file(
    file: &MotionFile,
    input: &Path,
    output: &Path,
    motion: Option<&str>,
    height_m: Option<f64>,
    args: &FitArgs,
) -> anyhow::Result<Fitted> {
    let source: &Motion = crate::cmd::input::select(file, motion, input)?;
    let sensor = source
        .markers()
        .filter(|m| m.frames() > 0)
        .with_context(|| {
            format!(
                "{}: motion '{}' has no MoCapMarker data to fit",
                input.display(),
                source.name
            )
        })?;
    let subject = Subject {
        name: source.name.clone(),
        height_m: height_m.or(source.height_m()),
        height_source: if height_m.is_some() { "given" } else { "file" },
        mass_kg: source.mass_kg(),
        sensor: sensor.clone(),
    };
    let (mut fitted, report, warnings) = run(subject, input, args)?;
    // Sensors the fit does not make (events, unknown types) stay with the motion.
    let kept = source
        .sensors
        .iter()
        .filter(|s| matches!(s, mmm::Sensor::Other(_)));
    fitted.sensors.extend(kept.cloned());
    let mut out = mmm::convert::to_v2(file);
    for m in &mut out.motions {
        if m.name == source.name {
            *m = fitted.clone();
        }
    }
    write_outputs(output, &out, args, &report, &warnings, &[])?;
    Ok(Fitted {
        outcome: Outcome::Warnings(warnings),
        rms_mm_mean: report.rms_mm_mean,
    })
}

/// Fit the subject's markers (lent to the fit from its sensor, no copy) and print a summary line
/// and notes: the fitted motion with the markers, the report, the warnings.
fn run(
    mut subject: Subject,
    input: &Path,
    args: &FitArgs,
) -> anyhow::Result<(Motion, fit::FitReport, Vec<mmm::Warning>)> {
    let markers = MarkerMotion::take_from_marker_sensor(&mut subject.sensor);
    let result = fit_markers(
        &markers,
        &subject.name,
        (subject.height_m, subject.height_source, subject.mass_kg),
        input,
        args,
    );
    markers.return_to_sensor(&mut subject.sensor);
    let (mut motion, report, warnings) = result?;
    motion
        .sensors
        .push(mmm::Sensor::MoCapMarker(subject.sensor));
    Ok((motion, report, warnings))
}

/// Fit `markers` (the subject `name`, its height with where it came from, and its mass, if
/// known) and print a summary line and notes: the fitted motion without markers, the report, the
/// warnings.
fn fit_markers(
    markers: &MarkerMotion,
    name: &str,
    (height_m, height_source, mass_kg): (Option<f64>, &'static str, Option<f64>),
    input: &Path,
    args: &FitArgs,
) -> anyhow::Result<(Motion, fit::FitReport, Vec<mmm::Warning>)> {
    let marker_set = args
        .marker_set
        .as_deref()
        .map(MarkerSet::from_arg)
        .transpose()?;
    let mut options = FitOptions {
        marker_set,
        height_m,
        mass_kg: args.mass.or(mass_kg),
        calibrate: args.calibrate.is_some(),
        smoothness: args.smoothness.unwrap_or(0.0),
        threads: 0,
    };
    let mut height_source = height_m.map(|_| height_source);
    if let Some(Some(path)) = &args.calibrate {
        options = calibrate_on_static(path, &options)?;
        height_source = height_source.or(Some("static-trial"));
    }
    let mut result = fit::fit(markers, &options)
        .with_context(|| format!("{}: fitting motion '{name}'", input.display()))?;
    result.report.calibrated = args.calibrate.is_some();
    if let Some(source) = height_source {
        result.report.height_source = source;
    }
    result.report.mass_source = match (args.mass, mass_kg) {
        (Some(_), _) => "given",
        (None, Some(_)) => "file",
        (None, None) => "default",
    };
    let r = &result.report;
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
    if options.mass_kg.is_none() {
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
    let motion = result.to_motion(name, None);
    Ok((motion, result.report, result.warnings))
}

/// Calibrate on the static trial at `path` (a capture, or an MMM file's first motion with markers)
/// and return the options to fit the motion trial with.
fn calibrate_on_static(path: &Path, options: &FitOptions) -> anyhow::Result<FitOptions> {
    let is_mmm = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xml"));
    let markers = if is_mmm {
        let file = mmm::xml::read_file(path)?;
        let sensor = file
            .motions
            .iter()
            .find_map(|m| m.markers().filter(|s| s.frames() > 0))
            .with_context(|| format!("{}: no MoCapMarker data to calibrate on", path.display()))?;
        MarkerMotion::from_marker_sensor(sensor, None)
    } else {
        super::capture::read(path, None, None)?.markers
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
    Ok(calibration.options(options))
}

/// The motion file, then the report (so a failed motion write leaves neither).
fn write_outputs(
    output: &Path,
    file: &MotionFile,
    args: &FitArgs,
    report: &fit::FitReport,
    warnings: &[mmm::Warning],
    notes: &[String],
) -> anyhow::Result<()> {
    write_atomically(output, |w| Ok(mmm::xml::write(file, w, mmm::Format::V2)?))?;
    if let Some(path) = &args.report {
        let mut doc = serde_json::to_value(report)?;
        doc["warnings"] = crate::batch::by_kind(warnings);
        doc["notes"] = serde_json::json!(notes);
        let json = serde_json::to_vec_pretty(&doc)?;
        write_atomically(path, |w| {
            w.write_all(&json)?;
            Ok(())
        })?;
    }
    Ok(())
}
