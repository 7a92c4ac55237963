//! The kinematic model a motion is shown, exported or measured with.

use std::path::Path;

use mmm::{KinematicTree, Motion};

/// The kinematic model of a motion: for a robot motion its robot (URDF or Simox, shipped or beside
/// the motion) with a point at every link origin (its "virtual markers"); else
/// [`mmm::model::for_motion`] (the reference model scaled to the subject, with a warning when
/// nothing gives a height, or the Simox model file the motion names).
pub fn model_for(
    motion: &Motion,
    motion_path: &Path,
    height: Option<f64>,
    warnings: &mut Vec<mmm::Warning>,
) -> anyhow::Result<KinematicTree> {
    if let Some(robot) = super::robot_motion::robot_model(motion, motion_path)? {
        return super::robot_motion::link_point_tree(&robot.robot);
    }
    let dir = motion_path.parent().unwrap_or(Path::new("."));
    let (tree, height_source) = mmm::model::for_motion(motion, Some(dir), height)?;
    if height_source == Some(mmm::model::HeightSource::Default) {
        warnings.push(mmm::model::default_height_warning(motion));
    }
    Ok(tree)
}
