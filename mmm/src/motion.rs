//! The in-memory motion model: what an MMM file holds, with units in the names.
//!
//! A [`MotionFile`] holds one or more [`Motion`]s (subjects, objects, robots). Each motion refers to a
//! model and carries typed sensors; samples are stored contiguously (frames × channels) so that
//! kinematics and fitting can stream over frames. Anything the reader does not understand is kept as
//! an [`XmlElement`] and written back unchanged.

use crate::element::XmlElement;

mod trajectory;

pub use trajectory::{JointTrajectory, SAME_TIME_S};

/// Which of the two MMM XML dialects a file uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Format {
    /// `<MMM>` without a version: `MotionFrames/MotionFrame`, `JointOrder`, KIT-ML 2016–2017.
    Legacy,
    /// `<MMM version="2.0">` with sensor plug-ins.
    #[default]
    V2,
}

impl Format {
    /// The name used by `mmm info --json`: `mmm-legacy` or `mmm-2.0`.
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Legacy => "mmm-legacy",
            Format::V2 => "mmm-2.0",
        }
    }
}

/// A whole MMM document.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MotionFile {
    /// The dialect the file was read from (and is written in unless asked otherwise).
    pub format: Format,
    /// The `<Motion>` elements in file order; names are expected to be unique.
    pub motions: Vec<Motion>,
    /// Attributes of `<MMM>` other than `version` (e.g. `name` in ACG files), in file order.
    pub attributes: Vec<(String, String)>,
    /// Child elements of `<MMM>` other than `<Motion>`, verbatim.
    pub extra: Vec<XmlElement>,
}

impl MotionFile {
    /// The motion with this name, if any.
    pub fn motion(&self, name: &str) -> Option<&Motion> {
        self.motions.iter().find(|m| m.name == name)
    }
}

/// What a motion describes. MMM files do not say this reliably (ACG files set `type="object"` on
/// humans), so it is inferred from the model and sensors by [`Motion::kind`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionKind {
    /// A subject on the MMM reference model (or any model with a `ModelProcessorConfig`).
    Human,
    /// A rigid object: a root pose and perhaps markers, no joints.
    Object,
    /// A model other than the reference one, with joint data.
    Robot,
}

impl MotionKind {
    /// Lower-case name for output: `human`, `object` or `robot`.
    pub fn as_str(self) -> &'static str {
        match self {
            MotionKind::Human => "human",
            MotionKind::Object => "object",
            MotionKind::Robot => "robot",
        }
    }
}

/// One entity's motion: a subject, an object or a robot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Motion {
    /// The `name` attribute; how other tools and the CLI's `--motion` pick this motion.
    pub name: String,
    /// The `type` attribute as written (`object` in ACG files even for humans); not trusted.
    pub type_attr: Option<String>,
    /// The `synchronized` attribute as written.
    pub synchronized: Option<String>,
    /// The `<Model>` it refers to; `None` when the file names none.
    pub model: Option<ModelRef>,
    /// Its sensors in file order.
    pub sensors: Vec<Sensor>,
    /// Other attributes of `<Motion>`, in file order.
    pub attributes: Vec<(String, String)>,
    /// Child elements of `<Motion>` not understood (e.g. `Comments`), verbatim.
    pub extra: Vec<XmlElement>,
}

/// The model a motion refers to, with the subject's scaling.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelRef {
    /// Path as written (often absolute or foreign; resolve by basename).
    pub path: String,
    /// The subject's scaling, if the file gives one (human motions).
    pub processor: Option<ModelProcessorConfig>,
    /// Other attributes of `<Model>`.
    pub attributes: Vec<(String, String)>,
    /// Other children of `<Model>` (2.0) or of legacy `<Model>` besides `<File>`.
    pub extra: Vec<XmlElement>,
}

impl ModelRef {
    /// The file name of the model path, for resolving foreign paths (`/home/x/…/mmm.xml` → `mmm.xml`).
    pub fn basename(&self) -> &str {
        self.path.rsplit(['/', '\\']).next().unwrap_or(&self.path)
    }

    /// True when the path names the MMM reference model (`mmm.xml` in any folder).
    pub fn is_reference_model(&self) -> bool {
        self.basename().eq_ignore_ascii_case("mmm.xml")
    }
}

/// `ModelProcessorConfig`: how the normalised model is scaled to the subject.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelProcessorConfig {
    /// The `type` attribute, normally `Winter`.
    pub kind: String,
    /// Subject body height, m (`<Height>`).
    pub height_m: Option<f64>,
    /// Subject body mass, kg (`<Mass>`).
    pub mass_kg: Option<f64>,
    /// Other children (e.g. `HandLength`), verbatim.
    pub extra: Vec<XmlElement>,
    /// Other attributes.
    pub attributes: Vec<(String, String)>,
}

