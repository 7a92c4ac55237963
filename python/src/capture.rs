//! `mmm.read_capture` and `Capture`: C3D, TRC, CSV/TSV exports and BVH files as numpy arrays.

use std::path::PathBuf;
use std::sync::Arc;

use mmm_converters::axes::Up;
use mmm_converters::capture::ReadOptions;
use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arrays;
use crate::errors::{raise_message, warn_all, Kind, OrRaise};

/// A capture read into the MMM world (z up). Its points are in mm whatever the file's unit
/// (`units` says what the file stored), NaN where a sample is missing.
#[pyclass(module = "mmm", frozen)]
pub struct Capture {
    /// The capture as read, for fitting.
    pub inner: Arc<mmm_converters::Capture>,
    /// The file it was read from (fitting names it in messages).
    pub path: PathBuf,
    points: Py<PyArray3<f64>>,
    times: Py<PyArray1<f64>>,
    analog: Py<PyArray2<f64>>,
}

#[pymethods]
impl Capture {
    /// (T, P, 3) mm, MMM world frame (z up); NaN where a point has no sample.
    #[getter]
    fn points(&self, py: Python<'_>) -> Py<PyArray3<f64>> {
        self.points.clone_ref(py)
    }

    /// (T,) s: the time of each frame (the file's, else frame / rate).
    #[getter]
    fn times(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.times.clone_ref(py)
    }

    /// The point labels (`Subject:` prefixes kept), the columns of `points`.
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.inner.markers.labels.clone()
    }

    /// The point frame rate, Hz (0 when the file does not say).
    #[getter]
    fn rate_hz(&self) -> f64 {
        self.inner.markers.rate_hz
    }

    /// The length unit the file stores its points in (`mm`, `cm`, `m`, …); `points` are mm.
    #[getter]
    fn units(&self) -> &'static str {
        self.inner.markers.units.as_str()
    }

    /// The format the file was read as (`c3d`, `trc`, `vicon_csv`, `bvh`, …).
    #[getter]
    fn format(&self) -> &'static str {
        self.inner.format.as_str()
    }

    /// The file's up axis (`z`, `y`, `-y`, …), as given, by convention or detected.
    #[getter]
    fn up(&self) -> String {
        self.inner.up.up.to_string()
    }

    /// (T_a, C): the analog channels (C3D), scaled; empty (0, 0) for other formats.
    #[getter]
    fn analog(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.analog.clone_ref(py)
    }

    /// The analog channel labels, the columns of `analog`.
    #[getter]
    fn analog_labels(&self) -> Vec<String> {
        self.inner.markers.analog.labels.clone()
    }

    /// The analog sample rate, Hz.
    #[getter]
    fn analog_rate_hz(&self) -> f64 {
        self.inner.markers.analog.rate_hz
    }

    /// The capture's events in time order: dicts of `label`, `time_s` (capture time base),
    /// `context` and `subject`.
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for e in &self.inner.markers.events {
            let event = PyDict::new(py);
            event.set_item("label", &e.label)?;
            event.set_item("time_s", e.time_s)?;
            event.set_item("context", &e.context)?;
            event.set_item("subject", &e.subject)?;
            list.append(event)?;
        }
        Ok(list)
    }

    /// The capture as an MMM MotionFile: a MoCapMarker sensor (mm) per subject prefix, as
    /// `mmm convert CAPTURE -o OUT.xml` writes it without fitting.
    fn to_motion_file(&self, py: Python<'_>) -> PyResult<crate::motion::MotionFile> {
        crate::motion::MotionFile::from_file(py, self.inner.to_motion_file())
    }

    fn __repr__(&self) -> String {
        let m = &self.inner.markers;
        format!(
            "Capture({}: {} frames, {} points, {} Hz)",
            self.inner.format.as_str(),
            m.frames,
            m.points(),
            m.rate_hz
        )
    }
}

/// Reads a capture file (C3D, TRC, Vicon/Qualisys/Motive/KTH CSV exports, BVH) into the MMM world
/// (z up). `up` is the file's up axis (`"x"`, `"y"`, `"z"`, optionally signed: `"-y"`); default:
/// the format's convention, for C3D found in the markers. The reader's warnings are issued as
/// `mmm.MmmWarning`s.
#[pyfunction]
#[pyo3(signature = (path, up=None))]
pub fn read_capture(py: Python<'_>, path: PathBuf, up: Option<&str>) -> PyResult<Capture> {
    let up: Option<Up> = up
        .map(|text| {
            text.parse()
                .map_err(|e: String| raise_message(Kind::Usage, e))
        })
        .transpose()?;
    let options = ReadOptions { up, bvh_unit: None };
    let (capture, points, times, analog) = py
        .detach(|| {
            let capture = mmm_converters::capture::read_with(&path, options)?;
            let (points, times, analog) = capture_arrays(&capture.markers);
            Ok::<_, mmm_converters::CaptureError>((capture, points, times, analog))
        })
        .or_read_error()?;
    warn_all(py, &capture.warnings)?;
    let m = &capture.markers;
    let (per_frame, channels) = (m.points(), m.analog.channels());
    Ok(Capture {
        points: arrays::points(py, points, per_frame).unbind(),
        times: arrays::vector(py, times).unbind(),
        analog: arrays::matrix(py, analog, channels).unbind(),
        inner: Arc::new(capture),
        path,
    })
}

/// The points (mm, NaN where missing), frame times and analog values of a capture.
fn capture_arrays(m: &mmm_converters::MarkerMotion) -> (Vec<[f64; 3]>, Vec<f64>, Vec<f64>) {
    let points = m.points();
    let mut xyz = Vec::with_capacity(m.frames * points);
    for f in 0..m.frames {
        for p in 0..points {
            xyz.push(m.position_mm(f, p).unwrap_or([f64::NAN; 3]));
        }
    }
    let times = (0..m.frames).map(|f| m.time_s(f)).collect();
    let analog = m.analog.values.iter().map(|&v| f64::from(v)).collect();
    (xyz, times, analog)
}
