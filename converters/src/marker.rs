//! [`MarkerMotion`]: what every capture reader produces, and its conversion to MMM.

pub use mmm::events::Event;
use mmm::events::EventSensor;
use mmm::{MarkerSensor, Motion, MotionFile, Sensor, SensorInfo};

/// A length unit of marker coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// Millimetres, the MMM unit and every format's default.
    #[default]
    Mm,
    /// Centimetres.
    Cm,
    /// Metres.
    M,
    /// Inches (25.4 mm).
    Inch,
    /// The CMU motion-capture database's unit, 1/0.45 inch (56.444 mm): its ASF files declare
    /// `:units length 0.45` (lengths in 1/0.45 inch), and the cgspeed BVH release keeps them (the
    /// CMU FAQ, mocap.cs.cmu.edu/faqs.php: multiply by (1.0/0.45)·2.54/100 for metres).
    Cmu,
}

impl LengthUnit {
    /// Millimetres per unit.
    pub fn to_mm(self) -> f64 {
        match self {
            LengthUnit::Mm => 1.0,
            LengthUnit::Cm => 10.0,
            LengthUnit::M => 1000.0,
            LengthUnit::Inch => 25.4,
            LengthUnit::Cmu => 25.4 / 0.45,
        }
    }

    /// The short name (`mm`, `cm`, `m`, `in`, `cmu`).
    pub fn as_str(self) -> &'static str {
        match self {
            LengthUnit::Mm => "mm",
            LengthUnit::Cm => "cm",
            LengthUnit::M => "m",
            LengthUnit::Inch => "in",
            LengthUnit::Cmu => "cmu",
        }
    }

    /// The unit a file states: absent or blank is mm (every format's default); a unit that is not
    /// a length [`LengthUnit::parse`] knows is an error message naming it and the accepted ones,
    /// since reading it as mm would silently scale the data.
    pub fn from_stored(stored: Option<&str>) -> Result<LengthUnit, String> {
        let Some(s) = stored.filter(|s| !s.trim().trim_end_matches('\0').trim().is_empty()) else {
            return Ok(LengthUnit::Mm);
        };
        LengthUnit::parse(s).ok_or_else(|| {
            let shown: String = s.trim().chars().take(40).collect();
            format!("unit `{shown}` is not a length unit this reader knows (mm, cm, m, in and their long names)")
        })
    }

    /// Interpret a unit as files write it: `mm`, `cm`, `m`, `meters`, truncated `mete` (Peak),
    /// `Millimeters` (Motive). `None` for anything else ([`LengthUnit::from_stored`] makes that an
    /// error).
    pub fn parse(s: &str) -> Option<LengthUnit> {
        let s = s.trim().trim_end_matches('\0').trim().to_ascii_lowercase();
        match s.as_str() {
            "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => {
                Some(LengthUnit::Mm)
            }
            "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => {
                Some(LengthUnit::Cm)
            }
            "in" | "inch" | "inches" => Some(LengthUnit::Inch),
            "cmu" => Some(LengthUnit::Cmu),
            // Peak writes "meters" into a 4-character field: "mete".
            _ if !s.is_empty() && ("meters".starts_with(&s) || "metres".starts_with(&s)) => {
                Some(LengthUnit::M)
            }
            _ => None,
        }
    }
}

/// What a point of a capture stands for. C3D files list model outputs in `POINT:ANGLES`,
/// `POINT:FORCES`, …; those are not markers and must not be fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PointKind {
    /// A recorded marker.
    #[default]
    Marker,
    /// A virtual marker computed by a model (`POINT:MODELED_MARKERS`).
    ModeledMarker,
    /// A joint angle (`POINT:ANGLES`).
    Angle,
    /// A force (`POINT:FORCES`).
    Force,
    /// A moment (`POINT:MOMENTS`).
    Moment,
    /// A power (`POINT:POWERS`).
    Power,
    /// Any other model output (`POINT:SCALARS`).
    Scalar,
    /// A ground reaction (`POINT:REACTIONS`).
    Reaction,
}

impl PointKind {
    /// The name used by `mmm info --json`.
    pub fn as_str(self) -> &'static str {
        match self {
            PointKind::Marker => "marker",
            PointKind::ModeledMarker => "modeled_marker",
            PointKind::Angle => "angle",
            PointKind::Force => "force",
            PointKind::Moment => "moment",
            PointKind::Power => "power",
            PointKind::Scalar => "scalar",
            PointKind::Reaction => "reaction",
        }
    }

    /// True for recorded or modelled marker positions (the points MMM keeps).
    pub fn is_marker(self) -> bool {
        matches!(self, PointKind::Marker | PointKind::ModeledMarker)
    }
}

