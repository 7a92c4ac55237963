//! The least-squares problem of one frame: joint-angle and TCP-position terms and their
//! Jacobians, minimised by `mmm::solve::BoundedLm` within the joint limits; with foot contacts,
//! also the pins of the standing feet (world points) and the base offset they move.

use nalgebra::{DMatrix, Matrix3, Point3, Vector3};

use mmm::kinematics::{FkWorkspace, KinematicTree, ModelPose};
use mmm::solve::{LeastSquares, Prior};

use super::setup::{JointPair, Retargeter, TcpPoints};
use crate::robot_motion::RobotMotion;

/// The least-squares problem of one frame.
pub(super) struct FrameProblem<'r> {
    pub(super) tree: &'r KinematicTree,
    pub(super) human: &'r KinematicTree,
    pub(super) pairs: &'r [JointPair],
    pub(super) tcps: &'r [TcpPoints],
    pub(super) ws: FkWorkspace,
    pub(super) human_ws: FkWorkspace,
    /// Per pair: the target angle.
    pub(super) joint_targets: Vec<f64>,
    /// Per TCP: the target vector (robot base frame, mm), anchor-relative when anchored.
    pub(super) tcp_targets: Vec<Vector3<f64>>,
    pub(super) joint_factor: Vec<f64>,
    pub(super) tcp_factor: Vec<f64>,
    /// The points whose Jacobians are needed, and the full Jacobian buffer.
    pub(super) jac_points: Vec<usize>,
    pub(super) jac: DMatrix<f64>,
    pub(super) align: Matrix3<f64>,
    /// The robot DoF of each parameter, and the full joint vector the parameters are written into.
    pub(super) free: &'r [usize],
    pub(super) q: Vec<f64>,
    pub(super) r: Vec<f64>,
    /// The pinned feet of this frame: robot sole point and world pin (mm).
    pub(super) pins: Vec<(usize, Point3<f64>)>,
    /// Residual factors of a pin (per mm): horizontal (x, y) and vertical (z).
    pub(super) pin_factor: Vector3<f64>,
    /// Whether the last [`BASE_OFFSET_PARAMS`] parameters are the base offset: world x, y, z (mm)
    /// and a turn about the vertical through the base (rad).
    pub(super) base_offset: bool,
    /// The frame's base pose before the offset: rotation and position (world, mm).
    pub(super) base_rotation: Matrix3<f64>,
    pub(super) base_position_mm: Vector3<f64>,
    /// The base rotation turned by the offset's turn, from the last residuals call.
    pub(super) turned_rotation: Matrix3<f64>,
}

/// Parameters of the base offset: x, y, z (mm) and the turn about the vertical (rad).
pub(super) const BASE_OFFSET_PARAMS: usize = 4;

