//! Robot motions — a `Model` naming a robot file, as `mmm retarget` writes them — for
//! `mmm convert … -o .mcap` and `mmm view`: the robot loaded with mmm-robots (a shipped robot by
//! the model's file name, else a `.urdf` or Simox `.xml` file beside the motion) and its links
//! after forward kinematics per frame (floating base from `ModelPose`, joints by name from the
//! `Kinematic` sensor).

use std::path::Path;

use mmm::kinematics::motion::{joints_not_in, Missing, MotionFk};
use mmm::kinematics::RigidTransform;
use mmm::Motion;
use mmm_converters::mcap;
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

/// A robot's links over a motion: world transforms (mm) after FK per frame.
pub struct LinkFrames {
    pub links: Vec<String>,
    /// The parent link of each link; `None` for the root (under `world`).
    pub parents: Vec<Option<usize>>,
    pub times_s: Vec<f64>,
    /// frames × links, world frame, mm.
    pub world: Vec<RigidTransform>,
    /// The robot's joints (DoF order) and their values per frame (frames × joints; rad, or mm
    /// for prismatic joints).
    pub joints: Vec<String>,
    pub positions: Vec<f64>,
}

impl LinkFrames {
    /// FK of `robot` over `motion`. A sample missing in a frame holds the previous value (with a
    /// warning); joints of the motion the robot lacks are ignored (with a warning).
    pub fn of(robot: &Robot, motion: &Motion, warnings: &mut Vec<mmm::Warning>) -> LinkFrames {
        let tree = robot.tree();
        let t = motion.joint_trajectory();
        let unknown = joints_not_in(tree, &t);
        if !unknown.is_empty() {
            warnings.push(mmm::Warning::new(
                mmm::WarningKind::DataDropped,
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
            // Missing::Hold runs FK on every frame.
            if let Some(ws) = frame.fk {
                world.extend(links.iter().map(|&(_, node)| *ws.node_world(node)));
                positions.extend_from_slice(frame.q);
            }
        });
        let held = missing.frames;
        if held > 0 {
            warnings.push(mmm::Warning::new(
                mmm::WarningKind::ValueClamped,
                format!(
                    "motion '{}': {held} frames with missing samples held the previous values",
                    motion.name
                ),
            ));
        }
        LinkFrames {
            links: links.iter().map(|(name, _)| name.clone()).collect(),
            parents: parent_links(robot),
            times_s: t.timesteps_s,
            world,
            joints: robot.joint_names().map(str::to_owned).collect(),
            positions,
        }
    }
}

/// The nearest ancestor of each link that is a link itself.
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

/// The MCAP scene of a robot motion: the URDF on `/robot_description` (none for Simox robots),
/// link transforms on `/tf` (frame ids = link names, the root link under `world`), the links as
/// a `/skeleton`, the robot's joints on `/joint_states`.
pub fn mcap_scene(model: &MotionRobot, motion: &Motion, frames: &LinkFrames) -> mcap::Scene {
    let n = frames.links.len();
    let mut local = Vec::with_capacity(frames.world.len());
    let mut positions_m = Vec::with_capacity(frames.world.len());
    for frame in frames.world.chunks(n.max(1)) {
        for (world, parent) in frame.iter().zip(&frames.parents) {
            let relative = match parent {
                Some(p) => frame[*p].inverse() * world,
                None => *world,
            };
            let translation_m = relative.translation.vector / 1000.0;
            local.push(mcap::LocalTransform::new(
                translation_m,
                relative.rotation.matrix(),
            ));
            let p = world.translation.vector / 1000.0;
            positions_m.push([p.x, p.y, p.z]);
        }
    }
    let bones = frames
        .parents
        .iter()
        .enumerate()
        .filter_map(|(link, parent)| parent.map(|p| (p, link)))
        .collect();
    let mut scene = mcap::Scene {
        transforms: Some(mcap::TransformTrack {
            frames: frames.links.clone(),
            parents: frames.parents.clone(),
            times_s: frames.times_s.clone(),
            local,
        }),
        skeleton: Some(mcap::Skeleton3d {
            joints: frames.links.clone(),
            bones,
            times_s: frames.times_s.clone(),
            positions_m,
        }),
        joint_states: (!frames.joints.is_empty()).then(|| mcap::JointStates {
            names: frames.joints.clone(),
            times_s: frames.times_s.clone(),
            positions: frames.positions.clone(),
        }),
        robot: model.urdf.as_ref().map(|urdf| mcap::RobotDescription {
            name: model.robot.name().to_owned(),
            urdf: urdf.clone(),
        }),
        ..mcap::Scene::default()
    };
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

/// The robot's links as a page track (world, mm; lines to parent links).
pub fn view_track(motion: &Motion, frames: &LinkFrames) -> crate::view::Track {
    crate::view::Track {
        name: motion.name.clone(),
        points: frames.links.clone(),
        parents: frames.parents.clone(),
        times_s: frames.times_s.clone(),
        positions_mm: frames
            .world
            .iter()
            .map(|w| {
                let p = w.translation.vector;
                Some([p.x, p.y, p.z])
            })
            .collect(),
    }
}
