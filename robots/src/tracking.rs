//! Robot motions as the arrays RL motion-tracking trainers load (BeyondMimic, mjlab): per frame
//! the floating base, the joints, and every body's world pose and velocity by our FK, at a chosen
//! rate; and the way back, such arrays as an MMM robot motion.
//!
//! Units and frames: the MMM world (z up), metres, rad, quaternions w x y z; joint values in the
//! robot's DoF order (MuJoCo's qpos order for MJCF, the model order for URDF), rad, or m for
//! prismatic joints. Bodies are [`Robot::body_links`]: MuJoCo's body order without `world`, or the
//! URDF links in file order.
//!
//! Resampling (`fps`): joint values and the base position are interpolated linearly, the base
//! orientation by slerp, between the two motion frames around each output time; body poses are
//! FK of the resampled frames. Velocities are finite differences at the output rate: central
//! inside (`(x[k+1] − x[k−1]) / 2dt`; angular: the rotation vector of `q[k+1]·q[k−1]⁻¹` over
//! 2dt, world frame), one-sided at the first and last frame, as `torch.gradient` in BeyondMimic's
//! `csv_to_npz.py`. Body quaternions are kept on one hemisphere over time (w ≥ 0 in frame 0).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use mmm::kinematics::{ModelPose, RigidTransform};
use mmm::{Motion, MotionFile, Warning, WarningKind};
use mmm_converters::npz::MotionNpz;

use crate::robot_motion::RobotMotion;
use crate::{LinkTrajectories, Robot};

/// A robot's base and joints on a time base: what resampling and FK start from.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotFrames {
    /// Time of each frame, s.
    pub times_s: Vec<f64>,
    /// Per frame: the root link's world pose, translation in m.
    pub base: Vec<Isometry3<f64>>,
    /// frames × DoF: joint values in the tree's units (rad, mm for prismatic joints).
    pub q: Vec<f64>,
}

/// Why a robot motion gives no tracking arrays.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackingError {
    /// The motion has no frame.
    #[error("motion '{0}' has no frames")]
    NoFrames(String),
    /// The rate asked for is no positive finite number.
    #[error("{0} frames per second is no rate")]
    BadRate(f64),
    /// Arrays of different lengths (frames × joints).
    #[error("{0}")]
    Shape(String),
}

impl RobotFrames {
    /// The frames of a robot motion (its `ModelPose` and `Kinematic` sensors, missing samples
    /// held), with the warnings of [`LinkTrajectories::of`].
    pub fn of_motion(robot: &Robot, motion: &Motion) -> (RobotFrames, Vec<Warning>) {
        let (links, warnings) = LinkTrajectories::of(robot, motion);
        let count = links.links.len();
        let root = links.parents.iter().position(Option::is_none).unwrap_or(0);
        let base = (0..links.frames())
            .map(|f| isometry_m(&links.world[f * count + root]))
            .collect();
        let frames = RobotFrames {
            times_s: links.times_s,
            base,
            q: links.positions,
        };
        (frames, warnings)
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.times_s.len()
    }

    /// The motion's own rate, (frames − 1) / duration; `None` for fewer than two frames or no
    /// duration.
    pub fn rate_hz(&self) -> Option<f64> {
        let (first, last) = (self.times_s.first()?, self.times_s.last()?);
        let duration = last - first;
        (self.frames() > 1 && duration > 0.0).then(|| (self.frames() - 1) as f64 / duration)
    }

    /// Whether the frames are evenly spaced (within 1 µs).
    pub fn is_uniform(&self) -> bool {
        let Some(rate) = self.rate_hz() else {
            return true;
        };
        let t0 = self.times_s[0];
        self.times_s
            .iter()
            .enumerate()
            .all(|(k, t)| (t - t0 - k as f64 / rate).abs() < 1e-6)
    }

    /// The frames at `fps` from the first frame's time to the last's: joints and base position
    /// linear, base orientation slerp.
    pub fn resample(&self, fps: f64) -> RobotFrames {
        let dofs = self.q.len() / self.frames().max(1);
        let t0 = self.times_s.first().copied().unwrap_or(0.0);
        let duration = self.times_s.last().copied().unwrap_or(0.0) - t0;
        let count = (duration * fps + 1e-6).floor() as usize + 1;
        let mut out = RobotFrames {
            times_s: Vec::with_capacity(count),
            base: Vec::with_capacity(count),
            q: Vec::with_capacity(count * dofs),
        };
        for k in 0..count {
            let t = t0 + k as f64 / fps;
            let (i, j, blend) = self.bracket(t);
            out.times_s.push(t);
            out.base
                .push(interpolate(&self.base[i], &self.base[j], blend));
            let (a, b) = (
                &self.q[i * dofs..(i + 1) * dofs],
                &self.q[j * dofs..(j + 1) * dofs],
            );
            out.q
                .extend(a.iter().zip(b).map(|(x, y)| x + (y - x) * blend));
        }
        out
    }

