//! Between the shapes a motion can take: several `Kinematic` sensors merged into one joint
//! trajectory, and motions converted between the legacy and 2.0 dialects.

use crate::motion::*;

/// Two timesteps closer than this are the same instant (sensors written by different tools round
/// times differently).
pub const SAME_TIME_S: f64 = 1e-9;

/// All joint data of a motion on one time base: the `Kinematic` sensors merged by joint name and
/// aligned by timestep, with the root pose on the same frames.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointTrajectory {
    pub joints: Vec<String>,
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
    pub fn frames(&self) -> usize {
        self.timesteps_s.len()
    }

    pub fn frame(&self, i: usize) -> &[f64] {
        let n = self.joints.len();
        &self.values[i * n..(i + 1) * n]
    }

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

/// A converted document and what could not be carried over.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Converted {
    pub file: MotionFile,
    /// One line per thing dropped or changed (e.g. `motion 'x': MoCapMarker sensor dropped`).
    pub warnings: Vec<crate::Warning>,
}

/// Convert to the legacy dialect: per motion one root pose and one joint sensor on a common time
/// base (several `Kinematic` sensors merged by joint name). Legacy files cannot hold markers or
/// other sensors: those are dropped with a warning.
pub fn to_legacy(file: &MotionFile) -> Converted {
    let mut warnings = Vec::new();
    let motions = file
        .motions
        .iter()
        .map(|m| motion_to_legacy(m, &mut warnings))
        .collect();
    let file = MotionFile {
        format: Format::Legacy,
        motions,
        ..file.clone()
    };
    Converted { file, warnings }
}

fn motion_to_legacy(motion: &Motion, warnings: &mut Vec<crate::Warning>) -> Motion {
    let kinematic: Vec<&KinematicSensor> = motion.kinematic_sensors().collect();
    let pose = motion.model_pose();
    for s in &motion.sensors {
        if !matches!(s, Sensor::Kinematic(_) | Sensor::ModelPose(_)) {
            warnings.push(crate::Warning::new(
                crate::WarningKind::DataDropped,
                format!(
                    "motion '{}': {} sensor dropped (legacy files cannot hold it)",
                    motion.name,
                    s.type_name()
                ),
            ));
        }
    }
    if motion
        .sensors
        .iter()
        .filter(|s| matches!(s, Sensor::ModelPose(_)))
        .count()
        > 1
    {
        warnings.push(crate::Warning::new(
            crate::WarningKind::DataDropped,
            format!(
                "motion '{}': only the first ModelPose sensor kept",
                motion.name
            ),
        ));
    }
    let already_legacy_shaped = kinematic.len() <= 1
        && match (kinematic.first(), pose) {
            (Some(k), Some(p)) => k.timesteps_s == p.timesteps_s,
            _ => true,
        };
    let mut sensors = Vec::new();
    if already_legacy_shaped {
        sensors.extend(pose.cloned().map(Sensor::ModelPose));
        sensors.extend(kinematic.first().map(|k| Sensor::Kinematic((*k).clone())));
    } else {
        let t = motion.joint_trajectory();
        if t.values.iter().any(|v| v.is_nan()) {
            warnings.push(crate::Warning::new(
                crate::WarningKind::ValueClamped,
                format!(
                    "motion '{}': sensors on different timesteps; gaps written as NaN",
                    motion.name
                ),
            ));
        }
        if let (Some(position), Some(rotation)) = (t.root_position_mm, t.root_rotation_rpy_rad) {
            let info = pose.map(|p| p.info.clone()).unwrap_or_default();
            let timesteps_s = t.timesteps_s.clone();
            let p = ModelPoseSensor {
                info,
                timesteps_s,
                root_position_mm: position,
                root_rotation_rpy_rad: rotation,
                ..Default::default()
            };
            sensors.push(Sensor::ModelPose(p));
        }
        let info = kinematic
            .first()
            .map(|k| k.info.clone())
            .unwrap_or_default();
        let k = KinematicSensor {
            info,
            joints: t.joints,
            timesteps_s: t.timesteps_s,
            positions: t.values,
            ..Default::default()
        };
        sensors.push(Sensor::Kinematic(k));
    }
    Motion {
        sensors,
        ..motion.clone()
    }
}

