//! Retargeting an MMM human motion to a robot by maximising the MMM similarity, frame by frame.
//!
//! The objective of the MMM framework's robot transfer, per frame:
//!
//! ```text
//! J(q) = w_joint · (1/N) Σ_i w_i (q[robot_i] − (sign_i · scale_i · q_h[mmm_i] + offset_i))² / π²
//!      + w_tcp   · (1/M) Σ_k w_k ‖tcp_k(q) − target_k‖² / (2 · arm length)²
//! ```
//!
//! with `target_k` the human TCP (hand, foot) in the human root frame, relative to its anchor
//! (shoulder, hip) when the pair has one, rotated into the robot's axes and scaled to the robot
//! (`position_scale`, by default robot arm length / human arm length). J is minimised subject to
//! the robot's joint limits by [`mmm::solve::BoundedLm`] (projected LM with active-set freezing),
//! warm-started from the previous frame, keeping the best of three starts: the previous solution,
//! the mapped human angles (clamped) and the zero pose (clamped). A small pull towards the previous
//! frame (`temporal_weight`) regularises joints that neither term sees. Robot joints that no term
//! depends on are locked at 0 (clamped into their limits).
//!
//! Frames: MMM is z up, +y forward, +x right; URDF robots are z up, +x forward, +y left
//! (`robot_frame = "x_forward"`, the default); Simox robots such as ARMAR-III use MMM's axes
//! (`robot_frame = "mmm"`). The robot moves in the human's world: its floating base follows the
//! human root's path, scaled by `position_scale` about the world origin, with the same heading
//! (the robot's forward axis where the human's +y points), and it is placed on the floor z = 0 by
//! the [`GroundMode`] (default: per frame, the lowest foot in contact on the floor; see the sole
//! points of `ground.rs`).
//!
//! Foot contacts are detected on the human (`crate::contact`); a foot in contact is pinned to its
//! touch-down point (world) by a term of the per-frame problem, with a base offset and turn the
//! solver may move (see `contact.rs` in this module).

use std::time::Instant;

use nalgebra::{Matrix3, Vector3};

use mmm::kinematics::ModelPose;
use mmm::solve::{BoundedLm, Bounds, LmOptions, Prior};
use mmm::JointTrajectory;

use crate::contact::{FootContacts, GroundMode};
use crate::ground::Grounding;
use crate::profile::RootMode;

mod contact;
mod error;
mod frame;
mod motion;
mod setup;

pub use error::RetargetError;
use frame::{FrameProblem, BASE_OFFSET_PARAMS};
pub use motion::{retarget_motion, RetargetMotionError, Retargeted};
pub use setup::{Human, Retargeter, ASSUMED_HUMAN_HEIGHT_M, DEFAULT_CONTACT_WEIGHT};

pub use crate::robot_motion::{
    count_limit_violations, count_velocity_violations, RobotMotion, LIMIT_TOLERANCE,
};

