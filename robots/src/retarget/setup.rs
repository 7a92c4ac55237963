//! Setting a retargeter up: the robot's joints and TCPs paired with the human's, the axes
//! between the two, limb lengths and the position scale, and the DoFs the objective moves.

use nalgebra::{Matrix3, Vector3};

use mmm::kinematics::{AttachedPoint, KinematicTree, ModelPose};
use mmm::solve::Bounds;

use super::error::RetargetError;
use crate::contact::{ContactThresholds, GroundMode};
use crate::ground::{FootTcp, Grounding};
use crate::profile::{Profile, RootMode, Scale};
use crate::robot::Robot;

/// The MMM human as the source of a retargeting: the scaled reference model with the TCP points.
#[derive(Debug, Clone)]
pub struct Human {
    /// The scaled reference model with the profile's TCP points attached; lengths in mm.
    pub tree: KinematicTree,
    /// Body height the model is scaled to, m.
    pub height_m: f64,
}

impl Human {
    /// The reference model scaled to a subject of `height_m` (mass is irrelevant here).
    pub fn reference(height_m: f64) -> Human {
        Human {
            tree: mmm::model::scaled_reference_model(height_m, 1.0),
            height_m,
        }
    }
}

/// Body height (m) of the human assumed when a motion does not give one: the mean KIT subject is
/// about 1.75 m. Deliberately not [`mmm::model::DEFAULT_HEIGHT_M`] (the unscaled model that
/// exports fall back to, as MMMTools does): the retargeter needs a plausible person, whose reach and
/// hip height it maps onto the robot, and its results for motions without a height depend on it.
pub const ASSUMED_HUMAN_HEIGHT_M: f64 = 1.75;

impl Human {
    /// The scaled reference model for a motion: its height ([`mmm::Motion::height_m`]), or
    /// [`ASSUMED_HUMAN_HEIGHT_M`] (second value `false`) when it has none or a non-positive one.
    pub fn for_motion(motion: &mmm::Motion) -> (Human, bool) {
        let height = motion.height_m().filter(|h| h.is_finite() && *h > 0.0);
        (
            Human::reference(height.unwrap_or(ASSUMED_HUMAN_HEIGHT_M)),
            height.is_some(),
        )
    }
}

/// A prepared retargeting of one human model onto one robot with one profile.
#[derive(Debug)]
pub struct Retargeter {
    pub(super) robot: Robot,
    pub(super) human: KinematicTree,
    pub(super) pairs: Vec<JointPair>,
    pub(super) tcps: Vec<TcpPoints>,
    /// MMM axes → robot axes.
    pub(super) align: Matrix3<f64>,
    pub(super) position_scale: f64,
    pub(super) arm_length_mm: f64,
    /// Bounds of the optimised parameters (the free DoFs, in order).
    pub(super) bounds: Bounds,
    pub(super) profile: Profile,
    pub(super) human_hip_height_mm: f64,
    /// Robot DoFs that some term depends on: the optimised parameters, ascending.
    pub(super) free: Vec<usize>,
    /// A full joint vector with every locked DoF at its rest value (0 clamped into its limits).
    pub(super) rest_q: Vec<f64>,
    /// Sole points of the feet, when the robot has a floating base and feet.
    pub(super) grounding: Option<Grounding>,
    /// How the motion is placed on the floor.
    pub(super) ground: GroundMode,
    /// Weight of the stance-foot pins (0: contacts detected and reported, feet not pinned).
    pub(super) contact_weight: f64,
    /// Thresholds of the contact detection on the human's soles.
    pub(super) contact_thresholds: ContactThresholds,
}

/// Weight of the stance-foot pins relative to the TCP term (1: a pin error of d mm costs as much
/// as a TCP error of d mm of a profile with `tcp_weight = 1` and one TCP). Chosen on the corpus
/// walk (BENCHMARKS.md): 0.1 cuts foot skate 11–13× on G1 and H1 with the mean TCP error
/// 0.3–6 % worse; 1 cuts it 40–50× but costs H1 22 % (its feet follow the human's within 1 mm
/// without pins, so every mm the pins take counts).
pub const DEFAULT_CONTACT_WEIGHT: f64 = 0.1;

