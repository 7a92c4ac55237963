//! `mmm.fit`, `mmm.joint_positions`, `mmm.virtual_markers`: the reference model fitted to markers,
//! and forward kinematics over a motion's frames.

use std::path::{Path, PathBuf};

use mmm_fit::{Calibration, FitOptions, FittedSubject, MarkerSet, Subject};
use numpy::PyArray3;
use pyo3::prelude::*;

use crate::arrays;
use crate::capture::Capture;
use crate::errors::{raise_message, warn_all, Kind, OrRaise};
use crate::json;
use crate::motion::{marker_positions, Motion, MotionFile};

/// Fits the MMM reference model to the markers of a capture (one subject: `subject` picks a
/// `Subject:` prefix) or of a motion's MoCapMarker sensor, as `mmm convert` does. `marker_set`: a
/// built-in set (`kit`, the default, `plug-in-gait`, `cmu`, …), a TOML mapping file, or `"auto"`
/// (or None) for the built-in set matching most labels, the CLI's default. `height` m, `mass` kg
/// (default: the file's, else estimated / 70). `calibrate`: True calibrates the marker offsets on
/// the fitted data; a path (capture or MMM file), Capture or Motion calibrates them on that static
/// trial (`mmm convert --calibrate [STATIC]`). `smoothness`: joint-velocity penalty (mm² per
/// rad²). Returns the fitted MotionFile and the report dict of `mmm convert --report`.
#[pyfunction]
#[pyo3(signature = (capture_or_motion, marker_set=Some("kit".to_owned()), height=None, mass=None,
    calibrate=None, subject=None, smoothness=0.0),
    text_signature = "(capture_or_motion, marker_set='kit', height=None, mass=None, \
    calibrate=None, subject=None, smoothness=0.0)")]
#[allow(clippy::too_many_arguments)]
pub fn fit(
    py: Python<'_>,
    capture_or_motion: &Bound<'_, PyAny>,
    marker_set: Option<String>,
    height: Option<f64>,
    mass: Option<f64>,
    calibrate: Option<&Bound<'_, PyAny>>,
    subject: Option<String>,
    smoothness: f64,
) -> PyResult<(MotionFile, Py<PyAny>)> {
    let (subject, path, warnings) = subject_of(capture_or_motion, subject.as_deref())?;
    let marker_set = marker_set
        .as_deref()
        .filter(|name| *name != "auto")
        .map(MarkerSet::by_name_or_file)
        .transpose()
        .or_raise(Kind::Fit)?;
    let set_warning = marker_set
        .as_ref()
        .and_then(|set| kit_contradicted(set, &subject.sensor.labels));
    let options = FitOptions {
        marker_set,
        height_m: height,
        mass_kg: mass,
        calibrate: calibrate.is_some_and(|c| c.is_truthy().unwrap_or(false)),
        smoothness,
        threads: 0,
    };
    let static_trial = calibrate.map(static_markers).transpose()?.flatten();
    let name = subject.name.clone();
    let fitted = py.detach(|| {
        let calibration = match &static_trial {
            Some(markers) => Some(calibrate_on(markers, &subject.options(&options))?),
            None => None,
        };
        subject
            .fit(&options, calibration.as_ref())
            .map_err(|e| fit_error(&path, &name, &e))
    })?;
    let FittedSubject {
        motion,
        report,
        warnings: fit_warnings,
    } = fitted;
    warn_all(py, &warnings)?;
    warn_all(py, set_warning.as_slice())?;
    warn_all(py, &fit_warnings)?;
    let report = json::to_py(py, &report)?;
    let file = FittedSubject {
        motion,
        report: Default::default(),
        warnings: Vec::new(),
    }
    .into_motion_file();
    Ok((MotionFile::from_file(py, file)?, report))
}

/// A `Contradicted` warning when the KIT set (the default) was used on labels another built-in
/// set knows more of: a Plug-in Gait capture fits with a few KIT-named markers, badly.
fn kit_contradicted(set: &MarkerSet, labels: &[String]) -> Option<mmm::Warning> {
    if set.name != "kit" {
        return None; // a set the caller chose on purpose
    }
    let labels = || labels.iter().map(String::as_str);
    let best = MarkerSet::best_builtin(labels());
    let (known, best_known) = (set.matches(labels()), best.matches(labels()));
    (best_known > known).then(|| {
        mmm::Warning::new(
            mmm::WarningKind::Contradicted,
            format!(
                "marker set kit knows {known} of the {} labels, {name} knows {best_known}: \
                 marker_set='{name}' (or 'auto') fits with it",
                labels().count(),
                name = best.name,
            ),
        )
    })
}

/// The subject to fit, the path messages name, and the capture reader's warnings.
fn subject_of(
    input: &Bound<'_, PyAny>,
    name: Option<&str>,
) -> PyResult<(Subject, PathBuf, Vec<mmm::Warning>)> {
    if let Ok(capture) = input.cast::<Capture>() {
        let capture = capture.get();
        let path = capture.path.clone();
        let captured = capture
            .inner
            .markers
            .subject(name, &path)
            .or_raise(Kind::Fit)?;
        let subject = Subject::new(captured.name, captured.sensor)
            .with_events(captured.events)
            .with_body(captured.height_m, captured.mass_kg);
        return Ok((subject, path, Vec::new()));
    }
    let motion = input
        .cast::<Motion>()
        .map_err(|_| raise_message(Kind::Usage, "fit takes a Capture or a Motion".to_string()))?;
    let motion = &motion.get().inner;
    let subject = Subject::of_motion(motion).ok_or_else(|| {
        let message = format!("motion '{}' has no MoCapMarker data to fit", motion.name);
        raise_message(Kind::Fit, message)
    })?;
    Ok((subject, PathBuf::from(&motion.name), Vec::new()))
}

