//! An MMM motion as BVH: the skeleton of its kinematic tree (the reference model scaled to the
//! subject, or a robot), one BVH joint per chain of co-located movable joints.
//!
//! Chains: a movable node whose pre-transform has no translation joins its movable parent's chain
//! (up to 3 nodes): `BPx → BPz → BPy` is the BVH joint `BP` with channels in the model's chain
//! order. The root is the model pose, with rotation channels in its RPY order (`R = Rz·Ry·Rx`).
//! Axes are converted to the BVH frame ([`UpAxis::bvh_to_mmm`]), so with Y up MMM `x → z → y`
//! chains become `Xrotation Yrotation Zrotation` and the root `Yrotation Zrotation Xrotation`;
//! with Z up the letters are the model's own (`Xrotation Zrotation Yrotation`, root
//! `Zrotation Yrotation Xrotation`).
//!
//! BVH has no rest rotations, so each BVH joint's rest frame is world-aligned: its rotation is
//! `C · M(t) · M(rest)ᵀ · Cᵀ` (C the axis change, M the node's world rotation), its offset the rest
//! position difference to its parent. BVH forward kinematics then puts every joint exactly where
//! the model's FK puts the node: positions are exact whatever the model's frames; only for joints
//! whose frames are world-aligned at rest (all body joints) are the channel values the joint
//! angles themselves (in degrees, signs following the axis change).

use mmm::kinematics::motion::{Missing, MotionFk};
use mmm::kinematics::{KinematicTree, ModelPose};
use mmm::Motion;
use nalgebra::{Matrix3, Vector3};

use super::{euler_angles, Axis, Bvh, BvhJoint, Channel, UpAxis};
use crate::marker::LengthUnit;

/// How to write a motion as BVH.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportOptions {
    /// Y up (Blender's default import) or Z up (MMM's own axes).
    pub up: UpAxis,
    /// Length unit of offsets and root positions; metres for Blender (1 unit = 1 m).
    pub unit: LengthUnit,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            up: UpAxis::Y,
            unit: LengthUnit::M,
        }
    }
}

/// A motion's BVH and what it is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhExport {
    /// The BVH document: hierarchy and motion channels.
    pub bvh: Bvh,
    /// Per BVH joint: the tree node or attached point (virtual marker) it sits at. An end site is
    /// the node or point farthest from its joint in the rigid part that the joint closes.
    pub sources: Vec<Source>,
    /// Things guessed or filled in (missing samples, non-uniform timesteps).
    pub warnings: Vec<mmm::Warning>,
}

/// What a BVH joint of an export stands for in the kinematic tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// A node's origin (a joint centre, or a segment end).
    Node(usize),
    /// An attached point (e.g. the `LTOE` marker closing the foot).
    Point(usize),
}

impl Source {
    /// Its world position (mm) in a workspace that FK of the same tree has filled.
    pub fn world_mm(self, ws: &mmm::FkWorkspace) -> Vector3<f64> {
        match self {
            Source::Node(i) => ws.node_origin_mm(i).coords,
            Source::Point(p) => ws.point_world_mm(p).coords,
        }
    }
}

/// One BVH joint of the skeleton (not an end site).
struct Chain {
    /// Tree nodes of the chain, root-most first; the last one's frame is the BVH joint's frame.
    nodes: Vec<usize>,
    parent: Option<usize>,
    order: [Axis; 3],
    /// Whether a prismatic node is in the chain (the joint then gets position channels).
    translates: bool,
}

/// The skeleton of a tree: chains, their rest frames and end sites.
struct Skeleton {
    chains: Vec<Chain>,
    /// Depth-first order of BVH joints: `Ok(chain)` or `Err((chain, place))` for the end site
    /// closing a chain.
    order: Vec<Result<usize, (usize, usize)>>,
    /// Rest world rotation of each chain's frame (MMM axes).
    rest_rotation: Vec<Matrix3<f64>>,
    /// Rest world position of each place: the tree's nodes, then its attached points; mm.
    rest_origin_mm: Vec<Vector3<f64>>,
}

