//! Simox robot XML (the model format of MMM, KIT's robots and MMM object models) into a
//! [`KinematicTree`].
//!
//! Two layers: [`read_file`] / [`parse_str`] give a faithful [`RobotDescription`] (transforms as
//! the 4×4 matrices the file composes, in mm; joints as written, converted to rad or mm), and
//! [`RobotDescription::to_tree`] builds the tree. [`load_file`] and [`load_str`] do both.
//!
//! Read as Simox does: element and attribute names case-insensitively; `<Transform>` children
//! (`Matrix4x4`, `Matrix3x3`, `Translation`, `RollPitchYaw`/`rpy`, `Quaternion`, `DH`) multiplied in
//! document order; units `unit`/`units`/`unitsLength`/`unitsAngle`/`unitsWeight`, defaulting to mm,
//! rad and kg; a node without `<Joint>` (or with a `type`-less one) is fixed; a revolute joint
//! without `<Axis>` turns about z; a joint `offset` is folded into the pre-joint transform;
//! `PropagateJointValue` becomes a [`Mimic`] of the target;
//! `ChildFromRobot` files are resolved relative to the including file and their root becomes a
//! child of the including node. Position sensors become attached points; a `MARKER_` prefix is
//! removed from their names (`MARKER_LTOE` → `LTOE`). Visualisation, collision models, node sets
//! and end effectors are ignored.

use crate::dom;
mod error;
mod parse;

use std::collections::{HashMap, HashSet};
use std::path::{Component, Path, PathBuf};

use nalgebra::{Matrix4, Unit, Vector3};

pub use error::{SimoxError, SimoxProblem};

use crate::error::Location;
use crate::kinematics::{
    joint_transform, rigid_from_matrix, AttachedPoint, JointKind, KinematicTree, Limits, Mimic,
    Node,
};
use parse::{Doc, Include};

/// Largest deviation from orthonormality accepted in a node transform (files write 4–6 digits).
const RIGID_TOLERANCE: f64 = 1e-4;

/// How deep `ChildFromRobot` includes may nest.
const MAX_INCLUDE_DEPTH: usize = 32;

/// Most `RobotNode`s of a model with its includes (the MMM reference model has about 100).
const MAX_NODES: usize = 100_000;

/// The prefix of MMM marker sensor names.
pub const MARKER_PREFIX: &str = "MARKER_";

/// A Simox robot as written: nodes in file order (includes appended), names as in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotDescription {
    /// The `Type` attribute of `<Robot>`.
    pub robot_type: Option<String>,
    /// The `RootNode` attribute of `<Robot>`.
    pub root_node: String,
    /// Every `RobotNode`, in file order, with the nodes of included files after the including
    /// file's.
    pub nodes: Vec<NodeDescription>,
}

/// One `RobotNode`.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeDescription {
    /// The `name` attribute.
    pub name: String,
    /// The product of the `<Transform>` children, translation in mm (identity when absent).
    pub transform_mm: Matrix4<f64>,
    /// The node's `<Joint>`; [`JointDescription::fixed`] when it has none.
    pub joint: JointDescription,
    /// `<Physics><Mass>` in kg, `None` when absent.
    pub mass_kg: Option<f64>,
    /// CoM in the node frame, mm; `None` when absent or given as the visualisation's bounding box.
    pub com_mm: Option<Vector3<f64>>,
    /// The node's position sensors (markers and other attached points), in file order.
    pub sensors: Vec<PositionSensor>,
    /// `<Child name>` links and the roots of `ChildFromRobot` includes.
    pub children: Vec<String>,
    /// `PropagateJointValue` targets and factors.
    pub propagate: Vec<(String, f64)>,
    /// What `<Visualization>` draws on the node (not used by the kinematics; the viewer's).
    pub visualization: Visualization,
    /// Where the node is defined.
    pub location: Location,
}

/// A node's `<Visualization>`: its `<Primitives>`, in the node frame, and the files it names.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Visualization {
    /// `<Primitives>` children, in file order.
    pub primitives: Vec<VisualPrimitive>,
    /// `<File>` contents as written (Inventor / VRML scenes, which the suite does not read).
    pub files: Vec<String>,
    /// `<Primitives>` children of a type Simox does not know (Simox skips them too).
    pub skipped: Vec<String>,
}

/// One primitive shape of a node's visualisation.
#[derive(Debug, Clone, PartialEq)]
pub struct VisualPrimitive {
    /// The shape, centred on its frame.
    pub shape: PrimitiveShape,
    /// The shape's frame in the node frame (its `<Transform>`), translation in mm.
    pub transform_mm: Matrix4<f64>,
}

