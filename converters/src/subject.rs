//! One subject of a capture, as MMM holds it: the markers of one `Subject:` label prefix (what
//! [`MarkerMotion::to_motion_file`] makes that subject's motion of), its events and the body the
//! file states. What a fit of the subject (`mmm-fit`'s `Subject`) starts from.

use std::path::{Path, PathBuf};

use mmm::events::EventSensor;
use mmm::MarkerSensor;

use crate::MarkerMotion;

/// Why a capture has no subject to take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SubjectError {
    /// The capture has no marker points.
    #[error("{}: the file holds no motion", file.display())]
    NoMarkers {
        /// The capture file, as given.
        file: PathBuf,
    },
    /// No subject has the name asked for.
    #[error("{}: no motion named '{name}' (motions: {})", file.display(), subjects.join(", "))]
    Unknown {
        /// The capture file, as given.
        file: PathBuf,
        /// The subject name asked for.
        name: String,
        /// The capture's subjects ([`MarkerMotion::subject_groups`] names).
        subjects: Vec<String>,
    },
}

/// One subject of a capture: [`MarkerMotion::subject`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CaptureSubject {
    /// The subject's name: its label prefix, or the file name for points without one.
    pub name: String,
    /// The subject's markers (mm, labels without the `Subject:` prefix, no model outputs).
    pub sensor: MarkerSensor,
    /// The subject's `Events` sensor (its events and those of no known subject, the capture's
    /// start); `None` when there are none and the capture starts at its frame 1.
    pub events: Option<EventSensor>,
    /// Body height, m, as the file states it (C3D `PROCESSING:Height`).
    pub height_m: Option<f64>,
    /// Body mass, kg, as the file states it.
    pub mass_kg: Option<f64>,
    /// How many subjects the capture has: more than one means `name` was chosen among them.
    pub of: usize,
}

impl MarkerMotion {
    /// The subject `name` of a capture read from `path` (`None`: the first), as
    /// [`MarkerMotion::to_motion_file`] would make its motion: the markers with that `Subject:`
    /// prefix (or those without one, the subject `markers`), its events and the file's subject
    /// height and mass. The subject is named by the prefix; points without one by the file name
    /// of `path` without its extension.
    pub fn subject(&self, name: Option<&str>, path: &Path) -> Result<CaptureSubject, SubjectError> {
        let groups = self.subject_groups();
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
        let prefix = MarkerMotion::subject_prefix(&self.labels[points[0]]);
        Ok(CaptureSubject {
            name,
            sensor: self.subject_sensor(points),
            events: self.event_sensor(prefix),
            height_m: self.subject_height_m,
            mass_kg: self.subject_mass_kg,
            of: groups.len(),
        })
    }
}
