//! `mmm.read`, `mmm.write`, `MotionFile` and `Motion`: MMM motion files with numpy arrays.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use numpy::{
    AllowTypeChange, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2, PyArrayLike3,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use crate::arrays;
use crate::errors::{raise_message, warn_all, Kind, OrRaise};

/// An MMM document: its motions in file order (`mmm.read` gives one, `MotionFile([...])` makes
/// one).
#[pyclass(module = "mmm", frozen)]
pub struct MotionFile {
    /// The document less its motions (format, `<MMM>` attributes, unknown elements).
    pub head: mmm::MotionFile,
    pub motions: Vec<Py<Motion>>,
}

/// One motion (subject, object or robot) of an MMM file. Positions are in mm in the world frame
/// (z up), angles in rad, times in s; NaN marks a missing sample.
#[pyclass(module = "mmm", frozen)]
pub struct Motion {
    pub inner: Arc<mmm::Motion>,
    /// The joint data on one time base, merged once for all the array getters.
    trajectory: OnceLock<mmm::JointTrajectory>,
    /// The arrays the getters return, made on first access.
    arrays: MotionArrays,
}

/// A motion's numpy arrays, each made once and then returned read-only, so that a getter in a
/// loop (`motion.joint_angles[i]`) copies nothing.
struct MotionArrays {
    timesteps: PyOnceLock<Py<PyArray1<f64>>>,
    root_position: PyOnceLock<Py<PyArray2<f64>>>,
    root_rotation: PyOnceLock<Py<PyArray2<f64>>>,
    joint_angles: PyOnceLock<Py<PyArray2<f64>>>,
    marker_timesteps: PyOnceLock<Py<PyArray1<f64>>>,
    markers: PyOnceLock<Py<PyArray3<f64>>>,
}

impl Default for MotionArrays {
    fn default() -> Self {
        MotionArrays {
            timesteps: PyOnceLock::new(),
            root_position: PyOnceLock::new(),
            root_rotation: PyOnceLock::new(),
            joint_angles: PyOnceLock::new(),
            marker_timesteps: PyOnceLock::new(),
            markers: PyOnceLock::new(),
        }
    }
}

/// (T, 3) root rows, all NaN when the motion has no root pose.
fn root_rows<'py>(
    py: Python<'py>,
    rows: Option<&[[f64; 3]]>,
    frames: usize,
) -> Bound<'py, PyArray2<f64>> {
    let rows = rows.map_or_else(|| vec![[f64::NAN; 3]; frames], <[_]>::to_vec);
    arrays::matrix(py, rows.into_flattened(), 3)
}

/// The array in `cell`, made by `make` (and set read-only: the Motion is immutable) the first time.
fn shared<'py, A>(
    py: Python<'py>,
    cell: &PyOnceLock<Py<A>>,
    make: impl FnOnce() -> Bound<'py, A>,
) -> PyResult<Bound<'py, A>> {
    let array = cell.get_or_try_init(py, || {
        let array = make();
        let read_only = PyDict::new(py);
        read_only.set_item("write", false)?;
        array
            .as_any()
            .call_method("setflags", (), Some(&read_only))?;
        Ok::<_, PyErr>(array.unbind())
    })?;
    Ok(array.bind(py).clone())
}

impl MotionFile {
    pub fn from_file(py: Python<'_>, mut file: mmm::MotionFile) -> PyResult<MotionFile> {
        let motions = std::mem::take(&mut file.motions)
            .into_iter()
            .map(|m| Py::new(py, Motion::new(m)))
            .collect::<PyResult<_>>()?;
        Ok(MotionFile {
            head: file,
            motions,
        })
    }

    /// The whole document (the motions cloned out of their Python objects).
    pub fn to_file(&self) -> mmm::MotionFile {
        let mut file = self.head.clone();
        file.motions = self
            .motions
            .iter()
            .map(|m| m.get().inner.as_ref().clone())
            .collect();
        file
    }
}

impl Motion {
    pub fn new(motion: mmm::Motion) -> Motion {
        Motion {
            inner: Arc::new(motion),
            trajectory: OnceLock::new(),
            arrays: MotionArrays::default(),
        }
    }

