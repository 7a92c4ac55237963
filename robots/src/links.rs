//! A robot's links over a robot motion: each link's world pose per frame after forward
//! kinematics, for the viewer's robot tracks and the MCAP export's `/tf` and `/skeleton`.

use mmm::kinematics::motion::{joints_not_in, Missing, MotionFk};
use mmm::kinematics::RigidTransform;
use mmm::{Motion, Warning, WarningKind};

use crate::Robot;

/// The world pose of every link of a robot in every frame of a motion, with the joint values
/// that gave them.
///
/// Frame: the MMM world (z up, +y forward); lengths in mm, as in `mmm` kinematics. Poses are
/// stored frames × links (`world[frame * links.len() + link]`).
#[derive(Debug, Clone, PartialEq)]
pub struct LinkTrajectories {
    /// Link names, in the robot's file order.
    pub links: Vec<String>,
    /// The parent link of each link (an index into `links`); `None` for the root, under the world.
    pub parents: Vec<Option<usize>>,
    /// The motion's sample times, s.
    pub times_s: Vec<f64>,
    /// frames × links: each link frame's pose in the world frame (translation in mm).
    pub world: Vec<RigidTransform>,
    /// The robot's joints, in DoF order.
    pub joints: Vec<String>,
    /// frames × joints: the joint values FK used, rad (revolute) or mm (prismatic).
    pub positions: Vec<f64>,
}

impl LinkTrajectories {
    /// FK of `robot` over `motion` (floating base from its `ModelPose`, joints by name from its
    /// `Kinematic` sensors). A sample missing in a frame holds the previous value, and joints of
    /// the motion that the robot lacks are ignored; the warnings returned say so.
    pub fn of(robot: &Robot, motion: &Motion) -> (LinkTrajectories, Vec<Warning>) {
        let tree = robot.tree();
        let t = motion.joint_trajectory();
        let mut warnings = Vec::new();
        let unknown = joints_not_in(tree, &t);
        if !unknown.is_empty() {
            warnings.push(Warning::new(
                WarningKind::DataDropped,
                format!(
                    "motion '{}': joints not in robot {}, ignored: {}",
                    motion.name,
                    robot.name(),
                    unknown.join(", ")
                ),
            ));
        }
        let links = robot.links();
        let mut world = Vec::with_capacity(t.frames() * links.len());
        let mut positions = Vec::with_capacity(t.frames() * robot.dof_count());
        let missing = MotionFk::new(tree, &t, Missing::Hold).for_each(|frame| {
            // Missing::Hold runs FK on every frame, so every frame gets its poses.
            if let Some(ws) = frame.fk {
                world.extend(links.iter().map(|&(_, node)| *ws.node_world(node)));
                positions.extend_from_slice(frame.q);
            }
        });
        let held = missing.frames;
        if held > 0 {
            warnings.push(Warning::new(
                WarningKind::ValueClamped,
                format!(
                    "motion '{}': {held} frames with missing samples held the previous values",
                    motion.name
                ),
            ));
        }
        let trajectories = LinkTrajectories {
            links: links.iter().map(|(name, _)| name.clone()).collect(),
            parents: parent_links(robot),
            times_s: t.timesteps_s,
            world,
            joints: robot.joint_names().map(str::to_owned).collect(),
            positions,
        };
        (trajectories, warnings)
    }

    /// The number of frames.
    pub fn frames(&self) -> usize {
        self.times_s.len()
    }
}

/// The nearest ancestor of each link that is a link itself (the tree also holds joint nodes).
fn parent_links(robot: &Robot) -> Vec<Option<usize>> {
    let nodes = robot.tree().nodes();
    let link_of_node = |node: usize| robot.links().iter().position(|&(_, n)| n == node);
    robot
        .links()
        .iter()
        .map(|&(_, node)| {
            let mut up = nodes[node].parent;
            while let Some(p) = up {
                if let Some(link) = link_of_node(p) {
                    return Some(link);
                }
                up = nodes[p].parent;
            }
            None
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::{load_robot, MimicMode};

    #[test]
    fn every_frame_has_a_pose_per_link_and_the_root_has_no_parent() {
        let g1 = load_robot("g1", MimicMode::Enforce).unwrap();
        let mut motion = Motion {
            name: "still".into(),
            ..Motion::default()
        };
        motion
            .sensors
            .push(mmm::Sensor::Kinematic(mmm::KinematicSensor {
                joints: vec!["left_knee_joint".into(), "no_such_joint".into()],
                timesteps_s: vec![0.0, 0.1, 0.2],
                positions: vec![0.1, 0.0, 0.2, 0.0, f64::NAN, 0.0],
                ..Default::default()
            }));
        let (links, warnings) = LinkTrajectories::of(&g1, &motion);
        assert_eq!(links.frames(), 3);
        assert_eq!(links.world.len(), 3 * links.links.len());
        assert_eq!(links.positions.len(), 3 * g1.dof_count());
        assert_eq!(links.parents.iter().filter(|p| p.is_none()).count(), 1);
        assert!(warnings.iter().any(|w| w.message.contains("no_such_joint")));
        assert!(warnings.iter().any(|w| w.message.contains("held")));
    }
}
