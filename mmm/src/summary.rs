//! What a motion file holds, at a glance: typed summaries of files, motions and sensors (names,
//! frames, duration, rate, joints, markers, events) that serialise to the JSON of `mmm info
//! --json`. Fields that do not apply are `None` and left out of the JSON.
//!
//! ```
//! let file = mmm::xml::from_bytes(br#"<MMM version="2.0"><Motion name="wave"><Sensors>
//!   <Sensor type="Kinematic" version="1.0"><Configuration><Joint name="RSx"/></Configuration>
//!   <Data><Measurement timestep="0"><JointPosition>0.1</JointPosition></Measurement>
//!   <Measurement timestep="0.01"><JointPosition>0.2</JointPosition></Measurement></Data>
//!   </Sensor></Sensors></Motion></MMM>"#).unwrap();
//! let summary = mmm::summary::FileSummary::of(&file);
//! let sensor = &summary.motions[0].sensors[0];
//! assert_eq!((sensor.frames, sensor.rate_hz), (2, Some(100.0)));
//! ```

use serde::Serialize;

use crate::events::{Event, EventSensor};
use crate::{Motion, MotionFile, Sensor};

/// A motion file: its dialect and its motions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileSummary {
    /// `legacy` or `2.0`.
    pub format: &'static str,
    /// One per motion, in file order.
    pub motions: Vec<MotionSummary>,
}

/// One motion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionSummary {
    /// The motion's name.
    pub name: String,
    /// `human`, `robot` or `object` ([`crate::MotionKind`]).
    pub kind: &'static str,
    /// The model file the motion names.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// The subject's height, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// The subject's mass, kg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// One per sensor, in file order.
    pub sensors: Vec<SensorSummary>,
}

/// One sensor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorSummary {
    /// The sensor type as written (`Kinematic`, `MoCapMarker`, `Events`, …).
    #[serde(rename = "type")]
    pub type_name: String,
    /// Measurements (frames); for an events sensor, its events.
    pub frames: usize,
    /// Last minus first timestep, s (rounded to 1 ns).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Sampling rate from the median timestep, Hz ([`rate_hz`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// Joint names of a kinematic sensor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joints: Option<Vec<String>>,
    /// Marker labels of a marker sensor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub markers: Option<Vec<String>>,
    /// An events sensor's capture frame of timestep 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_frame: Option<u64>,
    /// An events sensor's capture time of timestep 0, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_offset_s: Option<f64>,
    /// An events sensor's events.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub events: Option<Vec<Event>>,
}

impl FileSummary {
    /// The summary of `file`.
    pub fn of(file: &MotionFile) -> FileSummary {
        FileSummary {
            format: file.format.as_str(),
            motions: file.motions.iter().map(MotionSummary::of).collect(),
        }
    }
}

impl MotionSummary {
    /// The summary of `motion`.
    pub fn of(motion: &Motion) -> MotionSummary {
        MotionSummary {
            name: motion.name.clone(),
            kind: motion.kind().as_str(),
            model: motion.model.as_ref().map(|m| m.path.clone()),
            height_m: motion.height_m(),
            mass_kg: motion.mass_kg(),
            sensors: motion.sensors.iter().map(SensorSummary::of).collect(),
        }
    }
}

impl SensorSummary {
    /// The summary of `sensor`.
    pub fn of(sensor: &Sensor) -> SensorSummary {
        let times = sensor.timesteps_s();
        let mut summary = SensorSummary {
            type_name: sensor.type_name().to_string(),
            frames: sensor.frame_count(),
            duration_s: match (times.first(), times.last()) {
                (Some(first), Some(last)) => Some(round(last - first, 9)),
                _ => None,
            },
            rate_hz: rate_hz(times).map(|r| round(r, 6)),
            joints: None,
            markers: None,
            first_frame: None,
            time_offset_s: None,
            events: None,
        };
        match sensor {
            Sensor::Kinematic(k) => summary.joints = Some(k.joints.clone()),
            Sensor::MoCapMarker(m) => summary.markers = Some(m.labels.clone()),
            _ => {}
        }
        if let Some(events) = EventSensor::from_sensor(sensor) {
            summary.frames = events.events.len();
            summary.first_frame = events.first_frame;
            summary.time_offset_s = Some(events.time_offset_s);
            summary.events = Some(events.events);
        }
        summary
    }
}

/// Sampling rate from the median time step (robust to a dropped frame), Hz; `None` without two
/// increasing timesteps.
pub fn rate_hz(times: &[f64]) -> Option<f64> {
    let mut steps: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_by(f64::total_cmp);
    Some(1.0 / steps[steps.len() / 2])
}

/// Round to `decimals` places, so that 99.99999999999991 Hz reads 100 and 10.6000000001 s 10.6
/// (dividing by the power of ten gives the double nearest the decimal).
fn round(x: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    (x * scale).round() / scale
}
