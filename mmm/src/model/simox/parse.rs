//! From the element tree to a [`RobotDescription`], following Simox's reading rules: names are
//! case-insensitive, `<Transform>` children are multiplied in document order, units default to mm,
//! rad and kg.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Matrix4, Quaternion, UnitQuaternion, Vector3};

use super::error::{SimoxError, SimoxProblem};
use super::{
    JointDescription, JointType, NodeDescription, PositionSensor, PrimitiveShape, RobotDescription,
    VisualPrimitive, Visualization,
};
use crate::dom::Elem;
use crate::error::Location;
use crate::kinematics::{rpy_matrix, Limits};

/// Where the document came from, for error locations.
pub(crate) struct Doc<'a> {
    pub src: &'a str,
    pub file: Option<&'a Path>,
}

impl Doc<'_> {
    pub fn location(&self, offset: usize, element_path: &str) -> Location {
        // An offset inside a multi-byte character (a BOM the parser skipped) counts from its start.
        let mut end = offset.min(self.src.len());
        while !self.src.is_char_boundary(end) {
            end -= 1;
        }
        let before = &self.src[..end];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        Location {
            file: self.file.map(Path::to_path_buf),
            line,
            column,
            byte_offset: offset,
            element_path: element_path.to_owned(),
        }
    }

    pub fn error(&self, at: &At<'_>, problem: SimoxProblem) -> SimoxError {
        SimoxError::Invalid {
            location: Box::new(self.location(at.elem.offset, &at.path)),
            problem,
        }
    }
}

/// An element with its path from the document root, for error messages.
pub(crate) struct At<'e> {
    pub elem: &'e Elem,
    pub path: String,
}

impl<'e> At<'e> {
    pub fn root(elem: &'e Elem) -> Self {
        At {
            elem,
            path: elem.name.clone(),
        }
    }

    pub fn child(&self, elem: &'e Elem) -> At<'e> {
        let name_attr = elem
            .attr("name")
            .map(|n| format!("[@name='{n}']"))
            .unwrap_or_default();
        At {
            elem,
            path: format!("{}/{}{}", self.path, elem.name, name_attr),
        }
    }
}

type Result<T> = std::result::Result<T, SimoxError>;

/// A `ChildFromRobot` include found while parsing: the including node and the file as written.
pub(crate) struct Include {
    pub node: String,
    pub file: PathBuf,
    pub location: Location,
}

/// Reads one document (includes are returned, not followed).
pub(crate) fn robot(doc: &Doc<'_>, root: &Elem) -> Result<(RobotDescription, Vec<Include>)> {
    let at = At::root(root);
    if !root.is("Robot") {
        return Err(doc.error(&at, SimoxProblem::NotRobot(root.name.clone())));
    }
    let root_node = required_attr(doc, &at, "RootNode")?.to_owned();
    let mut robot = RobotDescription {
        robot_type: root.attr("Type").map(str::to_owned),
        root_node,
        nodes: Vec::new(),
    };
    let mut includes = Vec::new();
    let mut attachments = Vec::new();
    for child in &root.children {
        let at = at.child(child);
        match child.name.to_ascii_lowercase().as_str() {
            "robotnode" | "jointnode" | "transformationnode" | "bodynode" | "modelnode" => {
                robot.nodes.push(node(doc, &at, &mut includes)?);
            }
            "attachment" => attachments.push(attachment(doc, &at)?),
            "robotnodeset" | "modelnodeset" | "endeffector" | "robotinfo" | "nodemapping"
            | "humanmappings" => {}
            _ => return Err(doc.error(&at, SimoxProblem::UnsupportedElement(child.name.clone()))),
        }
    }
    for (parent, child) in attachments {
        if let Some(p) = robot.nodes.iter_mut().find(|n| n.name == parent) {
            p.children.push(child);
        }
    }
    Ok((robot, includes))
}

/// `<Attachment><Parent name/><Child name/></Attachment>`: one more parent–child link.
fn attachment(doc: &Doc<'_>, at: &At<'_>) -> Result<(String, String)> {
    let named = |tag: &'static str| -> Result<String> {
        let elem = at
            .elem
            .child(tag)
            .ok_or_else(|| doc.error(at, SimoxProblem::MissingElement(tag)))?;
        Ok(required_attr(doc, &at.child(elem), "name")?.to_owned())
    };
    Ok((named("Parent")?, named("Child")?))
}