/// The markers of the static trial `calibrate` names (a path, Capture or Motion); None for a bool.
fn static_markers(calibrate: &Bound<'_, PyAny>) -> PyResult<Option<mmm::MarkerSensor>> {
    if let Ok(capture) = calibrate.cast::<Capture>() {
        return Ok(Some(capture.get().inner.markers.to_marker_sensor()));
    }
    if let Ok(motion) = calibrate.cast::<Motion>() {
        return motion_markers(&motion.get().inner, &motion.get().inner.name).map(Some);
    }
    if calibrate.is_instance_of::<pyo3::types::PyBool>() {
        return Ok(None);
    }
    match calibrate.extract::<PathBuf>() {
        Ok(path) => static_trial_file(calibrate.py(), &path).map(Some),
        Err(_) => Err(raise_message(
            Kind::Usage,
            "calibrate takes True, a path, a Capture or a Motion".to_string(),
        )),
    }
}

/// The markers of a static trial file: an MMM file's first motion with MoCapMarker data, else a
/// capture's markers (every subject, as labelled), as `--calibrate STATIC` reads them.
fn static_trial_file(py: Python<'_>, path: &Path) -> PyResult<mmm::MarkerSensor> {
    if mmm::io::extension(path).as_deref() == Some("xml") {
        let file = py.detach(|| mmm::xml::read(path)).or_read_error()?;
        let markers = file
            .motions
            .iter()
            .find_map(|m| m.markers().filter(|s| s.frames() > 0));
        return markers
            .cloned()
            .ok_or_else(|| no_static_markers(&path.display().to_string()));
    }
    let capture = py
        .detach(|| mmm_converters::capture::read_with(path, Default::default()))
        .or_read_error()?;
    warn_all(py, &capture.warnings)?;
    Ok(capture.markers.to_marker_sensor())
}

fn motion_markers(motion: &mmm::Motion, source: &str) -> PyResult<mmm::MarkerSensor> {
    let markers = motion.markers().filter(|m| m.frames() > 0);
    markers.cloned().ok_or_else(|| no_static_markers(source))
}

fn no_static_markers(source: &str) -> PyErr {
    raise_message(
        Kind::Fit,
        format!("{source}: no MoCapMarker data to calibrate on"),
    )
}

fn calibrate_on(markers: &mmm::MarkerSensor, options: &FitOptions) -> PyResult<Calibration> {
    mmm_fit::calibrate_on(markers, options).map_err(|e| {
        let message = format!(
            "calibrating on the static trial: {}",
            mmm::error::message(&e)
        );
        raise_message(Kind::Fit, message)
    })
}

/// The CLI's message: `PATH: fitting motion 'NAME': why`.
fn fit_error(path: &Path, name: &str, e: &mmm_fit::FitError) -> PyErr {
    let why = mmm::error::message(e);
    raise_message(
        Kind::Fit,
        format!("{}: fitting motion '{name}': {why}", path.display()),
    )
}

/// The motion's kinematic model: the reference model scaled to its subject, or the robot or
/// model file it names (found beside `base_dir`). A guessed height is a warning.
fn model_of(
    py: Python<'_>,
    motion: &mmm::Motion,
    base_dir: Option<&Path>,
) -> PyResult<mmm::KinematicTree> {
    let (tree, warning) = mmm_robots::motion_model(motion, base_dir, None).or_raise(Kind::Model)?;
    warn_all(py, warning.as_slice())?;
    Ok(tree)
}

/// (T, N, 3) mm: the world position of every joint of the motion that its model has, after
/// forward kinematics per `motion.timesteps` (the CLI's `--csv joint-positions`); NaN in frames
/// with a missing value. `return_names=True` returns `(array, joint names)`. `model_dir`: where a
/// non-reference model file is looked for.
#[pyfunction]
#[pyo3(signature = (motion, return_names=false, model_dir=None))]
pub fn joint_positions<'py>(
    py: Python<'py>,
    motion: &Motion,
    return_names: bool,
    model_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let motion = &motion.inner;
    let tree = model_of(py, motion, model_dir.as_deref())?;
    let (names, xyz) = py.detach(|| mmm::kinematics::motion::joint_positions(motion, &tree));
    let array = arrays::points(py, xyz, names.len());
    with_names(py, array, names, return_names)
}

/// (T, N, 3) mm: the model's virtual markers after forward kinematics per `motion.timesteps` (the
/// CLI's `--csv virtual-markers`); NaN in frames with a missing value. `return_names=True` returns
/// `(array, marker names)`.
#[pyfunction]
#[pyo3(signature = (motion, return_names=false, model_dir=None))]
pub fn virtual_markers<'py>(
    py: Python<'py>,
    motion: &Motion,
    return_names: bool,
    model_dir: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let motion = &motion.inner;
    let tree = model_of(py, motion, model_dir.as_deref())?;
    let sensor = py.detach(|| mmm::kinematics::motion::virtual_markers(motion, &tree));
    let array = arrays::points(py, marker_positions(&sensor), sensor.labels.len());
    with_names(py, array, sensor.labels, return_names)
}

/// The array, or `(array, names)` when they were asked for.
fn with_names<'py>(
    py: Python<'py>,
    array: Bound<'py, PyArray3<f64>>,
    names: Vec<String>,
    return_names: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if return_names {
        Ok((array, names).into_pyobject(py)?.into_any())
    } else {
        Ok(array.into_any())
    }
}