impl Retargeter {
    /// Retargets a joint trajectory of the human model (names as in the MMM model; missing or NaN
    /// values count as 0).
    pub fn run(&self, motion: &JointTrajectory) -> Result<RobotMotion, RetargetError> {
        let frames = motion.frames();
        if frames == 0 {
            return Err(RetargetError::NoFrames);
        }
        let columns = self.human_columns(motion);
        let n = self.robot.dof_count();
        let contacts = self.detect_contacts(motion);
        let pinned = contacts.as_ref().filter(|_| self.contact_weight > 0.0);
        let nf = self.free.len();
        let params = nf
            + if pinned.is_some() {
                BASE_OFFSET_PARAMS
            } else {
                0
            };
        let mut problem = FrameProblem::new(self);
        problem.base_offset = pinned.is_some();
        let mut bounds = self.bounds_with_offset(params)?;
        let mut pins =
            contact::Pins::new(contacts.as_ref().map_or(0, |c| c.feet.len()), self.ground);
        let mut fk = self.robot.tree().workspace();
        let mut lm = BoundedLm::new(LmOptions {
            max_iterations: 60,
            gtol: 1e-8,
            xtol: 1e-8,
            ftol: 1e-9,
            ..LmOptions::default()
        })?;
        let mut human_q = vec![0.0; self.human.dof_count()];
        let mut previous = vec![0.0; params];
        bounds.project(&mut previous);
        let mut prior_weights = vec![self.profile.temporal_weight; params];
        if pinned.is_some() {
            prior_weights[nf..nf + 3].fill(contact::OFFSET_PRIOR_WEIGHT);
            prior_weights[nf + 3] = contact::TURN_PRIOR_WEIGHT;
        }
        let mut out = RobotMotion {
            joints: self.robot.joint_names().map(str::to_owned).collect(),
            timesteps_s: motion.timesteps_s.clone(),
            positions: Vec::with_capacity(frames * n),
            base: (self.profile.root == RootMode::Floating).then(|| Vec::with_capacity(frames)),
            tcp_error_mm: Vec::with_capacity(frames * self.tcps.len()),
            tcp_names: self.tcps.iter().map(|t| t.name.clone()).collect(),
            joint_term: Vec::with_capacity(frames),
            solve_time_s: 0.0,
            contacts: contacts.clone(),
        };
        let mut candidate = vec![0.0; params];
        let mut best = vec![0.0; params];
        let start = Instant::now();
        for f in 0..frames {
            human_frame(&columns, motion.frame(f), &mut human_q);
            problem.set_targets(self, &human_q);
            let base = self.base_pose(motion, f);
            if let Some(c) = pinned {
                pins.release(c, f);
                problem.set_pins(&base, &pins.active(c));
                for a in 0..BASE_OFFSET_PARAMS {
                    let v = previous[nf + a];
                    let step = if a < 3 {
                        contact::OFFSET_STEP_MM
                    } else {
                        contact::TURN_STEP_RAD
                    };
                    bounds.set(nf + a, v - step, v + step)?;
                }
            }
            let prior = Prior::per_parameter(&previous, &prior_weights);
            let mut best_cost = f64::INFINITY;
            let full_restart = f % RESTART_EVERY == 0;
            for s in [Start::Previous, Start::Mapped, Start::Zero] {
                self.start_point(s, &previous, &problem.joint_targets, &mut candidate);
                bounds.project(&mut candidate);
                // Between full restarts, another start is solved only if it already begins below
                // the warm start's optimum (cheap: one FK); otherwise it cannot be expected to win.
                let screened_out = !full_restart
                    && best_cost.is_finite()
                    && problem.cost(&candidate, &prior) >= best_cost;
                if screened_out {
                    continue;
                }
                let report = lm.solve_with_prior(&mut problem, &bounds, &prior, &mut candidate)?;
                if report.cost < best_cost {
                    best_cost = report.cost;
                    best.copy_from_slice(&candidate);
                }
            }
            let q = problem.full_q(&best).to_vec();
            if let Some(c) = pinned {
                self.place_pins(c, f, &base, &q, &mut best[nf..], &mut pins, &mut fk);
            }
            previous.copy_from_slice(&best);
            out.positions.extend_from_slice(&q);
            problem.record(self, &q, &mut out);
            if let Some(poses) = out.base.as_mut() {
                poses.push(offset_pose(&base, &best[nf..]));
            }
        }
        out.solve_time_s = start.elapsed().as_secs_f64();
        self.ground(motion, &mut out);
        Ok(out)
    }

    /// The solver's bounds for `params` parameters: the joints', then (for the base offset)
    /// unbounded until each frame sets its box.
    fn bounds_with_offset(&self, params: usize) -> Result<Bounds, RetargetError> {
        let mut lo = self.bounds.lo().to_vec();
        let mut hi = self.bounds.hi().to_vec();
        lo.resize(params, f64::NEG_INFINITY);
        hi.resize(params, f64::INFINITY);
        Ok(Bounds::new(lo, hi)?)
    }

    /// After frame `f` is solved: while no foot is pinned, puts a foot in contact on the floor
    /// (`per-contact`: through the vertical base offset); then pins the feet whose contact starts.
    #[allow(clippy::too_many_arguments)]
    fn place_pins(
        &self,
        contacts: &FootContacts,
        f: usize,
        base: &ModelPose,
        q: &[f64],
        offset: &mut [f64],
        pins: &mut contact::Pins,
        fk: &mut mmm::kinematics::FkWorkspace,
    ) {
        let pose = offset_pose(base, offset);
        let mut soles = contact::soles_world(self, contacts, &pose, q, fk);
        if self.ground == GroundMode::PerContact && !pins.any() {
            if let Some(lift) = contact::stance_lift_mm(contacts, f, &soles) {
                offset[2] += lift;
                soles.iter_mut().for_each(|p| p.z += lift);
            }
        }
        pins.catch(contacts, f, &soles);
    }

