//! The kinematic tree: nodes (see [`super::node`]) in topological order, their DoFs, attached
//! points, and the FK program compiled from them.

use std::collections::HashMap;

use super::node::{joint_transform, AttachedPoint, JointKind, Limits, Node};
use super::program::{compile, Program};

/// Why a set of nodes and points does not form a valid [`KinematicTree`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TreeError {
    /// No nodes were given.
    #[error("a kinematic tree needs at least one node")]
    Empty,
    #[error(
        "node `{name}` (index {index}): the root must be node 0 and the only node without a parent"
    )]
    /// The root is not node 0, node 0 has a parent, or there is more than one parentless node.
    Root {
        /// Name of the offending node.
        name: String,
        /// Its index in the given node list.
        index: usize,
    },
    /// A node's parent comes at or after it; use [`KinematicTree::from_unordered`] for unsorted
    /// nodes.
    #[error("node `{name}` (index {index}): parent index {parent} is not before it (nodes must be in topological order)")]
    NotTopological {
        /// Name of the offending node.
        name: String,
        /// Its index in the node list.
        index: usize,
        /// The parent index it gives.
        parent: usize,
    },
    #[error("node name `{0}` is used twice")]
    /// Two nodes share this name.
    DuplicateNode(String),
    #[error("point name `{0}` is used twice")]
    /// Two attached points share this name.
    DuplicatePoint(String),
    #[error("point `{name}`: node index {node} does not exist")]
    /// An attached point refers to a node index past the end of the node list.
    PointNode {
        /// Name of the point.
        name: String,
        /// The node index it gives.
        node: usize,
    },
    #[error("node `{name}`: mimic source {source_index} must be another movable, non-mimic node")]
    /// A mimic node is fixed, or its source is out of range, fixed, itself a mimic, or the node
    /// itself.
    MimicSource {
        /// Name of the mimic node.
        name: String,
        /// The source node index it gives.
        source_index: usize,
    },
    #[error("node `{name}`: limits {lo}..{hi} are not ordered")]
    /// A node's limits are NaN or have `lo > hi`.
    Limits {
        /// Name of the node.
        name: String,
        /// Its lower limit, rad or mm.
        lo: f64,
        /// Its upper limit, rad or mm.
        hi: f64,
    },
    #[error("node `{name}`: a non-finite number in its transform, CoM or mass")]
    /// A node's pre-transform, centre of mass or mass contains NaN or infinity.
    NotFinite {
        /// Name of the node.
        name: String,
    },
    #[error("node `{name}`: the parent cycle or missing parent makes the nodes unorderable")]
    /// [`KinematicTree::from_unordered`]: a node's parent index is out of range or itself, or the
    /// node is not reachable from the root (a parent cycle).
    Unreachable {
        /// Name of the first such node.
        name: String,
    },
}

/// A kinematic tree: flat arrays of nodes in topological order (parent index < child index),
/// joints, limits, masses and attached points, with name look-ups.
///
/// Degrees of freedom (DoF) are the movable, non-mimic nodes in node order. Joint vectors `q` are
/// indexed by DoF ([`KinematicTree::joint_index`]), not by node.
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicTree {
    nodes: Vec<Node>,
    points: Vec<AttachedPoint>,
    dof_nodes: Vec<usize>,
    node_dofs: Vec<Option<usize>>,
    lower_rad_or_mm: Vec<f64>,
    upper_rad_or_mm: Vec<f64>,
    node_by_name: HashMap<String, usize>,
    point_by_name: HashMap<String, usize>,
    /// The FK program: one precompiled step per node.
    pub(crate) program: Program,
}

