//! Tolerant URDF loading: a pre-pass removes what kinematics never needs, urdf-rs parses the rest,
//! and the joints become a [`KinematicTree`] in mm.
//!
//! Real URDFs carry `<material>` without a name, `<texture/>` without a file name, `<gazebo>`,
//! `<transmission>` and `<mujoco>` blocks and references to meshes that are not shipped. urdf-rs
//! rejects some of these, and none of them matters for kinematics, so [`strip_for_kinematics`] drops
//! `<visual>`, `<collision>`, `<material>`, `<gazebo>`, `<transmission>` and `<mujoco>` elements (with
//! everything inside) before parsing; trailing NUL bytes (bullet's humanoid) are removed too. Meshes
//! are therefore never looked at.
//!
//! Joint types: `revolute` (limits in rad), `continuous` (unbounded), `prismatic` (limits in m,
//! converted to mm), `fixed`. `floating`, `planar` and `spherical` are an error naming the joint:
//! silently fixing them (as the k crate does) would give wrong kinematics. A floating base is not a
//! joint of the file: the retargeter places the root link with a [`mmm::ModelPose`].
//!
//! Mimic joints (`<mimic joint multiplier offset>`): with [`MimicMode::Enforce`] a mimic joint follows
//! its source (`value = multiplier · source + offset`, chains of mimics composed), as the robot's
//! hardware does; with [`MimicMode::Independent`] every mimic joint is a DoF of its own, which is
//! pinocchio's default.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Translation3, Unit, Vector3};
use quick_xml::events::Event;

use mmm::kinematics::{JointKind, KinematicTree, Limits, Node, RigidTransform};

use crate::robot::{Robot, RobotSource};

/// How mimic joints of a URDF are treated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MimicMode {
    /// A mimic joint follows its source joint: it is not a DoF.
    #[default]
    Enforce,
    /// Every mimic joint is an independent DoF (pinocchio's default).
    Independent,
}