fn node(doc: &Doc<'_>, at: &At<'_>, includes: &mut Vec<Include>) -> Result<NodeDescription> {
    let name = required_attr(doc, at, "name")?.to_owned();
    let mut node = NodeDescription {
        name,
        transform_mm: Matrix4::identity(),
        joint: JointDescription::fixed(),
        mass_kg: None,
        com_mm: None,
        sensors: Vec::new(),
        children: Vec::new(),
        propagate: Vec::new(),
        visualization: Visualization::default(),
        location: doc.location(at.elem.offset, &at.path),
    };
    let mut seen = Seen::default();
    for child in &at.elem.children {
        let c = at.child(child);
        match child.name.to_ascii_lowercase().as_str() {
            "transform" => {
                once(doc, &c, &mut seen.transform)?;
                node.transform_mm = transform(doc, &c)?;
            }
            "joint" => {
                once(doc, &c, &mut seen.joint)?;
                (node.joint, node.propagate) = joint(doc, &c)?;
            }
            "physics" => {
                once(doc, &c, &mut seen.physics)?;
                (node.mass_kg, node.com_mm) = physics(doc, &c)?;
            }
            "sensor" => node.sensors.extend(sensor(doc, &c)?),
            "child" => node
                .children
                .push(required_attr(doc, &c, "name")?.to_owned()),
            "childfromrobot" => includes.extend(child_from_robot(doc, &c, &node.name)?),
            "visualization" => visualization(doc, &c, &mut node.visualization)?,
            "collisionmodel" | "primitivemodel" | "graspset" => {}
            _ => return Err(doc.error(&c, SimoxProblem::UnsupportedElement(child.name.clone()))),
        }
    }
    Ok(node)
}

/// `<Visualization>`: the `<File>`s it names and its `<Primitives>` (each with an optional
/// `<Transform>`; mm unless a length unit says otherwise).
fn visualization(doc: &Doc<'_>, at: &At<'_>, out: &mut Visualization) -> Result<()> {
    for child in &at.elem.children {
        let c = at.child(child);
        if child.is("File") {
            out.files.push(child.text.trim().to_owned());
        } else if child.is("Primitives") {
            for shape in &child.children {
                let s = c.child(shape);
                match primitive(doc, &s)? {
                    Some(p) => out.primitives.push(p),
                    None => out.skipped.push(shape.name.clone()),
                }
            }
        }
    }
    Ok(())
}

/// A `<Box>`, `<Sphere>` or `<Cylinder>`; `None` for another element.
fn primitive(doc: &Doc<'_>, at: &At<'_>) -> Result<Option<VisualPrimitive>> {
    let k = unit_factor(doc, at, Quantity::Length)?;
    let len = |name: &'static str| Ok::<_, SimoxError>(num(doc, at, name)? * k);
    let shape = match at.elem.name.to_ascii_lowercase().as_str() {
        "box" => PrimitiveShape::Box {
            width_mm: len("width")?,
            height_mm: len("height")?,
            depth_mm: len("depth")?,
        },
        "sphere" => PrimitiveShape::Sphere {
            radius_mm: len("radius")?,
        },
        "cylinder" => PrimitiveShape::Cylinder {
            radius_mm: len("radius")?,
            height_mm: len("height")?,
        },
        _ => return Ok(None),
    };
    let transform_mm = match at.elem.children.iter().find(|c| c.is("Transform")) {
        Some(t) => transform(doc, &at.child(t))?,
        None => Matrix4::identity(),
    };
    Ok(Some(VisualPrimitive {
        shape,
        transform_mm,
    }))
}