/// Convert to the 2.0 dialect. Sensors without a `version` get `version="1.0"`, as MMMTools
/// writes it.
pub fn to_v2(file: &MotionFile) -> MotionFile {
    let mut out = MotionFile {
        format: Format::V2,
        ..file.clone()
    };
    for motion in &mut out.motions {
        for sensor in &mut motion.sensors {
            let info = match sensor {
                Sensor::Kinematic(k) => &mut k.info,
                Sensor::ModelPose(p) => &mut p.info,
                Sensor::MoCapMarker(m) => &mut m.info,
                Sensor::Other(_) => continue,
            };
            info.version.get_or_insert_with(|| "1.0".to_string());
        }
    }
    out
}

/// What forward kinematics of a frame uses when the trajectory has no root pose at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AbsentRoot {
    /// The frame is incomplete (no FK).
    Incomplete,
    /// The root stays at the world origin, unrotated.
    AtOrigin,
}

/// Forward kinematics of `tree` at every frame of `t`: `visit(frame, Some(workspace))` after FK,
/// or `visit(frame, None)` when a root or joint value of the frame is missing or not finite.
/// Joints of the trajectory that the tree lacks are ignored.
pub fn forward_each_frame(
    tree: &crate::kinematics::KinematicTree,
    t: &JointTrajectory,
    absent_root: AbsentRoot,
    mut visit: impl FnMut(usize, Option<&crate::kinematics::FkWorkspace>),
) {
    let columns: Vec<Option<usize>> = t.joints.iter().map(|j| tree.joint_index(j)).collect();
    let mut ws = tree.workspace();
    let mut q = vec![0.0; tree.dof_count()];
    let absent = match absent_root {
        AbsentRoot::Incomplete => [f64::NAN; 3],
        AbsentRoot::AtOrigin => [0.0; 3],
    };
    for i in 0..t.frames() {
        let position = t.root_position_mm.as_ref().map_or(absent, |p| p[i]);
        let rotation = t.root_rotation_rpy_rad.as_ref().map_or(absent, |r| r[i]);
        let mut complete = position.iter().chain(&rotation).all(|v| v.is_finite());
        for (&value, column) in t.frame(i).iter().zip(&columns) {
            if let Some(dof) = column {
                q[*dof] = value;
                complete &= value.is_finite();
            }
        }
        if complete {
            tree.forward(
                &crate::kinematics::ModelPose::new(position, rotation),
                &q,
                &mut ws,
            );
            visit(i, Some(&ws));
        } else {
            visit(i, None);
        }
    }
}

/// The virtual markers of `tree` (already scaled to the subject) over the motion's frames, as a
/// `MoCapMarker` sensor: what a capture of the model would record. Frames with a missing root or
/// joint value have no marker samples. Joints of the motion that the tree lacks are ignored.
pub fn virtual_marker_sensor(
    motion: &Motion,
    tree: &crate::kinematics::KinematicTree,
) -> MarkerSensor {
    let t = motion.joint_trajectory();
    let labels: Vec<String> = tree.points().iter().map(|p| p.name.clone()).collect();
    let n = labels.len();
    let mut positions_mm = Vec::with_capacity(t.frames() * n);
    let mut present = Vec::with_capacity(t.frames() * n);
    forward_each_frame(tree, &t, AbsentRoot::Incomplete, |_, fk| {
        match fk {
            Some(ws) => positions_mm.extend(ws.points_world_mm().iter().map(|p| [p.x, p.y, p.z])),
            None => positions_mm.extend(std::iter::repeat_n([f64::NAN; 3], n)),
        }
        present.extend(std::iter::repeat_n(fk.is_some(), n));
    });
    let info = SensorInfo {
        version: Some("1.0".into()),
        ..Default::default()
    };
    MarkerSensor {
        info,
        labels,
        timesteps_s: t.timesteps_s,
        positions_mm,
        present,
        ..Default::default()
    }
}