/// Why a URDF could not be loaded. Every variant names the file (or `<string>`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read, is no well-formed XML or has no `<robot>` root.
    #[error(transparent)]
    File(#[from] crate::FileError),
    /// Well-formed XML that urdf-rs rejects (a missing attribute, a value of the wrong form).
    #[error("{file}: not a valid URDF: {message}")]
    Parse {
        /// The URDF file, or `<string>`.
        file: String,
        /// urdf-rs's message.
        message: String,
    },
    /// A joint of a type other than revolute, continuous, prismatic or fixed (`floating`,
    /// `planar`, …).
    #[error("{file}: joint `{joint}` has type `{kind}`, which is not a standard 1-DoF URDF joint (revolute, continuous, prismatic, fixed); refusing to guess")]
    UnsupportedJoint {
        /// The URDF file, or `<string>`.
        file: String,
        /// The joint's name.
        joint: String,
        /// Its `type` as written.
        kind: String,
    },
    /// A joint is unusable: defined twice, an undefined parent or child link, a non-finite origin,
    /// a zero axis, bad limits, or a mimic of no joint, of a joint that does not move or in a
    /// cycle.
    #[error("{file}: joint `{joint}`: {problem}")]
    Joint {
        /// The URDF file, or `<string>`.
        file: String,
        /// The joint's name.
        joint: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The links and joints do not form one tree (no single root link, a link that is the child
    /// of two joints).
    #[error("{file}: {problem}")]
    Structure {
        /// The URDF file, or `<string>`.
        file: String,
        /// What is wrong.
        problem: String,
    },
    /// Elements nest deeper than [`MAX_DEPTH`].
    #[error("{file}: element at byte {offset} nests deeper than {max} elements")]
    TooDeep {
        /// The URDF file, or `<string>`.
        file: String,
        /// Byte offset of the element too deep, 0-based.
        offset: u64,
        /// The nesting limit.
        max: usize,
    },
    /// A link is unusable (defined twice).
    #[error("{file}: link `{link}`: {problem}")]
    Link {
        /// The URDF file, or `<string>`.
        file: String,
        /// The link's name.
        link: String,
        /// What is wrong with it.
        problem: String,
    },
}

/// Deepest element nesting accepted, as in the MMM reader; real URDFs nest 4–5 deep.
pub const MAX_DEPTH: usize = 256;

/// Elements that kinematics never needs (removed with their content before parsing).
const IGNORED_ELEMENTS: [&str; 6] = [
    "visual",
    "collision",
    "material",
    "gazebo",
    "transmission",
    "mujoco",
];

/// Loads a URDF file.
pub fn load_file(path: impl AsRef<Path>, mimic: MimicMode) -> Result<Robot, UrdfError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let bytes = mmm::file::read_regular(path, mmm::file::MAX_MODEL_BYTES).map_err(|source| {
        crate::FileError::Io {
            file: file.clone(),
            source,
        }
    })?;
    let text = String::from_utf8_lossy(&bytes);
    load_str_named(&text, &file, mimic, RobotSource::File(path.to_path_buf()))
}

/// Loads a URDF from a string; errors name `<string>`.
pub fn load_str(xml: &str, mimic: MimicMode) -> Result<Robot, UrdfError> {
    load_str_named(
        xml,
        "<string>",
        mimic,
        RobotSource::Embedded(PathBuf::new()),
    )
}

/// Loads a URDF from a string; errors name `file`.
pub(crate) fn load_str_named(
    xml: &str,
    file: &str,
    mimic: MimicMode,
    source: RobotSource,
) -> Result<Robot, UrdfError> {
    let stripped = strip_for_kinematics(xml, file)?;
    let parsed = urdf_rs::read_from_string(&stripped).map_err(|e| {
        // urdf-rs does not say where; find the element ourselves for a useful message.
        match locate_bad_number(&stripped) {
            Some((owner, problem)) => UrdfError::Joint {
                file: file.to_owned(),
                joint: owner,
                problem,
            },
            None => UrdfError::Parse {
                file: file.to_owned(),
                message: e.to_string(),
            },
        }
    })?;
    build(&parsed, file, mimic, source)
}

/// The URDF without the elements kinematics does not need (see the module docs) and without
/// trailing NUL bytes; comments and processing instructions are dropped too.
pub fn strip_for_kinematics(xml: &str, file: &str) -> Result<String, UrdfError> {
    let xml = xml.trim_end_matches(['\0', '\r', '\n', ' ', '\t']);
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut writer = quick_xml::Writer::new(Vec::with_capacity(xml.len()));
    let mut skip_depth = 0usize;
    let mut depth = 0usize;
    let mut seen_root = false;
    let xml_error = |offset: u64, message: String| {
        UrdfError::from(crate::FileError::Xml {
            file: file.to_owned(),
            offset,
            message,
        })
    };
    loop {
        let before = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| xml_error(reader.error_position(), e.to_string()))?;
        if let Event::Start(e) | Event::Empty(e) = &event {
            if !seen_root {
                seen_root = true;
                check_root(e.name().as_ref(), file)?;
            }
        }
        let keep = match &event {
            Event::Eof => break,
            Event::Start(e) => {
                // urdf-rs deserialises recursively: deep nesting must stop here, not overflow the
                // stack there.
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(UrdfError::TooDeep {
                        file: file.to_owned(),
                        offset: before,
                        max: MAX_DEPTH,
                    });
                }
                if skip_depth > 0 || IGNORED_ELEMENTS.contains(&e.local_name().as_ref()) {
                    skip_depth += 1;
                }
                skip_depth == 0
            }
            Event::End(_) => {
                depth = depth.saturating_sub(1);
                let keep = skip_depth == 0;
                skip_depth = skip_depth.saturating_sub(1);
                keep
            }
            Event::Empty(e) => {
                skip_depth == 0 && !IGNORED_ELEMENTS.contains(&e.local_name().as_ref())
            }
            Event::Comment(_) | Event::PI(_) | Event::DocType(_) => false,
            _ => skip_depth == 0,
        };
        if keep {
            writer
                .write_event(event)
                .map_err(|e| xml_error(reader.buffer_position(), e.to_string()))?;
        }
    }
    String::from_utf8(writer.into_inner()).map_err(|e| xml_error(0, e.to_string()))
}

