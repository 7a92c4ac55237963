//! Feet on the floor: the robot's base height per frame set so that its lowest sole is as high
//! above the floor (z = 0 of the MMM world) as the human's, scaled to the robot.
//!
//! A sole point sits on the floor right under a foot TCP in the standing zero pose: for the human,
//! the reference model with its root at hip height; for the robot, its base at the profile's
//! `base_height_m`, which is the standing base height by definition. The points move rigidly with
//! their foot, so a flat foot on the floor puts its sole point at z = 0 for both. A TCP is a foot
//! when its human point lies in the lowest 15 % of the body in the zero pose.

use mmm::kinematics::{AttachedPoint, FkWorkspace, KinematicTree, ModelPose};
use nalgebra::{Point3, Vector3};

/// Below this fraction of the body height (zero pose) a human TCP point is a foot.
const FOOT_HEIGHT_FRACTION: f64 = 0.15;

/// The sole points of both trees (point indices, one pair per foot).
#[derive(Debug, Clone)]
pub(crate) struct Grounding {
    human_soles: Vec<usize>,
    robot_soles: Vec<usize>,
    /// The TCP name of each foot, in the order of the soles.
    feet: Vec<String>,
}

/// A foot TCP: its name and point in both trees.
pub(crate) struct FootTcp {
    pub name: String,
    pub human_point: usize,
    pub robot_point: usize,
}

impl Grounding {
    /// Attaches a sole point under each foot TCP of both trees (appended to their points), or
    /// `None` when there is no foot or no standing base height to know the robot's floor by.
    pub(crate) fn attach(
        human: &mut KinematicTree,
        human_height_m: f64,
        robot: &mut KinematicTree,
        base_height_m: Option<f64>,
        tcps: &[FootTcp],
    ) -> Result<Option<Grounding>, mmm::kinematics::TreeError> {
        let Some(base_height_m) = base_height_m.filter(|h| *h > 0.0) else {
            return Ok(None);
        };
        let hip_mm = mmm::model::NORMALISED_HIP_HEIGHT_MM * human_height_m;
        let human_stand = ModelPose::new([0.0, 0.0, hip_mm], [0.0; 3]);
        let robot_stand = ModelPose::new([0.0, 0.0, base_height_m * 1000.0], [0.0; 3]);
        let human_zero = vec![0.0; human.dof_count()];
        let robot_rest = rest_pose(robot);
        let human_ws = world(human, &human_stand, &human_zero);
        let robot_ws = world(robot, &robot_stand, &robot_rest);
        let foot_limit_mm = FOOT_HEIGHT_FRACTION * human_height_m * 1000.0;
        let mut human_points = human.points().to_vec();
        let mut robot_points = robot.points().to_vec();
        let mut grounding = Grounding {
            human_soles: Vec::new(),
            robot_soles: Vec::new(),
            feet: Vec::new(),
        };
        for t in tcps {
            if human_ws.point_world_mm(t.human_point).z > foot_limit_mm {
                continue;
            }
            grounding.human_soles.push(human_points.len());
            human_points.push(sole_under(human, &human_ws, t.human_point, "human_sole"));
            grounding.robot_soles.push(robot_points.len());
            robot_points.push(sole_under(robot, &robot_ws, t.robot_point, "robot_sole"));
            grounding.feet.push(t.name.clone());
        }
        if grounding.human_soles.is_empty() {
            return Ok(None);
        }
        *human = KinematicTree::new(human.nodes().to_vec(), human_points)?;
        *robot = KinematicTree::new(robot.nodes().to_vec(), robot_points)?;
        Ok(Some(grounding))
    }

    /// Per foot: its TCP name, its sole point in the human tree and in the robot tree.
    pub(crate) fn feet(&self) -> impl Iterator<Item = (&str, usize, usize)> + '_ {
        self.feet
            .iter()
            .zip(&self.human_soles)
            .zip(&self.robot_soles)
            .map(|((name, &h), &r)| (name.as_str(), h, r))
    }

    /// The base height offset (mm) that puts the robot's lowest sole `scale` times as high above
    /// the floor as the human's, for one frame: robot FK at `base` and `q`, human FK at its
    /// root pose and angles.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn lift_mm(
        &self,
        human: &KinematicTree,
        human_pose: &ModelPose,
        human_q: &[f64],
        robot: &KinematicTree,
        base: &ModelPose,
        q: &[f64],
        scale: f64,
        ws: &mut (FkWorkspace, FkWorkspace),
    ) -> f64 {
        human.forward_points(human_pose, human_q, &mut ws.0);
        robot.forward_points(base, q, &mut ws.1);
        let lowest = |ws: &FkWorkspace, points: &[usize]| {
            points
                .iter()
                .map(|&p| ws.point_world_mm(p).z)
                .fold(f64::INFINITY, f64::min)
        };
        let human_sole = lowest(&ws.0, &self.human_soles);
        let robot_sole = lowest(&ws.1, &self.robot_soles);
        if human_sole.is_finite() && robot_sole.is_finite() {
            scale * human_sole - robot_sole
        } else {
            0.0
        }
    }
}

/// Every DoF at 0 clamped into its limits.
fn rest_pose(tree: &KinematicTree) -> Vec<f64> {
    let (lo, hi) = (tree.lower_limits(), tree.upper_limits());
    (0..tree.dof_count())
        .map(|d| 0.0f64.clamp(lo[d], hi[d]))
        .collect()
}

fn world(tree: &KinematicTree, pose: &ModelPose, q: &[f64]) -> FkWorkspace {
    let mut ws = tree.workspace();
    tree.forward(pose, q, &mut ws);
    ws
}

/// A point on the node of `point`, on the floor (z = 0) right under it in the pose of `ws`.
fn sole_under(tree: &KinematicTree, ws: &FkWorkspace, point: usize, name: &str) -> AttachedPoint {
    let node = tree.point(point).node;
    let above = ws.point_world_mm(point);
    let floor = Point3::new(above.x, above.y, 0.0);
    let local = ws.node_world(node).inverse_transform_point(&floor);
    AttachedPoint {
        name: format!("{}:{name}", tree.point(point).name),
        node,
        offset_mm: Vector3::from(local.coords),
    }
}
