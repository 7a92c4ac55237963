//! From the merged element tree to the robot: compiler settings, default classes, the body walk
//! (MuJoCo order), then the kinematic nodes.

use std::collections::{HashMap, HashSet};

use nalgebra::{Rotation3, Translation3, Unit, Vector3};

use mmm::kinematics::{JointKind, KinematicTree, Limits, Node as TreeNode, RigidTransform};

use super::source::{children_with_places, Document, Node};
use super::spatial::{self, Angles};
use super::{MjcfError, MjcfGeom, MjcfJoint, MjcfJointKind, MjcfModel, MjcfSite};
use crate::mimic::MimicTag;
use crate::robot::{FloatingBase, Robot, RobotSource};
use crate::MimicMode;

/// The name of the top-level default class.
const MAIN: &str = "main";

/// Attributes of one default class, per element type (`joint`, `geom`, `site`, …), with those
/// of its parent classes merged in.
type Class = HashMap<String, HashMap<String, String>>;

/// A body found by the walk; `bodies[0]` is the world.
struct Body {
    name: Option<String>,
    parent: usize,
    local_mm: RigidTransform,
    joints: Vec<Joint>,
    place: String,
    file: String,
}

struct Joint {
    name: Option<String>,
    kind: MjcfJointKind,
    axis: Unit<Vector3<f64>>,
    anchor_mm: Vector3<f64>,
    /// rad or m.
    reference: f64,
    /// rad or m.
    range: Option<[f64; 2]>,
    place: String,
    file: String,
}

struct Site {
    name: Option<String>,
    body: usize,
    local_mm: RigidTransform,
}

/// One element with its class, for attribute look-ups in MuJoCo's precedence.
struct Attrs<'a> {
    node: &'a Node,
    class: Option<&'a HashMap<String, String>>,
    place: &'a str,
    file: String,
}

impl<'a> Attrs<'a> {
    /// The element's attribute, else its class's.
    fn get(&self, key: &str) -> Option<&'a str> {
        self.node
            .attr(key)
            .or_else(|| self.class?.get(key).map(String::as_str))
    }

    fn error(&self, key: &str, value: &str, problem: impl Into<String>) -> MjcfError {
        MjcfError::Attribute {
            file: self.file.clone(),
            place: self.place.to_owned(),
            attribute: key.to_owned(),
            value: value.chars().take(80).collect(),
            problem: problem.into(),
        }
    }

    /// `key` as `min..=max` numbers, `None` when not given.
    fn numbers(&self, key: &str, min: usize, max: usize) -> Result<Option<Vec<f64>>, MjcfError> {
        let Some(text) = self.get(key) else {
            return Ok(None);
        };
        let count = if min == max {
            format!("{min}")
        } else {
            format!("{min} to {max}")
        };
        match spatial::numbers(text) {
            Some(v) if (min..=max).contains(&v.len()) => Ok(Some(v)),
            _ => Err(self.error(key, text, format!("expected {count} finite numbers"))),
        }
    }

    fn vector(&self, key: &str) -> Result<Option<Vector3<f64>>, MjcfError> {
        Ok(self
            .numbers(key, 3, 3)?
            .map(|v| Vector3::new(v[0], v[1], v[2])))
    }

    fn boolean(&self, key: &str) -> Result<Option<bool>, MjcfError> {
        match self.get(key) {
            None => Ok(None),
            Some("true") => Ok(Some(true)),
            Some("false") => Ok(Some(false)),
            Some(other) => Err(self.error(key, other, "expected `true` or `false`")),
        }
    }

    fn unsupported(&self, what: impl Into<String>) -> MjcfError {
        MjcfError::Unsupported {
            file: self.file.clone(),
            place: self.place.to_owned(),
            what: what.into(),
        }
    }

    fn model_error(&self, problem: impl Into<String>) -> MjcfError {
        MjcfError::Model {
            file: self.file.clone(),
            place: self.place.to_owned(),
            problem: problem.into(),
        }
    }

    /// The rotation the element's orientation attributes give (identity when none). The element's
    /// own attributes replace its class's; two forms on one element are an error.
    fn orientation(&self, angles: &Angles) -> Result<Rotation3<f64>, MjcfError> {
        const FORMS: [&str; 5] = ["quat", "axisangle", "euler", "xyaxes", "zaxis"];
        let own: Vec<&str> = FORMS
            .into_iter()
            .filter(|f| self.node.attr(f).is_some())
            .collect();
        let given = if own.is_empty() {
            FORMS
                .into_iter()
                .filter(|f| self.get(f).is_some())
                .collect()
        } else {
            own
        };
        let form = match given.as_slice() {
            [] => return Ok(Rotation3::identity()),
            [one] => *one,
            [a, b, ..] => {
                let value = self.get(b).unwrap_or_default();
                return Err(self.error(b, value, format!("a second orientation beside `{a}`")));
            }
        };
        let count = match form {
            "quat" | "axisangle" => 4,
            "xyaxes" => 6,
            _ => 3,
        };
        let v = self.numbers(form, count, count)?.unwrap_or_default();
        let value = self.get(form).unwrap_or_default();
        match form {
            "quat" => spatial::quat(&v),
            "axisangle" => spatial::axisangle(&v, angles),
            "euler" => Ok(spatial::euler(&v, angles)),
            "xyaxes" => spatial::xyaxes(&v),
            _ => spatial::zaxis(&v),
        }
        .map_err(|problem| self.error(form, value, problem))
    }

    /// `pos` (m) and orientation as a transform in mm.
    fn frame(&self, angles: &Angles) -> Result<RigidTransform, MjcfError> {
        let pos = self.vector("pos")?.unwrap_or_default();
        Ok(RigidTransform::from_parts(
            Translation3::from(pos * 1000.0),
            self.orientation(angles)?,
        ))
    }
}