/// Build the BVH of `motion` on `tree` (the tree the motion's joints refer to, already scaled).
/// Joints of the motion that the tree lacks are ignored; tree joints the motion lacks stay at 0.
pub fn from_motion(motion: &Motion, tree: &KinematicTree, options: ExportOptions) -> BvhExport {
    let c = options.up.bvh_to_mmm(); // its own inverse: MMM → BVH too
    let skeleton = Skeleton::new(tree, &c);
    let mut warnings = Vec::new();
    let trajectory = motion.joint_trajectory();
    let frames = trajectory.frames();
    let mut values = Vec::new();
    let mm_per_unit = options.unit.to_mm();
    let mut world: Vec<Matrix3<f64>> = vec![Matrix3::identity(); skeleton.chains.len()];
    let fk = MotionFk::new(tree, &trajectory, Missing::Zero);
    // Missing::Zero runs FK on every frame: BVH has no gaps.
    let missing = fk.for_each(|frame| {
        if let Some(ws) = frame.fk {
            skeleton.frame_channels(ws, &c, mm_per_unit, &mut world, &mut values);
        }
    });
    if missing.values > 0 {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::ValueClamped,
            format!(
                "motion '{}': {} missing joint or root samples written as 0",
                motion.name, missing.values
            ),
        ));
    }
    let frame_time_s = frame_time(&trajectory.timesteps_s, &motion.name, &mut warnings);
    let (joints, places) = skeleton.joints(tree, &c, mm_per_unit);
    let n = tree.node_count();
    let sources = places
        .into_iter()
        .map(|p| {
            if p < n {
                Source::Node(p)
            } else {
                Source::Point(p - n)
            }
        })
        .collect();
    BvhExport {
        bvh: Bvh {
            joints,
            frame_time_s,
            frames,
            values,
        },
        sources,
        warnings,
    }
}

/// The mean step of the timesteps; a warning when they are not evenly spaced (BVH has one rate).
fn frame_time(t: &[f64], motion: &str, warnings: &mut Vec<mmm::Warning>) -> f64 {
    let rate = crate::marker::estimate_rate(t);
    if rate <= 0.0 {
        warnings.push(mmm::Warning::new(
            mmm::WarningKind::Guessed,
            format!("motion '{motion}': fewer than 2 timesteps, Frame Time set to 0.01 s"),
        ));
        return 0.01;
    }
    let step = 1.0 / rate;
    let uneven = t
        .windows(2)
        .any(|w| ((w[1] - w[0]) - step).abs() > 1e-6 * step.max(1e-3));
    if uneven {
        warnings.push(mmm::Warning::new(mmm::WarningKind::Guessed, format!(
            "motion '{motion}': timesteps are not evenly spaced; BVH frames use the mean step {step} s"
        )));
    }
    step
}

impl Skeleton {
    fn new(tree: &KinematicTree, c: &Matrix3<f64>) -> Skeleton {
        let n = tree.node_count();
        let mut rest = tree.workspace();
        tree.forward(
            &ModelPose::IDENTITY,
            &vec![0.0; tree.dof_count()],
            &mut rest,
        );
        let mut chains: Vec<Chain> = Vec::new();
        // The chain whose frame each node rides in, and whether it is rigidly attached to the
        // chain's last frame (false for nodes hanging off the middle of a chain).
        let mut chain_of: Vec<usize> = vec![0; n];
        let mut rigid: Vec<bool> = vec![true; n];
        for i in 0..n {
            let node = tree.node(i);
            let Some(p) = node.parent else {
                chains.push(Chain {
                    nodes: vec![0],
                    parent: None,
                    order: [2, 1, 0].map(|k| mapped_axis(c, &Vector3::ith(k, 1.0))),
                    translates: true,
                });
                continue;
            };
            let pc = chain_of[p];
            let at_chain_end = chains[pc].nodes.last() == Some(&p);
            if !node.joint.is_movable() {
                chain_of[i] = pc;
                // Below a fixed node: as rigid as it; below a joint: only if it ends its chain.
                rigid[i] = if tree.node(p).joint.is_movable() {
                    at_chain_end
                } else {
                    rigid[p]
                };
                continue;
            }
            let co_located = node.pre_transform_mm.translation.vector.norm() < 1e-9;
            let joins = pc != 0
                && at_chain_end
                && co_located
                && tree.node(p).joint.is_movable()
                && chains[pc].nodes.len() < 3;
            if joins {
                chains[pc].nodes.push(i);
                chain_of[i] = pc;
            } else {
                chains.push(Chain {
                    nodes: vec![i],
                    parent: Some(pc),
                    order: [Axis::X, Axis::Y, Axis::Z],
                    translates: false,
                });
                chain_of[i] = chains.len() - 1;
            }
        }
        let rest_rotation: Vec<Matrix3<f64>> = chains
            .iter()
            .map(|ch| {
                *rest
                    .node_world(*ch.nodes.last().unwrap_or(&0))
                    .rotation
                    .matrix()
            })
            .collect();
        for ch in chains.iter_mut().skip(1) {
            let axes = ch.nodes.iter().map(|&i| {
                let node = tree.node(i);
                let pre_joint = rest.node_world(i).rotation.matrix();
                node.joint
                    .axis()
                    .map(|a| mapped_axis_opt(c, &(pre_joint * a.into_inner())))
            });
            ch.translates = ch.nodes.iter().any(|&i| {
                matches!(
                    tree.node(i).joint,
                    mmm::kinematics::JointKind::Prismatic { .. }
                )
            });
            ch.order = chain_order(axes.map(Option::flatten));
        }
        let rest_origin_mm = (0..n)
            .map(|i| rest.node_origin_mm(i).coords)
            .chain(rest.points_world_mm().iter().map(|p| p.coords))
            .collect();
        let mut skeleton = Skeleton {
            chains,
            order: Vec::new(),
            rest_rotation,
            rest_origin_mm,
        };
        skeleton.order = skeleton.depth_first(tree, &chain_of, &rigid);
        skeleton
    }