/// The root element must be `<robot>` (urdf-rs takes any name).
fn check_root(name: &str, file: &str) -> Result<(), UrdfError> {
    if name == "robot" {
        return Ok(());
    }
    Err(crate::FileError::wrong_root(file, name, "robot").into())
}

/// The joint or link holding an attribute that is not the number(s) it should be, and what is
/// wrong with it.
fn locate_bad_number(xml: &str) -> Option<(String, String)> {
    const VECTORS: [&str; 2] = ["xyz", "rpy"];
    const SCALARS: [&str; 6] = [
        "lower",
        "upper",
        "velocity",
        "effort",
        "multiplier",
        "offset",
    ];
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut owner = String::new();
    loop {
        let (Event::Start(e) | Event::Empty(e)) = (match reader.read_event() {
            Ok(Event::Eof) | Err(_) => return None,
            Ok(ev) => ev,
        }) else {
            continue;
        };
        let tag = e.local_name().as_ref().to_owned();
        for attr in e.attributes().flatten() {
            let key = attr.key.local_name().as_ref().to_owned();
            let value = attr.value.as_ref().to_owned();
            if (tag == "joint" || tag == "link") && key == "name" {
                owner = value.clone();
            }
            let expected = if VECTORS.contains(&key.as_str()) {
                3
            } else if SCALARS.contains(&key.as_str()) {
                1
            } else {
                continue;
            };
            let parts: Vec<&str> = value.split_whitespace().collect();
            if parts.len() != expected || parts.iter().any(|p| p.parse::<f64>().is_err()) {
                let noun = if expected == 3 {
                    "3 numbers"
                } else {
                    "a number"
                };
                return Some((owner, format!("<{tag} {key}=\"{value}\">: expected {noun}")));
            }
        }
    }
}

/// One URDF joint turned into a node (still indexed by URDF joint order).
struct JointNode {
    node: Node,
    velocity: f64,
    /// URDF 1.2 `acceleration` (rad/s² or mm/s²), infinite when not given.
    acceleration: f64,
    mimic: crate::mimic::MimicTag,
}

fn build(
    robot: &urdf_rs::Robot,
    file: &str,
    mode: MimicMode,
    source: RobotSource,
) -> Result<Robot, UrdfError> {
    let structure = |problem: String| UrdfError::Structure {
        file: file.to_owned(),
        problem,
    };
    check_names(robot, file)?;
    let root_link = root_link(robot).map_err(structure)?;
    // Node 0 is the root link; node k + 1 is joint k (carrying its child link).
    let mut link_node: HashMap<&str, usize> = HashMap::new();
    link_node.insert(root_link, 0);
    for (k, joint) in robot.joints.iter().enumerate() {
        if link_node.insert(&joint.child.link, k + 1).is_some() {
            return Err(structure(format!(
                "link `{}` is the child of two joints",
                joint.child.link
            )));
        }
    }
    let joint_names: HashMap<&str, usize> = robot
        .joints
        .iter()
        .enumerate()
        .map(|(k, j)| (j.name.as_str(), k + 1))
        .collect();
    let root_name = if joint_names.contains_key(root_link) {
        format!("link:{root_link}")
    } else {
        root_link.to_owned()
    };
    let mut nodes = vec![Node::fixed(root_name, None)];
    let mut velocity = vec![f64::INFINITY];
    let mut acceleration = vec![f64::INFINITY];
    let mut mimics = vec![None];
    for joint in &robot.joints {
        let parent = *link_node.get(joint.parent.link.as_str()).ok_or_else(|| {
            joint_error(
                file,
                &joint.name,
                format!("parent link `{}` is not defined", joint.parent.link),
            )
        })?;
        let jn = joint_node(joint, parent, file)?;
        nodes.push(jn.node);
        velocity.push(jn.velocity);
        acceleration.push(jn.acceleration);
        mimics.push(jn.mimic);
    }
    if mode == MimicMode::Enforce {
        crate::mimic::resolve(&mut nodes, &mimics, &joint_names)
            .map_err(|(joint, problem)| joint_error(file, &joint, problem))?;
    }
    let order_names: Vec<String> = nodes.iter().map(|n| n.name.clone()).collect();
    let tree =
        KinematicTree::from_unordered(nodes, Vec::new()).map_err(|e| structure(e.to_string()))?;
    let per_dof = |values: &[f64]| -> Vec<f64> {
        let by_name: HashMap<&str, f64> = order_names
            .iter()
            .map(String::as_str)
            .zip(values.iter().copied())
            .collect();
        tree.joint_names()
            .map(|n| by_name.get(n).copied().unwrap_or(f64::INFINITY))
            .collect()
    };
    let velocity_limits = per_dof(&velocity);
    let acceleration_limits = per_dof(&acceleration);
    let mut links: Vec<(String, usize)> = Vec::with_capacity(link_node.len());
    for link in &robot.links {
        if let Some(&k) = link_node.get(link.name.as_str()) {
            if let Some(node) = tree.node_index(&order_names[k]) {
                links.push((link.name.clone(), node));
            }
        }
    }
    let mut robot = Robot::new(robot.name.clone(), source, tree, links, velocity_limits);
    robot.set_acceleration_limits(acceleration_limits);
    Ok(robot)
}