impl KinematicTree {
    /// Builds a tree from nodes already in topological order (root first, parents before children).
    pub fn new(nodes: Vec<Node>, points: Vec<AttachedPoint>) -> Result<Self, TreeError> {
        check_nodes(&nodes)?;
        let node_by_name = name_index(
            nodes.iter().map(|n| n.name.as_str()),
            TreeError::DuplicateNode,
        )?;
        let point_by_name = name_index(
            points.iter().map(|p| p.name.as_str()),
            TreeError::DuplicatePoint,
        )?;
        check_points(&nodes, &points)?;
        let mut node_dofs = vec![None; nodes.len()];
        let mut dof_nodes = Vec::new();
        for (i, node) in nodes.iter().enumerate() {
            if node.joint.is_movable() && node.mimic.is_none() {
                node_dofs[i] = Some(dof_nodes.len());
                dof_nodes.push(i);
            }
        }
        check_mimics(&nodes, &node_dofs)?;
        let lower_rad_or_mm = dof_nodes.iter().map(|&i| nodes[i].limits.lo).collect();
        let upper_rad_or_mm = dof_nodes.iter().map(|&i| nodes[i].limits.hi).collect();
        let point_nodes: Vec<usize> = points.iter().map(|p| p.node).collect();
        let program = compile(&nodes, &node_dofs, &point_nodes);
        Ok(KinematicTree {
            nodes,
            points,
            dof_nodes,
            node_dofs,
            lower_rad_or_mm,
            upper_rad_or_mm,
            node_by_name,
            point_by_name,
            program,
        })
    }

    /// Builds a tree from nodes in any order (the root need not be first): nodes are reordered
    /// depth-first from the root, children in their given order, and every index (`parent`,
    /// `mimic.source`, point `node`) is remapped.
    pub fn from_unordered(
        mut nodes: Vec<Node>,
        mut points: Vec<AttachedPoint>,
    ) -> Result<Self, TreeError> {
        let order = depth_first_order(&nodes)?;
        let mut new_index = vec![0usize; nodes.len()];
        for (new, &old) in order.iter().enumerate() {
            new_index[old] = new;
        }
        let mut slots: Vec<Option<Node>> = nodes.drain(..).map(Some).collect();
        let mut ordered = Vec::with_capacity(slots.len());
        for &old in &order {
            if let Some(mut node) = slots[old].take() {
                node.parent = node.parent.map(|p| new_index[p]);
                if let Some(m) = node.mimic.as_mut() {
                    m.source = new_index.get(m.source).copied().unwrap_or(usize::MAX);
                }
                ordered.push(node);
            }
        }
        for p in &mut points {
            p.node = new_index.get(p.node).copied().unwrap_or(usize::MAX);
        }
        Self::new(ordered, points)
    }

    /// All nodes in topological order (root first).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The node at `index`; panics when out of range.
    pub fn node(&self, index: usize) -> &Node {
        &self.nodes[index]
    }

    /// Number of nodes, fixed ones included.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Index of the node with this name.
    pub fn node_index(&self, name: &str) -> Option<usize> {
        self.node_by_name.get(name).copied()
    }

    /// Number of degrees of freedom (movable, non-mimic joints): the length of `q`.
    pub fn dof_count(&self) -> usize {
        self.dof_nodes.len()
    }