    fn trajectory(&self) -> &mmm::JointTrajectory {
        self.trajectory
            .get_or_init(|| self.inner.joint_trajectory())
    }
}

#[pymethods]
impl MotionFile {
    /// A document of `motions` (MMM 2.0).
    #[new]
    fn py_new(motions: Vec<Py<Motion>>) -> MotionFile {
        MotionFile {
            head: mmm::MotionFile::default(),
            motions,
        }
    }

    /// The motions, in file order.
    #[getter]
    fn motions(&self, py: Python<'_>) -> Vec<Py<Motion>> {
        self.motions.iter().map(|m| m.clone_ref(py)).collect()
    }

    /// The dialect the file was read in: `"mmm-2.0"` or `"mmm-legacy"`.
    #[getter]
    fn format(&self) -> &'static str {
        self.head.format.as_str()
    }

    /// The motion named `name`.
    fn motion(&self, py: Python<'_>, name: &str) -> PyResult<Py<Motion>> {
        self.motions
            .iter()
            .find(|m| m.get().inner.name == name)
            .map(|m| m.clone_ref(py))
            .ok_or_else(|| {
                let names: Vec<String> = self
                    .motions
                    .iter()
                    .map(|m| m.get().inner.name.clone())
                    .collect();
                raise_message(
                    Kind::Usage,
                    format!("no motion named '{name}' (motions: {})", names.join(", ")),
                )
            })
    }

    fn __len__(&self) -> usize {
        self.motions.len()
    }

    fn __repr__(&self) -> String {
        let names: Vec<String> = self
            .motions
            .iter()
            .map(|m| m.get().inner.name.clone())
            .collect();
        format!("MotionFile([{}])", names.join(", "))
    }
}

