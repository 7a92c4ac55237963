//! Passer and receiver states: marker positions and velocities in the receiver-root frame.
//!
//! The state of one frame is `[p_1 v_1 p_2 v_2 …]` (\[Y09\] Eq. 2), positions in metres and
//! velocities in m/s multiplied by a weight in seconds (so both halves share the unit metre and the
//! weight says how much motion direction counts against position). Velocities are **backward**
//! differences: the streaming synthesiser only knows past frames, and the database must be built
//! from exactly the same states it will be searched with. The first frame of a clip therefore has
//! zero velocity.
//!
//! Normalisation (\[Y13\] §IV): when the receiver motion has a `ModelPose` sensor, every marker of
//! both persons is expressed relative to the receiver root's floor point, rotated so that the
//! root's forward axis (MMM +y) is +y. When it has none (the KTH data, already centred between the
//! two chests), the data frame is used as it is; [`Normalisation`] records which, in the database
//! metadata.

use crate::error::{Error, Result};
use mmm::{MarkerSensor, Motion, MotionFile, MotionKind, Sensor};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Which markers of the passer are clustered (or of the receiver are synthesised).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MarkerSelection {
    /// Every marker label of the motion.
    #[default]
    All,
    /// Arm and hand markers, recognised by name (see [`is_arm_label`]).
    Arm,
    /// These labels, in this order.
    List(Vec<String>),
}

impl std::str::FromStr for MarkerSelection {
    type Err = Error;

    /// `all`, `arm`, or a comma-separated label list.
    fn from_str(s: &str) -> Result<Self> {
        match s.trim() {
            "all" => Ok(MarkerSelection::All),
            "arm" => Ok(MarkerSelection::Arm),
            "" => Err(Error::param("markers", "empty marker list")),
            list => Ok(MarkerSelection::List(
                list.split(',').map(|l| l.trim().to_string()).collect(),
            )),
        }
    }
}

impl std::fmt::Display for MarkerSelection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MarkerSelection::All => f.write_str("all"),
            MarkerSelection::Arm => f.write_str("arm"),
            MarkerSelection::List(l) => f.write_str(&l.join(",")),
        }
    }
}

/// Name fragments of arm markers in the KIT/MMM marker sets (`RSHO`, `RUPA`, `RELB`, `RFRA`, `RWRA`,
/// `RHND`, …) and of segment-named markers (`RHand`, `LUArm`, `RFArm`).
const ARM_FRAGMENTS: [&str; 10] = [
    "sho", "upa", "uarm", "elb", "fra", "farm", "wr", "hnd", "hand", "fin",
];

/// True when a marker label names a shoulder, arm, wrist, hand or finger marker.
pub fn is_arm_label(label: &str) -> bool {
    let l = label.to_ascii_lowercase();
    ARM_FRAGMENTS.iter().any(|f| l.contains(f))
}

/// The labels of `sensor` chosen by `sel`, in sensor order (or list order).
pub fn select_labels(motion: &Motion, sel: &MarkerSelection) -> Result<Vec<String>> {
    let sensor = markers(motion)?;
    let labels: Vec<String> = match sel {
        MarkerSelection::All => sensor.labels.clone(),
        MarkerSelection::Arm => sensor
            .labels
            .iter()
            .filter(|l| is_arm_label(l))
            .cloned()
            .collect(),
        MarkerSelection::List(list) => {
            for l in list {
                if sensor.label_index(l).is_none() {
                    return Err(Error::MissingLabel {
                        motion: motion.name.clone(),
                        label: l.clone(),
                    });
                }
            }
            list.clone()
        }
    };
    if labels.is_empty() {
        return Err(Error::EmptySelection {
            motion: motion.name.clone(),
            selection: sel.to_string(),
        });
    }
    Ok(labels)
}

/// The motion's MoCapMarker sensor.
pub fn markers(motion: &Motion) -> Result<&MarkerSensor> {
    motion.markers().ok_or_else(|| Error::NoMarkers {
        motion: motion.name.clone(),
    })
}

/// The motion named `name` in `file`, `clip` naming the file in errors; a motion given only as
/// joint angles comes with its virtual markers (see [`with_virtual_markers`]).
pub fn motion<'a>(file: &'a MotionFile, name: &str, clip: &str) -> Result<Cow<'a, Motion>> {
    let m = file.motion(name).ok_or_else(|| Error::MissingMotion {
        clip: clip.to_string(),
        name: name.to_string(),
    })?;
    Ok(with_virtual_markers(m))
}

