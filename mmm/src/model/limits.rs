//! A human motion's joints against the reference model: joints the model does not know, and
//! values outside its joint limits (rad), per joint.

use crate::Motion;

/// Files store limits with 6 significant digits; a value on the limit may differ by that much.
pub const LIMIT_SLACK_RAD: f64 = 1e-5;

/// A joint whose values leave the reference model's limits.
#[derive(Debug, Clone, PartialEq)]
pub struct OutsideLimits {
    /// The joint's name.
    pub joint: String,
    /// Frames in which it is outside (by more than [`LIMIT_SLACK_RAD`]).
    pub frames: usize,
    /// The largest excess over the limit, rad.
    pub worst_rad: f64,
}

/// What [`check_limits`] found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LimitCheck {
    /// Joints of the motion's kinematic sensors that the reference model does not have.
    pub unknown_joints: Vec<String>,
    /// Joints outside the limits, in sensor order.
    pub outside: Vec<OutsideLimits>,
}

impl LimitCheck {
    /// The joint furthest outside its limits.
    pub fn worst(&self) -> Option<&OutsideLimits> {
        self.outside
            .iter()
            .max_by(|a, b| a.worst_rad.total_cmp(&b.worst_rad))
    }
}

/// The joints of `motion`'s kinematic sensors against the reference model's names and limits.
pub fn check_limits(motion: &Motion) -> LimitCheck {
    let model = super::reference_model();
    let (lower, upper) = (model.lower_limits(), model.upper_limits());
    let mut check = LimitCheck::default();
    for k in motion.kinematic_sensors() {
        let n = k.joints.len();
        for (c, joint) in k.joints.iter().enumerate() {
            let Some(dof) = model.joint_index(joint) else {
                check.unknown_joints.push(joint.clone());
                continue;
            };
            let excess = (0..k.frames()).map(|f| {
                let v = k.positions[f * n + c];
                (lower[dof] - v).max(v - upper[dof])
            });
            let excess: Vec<f64> = excess.filter(|e| *e > LIMIT_SLACK_RAD).collect();
            if let Some(worst_rad) = excess.iter().copied().reduce(f64::max) {
                check.outside.push(OutsideLimits {
                    joint: joint.clone(),
                    frames: excess.len(),
                    worst_rad,
                });
            }
        }
    }
    check
}
