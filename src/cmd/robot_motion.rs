//! Robot motions — a `Model` naming a robot file, as `mmm retarget` writes them — for
//! `mmm convert`, `mmm view` and the exports: the robot loaded with mmm-robots (a shipped robot by
//! the model's file name, else a `.urdf` or Simox `.xml` file beside the motion). Its links over
//! the motion are `mmm_robots::LinkTrajectories`; their page track and MCAP scene are in
//! `mmm_view::robot`.

use std::path::Path;

use mmm::Motion;
use mmm_robots::MotionRobot;

/// The robot of a robot motion found beside `motion_path` ([`mmm_robots::robot_of_motion`]).
pub fn robot_model(motion: &Motion, motion_path: &Path) -> anyhow::Result<Option<MotionRobot>> {
    let dir = motion_path.parent().unwrap_or(Path::new("."));
    Ok(mmm_robots::robot_of_motion(motion, Some(dir))?)
}