/// Attributes every 2.0 sensor may carry.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SensorInfo {
    /// The `name` attribute.
    pub name: Option<String>,
    /// The `version` attribute of the sensor plug-in.
    pub version: Option<String>,
    /// The `description` attribute.
    pub description: Option<String>,
    /// Other attributes of `<Sensor>`.
    pub attributes: Vec<(String, String)>,
    /// Unknown children of `<Configuration>`, verbatim.
    pub configuration_extra: Vec<XmlElement>,
    /// Unknown children of `<Sensor>` besides `Configuration` and `Data`, verbatim. In legacy files:
    /// unknown children of `<MotionFrames>`.
    pub extra: Vec<XmlElement>,
    /// Children of `<Data>` other than `<Measurement>`, verbatim.
    pub data_extra: Vec<XmlElement>,
}

/// A sensor of a motion.
#[derive(Debug, Clone, PartialEq)]
pub enum Sensor {
    /// Joint values (`Kinematic`).
    Kinematic(KinematicSensor),
    /// Root position and orientation (`ModelPose`).
    ModelPose(ModelPoseSensor),
    /// Recorded marker positions (`MoCapMarker`).
    MoCapMarker(MarkerSensor),
    /// Any other sensor type, kept verbatim (the whole `<Sensor>` element).
    Other(XmlElement),
}

impl Sensor {
    /// The `type` attribute of the sensor.
    pub fn type_name(&self) -> &str {
        match self {
            Sensor::Kinematic(_) => "Kinematic",
            Sensor::ModelPose(_) => "ModelPose",
            Sensor::MoCapMarker(_) => "MoCapMarker",
            Sensor::Other(e) => e.attribute("type").unwrap_or(""),
        }
    }

    /// Timesteps in seconds, one per measurement (empty for unknown sensors).
    pub fn timesteps_s(&self) -> &[f64] {
        match self {
            Sensor::Kinematic(s) => &s.timesteps_s,
            Sensor::ModelPose(s) => &s.timesteps_s,
            Sensor::MoCapMarker(s) => &s.timesteps_s,
            Sensor::Other(_) => &[],
        }
    }

    /// Number of measurements; for unknown sensors, the number of `Data/Measurement` elements.
    pub fn frame_count(&self) -> usize {
        match self {
            Sensor::Other(e) => e
                .child("Data")
                .map(|d| d.children_named("Measurement").count())
                .unwrap_or(0),
            s => s.timesteps_s().len(),
        }
    }
}

/// Unknown content of measurements, kept with the index of their measurement so that it is written
/// back in place.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeasurementExtras {
    /// Unknown child elements: `(measurement index, element)` in file order.
    pub items: Vec<(usize, XmlElement)>,
    /// Unknown attributes of the measurement or of its value elements.
    pub attributes: Vec<ExtraAttribute>,
}

/// An attribute the typed model has no field for.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraAttribute {
    /// Index of the measurement (legacy: frame).
    pub measurement: usize,
    /// `None` for the measurement element itself, else the value element (`JointPosition`,
    /// `MarkerPosition:<label>`).
    pub element: Option<String>,
    /// Attribute name.
    pub key: String,
    /// Attribute value as written.
    pub value: String,
}

impl MeasurementExtras {
    /// True when nothing unknown was kept.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty() && self.attributes.is_empty()
    }
}

/// Joint angles (`Kinematic` sensor; in legacy files the `JointOrder` + `JointPosition` of frames).
///
/// Equality treats NaN as equal to NaN: NaN marks a value that was not in the file.
#[derive(Debug, Clone, Default)]
pub struct KinematicSensor {
    /// Sensor attributes and unknown content.
    pub info: SensorInfo,
    /// Joint names in column order (the sensor's configuration).
    pub joints: Vec<String>,
    /// Time of each frame, s.
    pub timesteps_s: Vec<f64>,
    /// Joint values, frames × joints, row-major; radians (revolute) or mm (prismatic).
    pub positions: Vec<f64>,
    /// Optional `JointVelocity` rows (legacy files carry zeros); frames × joints.
    pub velocities: Option<Vec<f64>>,
    /// Optional `JointAcceleration` rows; frames × joints.
    pub accelerations: Option<Vec<f64>>,
    /// Unknown measurement content, written back in place.
    pub measurement_extra: MeasurementExtras,
}

impl KinematicSensor {
    /// Number of frames (measurements).
    pub fn frames(&self) -> usize {
        self.timesteps_s.len()
    }

    /// Joint values of frame `i` (one per joint).
    pub fn frame(&self, i: usize) -> &[f64] {
        let n = self.joints.len();
        &self.positions[i * n..(i + 1) * n]
    }
}

/// Root pose of the model (`ModelPose` sensor; legacy `RootPosition`/`RootRotation`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelPoseSensor {
    /// Sensor attributes and unknown content.
    pub info: SensorInfo,
    /// Time of each frame, s.
    pub timesteps_s: Vec<f64>,
    /// Root position in the world frame, mm.
    pub root_position_mm: Vec<[f64; 3]>,
    /// Root orientation as roll, pitch, yaw in radians with R = Rz(yaw)·Ry(pitch)·Rx(roll).
    pub root_rotation_rpy_rad: Vec<[f64; 3]>,
    /// Unknown measurement content, written back in place.
    pub measurement_extra: MeasurementExtras,
}