impl<'r> FrameProblem<'r> {
    pub(super) fn new(rt: &'r Retargeter) -> Self {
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
            pins: Vec::new(),
            pin_factor: pin_factors(rt.contact_weight, two_l),
            base_offset: false,
            base_rotation: Matrix3::identity(),
            base_position_mm: Vector3::zeros(),
            turned_rotation: Matrix3::identity(),
        }
    }

    /// Sets the frame's base pose (before the offset) and the pins.
    pub(super) fn set_pins(&mut self, base: &ModelPose, pins: &[(usize, Point3<f64>)]) {
        self.base_rotation = mmm::kinematics::rpy_matrix(base.root_rotation_rpy_rad);
        self.base_position_mm = Vector3::from(base.root_position_mm);
        self.pins.clear();
        self.pins.extend_from_slice(pins);
    }

    /// The base offset within parameters `x` (zero when the problem has none).
    fn offset(&self, x: &[f64]) -> (Vector3<f64>, Matrix3<f64>) {
        if self.base_offset {
            let n = self.free.len();
            let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), x[n + 3]);
            (Vector3::new(x[n], x[n + 1], x[n + 2]), *turn.matrix())
        } else {
            (Vector3::zeros(), Matrix3::identity())
        }
    }

    /// The full joint vector for parameters `x`.
    pub(super) fn full_q(&mut self, x: &[f64]) -> &[f64] {
        for (&d, v) in self.free.iter().zip(x) {
            self.q[d] = *v;
        }
        &self.q
    }

    /// ½‖r(x)‖² plus the prior: the solver's cost at `x`.
    pub(super) fn cost(&mut self, x: &[f64], prior: &Prior<'_>) -> f64 {
        let mut r = std::mem::take(&mut self.r);
        r.resize(self.dims().0, 0.0);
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

    pub(super) fn set_targets(&mut self, _rt: &Retargeter, human_q: &[f64]) {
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
    pub(super) fn tcp_vector(&self, k: usize) -> Vector3<f64> {
        let t = &self.tcps[k];
        let mut v = self.ws.point_world_mm(t.robot).coords;
        if let Some(a) = t.robot_anchor {
            v -= self.ws.point_world_mm(a).coords;
        }
        v
    }

    /// Appends the frame's TCP errors and joint term to `out`.
    pub(super) fn record(&mut self, rt: &Retargeter, q: &[f64], out: &mut RobotMotion) {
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
        (
            self.pairs.len() + 3 * self.tcps.len() + 3 * self.pins.len(),
            self.free.len()
                + if self.base_offset {
                    BASE_OFFSET_PARAMS
                } else {
                    0
                },
        )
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
        let base = base + 3 * self.tcps.len();
        let (shift, turn) = self.offset(x);
        self.turned_rotation = turn * self.base_rotation;
        let translation = self.base_position_mm + shift;
        for (k, (sole, pin)) in self.pins.iter().enumerate() {
            let world = self.turned_rotation * self.ws.point_world_mm(*sole).coords + translation;
            let d = (world - pin.coords).component_mul(&self.pin_factor);
            r[base + 3 * k..base + 3 * k + 3].copy_from_slice(d.as_slice());
        }
    }

    fn jacobian(&mut self, _x: &[f64], j: &mut [f64]) {
        let n = self.dims().1;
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
        self.pin_jacobian(base + 3 * self.tcps.len(), j);
    }
}

/// The residual factors of a pin of weight `weight` (TCP normalisation `two_l`, mm): ½‖r‖² is
/// `weight` times the squared horizontal distance over (2·arm)², plus [`VERTICAL_PIN_SHARE`] of
/// that weight for the height.
fn pin_factors(weight: f64, two_l: f64) -> Vector3<f64> {
    let horizontal = (2.0 * weight / (two_l * two_l)).sqrt();
    Vector3::new(
        horizontal,
        horizontal,
        horizontal * VERTICAL_PIN_SHARE.sqrt(),
    )
}

/// The weight of a pin's height relative to its horizontal position.
const VERTICAL_PIN_SHARE: f64 = 1.0;

impl FrameProblem<'_> {
    /// The pin rows of the Jacobian from row `base` on: the base rotation times the sole's
    /// base-frame Jacobian, and the identity for the base offset.
    fn pin_jacobian(&self, base: usize, j: &mut [f64]) {
        let n = self.dims().1;
        let root = mmm::kinematics::ROOT_COLUMNS;
        let f = self.pin_factor;
        for (k, (sole, _)) in self.pins.iter().enumerate() {
            for (col, &d) in self.free.iter().enumerate() {
                let local = Vector3::from_fn(|axis, _| self.jac[(3 * sole + axis, root + d)]);
                let world = (self.turned_rotation * local).component_mul(&f);
                for axis in 0..3 {
                    j[(base + 3 * k + axis) * n + col] = world[axis];
                }
            }
            if self.base_offset {
                let nf = self.free.len();
                // d(turn · p)/d(angle) = e_z × (turn · p), p the sole relative to the base.
                let p = self.turned_rotation * self.ws.point_world_mm(*sole).coords;
                let dturn = Vector3::new(-p.y, p.x, 0.0).component_mul(&f);
                for axis in 0..3 {
                    let row = (base + 3 * k + axis) * n;
                    j[row + nf + axis] = f[axis];
                    j[row + nf + 3] = dturn[axis];
                }
            }
        }
    }
}