/// Which once-only elements a RobotNode had.
#[derive(Default)]
struct Seen {
    transform: bool,
    joint: bool,
    physics: bool,
}

/// Sets `flag`, failing when it was already set (an element given twice).
fn once(doc: &Doc<'_>, at: &At<'_>, flag: &mut bool) -> Result<()> {
    if std::mem::replace(flag, true) {
        return Err(doc.error(at, SimoxProblem::Repeated(at.elem.name.clone())));
    }
    Ok(())
}

fn child_from_robot(doc: &Doc<'_>, at: &At<'_>, node: &str) -> Result<Vec<Include>> {
    let files: Vec<Include> = at
        .elem
        .children
        .iter()
        .filter(|c| c.is("File"))
        .map(|f| Include {
            node: node.to_owned(),
            file: PathBuf::from(f.text.trim()),
            location: doc.location(f.offset, &at.child(f).path),
        })
        .collect();
    if files.is_empty() {
        return Err(doc.error(at, SimoxProblem::MissingElement("File")));
    }
    Ok(files)
}

/// `<Transform>`: the product of its children in document order.
pub(crate) fn transform(doc: &Doc<'_>, at: &At<'_>) -> Result<Matrix4<f64>> {
    let mut total = Matrix4::identity();
    for child in &at.elem.children {
        let c = at.child(child);
        total *= transform_part(doc, &c)?;
    }
    Ok(total)
}

fn transform_part(doc: &Doc<'_>, at: &At<'_>) -> Result<Matrix4<f64>> {
    let e = at.elem;
    match e.name.to_ascii_lowercase().as_str() {
        "matrix4x4" => matrix4x4(doc, at),
        "matrix3x3" => Ok(rotation4(&matrix3x3(doc, at)?)),
        "rollpitchyaw" | "rpy" => {
            let k = unit_factor(doc, at, Quantity::Angle)?;
            let [r, p, y] = [
                num(doc, at, "roll")?,
                num(doc, at, "pitch")?,
                num(doc, at, "yaw")?,
            ];
            Ok(rotation4(&rpy_matrix([r * k, p * k, y * k])))
        }
        "quaternion" | "quat" => {
            let q = Quaternion::new(
                num(doc, at, "w")?,
                num(doc, at, "x")?,
                num(doc, at, "y")?,
                num(doc, at, "z")?,
            );
            if q.norm() == 0.0 {
                return Err(doc.error(at, SimoxProblem::NotRigid));
            }
            Ok(UnitQuaternion::from_quaternion(q).to_homogeneous())
        }
        "translation" | "trans" => {
            let k = unit_factor(doc, at, Quantity::Length)?;
            let t = Vector3::new(num(doc, at, "x")?, num(doc, at, "y")?, num(doc, at, "z")?) * k;
            Ok(Matrix4::new_translation(&t))
        }
        "dh" => dh(doc, at),
        _ => Err(doc.error(at, SimoxProblem::UnsupportedElement(e.name.clone()))),
    }
}

fn rotation4(r: &Matrix3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    m
}

/// `<Matrix4x4>` with `row1..row4` of `c1..c4`; a missing row stays as in the identity.
fn matrix4x4(doc: &Doc<'_>, at: &At<'_>) -> Result<Matrix4<f64>> {
    let mut m = Matrix4::identity();
    fill_rows(doc, at, &mut |r, c, v| m[(r, c)] = v, 4)?;
    let k = unit_factor(doc, at, Quantity::Length)?;
    for r in 0..3 {
        m[(r, 3)] *= k;
    }
    Ok(m)
}

fn matrix3x3(doc: &Doc<'_>, at: &At<'_>) -> Result<Matrix3<f64>> {
    let mut m = Matrix3::identity();
    fill_rows(doc, at, &mut |r, c, v| m[(r, c)] = v, 3)?;
    Ok(m)
}