/// Compiler settings, classes and assets, then the walk's results.
struct Builder<'a> {
    doc: &'a Document,
    angles: Angles,
    autolimits: bool,
    classes: HashMap<String, Class>,
    meshes: HashMap<String, String>,
    bodies: Vec<Body>,
    sites: Vec<Site>,
    geoms: Vec<(usize, MjcfGeom)>,
}

pub(super) fn build(
    doc: &Document,
    mimic: MimicMode,
    source: RobotSource,
) -> Result<MjcfModel, MjcfError> {
    let root = &doc.root;
    let mut b = Builder {
        doc,
        angles: Angles::default(),
        autolimits: true,
        classes: HashMap::new(),
        meshes: HashMap::new(),
        bodies: vec![Body {
            name: Some("world".into()),
            parent: 0,
            local_mm: RigidTransform::identity(),
            joints: Vec::new(),
            place: "mujoco/worldbody".into(),
            file: doc.file_of(root),
        }],
        sites: Vec::new(),
        geoms: Vec::new(),
    };
    for (child, place) in children_with_places(root, "mujoco") {
        match child.name.as_str() {
            "compiler" => b.compiler(child, &place)?,
            "default" => {
                let class = child.attr("class").unwrap_or(MAIN).to_owned();
                b.defaults(child, &place, class, &Class::new())?;
            }
            "asset" => b.assets(child),
            _ => {}
        }
    }
    for (child, place) in children_with_places(root, "mujoco") {
        if child.name == "worldbody" {
            b.walk(child, &place, 0, &RigidTransform::identity(), MAIN, false)?;
        }
    }
    b.finish(mimic, source)
}

/// The attributes of `node` with its class's defaults for its element type.
fn attrs<'n>(
    doc: &Document,
    node: &'n Node,
    place: &'n str,
    class: Option<&'n Class>,
) -> Attrs<'n> {
    Attrs {
        node,
        class: class.and_then(|c| c.get(&node.name)),
        place,
        file: doc.file_of(node),
    }
}