impl Retargeter {
    /// Resolves the profile's names against the human model and the robot.
    pub fn new(
        robot: &Robot,
        human: &Human,
        profile: &Profile,
    ) -> Result<Retargeter, RetargetError> {
        if profile.joints.is_empty() && profile.tcps.is_empty() {
            return Err(profile_error(
                "the profile maps no joint and no TCP: nothing to retarget".into(),
            ));
        }
        let align = alignment(profile.robot_frame.as_deref().unwrap_or("x_forward"))?;
        let (mut robot_tree, mut human_tree, tcps) = attach_tcps(robot, &human.tree, profile)?;
        let grounding = match profile.root {
            RootMode::Floating => {
                let feet: Vec<FootTcp> = tcps
                    .iter()
                    .map(|t| FootTcp {
                        name: t.name.clone(),
                        human_point: t.human,
                        robot_point: t.robot,
                    })
                    .collect();
                Grounding::attach(
                    &mut human_tree,
                    human.height_m,
                    &mut robot_tree,
                    profile.base_height_m,
                    &feet,
                )?
            }
            _ => None,
        };
        let mut robot = Robot::with_points(robot, robot_tree.points().to_vec())?;
        if let Some(a) = profile.acceleration_limit {
            let limits = robot
                .acceleration_limits()
                .iter()
                .map(|&own| if own.is_finite() { own } else { a })
                .collect();
            robot.set_acceleration_limits(limits);
        }
        let pairs = resolve_joints(&robot, &human_tree, profile, &align)?;
        let limbs = limb_lengths(&robot, &human_tree, &tcps, profile);
        let arm = arm_lengths(&limbs, profile);
        let position_scale = match profile.position_scale {
            Scale::Value(v) => v,
            Scale::Auto(_) => match arm {
                Some((r, h)) if h > 0.0 => r / h,
                _ => robot_height_ratio(profile, human.height_m),
            },
        };
        let arm_length_mm = arm.map_or(0.35 * human.height_m * 1000.0 * position_scale, |(r, _)| r);
        let mut tcps = tcps;
        for (t, limb) in tcps.iter_mut().zip(&limbs) {
            t.scale = match (profile.limb_scaling, limb) {
                (true, Some((r, h))) => r / h,
                _ => position_scale,
            };
        }
        let is_free = free_dofs(&robot, &pairs, &tcps);
        let free: Vec<usize> = (0..is_free.len()).filter(|&d| is_free[d]).collect();
        let mut pairs = pairs;
        for p in &mut pairs {
            p.param = free.iter().position(|&d| d == p.robot).unwrap_or(0);
        }
        let tree = robot.tree();
        let (lo, hi) = (tree.lower_limits(), tree.upper_limits());
        let rest_q = (0..tree.dof_count())
            .map(|d| 0.0f64.clamp(lo[d], hi[d]))
            .collect();
        let bounds = Bounds::new(
            free.iter().map(|&d| lo[d]).collect(),
            free.iter().map(|&d| hi[d]).collect(),
        )?;
        Ok(Retargeter {
            robot,
            human: human_tree,
            pairs,
            tcps,
            align,
            position_scale,
            arm_length_mm,
            bounds,
            profile: profile.clone(),
            human_hip_height_mm: mmm::model::NORMALISED_HIP_HEIGHT_MM * human.height_m,
            free,
            rest_q,
            grounding,
            ground: GroundMode::default(),
            contact_weight: DEFAULT_CONTACT_WEIGHT,
            contact_thresholds: ContactThresholds::default(),
        })
    }

    /// The same retargeter placing the motion on the floor by `mode` (default
    /// [`GroundMode::PerContact`]).
    pub fn with_ground(mut self, mode: GroundMode) -> Retargeter {
        self.ground = mode;
        self
    }

    /// The same retargeter with stance-foot pins of weight `weight` (≥ 0; 0 turns them off,
    /// contacts are still detected and measured; default [`DEFAULT_CONTACT_WEIGHT`]).
    pub fn with_contact_weight(mut self, weight: f64) -> Retargeter {
        self.contact_weight = weight.max(0.0);
        self
    }

    /// The same retargeter detecting contacts with `thresholds`.
    pub fn with_contact_thresholds(mut self, thresholds: ContactThresholds) -> Retargeter {
        self.contact_thresholds = thresholds;
        self
    }