fn fill_rows(
    doc: &Doc<'_>,
    at: &At<'_>,
    set: &mut dyn FnMut(usize, usize, f64),
    n: usize,
) -> Result<()> {
    const ROWS: [&str; 4] = ["row1", "row2", "row3", "row4"];
    const COLS: [&str; 4] = ["c1", "c2", "c3", "c4"];
    for (r, row_name) in ROWS.iter().take(n).enumerate() {
        let Some(row) = at.elem.child(row_name) else {
            continue;
        };
        let row_at = at.child(row);
        for (c, col) in COLS.iter().take(n).enumerate() {
            set(r, c, num(doc, &row_at, col)?);
        }
    }
    Ok(())
}

/// Denavit–Hartenberg: `Rz(θ) · Tz(d) · Tx(a) · Rx(α)`; absent parameters are 0.
fn dh(doc: &Doc<'_>, at: &At<'_>) -> Result<Matrix4<f64>> {
    let k_angle = unit_factor(doc, at, Quantity::Angle)?;
    let k_length = unit_factor(doc, at, Quantity::Length)?;
    let get = |name: &str| opt_num(doc, at, name).map(|v| v.unwrap_or(0.0));
    let (theta, d) = (get("theta")? * k_angle, get("d")? * k_length);
    let (a, alpha) = (get("a")? * k_length, get("alpha")? * k_angle);
    let rz = rotation4(&rpy_matrix([0.0, 0.0, theta]));
    let rx = rotation4(&rpy_matrix([alpha, 0.0, 0.0]));
    Ok(rz * Matrix4::new_translation(&Vector3::new(a, 0.0, d)) * rx)
}

fn joint(doc: &Doc<'_>, at: &At<'_>) -> Result<(JointDescription, Vec<(String, f64)>)> {
    let kind = match at.elem.attr("type").map(str::to_ascii_lowercase).as_deref() {
        None | Some("fixed") => JointType::Fixed,
        Some("revolute") => JointType::Revolute,
        Some("prismatic") => JointType::Prismatic,
        Some(other) => return Err(doc.error(at, SimoxProblem::UnsupportedJoint(other.to_owned()))),
    };
    let mut joint = JointDescription {
        kind,
        offset: opt_num(doc, at, "offset")?.unwrap_or(0.0),
        ..JointDescription::fixed()
    };
    let mut limits = None;
    let mut direction = None;
    let mut propagate = Vec::new();
    for child in &at.elem.children {
        let c = at.child(child);
        match child.name.to_ascii_lowercase().as_str() {
            "limits" => limits = Some(joint_limits(doc, &c, kind)?),
            "axis" if kind == JointType::Revolute => direction = Some(vector(doc, &c)?),
            "translationdirection" if kind == JointType::Prismatic => {
                direction = Some(vector(doc, &c)?)
            }
            "propagatejointvalue" => {
                let target = required_attr(doc, &c, "name")?.to_owned();
                propagate.push((target, opt_num(doc, &c, "factor")?.unwrap_or(1.0)));
            }
            "axis"
            | "translationdirection"
            | "maxvelocity"
            | "maxacceleration"
            | "maxtorque"
            | "scalevisualization" => {}
            _ => return Err(doc.error(&c, SimoxProblem::UnsupportedElement(child.name.clone()))),
        }
    }
    joint.axis = match (kind, direction) {
        (JointType::Prismatic, None) => {
            return Err(doc.error(at, SimoxProblem::MissingElement("TranslationDirection")))
        }
        (_, Some(d)) => d,
        // Simox's default axis for a revolute joint.
        (_, None) => Vector3::z(),
    };
    joint.limits = limits.unwrap_or(match kind {
        JointType::Revolute => Limits {
            lo: -std::f64::consts::PI,
            hi: std::f64::consts::PI,
        },
        JointType::Prismatic => Limits::UNBOUNDED,
        JointType::Fixed => Limits::LOCKED,
    });
    Ok((joint, propagate))
}

