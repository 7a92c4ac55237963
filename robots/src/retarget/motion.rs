//! A whole human motion retargeted: the retargeter set up for its subject, the result, and the
//! warnings about what was assumed (the subject's height, a profile written for another robot,
//! feet that could not be pinned). The CLI's `mmm retarget` and the Python package both call this.

use std::path::Path;

use mmm::{Motion, Warning, WarningKind};

use super::{Human, RetargetError, Retargeter, RobotMotion};
use crate::contact::GroundMode;
use crate::profile::Profile;
use crate::Robot;

/// A retargeted motion with its retargeter (whose robot carries the TCP points the report
/// names) and warnings.
#[derive(Debug)]
pub struct Retargeted {
    /// The retargeter the motion was retargeted with.
    pub retargeter: Retargeter,
    /// The robot motion and its quality figures.
    pub result: RobotMotion,
    /// What was assumed or left out, in the order found.
    pub warnings: Vec<Warning>,
}

/// Why a whole motion could not be retargeted.
#[derive(Debug, thiserror::Error)]
pub enum RetargetMotionError {
    /// The profile does not fit the robot or the human model.
    #[error("robot {robot} with its profile")]
    Setup {
        /// The robot's name.
        robot: String,
        /// What does not fit.
        #[source]
        source: RetargetError,
    },
    /// The retargeting itself failed.
    #[error(transparent)]
    Retarget(#[from] RetargetError),
}

/// Retargets `motion` (read from `source`, which warnings name) onto `robot` with `profile`,
/// placed on the floor by `ground`; `smooth` runs the trajectory QP after the per-frame solve.
pub fn retarget_motion(
    robot: &Robot,
    profile: &Profile,
    motion: &Motion,
    source: &Path,
    ground: GroundMode,
    smooth: bool,
) -> Result<Retargeted, RetargetMotionError> {
    let (human, height_given) = Human::for_motion(motion);
    let mut warnings = Vec::new();
    if !height_given {
        warnings.push(Warning::new(
            WarningKind::Guessed,
            format!(
                "{}: motion `{}` gives no subject height; assuming {} m",
                source.display(),
                motion.name,
                human.height_m
            ),
        ));
    }
    // A profile written for another robot works when the joints and links it names exist (a
    // user's copy of a shipped URDF); otherwise the retargeter refuses it below.
    if let Err(mismatch) = profile.check_robot(robot) {
        warnings.push(Warning::new(
            WarningKind::Contradicted,
            format!("{mismatch}: retargeting with it, its joints and links exist"),
        ));
    }
    let retargeter = Retargeter::new(robot, &human, profile)
        .map_err(|source| RetargetMotionError::Setup {
            robot: robot.name().to_owned(),
            source,
        })?
        .with_ground(ground);
    let result = retargeter.retarget(&motion.joint_trajectory(), smooth)?;
    warnings.extend(retargeter.contact_warning(&result));
    Ok(Retargeted {
        retargeter,
        result,
        warnings,
    })
}
