//! Joint values by name (as `mmm robots fk --config` reads them) turned into what FK takes: the
//! base transform and the DoF vector `q` in the tree's units.
//!
//! Units of the given values: rad for revolute (hinge) joints, m for prismatic (slide) joints;
//! a floating base ([`crate::FloatingBase`]) takes 7 numbers `[x, y, z, qw, qx, qy, qz]`: the
//! root's position in the world (m) and its orientation as a quaternion, **w first** (MuJoCo's
//! free-joint `qpos`), normalised here. Joints not given are 0, a floating base not given is at
//! rest. A value given for a mimic joint is ignored with a warning (it follows its source).

use nalgebra::{Quaternion, Translation3, UnitQuaternion};

use mmm::kinematics::{JointKind, RigidTransform};

use crate::robot::Robot;

/// One joint's value as given.
#[derive(Debug, Clone, PartialEq)]
pub enum JointValue {
    /// A 1-DoF joint: rad, or m for a prismatic joint.
    Number(f64),
    /// A floating base: `[x, y, z, qw, qx, qy, qz]`, position in m.
    Numbers(Vec<f64>),
}

/// FK inputs: the base transform and the DoF values.
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration {
    /// The root's parent frame in the world, translation in mm (identity unless the robot has a
    /// [`crate::FloatingBase`]).
    pub base_mm: RigidTransform,
    /// Joint values in DoF order: rad, mm for prismatic joints.
    pub q: Vec<f64>,
    /// Values that were ignored (given for mimic joints).
    pub warnings: Vec<mmm::Warning>,
}

/// Why joint values do not fit a robot.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The name is no joint of the robot.
    #[error("`{joint}` is not a joint of robot {robot}")]
    UnknownJoint {
        /// The name as given.
        joint: String,
        /// The robot's name.
        robot: String,
    },
    /// A value of the wrong form: a list for a 1-DoF joint, not 7 finite numbers (or a zero
    /// quaternion) for a floating base, a non-finite number.
    #[error("joint `{joint}`: {problem}")]
    Value {
        /// The joint's name.
        joint: String,
        /// What is wrong.
        problem: String,
    },
}

impl Configuration {
    /// The configuration of `robot` for `values` (see the module docs for units and defaults).
    pub fn new<'a>(
        robot: &Robot,
        values: impl IntoIterator<Item = (&'a str, JointValue)>,
    ) -> Result<Configuration, ConfigError> {
        let tree = robot.tree();
        let mut config = Configuration {
            base_mm: robot
                .floating_base()
                .map_or_else(RigidTransform::identity, |b| b.rest_mm),
            q: vec![0.0; robot.dof_count()],
            warnings: Vec::new(),
        };
        for (name, value) in values {
            let problem = |problem: String| ConfigError::Value {
                joint: name.to_owned(),
                problem,
            };
            if robot.floating_base().is_some_and(|b| b.joint == name) {
                let JointValue::Numbers(v) = value else {
                    return Err(problem(
                        "a floating base takes [x, y, z, qw, qx, qy, qz]".into(),
                    ));
                };
                config.base_mm = base_transform(&v).map_err(problem)?;
                continue;
            }
            let JointValue::Number(v) = value else {
                return Err(problem("expected a number".into()));
            };
            if !v.is_finite() {
                return Err(problem(format!("{v} is not a finite number")));
            }
            match tree.joint_index(name) {
                Some(d) => {
                    let prismatic = matches!(
                        tree.node(tree.dof_nodes()[d]).joint,
                        JointKind::Prismatic { .. }
                    );
                    config.q[d] = if prismatic { v * 1000.0 } else { v };
                }
                None if tree
                    .node_index(name)
                    .is_some_and(|n| tree.node(n).mimic.is_some()) =>
                {
                    config.warnings.push(mmm::Warning::new(
                        mmm::WarningKind::DataDropped,
                        format!(
                            "joint `{name}` is a mimic joint: its value follows its source and {v} is ignored"
                        ),
                    ));
                }
                None => {
                    return Err(ConfigError::UnknownJoint {
                        joint: name.to_owned(),
                        robot: robot.name().to_owned(),
                    })
                }
            }
        }
        Ok(config)
    }
}

/// `[x, y, z, qw, qx, qy, qz]` (m) as a transform in mm.
fn base_transform(v: &[f64]) -> Result<RigidTransform, String> {
    let &[x, y, z, w, i, j, k] = v else {
        return Err(format!(
            "a floating base takes 7 numbers [x, y, z, qw, qx, qy, qz], not {}",
            v.len()
        ));
    };
    if v.iter().any(|n| !n.is_finite()) {
        return Err("a floating base needs finite numbers".into());
    }
    let q = UnitQuaternion::try_new(Quaternion::new(w, i, j, k), 1e-12)
        .ok_or("the floating base's quaternion is zero")?;
    Ok(RigidTransform::from_parts(
        Translation3::new(x * 1000.0, y * 1000.0, z * 1000.0),
        q.to_rotation_matrix(),
    ))
}
