//! A robot motion shown: its links as a page track, and as the MCAP scene of `mmm convert … -o
//! .mcap`. The glue between [`mmm_robots::LinkTrajectories`] and the converters' MCAP
//! [`Scene`](mcap::Scene) lives here so that the converters need no robot crate.

use mmm::Motion;
use mmm_converters::mcap;
use mmm_robots::{LinkTrajectories, MotionRobot};

use nalgebra::Point3;

use crate::geometry::{LinkShape, Mesh};
use crate::page::{Track, AXIS_MM};

/// The robot's links as a page track (world, mm; lines to parent links), with `shapes` on their
/// links (those of links the robot lacks are left out), all frames: the caller keeps those a page
/// shows with [`Track::for_page`].
pub fn page_track(motion: &Motion, links: &LinkTrajectories, shapes: &[LinkShape]) -> Track {
    let shapes: Vec<(usize, Mesh)> = shapes
        .iter()
        .filter_map(|s| {
            let link = links.links.iter().position(|l| *l == s.link)?;
            Some((link, s.mesh.clone()))
        })
        .collect();
    let mut track = Track {
        shapes,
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
    };
    track.axes_mm = axis_tips(links, &track.shaped_points());
    track
}

/// frames × `points` × [x tip, y tip] of the link frames ([`crate::page::AXIS_MM`] out).
fn axis_tips(links: &LinkTrajectories, points: &[usize]) -> Vec<Option<[f64; 3]>> {
    let n = links.links.len();
    if points.is_empty() || n == 0 {
        return Vec::new();
    }
    let tips = [
        Point3::new(AXIS_MM, 0.0, 0.0),
        Point3::new(0.0, AXIS_MM, 0.0),
    ];
    links
        .world
        .chunks(n)
        .flat_map(|frame| {
            points.iter().flat_map(move |&p| {
                tips.map(|tip| {
                    let w = frame[p] * tip;
                    Some([w.x, w.y, w.z])
                })
            })
        })
        .collect()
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