    /// How the motion is placed on the floor.
    pub fn ground_mode(&self) -> GroundMode {
        self.ground
    }

    /// The robot with the TCP points attached.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// Robot/human size ratio applied to positions.
    pub fn position_scale(&self) -> f64 {
        self.position_scale
    }

    /// The robot arm length used to normalise the TCP term, mm.
    pub fn arm_length_mm(&self) -> f64 {
        self.arm_length_mm
    }

    /// The resolved joint map: (MMM joint, robot joint, sign, scale, offset), signs inferred where
    /// the profile gives none.
    pub fn joint_map(&self) -> Vec<(String, String, f64, f64, f64)> {
        let robot_names: Vec<&str> = self.robot.joint_names().collect();
        let human_names: Vec<&str> = self.human.joint_names().collect();
        self.pairs
            .iter()
            .map(|p| {
                (
                    human_names[p.human].to_owned(),
                    robot_names[p.robot].to_owned(),
                    p.sign,
                    p.scale,
                    p.offset,
                )
            })
            .collect()
    }

    /// Number of robot DoFs the optimisation moves (the others stay locked).
    pub fn free_dof_count(&self) -> usize {
        self.free.len()
    }
}

/// A resolved joint pair.
#[derive(Debug, Clone, Copy)]
pub(super) struct JointPair {
    /// Human DoF index.
    pub(super) human: usize,
    /// Robot DoF index.
    pub(super) robot: usize,
    /// Index among the optimised parameters (the free DoFs).
    pub(super) param: usize,
    pub(super) sign: f64,
    pub(super) scale: f64,
    pub(super) offset: f64,
    pub(super) weight: f64,
}

/// A resolved TCP pair: point indices in the human and robot trees.
#[derive(Debug, Clone)]
pub(super) struct TcpPoints {
    pub(super) name: String,
    pub(super) human: usize,
    pub(super) human_anchor: Option<usize>,
    pub(super) robot: usize,
    pub(super) robot_anchor: Option<usize>,
    pub(super) weight: f64,
    /// Robot/human scale of this pair's vector (per limb, or the global position scale).
    pub(super) scale: f64,
}

pub(super) fn profile_error(message: String) -> RetargetError {
    RetargetError::Profile(message)
}

/// `x_forward` (URDF: +x forward, +y left) or `mmm` (+x right, +y forward).
pub(super) fn alignment(robot_frame: &str) -> Result<Matrix3<f64>, RetargetError> {
    match robot_frame {
        // robot x = MMM y (forward), robot y = −MMM x (left), z up in both.
        "x_forward" => Ok(Matrix3::new(0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0)),
        "mmm" => Ok(Matrix3::identity()),
        other => Err(profile_error(format!(
            "robot_frame = {other:?}: expected \"x_forward\" or \"mmm\""
        ))),
    }
}

/// A point on a named node or marker of `tree`, with an extra offset (mm, node frame).
pub(super) fn point_on(
    tree: &KinematicTree,
    name: &str,
    offset_mm: Vector3<f64>,
    label: &str,
) -> Option<AttachedPoint> {
    if let Some(node) = tree.node_index(name) {
        return Some(AttachedPoint {
            name: label.to_owned(),
            node,
            offset_mm,
        });
    }
    let marker = tree.point(tree.point_index(name)?);
    Some(AttachedPoint {
        name: label.to_owned(),
        node: marker.node,
        offset_mm: marker.offset_mm + offset_mm,
    })
}

pub(super) fn robot_height_ratio(profile: &Profile, human_height_m: f64) -> f64 {
    profile.base_height_m.map_or(1.0, |h| {
        h / (mmm::model::NORMALISED_HIP_HEIGHT_MM / 1000.0 * human_height_m)
    })
}

type Attached = (KinematicTree, KinematicTree, Vec<TcpPoints>);

