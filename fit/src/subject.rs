//! One subject fitted into an MMM motion: what `mmm convert CAPTURE -o OUT.xml` does between
//! reading the capture and writing the motion file.
//!
//! A [`Subject`] is the subject's markers (a [`MarkerSensor`], mm), its events and the body
//! height and mass the input states; the capture readers choose it
//! (`mmm_converters::MarkerMotion::subject`), an MMM file's motion gives it directly.
//! [`Subject::fit`] fits the reference model to the markers (a height or mass given in the
//! options wins over the input's) and returns the MMM motion with the recorded markers and the
//! events kept alongside.
//!
//! ```
//! use mmm_fit::{FitOptions, MarkerSet, Subject};
//!
//! let file = mmm::xml::read("../tests/fixtures/wave.xml")?;
//! let subject = Subject::of_motion(&file.motions[0]).ok_or("no markers")?;
//! let options = FitOptions {
//!     marker_set: MarkerSet::builtin("kit"),
//!     ..FitOptions::default()
//! };
//! let fitted = subject.fit(&options, None)?;
//! // The file's ModelProcessorConfig gives the height.
//! assert_eq!(fitted.report.height_source, "file");
//! assert_eq!(fitted.into_motion_file().motions[0].name, "wave");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use mmm::events::EventSensor;
use mmm::{MarkerSensor, Motion, MotionFile};

use super::{Calibration, FitError, FitOptions, FitReport};

/// A subject to fit: its markers, its events and what the input states about its body.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Subject {
    /// The name of the fitted motion.
    pub name: String,
    /// The recorded markers (mm, labels without `Subject:` prefix, no model outputs): fitted,
    /// then kept in the fitted motion.
    pub sensor: MarkerSensor,
    /// The subject's `Events` sensor (events, the capture's start), put after the markers.
    pub events: Option<EventSensor>,
    /// Body height, m, as the input states it (C3D `PROCESSING:Height`, an MMM file's
    /// `ModelProcessorConfig`).
    pub height_m: Option<f64>,
    /// Body mass, kg, as the input states it.
    pub mass_kg: Option<f64>,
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

    /// The MMM file `mmm convert MARKERS.xml -o OUT.xml` writes: `file` in MMM 2.0 with its
    /// motion `source` (the one fitted) replaced by `fitted`, which keeps the sensors the fit does
    /// not make (events, unknown types). Takes the fitted motion, so it is not copied again.
    pub fn replace_in(file: &MotionFile, source: &Motion, mut fitted: Motion) -> MotionFile {
        let kept = source
            .sensors
            .iter()
            .filter(|s| matches!(s, mmm::Sensor::Other(_)));
        fitted.sensors.extend(kept.cloned());
        let mut out = mmm::convert::to_v2(file);
        let same_name: Vec<usize> = (0..out.motions.len())
            .filter(|&k| out.motions[k].name == source.name)
            .collect();
        if let Some((&last, others)) = same_name.split_last() {
            for &k in others {
                out.motions[k] = fitted.clone();
            }
            out.motions[last] = fitted;
        }
        out
    }
}

impl Subject {
    /// A subject named `name` (the fitted motion's name) with its markers, no events, and no
    /// body measures stated.
    pub fn new(name: impl Into<String>, sensor: MarkerSensor) -> Subject {
        Subject {
            name: name.into(),
            sensor,
            ..Subject::default()
        }
    }

    /// The subject with its `Events` sensor.
    pub fn with_events(self, events: Option<EventSensor>) -> Subject {
        Subject { events, ..self }
    }

    /// The subject with the body height (m) and mass (kg) its input states.
    pub fn with_body(self, height_m: Option<f64>, mass_kg: Option<f64>) -> Subject {
        Subject {
            height_m,
            mass_kg,
            ..self
        }
    }

    /// The subject of an MMM motion: its name, a copy of its first `MoCapMarker` sensor with
    /// frames, and the height and mass of its `ModelProcessorConfig`. `None` when the motion has
    /// no markers to fit.
    pub fn of_motion(motion: &Motion) -> Option<Subject> {
        let sensor = motion.markers().filter(|m| m.frames() > 0)?;
        Some(Subject {
            name: motion.name.clone(),
            sensor: sensor.clone(),
            events: None,
            height_m: motion.height_m(),
            mass_kg: motion.mass_kg(),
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

    /// Fit the reference model to the subject's markers (moved into the motion, not copied) with
    /// [`Subject::options`], and with the marker set and height of `calibration` (a static trial
    /// calibrated with those options) when given. The report's `height_source` and
    /// `mass_source` say `given` (in `options`), `file` (the subject's), `static-trial` (the
    /// calibration's height) or `estimated`/`default`; `calibrated` is set with a calibration.
    pub fn fit(
        self,
        options: &FitOptions,
        calibration: Option<&Calibration>,
    ) -> Result<FittedSubject, FitError> {
        let mut merged = self.options(options);
        if let Some(calibration) = calibration {
            merged = calibration.options(&merged);
        }
        let mut result = super::fit(&self.sensor, &merged)?;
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