/// Point coordinates, frames × points, row-major. C3D data stays `f32` (exactly what the file
/// stores, and half the memory of a 1 GB trial); text formats keep their decimal precision as `f64`.
#[derive(Debug, Clone, PartialEq)]
pub enum Positions {
    /// Single precision, as C3D stores them.
    F32(Vec<[f32; 3]>),
    /// Double precision, for text formats.
    F64(Vec<[f64; 3]>),
}

impl Default for Positions {
    fn default() -> Self {
        Positions::F64(Vec::new())
    }
}

impl Positions {
    /// Number of samples (frames × points).
    pub fn len(&self) -> usize {
        match self {
            Positions::F32(v) => v.len(),
            Positions::F64(v) => v.len(),
        }
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample `k` as `f64`.
    pub fn get(&self, k: usize) -> [f64; 3] {
        match self {
            Positions::F32(v) => v[k].map(f64::from),
            Positions::F64(v) => v[k],
        }
    }
}

/// Analog channels sampled alongside the points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Analog {
    /// Channel labels, trimmed.
    pub labels: Vec<String>,
    /// Channel units as stored (`ANALOG:UNITS`), empty where absent.
    pub units: Vec<String>,
    /// Analog sample rate, Hz (C3D `ANALOG:RATE`, else the point rate × samples per frame).
    pub rate_hz: f64,
    /// Analog samples per point frame.
    pub samples_per_frame: usize,
    /// Scaled values `(raw − offset) × scale × gen_scale`, samples × channels, row-major.
    pub values: Vec<f32>,
}

impl Analog {
    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.labels.len()
    }
}

/// Marker trajectories as a capture file holds them, in the file's own unit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MarkerMotion {
    /// One label per point, as stored (trimmed), `Subject:` prefixes kept.
    pub labels: Vec<String>,
    /// One per point.
    pub kinds: Vec<PointKind>,
    /// Point frame rate, Hz (0 when the file does not say).
    pub rate_hz: f64,
    /// The coordinate unit.
    pub units: LengthUnit,
    /// The unit as written in the file, `None` when absent.
    pub units_stored: Option<String>,
    /// Number of frames.
    pub frames: usize,
    /// Coordinates in `units`, frames × points; meaningless where not `present`.
    pub positions: Positions,
    /// Whether each sample is valid, frames × points.
    pub present: Vec<bool>,
    /// C3D residuals in file units (−1 for invalid samples), frames × points; `None` for text.
    pub residuals: Option<Vec<f32>>,
    /// Time of each frame in seconds when the file writes one (text formats); else `index / rate`.
    pub times_s: Option<Vec<f64>>,
    /// Analog channels (C3D); empty for formats without them.
    pub analog: Analog,
    /// In time order, times in the capture's time base (its frame 1 at 0 s).
    pub events: Vec<Event>,
    /// The capture's (1-based) number of the first stored frame, when the file numbers its frames
    /// (C3D: `TRIAL:ACTUAL_START_FIELD`, else header word 4). Frame `f` here is the capture's
    /// frame `first_frame + f`.
    pub first_frame: Option<u64>,
    /// What the reader found cut, guessed or conflicting but read past (a truncated file, a
    /// layout the data contradicts, a fallback rate), as typed warnings; C3D layout warnings first.
    pub warnings: Vec<mmm::Warning>,
    /// The subject's body height, m, when the file states it (C3D: Vicon's `PROCESSING:Height`
    /// in mm, or `SUBJECTS:HEIGHT`).
    pub subject_height_m: Option<f64>,
    /// The subject's body mass, kg, when the file states it (C3D: `PROCESSING:Bodymass`, or
    /// `SUBJECTS:MASS` / `WEIGHT`).
    pub subject_mass_kg: Option<f64>,
}

impl MarkerMotion {
    /// Number of points (markers and model outputs) per frame.
    pub fn points(&self) -> usize {
        self.labels.len()
    }

    /// Position of point `p` in frame `f` in file units, `None` when missing.
    pub fn position(&self, f: usize, p: usize) -> Option<[f64; 3]> {
        let k = f * self.points() + p;
        self.present[k].then(|| self.positions.get(k))
    }

    /// Position of point `p` in frame `f` in mm, `None` when missing.
    pub fn position_mm(&self, f: usize, p: usize) -> Option<[f64; 3]> {
        let s = self.units.to_mm();
        self.position(f, p).map(|v| v.map(|c| c * s))
    }