/// A human motion given only as joint angles (`Kinematic` + `ModelPose`, no `MoCapMarker`) gets the
/// virtual markers of the MMM reference model scaled to its subject ([`mmm::model::human_model`]:
/// height from the `ModelProcessorConfig`, 1 m when it names none, as MMMTools does), computed by
/// FK: the virtual markers of \[Y09\] §III-A, so clips with joint data and clips with recorded
/// markers share a database when they share labels. Any other motion is returned as it is.
pub fn with_virtual_markers(m: &Motion) -> Cow<'_, Motion> {
    let joint_only = m.markers().is_none()
        && m.kinematic_sensors().next().is_some()
        && m.model_pose().is_some()
        && m.kind() == MotionKind::Human;
    if !joint_only {
        return Cow::Borrowed(m);
    }
    let (tree, _) = mmm::model::human_model(m, None);
    let mut owned = m.clone();
    owned.sensors.push(Sensor::MoCapMarker(
        mmm::kinematics::motion::virtual_markers(m, &tree),
    ));
    Cow::Owned(owned)
}

/// The motion's joint values on `frames` frames (frames × joints, radians; a missing value holds the
/// joint's last known one, 0 before the first), when it has joint data on exactly that many frames.
pub fn joint_track(m: &Motion, frames: usize) -> Option<(Vec<String>, Vec<f64>)> {
    m.kinematic_sensors().next()?;
    let t = m.joint_trajectory();
    let n = t.joints.len();
    if t.frames() != frames || n == 0 {
        return None;
    }
    let mut last = vec![0.0; n];
    let mut values = Vec::with_capacity(frames * n);
    for i in 0..frames {
        for (&v, l) in t.frame(i).iter().zip(last.iter_mut()) {
            if v.is_finite() {
                *l = v;
            }
            values.push(*l);
        }
    }
    Some((t.joints, values))
}

/// Marker positions of some labels over all frames, metres, gaps filled.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Seconds, one per frame.
    pub times_s: Vec<f64>,
    /// Frames × labels positions, metres.
    pub positions_m: Vec<[f64; 3]>,
    /// Labels per frame.
    pub labels: usize,
}

impl Track {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.times_s.len()
    }

    /// The positions of frame `i`.
    pub fn frame(&self, i: usize) -> &[[f64; 3]] {
        &self.positions_m[i * self.labels..(i + 1) * self.labels]
    }
}

/// Reads the labelled markers of `motion` in metres. A marker missing in some frames (or recorded
/// with a non-finite coordinate) holds its last recorded position (the first recorded one before it
/// is first seen): a robot's tracker would do the same, and it never invents motion.
pub fn track(motion: &Motion, labels: &[String]) -> Result<Track> {
    let sensor = markers(motion)?;
    let n = sensor.frames();
    let mut positions_m = vec![[0.0; 3]; n * labels.len()];
    for (j, label) in labels.iter().enumerate() {
        let col = sensor
            .label_index(label)
            .ok_or_else(|| Error::MissingLabel {
                motion: motion.name.clone(),
                label: label.clone(),
            })?;
        let column = gap_filled(sensor, col).ok_or_else(|| Error::NeverPresent {
            motion: motion.name.clone(),
            label: label.clone(),
        })?;
        for (i, p) in column.into_iter().enumerate() {
            positions_m[i * labels.len() + j] = p.map(|c| c * 1e-3);
        }
    }
    Ok(Track {
        times_s: sensor.timesteps_s.clone(),
        positions_m,
        labels: labels.len(),
    })
}

fn gap_filled(sensor: &MarkerSensor, col: usize) -> Option<Vec<[f64; 3]>> {
    let n = sensor.frames();
    let stride = sensor.labels.len();
    // A sample with a NaN or infinite coordinate counts as missing: one such cell would otherwise
    // make every distance, and so every evaluation RMSE, NaN.
    let present = |i: usize| {
        let k = i * stride + col;
        sensor.present.get(k).copied().unwrap_or(false)
            && sensor
                .positions_mm
                .get(k)
                .is_some_and(|p| p.iter().all(|v| v.is_finite()))
    };
    let first = (0..n).find(|&i| present(i))?;
    let mut last = sensor.positions_mm[first * stride + col];
    Some(
        (0..n)
            .map(|i| {
                if present(i) {
                    last = sensor.positions_mm[i * stride + col];
                }
                last
            })
            .collect(),
    )
}