/// Adds every TCP and anchor point to copies of both trees.
pub(super) fn attach_tcps(
    robot: &Robot,
    human: &KinematicTree,
    profile: &Profile,
) -> Result<Attached, RetargetError> {
    let mut human_points = Vec::new();
    let mut robot_points = Vec::new();
    let mut tcps = Vec::new();
    for t in &profile.tcps {
        let mut add_human = |name: &str, offset: Vector3<f64>, label: String| {
            let p = point_on(human, name, offset, &label).ok_or_else(|| {
                profile_error(format!(
                    "tcp {}: `{name}` is no node or marker of the MMM model",
                    t.name
                ))
            })?;
            human_points.push(p);
            Ok::<usize, RetargetError>(human_points.len() - 1)
        };
        let h = add_human(
            &t.mmm,
            Vector3::from(t.mmm_offset_mm),
            format!("{}:human", t.name),
        )?;
        let ha = match &t.mmm_anchor {
            Some(a) => Some(add_human(
                a,
                Vector3::zeros(),
                format!("{}:human_anchor", t.name),
            )?),
            None => None,
        };
        let mut add_robot = |name: &str, offset_m: [f64; 3], label: String| {
            let node = robot.link_node(name).ok_or_else(|| {
                profile_error(format!(
                    "tcp {}: `{name}` is no link of robot {}",
                    t.name,
                    robot.name()
                ))
            })?;
            robot_points.push(AttachedPoint {
                name: label,
                node,
                offset_mm: Vector3::from(offset_m) * 1000.0,
            });
            Ok::<usize, RetargetError>(robot_points.len() - 1)
        };
        let r = add_robot(&t.robot, t.offset_m, format!("{}:robot", t.name))?;
        let ra = match &t.robot_anchor {
            Some(a) => Some(add_robot(a, [0.0; 3], format!("{}:robot_anchor", t.name))?),
            None => None,
        };
        tcps.push(TcpPoints {
            name: t.name.clone(),
            human: h,
            human_anchor: ha,
            robot: r,
            robot_anchor: ra,
            weight: t.weight,
            scale: 1.0, // set once the limb lengths are known
        });
    }
    let robot_tree = KinematicTree::new(robot.tree().nodes().to_vec(), robot_points)?;
    let human_tree = KinematicTree::new(human.nodes().to_vec(), human_points)?;
    Ok((robot_tree, human_tree, tcps))
}

/// Joint pairs with names resolved; a missing sign is inferred from the joint axes.
pub(super) fn resolve_joints(
    robot: &Robot,
    human: &KinematicTree,
    profile: &Profile,
    align: &Matrix3<f64>,
) -> Result<Vec<JointPair>, RetargetError> {
    let axes = ReferenceAxes::new(robot, human, profile, align)?;
    let mut pairs = Vec::new();
    for j in &profile.joints {
        let human_dof = human.joint_index(&j.mmm).ok_or_else(|| {
            profile_error(format!("joint {}: not a joint of the MMM model", j.mmm))
        })?;
        let robot_dof = robot.tree().joint_index(&j.robot).ok_or_else(|| {
            profile_error(format!(
                "joint {} → {}: not a (non-mimic) joint of robot {}",
                j.mmm,
                j.robot,
                robot.name()
            ))
        })?;
        let sign = match j.sign {
            Some(s) => s,
            None => axes.sign(human_dof, robot_dof).ok_or_else(|| {
                profile_error(format!(
                    "joint {} → {}: the axes are not parallel in the reference pose; give `sign`",
                    j.mmm, j.robot
                ))
            })?,
        };
        pairs.push(JointPair {
            human: human_dof,
            robot: robot_dof,
            param: 0, // set once the free DoFs are known
            sign,
            scale: j.scale,
            offset: j.offset,
            weight: j.weight,
        });
    }
    Ok(pairs)
}

/// World joint axes of both models in the reference pose: the robot at zero, the human at the
/// angles that map to robot zero for the pairs with an explicit sign and an offset (e.g. robots
/// whose zero pose has the elbows bent).
pub(super) struct ReferenceAxes {
    pub(super) human: Vec<Vector3<f64>>,
    pub(super) robot: Vec<Vector3<f64>>,
}

impl ReferenceAxes {
    pub(super) fn new(
        robot: &Robot,
        human: &KinematicTree,
        profile: &Profile,
        align: &Matrix3<f64>,
    ) -> Result<Self, RetargetError> {
        let qh = reference_human_pose(human, profile);
        let human_axes = world_axes(human, &qh)
            .into_iter()
            .map(|a| align * a)
            .collect();
        let robot_axes = world_axes(robot.tree(), &vec![0.0; robot.dof_count()]);
        Ok(ReferenceAxes {
            human: human_axes,
            robot: robot_axes,
        })
    }