impl<'a> Builder<'a> {
    /// The class of an element: its own `class`, else the inherited `childclass`.
    fn class_of(
        &self,
        node: &Node,
        place: &str,
        inherited: &str,
    ) -> Result<Option<&Class>, MjcfError> {
        let name = node.attr("class").unwrap_or(inherited);
        self.class_named(node, place, name)
    }

    fn class_named(
        &self,
        node: &Node,
        place: &str,
        name: &str,
    ) -> Result<Option<&Class>, MjcfError> {
        match self.classes.get(name) {
            Some(class) => Ok(Some(class)),
            None if name == MAIN => Ok(None),
            None => Err(MjcfError::UnknownClass {
                file: self.doc.file_of(node),
                place: place.to_owned(),
                class: name.to_owned(),
            }),
        }
    }

    fn compiler(&mut self, node: &Node, place: &str) -> Result<(), MjcfError> {
        let a = attrs(self.doc, node, place, None);
        match a.get("angle") {
            None => {}
            Some("degree") => self.angles.to_rad = std::f64::consts::PI / 180.0,
            Some("radian") => self.angles.to_rad = 1.0,
            Some(other) => return Err(a.error("angle", other, "expected `degree` or `radian`")),
        }
        if let Some(seq) = a.get("eulerseq") {
            let bytes = seq.as_bytes();
            match bytes {
                [x, y, z] if bytes.iter().all(|c| b"xyzXYZ".contains(c)) => {
                    self.angles.eulerseq = [*x, *y, *z];
                }
                _ => return Err(a.error("eulerseq", seq, "expected 3 of x, y, z, X, Y, Z")),
            }
        }
        if let Some(v) = a.boolean("autolimits")? {
            self.autolimits = v;
        }
        if a.get("coordinate") == Some("global") {
            return Err(a.unsupported("coordinate=\"global\" (removed from MuJoCo)"));
        }
        Ok(())
    }

    /// Records a `<default>` class and its nested classes.
    fn defaults(
        &mut self,
        node: &Node,
        place: &str,
        name: String,
        parent: &Class,
    ) -> Result<(), MjcfError> {
        let mut class = parent.clone();
        for child in &node.children {
            if child.name != "default" {
                let entry = class.entry(child.name.clone()).or_default();
                for (k, v) in &child.attributes {
                    entry.insert(k.clone(), v.clone());
                }
            }
        }
        if self.classes.contains_key(&name) {
            return Err(attrs(self.doc, node, place, None)
                .model_error(format!("default class `{name}` is defined twice")));
        }
        self.classes.insert(name, class.clone());
        for (child, child_place) in children_with_places(node, place) {
            if child.name == "default" {
                let Some(sub) = child.attr("class") else {
                    return Err(attrs(self.doc, child, &child_place, None)
                        .model_error("a nested <default> needs a `class`"));
                };
                self.defaults(child, &child_place, sub.to_owned(), &class)?;
            }
        }
        Ok(())
    }

    /// Mesh assets by name (the `name`, else the file's stem).
    fn assets(&mut self, node: &Node) {
        for mesh in node.children_named("mesh") {
            let file = mesh.attr("file").map(str::to_owned);
            let stem = file.as_deref().and_then(|f| {
                std::path::Path::new(f)
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
            });
            if let Some(name) = mesh.attr("name").map(str::to_owned).or(stem) {
                self.meshes.insert(name, file.unwrap_or_default());
            }
        }
    }