    /// The frames before and after `t`, and where `t` lies between them (0..1).
    fn bracket(&self, t: f64) -> (usize, usize, f64) {
        let n = self.frames();
        let after = self.times_s.partition_point(|&s| s <= t).min(n - 1);
        let before = after.saturating_sub(1);
        let span = self.times_s[after] - self.times_s[before];
        if after == before || span <= 0.0 || t >= self.times_s[after] {
            return (after, after, 0.0);
        }
        (
            before,
            after,
            ((t - self.times_s[before]) / span).clamp(0.0, 1.0),
        )
    }
}

fn isometry_m(world_mm: &RigidTransform) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(world_mm.translation.vector / 1000.0),
        UnitQuaternion::from_rotation_matrix(&world_mm.rotation),
    )
}

fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, blend: f64) -> Isometry3<f64> {
    let p = a.translation.vector.lerp(&b.translation.vector, blend);
    Isometry3::from_parts(
        Translation3::from(p),
        slerp(&a.rotation, &b.rotation, blend),
    )
}

/// Slerp along the shorter arc.
fn slerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, blend: f64) -> UnitQuaternion<f64> {
    let relative = a.inverse() * b;
    a * relative.powf(blend)
}

/// The arrays of a motion `.npz` (f64, before the file's float32).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingMotion {
    /// Frames per second.
    pub fps: f64,
    /// Joint names, DoF order.
    pub joints: Vec<String>,
    /// Body names ([`Robot::body_links`]).
    pub bodies: Vec<String>,
    /// frames × joints: rad (m for prismatic joints).
    pub joint_pos: Vec<f64>,
    /// frames × joints: rad/s (m/s).
    pub joint_vel: Vec<f64>,
    /// frames × bodies: body origins, world frame, m.
    pub body_pos_m: Vec<Vector3<f64>>,
    /// frames × bodies: body orientations, world frame.
    pub body_quat: Vec<UnitQuaternion<f64>>,
    /// frames × bodies: body origin velocities, world frame, m/s.
    pub body_lin_vel_m_s: Vec<Vector3<f64>>,
    /// frames × bodies: angular velocities, world frame, rad/s.
    pub body_ang_vel_rad_s: Vec<Vector3<f64>>,
}

impl TrackingMotion {
    /// The arrays as the `.npz` file holds them (float32, quaternions w x y z), for
    /// [`mmm_converters::npz::write`].
    pub fn to_npz(&self) -> MotionNpz {
        let f32s = |v: &[f64]| v.iter().map(|&x| x as f32).collect();
        let flat3 =
            |v: &[Vector3<f64>]| v.iter().flat_map(|p| p.iter().map(|&x| x as f32)).collect();
        MotionNpz {
            fps: self.fps,
            joint_names: self.joints.clone(),
            body_names: self.bodies.clone(),
            frames: self.frames(),
            joints: self.joints.len(),
            bodies: self.bodies.len(),
            joint_pos: f32s(&self.joint_pos),
            joint_vel: f32s(&self.joint_vel),
            body_pos_w: flat3(&self.body_pos_m),
            body_quat_w: self
                .body_quat
                .iter()
                .flat_map(|q| [q.w, q.i, q.j, q.k].map(|x| x as f32))
                .collect(),
            body_lin_vel_w: flat3(&self.body_lin_vel_m_s),
            body_ang_vel_w: flat3(&self.body_ang_vel_rad_s),
        }
    }

    /// A robot motion at `fps` (default: its own rate; a single frame: 30 fps, with a `Guessed`
    /// warning; uneven timesteps are resampled at their mean rate with a `ValueClamped` one).
    ///
    /// # Errors
    /// When the motion has no frame or `fps` is no positive finite number.
    pub fn of_motion(
        robot: &Robot,
        motion: &Motion,
        fps: Option<f64>,
    ) -> Result<(TrackingMotion, Vec<Warning>), TrackingError> {
        let (frames, mut warnings) = RobotFrames::of_motion(robot, motion);
        if frames.frames() == 0 {
            return Err(TrackingError::NoFrames(motion.name.clone()));
        }
        let fps = match (fps, frames.rate_hz()) {
            (Some(fps), _) => fps,
            (None, Some(rate)) => {
                if !frames.is_uniform() {
                    warnings.push(Warning::new(
                        WarningKind::ValueClamped,
                        format!(
                            "motion '{}': uneven timesteps, resampled at their mean rate {rate} fps",
                            motion.name
                        ),
                    ));
                }
                rate
            }
            (None, None) => {
                warnings.push(Warning::new(
                    WarningKind::Guessed,
                    format!(
                        "motion '{}': one frame, no rate; assuming 30 fps",
                        motion.name
                    ),
                ));
                30.0
            }
        };
        if !(fps.is_finite() && fps > 0.0) {
            return Err(TrackingError::BadRate(fps));
        }
        Ok((
            TrackingMotion::of_frames(robot, &frames.resample(fps), fps),
            warnings,
        ))
    }