    /// Places the motion on the floor by the ground mode: `per-contact` per frame (the lowest
    /// sole in contact on z = 0, or without contact the lowest sole as high above the floor as
    /// the human's, scaled: the sole points of `ground.rs`), `lowest` by one shift (the lowest
    /// sole over the contact frames, or over all frames without contacts, on z = 0), `keep` not.
    fn ground(&self, motion: &JointTrajectory, out: &mut RobotMotion) {
        let (Some(grounding), Some(_)) = (&self.grounding, out.base.as_ref()) else {
            return;
        };
        let lifts: Vec<f64> = match self.ground {
            GroundMode::Keep => return,
            GroundMode::Lowest => {
                let shift = self.lowest_shift_mm(grounding, out);
                vec![shift; out.frames()]
            }
            GroundMode::PerContact => self.per_frame_lifts_mm(grounding, motion, out),
        };
        if let Some(base) = out.base.as_mut() {
            for (pose, lift) in base.iter_mut().zip(lifts) {
                pose.root_position_mm[2] += lift;
            }
        }
    }

    /// The shift of `lowest`: minus the lowest sole over the contact frames (all frames without
    /// contacts), mm.
    fn lowest_shift_mm(&self, grounding: &Grounding, out: &RobotMotion) -> f64 {
        let mut ws = self.robot.tree().workspace();
        let mut lowest = f64::INFINITY;
        let base = out.base.as_deref().unwrap_or_default();
        for (f, pose) in base.iter().enumerate() {
            self.robot
                .tree()
                .forward_points(pose, out.frame(f), &mut ws);
            for (k, (_, _, sole)) in grounding.feet().enumerate() {
                let in_contact = out
                    .contacts
                    .as_ref()
                    .is_none_or(|c| c.feet.get(k).is_some_and(|foot| foot.stance[f]));
                if in_contact {
                    lowest = lowest.min(ws.point_world_mm(sole).z);
                }
            }
        }
        if lowest.is_finite() {
            -lowest
        } else {
            0.0
        }
    }

    /// The lifts of `per-contact`, per frame, mm.
    fn per_frame_lifts_mm(
        &self,
        grounding: &Grounding,
        motion: &JointTrajectory,
        out: &RobotMotion,
    ) -> Vec<f64> {
        let columns = self.human_columns(motion);
        let robot = self.robot.tree();
        let mut ws = (self.human.workspace(), robot.workspace());
        let mut human_q = vec![0.0; self.human.dof_count()];
        let base = out.base.as_deref().unwrap_or_default();
        let mut lifts = Vec::with_capacity(base.len());
        for (f, pose) in base.iter().enumerate().take(motion.frames()) {
            let q = out.frame(f);
            let stance = out.contacts.as_ref().and_then(|c| {
                let soles = contact::soles_world(self, c, pose, q, &mut ws.1);
                contact::stance_lift_mm(c, f, &soles)
            });
            let lift = stance.unwrap_or_else(|| {
                human_frame(&columns, motion.frame(f), &mut human_q);
                grounding.lift_mm(
                    &self.human,
                    &human_root(motion, f),
                    &human_q,
                    robot,
                    pose,
                    q,
                    self.position_scale,
                    &mut ws,
                )
            });
            lifts.push(lift);
        }
        lifts
    }