/// How states are expressed; stored in the database so observations are treated identically.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Normalisation {
    /// Receiver root floor point at the origin, its forward axis (+y) along +y, z up.
    ReceiverRoot,
    /// The data frame as recorded (no receiver root known; KTH: centred between the chests).
    DataFrame,
}

/// Per-frame rigid transform into the receiver-root frame: floor offset and heading.
#[derive(Debug, Clone, PartialEq)]
pub struct RootFrames {
    /// Root floor point (x, y) in metres, one per frame.
    pub origin_m: Vec<[f64; 2]>,
    /// Heading of the root's forward axis, radians from +y towards −x (counter-clockwise about z).
    pub heading_rad: Vec<f64>,
}

impl RootFrames {
    /// The receiver's root frames, if the receiver motion has a `ModelPose` sensor.
    pub fn of(receiver: &Motion) -> Option<RootFrames> {
        let pose = receiver.model_pose()?;
        let origin_m = pose
            .root_position_mm
            .iter()
            .map(|p| [p[0] * 1e-3, p[1] * 1e-3])
            .collect();
        let heading_rad = pose
            .root_rotation_rpy_rad
            .iter()
            .map(forward_heading)
            .collect();
        Some(RootFrames {
            origin_m,
            heading_rad,
        })
    }

    /// World point → root frame, at frame `i` (the last frame's pose past the end).
    pub fn to_local(&self, i: usize, p: [f64; 3]) -> [f64; 3] {
        let (o, h) = self.at(i);
        let (s, c) = (-h).sin_cos();
        let (x, y) = (p[0] - o[0], p[1] - o[1]);
        [c * x - s * y, s * x + c * y, p[2]]
    }

    /// World vector → root frame (rotation only).
    pub fn rotate_to_local(&self, i: usize, v: [f64; 3]) -> [f64; 3] {
        let (_, h) = self.at(i);
        let (s, c) = (-h).sin_cos();
        [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
    }

    /// Root frame point → world, at frame `i`.
    pub fn to_world(&self, i: usize, p: [f64; 3]) -> [f64; 3] {
        let (o, h) = self.at(i);
        let (s, c) = h.sin_cos();
        [c * p[0] - s * p[1] + o[0], s * p[0] + c * p[1] + o[1], p[2]]
    }

    fn at(&self, i: usize) -> ([f64; 2], f64) {
        let n = self.origin_m.len().min(self.heading_rad.len());
        if n == 0 {
            return ([0.0; 2], 0.0);
        }
        let k = i.min(n - 1);
        (self.origin_m[k], self.heading_rad[k])
    }
}

/// Heading of R·ŷ projected on the floor, with R = Rz(yaw)·Ry(pitch)·Rx(roll).
fn forward_heading(rpy: &[f64; 3]) -> f64 {
    let (sr, cr) = rpy[0].sin_cos();
    let sp = rpy[1].sin();
    let (sy, cy) = rpy[2].sin_cos();
    // Second column of Rz·Ry·Rx.
    let fx = cy * sp * sr - sy * cr;
    let fy = sy * sp * sr + cy * cr;
    // Angle from +y, counter-clockwise: +y rotated by h is (−sin h, cos h).
    (-fx).atan2(fy)
}

/// Turns marker positions into states one frame at a time (batch and streaming share it).
#[derive(Debug, Clone)]
pub struct StateEncoder {
    velocity_weight_s: f64,
    prev: Option<(f64, Vec<[f64; 3]>)>,
}

impl StateEncoder {
    /// An encoder whose velocities are scaled by `velocity_weight_s`.
    pub fn new(velocity_weight_s: f64) -> Self {
        StateEncoder {
            velocity_weight_s,
            prev: None,
        }
    }

    /// Forgets the previous frame (a new clip starts).
    pub fn reset(&mut self) {
        self.prev = None;
    }