    /// Capture time of frame 0, s: where a trial cut from a longer capture starts (C3D event
    /// times count from the capture's frame 1, frame times here from 0). 0 for text formats, whose
    /// frame times are the file's own.
    pub fn time_offset_s(&self) -> f64 {
        match self.first_frame {
            Some(first) if first > 1 && self.rate_hz > 0.0 && self.times_s.is_none() => {
                (first - 1) as f64 / self.rate_hz
            }
            _ => 0.0,
        }
    }

    /// The `Events` sensor of the motion for `subject` (a `Subject:` prefix, `None` for points
    /// without one): the events of that subject and those of no known subject, in the motion's
    /// time base, with the capture's start. `None` when the capture has no events and starts at
    /// its frame 1.
    pub fn event_sensor(&self, subject: Option<&str>) -> Option<EventSensor> {
        let known = self.subjects();
        let offset = self.time_offset_s();
        let events: Vec<Event> = self
            .events
            .iter()
            // An event of another known subject belongs to that subject's motion.
            .filter(|e| {
                subject.is_none()
                    || Some(e.subject.as_str()) == subject
                    || !known.contains(&e.subject.as_str())
            })
            .map(|e| Event {
                // To the µs: 1.53 − 1.47 is 0.06, not 0.06000000000000005.
                time_s: ((e.time_s - offset) * 1e6).round() / 1e6,
                ..e.clone()
            })
            .collect();
        let starts_late = self.first_frame.is_some_and(|f| f > 1);
        (!events.is_empty() || starts_late).then_some(EventSensor {
            first_frame: self.first_frame,
            time_offset_s: offset,
            events,
        })
    }

    /// Time of frame `f` in seconds.
    pub fn time_s(&self, f: usize) -> f64 {
        match &self.times_s {
            Some(t) => t[f],
            None if self.rate_hz > 0.0 => f as f64 / self.rate_hz,
            None => 0.0,
        }
    }

    /// The subject of each point: the part of its label before `:` (Vicon `Subject:Marker`).
    pub fn subject_prefix(label: &str) -> Option<&str> {
        label.split_once(':').map(|(s, _)| s)
    }

    /// A label without its `Subject:` prefix.
    pub fn strip_prefix(label: &str) -> &str {
        label.split_once(':').map_or(label, |(_, m)| m)
    }

    /// Distinct subject prefixes in order of first appearance (empty when no label has one).
    pub fn subjects(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for l in &self.labels {
            if let Some(s) = Self::subject_prefix(l) {
                if !out.contains(&s) {
                    out.push(s);
                }
            }
        }
        out
    }

    /// The MMM `MoCapMarker` sensor for the given points (indices), labels as given, mm.
    pub fn marker_sensor(&self, points: &[usize], labels: Vec<String>) -> MarkerSensor {
        let n = points.len();
        let mut positions_mm = Vec::with_capacity(self.frames * n);
        let mut present = Vec::with_capacity(self.frames * n);
        for f in 0..self.frames {
            for &p in points {
                let v = self.position_mm(f, p);
                positions_mm.push(v.unwrap_or([0.0; 3]));
                present.push(v.is_some());
            }
        }
        MarkerSensor {
            info: SensorInfo::default(),
            labels,
            timesteps_s: (0..self.frames).map(|f| self.time_s(f)).collect(),
            positions_mm,
            present,
            ..MarkerSensor::default()
        }
    }

    /// Whether point `p` is a marker (recorded or modelled), not a model output.
    fn is_marker(&self, p: usize) -> bool {
        self.kinds.get(p).copied().unwrap_or_default().is_marker()
    }

    /// The `MoCapMarker` sensor of every marker (model outputs left out), labels as stored with
    /// their `Subject:` prefixes, mm: the whole capture's markers in one sensor, e.g. to fit a
    /// capture of one subject as it is.
    pub fn to_marker_sensor(&self) -> MarkerSensor {
        let points: Vec<usize> = (0..self.points()).filter(|&p| self.is_marker(p)).collect();
        let labels = points.iter().map(|&p| self.labels[p].clone()).collect();
        self.marker_sensor(&points, labels)
    }