/// Recorded marker positions (`MoCapMarker` sensor).
///
/// Equality compares positions only where `present`.
#[derive(Debug, Clone, Default)]
pub struct MarkerSensor {
    /// Sensor attributes and unknown content.
    pub info: SensorInfo,
    /// Marker labels, in order of first appearance.
    pub labels: Vec<String>,
    /// Time of each frame, s.
    pub timesteps_s: Vec<f64>,
    /// Positions in the world frame, mm; frames × labels, row-major. Meaningless where not `present`.
    pub positions_mm: Vec<[f64; 3]>,
    /// Whether each (frame, label) sample was recorded; frames × labels.
    pub present: Vec<bool>,
    /// Markers without a `name` attribute, per measurement: `(measurement index, position mm)`.
    pub unlabelled: Vec<(usize, [f64; 3])>,
    /// Unknown measurement content, written back in place.
    pub measurement_extra: MeasurementExtras,
}

impl MarkerSensor {
    /// Number of frames (measurements).
    pub fn frames(&self) -> usize {
        self.timesteps_s.len()
    }

    /// Position of marker `label` in frame `frame`, if recorded.
    pub fn position_mm(&self, frame: usize, label: usize) -> Option<[f64; 3]> {
        let k = frame * self.labels.len() + label;
        self.present[k].then(|| self.positions_mm[k])
    }

    /// Index of a label.
    pub fn label_index(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }
}

impl Motion {
    /// Body height of the subject, m, from `ModelProcessorConfig`.
    pub fn height_m(&self) -> Option<f64> {
        self.model.as_ref()?.processor.as_ref()?.height_m
    }

    /// Body mass of the subject, kg, from `ModelProcessorConfig`.
    pub fn mass_kg(&self) -> Option<f64> {
        self.model.as_ref()?.processor.as_ref()?.mass_kg
    }

    /// Human, object or robot, inferred from the model and sensors: a motion of the reference
    /// model (`mmm.xml`) or with a processor config is human; one with joint data on another model is
    /// a robot; anything else is an object.
    pub fn kind(&self) -> MotionKind {
        let reference = self.model.as_ref().is_some_and(|m| m.is_reference_model());
        let scaled = self.model.as_ref().is_some_and(|m| m.processor.is_some());
        let has_joints = self.kinematic_sensors().next().is_some();
        if reference || scaled {
            MotionKind::Human
        } else if has_joints {
            MotionKind::Robot
        } else {
            MotionKind::Object
        }
    }

    /// The `Kinematic` sensors, in file order (2.0 files may split joints over several).
    pub fn kinematic_sensors(&self) -> impl Iterator<Item = &KinematicSensor> {
        self.sensors.iter().filter_map(|s| match s {
            Sensor::Kinematic(k) => Some(k),
            _ => None,
        })
    }

    /// The first `ModelPose` sensor, if any.
    pub fn model_pose(&self) -> Option<&ModelPoseSensor> {
        self.sensors.iter().find_map(|s| match s {
            Sensor::ModelPose(p) => Some(p),
            _ => None,
        })
    }

    /// The first `MoCapMarker` sensor, if any.
    pub fn markers(&self) -> Option<&MarkerSensor> {
        self.sensors.iter().find_map(|s| match s {
            Sensor::MoCapMarker(m) => Some(m),
            _ => None,
        })
    }
}

/// Float equality for data where NaN marks an absent value.
fn same_values(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
}

impl PartialEq for KinematicSensor {
    fn eq(&self, o: &Self) -> bool {
        let rows = |a: &Option<Vec<f64>>, b: &Option<Vec<f64>>| match (a, b) {
            (Some(a), Some(b)) => same_values(a, b),
            (None, None) => true,
            _ => false,
        };
        self.info == o.info
            && self.joints == o.joints
            && same_values(&self.timesteps_s, &o.timesteps_s)
            && same_values(&self.positions, &o.positions)
            && rows(&self.velocities, &o.velocities)
            && rows(&self.accelerations, &o.accelerations)
            && self.measurement_extra == o.measurement_extra
    }
}

impl PartialEq for MarkerSensor {
    fn eq(&self, o: &Self) -> bool {
        let positions_equal = self.positions_mm.len() == o.positions_mm.len()
            && self
                .present
                .iter()
                .zip(&self.positions_mm)
                .zip(&o.positions_mm)
                .all(|((&p, a), b)| !p || a == b);
        self.info == o.info
            && self.labels == o.labels
            && same_values(&self.timesteps_s, &o.timesteps_s)
            && self.present == o.present
            && positions_equal
            && self.unlabelled == o.unlabelled
            && self.measurement_extra == o.measurement_extra
    }
}
