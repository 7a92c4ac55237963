//! What a capture file holds, at a glance: a typed summary that serialises to the JSON of `mmm
//! info CAPTURE --json` (format, points, frames, rates, units, labels, point kinds, analog
//! channels, C3D processor and storage, warnings, subject, up axis, events). Fields that do not
//! apply are `None` and left out.

use serde::Serialize;

use crate::capture::{Capture, Format};

/// The summary of a capture ([`Capture::summary`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaptureSummary {
    /// The format read ([`Format::as_str`]).
    pub format: &'static str,
    /// Points (markers and model outputs).
    pub points: usize,
    /// Frames.
    pub frames: usize,
    /// Point rate, Hz.
    pub rate_hz: f64,
    /// The coordinate unit.
    pub units: &'static str,
    /// Point labels as stored.
    pub labels: Vec<String>,
    /// One kind per point (`marker`, `angle`, `force`, …).
    pub point_kinds: Vec<&'static str>,
    /// Analog channels (always said for C3D).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub analog_channels: Option<usize>,
    /// Analog rate, Hz, when there are channels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub analog_rate_hz: Option<f64>,
    /// Analog labels, when there are channels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub analog_labels: Option<Vec<String>>,
    /// A C3D's processor (number format).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub processor: Option<&'static str>,
    /// A C3D's point storage (integer or float).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub storage: Option<&'static str>,
    /// What the reader found cut, guessed or conflicting.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<mmm::Warning>,
    /// The subject's height the file states, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub subject_height_m: Option<f64>,
    /// The subject's mass the file states, kg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub subject_mass_kg: Option<f64>,
    /// The file's up axis (`z`, `y`, `-y`, …).
    pub up: String,
    /// How the up axis was chosen.
    pub up_source: &'static str,
    /// Events, in the capture's time base.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<mmm::events::Event>,
    /// The capture's frame number of the first stored frame, when above 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_frame: Option<u64>,
    /// The capture time of the first stored frame, s, when it is not frame 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_offset_s: Option<f64>,
}

impl Capture {
    /// What this capture holds, at a glance.
    pub fn summary(&self) -> CaptureSummary {
        let m = &self.markers;
        let analog = m.analog.channels();
        let has_analog = analog > 0;
        let first_frame = m.first_frame.filter(|&f| f > 1);
        CaptureSummary {
            format: self.format.as_str(),
            points: m.points(),
            frames: m.frames,
            rate_hz: m.rate_hz,
            units: m.units.as_str(),
            labels: m.labels.clone(),
            point_kinds: m.kinds.iter().map(|k| k.as_str()).collect(),
            analog_channels: (self.format == Format::C3d || has_analog).then_some(analog),
            analog_rate_hz: has_analog.then_some(m.analog.rate_hz),
            analog_labels: has_analog.then(|| m.analog.labels.clone()),
            processor: self.c3d.map(|(p, _)| p.as_str()),
            storage: self.c3d.map(|(_, s)| s.as_str()),
            warnings: self.warnings.clone(),
            subject_height_m: m.subject_height_m,
            subject_mass_kg: m.subject_mass_kg,
            up: self.up.up.to_string(),
            up_source: self.up.source.as_str(),
            events: m.events.clone(),
            first_frame,
            time_offset_s: first_frame.map(|_| m.time_offset_s()),
        }
    }
}