#[pymethods]
impl Motion {
    /// A motion from arrays. `timesteps` (T,) s; `root_position` (T, 3) mm and `root_rotation`
    /// (T, 3) roll, pitch, yaw rad (R = Rz·Ry·Rx) make a ModelPose sensor; `joint_angles` (T, J)
    /// rad with `joint_names` a Kinematic sensor; `markers` (T, M, 3) mm (NaN: not recorded) with
    /// `marker_names` a MoCapMarker sensor. `model` is the model path (`mmm.xml`: the reference
    /// model, scaled by `height_m` and `mass_kg`).
    #[new]
    #[pyo3(signature = (name, timesteps, *, root_position=None, root_rotation=None,
        joint_names=None, joint_angles=None, marker_names=None, markers=None,
        model="mmm.xml".to_string(), height_m=None, mass_kg=None))]
    #[allow(clippy::too_many_arguments)]
    fn py_new(
        name: String,
        timesteps: PyArrayLike1<'_, f64, AllowTypeChange>,
        root_position: Option<PyArrayLike2<'_, f64, AllowTypeChange>>,
        root_rotation: Option<PyArrayLike2<'_, f64, AllowTypeChange>>,
        joint_names: Option<Vec<String>>,
        joint_angles: Option<PyArrayLike2<'_, f64, AllowTypeChange>>,
        marker_names: Option<Vec<String>>,
        markers: Option<PyArrayLike3<'_, f64, AllowTypeChange>>,
        model: Option<String>,
        height_m: Option<f64>,
        mass_kg: Option<f64>,
    ) -> PyResult<Motion> {
        let timesteps_s = timesteps.as_array().to_vec();
        let frames = timesteps_s.len();
        let mut sensors = Vec::new();
        if root_position.is_some() || root_rotation.is_some() {
            let position = shaped3(root_position, frames, "root_position")?;
            let rotation = shaped3(root_rotation, frames, "root_rotation")?;
            sensors.push(mmm::Sensor::ModelPose(mmm::ModelPoseSensor {
                timesteps_s: timesteps_s.clone(),
                root_position_mm: position,
                root_rotation_rpy_rad: rotation,
                ..Default::default()
            }));
        }
        if let Some(angles) = joint_angles {
            let joints = joint_names.unwrap_or_default();
            let angles = angles.as_array();
            if angles.dim() != (frames, joints.len()) {
                return Err(shape_error(
                    "joint_angles",
                    angles.shape(),
                    "(T, len(joint_names))",
                ));
            }
            sensors.push(mmm::Sensor::Kinematic(mmm::KinematicSensor {
                joints,
                timesteps_s: timesteps_s.clone(),
                positions: angles.iter().copied().collect(),
                ..Default::default()
            }));
        }
        if let Some(markers) = markers {
            sensors.push(mmm::Sensor::MoCapMarker(marker_sensor(
                markers,
                marker_names.unwrap_or_default(),
                &timesteps_s,
            )?));
        }
        let processor =
            (height_m.is_some() || mass_kg.is_some()).then(|| mmm::ModelProcessorConfig {
                kind: "Winter".into(),
                height_m,
                mass_kg,
                ..Default::default()
            });
        Ok(Motion::new(mmm::Motion {
            name,
            model: model.map(|path| mmm::ModelRef {
                path,
                processor,
                ..Default::default()
            }),
            sensors,
            ..Default::default()
        }))
    }

    /// The motion's name (`--motion` of the CLI).
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// `"human"`, `"object"` or `"robot"` (inferred from the model and sensors).
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind().as_str()
    }

    /// The model path as written (`mmm.xml` for the reference model), or None.
    #[getter]
    fn model(&self) -> Option<String> {
        self.inner.model.as_ref().map(|m| m.path.clone())
    }

    /// The subject's body height, m (ModelProcessorConfig), or None.
    #[getter]
    fn height_m(&self) -> Option<f64> {
        self.inner.height_m()
    }

    /// The subject's body mass, kg, or None.
    #[getter]
    fn mass_kg(&self) -> Option<f64> {
        self.inner.mass_kg()
    }

    /// (T,) s: the joint and root-pose time base (the Kinematic and ModelPose sensors merged);
    /// for a motion with markers only, the markers' timesteps.
    #[getter]
    fn timesteps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        shared(py, &self.arrays.timesteps, || {
            let t = self.trajectory();
            match self.inner.markers() {
                Some(m) if t.timesteps_s.is_empty() => arrays::vector(py, m.timesteps_s.clone()),
                _ => arrays::vector(py, t.timesteps_s.clone()),
            }
        })
    }

    /// (T, 3) mm, world frame: the root position per `timesteps` (NaN without a sample).
    #[getter]
    fn root_position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        shared(py, &self.arrays.root_position, || {
            let t = self.trajectory();
            root_rows(py, t.root_position_mm.as_deref(), t.timesteps_s.len())
        })
    }

    /// (T, 3) rad: the root orientation as roll, pitch, yaw (R = Rz(yaw)·Ry(pitch)·Rx(roll)).
    #[getter]
    fn root_rotation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        shared(py, &self.arrays.root_rotation, || {
            let t = self.trajectory();
            root_rows(py, t.root_rotation_rpy_rad.as_deref(), t.timesteps_s.len())
        })
    }

    /// The joint names, the columns of `joint_angles`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.trajectory().joints.clone()
    }

    /// (T, J) rad (mm for prismatic joints), per `timesteps`; NaN without a sample.
    #[getter]
    fn joint_angles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        shared(py, &self.arrays.joint_angles, || {
            let t = self.trajectory();
            arrays::matrix(py, t.values.clone(), t.joints.len())
        })
    }

    /// The labels of the recorded markers (MoCapMarker sensor), the columns of `markers`.
    #[getter]
    fn marker_names(&self) -> Vec<String> {
        self.inner
            .markers()
            .map(|m| m.labels.clone())
            .unwrap_or_default()
    }

    /// (T_m,) s: the recorded markers' timesteps.
    #[getter]
    fn marker_timesteps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        shared(py, &self.arrays.marker_timesteps, || {
            let t = self.inner.markers().map(|m| m.timesteps_s.clone());
            arrays::vector(py, t.unwrap_or_default())
        })
    }

    /// (T_m, M, 3) mm, world frame: the recorded markers; NaN where a marker was not recorded.
    #[getter]
    fn markers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        shared(py, &self.arrays.markers, || match self.inner.markers() {
            Some(m) => arrays::points(py, marker_positions(m), m.labels.len()),
            None => arrays::points(py, Vec::new(), 0),
        })
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!("Motion(name={:?}, kind={:?})", m.name, m.kind().as_str())
    }
}