/// An `x y z` vector that must not be zero.
fn vector(doc: &Doc<'_>, at: &At<'_>) -> Result<Vector3<f64>> {
    let v = Vector3::new(num(doc, at, "x")?, num(doc, at, "y")?, num(doc, at, "z")?);
    if v.norm() == 0.0 {
        return Err(doc.error(at, SimoxProblem::ZeroAxis));
    }
    Ok(v)
}

/// `<Limits lo hi unit>`: converted to rad or mm; `limitless='true'` makes a continuous joint.
fn joint_limits(doc: &Doc<'_>, at: &At<'_>, kind: JointType) -> Result<Limits> {
    let quantity = if kind == JointType::Prismatic {
        Quantity::Length
    } else {
        Quantity::Angle
    };
    let k = unit_factor(doc, at, quantity)?;
    if at.elem.attr("limitless").is_some_and(is_true) {
        return Ok(Limits::UNBOUNDED);
    }
    // Simox's defaults for a missing bound.
    let default = if kind == JointType::Prismatic {
        1000.0
    } else {
        std::f64::consts::PI
    };
    let lo = opt_num(doc, at, "lo")?.map_or(-default, |v| v * k);
    let hi = opt_num(doc, at, "hi")?.map_or(default, |v| v * k);
    if lo > hi {
        return Err(doc.error(at, SimoxProblem::Limits { lo, hi }));
    }
    Ok(Limits { lo, hi })
}

fn is_true(s: &str) -> bool {
    matches!(s.trim().to_ascii_lowercase().as_str(), "true" | "1" | "yes")
}

/// `<Physics>`: mass (kg) and, for `location='Custom'` or `'Joint'`, the CoM (mm, node frame).
fn physics(doc: &Doc<'_>, at: &At<'_>) -> Result<(Option<f64>, Option<Vector3<f64>>)> {
    let mass = match at.elem.child("Mass") {
        Some(m) => {
            let m = at.child(m);
            Some(num(doc, &m, "value")? * unit_factor(doc, &m, Quantity::Mass)?)
        }
        None => None,
    };
    let Some(com) = at.elem.child("CoM") else {
        return Ok((mass, None));
    };
    let com = at.child(com);
    let location = com.elem.attr("location");
    match location.map(str::to_ascii_lowercase).as_deref() {
        // Needs the visualisation mesh, which this loader does not read.
        Some("visualizationbboxcenter") => Ok((mass, None)),
        None | Some("custom") | Some("joint") => {
            let k = unit_factor(doc, &com, Quantity::Length)?;
            let get = |n: &str| opt_num(doc, &com, n).map(|v| v.unwrap_or(0.0) * k);
            Ok((mass, Some(Vector3::new(get("x")?, get("y")?, get("z")?))))
        }
        Some(_) => {
            let written = location.unwrap_or_default();
            let problem = SimoxProblem::UnsupportedElement(format!("CoM location='{written}'"));
            Err(doc.error(&com, problem))
        }
    }
}

/// `<Sensor type='position' name>` with a `<Transform>`: a point; other sensor types are skipped.
fn sensor(doc: &Doc<'_>, at: &At<'_>) -> Result<Option<PositionSensor>> {
    if !at
        .elem
        .attr("type")
        .is_some_and(|t| t.eq_ignore_ascii_case("position"))
    {
        return Ok(None);
    }
    let name = required_attr(doc, at, "name")?.to_owned();
    let transform_mm = match at.elem.child("Transform") {
        Some(t) => transform(doc, &at.child(t))?,
        None => Matrix4::identity(),
    };
    Ok(Some(PositionSensor { name, transform_mm }))
}

