//! A retargeted robot motion: joint values, base path and quality figures ([`RobotMotion`]),
//! its limit checks, and its files (an MMM 2.0 robot motion, CSV).

use std::io::Write;

use mmm::{KinematicSensor, ModelPoseSensor, ModelRef, Motion, MotionFile, Sensor, SensorInfo};

use mmm::kinematics::ModelPose;

use crate::Robot;

/// A retargeted motion and its quality figures.
#[derive(Debug, Clone)]
pub struct RobotMotion {
    /// Robot joint names, DoF order.
    pub joints: Vec<String>,
    /// Time of each frame, s (those of the human motion).
    pub timesteps_s: Vec<f64>,
    /// frames × joints, rad (mm for prismatic joints).
    pub positions: Vec<f64>,
    /// The floating base per frame (mm, rpy rad) in the MMM world (the human motion's); `None`
    /// for a fixed root.
    pub base: Option<Vec<ModelPose>>,
    /// frames × TCP pairs: distance between robot TCP and scaled human target, mm.
    pub tcp_error_mm: Vec<f64>,
    /// Names of the TCP pairs, the column order of `tcp_error_mm`.
    pub tcp_names: Vec<String>,
    /// Per frame: the joint term (mean squared joint difference / π², unweighted).
    pub joint_term: Vec<f64>,
    /// Wall time of the per-frame optimisation, s.
    pub solve_time_s: f64,
    /// The foot contacts the motion was retargeted with (detected on the human motion), for
    /// `--smooth` and the report's contact figures; `None` without feet or a floating base.
    pub contacts: Option<crate::contact::FootContacts>,
}

impl RobotMotion {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.timesteps_s.len()
    }

    /// Joint values of frame `i`, rad or mm, in the order of `joints`.
    pub fn frame(&self, i: usize) -> &[f64] {
        let n = self.joints.len();
        &self.positions[i * n..(i + 1) * n]
    }
}

/// Tolerance of the limit check (rounding of values written with 6–9 digits is not a violation).
pub const LIMIT_TOLERANCE: f64 = 1e-9;

/// Frame·joint pairs outside the joint limits.
pub fn count_limit_violations(robot: &Robot, motion: &RobotMotion) -> usize {
    let (lo, hi) = (robot.tree().lower_limits(), robot.tree().upper_limits());
    (0..motion.frames())
        .map(|f| {
            motion
                .frame(f)
                .iter()
                .enumerate()
                .filter(|(d, v)| **v < lo[*d] - LIMIT_TOLERANCE || **v > hi[*d] + LIMIT_TOLERANCE)
                .count()
        })
        .sum()
}

/// Frame·joint pairs (between consecutive frames) whose speed exceeds the joint's velocity limit.
pub fn count_velocity_violations(robot: &Robot, motion: &RobotMotion) -> usize {
    let v = robot.velocity_limits();
    let mut count = 0;
    for f in 1..motion.frames() {
        let dt = motion.timesteps_s[f] - motion.timesteps_s[f - 1];
        if dt <= 0.0 {
            continue;
        }
        let (a, b) = (motion.frame(f - 1), motion.frame(f));
        for d in 0..a.len() {
            if ((b[d] - a[d]) / dt).abs() > v[d] * (1.0 + 1e-9) {
                count += 1;
            }
        }
    }
    count
}

fn sensor_info(name: &str, description: &str) -> SensorInfo {
    SensorInfo {
        name: Some(name.to_owned()),
        version: Some("1.0".to_owned()),
        description: Some(description.to_owned()),
        ..SensorInfo::default()
    }
}