    /// The channel values of one frame (`ws` after FK), appended to `values` in BVH joint order;
    /// `world` (one per chain) is scratch for each chain's rotation from its rest frame, BVH axes.
    fn frame_channels(
        &self,
        ws: &mmm::FkWorkspace,
        c: &Matrix3<f64>,
        mm_per_unit: f64,
        world: &mut [Matrix3<f64>],
        values: &mut Vec<f64>,
    ) {
        for (k, w) in world.iter_mut().enumerate() {
            let m = ws.node_world(self.frame_node(k)).rotation.matrix();
            *w = c * m * self.rest_rotation[k].transpose() * c;
        }
        for entry in &self.order {
            let Ok(k) = *entry else { continue };
            let chain = &self.chains[k];
            let (parent_world, parent_origin) = match chain.parent {
                Some(p) => (world[p], ws.node_origin_mm(self.frame_node(p)).coords),
                None => (Matrix3::identity(), Vector3::zeros()),
            };
            if chain.parent.is_none() || chain.translates {
                let origin = ws.node_origin_mm(chain.nodes[0]).coords;
                let local = parent_world.transpose() * (c * (origin - parent_origin)) / mm_per_unit;
                values.extend_from_slice(local.as_slice());
            }
            let local = parent_world.transpose() * world[k];
            values.extend(euler_angles(&local, chain.order).map(f64::to_degrees));
        }
    }

    /// The node whose frame chain `k` moves in.
    fn frame_node(&self, k: usize) -> usize {
        *self.chains[k].nodes.last().unwrap_or(&0)
    }

    /// Chains depth-first, each leaf chain followed by its end site (the rigidly attached node or
    /// point farthest from the chain's origin), when it has one at a distance.
    fn depth_first(
        &self,
        tree: &KinematicTree,
        chain_of: &[usize],
        rigid: &[bool],
    ) -> Vec<Result<usize, (usize, usize)>> {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); self.chains.len()];
        for (k, ch) in self.chains.iter().enumerate() {
            if let Some(p) = ch.parent {
                children[p].push(k);
            }
        }
        let mut end: Vec<Option<(usize, f64)>> = vec![None; self.chains.len()];
        let n = tree.node_count();
        // A node closes its chain if rigidly attached and not one of the chain's joints; a point
        // if its node is the chain's last joint or such a node.
        let nodes = (0..n).filter(|&i| !self.chains[chain_of[i]].nodes.contains(&i));
        let points = tree.points().iter().enumerate().filter_map(|(p, point)| {
            let i = point.node;
            let on_chain_end = self.frame_node(chain_of[i]) == i;
            let fixed = !self.chains[chain_of[i]].nodes.contains(&i);
            (on_chain_end || fixed).then_some((n + p, i))
        });
        for (place, i) in nodes.map(|i| (i, i)).chain(points) {
            let k = chain_of[i];
            if !rigid[i] {
                continue;
            }
            let d =
                (self.rest_origin_mm[place] - self.rest_origin_mm[self.chains[k].nodes[0]]).norm();
            if d > 1e-9 && end[k].is_none_or(|(_, best)| d > best) {
                end[k] = Some((place, d));
            }
        }
        let mut order = Vec::new();
        let mut stack = vec![0usize];
        while let Some(k) = stack.pop() {
            order.push(Ok(k));
            if children[k].is_empty() {
                if let Some((node, _)) = end[k] {
                    order.push(Err((k, node)));
                }
            }
            stack.extend(children[k].iter().rev());
        }
        order
    }

    /// The BVH joints in depth-first order and the tree node of each.
    fn joints(
        &self,
        tree: &KinematicTree,
        c: &Matrix3<f64>,
        mm_per_unit: f64,
    ) -> (Vec<BvhJoint>, Vec<usize>) {
        let mut names = Vec::new();
        let mut index_of_chain = vec![0usize; self.chains.len()];
        let mut joints = Vec::new();
        let mut nodes = Vec::new();
        for entry in &self.order {
            let (chain, node, end_site) = match *entry {
                Ok(k) => (k, self.chains[k].nodes[0], false),
                Err((k, node)) => (k, node, true),
            };
            let ch = &self.chains[chain];
            let (parent, base) = if end_site {
                (
                    Some(index_of_chain[chain]),
                    self.rest_origin_mm[ch.nodes[0]],
                )
            } else {
                match ch.parent {
                    Some(p) => (
                        Some(index_of_chain[p]),
                        self.rest_origin_mm[self.chains[p].nodes[0]],
                    ),
                    None => (None, self.rest_origin_mm[node]),
                }
            };
            let offset: [f64; 3] = (c * (self.rest_origin_mm[node] - base) / mm_per_unit).into();
            let mut channels = Vec::new();
            if !end_site {
                if ch.parent.is_none() || ch.translates {
                    channels.extend([Axis::X, Axis::Y, Axis::Z].map(Channel::Position));
                }
                channels.extend(ch.order.map(Channel::Rotation));
            }
            let name = if end_site {
                format!("{}_End", joints_name(&joints, parent))
            } else {
                unique(chain_name(tree, &ch.nodes), &mut names)
            };
            if !end_site {
                index_of_chain[chain] = joints.len();
            }
            joints.push(BvhJoint {
                name,
                parent,
                offset,
                channels,
                end_site,
            });
            nodes.push(node);
        }
        (joints, nodes)
    }
}