    /// DoF index (position in `q`) of the joint node with this name; `None` for unknown, fixed or
    /// mimic nodes.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.node_index(name).and_then(|i| self.node_dofs[i])
    }

    /// The DoF index of each name (`None` for names that are not DoFs of this tree), e.g. to map
    /// a motion's joint order onto `q`.
    pub fn joint_indices<'a>(
        &self,
        names: impl IntoIterator<Item = &'a str>,
    ) -> Vec<Option<usize>> {
        names.into_iter().map(|n| self.joint_index(n)).collect()
    }

    /// `node` and then its ancestors up to the root.
    pub fn ancestors(&self, node: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(Some(node), |&i| self.nodes[i].parent)
    }

    /// Per node, how many of the tree's points its subtree carries (its own included).
    pub fn subtree_point_counts(&self) -> Vec<usize> {
        let mut counts = vec![0; self.nodes.len()];
        for p in &self.points {
            self.ancestors(p.node).for_each(|i| counts[i] += 1);
        }
        counts
    }

    /// Node index of each DoF, in DoF order.
    pub fn dof_nodes(&self) -> &[usize] {
        &self.dof_nodes
    }

    /// DoF index of a node, if it is a degree of freedom.
    pub fn node_dof(&self, node: usize) -> Option<usize> {
        self.node_dofs[node]
    }

    /// Joint names in DoF order.
    pub fn joint_names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.dof_nodes.iter().map(|&i| self.nodes[i].name.as_str())
    }

    /// Lower joint limits in DoF order (rad or mm).
    pub fn lower_limits(&self) -> &[f64] {
        &self.lower_rad_or_mm
    }

    /// Upper joint limits in DoF order (rad or mm).
    pub fn upper_limits(&self) -> &[f64] {
        &self.upper_rad_or_mm
    }

    /// All attached points, in the order given at construction.
    pub fn points(&self) -> &[AttachedPoint] {
        &self.points
    }

    /// The attached point at `index`; panics when out of range.
    pub fn point(&self, index: usize) -> &AttachedPoint {
        &self.points[index]
    }

    /// Number of attached points.
    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    /// Index of the attached point (marker) with this name.
    pub fn point_index(&self, name: &str) -> Option<usize> {
        self.point_by_name.get(name).copied()
    }

    /// Sum of all node masses, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.nodes.iter().filter_map(|n| n.mass_kg).sum()
    }

    /// A copy with every length multiplied by `length_factor` (translations, point offsets, CoMs,
    /// prismatic limits and offsets) and every mass by `mass_factor`.
    ///
    /// For the normalised MMM reference model (1000 mm = 1 m of body height, masses summing to 1)
    /// these are the subject's height in metres and mass in kg (Winter scaling).
    pub fn scaled(&self, length_factor: f64, mass_factor: f64) -> KinematicTree {
        let mut tree = self.clone();
        for node in &mut tree.nodes {
            scale_node(node, length_factor, mass_factor);
        }
        for point in &mut tree.points {
            point.offset_mm *= length_factor;
        }
        tree.rebuild_derived();
        tree
    }

    /// A copy in which every node matching `pred` becomes a fixed link, its joint frozen at
    /// `value(node)` (rad or mm), folded into the pre-transform. Mimic joints of a frozen source are
    /// frozen too.
    pub fn with_fixed_joints(
        &self,
        mut pred: impl FnMut(&Node) -> bool,
        mut value: impl FnMut(&Node) -> f64,
    ) -> Result<KinematicTree, TreeError> {
        let mut nodes = self.nodes.clone();
        let mut frozen_value = vec![None; nodes.len()];
        for (i, node) in self.nodes.iter().enumerate() {
            if node.joint.is_movable() && node.mimic.is_none() && pred(node) {
                frozen_value[i] = Some(value(node));
            }
        }
        for (i, node) in self.nodes.iter().enumerate() {
            if let Some(m) = node.mimic {
                if let Some(v) = frozen_value[m.source] {
                    frozen_value[i] = Some(m.multiplier * v + m.offset);
                }
            }
        }
        for (node, v) in nodes.iter_mut().zip(frozen_value) {
            if let Some(v) = v {
                node.pre_transform_mm *= joint_transform(&node.joint, v);
                node.joint = JointKind::Fixed;
                node.limits = Limits::LOCKED;
                node.mimic = None;
            }
        }
        KinematicTree::new(nodes, self.points.clone())
    }

    fn rebuild_derived(&mut self) {
        for (i, &n) in self.dof_nodes.iter().enumerate() {
            self.lower_rad_or_mm[i] = self.nodes[n].limits.lo;
            self.upper_rad_or_mm[i] = self.nodes[n].limits.hi;
        }
        let point_nodes: Vec<usize> = self.points.iter().map(|p| p.node).collect();
        self.program = compile(&self.nodes, &self.node_dofs, &point_nodes);
    }
}

fn check_nodes(nodes: &[Node]) -> Result<(), TreeError> {
    if nodes.is_empty() {
        return Err(TreeError::Empty);
    }
    for (i, node) in nodes.iter().enumerate() {
        match node.parent {
            None if i != 0 => {
                return Err(TreeError::Root {
                    name: node.name.clone(),
                    index: i,
                })
            }
            Some(_) if i == 0 => {
                return Err(TreeError::Root {
                    name: node.name.clone(),
                    index: i,
                })
            }
            Some(p) if p >= i => {
                return Err(TreeError::NotTopological {
                    name: node.name.clone(),
                    index: i,
                    parent: p,
                })
            }
            _ => {}
        }
        if node.limits.lo.is_nan() || node.limits.hi.is_nan() || node.limits.lo > node.limits.hi {
            return Err(TreeError::Limits {
                name: node.name.clone(),
                lo: node.limits.lo,
                hi: node.limits.hi,
            });
        }
        if !node_is_finite(node) {
            return Err(TreeError::NotFinite {
                name: node.name.clone(),
            });
        }
    }
    Ok(())
}

