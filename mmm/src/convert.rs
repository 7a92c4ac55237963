//! Motions converted between the legacy and 2.0 dialects (several `Kinematic` sensors merged into
//! one, on the time base of [`Motion::joint_trajectory`]).

use crate::motion::*;

/// A converted document and what could not be carried over.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Converted {
    /// The document in the target dialect.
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
