//! Trajectory post-processing: a sparse QP over the whole motion that enforces joint and velocity
//! limits and removes frame-to-frame jitter, solved with clarabel.
//!
//! Per robot DoF with trajectory y (the per-frame retargeting result), over all T frames:
//!
//! ```text
//! minimise   Σ_t (x_t − y_t)² + w · Σ_t (x_{t+1} − 2 x_t + x_{t−1})²          (tracking + jitter)
//! subject to lo ≤ x_t ≤ hi,  |x_{t+1} − x_t| ≤ v_max · Δt_t · (1 − margin)   (URDF limits)
//!            |x_{t+1} − 2 x_t + x_{t−1}| ≤ a_max · Δt²                       (when known)
//! ```
//!
//! With foot contacts (`RobotMotion::contacts`, the retargeting's pins), the joints of a standing
//! leg are held to the per-frame result, whose pins keep the foot still: in the frames a foot is
//! in contact, each DoF between the base and its sole tracks with weight
//! 1 + [`STANCE_TRACKING_WEIGHT`]. (The foot's position term ‖J (x_t − y_t)‖² linearised at the
//! per-frame result is bounded by ‖J‖² ‖x_t − y_t‖², so this keeps the QP one banded problem
//! per DoF.)
//!
//! Acceleration limits come from URDF 1.2 `acceleration` attributes or the profile's
//! `acceleration_limit`; the repair pass below guarantees the joint and velocity limits exactly,
//! the acceleration limit holds to the solver's tolerance.
//!
//! The DoFs do not interact in this objective, so the QP splits into one banded QP per DoF
//! (T variables, about 4T inequality rows): the same optimum as one block-diagonal QP, with
//! smaller factorisations. The result is clamped into the joint box afterwards (interior-point
//! solutions can sit 1e-9 outside it); the velocity rows keep a margin so that this rounding never
//! turns into a velocity-limit violation.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};

use crate::robot::Robot;
use crate::robot_motion::RobotMotion;

/// Extra tracking weight of a standing leg's joints in the frames its foot is in contact: large
/// beside the jitter term, so the smoothing does not move a pinned foot (BENCHMARKS.md).
pub const STANCE_TRACKING_WEIGHT: f64 = 1e4;

/// Fraction of each velocity limit kept free, so the solver's tolerance cannot exceed it.
pub const VELOCITY_MARGIN: f64 = 0.01;

/// Why smoothing failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SmoothError {
    /// Clarabel ran but did not reach a (nearly) optimal solution for one DoF: e.g. it stopped at
    /// its 200-iteration cap, or on a numerical error (non-finite positions or timesteps).
    #[error("joint `{joint}`: the trajectory QP was not solved ({status})")]
    NotSolved {
        /// Name of the robot DoF whose QP failed.
        joint: String,
        /// Clarabel's solver status (`MaxIterations`, `NumericalError`, ...).
        status: String,
    },
    /// Clarabel rejected the solver settings or the dimensions of one DoF's QP: an internal error
    /// (the QP is built consistently from the motion), not a property of the trajectory.
    #[error("joint `{joint}`: cannot set up the trajectory QP: {message}")]
    Setup {
        /// Name of the robot DoF whose QP could not be built.
        joint: String,
        /// Clarabel's error (`BadInputData(..)` or `SettingsError(..)`).
        message: String,
    },
}

/// The motion after the trajectory QP (`weight`: the jitter term's weight; 0 only enforces limits).
pub fn smooth(
    robot: &Robot,
    motion: &RobotMotion,
    weight: f64,
) -> Result<RobotMotion, SmoothError> {
    let mut out = motion.clone();
    let n = motion.joints.len();
    let frames = motion.frames();
    if frames < 2 {
        return Ok(out);
    }
    let (lo, hi) = (robot.tree().lower_limits(), robot.tree().upper_limits());
    let dt: Vec<f64> = motion.timesteps_s.windows(2).map(|w| w[1] - w[0]).collect();
    let stance = stance_dofs(robot, motion);
    for d in 0..n {
        let y: Vec<f64> = (0..frames).map(|f| motion.positions[f * n + d]).collect();
        if lo[d] == hi[d] || y.windows(2).all(|w| w[0] == w[1]) {
            continue; // locked or constant: nothing to smooth
        }
        let limits = JointLimits {
            lo: lo[d],
            hi: hi[d],
            velocity: robot.velocity_limits()[d],
            acceleration: robot.acceleration_limits()[d],
        };
        let tracking: Vec<f64> = (0..frames)
            .map(|f| 1.0 + STANCE_TRACKING_WEIGHT * f64::from(u8::from(stance[d][f])))
            .collect();
        let trajectory = Trajectory {
            y: &y,
            dt: &dt,
            tracking: &tracking,
        };
        let mut x = solve_joint(&trajectory, limits, weight, &motion.joints[d])?;
        repair(&mut x, &dt, limits);
        for (f, v) in x.into_iter().enumerate() {
            out.positions[f * n + d] = v;
        }
    }
    Ok(out)
}

