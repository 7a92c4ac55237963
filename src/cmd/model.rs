//! The kinematic model a motion is shown, exported or measured with.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use mmm::{KinematicTree, Motion, MotionKind};

/// The kinematic model of a motion: the built-in reference model scaled to the subject for human
/// motions; for a robot motion its robot (URDF or Simox, shipped or beside the motion) with a
/// point at every link origin (its "virtual markers"); else the Simox model file the motion names
/// (looked up beside the motion file too, since real files carry foreign absolute paths).
pub fn model_for(
    motion: &Motion,
    motion_path: &Path,
    height: Option<f64>,
    warnings: &mut Vec<mmm::Warning>,
) -> anyhow::Result<KinematicTree> {
    if motion.kind() == MotionKind::Human {
        let (model, height_known) = mmm::model::scaled_for_motion(motion, height);
        if !height_known {
            warnings.push(mmm::Warning::new(
                mmm::WarningKind::Guessed,
                format!(
                    "motion '{}' has no Height: using the unscaled model (1 m), as MMMTools does",
                    motion.name
                ),
            ));
        }
        return Ok(model);
    }
    if let Some(robot) = super::robot_motion::robot_model(motion, motion_path)? {
        return super::robot_motion::link_point_tree(&robot.robot);
    }
    let Some(model) = &motion.model else {
        bail!("motion '{}' names no model", motion.name);
    };
    let dir = motion_path.parent().unwrap_or(Path::new("."));
    let candidates = [
        PathBuf::from(&model.path),
        dir.join(&model.path),
        dir.join(model.basename()),
    ];
    let found = candidates.iter().find(|p| p.is_file()).with_context(|| {
        format!(
            "model '{}' of motion '{}' not found (looked beside {})",
            model.path,
            motion.name,
            motion_path.display()
        )
    })?;
    Ok(mmm::model::simox::load_file(found)?)
}