fn required_attr<'e>(doc: &Doc<'_>, at: &At<'e>, name: &'static str) -> Result<&'e str> {
    at.elem
        .attr(name)
        .ok_or_else(|| doc.error(at, SimoxProblem::MissingAttribute(name)))
}

fn num(doc: &Doc<'_>, at: &At<'_>, name: &'static str) -> Result<f64> {
    opt_num(doc, at, name)?.ok_or_else(|| doc.error(at, SimoxProblem::MissingAttribute(name)))
}

fn opt_num(doc: &Doc<'_>, at: &At<'_>, name: &str) -> Result<Option<f64>> {
    let Some(text) = at.elem.attr(name) else {
        return Ok(None);
    };
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(Some(v)),
        _ => Err(doc.error(
            at,
            SimoxProblem::NotANumber {
                attribute: name.to_owned(),
                value: text.to_owned(),
            },
        )),
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Quantity {
    Length,
    Angle,
    Mass,
    Time,
}

impl Quantity {
    fn name(self) -> &'static str {
        match self {
            Quantity::Length => "length",
            Quantity::Angle => "angle",
            Quantity::Mass => "mass",
            Quantity::Time => "time",
        }
    }
}

/// A unit name and its factor to mm, rad, kg or s.
fn parse_unit(unit: &str) -> Option<(Quantity, f64)> {
    let u = unit.trim().to_ascii_lowercase();
    Some(match u.as_str() {
        "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => {
            (Quantity::Length, 1.0)
        }
        "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => {
            (Quantity::Length, 10.0)
        }
        "m" | "meter" | "meters" | "metre" | "metres" => (Quantity::Length, 1000.0),
        "rad" | "radian" | "radians" => (Quantity::Angle, 1.0),
        "deg" | "degree" | "degrees" => (Quantity::Angle, std::f64::consts::PI / 180.0),
        "kg" | "kilogram" | "kilograms" => (Quantity::Mass, 1.0),
        "g" | "gram" | "grams" => (Quantity::Mass, 1e-3),
        "t" | "ton" | "tons" | "tonne" | "tonnes" => (Quantity::Mass, 1e3),
        "s" | "sec" | "second" | "seconds" | "ms" | "min" | "minute" | "minutes" | "h" | "hour"
        | "hours" => (Quantity::Time, 1.0),
        _ => return None,
    })
}

/// The factor from the element's unit of `quantity` to mm, rad or kg (1 when no unit is given).
///
/// Simox reads `unit`, `units` and the quantity-specific `unitsLength`, `unitsAngle`, `unitsWeight`;
/// a DH element carries both an angle and a length unit.
fn unit_factor(doc: &Doc<'_>, at: &At<'_>, quantity: Quantity) -> Result<f64> {
    const GENERIC: [&str; 2] = ["unit", "units"];
    let specific = match quantity {
        Quantity::Length => "unitsLength",
        Quantity::Angle => "unitsAngle",
        Quantity::Mass => "unitsWeight",
        Quantity::Time => "unitsTime",
    };
    let mut generic_mismatch = None;
    for name in GENERIC.iter().chain([&specific]) {
        let Some(value) = at.elem.attr(name) else {
            continue;
        };
        let (q, k) = parse_unit(value)
            .ok_or_else(|| doc.error(at, SimoxProblem::UnknownUnit(value.to_owned())))?;
        if q == quantity {
            return Ok(k);
        }
        generic_mismatch.get_or_insert(value);
    }
    // A generic `units` of another quantity is fine on a DH element, which has two units.
    let has_other_specific = ["unitsLength", "unitsAngle"]
        .iter()
        .any(|n| *n != specific && at.elem.attr(n).is_some());
    match generic_mismatch {
        Some(unit) if !has_other_specific && !at.elem.is("DH") => Err(doc.error(
            at,
            SimoxProblem::WrongUnitKind {
                unit: unit.to_owned(),
                expected: quantity.name(),
            },
        )),
        _ => Ok(1.0),
    }
}