    /// Retargets a joint trajectory as `mmm retarget` does: [`Retargeter::run`], then with
    /// `smooth` the trajectory QP of [`crate::smooth::smooth`] (the profile's `smooth_weight`)
    /// and [`Retargeter::rescore`], so that the TCP errors and joint terms are those of the
    /// smoothed motion.
    ///
    /// ```
    /// use mmm_robots::retarget::{Human, Retargeter};
    /// use mmm_robots::{load_robot, MimicMode};
    ///
    /// let robot = load_robot("g1", MimicMode::Enforce)?;
    /// let profile = mmm_robots::models::shipped("g1").expect("shipped").load_profile()?;
    /// let retargeter = Retargeter::new(&robot, &Human::reference(1.75), &profile)?;
    /// let standing = mmm::JointTrajectory {
    ///     joints: vec!["LKx_joint".into()],
    ///     timesteps_s: vec![0.0, 0.01, 0.02],
    ///     values: vec![0.1, 0.2, 0.3],
    ///     ..Default::default()
    /// };
    /// let result = retargeter.retarget(&standing, true)?;
    /// assert_eq!(result.frames(), 3);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn retarget(
        &self,
        motion: &JointTrajectory,
        smooth: bool,
    ) -> Result<RobotMotion, RetargetError> {
        let mut result = self.run(motion)?;
        if smooth {
            result = crate::smooth::smooth(self.robot(), &result, self.profile.smooth_weight)?;
            self.rescore(motion, &mut result);
        }
        Ok(result)
    }

    /// Recomputes the TCP errors and joint terms of `result` (e.g. after [`crate::smooth`]) against
    /// the human motion it was retargeted from.
    pub fn rescore(&self, motion: &JointTrajectory, result: &mut RobotMotion) {
        let columns = self.human_columns(motion);
        let mut problem = FrameProblem::new(self);
        let mut human_q = vec![0.0; self.human.dof_count()];
        result.tcp_error_mm.clear();
        result.joint_term.clear();
        let frames = result.frames().min(motion.frames());
        for f in 0..frames {
            human_frame(&columns, motion.frame(f), &mut human_q);
            problem.set_targets(self, &human_q);
            let q = result.frame(f).to_vec();
            problem.record(self, &q, result);
        }
        self.ground(motion, result);
    }

    fn human_columns(&self, motion: &JointTrajectory) -> Vec<Option<usize>> {
        motion
            .joints
            .iter()
            .map(|j| self.human.joint_index(j))
            .collect()
    }

    /// A start point of the solve; the base offset (past the joints) always starts from the
    /// previous frame's. The caller projects it into the frame's bounds.
    fn start_point(&self, start: Start, previous: &[f64], targets: &[f64], x: &mut [f64]) {
        x.copy_from_slice(previous);
        match start {
            Start::Previous => {}
            Start::Zero => x[..self.free.len()].iter_mut().for_each(|v| *v = 0.0),
            Start::Mapped => {
                for (pair, t) in self.pairs.iter().zip(targets) {
                    x[pair.param] = *t;
                }
            }
        }
    }

    /// The floating base at frame `f` in the MMM world: the human root position scaled (height
    /// by base height / hip height when the profile gives `base_height_m`; [`Self::ground`] then
    /// puts the feet on the floor), the human root orientation turned so that the robot's forward
    /// axis points where the human's does.
    fn base_pose(&self, motion: &JointTrajectory, f: usize) -> ModelPose {
        let human = human_root(motion, f);
        let position = human.root_position_mm;
        let mut p = Vector3::from(position) * self.position_scale;
        if let Some(h) = self.profile.base_height_m {
            p.z = position[2] * h * 1000.0 / self.human_hip_height_mm;
        }
        // Robot axes → MMM axes, then the human root's orientation in the world.
        let r = mmm::kinematics::rpy_matrix(human.root_rotation_rpy_rad) * self.align.transpose();
        ModelPose::new([p.x, p.y, p.z], matrix_rpy(&r))
    }
}

/// `base` moved by the offset `offset` (world x, y, z in mm, then a turn about the vertical in
/// rad; empty: none).
fn offset_pose(base: &ModelPose, offset: &[f64]) -> ModelPose {
    let mut pose = *base;
    for (p, o) in pose.root_position_mm.iter_mut().zip(offset) {
        *p += o;
    }
    if let Some(&turn) = offset.get(3) {
        let r = mmm::kinematics::rpy_matrix(base.root_rotation_rpy_rad);
        let turned = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), turn).matrix() * r;
        pose.root_rotation_rpy_rad = matrix_rpy(&turned);
    }
    pose
}

/// The human root pose at frame `f` (mm, rpy rad); missing or NaN values are 0.
fn human_root(motion: &JointTrajectory, f: usize) -> ModelPose {
    let finite = |v: Option<[f64; 3]>| v.filter(|v| v.iter().all(|c| c.is_finite()));
    let position = finite(motion.root_position_mm.as_ref().map(|p| p[f]));
    let rpy = finite(motion.root_rotation_rpy_rad.as_ref().map(|r| r[f]));
    ModelPose::new(position.unwrap_or([0.0; 3]), rpy.unwrap_or([0.0; 3]))
}

/// The human joint vector of one motion frame (`columns`: the model DoF of each motion column);
/// missing and NaN values are 0.
fn human_frame(columns: &[Option<usize>], values: &[f64], human_q: &mut [f64]) {
    human_q.iter_mut().for_each(|v| *v = 0.0);
    for (c, value) in columns.iter().zip(values) {
        if let (Some(d), true) = (c, value.is_finite()) {
            human_q[*d] = *value;
        }
    }
}

/// Roll, pitch, yaw of `R = Rz·Ry·Rx`.
pub fn matrix_rpy(r: &Matrix3<f64>) -> [f64; 3] {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    [roll, pitch, yaw]
}

/// Every this many frames all three starts are solved, whatever the screening says.
pub const RESTART_EVERY: usize = 10;

#[derive(Debug, Clone, Copy)]
enum Start {
    Previous,
    Mapped,
    Zero,
}

/// The human motion of a file: the first whose kind is human (the reference model or a scaled
/// model), as the CLI picks it when no `--motion` is given.
pub fn human_motion(file: &mmm::MotionFile) -> Option<&mmm::Motion> {
    file.motions
        .iter()
        .find(|m| m.kind() == mmm::MotionKind::Human)
}