    /// The children of a body (or frame, or the world) in document order.
    fn walk(
        &mut self,
        node: &Node,
        place: &str,
        body: usize,
        frame_mm: &RigidTransform,
        childclass: &str,
        in_frame: bool,
    ) -> Result<(), MjcfError> {
        let doc = self.doc;
        for (child, child_place) in children_with_places(node, place) {
            let unsupported = |what: String| MjcfError::Unsupported {
                file: doc.file_of(child),
                place: child_place.clone(),
                what,
            };
            match child.name.as_str() {
                "body" | "frame" => {
                    let inherited = match child.attr("childclass") {
                        Some(c) => {
                            self.class_named(child, &child_place, c)?;
                            c
                        }
                        None => childclass,
                    };
                    let a = attrs(self.doc, child, &child_place, None);
                    let local = frame_mm * a.frame(&self.angles)?;
                    if child.name == "frame" {
                        self.walk(child, &child_place, body, &local, inherited, true)?;
                    } else {
                        self.bodies.push(Body {
                            name: child.attr("name").map(str::to_owned),
                            parent: body,
                            local_mm: local,
                            joints: Vec::new(),
                            place: child_place.clone(),
                            file: a.file.clone(),
                        });
                        let id = self.bodies.len() - 1;
                        let identity = RigidTransform::identity();
                        self.walk(child, &child_place, id, &identity, inherited, false)?;
                    }
                }
                "joint" | "freejoint" => {
                    if in_frame {
                        return Err(unsupported("a joint inside a <frame>".into()));
                    }
                    let joint = self.joint(child, &child_place, childclass)?;
                    if body == 0 {
                        return Err(MjcfError::Model {
                            file: joint.file,
                            place: joint.place,
                            problem: "a joint on the world body".into(),
                        });
                    }
                    self.bodies[body].joints.push(joint);
                }
                "site" => {
                    let class = self.class_of(child, &child_place, childclass)?;
                    let a = attrs(self.doc, child, &child_place, class);
                    let local = match placed_by_fromto(&a)? {
                        Some((tf, _)) => tf,
                        None => a.frame(&self.angles)?,
                    };
                    self.sites.push(Site {
                        name: child.attr("name").map(str::to_owned),
                        body,
                        local_mm: frame_mm * local,
                    });
                }
                "geom" => {
                    let class = self.class_of(child, &child_place, childclass)?;
                    let a = attrs(self.doc, child, &child_place, class);
                    let geom = self.geom(&a, frame_mm)?;
                    self.geoms.push((body, geom));
                }
                "replicate" | "attach" | "composite" | "flexcomp" => {
                    return Err(unsupported(format!(
                        "<{}> (it generates bodies this loader does not build)",
                        child.name
                    )));
                }
                _ => {} // inertial, camera, light, plugin: nothing for kinematics
            }
        }
        Ok(())
    }

    fn joint(&self, node: &Node, place: &str, childclass: &str) -> Result<Joint, MjcfError> {
        let file = self.doc.file_of(node);
        let name = node.attr("name").map(str::to_owned);
        let label = name.as_deref().unwrap_or("(unnamed)");
        if node.name == "freejoint" {
            return Ok(Joint {
                name,
                kind: MjcfJointKind::Free,
                axis: Vector3::z_axis(),
                anchor_mm: Vector3::zeros(),
                reference: 0.0,
                range: None,
                place: place.to_owned(),
                file,
            });
        }
        let class = self.class_of(node, place, childclass)?;
        let a = attrs(self.doc, node, place, class);
        let kind = match a.get("type").unwrap_or("hinge") {
            "hinge" => MjcfJointKind::Hinge,
            "slide" => MjcfJointKind::Slide,
            "free" => MjcfJointKind::Free,
            "ball" => {
                return Err(a.unsupported(format!(
                    "joint `{label}` is a ball joint (3 DoF); our kinematics has 1-DoF joints only"
                )))
            }
            other => {
                return Err(a.error("type", other, "expected hinge, slide, ball or free"));
            }
        };
        let axis_v = a.vector("axis")?.unwrap_or_else(Vector3::z);
        let axis = Unit::try_new(axis_v, 1e-12).ok_or_else(|| {
            a.error(
                "axis",
                a.get("axis").unwrap_or_default(),
                "the axis has zero length",
            )
        })?;
        let anchor_mm = a.vector("pos")?.unwrap_or_default() * 1000.0;
        let unit = if kind == MjcfJointKind::Hinge {
            self.angles.to_rad
        } else {
            1.0
        };
        let reference = a.numbers("ref", 1, 1)?.map_or(0.0, |v| v[0] * unit);
        let range = a
            .numbers("range", 2, 2)?
            .map(|v| [v[0] * unit, v[1] * unit]);
        let limited = match a.get("limited") {
            None | Some("auto") => self.autolimits && range.is_some(),
            Some("true") => true,
            Some("false") => false,
            Some(other) => return Err(a.error("limited", other, "expected true, false or auto")),
        };
        let range = match (limited, range) {
            _ if kind == MjcfJointKind::Free => None,
            (false, _) => None,
            (true, None) => {
                return Err(a.model_error(format!("joint `{label}` is limited but has no range")))
            }
            (true, Some([lo, hi])) if lo > hi => {
                let value = a.get("range").unwrap_or_default();
                return Err(a.error("range", value, "the lower limit is above the upper"));
            }
            (true, r) => r,
        };
        Ok(Joint {
            name,
            kind,
            axis,
            anchor_mm,
            reference,
            range,
            place: place.to_owned(),
            file,
        })
    }

