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
//! (the robot's forward axis where the human's +y points), and its base height is set per frame
//! so that its lowest sole is as high above the floor z = 0 as the human's (scaled; see
//! the sole points of `ground.rs`).

use std::time::Instant;

use nalgebra::{DMatrix, Matrix3, Vector3};

use mmm::kinematics::{AttachedPoint, FkWorkspace, KinematicTree, ModelPose};
use mmm::solve::{BoundedLm, Bounds, LeastSquares, LmOptions, Prior, SolveError};
use mmm::JointTrajectory;

use crate::ground::{FootTcp, Grounding};
use crate::profile::{Profile, RootMode, Scale};
use crate::robot::Robot;

/// Why a retargeting could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RetargetError {
    #[error("profile: {0}")]
    Profile(String),
    #[error("the motion has no frames")]
    NoFrames,
    #[error("solver: {0}")]
    Solve(#[from] SolveError),
    #[error("attaching TCP points: {0}")]
    Tree(#[from] mmm::kinematics::TreeError),
    /// The trajectory QP of [`Retargeter::retarget`] with smoothing failed.
    #[error(transparent)]
    Smooth(#[from] crate::smooth::SmoothError),
}

/// A retargeted motion and its quality figures.
#[derive(Debug, Clone)]
pub struct RobotMotion {
    /// Robot joint names, DoF order.
    pub joints: Vec<String>,
    pub timesteps_s: Vec<f64>,
    /// frames × joints, rad (mm for prismatic joints).
    pub positions: Vec<f64>,
    /// The floating base per frame (mm, rpy rad) in the MMM world (the human motion's); `None`
    /// for a fixed root.
    pub base: Option<Vec<ModelPose>>,
    /// frames × TCP pairs: distance between robot TCP and scaled human target, mm.
    pub tcp_error_mm: Vec<f64>,
    pub tcp_names: Vec<String>,
    /// Per frame: the joint term (mean squared joint difference / π², unweighted).
    pub joint_term: Vec<f64>,
    /// Wall time of the per-frame optimisation, s.
    pub solve_time_s: f64,
}

impl RobotMotion {
    pub fn frames(&self) -> usize {
        self.timesteps_s.len()
    }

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

/// A resolved joint pair.
#[derive(Debug, Clone, Copy)]
struct JointPair {
    /// Human DoF index.
    human: usize,
    /// Robot DoF index.
    robot: usize,
    /// Index among the optimised parameters (the free DoFs).
    param: usize,
    sign: f64,
    scale: f64,
    offset: f64,
    weight: f64,
}

/// A resolved TCP pair: point indices in the human and robot trees.
#[derive(Debug, Clone)]
struct TcpPoints {
    name: String,
    human: usize,
    human_anchor: Option<usize>,
    robot: usize,
    robot_anchor: Option<usize>,
    weight: f64,
    /// Robot/human scale of this pair's vector (per limb, or the global position scale).
    scale: f64,
}

/// The MMM human as the source of a retargeting: the scaled reference model with the TCP points.
#[derive(Debug, Clone)]
pub struct Human {
    pub tree: KinematicTree,
    pub height_m: f64,
}

impl Human {
    /// The reference model scaled to a subject of `height_m` (mass is irrelevant here).
    pub fn reference(height_m: f64) -> Human {
        Human {
            tree: mmm::model::scaled_reference_model(height_m, 1.0),
            height_m,
        }
    }
}

/// A prepared retargeting of one human model onto one robot with one profile.
#[derive(Debug)]
pub struct Retargeter {
    robot: Robot,
    human: KinematicTree,
    pairs: Vec<JointPair>,
    tcps: Vec<TcpPoints>,
    /// MMM axes → robot axes.
    align: Matrix3<f64>,
    position_scale: f64,
    arm_length_mm: f64,
    /// Bounds of the optimised parameters (the free DoFs, in order).
    bounds: Bounds,
    profile: Profile,
    human_hip_height_mm: f64,
    /// Robot DoFs that some term depends on: the optimised parameters, ascending.
    free: Vec<usize>,
    /// A full joint vector with every locked DoF at its rest value (0 clamped into its limits).
    rest_q: Vec<f64>,
    /// Sole points of the feet, when the robot has a floating base and feet.
    grounding: Option<Grounding>,
}

fn profile_error(message: String) -> RetargetError {
    RetargetError::Profile(message)
}

/// `x_forward` (URDF: +x forward, +y left) or `mmm` (+x right, +y forward).
fn alignment(robot_frame: &str) -> Result<Matrix3<f64>, RetargetError> {
    match robot_frame {
        // robot x = MMM y (forward), robot y = −MMM x (left), z up in both.
        "x_forward" => Ok(Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0)),
        "mmm" => Ok(Matrix3::identity()),
        other => Err(profile_error(format!(
            "robot_frame = {other:?}: expected \"x_forward\" or \"mmm\""
        ))),
    }
}

/// A point on a named node or marker of `tree`, with an extra offset (mm, node frame).
fn point_on(
    tree: &KinematicTree,
    name: &str,
    offset_mm: Vector3<f64>,
    label: &str,
) -> Option<AttachedPoint> {
    if let Some(node) = tree.node_index(name) {
        return Some(AttachedPoint {
            name: label.to_owned(),
            node,
            offset_mm,
        });
    }
    let marker = tree.point(tree.point_index(name)?);
    Some(AttachedPoint {
        name: label.to_owned(),
        node: marker.node,
        offset_mm: marker.offset_mm + offset_mm,
    })
}

impl Retargeter {
    /// Resolves the profile's names against the human model and the robot.
    pub fn new(
        robot: &Robot,
        human: &Human,
        profile: &Profile,
    ) -> Result<Retargeter, RetargetError> {
        if profile.joints.is_empty() && profile.tcps.is_empty() {
            return Err(profile_error(
                "the profile maps no joint and no TCP: nothing to retarget".into(),
            ));
        }
        let align = alignment(profile.robot_frame.as_deref().unwrap_or("x_forward"))?;
        let (mut robot_tree, mut human_tree, tcps) = attach_tcps(robot, &human.tree, profile)?;
        let grounding = match profile.root {
            RootMode::Floating => {
                let feet: Vec<FootTcp> = tcps
                    .iter()
                    .map(|t| FootTcp {
                        human_point: t.human,
                        robot_point: t.robot,
                    })
                    .collect();
                Grounding::attach(
                    &mut human_tree,
                    human.height_m,
                    &mut robot_tree,
                    profile.base_height_m,
                    &feet,
                )?
            }
            _ => None,
        };
        let mut robot = Robot::with_points(robot, robot_tree.points().to_vec())?;
        if let Some(a) = profile.acceleration_limit {
            let limits = robot
                .acceleration_limits()
                .iter()
                .map(|&own| if own.is_finite() { own } else { a })
                .collect();
            robot.set_acceleration_limits(limits);
        }
        let pairs = resolve_joints(&robot, &human_tree, profile, &align)?;
        let limbs = limb_lengths(&robot, &human_tree, &tcps, profile);
        let arm = arm_lengths(&limbs, profile);
        let position_scale = match profile.position_scale {
            Scale::Value(v) => v,
            Scale::Auto(_) => match arm {
                Some((r, h)) if h > 0.0 => r / h,
                _ => robot_height_ratio(profile, human.height_m),
            },
        };
        let arm_length_mm = arm.map_or(0.35 * human.height_m * 1000.0 * position_scale, |(r, _)| r);
        let mut tcps = tcps;
        for (t, limb) in tcps.iter_mut().zip(&limbs) {
            t.scale = match (profile.limb_scaling, limb) {
                (true, Some((r, h))) => r / h,
                _ => position_scale,
            };
        }
        let is_free = free_dofs(&robot, &pairs, &tcps);
        let free: Vec<usize> = (0..is_free.len()).filter(|&d| is_free[d]).collect();
        let mut pairs = pairs;
        for p in &mut pairs {
            p.param = free.iter().position(|&d| d == p.robot).unwrap_or(0);
        }
        let tree = robot.tree();
        let (lo, hi) = (tree.lower_limits(), tree.upper_limits());
        let rest_q = (0..tree.dof_count())
            .map(|d| 0.0f64.clamp(lo[d], hi[d]))
            .collect();
        let bounds = Bounds::new(
            free.iter().map(|&d| lo[d]).collect(),
            free.iter().map(|&d| hi[d]).collect(),
        )?;
        Ok(Retargeter {
            robot,
            human: human_tree,
            pairs,
            tcps,
            align,
            position_scale,
            arm_length_mm,
            bounds,
            profile: profile.clone(),
            human_hip_height_mm: mmm::model::NORMALISED_HIP_HEIGHT_MM * human.height_m,
            free,
            rest_q,
            grounding,
        })
    }

    /// The robot with the TCP points attached.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Robot/human size ratio applied to positions.
    pub fn position_scale(&self) -> f64 {
        self.position_scale
    }

    /// The robot arm length used to normalise the TCP term, mm.
    pub fn arm_length_mm(&self) -> f64 {
        self.arm_length_mm
    }

    /// The resolved joint map: (MMM joint, robot joint, sign, scale, offset), signs inferred where
    /// the profile gives none.
    pub fn joint_map(&self) -> Vec<(String, String, f64, f64, f64)> {
        let robot_names: Vec<&str> = self.robot.joint_names().collect();
        let human_names: Vec<&str> = self.human.joint_names().collect();
        self.pairs
            .iter()
            .map(|p| {
                (
                    human_names[p.human].to_owned(),
                    robot_names[p.robot].to_owned(),
                    p.sign,
                    p.scale,
                    p.offset,
                )
            })
            .collect()
    }

    /// Number of robot DoFs the optimisation moves (the others stay locked).
    pub fn free_dof_count(&self) -> usize {
        self.free.len()
    }

    /// Retargets a joint trajectory of the human model (names as in the MMM model; missing or NaN
    /// values count as 0).
    pub fn run(&self, motion: &JointTrajectory) -> Result<RobotMotion, RetargetError> {
        let frames = motion.frames();
        if frames == 0 {
            return Err(RetargetError::NoFrames);
        }
        let columns = self.human_columns(motion);
        let n = self.robot.dof_count();
        let params = self.free.len();
        let mut problem = FrameProblem::new(self);
        let mut lm = BoundedLm::new(LmOptions {
            max_iterations: 60,
            gtol: 1e-8,
            xtol: 1e-8,
            ftol: 1e-9,
            ..LmOptions::default()
        })?;
        let mut human_q = vec![0.0; self.human.dof_count()];
        let mut previous = vec![0.0; params];
        self.bounds.project(&mut previous);
        let mut out = RobotMotion {
            joints: self.robot.joint_names().map(str::to_owned).collect(),
            timesteps_s: motion.timesteps_s.clone(),
            positions: Vec::with_capacity(frames * n),
            base: (self.profile.root == RootMode::Floating).then(|| Vec::with_capacity(frames)),
            tcp_error_mm: Vec::with_capacity(frames * self.tcps.len()),
            tcp_names: self.tcps.iter().map(|t| t.name.clone()).collect(),
            joint_term: Vec::with_capacity(frames),
            solve_time_s: 0.0,
        };
        let mut candidate = vec![0.0; params];
        let mut best = vec![0.0; params];
        let start = Instant::now();
        for f in 0..frames {
            human_frame(&columns, motion.frame(f), &mut human_q);
            problem.set_targets(self, &human_q);
            let prior = Prior::uniform(&previous, self.profile.temporal_weight);
            let mut best_cost = f64::INFINITY;
            let full_restart = f % RESTART_EVERY == 0;
            for s in [Start::Previous, Start::Mapped, Start::Zero] {
                self.start_point(s, &previous, &problem.joint_targets, &mut candidate);
                // Between full restarts, another start is solved only if it already begins below
                // the warm start's optimum (cheap: one FK); otherwise it cannot be expected to win.
                let screened_out = !full_restart
                    && best_cost.is_finite()
                    && problem.cost(&candidate, &prior) >= best_cost;
                if screened_out {
                    continue;
                }
                let report =
                    lm.solve_with_prior(&mut problem, &self.bounds, &prior, &mut candidate)?;
                if report.cost < best_cost {
                    best_cost = report.cost;
                    best.copy_from_slice(&candidate);
                }
            }
            previous.copy_from_slice(&best);
            let q = problem.full_q(&best).to_vec();
            out.positions.extend_from_slice(&q);
            problem.record(self, &q, &mut out);
            if let Some(base) = out.base.as_mut() {
                base.push(self.base_pose(motion, f));
            }
        }
        out.solve_time_s = start.elapsed().as_secs_f64();
        self.ground(motion, &mut out);
        Ok(out)
    }

    /// Raises or lowers the floating base per frame so that the robot's lowest sole is as high
    /// above the floor as the human's, scaled (the sole points of `ground.rs`).
    fn ground(&self, motion: &JointTrajectory, out: &mut RobotMotion) {
        let (Some(grounding), Some(base)) = (&self.grounding, out.base.as_mut()) else {
            return;
        };
        let columns = self.human_columns(motion);
        let robot = self.robot.tree();
        let mut ws = (self.human.workspace(), robot.workspace());
        let mut human_q = vec![0.0; self.human.dof_count()];
        let n = self.robot.dof_count();
        for (f, pose) in base.iter_mut().enumerate().take(motion.frames()) {
            human_frame(&columns, motion.frame(f), &mut human_q);
            let q = &out.positions[f * n..(f + 1) * n];
            let lift = grounding.lift_mm(
                &self.human,
                &human_root(motion, f),
                &human_q,
                robot,
                pose,
                q,
                self.position_scale,
                &mut ws,
            );
            pose.root_position_mm[2] += lift;
        }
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
    /// let standing = mmm::convert::JointTrajectory {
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

    fn start_point(&self, start: Start, previous: &[f64], targets: &[f64], x: &mut [f64]) {
        match start {
            Start::Previous => x.copy_from_slice(previous),
            Start::Zero => x.iter_mut().for_each(|v| *v = 0.0),
            Start::Mapped => {
                x.copy_from_slice(previous);
                for (pair, t) in self.pairs.iter().zip(targets) {
                    x[pair.param] = *t;
                }
            }
        }
        self.bounds.project(x);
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

fn robot_height_ratio(profile: &Profile, human_height_m: f64) -> f64 {
    profile.base_height_m.map_or(1.0, |h| {
        h / (mmm::model::NORMALISED_HIP_HEIGHT_MM / 1000.0 * human_height_m)
    })
}

type Attached = (KinematicTree, KinematicTree, Vec<TcpPoints>);

/// Adds every TCP and anchor point to copies of both trees.
fn attach_tcps(
    robot: &Robot,
    human: &KinematicTree,
    profile: &Profile,
) -> Result<Attached, RetargetError> {
    let mut human_points = Vec::new();
    let mut robot_points = Vec::new();
    let mut tcps = Vec::new();
    for t in &profile.tcps {
        let mut add_human = |name: &str, offset: Vector3<f64>, label: String| {
            let p = point_on(human, name, offset, &label).ok_or_else(|| {
                profile_error(format!(
                    "tcp {}: `{name}` is no node or marker of the MMM model",
                    t.name
                ))
            })?;
            human_points.push(p);
            Ok::<usize, RetargetError>(human_points.len() - 1)
        };
        let h = add_human(
            &t.mmm,
            Vector3::from(t.mmm_offset_mm),
            format!("{}:human", t.name),
        )?;
        let ha = match &t.mmm_anchor {
            Some(a) => Some(add_human(
                a,
                Vector3::zeros(),
                format!("{}:human_anchor", t.name),
            )?),
            None => None,
        };
        let mut add_robot = |name: &str, offset_m: [f64; 3], label: String| {
            let node = robot.link_node(name).ok_or_else(|| {
                profile_error(format!(
                    "tcp {}: `{name}` is no link of robot {}",
                    t.name,
                    robot.name()
                ))
            })?;
            robot_points.push(AttachedPoint {
                name: label,
                node,
                offset_mm: Vector3::from(offset_m) * 1000.0,
            });
            Ok::<usize, RetargetError>(robot_points.len() - 1)
        };
        let r = add_robot(&t.robot, t.offset_m, format!("{}:robot", t.name))?;
        let ra = match &t.robot_anchor {
            Some(a) => Some(add_robot(a, [0.0; 3], format!("{}:robot_anchor", t.name))?),
            None => None,
        };
        tcps.push(TcpPoints {
            name: t.name.clone(),
            human: h,
            human_anchor: ha,
            robot: r,
            robot_anchor: ra,
            weight: t.weight,
            scale: 1.0, // set once the limb lengths are known
        });
    }
    let robot_tree = KinematicTree::new(robot.tree().nodes().to_vec(), robot_points)?;
    let human_tree = KinematicTree::new(human.nodes().to_vec(), human_points)?;
    Ok((robot_tree, human_tree, tcps))
}

/// Joint pairs with names resolved; a missing sign is inferred from the joint axes.
fn resolve_joints(
    robot: &Robot,
    human: &KinematicTree,
    profile: &Profile,
    align: &Matrix3<f64>,
) -> Result<Vec<JointPair>, RetargetError> {
    let axes = ReferenceAxes::new(robot, human, profile, align)?;
    let mut pairs = Vec::new();
    for j in &profile.joints {
        let human_dof = human.joint_index(&j.mmm).ok_or_else(|| {
            profile_error(format!("joint {}: not a joint of the MMM model", j.mmm))
        })?;
        let robot_dof = robot.tree().joint_index(&j.robot).ok_or_else(|| {
            profile_error(format!(
                "joint {} → {}: not a (non-mimic) joint of robot {}",
                j.mmm,
                j.robot,
                robot.name()
            ))
        })?;
        let sign = match j.sign {
            Some(s) => s,
            None => axes.sign(human_dof, robot_dof).ok_or_else(|| {
                profile_error(format!(
                    "joint {} → {}: the axes are not parallel in the reference pose; give `sign`",
                    j.mmm, j.robot
                ))
            })?,
        };
        pairs.push(JointPair {
            human: human_dof,
            robot: robot_dof,
            param: 0, // set once the free DoFs are known
            sign,
            scale: j.scale,
            offset: j.offset,
            weight: j.weight,
        });
    }
    Ok(pairs)
}

/// World joint axes of both models in the reference pose: the robot at zero, the human at the
/// angles that map to robot zero for the pairs with an explicit sign and an offset (e.g. robots
/// whose zero pose has the elbows bent).
struct ReferenceAxes {
    human: Vec<Vector3<f64>>,
    robot: Vec<Vector3<f64>>,
}

impl ReferenceAxes {
    fn new(
        robot: &Robot,
        human: &KinematicTree,
        profile: &Profile,
        align: &Matrix3<f64>,
    ) -> Result<Self, RetargetError> {
        let qh = reference_human_pose(human, profile);
        let human_axes = world_axes(human, &qh)
            .into_iter()
            .map(|a| align * a)
            .collect();
        let robot_axes = world_axes(robot.tree(), &vec![0.0; robot.dof_count()]);
        Ok(ReferenceAxes {
            human: human_axes,
            robot: robot_axes,
        })
    }

    fn sign(&self, human: usize, robot: usize) -> Option<f64> {
        let dot = self.human[human].dot(&self.robot[robot]);
        (dot.abs() > 0.7).then_some(dot.signum())
    }
}

fn world_axes(tree: &KinematicTree, q: &[f64]) -> Vec<Vector3<f64>> {
    let mut ws = tree.workspace();
    tree.forward(&ModelPose::IDENTITY, q, &mut ws);
    tree.dof_nodes()
        .iter()
        .map(|&n| {
            let axis = tree
                .node(n)
                .joint
                .axis()
                .map_or(Vector3::zeros(), |a| a.into_inner());
            ws.node_world(n).rotation.matrix() * axis
        })
        .collect()
}

/// The human pose matching the robot's zero pose: the angles that map to robot zero for the joint
/// pairs with an explicit sign and an offset (robots whose zero pose has the elbows bent, or arms
/// raised), 0 elsewhere.
fn reference_human_pose(human: &KinematicTree, profile: &Profile) -> Vec<f64> {
    let mut qh = vec![0.0; human.dof_count()];
    for j in &profile.joints {
        if let (Some(sign), Some(d)) = (j.sign, human.joint_index(&j.mmm)) {
            if j.offset != 0.0 && j.scale != 0.0 {
                qh[d] = -j.offset / (sign * j.scale);
            }
        }
    }
    qh
}

/// Per TCP pair with anchors: (robot, human) anchor→TCP distance in mm, the robot at zero and the
/// human in the matching reference pose (so that a robot standing with bent elbows is not taken
/// for a short-armed one).
fn limb_lengths(
    robot: &Robot,
    human: &KinematicTree,
    tcps: &[TcpPoints],
    profile: &Profile,
) -> Vec<Option<(f64, f64)>> {
    let rt = robot.tree();
    let mut rws = rt.workspace();
    rt.forward(&ModelPose::IDENTITY, &vec![0.0; rt.dof_count()], &mut rws);
    let mut hws = human.workspace();
    human.forward(
        &ModelPose::IDENTITY,
        &reference_human_pose(human, profile),
        &mut hws,
    );
    tcps.iter()
        .map(|t| {
            let (ra, ha) = (t.robot_anchor?, t.human_anchor?);
            let r = (rws.point_world_mm(t.robot) - rws.point_world_mm(ra)).norm();
            let h = (hws.point_world_mm(t.human) - hws.point_world_mm(ha)).norm();
            (r > 0.0 && h > 0.0).then_some((r, h))
        })
        .collect()
}

/// (robot, human) arm length in mm: the mean limb length of the pairs marked `arm` (or of all
/// anchored pairs when none is marked).
fn arm_lengths(limbs: &[Option<(f64, f64)>], profile: &Profile) -> Option<(f64, f64)> {
    let any_marked = profile.tcps.iter().any(|t| t.arm);
    let chosen: Vec<(f64, f64)> = limbs
        .iter()
        .zip(&profile.tcps)
        .filter(|(_, t)| t.arm || !any_marked)
        .filter_map(|(l, _)| *l)
        .collect();
    if chosen.is_empty() {
        return None;
    }
    let k = chosen.len() as f64;
    Some((
        chosen.iter().map(|c| c.0).sum::<f64>() / k,
        chosen.iter().map(|c| c.1).sum::<f64>() / k,
    ))
}

/// Robot DoFs that a joint pair or a TCP point depends on.
fn free_dofs(robot: &Robot, pairs: &[JointPair], tcps: &[TcpPoints]) -> Vec<bool> {
    let tree = robot.tree();
    let mut free = vec![false; tree.dof_count()];
    for p in pairs {
        free[p.robot] = true;
    }
    for t in tcps {
        for point in std::iter::once(t.robot).chain(t.robot_anchor) {
            let mut node = Some(tree.point(point).node);
            while let Some(i) = node {
                if let Some(d) = tree.node_dof(i) {
                    free[d] = true;
                }
                if let Some(m) = tree.node(i).mimic {
                    if let Some(d) = tree.node_dof(m.source) {
                        free[d] = true;
                    }
                }
                node = tree.node(i).parent;
            }
        }
    }
    free
}

/// The least-squares problem of one frame.
struct FrameProblem<'r> {
    tree: &'r KinematicTree,
    human: &'r KinematicTree,
    pairs: &'r [JointPair],
    tcps: &'r [TcpPoints],
    ws: FkWorkspace,
    human_ws: FkWorkspace,
    /// Per pair: the target angle.
    joint_targets: Vec<f64>,
    /// Per TCP: the target vector (robot base frame, mm), anchor-relative when anchored.
    tcp_targets: Vec<Vector3<f64>>,
    joint_factor: Vec<f64>,
    tcp_factor: Vec<f64>,
    /// The points whose Jacobians are needed, and the full Jacobian buffer.
    jac_points: Vec<usize>,
    jac: DMatrix<f64>,
    align: Matrix3<f64>,
    /// The robot DoF of each parameter, and the full joint vector the parameters are written into.
    free: &'r [usize],
    q: Vec<f64>,
    r: Vec<f64>,
}

impl<'r> FrameProblem<'r> {
    fn new(rt: &'r Retargeter) -> Self {
        let tree = rt.robot.tree();
        let npairs = rt.pairs.len().max(1) as f64;
        let ntcp = rt.tcps.len().max(1) as f64;
        let pi2 = std::f64::consts::PI * std::f64::consts::PI;
        let two_l = 2.0 * rt.arm_length_mm;
        // Residuals r with ½‖r‖² equal to the weighted objective terms.
        let joint_factor = rt
            .pairs
            .iter()
            .map(|p| (2.0 * rt.profile.joint_weight * p.weight / (npairs * pi2)).sqrt())
            .collect();
        let tcp_factor = rt
            .tcps
            .iter()
            .map(|t| (2.0 * rt.profile.tcp_weight * t.weight / (ntcp * two_l * two_l)).sqrt())
            .collect();
        let jac_points: Vec<usize> = (0..tree.point_count()).collect();
        FrameProblem {
            tree,
            human: &rt.human,
            pairs: &rt.pairs,
            tcps: &rt.tcps,
            ws: tree.workspace(),
            human_ws: rt.human.workspace(),
            joint_targets: vec![0.0; rt.pairs.len()],
            tcp_targets: vec![Vector3::zeros(); rt.tcps.len()],
            joint_factor,
            tcp_factor,
            jac: DMatrix::zeros(
                3 * jac_points.len(),
                mmm::kinematics::ROOT_COLUMNS + tree.dof_count(),
            ),
            jac_points,
            align: rt.align,
            free: &rt.free,
            q: rt.rest_q.clone(),
            r: vec![0.0; rt.pairs.len() + 3 * rt.tcps.len()],
        }
    }

    /// The full joint vector for parameters `x`.
    fn full_q(&mut self, x: &[f64]) -> &[f64] {
        for (&d, v) in self.free.iter().zip(x) {
            self.q[d] = *v;
        }
        &self.q
    }

    /// ½‖r(x)‖² plus the prior: the solver's cost at `x`.
    fn cost(&mut self, x: &[f64], prior: &Prior<'_>) -> f64 {
        let mut r = std::mem::take(&mut self.r);
        self.residuals(x, &mut r);
        let residual: f64 = 0.5 * r.iter().map(|v| v * v).sum::<f64>();
        self.r = r;
        let pull = match prior.weights {
            mmm::solve::PriorWeights::Uniform(w) => {
                0.5 * w
                    * x.iter()
                        .zip(prior.center)
                        .map(|(a, b)| (a - b).powi(2))
                        .sum::<f64>()
            }
            mmm::solve::PriorWeights::PerParameter(w) => {
                0.5 * x
                    .iter()
                    .zip(prior.center)
                    .zip(w)
                    .map(|((a, b), w)| w * (a - b).powi(2))
                    .sum::<f64>()
            }
        };
        residual + pull
    }

    fn set_targets(&mut self, _rt: &Retargeter, human_q: &[f64]) {
        for (t, p) in self.joint_targets.iter_mut().zip(self.pairs) {
            *t = p.sign * p.scale * human_q[p.human] + p.offset;
        }
        // Human points in the human root frame: FK with the root at the identity.
        self.human
            .forward_points(&ModelPose::IDENTITY, human_q, &mut self.human_ws);
        for (target, t) in self.tcp_targets.iter_mut().zip(self.tcps) {
            let mut v = self.human_ws.point_world_mm(t.human).coords;
            if let Some(a) = t.human_anchor {
                v -= self.human_ws.point_world_mm(a).coords;
            }
            *target = self.align * v * t.scale;
        }
    }

    /// Robot TCP vector k (anchor-relative when anchored), from the last FK.
    fn tcp_vector(&self, k: usize) -> Vector3<f64> {
        let t = &self.tcps[k];
        let mut v = self.ws.point_world_mm(t.robot).coords;
        if let Some(a) = t.robot_anchor {
            v -= self.ws.point_world_mm(a).coords;
        }
        v
    }

    /// Appends the frame's TCP errors and joint term to `out`.
    fn record(&mut self, rt: &Retargeter, q: &[f64], out: &mut RobotMotion) {
        self.tree
            .forward_points(&ModelPose::IDENTITY, q, &mut self.ws);
        for k in 0..self.tcps.len() {
            out.tcp_error_mm
                .push((self.tcp_vector(k) - self.tcp_targets[k]).norm());
        }
        let pi2 = std::f64::consts::PI * std::f64::consts::PI;
        let sum: f64 = rt
            .pairs
            .iter()
            .zip(&self.joint_targets)
            .map(|(p, t)| (q[p.robot] - t).powi(2) / pi2)
            .sum();
        out.joint_term.push(sum / rt.pairs.len().max(1) as f64);
    }
}

impl LeastSquares for FrameProblem<'_> {
    fn dims(&self) -> (usize, usize) {
        (self.pairs.len() + 3 * self.tcps.len(), self.free.len())
    }

    fn residuals(&mut self, x: &[f64], r: &mut [f64]) {
        for (k, p) in self.pairs.iter().enumerate() {
            r[k] = self.joint_factor[k] * (x[p.param] - self.joint_targets[k]);
        }
        self.full_q(x);
        self.tree
            .forward_points(&ModelPose::IDENTITY, &self.q, &mut self.ws);
        let base = self.pairs.len();
        for k in 0..self.tcps.len() {
            let d = (self.tcp_vector(k) - self.tcp_targets[k]) * self.tcp_factor[k];
            r[base + 3 * k..base + 3 * k + 3].copy_from_slice(d.as_slice());
        }
    }

    fn jacobian(&mut self, _x: &[f64], j: &mut [f64]) {
        let n = self.free.len();
        for (k, p) in self.pairs.iter().enumerate() {
            j[k * n + p.param] = self.joint_factor[k];
        }
        // The FK of the preceding residuals call is in the workspace (the solver guarantees it).
        self.tree.points_jacobian(
            &ModelPose::IDENTITY,
            &self.ws,
            &self.jac_points,
            &mut self.jac,
        );
        let base = self.pairs.len();
        let root = mmm::kinematics::ROOT_COLUMNS;
        for (k, t) in self.tcps.iter().enumerate() {
            for axis in 0..3 {
                let row = base + 3 * k + axis;
                let f = self.tcp_factor[k];
                for (col, &d) in self.free.iter().enumerate() {
                    let mut v = self.jac[(3 * t.robot + axis, root + d)];
                    if let Some(a) = t.robot_anchor {
                        v -= self.jac[(3 * a + axis, root + d)];
                    }
                    j[row * n + col] = f * v;
                }
            }
        }
    }
}

/// The human motion of a file: the first whose kind is human (the reference model or a scaled
/// model), as the CLI picks it when no `--motion` is given.
pub fn human_motion(file: &mmm::MotionFile) -> Option<&mmm::Motion> {
    file.motions
        .iter()
        .find(|m| m.kind() == mmm::MotionKind::Human)
}

/// Body height (m) of the human assumed when a motion does not give one: the mean KIT subject is
/// about 1.75 m. Deliberately not [`mmm::model::DEFAULT_HEIGHT_M`] (the unscaled model that
/// exports fall back to, as MMMTools does): the retargeter needs a plausible person, whose reach and
/// hip height it maps onto the robot, and its results for motions without a height depend on it.
pub const ASSUMED_HUMAN_HEIGHT_M: f64 = 1.75;

impl Human {
    /// The scaled reference model for a motion: its height ([`mmm::Motion::height_m`]), or
    /// [`ASSUMED_HUMAN_HEIGHT_M`] (second value `false`) when it has none or a non-positive one.
    pub fn for_motion(motion: &mmm::Motion) -> (Human, bool) {
        let height = motion.height_m().filter(|h| h.is_finite() && *h > 0.0);
        (
            Human::reference(height.unwrap_or(ASSUMED_HUMAN_HEIGHT_M)),
            height.is_some(),
        )
    }
}