impl RobotMotion {
    /// An MMM 2.0 file with one robot motion named `name`: `Model path` = `model_path` (the robot
    /// file), a `ModelPose` sensor when the base floats, and a `Kinematic` sensor with the robot's
    /// joint names.
    pub fn to_motion_file(&self, name: &str, model_path: &str) -> MotionFile {
        let mut sensors = Vec::new();
        if let Some(base) = &self.base {
            sensors.push(Sensor::ModelPose(ModelPoseSensor {
                info: sensor_info("ModelPose", "robot base (retargeted)"),
                timesteps_s: self.timesteps_s.clone(),
                root_position_mm: base.iter().map(|p| p.root_position_mm).collect(),
                root_rotation_rpy_rad: base.iter().map(|p| p.root_rotation_rpy_rad).collect(),
                ..Default::default()
            }));
        }
        sensors.push(Sensor::Kinematic(KinematicSensor {
            info: sensor_info("Kinematic", "robot joints (retargeted)"),
            joints: self.joints.clone(),
            timesteps_s: self.timesteps_s.clone(),
            positions: self.positions.clone(),
            ..Default::default()
        }));
        MotionFile {
            format: mmm::Format::V2,
            motions: vec![Motion {
                name: name.to_owned(),
                type_attr: Some("robot".to_owned()),
                model: Some(ModelRef {
                    path: model_path.to_owned(),
                    ..ModelRef::default()
                }),
                sensors,
                ..Motion::default()
            }],
            ..MotionFile::default()
        }
    }

    /// The MMM 2.0 file `mmm retarget -o OUT.xml` writes for a motion retargeted from `human`
    /// onto `robot`: [`RobotMotion::to_motion_file`] named after the robot with its model path,
    /// and the human motion's `Events` sensor (same timesteps) after the robot's sensors.
    pub fn to_robot_motion_file(&self, robot: &Robot, human: &Motion) -> MotionFile {
        let mut file = self.to_motion_file(robot.name(), &robot.source().model_path());
        let events = human.events().map(|e| e.to_sensor());
        file.motions[0].sensors.extend(events);
        file
    }

    /// CSV: `time` (s); for a floating base `root_x, root_y, root_z` (m, MMM world) and its
    /// orientation as a unit quaternion `root_qw, root_qx, root_qy, root_qz` (MuJoCo's order);
    /// then one column per robot joint in the robot's DoF order (rad, or m for prismatic joints).
    pub fn write_joint_csv(&self, robot: &Robot, out: &mut dyn Write) -> std::io::Result<()> {
        write!(out, "time")?;
        if self.base.is_some() {
            write!(out, ",root_x,root_y,root_z,root_qw,root_qx,root_qy,root_qz")?;
        }
        for j in &self.joints {
            write!(out, ",{}", csv_field(j))?;
        }
        writeln!(out)?;
        let prismatic = robot.prismatic_dofs();
        for f in 0..self.frames() {
            write!(out, "{}", self.timesteps_s[f])?;
            if let Some(base) = &self.base {
                let pose = &base[f];
                let q = pose.transform().rotation;
                let q = nalgebra::UnitQuaternion::from_rotation_matrix(&q);
                let p = pose.root_position_mm.map(|v| v / 1000.0);
                write!(out, ",{},{},{}", p[0], p[1], p[2])?;
                write!(out, ",{},{},{},{}", q.w, q.i, q.j, q.k)?;
            }
            for (d, v) in self.frame(f).iter().enumerate() {
                let v = if prismatic.get(d).copied().unwrap_or(false) {
                    v / 1000.0
                } else {
                    *v
                };
                write!(out, ",{v}")?;
            }
            writeln!(out)?;
        }
        Ok(())
    }

    /// CSV: `time` (s), then one column per TCP pair with its error in mm.
    pub fn write_tcp_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        write!(out, "time")?;
        for t in &self.tcp_names {
            write!(out, ",{}_error_mm", csv_field(t))?;
        }
        writeln!(out)?;
        let k = self.tcp_names.len();
        for f in 0..self.frames() {
            write!(out, "{}", self.timesteps_s[f])?;
            for v in &self.tcp_error_mm[f * k..(f + 1) * k] {
                write!(out, ",{v}")?;
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

/// Quotes a name holding a comma or quote (ARMAR-III joint names hold spaces, which CSV allows).
fn csv_field(name: &str) -> String {
    if name.contains([',', '"', '\n']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_owned()
    }
}