/// Simox's primitive shapes (mm, or `units="m"` in the file), as Coin draws them: a box of
/// `width` × `height` × `depth` along x, y, z; a cylinder along its y axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PrimitiveShape {
    /// `<Box width height depth>`.
    Box {
        /// Along x, mm.
        width_mm: f64,
        /// Along y, mm.
        height_mm: f64,
        /// Along z, mm.
        depth_mm: f64,
    },
    /// `<Sphere radius>`.
    Sphere {
        /// mm.
        radius_mm: f64,
    },
    /// `<Cylinder radius height>`, its axis along y.
    Cylinder {
        /// mm.
        radius_mm: f64,
        /// Along y, mm.
        height_mm: f64,
    },
}

/// A `<Joint>`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDescription {
    /// Fixed, revolute or prismatic.
    pub kind: JointType,
    /// Rotation axis (revolute) or translation direction (prismatic) as written, not normalised.
    pub axis: Vector3<f64>,
    /// rad (revolute) or mm (prismatic).
    pub limits: Limits,
    /// The `offset` attribute: rad or mm added to the joint value.
    pub offset: f64,
}

impl JointDescription {
    /// A fixed joint.
    pub fn fixed() -> Self {
        JointDescription {
            kind: JointType::Fixed,
            axis: Vector3::z(),
            limits: Limits::LOCKED,
            offset: 0.0,
        }
    }
}

/// The `type` of a Simox `<Joint>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// No motion: a node without `<Joint>`, or with a `type`-less or `fixed` one.
    Fixed,
    /// Rotation about the axis; values in rad.
    Revolute,
    /// Translation along the axis; values in mm.
    Prismatic,
}

/// A `<Sensor type='position'>`.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionSensor {
    /// The `name` attribute as written; [`RobotDescription::to_tree`] removes a [`MARKER_PREFIX`].
    pub name: String,
    /// Relative to the node frame, translation in mm.
    pub transform_mm: Matrix4<f64>,
}

/// Loads a Simox model file (following `ChildFromRobot` includes) into a kinematic tree.
pub fn load_file(path: impl AsRef<Path>) -> Result<KinematicTree, SimoxError> {
    read_file(path)?.to_tree()
}

/// Like [`load_file`], reading the file and its `ChildFromRobot` includes through `read` instead of
/// the file system: e.g. models embedded in a binary, addressed by their relative paths.
pub fn load_file_with(
    path: impl AsRef<Path>,
    read: &dyn Fn(&Path) -> std::io::Result<String>,
) -> Result<KinematicTree, SimoxError> {
    read_with(path.as_ref(), read)?.to_tree()
}

/// Loads a Simox model from a string; `ChildFromRobot` includes are an error (there is no file to
/// resolve them against).
pub fn load_str(xml: &str) -> Result<KinematicTree, SimoxError> {
    parse_str(xml)?.to_tree()
}

/// Reads a Simox model file and its includes into a [`RobotDescription`].
///
/// Only regular files of at most [`crate::file::MAX_MODEL_BYTES`] are read (a path to a device or
/// a pipe is an error, not an endless read).
pub fn read_file(path: impl AsRef<Path>) -> Result<RobotDescription, SimoxError> {
    let read = |p: &Path| crate::file::read_regular_text(p, crate::file::MAX_MODEL_BYTES);
    read_with(path.as_ref(), &read)
}

/// Parses a Simox model from a string (no includes) into a [`RobotDescription`].
pub fn parse_str(xml: &str) -> Result<RobotDescription, SimoxError> {
    let doc = Doc {
        src: xml,
        file: None,
    };
    let (robot, includes) = parse_document(&doc)?;
    match includes.into_iter().next() {
        Some(include) => Err(SimoxError::Invalid {
            location: Box::new(include.location),
            problem: SimoxProblem::IncludeWithoutFile,
        }),
        None => Ok(robot),
    }
}

type ReadFn<'a> = dyn Fn(&Path) -> std::io::Result<String> + 'a;

/// The files of one expansion: the include chain being read, every file read so far, and the
/// nodes gathered, which bound the work on hostile input (files including each other many times).
struct Expansion<'r, 'a> {
    read: &'r ReadFn<'a>,
    stack: Vec<PathBuf>,
    seen: HashSet<PathBuf>,
    nodes: usize,
}