    /// MMM 2.0 with one motion per subject prefix (`Subject:Marker`), each holding a `MoCapMarker`
    /// sensor of its markers (prefix stripped, mm). Points without a prefix go to one motion named
    /// `markers` (or the only subject's). Model outputs (angles, forces…) are left out.
    pub fn to_motion_file(&self) -> MotionFile {
        let motions = self
            .subject_groups()
            .into_iter()
            .map(|(name, points)| {
                let mut sensors = vec![Sensor::MoCapMarker(self.subject_sensor(&points))];
                let subject = Self::subject_prefix(&self.labels[points[0]]);
                sensors.extend(self.event_sensor(subject).map(|e| e.to_sensor()));
                Motion {
                    sensors,
                    name,
                    ..Motion::default()
                }
            })
            .collect();
        MotionFile {
            motions,
            ..MotionFile::default()
        }
    }

    /// The motions [`MarkerMotion::to_motion_file`] makes, without their data: per subject
    /// prefix (first appearance order) its name (`markers` for points without one) and its
    /// marker points (model outputs left out).
    pub fn subject_groups(&self) -> Vec<(String, Vec<usize>)> {
        let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
        for (p, label) in self.labels.iter().enumerate() {
            if !self.is_marker(p) {
                continue;
            }
            let name = Self::subject_prefix(label).unwrap_or("").to_string();
            match groups.iter_mut().find(|(g, _)| *g == name) {
                Some((_, v)) => v.push(p),
                None => groups.push((name, vec![p])),
            }
        }
        for (name, _) in &mut groups {
            if name.is_empty() {
                *name = "markers".to_string();
            }
        }
        groups
    }

    /// The `MoCapMarker` sensor [`MarkerMotion::to_motion_file`] makes of a subject's points
    /// (labels without their `Subject:` prefix, mm).
    pub fn subject_sensor(&self, points: &[usize]) -> MarkerSensor {
        let labels = points
            .iter()
            .map(|&p| Self::strip_prefix(&self.labels[p]).to_string())
            .collect();
        self.marker_sensor(points, labels)
    }

    /// A marker motion (mm, `f64`) from an MMM `MoCapMarker` sensor, e.g. to write it as C3D.
    /// `prefix` (a subject name) is put before every label as `prefix:label` when given.
    pub fn from_marker_sensor(sensor: &MarkerSensor, prefix: Option<&str>) -> MarkerMotion {
        let frames = sensor.frames();
        let rate_hz = estimate_rate(&sensor.timesteps_s);
        let labels = sensor
            .labels
            .iter()
            .map(|l| match prefix {
                Some(p) => format!("{p}:{l}"),
                None => l.clone(),
            })
            .collect::<Vec<_>>();
        MarkerMotion {
            kinds: vec![PointKind::Marker; labels.len()],
            labels,
            rate_hz,
            units: LengthUnit::Mm,
            units_stored: Some("mm".into()),
            frames,
            positions: Positions::F64(sensor.positions_mm.clone()),
            present: sensor.present.clone(),
            times_s: Some(sensor.timesteps_s.clone()),
            ..MarkerMotion::default()
        }
    }
}

/// The frame rate implied by timesteps: frames − 1 over the time span (0 when it cannot be told).
pub fn estimate_rate(t: &[f64]) -> f64 {
    match (t.first(), t.last()) {
        (Some(a), Some(b)) if t.len() > 1 && b > a => (t.len() - 1) as f64 / (b - a),
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn subject_groups_and_sensors_are_what_the_motion_file_holds() {
        let m = MarkerMotion {
            labels: vec!["S:A".into(), "B".into(), "angle".into(), "S:C".into()],
            kinds: vec![
                PointKind::Marker,
                PointKind::Marker,
                PointKind::Angle,
                PointKind::ModeledMarker,
            ],
            frames: 1,
            positions: Positions::F32(vec![[1.0, 2.0, 3.0]; 4]),
            present: vec![true, true, true, false],
            ..MarkerMotion::default()
        };
        let groups = m.subject_groups();
        assert_eq!(
            groups,
            [
                ("S".to_string(), vec![0, 3]),
                ("markers".to_string(), vec![1])
            ]
        );
        let file = m.to_motion_file();
        for ((name, points), motion) in groups.iter().zip(&file.motions) {
            assert_eq!(&motion.name, name);
            assert_eq!(motion.markers(), Some(&m.subject_sensor(points)));
        }
        assert_eq!(file.motions[0].markers().unwrap().labels, ["A", "C"]);
        // All markers at once: prefixes kept, the angle left out.
        let all = m.to_marker_sensor();
        assert_eq!(all.labels, ["S:A", "B", "S:C"]);
        assert_eq!(all.present, [true, true, false]);
        assert_eq!(all.positions_mm[1], [1.0, 2.0, 3.0]);
    }
}