/// Link and joint names are unique, and every joint connects two defined links: urdf-rs checks
/// none of it, and a joint onto an undefined link would silently become a leaf.
fn check_names(robot: &urdf_rs::Robot, file: &str) -> Result<(), UrdfError> {
    let mut links = std::collections::HashSet::new();
    for link in &robot.links {
        if !links.insert(link.name.as_str()) {
            return Err(UrdfError::Link {
                file: file.to_owned(),
                link: link.name.clone(),
                problem: "defined twice".into(),
            });
        }
    }
    let mut joints = std::collections::HashSet::new();
    for joint in &robot.joints {
        let err = |problem: String| joint_error(file, &joint.name, problem);
        if !joints.insert(joint.name.as_str()) {
            return Err(err("defined twice".into()));
        }
        for (role, link) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
            if !links.contains(link.as_str()) {
                return Err(err(format!("{role} link `{link}` is not defined")));
            }
        }
    }
    Ok(())
}

fn joint_error(file: &str, joint: &str, problem: String) -> UrdfError {
    UrdfError::Joint {
        file: file.to_owned(),
        joint: joint.to_owned(),
        problem,
    }
}

/// The one link that is no joint's child.
fn root_link(robot: &urdf_rs::Robot) -> Result<&str, String> {
    let children: std::collections::HashSet<&str> =
        robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !children.contains(l))
        .collect();
    match roots.as_slice() {
        [one] => Ok(one),
        [] if robot.links.is_empty() => Err("the robot has no links".into()),
        [] => Err("every link is a joint's child: the joints form a cycle".into()),
        many => Err(format!(
            "{} links are no joint's child (a URDF has one root): {}",
            many.len(),
            many.iter().take(5).copied().collect::<Vec<_>>().join(", ")
        )),
    }
}