    /// FK of evenly spaced frames at `fps`, with finite-difference velocities.
    pub fn of_frames(robot: &Robot, frames: &RobotFrames, fps: f64) -> TrackingMotion {
        let prismatic = robot.prismatic_dofs();
        let dofs = prismatic.len();
        let bodies = robot.body_links();
        let mut ws = robot.tree().workspace();
        let mut body_pos_m = Vec::with_capacity(frames.frames() * bodies.len());
        let mut body_quat = Vec::with_capacity(frames.frames() * bodies.len());
        for (f, base) in frames.base.iter().enumerate() {
            let base_mm = RigidTransform::from_parts(
                Translation3::from(base.translation.vector * 1000.0),
                base.rotation.to_rotation_matrix(),
            );
            robot
                .tree()
                .forward_from(&base_mm, &frames.q[f * dofs..(f + 1) * dofs], &mut ws);
            for &(_, node) in bodies {
                let pose = isometry_m(ws.node_world(node));
                body_pos_m.push(pose.translation.vector);
                body_quat.push(pose.rotation);
            }
        }
        keep_hemisphere(&mut body_quat, bodies.len());
        let joint_pos: Vec<f64> = frames
            .q
            .iter()
            .enumerate()
            .map(|(i, v)| if prismatic[i % dofs] { v / 1000.0 } else { *v })
            .collect();
        let dt = 1.0 / fps;
        TrackingMotion {
            fps,
            joints: robot.joint_names().map(str::to_owned).collect(),
            bodies: bodies.iter().map(|(n, _)| n.clone()).collect(),
            joint_vel: differences(&joint_pos, dofs, dt, |a, b| b - a),
            body_lin_vel_m_s: differences(&body_pos_m, bodies.len(), dt, |a, b| b - a),
            body_ang_vel_rad_s: differences(&body_quat, bodies.len(), dt, |a, b| {
                (b * a.inverse()).scaled_axis()
            }),
            joint_pos,
            body_pos_m,
            body_quat,
        }
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.joint_pos.len() / self.joints.len().max(1)
    }
}

/// Flips quaternions so that each of the `per_frame` sequences (frames × `per_frame`) stays on one
/// hemisphere, w ≥ 0 at the start: q and −q are one rotation, but interpolation and
/// differences of a sequence that jumps between them are not.
pub fn keep_hemisphere(quats: &mut [UnitQuaternion<f64>], per_frame: usize) {
    for b in 0..per_frame {
        let mut previous: Option<UnitQuaternion<f64>> = None;
        for q in quats.iter_mut().skip(b).step_by(per_frame.max(1)) {
            let flip = match previous {
                None => q.w < 0.0,
                Some(p) => p.coords.dot(&q.coords) < 0.0,
            };
            if flip {
                *q = UnitQuaternion::new_unchecked(-q.into_inner());
            }
            previous = Some(*q);
        }
    }
}

/// Finite differences per channel of frames × `per_frame` values: `delta(a, b)` is the change
/// from `a` to `b`, divided by its time span (central inside, one-sided at the ends).
fn differences<T, D>(values: &[T], per_frame: usize, dt: f64, delta: impl Fn(&T, &T) -> D) -> Vec<D>
where
    D: std::ops::Div<f64, Output = D> + Default,
{
    let frames = values.len() / per_frame.max(1);
    let mut out = Vec::with_capacity(values.len());
    for f in 0..frames {
        let (before, after) = (f.saturating_sub(1), (f + 1).min(frames - 1));
        let span = (after - before) as f64 * dt;
        for c in 0..per_frame {
            if span == 0.0 {
                out.push(D::default());
            } else {
                let d = delta(
                    &values[before * per_frame + c],
                    &values[after * per_frame + c],
                );
                out.push(d / span);
            }
        }
    }
    out
}

