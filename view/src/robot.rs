//! A robot motion shown: its links as a page track, and as the MCAP scene of `mmm convert … -o
//! .mcap`. The glue between [`mmm_robots::LinkTrajectories`] and the converters' MCAP
//! [`Scene`](mcap::Scene) lives here so that the converters need no robot crate.

use mmm::Motion;
use mmm_converters::mcap;
use mmm_robots::{LinkTrajectories, MotionRobot};

use crate::page::Track;

/// The robot's links as a page track (world, mm; lines to parent links), all frames: the caller
/// keeps those a page shows with [`Track::for_page`].
pub fn page_track(motion: &Motion, links: &LinkTrajectories) -> Track {
    Track {
        name: motion.name.clone(),
        points: links.links.clone(),
        parents: links.parents.clone(),
        times_s: links.times_s.clone(),
        positions_mm: links
            .world
            .iter()
            .map(|w| {
                let p = w.translation.vector;
                Some([p.x, p.y, p.z])
            })
            .collect(),
        ..Track::default()
    }
}

/// The MCAP scene of a robot motion: the URDF on `/robot_description` (none for Simox robots),
/// link transforms on `/tf` (frame ids = link names, the root link under `world`), the links as
/// a `/skeleton`, the robot's joints on `/joint_states`; metres, radians.
pub fn mcap_scene(model: &MotionRobot, motion: &Motion, links: &LinkTrajectories) -> mcap::Scene {
    let mut scene =
        mcap::Scene::from_world_frames(&links.links, &links.parents, &links.times_s, &links.world);
    scene.joint_states = (!links.joints.is_empty()).then(|| mcap::JointStates {
        names: links.joints.clone(),
        times_s: links.times_s.clone(),
        positions: links.positions.clone(),
    });
    scene.robot = model.urdf.as_ref().map(|urdf| mcap::RobotDescription {
        name: model.robot.name().to_owned(),
        urdf: urdf.clone(),
    });
    scene.metadata.insert("motion".into(), motion.name.clone());
    scene
        .metadata
        .insert("robot".into(), model.robot.name().to_owned());
    scene.metadata.insert(
        "frame".into(),
        "MMM world: z up, +y forward; metres, radians".into(),
    );
    scene
}