fn joint_node(joint: &urdf_rs::Joint, parent: usize, file: &str) -> Result<JointNode, UrdfError> {
    use urdf_rs::JointType as T;
    let err = |problem: String| joint_error(file, &joint.name, problem);
    let [x, y, z] = joint.origin.xyz.0;
    let [roll, pitch, yaw] = joint.origin.rpy.0;
    let numbers = [x, y, z, roll, pitch, yaw];
    if numbers.iter().any(|v| !v.is_finite()) {
        return Err(err(format!("origin has a non-finite number: {numbers:?}")));
    }
    // URDF rpy is fixed-axis roll-pitch-yaw: R = Rz(yaw)·Ry(pitch)·Rx(roll).
    let pre_transform_mm = RigidTransform::from_parts(
        Translation3::new(x * 1000.0, y * 1000.0, z * 1000.0),
        Rotation3::from_matrix_unchecked(mmm::kinematics::rpy_matrix([roll, pitch, yaw])),
    );
    let axis = || {
        let a = Vector3::from(joint.axis.xyz.0);
        if a.iter().all(|v| v.is_finite()) && a.norm() > 1e-12 {
            Ok(Unit::new_normalize(a))
        } else {
            Err(err(format!(
                "axis {:?} is not a direction",
                joint.axis.xyz.0
            )))
        }
    };
    let limit = &joint.limit;
    // 0 stands for "not given" (many files write it); a negative or NaN limit is a mistake.
    if limit.velocity.is_nan() || limit.velocity < 0.0 {
        return Err(err(format!(
            "velocity limit {} is negative or not a number",
            limit.velocity
        )));
    }
    let ordered = |lo: f64, hi: f64| {
        if !lo.is_finite() || !hi.is_finite() {
            Err(err(format!("limits {lo}..{hi} are not finite numbers")))
        } else if lo <= hi {
            Ok(Limits { lo, hi })
        } else {
            Err(err(format!("lower limit {lo} is above upper limit {hi}")))
        }
    };
    let (kind, limits, velocity) = match joint.joint_type {
        T::Fixed => (JointKind::Fixed, Limits::LOCKED, f64::INFINITY),
        T::Revolute => (
            JointKind::Revolute { axis: axis()? },
            ordered(limit.lower, limit.upper)?,
            velocity_limit(limit.velocity),
        ),
        T::Continuous => (
            JointKind::Revolute { axis: axis()? },
            Limits::UNBOUNDED,
            velocity_limit(limit.velocity),
        ),
        T::Prismatic => (
            JointKind::Prismatic { axis: axis()? },
            ordered(limit.lower * 1000.0, limit.upper * 1000.0)?,
            velocity_limit(limit.velocity) * 1000.0,
        ),
        ref other => {
            return Err(UrdfError::UnsupportedJoint {
                file: file.to_owned(),
                joint: joint.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            })
        }
    };
    let mimic = match &joint.mimic {
        Some(m) => {
            let (multiplier, offset) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
            if !multiplier.is_finite() || !offset.is_finite() {
                return Err(err(format!(
                    "mimic multiplier {multiplier} and offset {offset} must be finite"
                )));
            }
            let scale = if matches!(kind, JointKind::Prismatic { .. }) {
                1000.0
            } else {
                1.0
            };
            Some((m.joint.clone(), multiplier, offset * scale))
        }
        None => None,
    };
    let length = if matches!(kind, JointKind::Prismatic { .. }) {
        1000.0
    } else {
        1.0
    };
    let acceleration = if limit.acceleration.is_finite() && limit.acceleration > 0.0 {
        limit.acceleration * length
    } else {
        f64::INFINITY
    };
    let mut node = Node::fixed(joint.name.clone(), Some(parent));
    node.pre_transform_mm = pre_transform_mm;
    node.joint = kind;
    node.limits = limits;
    Ok(JointNode {
        node,
        velocity,
        acceleration,
        mimic,
    })
}