/// Reads `path` with `read` (the file system, or a map in tests), following includes.
fn read_with(path: &Path, read: &ReadFn<'_>) -> Result<RobotDescription, SimoxError> {
    let src = read(path).map_err(|source| SimoxError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let key = normalise(path);
    let mut expansion = Expansion {
        read,
        stack: vec![key.clone()],
        seen: HashSet::from([key]),
        nodes: 0,
    };
    expansion.document(path, &src)
}

impl Expansion<'_, '_> {
    fn document(&mut self, path: &Path, src: &str) -> Result<RobotDescription, SimoxError> {
        let doc = Doc {
            src,
            file: Some(path),
        };
        let (mut robot, includes) = parse_document(&doc)?;
        self.count_nodes(robot.nodes.len(), &doc)?;
        let base = path.parent().unwrap_or(Path::new(""));
        for include in includes {
            let included = self.include(&base.join(&include.file), &include.location)?;
            if let Some(node) = robot.nodes.iter_mut().find(|n| n.name == include.node) {
                node.children.push(included.root_node.clone());
            }
            robot.nodes.extend(included.nodes);
        }
        Ok(robot)
    }

    fn count_nodes(&mut self, more: usize, doc: &Doc<'_>) -> Result<(), SimoxError> {
        self.nodes += more;
        if self.nodes > MAX_NODES {
            return Err(SimoxError::Invalid {
                location: Box::new(doc.location(0, "")),
                problem: SimoxProblem::TooManyNodes(MAX_NODES),
            });
        }
        Ok(())
    }

    fn include(&mut self, path: &Path, at: &Location) -> Result<RobotDescription, SimoxError> {
        let key = normalise(path);
        let invalid = |problem| SimoxError::Invalid {
            location: Box::new(at.clone()),
            problem,
        };
        if self.stack.contains(&key) {
            return Err(invalid(SimoxProblem::IncludeCycle(path.to_path_buf())));
        }
        if self.stack.len() >= MAX_INCLUDE_DEPTH {
            return Err(invalid(SimoxProblem::IncludeTooDeep(MAX_INCLUDE_DEPTH)));
        }
        // Simox refuses two nodes of one name, so a file included twice can never load; saying so
        // at the second include also keeps include fan-out (each file including the next twice)
        // from doubling the work per level.
        if !self.seen.insert(key.clone()) {
            return Err(invalid(SimoxProblem::IncludedTwice(path.to_path_buf())));
        }
        let src = (self.read)(path).map_err(|e| {
            invalid(SimoxProblem::Include {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
        })?;
        self.stack.push(key);
        let robot = self.document(path, &src);
        self.stack.pop();
        robot
    }
}

/// `a/./b/../c` → `a/c`, so that include cycles are found without touching the file system.
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if out.file_name().is_some() => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

fn parse_document(doc: &Doc<'_>) -> Result<(RobotDescription, Vec<Include>), SimoxError> {
    let root = dom::parse(doc.src).map_err(|e| SimoxError::Invalid {
        location: Box::new(doc.location(e.offset, "")),
        problem: SimoxProblem::Syntax(e.message),
    })?;
    parse::robot(doc, &root)
}

impl RobotDescription {
    /// The node named `name`.
    pub fn node(&self, name: &str) -> Option<&NodeDescription> {
        self.nodes.iter().find(|n| n.name == name)
    }

    /// Builds the kinematic tree: depth-first from the root node, children in file order.
    pub fn to_tree(&self) -> Result<KinematicTree, SimoxError> {
        let index = self.name_index()?;
        let parents = self.parents(&index)?;
        let root = *index
            .get(self.root_node.as_str())
            .ok_or_else(|| self.root_error())?;
        let mut nodes = Vec::with_capacity(self.nodes.len());
        for (i, desc) in self.nodes.iter().enumerate() {
            nodes.push(tree_node(desc, parents[i])?);
        }
        if let Some(p) = parents[root] {
            let child = &self.nodes[root];
            return Err(invalid(
                &self.nodes[p].location,
                SimoxProblem::TwoParents(child.name.clone()),
            ));
        }
        self.check_reachable(&parents, root)?;
        self.apply_propagation(&index, &mut nodes)?;
        let points = self.points();
        KinematicTree::from_unordered(nodes, points)
            .map_err(|e| invalid(&self.nodes[root].location, SimoxProblem::Tree(e)))
    }

    fn root_error(&self) -> SimoxError {
        let at = self
            .nodes
            .first()
            .map(|n| n.location.clone())
            .unwrap_or_default();
        invalid(&at, SimoxProblem::UnknownRoot(self.root_node.clone()))
    }

    fn name_index(&self) -> Result<HashMap<&str, usize>, SimoxError> {
        let mut index = HashMap::new();
        for (i, n) in self.nodes.iter().enumerate() {
            if index.insert(n.name.as_str(), i).is_some() {
                return Err(invalid(
                    &n.location,
                    SimoxProblem::DuplicateNode(n.name.clone()),
                ));
            }
        }
        Ok(index)
    }

    fn parents(&self, index: &HashMap<&str, usize>) -> Result<Vec<Option<usize>>, SimoxError> {
        let mut parents = vec![None; self.nodes.len()];
        for (p, node) in self.nodes.iter().enumerate() {
            for child in &node.children {
                let c = *index.get(child.as_str()).ok_or_else(|| {
                    invalid(&node.location, SimoxProblem::UnknownChild(child.clone()))
                })?;
                if parents[c].replace(p).is_some() || c == p {
                    return Err(invalid(
                        &node.location,
                        SimoxProblem::TwoParents(child.clone()),
                    ));
                }
            }
        }
        Ok(parents)
    }

    /// Every node must hang below the root (Simox: "Node without parent").
    fn check_reachable(&self, parents: &[Option<usize>], root: usize) -> Result<(), SimoxError> {
        for (i, node) in self.nodes.iter().enumerate() {
            let mut current = i;
            let mut steps = 0;
            while let Some(p) = parents[current] {
                current = p;
                steps += 1;
                if steps > self.nodes.len() {
                    break;
                }
            }
            if current != root {
                return Err(invalid(
                    &node.location,
                    SimoxProblem::Unreachable(node.name.clone()),
                ));
            }
        }
        Ok(())
    }

    /// `PropagateJointValue` on a source node makes the target a mimic of it; chains collapse onto
    /// the first non-mimic source.
    fn apply_propagation(
        &self,
        index: &HashMap<&str, usize>,
        nodes: &mut [Node],
    ) -> Result<(), SimoxError> {
        for (s, desc) in self.nodes.iter().enumerate() {
            for (target, factor) in &desc.propagate {
                let err = || invalid(&desc.location, SimoxProblem::Propagation(target.clone()));
                let t = *index.get(target.as_str()).ok_or_else(err)?;
                if t == s || !nodes[t].joint.is_movable() || !nodes[s].joint.is_movable() {
                    return Err(err());
                }
                nodes[t].mimic = Some(Mimic {
                    source: s,
                    multiplier: *factor,
                    offset: 0.0,
                });
            }
        }
        for _ in 0..nodes.len() {
            let mut changed = false;
            for t in 0..nodes.len() {
                let Some(m) = nodes[t].mimic else { continue };
                if let Some(src) = nodes[m.source].mimic {
                    let source = src.source;
                    let multiplier = m.multiplier * src.multiplier;
                    let offset = m.multiplier * src.offset + m.offset;
                    nodes[t].mimic = Some(Mimic {
                        source,
                        multiplier,
                        offset,
                    });
                    changed = true;
                }
            }
            if !changed {
                return Ok(());
            }
        }
        let cyclic = nodes.iter().position(|n| n.mimic.is_some()).unwrap_or(0);
        Err(invalid(
            &self.nodes[cyclic].location,
            SimoxProblem::Propagation(self.nodes[cyclic].name.clone()),
        ))
    }

    /// Position sensors as attached points; indices refer to `self.nodes` (remapped by the tree).
    fn points(&self) -> Vec<AttachedPoint> {
        let mut points = Vec::new();
        for (i, node) in self.nodes.iter().enumerate() {
            for s in &node.sensors {
                let name = s
                    .name
                    .strip_prefix(MARKER_PREFIX)
                    .unwrap_or(&s.name)
                    .to_owned();
                let offset_mm = Vector3::new(
                    s.transform_mm[(0, 3)],
                    s.transform_mm[(1, 3)],
                    s.transform_mm[(2, 3)],
                );
                points.push(AttachedPoint {
                    name,
                    node: i,
                    offset_mm,
                });
            }
        }
        points
    }
}

fn invalid(at: &Location, problem: SimoxProblem) -> SimoxError {
    SimoxError::Invalid {
        location: Box::new(at.clone()),
        problem,
    }
}

/// One tree node from its description (parent index into the description's node list).
fn tree_node(desc: &NodeDescription, parent: Option<usize>) -> Result<Node, SimoxError> {
    let pre = rigid_from_matrix(&desc.transform_mm, RIGID_TOLERANCE)
        .ok_or_else(|| invalid(&desc.location, SimoxProblem::NotRigid))?;
    let axis = Unit::try_new(desc.joint.axis, 0.0)
        .ok_or_else(|| invalid(&desc.location, SimoxProblem::ZeroAxis))?;
    let joint = match desc.joint.kind {
        JointType::Fixed => JointKind::Fixed,
        JointType::Revolute => JointKind::Revolute { axis },
        JointType::Prismatic => JointKind::Prismatic { axis },
    };
    // Simox moves by (value + offset); folding the offset keeps `q` equal to the Simox value.
    let pre_transform_mm = pre * joint_transform(&joint, desc.joint.offset);
    Ok(Node {
        name: desc.name.clone(),
        parent,
        pre_transform_mm,
        joint,
        limits: desc.joint.limits,
        mimic: None,
        mass_kg: desc.mass_kg,
        com_mm: desc.com_mm,
    })
}

#[cfg(test)]
mod tests;
