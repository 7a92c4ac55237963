//! The kinematic model any motion is shown, exported or measured with: a robot motion's robot
//! (with a point at every link origin, its "virtual markers"), else the human model
//! ([`mmm::model::for_motion`]: the reference model scaled to the subject, or the Simox model
//! file the motion names).

use std::path::Path;

use mmm::kinematics::{KinematicTree, TreeError};
use mmm::{Motion, Warning};

use crate::{robot_of_motion, LoadError};

/// Why a motion's model could not be had.
#[derive(Debug, thiserror::Error)]
pub enum MotionModelError {
    /// The robot the motion names could not be loaded.
    #[error(transparent)]
    Robot(#[from] LoadError),
    /// The robot's links could not carry points.
    #[error(transparent)]
    Tree(#[from] TreeError),
    /// The human or Simox model could not be had.
    #[error(transparent)]
    Model(#[from] mmm::model::ModelError),
}

/// The kinematic model of `motion` (files it names are looked for as written, then in
/// `base_dir`), with a warning when nothing gives a human subject's height. `height_m` overrides
/// the motion's height.
pub fn motion_model(
    motion: &Motion,
    base_dir: Option<&Path>,
    height_m: Option<f64>,
) -> Result<(KinematicTree, Option<Warning>), MotionModelError> {
    if let Some(robot) = robot_of_motion(motion, base_dir)? {
        return Ok((robot.robot.link_point_tree()?, None));
    }
    let (tree, height_source) = mmm::model::for_motion(motion, base_dir, height_m)?;
    let default_height = height_source == Some(mmm::model::HeightSource::Default);
    Ok((
        tree,
        default_height.then(|| mmm::model::default_height_warning(motion)),
    ))
}