/// Positions with NaN where not present.
pub fn marker_positions(m: &mmm::MarkerSensor) -> Vec<[f64; 3]> {
    m.positions_mm
        .iter()
        .zip(&m.present)
        .map(|(p, &present)| if present { *p } else { [f64::NAN; 3] })
        .collect()
}

fn marker_sensor(
    markers: PyArrayLike3<'_, f64, AllowTypeChange>,
    labels: Vec<String>,
    timesteps_s: &[f64],
) -> PyResult<mmm::MarkerSensor> {
    let markers = markers.as_array();
    if markers.dim() != (timesteps_s.len(), labels.len(), 3) {
        return Err(shape_error(
            "markers",
            markers.shape(),
            "(T, len(marker_names), 3)",
        ));
    }
    let flat = markers
        .to_shape((timesteps_s.len() * labels.len(), 3))
        .map_err(|e| raise_message(Kind::Usage, format!("markers: {e}")))?;
    let positions_mm = arrays::triples(flat.view());
    let present = positions_mm
        .iter()
        .map(|p| p.iter().all(|v| v.is_finite()))
        .collect();
    Ok(mmm::MarkerSensor {
        labels,
        timesteps_s: timesteps_s.to_vec(),
        positions_mm,
        present,
        ..Default::default()
    })
}

fn shaped3(
    array: Option<PyArrayLike2<'_, f64, AllowTypeChange>>,
    frames: usize,
    what: &str,
) -> PyResult<Vec<[f64; 3]>> {
    match array {
        None => Ok(vec![[0.0; 3]; frames]),
        Some(a) if a.as_array().dim() == (frames, 3) => Ok(arrays::triples(a.as_array())),
        Some(a) => Err(shape_error(what, a.as_array().shape(), "(T, 3)")),
    }
}

fn shape_error(what: &str, shape: &[usize], expected: &str) -> PyErr {
    raise_message(
        Kind::Usage,
        format!("{what}: shape {shape:?}, expected {expected}"),
    )
}

/// Reads an MMM motion file (legacy or 2.0).
#[pyfunction]
pub fn read(py: Python<'_>, path: PathBuf) -> PyResult<MotionFile> {
    let file = py.detach(|| mmm::xml::read(&path)).or_read_error()?;
    MotionFile::from_file(py, file)
}

/// Writes `motion_file` to `path` atomically (a failed write leaves no file) in MMM 2.0, or with
/// `legacy=True` in the legacy dialect (markers and other sensors dropped, with a warning). A file
/// read in the other dialect is converted as `mmm convert IN.xml -o OUT.xml [--legacy]` converts
/// it; a 2.0 document (a fit's, a retargeting's) is written as the CLI writes it.
#[pyfunction]
#[pyo3(signature = (motion_file, path, legacy=false))]
pub fn write(
    py: Python<'_>,
    motion_file: &MotionFile,
    path: PathBuf,
    legacy: bool,
) -> PyResult<()> {
    let file = motion_file.to_file();
    let (file, warnings, format) = if legacy {
        let converted = mmm::convert::to_legacy(&file);
        (converted.file, converted.warnings, mmm::Format::Legacy)
    } else if file.format == mmm::Format::Legacy {
        (mmm::convert::to_v2(&file), Vec::new(), mmm::Format::V2)
    } else {
        (file, Vec::new(), mmm::Format::V2)
    };
    py.detach(|| write_file(&path, |w| mmm::xml::write(&file, w, format)))?;
    warn_all(py, &warnings)
}

/// Writes `path` atomically through `write`; an error says `writing PATH: …` as the CLI does.
pub fn write_file(
    path: &std::path::Path,
    write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> PyResult<()> {
    mmm::io::write_atomically(path, write).map_err(|e| {
        let message = format!("writing {}: {}", path.display(), mmm::error::message(&e));
        raise_message(Kind::Output, message)
    })
}