    pub(super) fn sign(&self, human: usize, robot: usize) -> Option<f64> {
        let dot = self.human[human].dot(&self.robot[robot]);
        (dot.abs() > 0.7).then_some(dot.signum())
    }
}

pub(super) fn world_axes(tree: &KinematicTree, q: &[f64]) -> Vec<Vector3<f64>> {
    let mut ws = tree.workspace();
    tree.forward(&ModelPose::IDENTITY, q, &mut ws);
    tree.dof_nodes()
        .iter()
        .map(|&n| {
            let axis = tree
                .node(n)
                .joint
                .axis()
                .map_or(Vector3::zeros(), |a| a.into_inner());
            ws.node_world(n).rotation.matrix() * axis
        })
        .collect()
}

/// The human pose matching the robot's zero pose: the angles that map to robot zero for the joint
/// pairs with an explicit sign and an offset (robots whose zero pose has the elbows bent, or arms
/// raised), 0 elsewhere.
pub(super) fn reference_human_pose(human: &KinematicTree, profile: &Profile) -> Vec<f64> {
    let mut qh = vec![0.0; human.dof_count()];
    for j in &profile.joints {
        if let (Some(sign), Some(d)) = (j.sign, human.joint_index(&j.mmm)) {
            if j.offset != 0.0 && j.scale != 0.0 {
                qh[d] = -j.offset / (sign * j.scale);
            }
        }
    }
    qh
}

/// Per TCP pair with anchors: (robot, human) anchor→TCP distance in mm, the robot at zero and the
/// human in the matching reference pose (so that a robot standing with bent elbows is not taken
/// for a short-armed one).
pub(super) fn limb_lengths(
    robot: &Robot,
    human: &KinematicTree,
    tcps: &[TcpPoints],
    profile: &Profile,
) -> Vec<Option<(f64, f64)>> {
    let rt = robot.tree();
    let mut rws = rt.workspace();
    rt.forward(&ModelPose::IDENTITY, &vec![0.0; rt.dof_count()], &mut rws);
    let mut hws = human.workspace();
    human.forward(
        &ModelPose::IDENTITY,
        &reference_human_pose(human, profile),
        &mut hws,
    );
    tcps.iter()
        .map(|t| {
            let (ra, ha) = (t.robot_anchor?, t.human_anchor?);
            let r = (rws.point_world_mm(t.robot) - rws.point_world_mm(ra)).norm();
            let h = (hws.point_world_mm(t.human) - hws.point_world_mm(ha)).norm();
            (r > 0.0 && h > 0.0).then_some((r, h))
        })
        .collect()
}

/// (robot, human) arm length in mm: the mean limb length of the pairs marked `arm` (or of all
/// anchored pairs when none is marked).
pub(super) fn arm_lengths(limbs: &[Option<(f64, f64)>], profile: &Profile) -> Option<(f64, f64)> {
    let any_marked = profile.tcps.iter().any(|t| t.arm);
    let chosen: Vec<(f64, f64)> = limbs
        .iter()
        .zip(&profile.tcps)
        .filter(|(_, t)| t.arm || !any_marked)
        .filter_map(|(l, _)| *l)
        .collect();
    if chosen.is_empty() {
        return None;
    }
    let k = chosen.len() as f64;
    Some((
        chosen.iter().map(|c| c.0).sum::<f64>() / k,
        chosen.iter().map(|c| c.1).sum::<f64>() / k,
    ))
}

/// Robot DoFs that a joint pair or a TCP point depends on.
pub(super) fn free_dofs(robot: &Robot, pairs: &[JointPair], tcps: &[TcpPoints]) -> Vec<bool> {
    let tree = robot.tree();
    let mut free = vec![false; tree.dof_count()];
    for p in pairs {
        free[p.robot] = true;
    }
    for t in tcps {
        for point in std::iter::once(t.robot).chain(t.robot_anchor) {
            let mut node = Some(tree.point(point).node);
            while let Some(i) = node {
                if let Some(d) = tree.node_dof(i) {
                    free[d] = true;
                }
                if let Some(m) = tree.node(i).mimic {
                    if let Some(d) = tree.node_dof(m.source) {
                        free[d] = true;
                    }
                }
                node = tree.node(i).parent;
            }
        }
    }
    free
}