/// Per DoF and frame: is the DoF on the chain of a foot in contact at that frame.
fn stance_dofs(robot: &Robot, motion: &RobotMotion) -> Vec<Vec<bool>> {
    let tree = robot.tree();
    let frames = motion.frames();
    let mut stance = vec![vec![false; frames]; motion.joints.len()];
    let Some(contacts) = &motion.contacts else {
        return stance;
    };
    for foot in &contacts.feet {
        let mut node = Some(tree.point(foot.sole_point).node);
        while let Some(i) = node {
            if let Some(d) = tree.node_dof(i).filter(|&d| d < stance.len()) {
                for (s, &on) in stance[d].iter_mut().zip(&foot.stance) {
                    *s |= on;
                }
            }
            node = tree.node(i).parent;
        }
    }
    stance
}

/// One DoF's trajectory: per-frame values, time steps, and per-frame tracking weights.
struct Trajectory<'a> {
    y: &'a [f64],
    dt: &'a [f64],
    tracking: &'a [f64],
}

/// Clamps into the box, then walks forward limiting each step to the velocity limit: a no-op for
/// an exact QP solution, and a guarantee of zero violations whatever the solver's tolerance. Each
/// step's interval around the (in-box) previous value meets the box, so both limits hold.
fn repair(x: &mut [f64], dt: &[f64], limits: JointLimits) {
    for v in x.iter_mut() {
        *v = v.clamp(limits.lo, limits.hi);
    }
    if !limits.velocity.is_finite() {
        return;
    }
    for k in 1..x.len() {
        let max_step = limits.velocity * dt[k - 1].max(0.0);
        let (a, b) = (x[k - 1] - max_step, x[k - 1] + max_step);
        x[k] = x[k].clamp(a.max(limits.lo), b.min(limits.hi));
    }
}

#[derive(Debug, Clone, Copy)]
struct JointLimits {
    lo: f64,
    hi: f64,
    velocity: f64,
    acceleration: f64,
}

/// Inequality rows `A x ≤ b` as triplets.
#[derive(Default)]
struct Rows {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn add(&mut self, entries: &[(usize, f64)], bound: f64) {
        let row = self.b.len();
        for &(col, v) in entries {
            self.i.push(row);
            self.j.push(col);
            self.v.push(v);
        }
        self.b.push(bound);
    }
}

