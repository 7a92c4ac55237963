//! `mmm.handover.Database`: the handover motion database (build, save, load, synthesise).

use std::path::PathBuf;

use mmm_handover::{BuildParams, SynthParams};
use pyo3::prelude::*;

use crate::errors::{raise_message, Kind, OrRaise};
use crate::json;
use crate::motion::MotionFile;

/// A handover motion database of passer → receiver clips (`mmm handover build`).
#[pyclass(module = "mmm.handover", frozen)]
pub struct Database {
    inner: mmm_handover::Database,
}

#[pymethods]
impl Database {
    /// Builds a database of `motions` (MotionFiles, or `(clip name, MotionFile)` pairs) whose
    /// motions `passer` and `receiver` hand over an object; `markers`: the passer markers of the
    /// state (`all` or a comma-separated list), as `mmm handover build --markers`.
    #[staticmethod]
    #[pyo3(signature = (motions, passer, receiver, markers="all", min_frames=None))]
    fn build(
        py: Python<'_>,
        motions: Vec<Bound<'_, PyAny>>,
        passer: &str,
        receiver: &str,
        markers: &str,
        min_frames: Option<usize>,
    ) -> PyResult<Database> {
        let clips = clips(&motions)?;
        let mut params = BuildParams {
            markers: markers
                .parse()
                .map_err(|e| raise_message(Kind::Usage, format!("markers: {e}")))?,
            ..BuildParams::default()
        };
        if let Some(n) = min_frames {
            params.tree.min_frames = n;
        }
        let db = py
            .detach(|| mmm_handover::build(&clips, passer, receiver, &params))
            .or_raise(Kind::Handover)?;
        Ok(Database { inner: db })
    }

    /// Writes the database file (`mmm handover build -o`) atomically.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let bytes = self.inner.to_bytes();
        py.detach(|| crate::motion::write_file(&path, |w| w.write_all(&bytes)))
    }

    /// Reads a database file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Database> {
        let db = py
            .detach(|| mmm_handover::Database::load(&path))
            .or_raise(Kind::Handover)?;
        Ok(Database { inner: db })
    }

    /// The receiver's motion for the passer of `observed` (`mmm handover synthesize`): returns
    /// the MotionFile of the receiver and the report dict. `window_s` s, `wc` and `m` as the CLI's
    /// `--window-s`, `--wc` and `--m`.
    #[pyo3(signature = (observed, window_s=0.1, wc=0.1, m=10))]
    fn synthesize(
        &self,
        py: Python<'_>,
        observed: &MotionFile,
        window_s: f64,
        wc: f64,
        m: usize,
    ) -> PyResult<(MotionFile, Py<PyAny>)> {
        let observed = observed.to_file();
        let mut params = SynthParams {
            window_s,
            ..SynthParams::default()
        };
        params.search.wc = wc;
        params.search.m = m;
        let (receiver, report) = py
            .detach(|| mmm_handover::synthesize(&self.inner, &observed, &params))
            .or_raise(Kind::Handover)?;
        Ok((
            MotionFile::from_file(py, receiver)?,
            json::to_py(py, &report)?,
        ))
    }

    /// Frames of the database.
    #[getter]
    fn frames(&self) -> usize {
        self.inner.frames()
    }

    /// The passer's and receiver's motion names.
    #[getter]
    fn roles(&self) -> (String, String) {
        (
            self.inner.meta.passer.clone(),
            self.inner.meta.receiver.clone(),
        )
    }
}

/// `(name, file)` clips of MotionFiles (named `clip<i>`) or `(name, MotionFile)` pairs.
fn clips(motions: &[Bound<'_, PyAny>]) -> PyResult<Vec<(String, mmm::MotionFile)>> {
    motions
        .iter()
        .enumerate()
        .map(|(i, item)| {
            if let Ok(file) = item.cast::<MotionFile>() {
                return Ok((format!("clip{i}"), file.get().to_file()));
            }
            let (name, file): (String, Bound<'_, MotionFile>) = item.extract().map_err(|_| {
                raise_message(
                    Kind::Usage,
                    "motions: MotionFiles or (name, MotionFile) pairs".into(),
                )
            })?;
            Ok((name, file.get().to_file()))
        })
        .collect()
}