    fn geom(&self, a: &Attrs<'_>, frame_mm: &RigidTransform) -> Result<MjcfGeom, MjcfError> {
        let kind = a.get("type").unwrap_or("sphere").to_owned();
        let mut size = a.numbers("size", 1, 3)?.unwrap_or_default();
        let local = match placed_by_fromto(a)? {
            Some((tf, half)) => {
                let slot = match kind.as_str() {
                    "capsule" | "cylinder" => Some(1),
                    "box" | "ellipsoid" => Some(2),
                    _ => None,
                };
                if let Some(slot) = slot {
                    size.resize(size.len().max(slot + 1), 0.0);
                    size[slot] = half;
                }
                tf
            }
            None => a.frame(&self.angles)?,
        };
        let mesh = a.get("mesh").map(str::to_owned);
        let mesh_file = mesh.as_ref().and_then(|m| self.meshes.get(m)).cloned();
        Ok(MjcfGeom {
            name: a.node.attr("name").unwrap_or_default().to_owned(),
            body: String::new(),
            kind,
            size,
            local_mm: frame_mm * local,
            mesh,
            mesh_file,
        })
    }

    /// Ids, keys, the floating base, the nodes and the tree.
    fn finish(self, mimic: MimicMode, source: RobotSource) -> Result<MjcfModel, MjcfError> {
        let doc = self.doc;
        let model_error = |file: &str, place: &str, problem: String| MjcfError::Model {
            file: file.to_owned(),
            place: place.to_owned(),
            problem,
        };
        let unsupported = |file: &str, place: &str, what: String| MjcfError::Unsupported {
            file: file.to_owned(),
            place: place.to_owned(),
            what,
        };
        let body_keys: Vec<String> = self
            .bodies
            .iter()
            .enumerate()
            .map(|(i, b)| b.name.clone().unwrap_or_else(|| format!("#{i}")))
            .collect();
        let mut seen = HashSet::new();
        for (b, key) in self.bodies.iter().zip(&body_keys) {
            if !seen.insert(key.as_str()) {
                return Err(model_error(
                    &b.file,
                    &b.place,
                    format!("body name `{key}` is used twice"),
                ));
            }
        }
        // Joints in MuJoCo order: bodies in order, each body's joints in document order.
        let mut joints: Vec<MjcfJoint> = Vec::new();
        let mut joint_keys: Vec<Vec<String>> = Vec::with_capacity(self.bodies.len());
        let mut qpos = 0;
        let mut names = HashSet::new();
        for (b, body) in self.bodies.iter().enumerate() {
            let mut keys = Vec::new();
            for j in &body.joints {
                let key = j
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("#{}", joints.len()));
                if j.name.is_some() && !names.insert(key.clone()) {
                    return Err(model_error(
                        &j.file,
                        &j.place,
                        format!("joint name `{key}` is used twice"),
                    ));
                }
                joints.push(MjcfJoint {
                    name: j.name.clone().unwrap_or_default(),
                    key: key.clone(),
                    kind: j.kind,
                    body: body_keys[b].clone(),
                    range: j.range,
                    reference: j.reference,
                    qposadr: qpos,
                });
                qpos += if j.kind == MjcfJointKind::Free { 7 } else { 1 };
                keys.push(key);
            }
            joint_keys.push(keys);
        }
        // The floating base: one free joint, alone on a top-level body.
        let mut floating: Option<usize> = None;
        for (b, body) in self.bodies.iter().enumerate() {
            for j in body.joints.iter().filter(|j| j.kind == MjcfJointKind::Free) {
                if floating.is_some() {
                    return Err(unsupported(
                        &j.file,
                        &j.place,
                        "a second free joint (one floating base only)".into(),
                    ));
                }
                if body.parent != 0 {
                    return Err(unsupported(
                        &j.file,
                        &j.place,
                        "a free joint on a body that is not a child of the world".into(),
                    ));
                }
                if body.joints.len() > 1 {
                    return Err(unsupported(
                        &j.file,
                        &j.place,
                        "a free joint beside other joints of its body".into(),
                    ));
                }
                floating = Some(b);
            }
        }
        if let Some(f) = floating {
            let beside = (1..self.bodies.len()).find(|&b| b != f && self.bodies[b].parent == 0);
            if let Some(other) = beside.map(|b| &self.bodies[b]) {
                return Err(unsupported(
                    &other.file,
                    &other.place,
                    format!(
                        "a body fixed to the world beside the floating base `{}`",
                        body_keys[f]
                    ),
                ));
            }
            if self.sites.iter().any(|s| s.body == 0) {
                let world = &self.bodies[0];
                return Err(unsupported(
                    &world.file,
                    &world.place,
                    format!(
                        "a site on the world body beside the floating base `{}`",
                        body_keys[f]
                    ),
                ));
            }
        }
        // Sites in MuJoCo order: by body, then document order.
        let mut site_order: Vec<usize> = (0..self.sites.len()).collect();
        site_order.sort_by_key(|&i| self.sites[i].body);
        let site_keys: Vec<String> = site_order
            .iter()
            .enumerate()
            .map(|(id, &i)| {
                self.sites[i]
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("#{id}"))
            })
            .collect();
        // Nodes: joints by key; bodies and sites by key unless a joint (or body) has it.
        let movable: HashSet<&str> = joints
            .iter()
            .filter(|j| j.kind != MjcfJointKind::Free)
            .map(|j| j.key.as_str())
            .collect();
        let body_node_name = |key: &str| {
            if movable.contains(key) {
                format!("body:{key}")
            } else {
                key.to_owned()
            }
        };
        let mut nodes: Vec<TreeNode> = Vec::new();
        let mut body_link = vec![0usize; self.bodies.len()];
        let mut links: Vec<(String, usize)> = Vec::new();
        let mut joint_node: HashMap<String, usize> = HashMap::new();
        let first = floating.unwrap_or(0);
        nodes.push(TreeNode::fixed(body_node_name(&body_keys[first]), None));
        body_link[first] = 0;
        for (b, body) in self.bodies.iter().enumerate() {
            if b == first {
                continue;
            }
            let mut last = body_link[body.parent];
            let mut acc = body.local_mm;
            let mut moving = 0;
            for (j, key) in body.joints.iter().zip(&joint_keys[b]) {
                let (pre, kind, next) = match j.kind {
                    MjcfJointKind::Hinge => (
                        acc * Translation3::from(j.anchor_mm)
                            * Rotation3::from_axis_angle(&j.axis, -j.reference),
                        JointKind::Revolute { axis: j.axis },
                        RigidTransform::from_parts(
                            Translation3::from(-j.anchor_mm),
                            Rotation3::identity(),
                        ),
                    ),
                    MjcfJointKind::Slide => (
                        acc * Translation3::from(-j.axis.into_inner() * j.reference * 1000.0),
                        JointKind::Prismatic { axis: j.axis },
                        RigidTransform::identity(),
                    ),
                    MjcfJointKind::Free => continue, // only on the root (checked above)
                };
                let scale = if j.kind == MjcfJointKind::Slide {
                    1000.0
                } else {
                    1.0
                };
                let mut node = TreeNode::fixed(key.clone(), Some(last));
                node.pre_transform_mm = pre;
                node.joint = kind;
                node.limits = j.range.map_or(Limits::UNBOUNDED, |[lo, hi]| Limits {
                    lo: lo * scale,
                    hi: hi * scale,
                });
                nodes.push(node);
                last = nodes.len() - 1;
                joint_node.insert(key.clone(), last);
                acc = next;
                moving += 1;
            }
            if moving == 0 || acc != RigidTransform::identity() {
                let mut node = TreeNode::fixed(body_node_name(&body_keys[b]), Some(last));
                node.pre_transform_mm = acc;
                nodes.push(node);
                last = nodes.len() - 1;
            }
            body_link[b] = last;
        }
        for (b, key) in body_keys.iter().enumerate() {
            if floating.is_none() || b != 0 {
                links.push((key.clone(), body_link[b]));
            }
        }
        let link_names: HashSet<String> = links.iter().map(|(n, _)| n.clone()).collect();
        let mut sites = Vec::with_capacity(site_order.len());
        let mut site_names = HashSet::new();
        for (&i, key) in site_order.iter().zip(&site_keys) {
            let site = &self.sites[i];
            if !site_names.insert(key.clone()) {
                let world = &self.bodies[site.body];
                return Err(model_error(
                    &world.file,
                    &world.place,
                    format!("site name `{key}` is used twice"),
                ));
            }
            let link = if movable.contains(key.as_str()) || link_names.contains(key) {
                format!("site:{key}")
            } else {
                key.clone()
            };
            let mut node = TreeNode::fixed(link.clone(), Some(body_link[site.body]));
            node.pre_transform_mm = site.local_mm;
            nodes.push(node);
            links.push((link.clone(), nodes.len() - 1));
            sites.push(MjcfSite {
                key: key.clone(),
                body: body_keys[site.body].clone(),
                link,
                local_mm: site.local_mm,
            });
        }
        if mimic == MimicMode::Enforce {
            let mimics = equalities(doc, &joints, &joint_node, nodes.len())?;
            let names: HashMap<&str, usize> =
                joint_node.iter().map(|(k, &v)| (k.as_str(), v)).collect();
            crate::mimic::resolve(&mut nodes, &mimics, &names).map_err(|(joint, problem)| {
                model_error(
                    &doc.file_of(&doc.root),
                    "mujoco/equality",
                    format!("joint `{joint}`: {problem}"),
                )
            })?;
        }
        let tree = KinematicTree::new(nodes, Vec::new())
            .map_err(|e| model_error(&doc.file_of(&doc.root), "mujoco", e.to_string()))?;
        let dofs = tree.dof_count();
        let name = doc.root.attr("model").unwrap_or("MuJoCo Model").to_owned();
        let mut robot = Robot::new(name, source, tree, links, vec![f64::INFINITY; dofs]);
        robot.set_site_links(sites.len());
        robot.set_floating_base(floating.map(|f| FloatingBase {
            joint: joint_keys[f][0].clone(),
            rest_mm: self.bodies[f].local_mm,
        }));
        let geoms = self
            .geoms
            .into_iter()
            .map(|(b, mut g)| {
                g.body = body_keys[b].clone();
                g
            })
            .collect();
        Ok(MjcfModel {
            robot,
            joints,
            bodies: body_keys,
            sites,
            geoms,
            nq: qpos,
        })
    }
}