fn joints_name(joints: &[BvhJoint], parent: Option<usize>) -> String {
    parent.map_or_else(String::new, |p| joints[p].name.clone())
}

/// The BVH axis `C · v` lies along, for a unit coordinate vector.
fn mapped_axis(c: &Matrix3<f64>, v: &Vector3<f64>) -> Axis {
    mapped_axis_opt(c, v).unwrap_or(Axis::X)
}

/// The BVH axis `C · v` lies along, if it is (within 1e-6) a coordinate axis.
fn mapped_axis_opt(c: &Matrix3<f64>, v: &Vector3<f64>) -> Option<Axis> {
    let m = c * v;
    (0..3)
        .find(|&k| (m[k].abs() - 1.0).abs() < 1e-6)
        .and_then(Axis::from_index)
}

/// The chain's axes in order, then the missing ones in X, Y, Z order; a joint axis that is no
/// coordinate axis (finger frames) leaves its slot to that fill-in.
fn chain_order(axes: impl Iterator<Item = Option<Axis>>) -> [Axis; 3] {
    let mut order: Vec<Axis> = Vec::with_capacity(3);
    for a in axes.flatten() {
        if !order.contains(&a) {
            order.push(a);
        }
    }
    for a in [Axis::X, Axis::Y, Axis::Z] {
        if !order.contains(&a) {
            order.push(a);
        }
    }
    [order[0], order[1], order[2]]
}

/// `BPx_joint, BPz_joint, BPy_joint` → `BP`; a single node keeps its name without `_joint`
/// (`LMrot`), except a trailing axis letter after an upper-case one (`LFx` → `LF`).
fn chain_name(tree: &KinematicTree, nodes: &[usize]) -> String {
    let first = &tree.node(nodes[0]).name;
    let base = first
        .strip_suffix("_joint")
        .or_else(|| first.strip_suffix("_Joint"))
        .unwrap_or(first);
    let strip_axis = nodes.len() > 1 || {
        let b = base.as_bytes();
        b.len() >= 2 && b[b.len() - 2].is_ascii_uppercase()
    };
    match base.chars().last() {
        Some('x' | 'y' | 'z') if strip_axis && base.len() > 1 => base[..base.len() - 1].to_string(),
        _ => base.to_string(),
    }
}

/// `name`, or `name_2`, `name_3`, … when taken.
fn unique(name: String, taken: &mut Vec<String>) -> String {
    let mut candidate = name.clone();
    let mut k = 2;
    while taken.contains(&candidate) {
        candidate = format!("{name}_{k}");
        k += 1;
    }
    taken.push(candidate.clone());
    candidate
}
