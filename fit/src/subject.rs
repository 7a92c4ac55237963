//! One subject of a capture, fitted into an MMM motion: what `mmm convert CAPTURE -o OUT.xml`
//! does between reading the capture and writing the motion file.
//!
//! [`Subject::of_capture`] chooses the subject (a `Subject:` label prefix, default the first) and
//! takes its markers, its events and the body height and mass the file states;
//! [`Subject::fit`] fits the reference model to the markers (a height or mass given in the
//! options wins over the file's) and returns the MMM motion with the recorded markers and the
//! events kept alongside.
//!
//! ```no_run
//! use std::path::Path;
//! use mmm_converters::fit::{FitOptions, Subject};
//!
//! let path = Path::new("walk.c3d");
//! let capture = mmm_converters::capture::read(path)?;
//! let subject = Subject::of_capture(&capture.markers, None, path)?;
//! let fitted = subject.fit(&FitOptions { threads: 0, ..FitOptions::default() }, None)?;
//! let out = std::fs::File::create("walk.xml")?;
//! mmm::xml::write(&fitted.into_motion_file(), std::io::BufWriter::new(out), mmm::Format::V2)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::Path;

use mmm::events::EventSensor;
use mmm::{MarkerSensor, Motion, MotionFile};

use super::{Calibration, FitError, FitOptions, FitReport};
use crate::MarkerMotion;

/// Why a capture has no subject to fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SubjectError {
    /// The capture has no marker points.
    #[error("{}: the file holds no motion", file.display())]
    NoMarkers {
        /// The capture file, as given.
        file: std::path::PathBuf,
    },
    /// No subject has the name asked for.
    #[error("{}: no motion named '{name}' (motions: {})", file.display(), subjects.join(", "))]
    Unknown {
        /// The capture file, as given.
        file: std::path::PathBuf,
        /// The subject name asked for.
        name: String,
        /// The capture's subjects ([`MarkerMotion::subject_groups`] names).
        subjects: Vec<String>,
    },
}

/// A subject to fit: its markers, its events and what the input states about its body.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Subject {
    /// The name of the fitted motion.
    pub name: String,
    /// The recorded markers (mm, labels without `Subject:` prefix): fitted, then kept in the
    /// fitted motion.
    pub sensor: MarkerSensor,
    /// The subject's `Events` sensor (events, the capture's start), put after the markers.
    pub events: Option<EventSensor>,
    /// Body height, m, as the input states it (C3D `PROCESSING:Height`, an MMM file's
    /// `ModelProcessorConfig`).
    pub height_m: Option<f64>,
    /// Body mass, kg, as the input states it.
    pub mass_kg: Option<f64>,
    /// How many subjects the capture has (1 for an MMM input): more than one means `name` was
    /// chosen among them.
    pub of: usize,
}

/// A fitted [`Subject`].
#[derive(Debug, Clone)]
pub struct FittedSubject {
    /// The MMM 2.0 motion: ModelPose, Kinematic, the recorded markers, then the events.
    pub motion: Motion,
    /// The fit's figures, with where the height and mass came from.
    pub report: FitReport,
    /// The fit's warnings (frames interpolated, markers never seen, values clamped).
    pub warnings: Vec<mmm::Warning>,
}

impl FittedSubject {
    /// The MMM file `mmm convert CAPTURE -o OUT.xml` writes: this motion alone.
    pub fn to_motion_file(&self) -> MotionFile {
        MotionFile {
            motions: vec![self.motion.clone()],
            ..MotionFile::default()
        }
    }

    /// [`FittedSubject::to_motion_file`] without copying the motion.
    pub fn into_motion_file(self) -> MotionFile {
        MotionFile {
            motions: vec![self.motion],
            ..MotionFile::default()
        }
    }
}

impl Subject {
    /// The subject `name` of a capture read from `path` (`None`: the first), as
    /// [`MarkerMotion::to_motion_file`] would make its motion: the markers with that `Subject:`
    /// prefix (or those without one, the subject `markers`), its events and the file's subject
    /// height and mass. The motion is named by the prefix; points without one by the file name
    /// of `path` without its extension.
    pub fn of_capture(
        markers: &MarkerMotion,
        name: Option<&str>,
        path: &Path,
    ) -> Result<Subject, SubjectError> {
        let groups = markers.subject_groups();
        let chosen = match name {
            Some(name) => {
                groups
                    .iter()
                    .find(|(g, _)| g == name)
                    .ok_or_else(|| SubjectError::Unknown {
                        file: path.to_owned(),
                        name: name.to_owned(),
                        subjects: groups.iter().map(|(g, _)| g.clone()).collect(),
                    })?
            }
            None => groups.first().ok_or_else(|| SubjectError::NoMarkers {
                file: path.to_owned(),
            })?,
        };
        let (group, points) = chosen;
        let name = match group.as_str() {
            "markers" => path
                .file_stem()
                .map_or("subject".into(), |s| s.to_string_lossy().into_owned()),
            n => n.to_owned(),
        };
        let prefix = MarkerMotion::subject_prefix(&markers.labels[points[0]]);
        Ok(Subject {
            name,
            sensor: markers.subject_sensor(points),
            events: markers.event_sensor(prefix),
            height_m: markers.subject_height_m,
            mass_kg: markers.subject_mass_kg,
            of: groups.len(),
        })
    }

    /// `options` with the subject's height and mass where `options` gives none: what
    /// [`Subject::fit`] fits with (before a calibration), and what to calibrate a static trial
    /// of the subject with ([`super::calibrate_on`]).
    pub fn options(&self, options: &FitOptions) -> FitOptions {
        FitOptions {
            height_m: options.height_m.or(self.height_m),
            mass_kg: options.mass_kg.or(self.mass_kg),
            ..options.clone()
        }
    }

    /// Fit the reference model to the subject's markers (lent to the fit, not copied) with
    /// [`Subject::options`], and with the marker set and height of `calibration` (a static trial
    /// calibrated with those options) when given. The report's `height_source` and
    /// `mass_source` say `given` (in `options`), `file` (the subject's), `static-trial` (the
    /// calibration's height) or `estimated`/`default`; `calibrated` is set with a calibration.
    pub fn fit(
        mut self,
        options: &FitOptions,
        calibration: Option<&Calibration>,
    ) -> Result<FittedSubject, FitError> {
        let mut merged = self.options(options);
        if let Some(calibration) = calibration {
            merged = calibration.options(&merged);
        }
        let markers = MarkerMotion::take_from_marker_sensor(&mut self.sensor);
        let result = super::fit(&markers, &merged);
        markers.return_to_sensor(&mut self.sensor);
        let mut result = result?;
        let report = &mut result.report;
        report.calibrated |= calibration.is_some();
        report.height_source = match (options.height_m, self.height_m, calibration) {
            (Some(_), _, _) => "given",
            (None, Some(_), _) => "file",
            (None, None, Some(_)) => "static-trial",
            (None, None, None) => report.height_source,
        };
        report.mass_source = match (options.mass_kg, self.mass_kg) {
            (Some(_), _) => "given",
            (None, Some(_)) => "file",
            (None, None) => "default",
        };
        let mut motion = result.to_motion(&self.name, None);
        motion.sensors.push(mmm::Sensor::MoCapMarker(self.sensor));
        motion.sensors.extend(self.events.map(|e| e.to_sensor()));
        Ok(FittedSubject {
            motion,
            report: result.report,
            warnings: result.warnings,
        })
    }
}
