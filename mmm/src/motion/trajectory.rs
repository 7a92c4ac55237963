//! A motion's joint data on one time base: its `Kinematic` sensors merged by joint name and
//! aligned by timestep, with the root pose on the same frames.

use super::{KinematicSensor, Motion};

/// Two timesteps closer than this are the same instant (sensors written by different tools round
/// times differently).
pub const SAME_TIME_S: f64 = 1e-9;

/// All joint data of a motion on one time base: the `Kinematic` sensors merged by joint name and
/// aligned by timestep, with the root pose on the same frames.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointTrajectory {
    /// Joint names, in the order of first appearance over the sensors.
    pub joints: Vec<String>,
    /// The merged time base, sorted (s).
    pub timesteps_s: Vec<f64>,
    /// frames × joints, radians; NaN where a sensor has no sample at that time.
    pub values: Vec<f64>,
    /// Root position (mm, world) per frame, NaN where the `ModelPose` has no sample; `None` when the
    /// motion has no `ModelPose`.
    pub root_position_mm: Option<Vec<[f64; 3]>>,
    /// Root RPY (rad, R = Rz·Ry·Rx) per frame, like `root_position_mm`.
    pub root_rotation_rpy_rad: Option<Vec<[f64; 3]>>,
}

impl JointTrajectory {
    /// Number of frames (timesteps).
    pub fn frames(&self) -> usize {
        self.timesteps_s.len()
    }

    /// The joint values of frame `i`, in [`Self::joints`] order.
    pub fn frame(&self, i: usize) -> &[f64] {
        let n = self.joints.len();
        &self.values[i * n..(i + 1) * n]
    }

    /// The column of joint `name`, if the trajectory has it.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j == name)
    }
}

/// Sorted union of several sorted time bases, merging times within [`SAME_TIME_S`].
fn union_times<'a>(bases: impl Iterator<Item = &'a [f64]>) -> Vec<f64> {
    let mut all: Vec<f64> = bases.flatten().copied().filter(|t| t.is_finite()).collect();
    all.sort_by(f64::total_cmp);
    all.dedup_by(|b, a| (*b - *a).abs() <= SAME_TIME_S);
    all
}

/// For each time of `own` (sorted), its frame index in `base` (sorted), if present.
fn align(own: &[f64], base: &[f64]) -> Vec<Option<usize>> {
    let mut j = 0;
    own.iter()
        .map(|&t| {
            while j < base.len() && base[j] < t - SAME_TIME_S {
                j += 1;
            }
            (j < base.len() && (base[j] - t).abs() <= SAME_TIME_S).then_some(j)
        })
        .collect()
}

impl Motion {
    /// The motion's joint data on one time base. The time base is the union of the `Kinematic` and
    /// `ModelPose` timesteps; a joint named in several sensors takes the first sensor's values.
    pub fn joint_trajectory(&self) -> JointTrajectory {
        let kinematic: Vec<&KinematicSensor> = self.kinematic_sensors().collect();
        let pose = self.model_pose();
        let bases = kinematic
            .iter()
            .map(|k| k.timesteps_s.as_slice())
            .chain(pose.map(|p| p.timesteps_s.as_slice()));
        let times = union_times(bases);
        let mut joints: Vec<String> = Vec::new();
        let mut columns: Vec<(usize, usize)> = Vec::new(); // (sensor, column) per merged joint
        for (s, k) in kinematic.iter().enumerate() {
            for (c, name) in k.joints.iter().enumerate() {
                if !joints.contains(name) {
                    joints.push(name.clone());
                    columns.push((s, c));
                }
            }
        }
        let n = joints.len();
        let mut values = vec![f64::NAN; times.len() * n];
        for (s, k) in kinematic.iter().enumerate() {
            let width = k.joints.len();
            for (frame, slot) in align(&k.timesteps_s, &times).into_iter().enumerate() {
                let Some(row) = slot else { continue };
                for (j, &(sensor, column)) in columns.iter().enumerate() {
                    if sensor == s {
                        values[row * n + j] = k.positions[frame * width + column];
                    }
                }
            }
        }
        let (root_position_mm, root_rotation_rpy_rad) = match pose {
            Some(p) => {
                let mut position = vec![[f64::NAN; 3]; times.len()];
                let mut rotation = vec![[f64::NAN; 3]; times.len()];
                for (frame, slot) in align(&p.timesteps_s, &times).into_iter().enumerate() {
                    if let Some(row) = slot {
                        position[row] = p.root_position_mm[frame];
                        rotation[row] = p.root_rotation_rpy_rad[frame];
                    }
                }
                (Some(position), Some(rotation))
            }
            None => (None, None),
        };
        JointTrajectory {
            joints,
            timesteps_s: times,
            values,
            root_position_mm,
            root_rotation_rpy_rad,
        }
    }
}
