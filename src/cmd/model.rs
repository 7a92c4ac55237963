//! The kinematic model a motion is shown, exported or measured with.

use std::path::Path;

use mmm::{KinematicTree, Motion};

/// The kinematic model of a motion found beside `motion_path` ([`mmm_robots::motion_model`]).
pub fn model_for(
    motion: &Motion,
    motion_path: &Path,
    height: Option<f64>,
    warnings: &mut Vec<mmm::Warning>,
) -> anyhow::Result<KinematicTree> {
    let dir = motion_path.parent().unwrap_or(Path::new("."));
    let (tree, warning) = mmm_robots::motion_model(motion, Some(dir), height)?;
    warnings.extend(warning);
    Ok(tree)
}