    /// Appends the state of one frame (positions already normalised, metres) to `out`. Velocity is the
    /// backward difference to the previous pushed frame, zero for the first frame or when time does
    /// not advance.
    pub fn encode(&mut self, t_s: f64, positions_m: &[[f64; 3]], out: &mut Vec<f64>) {
        let dt = self.prev.as_ref().map(|(t0, _)| t_s - t0).unwrap_or(0.0);
        for (j, p) in positions_m.iter().enumerate() {
            out.extend_from_slice(p);
            let v = match &self.prev {
                Some((_, q)) if dt > 0.0 && q.len() == positions_m.len() => {
                    let k = self.velocity_weight_s / dt;
                    [
                        (p[0] - q[j][0]) * k,
                        (p[1] - q[j][1]) * k,
                        (p[2] - q[j][2]) * k,
                    ]
                }
                _ => [0.0; 3],
            };
            out.extend_from_slice(&v);
        }
        self.prev = Some((t_s, positions_m.to_vec()));
    }
}

/// Normalised positions of frame `i` of `track` (world → receiver root when `root` is given).
pub fn normalised_frame(track: &Track, root: Option<&RootFrames>, i: usize) -> Vec<[f64; 3]> {
    let frame = track.frame(i);
    match root {
        Some(r) => frame.iter().map(|&p| r.to_local(i, p)).collect(),
        None => frame.to_vec(),
    }
}

/// All states of a track, frames × (6 · labels).
pub fn encode_track(track: &Track, root: Option<&RootFrames>, velocity_weight_s: f64) -> Vec<f64> {
    let mut enc = StateEncoder::new(velocity_weight_s);
    let mut out = Vec::with_capacity(track.frames() * track.labels * 6);
    for i in 0..track.frames() {
        let p = normalised_frame(track, root, i);
        enc.encode(track.times_s[i], &p, &mut out);
    }
    out
}

/// A motion with one MoCapMarker sensor holding `labels` at `positions_mm` (frames × labels).
pub fn marker_motion(
    name: &str,
    labels: &[String],
    times_s: Vec<f64>,
    positions_mm: Vec<[f64; 3]>,
) -> Motion {
    let present = vec![true; positions_mm.len()];
    Motion {
        name: name.to_string(),
        sensors: vec![mmm::Sensor::MoCapMarker(MarkerSensor {
            labels: labels.to_vec(),
            timesteps_s: times_s,
            positions_mm,
            present,
            ..MarkerSensor::default()
        })],
        ..Motion::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_of_yaw_rotation() {
        let h = forward_heading(&[0.0, 0.0, 0.7]);
        assert!((h - 0.7).abs() < 1e-12);
        let r = RootFrames {
            origin_m: vec![[1.0, 2.0]],
            heading_rad: vec![std::f64::consts::FRAC_PI_2],
        };
        // Forward of a root turned by 90° is world −x; one metre ahead maps to local +y.
        let local = r.to_local(0, [0.0, 2.0, 0.5]);
        assert!((local[0]).abs() < 1e-12 && (local[1] - 1.0).abs() < 1e-12);
        let back = r.to_world(0, local);
        assert!((back[0]).abs() < 1e-12 && (back[1] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn encoder_backward_velocity() {
        let mut e = StateEncoder::new(0.5);
        let mut out = Vec::new();
        e.encode(0.0, &[[0.0, 0.0, 0.0]], &mut out);
        e.encode(0.1, &[[0.1, 0.0, 0.0]], &mut out);
        assert_eq!(out.len(), 12);
        assert_eq!(&out[3..6], &[0.0, 0.0, 0.0]);
        assert!((out[9] - 0.5).abs() < 1e-12);
    }

    /// Issue 19.12: a NaN cell is a gap, filled like a missing sample, never a NaN position.
    #[test]
    fn non_finite_samples_are_gaps() {
        let labels = vec!["RHand".to_string()];
        let positions = vec![
            [1.0, 2.0, 3.0],
            [f64::NAN, 0.0, 0.0],
            [4.0, f64::INFINITY, 6.0],
        ];
        let m = marker_motion("giver", &labels, vec![0.0, 0.1, 0.2], positions);
        let t = track(&m, &labels).expect("a track");
        assert!(t.positions_m.iter().flatten().all(|v| v.is_finite()));
        assert_eq!(t.frame(2), &[[1e-3, 2e-3, 3e-3]]);
        let all_nan = marker_motion("giver", &labels, vec![0.0], vec![[f64::NAN; 3]]);
        assert!(matches!(
            track(&all_nan, &labels),
            Err(Error::NeverPresent { .. })
        ));
    }

    #[test]
    fn marker_selection_parses() {
        assert_eq!(
            "all".parse::<MarkerSelection>().ok(),
            Some(MarkerSelection::All)
        );
        assert_eq!(
            "RHand, LHand".parse::<MarkerSelection>().ok(),
            Some(MarkerSelection::List(vec!["RHand".into(), "LHand".into()]))
        );
        assert!(is_arm_label("RWRA") && is_arm_label("RHand") && !is_arm_label("LKNE"));
    }
}