/// URDF `velocity` (rad/s or m/s); 0 or missing means "not given".
fn velocity_limit(v: f64) -> f64 {
    if v.is_finite() && v > 0.0 {
        v
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use mmm::ModelPose;

    /// A two-link arm carrying every element real URDFs have and kinematics ignores.
    const ARM: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <material name=""><color rgba="1 1 1 1"/></material>
  <mujoco><compiler meshdir="meshes"/></mujoco>
  <link name="base">
    <visual><geometry><mesh filename="package://missing/base.stl"/></geometry>
      <material><texture/></material></visual>
    <collision><geometry><mesh filename="../meshes/base.dae"/></geometry></collision>
  </link>
  <link name="upper"/>
  <link name="lower"/>
  <link name="slider"/>
  <link name="finger_a"/>
  <link name="finger_b"/>
  <link name="finger_c"/>
  <joint
      name="shoulder" type="revolute">
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="2" acceleration="5"/>
  </joint>
  <joint name="elbow" type="continuous">
    <origin xyz="0 0 -0.5"/>
    <parent link="upper"/><child link="lower"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="slide" type="prismatic">
    <origin xyz="0 0 -0.5"/>
    <parent link="lower"/><child link="slider"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.1" effort="1" velocity="0.5"/>
  </joint>
  <joint name="fa" type="revolute">
    <parent link="slider"/><child link="finger_a"/>
    <limit lower="0" upper="1" velocity="1"/>
  </joint>
  <joint name="fb" type="revolute">
    <parent link="slider"/><child link="finger_b"/>
    <limit lower="0" upper="2" velocity="1"/>
    <mimic joint="fa" multiplier="2" offset="0.1"/>
  </joint>
  <joint name="fc" type="revolute">
    <parent link="slider"/><child link="finger_c"/>
    <limit lower="-3" upper="3" velocity="1"/>
    <mimic joint="fb" multiplier="-1"/>
  </joint>
  <gazebo reference="upper"><material>Gazebo/Grey</material></gazebo>
  <transmission name="t"><joint name="shoulder"/></transmission>
</robot>
"#;

    #[test]
    fn ignored_elements_nameless_materials_and_missing_meshes_do_not_matter() {
        let robot = load_str(ARM, MimicMode::Enforce).unwrap();
        assert_eq!(robot.name(), "arm");
        let names: Vec<&str> = robot.joint_names().collect();
        assert_eq!(names, ["shoulder", "elbow", "slide", "fa"]);
        assert_eq!(robot.links().len(), 7);
    }

    #[test]
    fn joint_kinds_limits_and_units() {
        let robot = load_str(ARM, MimicMode::Enforce).unwrap();
        let tree = robot.tree();
        assert_eq!(tree.lower_limits(), [-1.0, f64::NEG_INFINITY, 0.0, 0.0]);
        assert_eq!(tree.upper_limits(), [1.0, f64::INFINITY, 100.0, 1.0]); // prismatic in mm
        assert_eq!(robot.velocity_limits(), [2.0, f64::INFINITY, 500.0, 1.0]);
        // `acceleration` exists from URDF 1.2 on; older files ignore it, as urdfdom does.
        let inf = f64::INFINITY;
        assert_eq!(robot.acceleration_limits(), [inf; 4]);
        let v12 = ARM.replace(
            r#"<robot name="arm">"#,
            r#"<robot name="arm" version="1.2">"#,
        );
        let robot = load_str(&v12, MimicMode::Enforce).unwrap();
        assert_eq!(robot.acceleration_limits(), [5.0, inf, inf, inf]);
        let mut ws = tree.workspace();
        // Shoulder +90° about y swings the arm (pointing down) to −x; the slider extends 0.1 m.
        let q = [std::f64::consts::FRAC_PI_2, 0.0, 100.0, 0.0];
        let poses = robot.link_poses(&ModelPose::IDENTITY, &q, &mut ws);
        let slider = poses.iter().find(|(n, _)| n == "slider").unwrap().1;
        assert!((slider.position_m - nalgebra::Vector3::new(-1.1, 0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn mimic_chains_are_composed_or_left_independent() {
        let robot = load_str(ARM, MimicMode::Enforce).unwrap();
        let tree = robot.tree();
        let fc = tree.node(tree.node_index("fc").unwrap()).mimic.unwrap();
        // fc = −1 · fb = −1 · (2 · fa + 0.1)
        assert_eq!((fc.multiplier, fc.offset), (-2.0, -0.1));
        assert_eq!(tree.node(fc.source).name, "fa");
        let independent = load_str(ARM, MimicMode::Independent).unwrap();
        assert_eq!(independent.dof_count(), 6);
    }

    #[test]
    fn crlf_and_trailing_nul_are_accepted() {
        let text = ARM.replace('\n', "\r\n") + "\0";
        assert_eq!(load_str(&text, MimicMode::Enforce).unwrap().dof_count(), 4);
    }

    #[test]
    fn non_standard_joints_are_an_error_naming_the_joint() {
        for kind in ["spherical", "floating", "planar"] {
            let text = ARM.replace(
                r#"name="elbow" type="continuous""#,
                &format!(r#"name="elbow" type="{kind}""#),
            );
            let err = load_str(&text, MimicMode::Enforce).unwrap_err().to_string();
            assert!(
                err.contains("`elbow`") && err.contains(kind) && err.contains("<string>"),
                "{err}"
            );
        }
    }

    #[test]
    fn structural_problems_are_errors_with_context() {
        let cases = [
            (
                ARM.replace(r#"<mimic joint="fa""#, r#"<mimic joint="nope""#),
                "`fb`",
            ),
            (
                ARM.replace(r#"<parent link="upper"/>"#, r#"<parent link="ghost"/>"#),
                "ghost",
            ),
            (
                ARM.replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#),
                "`shoulder`",
            ),
            (
                ARM.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#),
                "axis",
            ),
            (
                ARM.replace(
                    r#"<origin xyz="0 0 1" rpy="0 0 0"/>"#,
                    r#"<origin xyz="0 0 1" rpy="1.57, 0 0"/>"#,
                ),
                "joint `shoulder`: <origin rpy",
            ),
            (
                "<robot name='x'><link name='a'/><link name='b'/></robot>".to_owned(),
                "2 links",
            ),
            ("<robot name='x'><link name='a'>".to_owned(), "<string>"),
        ];
        for (text, needle) in cases {
            let err = load_str(&text, MimicMode::Enforce).unwrap_err().to_string();
            assert!(err.contains(needle), "expected {needle:?} in: {err}");
        }
    }

    #[test]
    fn every_truncation_and_byte_flip_is_an_error_or_a_robot_never_a_panic() {
        let bytes = ARM.as_bytes();
        for cut in 0..bytes.len() {
            let text = String::from_utf8_lossy(&bytes[..cut]);
            let _ = load_str(&text, MimicMode::Enforce);
        }
        for at in (0..bytes.len()).step_by(7) {
            let mut flipped = bytes.to_vec();
            const NASTY: [u8; 9] = [b'<', b'>', b'"', b'/', b' ', b'0', b'-', b'e', b'.'];
            flipped[at] = NASTY[at % NASTY.len()];
            let _ = load_str(&String::from_utf8_lossy(&flipped), MimicMode::Independent);
        }
    }

    /// Issue 19.3: deep nesting is refused before urdf-rs recurses into it (it overflowed the
    /// stack: exit 134).
    #[test]
    fn deep_nesting_is_refused_not_recursed() {
        let deep = |open: &str, n: usize, close: &str| {
            format!(
                "<robot name='x'>{open}{}{}{close}</robot>",
                "<u>".repeat(n),
                "</u>".repeat(n)
            )
        };
        for text in [
            deep("", 20_000, ""),
            deep("<link name='a'>", 100_000, "</link>"),
            deep("<link name='a'><visual>", 100_000, "</visual></link>"),
        ] {
            let err = load_str(&text, MimicMode::Enforce).unwrap_err();
            assert!(
                matches!(err, UrdfError::TooDeep { max: MAX_DEPTH, .. }),
                "{err}"
            );
            assert!(err.to_string().contains("deeper than 256"), "{err}");
        }
        // 250 levels of unknown elements are still fine.
        let text = deep("<link name='a'>", 250, "</link>");
        assert_eq!(load_str(&text, MimicMode::Enforce).unwrap().dof_count(), 0);
    }

    /// Issue 19.13: links and joints are checked before the tree is built.
    #[test]
    fn undefined_and_duplicate_links_and_joints_are_errors() {
        let joint_err =
            |text: &str, joint: &str, needle: &str| match load_str(text, MimicMode::Enforce) {
                Err(UrdfError::Joint {
                    joint: j, problem, ..
                }) => {
                    assert_eq!(j, joint);
                    assert!(problem.contains(needle), "{problem}");
                }
                other => panic!("expected a joint error, got {other:?}"),
            };
        let no_child = ARM.replace(r#"<link name="finger_c"/>"#, "");
        joint_err(&no_child, "fc", "child link `finger_c` is not defined");
        let no_parent = ARM.replace(r#"<link name="base">"#, r#"<link name="base0">"#);
        joint_err(&no_parent, "shoulder", "parent link `base` is not defined");
        let twice = ARM.replace(r#"name="fc" type"#, r#"name="fb" type"#);
        joint_err(&twice, "fb", "defined twice");
        let links = ARM.replace(
            r#"<link name="lower"/>"#,
            r#"<link name="lower"/><link name="upper"/>"#,
        );
        match load_str(&links, MimicMode::Enforce) {
            Err(UrdfError::Link { link, .. }) => assert_eq!(link, "upper"),
            other => panic!("expected a link error, got {other:?}"),
        }
    }

    #[test]
    fn a_root_other_than_robot_is_an_error() {
        let text = ARM
            .replace("<robot name=\"arm\">", "<model name=\"arm\">")
            .replace("</robot>", "</model>");
        match load_str(&text, MimicMode::Enforce) {
            Err(UrdfError::File(crate::FileError::WrongRoot { root, .. })) => {
                assert_eq!(root, "model")
            }
            other => panic!("expected a wrong root, got {other:?}"),
        }
        // A BOM and a declaration before the root are fine.
        let text = format!("\u{feff}<?xml version='1.0'?>{ARM}");
        assert_eq!(load_str(&text, MimicMode::Enforce).unwrap().dof_count(), 4);
    }

    #[test]
    fn non_finite_mimics_and_negative_velocities_are_errors() {
        for (from, to, joint) in [
            (r#"multiplier="2""#, r#"multiplier="NaN""#, "fb"),
            (r#"multiplier="2""#, r#"multiplier="inf""#, "fb"),
            (r#"offset="0.1""#, r#"offset="-inf""#, "fb"),
            (r#"velocity="2""#, r#"velocity="-2""#, "shoulder"),
            (r#"velocity="2""#, r#"velocity="NaN""#, "shoulder"),
        ] {
            let text = ARM.replace(from, to);
            assert_ne!(text, ARM);
            for mode in [MimicMode::Enforce, MimicMode::Independent] {
                match load_str(&text, mode) {
                    Err(UrdfError::Joint { joint: j, .. }) => assert_eq!(j, joint, "{to}"),
                    other => panic!("{to}: expected a joint error, got {other:?}"),
                }
            }
        }
    }

    /// Hostile inputs (issue 19): each finishes quickly with an error, never a panic or an abort.
    #[test]
    fn hostile_documents_fail_fast() {
        let deep = |n: usize| {
            format!(
                "<robot name='x'>{}{}</robot>",
                "<u>".repeat(n),
                "</u>".repeat(n)
            )
        };
        let cases = [
            ("deep nesting", deep(200_000)),
            (
                "deep nesting after a BOM",
                format!("\u{feff}{}", deep(200_000)),
            ),
            (
                "NaN origin",
                ARM.replace(r#"xyz="0 0 1""#, r#"xyz="NaN 0 1""#),
            ),
            ("inf limit", ARM.replace(r#"lower="-1""#, r#"lower="-inf""#)),
            (
                "1e999 axis",
                ARM.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 1e999 0"/>"#),
            ),
            (
                "NaN mimic",
                ARM.replace(r#"offset="0.1""#, r#"offset="nan""#),
            ),
            (
                "many roots",
                format!(
                    "<robot name='x'>{}</robot>",
                    "<link name='l'/>".repeat(100_000)
                ),
            ),
        ];
        for (what, text) in cases {
            let started = std::time::Instant::now();
            let result = std::panic::catch_unwind(|| load_str(&text, MimicMode::Enforce));
            let elapsed = started.elapsed();
            assert!(matches!(result, Ok(Err(_))), "{what}: expected an error");
            // A hang guard, not a speed test: quadratic or worse takes minutes.
            assert!(elapsed.as_secs_f64() < 30.0, "{what}: took {elapsed:?}");
        }
    }
}
