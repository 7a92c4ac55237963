//! Robot motions — a `Model` naming a robot file, as `mmm retarget` writes them — for
//! `mmm convert`, `mmm view` and the exports: the robot loaded with mmm-robots (a shipped robot by
//! the model's file name, else a `.urdf` or Simox `.xml` file beside the motion). Its links over
//! the motion are `mmm_robots::LinkTrajectories`; their page track and MCAP scene are in
//! `mmm_view::robot`.

use std::path::Path;

use mmm::Motion;
use mmm_robots::{MotionRobot, Robot};

/// The robot of a robot motion found beside `motion_path` ([`mmm_robots::robot_of_motion`]).
pub fn robot_model(motion: &Motion, motion_path: &Path) -> anyhow::Result<Option<MotionRobot>> {
    let dir = motion_path.parent().unwrap_or(Path::new("."));
    Ok(mmm_robots::robot_of_motion(motion, Some(dir))?)
}

/// The robot's tree with a point at every link origin, named by the link: what the exports of
/// virtual markers (TRC, C3D, CSV, MCAP markers) write for a robot motion.
pub fn link_point_tree(robot: &Robot) -> anyhow::Result<mmm::kinematics::KinematicTree> {
    let points = robot
        .links()
        .iter()
        .map(|(name, node)| mmm::kinematics::AttachedPoint {
            name: name.clone(),
            node: *node,
            offset_mm: nalgebra::Vector3::zeros(),
        })
        .collect();
    Ok(robot.with_points(points)?.tree().clone())
}