/// One DoF's QP.
fn solve_joint(
    trajectory: &Trajectory<'_>,
    limits: JointLimits,
    weight: f64,
    joint: &str,
) -> Result<Vec<f64>, SmoothError> {
    let (y, dt) = (trajectory.y, trajectory.dt);
    let t = y.len();
    // P = 2 (W + w DᵀD), W the tracking weights, D the second-difference operator; upper
    // triangle, as triplets.
    let mut diag: Vec<f64> = trajectory.tracking.iter().map(|w| 2.0 * w).collect();
    let mut off1 = vec![0.0; t];
    let mut off2 = vec![0.0; t];
    for k in 1..t.saturating_sub(1) {
        // Row (x_{k−1} − 2x_k + x_{k+1}): outer product [1, −2, 1].
        let c = [1.0, -2.0, 1.0];
        for a in 0..3 {
            for b in a..3 {
                let v = 2.0 * weight * c[a] * c[b];
                let (i, j) = (k - 1 + a, k - 1 + b);
                match j - i {
                    0 => diag[i] += v,
                    1 => off1[i] += v,
                    _ => off2[i] += v,
                }
            }
        }
    }
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..t {
        pi.push(i);
        pj.push(i);
        pv.push(diag[i]);
        if i + 1 < t && off1[i] != 0.0 {
            pi.push(i);
            pj.push(i + 1);
            pv.push(off1[i]);
        }
        if i + 2 < t && off2[i] != 0.0 {
            pi.push(i);
            pj.push(i + 2);
            pv.push(off2[i]);
        }
    }
    let p = CscMatrix::new_from_triplets(t, t, pi, pj, pv);
    let q: Vec<f64> = y
        .iter()
        .zip(trajectory.tracking)
        .map(|(v, w)| -2.0 * w * v)
        .collect();
    // A x + s = b, s ≥ 0.
    let mut rows = Rows::default();
    for k in 0..t {
        if limits.hi.is_finite() {
            rows.add(&[(k, 1.0)], limits.hi);
        }
        if limits.lo.is_finite() {
            rows.add(&[(k, -1.0)], -limits.lo);
        }
    }
    if limits.velocity.is_finite() {
        for (k, step) in dt.iter().enumerate() {
            let max_step = limits.velocity * step.max(0.0) * (1.0 - VELOCITY_MARGIN);
            rows.add(&[(k + 1, 1.0), (k, -1.0)], max_step);
            rows.add(&[(k + 1, -1.0), (k, 1.0)], max_step);
        }
    }
    if limits.acceleration.is_finite() {
        // |x_{k+1} − 2x_k + x_{k−1}| ≤ a · Δt², Δt the mean of the two steps.
        for k in 1..t.saturating_sub(1) {
            let step = 0.5 * (dt[k - 1] + dt[k]).max(0.0);
            let max_second = limits.acceleration * step * step * (1.0 - VELOCITY_MARGIN);
            let row = [(k + 1, 1.0), (k, -2.0), (k - 1, 1.0)];
            rows.add(&row, max_second);
            rows.add(&row.map(|(c, v)| (c, -v)), max_second);
        }
    }
    if rows.b.is_empty() {
        // Unbounded, no velocity limit: give clarabel one harmless row.
        rows.add(&[(0, 0.0)], 1.0);
    }
    let row = rows.b.len();
    let b = rows.b;
    let a = CscMatrix::new_from_triplets(row, t, rows.i, rows.j, rows.v);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .map_err(|e| SmoothError::Setup {
            joint: joint.to_owned(),
            message: format!("{e:?}"),
        })?;
    let cones = [NonnegativeConeT(row)];
    let mut solver =
        DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| SmoothError::Setup {
            joint: joint.to_owned(),
            message: format!("{e:?}"),
        })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x.clone()),
        status => Err(SmoothError::NotSolved {
            joint: joint.to_owned(),
            status: format!("{status:?}"),
        }),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::robot_motion::{count_limit_violations, count_velocity_violations};
    use crate::urdf::{load_str, MimicMode};

    const ONE_JOINT: &str = r#"<robot name="one"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="2"/></joint></robot>"#;

    fn jittery(frames: usize) -> RobotMotion {
        let dt = 0.01;
        RobotMotion {
            joints: vec!["j".into()],
            timesteps_s: (0..frames).map(|f| f as f64 * dt).collect(),
            // A slow sine, ±0.05 rad of alternating jitter, and a jump of 0.6 rad (60 rad/s).
            positions: (0..frames)
                .map(|f| {
                    let t = f as f64 * dt;
                    let jump = if f >= frames / 2 { 0.6 } else { 0.0 };
                    (0.3 * (2.0 * t).sin() + 0.05 * if f % 2 == 0 { 1.0 } else { -1.0 } + jump)
                        .clamp(-1.0, 1.0)
                })
                .collect(),
            base: None,
            tcp_error_mm: Vec::new(),
            tcp_names: Vec::new(),
            joint_term: vec![0.0; frames],
            solve_time_s: 0.0,
            contacts: None,
        }
    }

    fn jitter(m: &RobotMotion) -> f64 {
        m.positions
            .windows(3)
            .map(|w| (w[0] - 2.0 * w[1] + w[2]).powi(2))
            .sum()
    }

    #[test]
    fn enforces_velocity_and_joint_limits_and_removes_jitter() {
        let robot = load_str(ONE_JOINT, MimicMode::Enforce).unwrap();
        let raw = jittery(200);
        assert!(count_velocity_violations(&robot, &raw) > 100);
        let smoothed = smooth(&robot, &raw, 10.0).unwrap();
        assert_eq!(count_velocity_violations(&robot, &smoothed), 0);
        assert_eq!(count_limit_violations(&robot, &smoothed), 0);
        assert!(jitter(&smoothed) < 0.01 * jitter(&raw));
        // Still follows the motion: the mean stays put.
        let mean = |m: &RobotMotion| m.positions.iter().sum::<f64>() / m.positions.len() as f64;
        assert!((mean(&smoothed) - mean(&raw)).abs() < 0.02);
    }

    #[test]
    fn acceleration_limits_hold_when_given() {
        let mut robot = load_str(ONE_JOINT, MimicMode::Enforce).unwrap();
        robot.set_acceleration_limits(vec![20.0]);
        let out = smooth(&robot, &jittery(200), 0.0).unwrap();
        let dt: f64 = 0.01;
        let worst = out
            .positions
            .windows(3)
            .map(|w| (w[0] - 2.0 * w[1] + w[2]).abs() / (dt * dt))
            .fold(0.0, f64::max);
        assert!(worst <= 20.0 * (1.0 + 1e-6), "{worst} rad/s²");
        assert_eq!(count_velocity_violations(&robot, &out), 0);
    }

    #[test]
    fn weight_zero_only_enforces_the_limits() {
        let robot = load_str(ONE_JOINT, MimicMode::Enforce).unwrap();
        let mut slow = jittery(50);
        slow.positions
            .iter_mut()
            .enumerate()
            .for_each(|(f, v)| *v = 0.001 * f as f64);
        let out = smooth(&robot, &slow, 0.0).unwrap();
        for (a, b) in out.positions.iter().zip(&slow.positions) {
            assert!((a - b).abs() < 1e-6);
        }
    }
}