/// Evenly spaced frames as an MMM robot motion file ([`RobotMotion::to_motion_file`], named after
/// the robot, its model path): times `k / fps`, the base from `base` (m), joints in DoF order
/// (rad, m for prismatic joints).
///
/// # Errors
/// When `joint_pos` is not frames × DoF, or `fps` is no rate.
pub fn robot_motion_file(
    robot: &Robot,
    fps: f64,
    base: &[Isometry3<f64>],
    joint_pos: &[f64],
) -> Result<MotionFile, TrackingError> {
    if !(fps.is_finite() && fps > 0.0) {
        return Err(TrackingError::BadRate(fps));
    }
    let prismatic = robot.prismatic_dofs();
    let dofs = prismatic.len();
    if joint_pos.len() != base.len() * dofs {
        return Err(TrackingError::Shape(format!(
            "{} joint values for {} frames of {dofs} joints",
            joint_pos.len(),
            base.len()
        )));
    }
    let pose = |b: &Isometry3<f64>| {
        let (roll, pitch, yaw) = b.rotation.euler_angles();
        let p = b.translation.vector * 1000.0;
        ModelPose::new([p.x, p.y, p.z], [roll, pitch, yaw])
    };
    let motion = RobotMotion {
        joints: robot.joint_names().map(str::to_owned).collect(),
        timesteps_s: (0..base.len()).map(|k| k as f64 / fps).collect(),
        positions: joint_pos
            .iter()
            .enumerate()
            .map(|(i, v)| if prismatic[i % dofs] { v * 1000.0 } else { *v })
            .collect(),
        base: Some(base.iter().map(pose).collect()),
        tcp_error_mm: Vec::new(),
        tcp_names: Vec::new(),
        joint_term: Vec::new(),
        solve_time_s: 0.0,
        contacts: None,
    };
    Ok(motion.to_motion_file(robot.name(), &robot.source().model_path()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::{load_robot, MimicMode};

    fn walk(robot: &Robot, frames: usize, rate: f64) -> Motion {
        let base: Vec<Isometry3<f64>> = (0..frames)
            .map(|k| {
                let t = k as f64 / rate;
                Isometry3::from_parts(
                    Translation3::new(0.5 * t, 0.0, 0.79),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, 0.3 * t),
                )
            })
            .collect();
        let dofs = robot.dof_count();
        let knee = robot
            .joint_names()
            .position(|j| j == "left_knee_joint")
            .unwrap();
        let q: Vec<f64> = (0..frames * dofs)
            .map(|i| {
                if i % dofs == knee {
                    0.01 * (i / dofs) as f64
                } else {
                    0.0
                }
            })
            .collect();
        let file = robot_motion_file(robot, rate, &base, &q).unwrap();
        file.motions.into_iter().next().unwrap()
    }

    #[test]
    fn the_arrays_follow_the_motion_and_read_back() {
        let g1 = load_robot("g1_mjcf", MimicMode::Enforce).unwrap();
        let motion = walk(&g1, 31, 30.0);
        let (t, warnings) = TrackingMotion::of_motion(&g1, &motion, None).unwrap();
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!((t.frames(), t.fps), (31, 30.0));
        assert_eq!(
            t.bodies.len(),
            30,
            "the G1's bodies without world and sites"
        );
        assert_eq!(t.bodies[0], "pelvis");
        // Body 0 is the base: 0.5 m/s along x, turning at 0.3 rad/s about z.
        let b = t.bodies.len();
        let mid = 15 * b;
        assert!((t.body_pos_m[mid] - Vector3::new(0.25, 0.0, 0.79)).norm() < 1e-9);
        assert!((t.body_lin_vel_m_s[mid] - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-9);
        assert!((t.body_ang_vel_rad_s[mid] - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-9);
        let knee = t
            .joints
            .iter()
            .position(|j| j == "left_knee_joint")
            .unwrap();
        assert!((t.joint_vel[15 * t.joints.len() + knee] - 0.3).abs() < 1e-9);
    }

    #[test]
    fn resampling_interpolates_between_frames() {
        let g1 = load_robot("g1", MimicMode::Enforce).unwrap();
        let motion = walk(&g1, 31, 30.0);
        let (t, _) = TrackingMotion::of_motion(&g1, &motion, Some(50.0)).unwrap();
        assert_eq!(t.frames(), 51);
        let b = t.bodies.len();
        // 0.5 s in: 0.25 m along x; the yaw 0.15 rad (slerp about one axis is linear in angle).
        assert!((t.body_pos_m[25 * b] - Vector3::new(0.25, 0.0, 0.79)).norm() < 1e-9);
        assert!((t.body_quat[25 * b].angle() - 0.15).abs() < 1e-9);
        assert!(matches!(
            TrackingMotion::of_motion(&g1, &motion, Some(0.0)),
            Err(TrackingError::BadRate(_))
        ));
    }

    #[test]
    fn a_motion_file_of_the_arrays_gives_them_back() {
        let g1 = load_robot("g1", MimicMode::Enforce).unwrap();
        let motion = walk(&g1, 5, 30.0);
        let (frames, _) = RobotFrames::of_motion(&g1, &motion);
        assert!(frames.is_uniform());
        let file = robot_motion_file(&g1, 30.0, &frames.base, &frames.q).unwrap();
        let (again, _) = RobotFrames::of_motion(&g1, &file.motions[0]);
        for (a, b) in frames.base.iter().zip(&again.base) {
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
        }
        assert_eq!(frames.q, again.q);
    }
}