fn node_is_finite(node: &Node) -> bool {
    let t = &node.pre_transform_mm;
    let axis_ok = node
        .joint
        .axis()
        .is_none_or(|a| a.iter().all(|v| v.is_finite()));
    t.translation
        .vector
        .iter()
        .chain(t.rotation.matrix().iter())
        .all(|v| v.is_finite())
        && axis_ok
        && node.mass_kg.is_none_or(f64::is_finite)
        && node.com_mm.is_none_or(|c| c.iter().all(|v| v.is_finite()))
}

fn check_points(nodes: &[Node], points: &[AttachedPoint]) -> Result<(), TreeError> {
    for p in points {
        if p.node >= nodes.len() {
            return Err(TreeError::PointNode {
                name: p.name.clone(),
                node: p.node,
            });
        }
    }
    Ok(())
}

fn check_mimics(nodes: &[Node], node_dofs: &[Option<usize>]) -> Result<(), TreeError> {
    for (i, node) in nodes.iter().enumerate() {
        if let Some(m) = node.mimic {
            let source_ok = m.source != i && node_dofs.get(m.source).copied().flatten().is_some();
            if !source_ok || !node.joint.is_movable() {
                return Err(TreeError::MimicSource {
                    name: node.name.clone(),
                    source_index: m.source,
                });
            }
        }
    }
    Ok(())
}

fn name_index<'a>(
    names: impl Iterator<Item = &'a str>,
    duplicate: fn(String) -> TreeError,
) -> Result<HashMap<String, usize>, TreeError> {
    let mut map = HashMap::new();
    for (i, name) in names.enumerate() {
        if map.insert(name.to_owned(), i).is_some() {
            return Err(duplicate(name.to_owned()));
        }
    }
    Ok(map)
}

/// Depth-first order from the single parentless node; fails on several roots, cycles or bad indices.
fn depth_first_order(nodes: &[Node]) -> Result<Vec<usize>, TreeError> {
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
    let mut roots = Vec::new();
    for (i, node) in nodes.iter().enumerate() {
        match node.parent {
            None => roots.push(i),
            Some(p) if p < nodes.len() && p != i => children[p].push(i),
            Some(_) => {
                return Err(TreeError::Unreachable {
                    name: node.name.clone(),
                })
            }
        }
    }
    let root = match roots.as_slice() {
        [r] => *r,
        [] => return Err(TreeError::Empty),
        [_, second, ..] => {
            return Err(TreeError::Root {
                name: nodes[*second].name.clone(),
                index: *second,
            })
        }
    };
    let mut order = Vec::with_capacity(nodes.len());
    let mut stack = vec![root];
    while let Some(i) = stack.pop() {
        order.push(i);
        stack.extend(children[i].iter().rev());
    }
    if order.len() != nodes.len() {
        let mut seen = vec![false; nodes.len()];
        order.iter().for_each(|&i| seen[i] = true);
        let missing = seen.iter().position(|s| !s).unwrap_or(0);
        return Err(TreeError::Unreachable {
            name: nodes[missing].name.clone(),
        });
    }
    Ok(order)
}

fn scale_node(node: &mut Node, length: f64, mass: f64) {
    node.pre_transform_mm.translation.vector *= length;
    node.com_mm = node.com_mm.map(|c| c * length);
    node.mass_kg = node.mass_kg.map(|m| m * mass);
    if let JointKind::Prismatic { .. } = node.joint {
        node.limits = Limits {
            lo: node.limits.lo * length,
            hi: node.limits.hi * length,
        };
        if let Some(m) = node.mimic.as_mut() {
            m.offset *= length;
        }
    }
}