/// `fromto` of a site or geom: its frame (mm) and half-length (m).
fn placed_by_fromto(a: &Attrs<'_>) -> Result<Option<(RigidTransform, f64)>, MjcfError> {
    let Some(v) = a.numbers("fromto", 6, 6)? else {
        return Ok(None);
    };
    let (centre, r, half) = spatial::fromto(&v)
        .map_err(|p| a.error("fromto", a.get("fromto").unwrap_or_default(), p))?;
    Ok(Some((
        RigidTransform::from_parts(Translation3::from(centre * 1000.0), r),
        half,
    )))
}

/// Joint equalities as mimic tags per node: `(source joint, multiplier, offset)` in tree units.
fn equalities(
    doc: &Document,
    joints: &[MjcfJoint],
    joint_node: &HashMap<String, usize>,
    node_count: usize,
) -> Result<Vec<MimicTag>, MjcfError> {
    let mut mimics: Vec<MimicTag> = vec![None; node_count];
    let by_name: HashMap<&str, &MjcfJoint> = joints
        .iter()
        .filter(|j| !j.name.is_empty())
        .map(|j| (j.name.as_str(), j))
        .collect();
    for (eq, place) in
        children_with_places(&doc.root, "mujoco").filter(|(n, _)| n.name == "equality")
    {
        for (node, place) in children_with_places(eq, &place) {
            if node.name != "joint" {
                continue;
            }
            let a = Attrs {
                node,
                class: None,
                place: &place,
                file: doc.file_of(node),
            };
            if a.boolean("active")? == Some(false) {
                continue;
            }
            let find = |attr: &str| -> Result<&MjcfJoint, MjcfError> {
                let name = a
                    .get(attr)
                    .ok_or_else(|| a.model_error(format!("no `{attr}`")))?;
                let joint = by_name
                    .get(name)
                    .copied()
                    .ok_or_else(|| a.error(attr, name, "no joint has this name"))?;
                if joint.kind == MjcfJointKind::Free {
                    return Err(a.unsupported(format!("an equality on the free joint `{name}`")));
                }
                Ok(joint)
            };
            let y = find("joint1")?;
            if a.get("joint2").is_none() {
                return Err(a.unsupported(format!(
                    "a joint equality without joint2 (it locks `{}`)",
                    y.key
                )));
            }
            let x = find("joint2")?;
            let mut c = [0.0, 1.0, 0.0, 0.0, 0.0];
            if let Some(v) = a.numbers("polycoef", 1, 5)? {
                c[..v.len()].copy_from_slice(&v);
            }
            if c[2..].iter().any(|&v| v != 0.0) {
                let value = a.get("polycoef").unwrap_or_default();
                return Err(a.unsupported(format!(
                    "polycoef `{value}`: a nonlinear coupling (only offset and multiplier become a mimic joint)"
                )));
            }
            let scale = |j: &MjcfJoint| {
                if j.kind == MjcfJointKind::Slide {
                    1000.0
                } else {
                    1.0
                }
            };
            // y − y_ref = c0 + c1 (x − x_ref), in tree units (rad, mm).
            let multiplier = c[1] * scale(y) / scale(x);
            let offset = scale(y) * (y.reference + c[0] - c[1] * x.reference);
            let Some(&n) = joint_node.get(&y.key) else {
                continue;
            };
            if mimics[n].is_some() {
                return Err(a.model_error(format!("joint `{}` is coupled twice", y.key)));
            }
            mimics[n] = Some((x.key.clone(), multiplier, offset));
        }
    }
    Ok(mimics)
}
