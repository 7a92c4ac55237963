//! MJCF numbers and orientations: `quat`, `axisangle`, `euler` (with `eulerseq`), `xyaxes`,
//! `zaxis` and `fromto`, as MuJoCo's XML reference defines them.

use nalgebra::{Quaternion, Rotation3, Unit, UnitQuaternion, Vector3};

/// Space-separated finite numbers, or `None` when any is not one.
pub(super) fn numbers(text: &str) -> Option<Vec<f64>> {
    text.split_whitespace()
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect()
}

/// The compiler's angle settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Angles {
    /// Factor from the file's angle unit to rad (π/180 for degrees, MJCF's default).
    pub to_rad: f64,
    /// `eulerseq`: three of `xyzXYZ`; lower case rotates about the moving axes.
    pub eulerseq: [u8; 3],
}

impl Default for Angles {
    fn default() -> Self {
        Angles {
            to_rad: std::f64::consts::PI / 180.0,
            eulerseq: *b"xyz",
        }
    }
}

fn unit(v: Vector3<f64>, what: &str) -> Result<Unit<Vector3<f64>>, String> {
    Unit::try_new(v, 1e-12).ok_or_else(|| format!("{what} has zero length"))
}

/// `quat="w x y z"`, normalised.
pub(super) fn quat(v: &[f64]) -> Result<Rotation3<f64>, String> {
    let q = Quaternion::new(v[0], v[1], v[2], v[3]);
    let q = UnitQuaternion::try_new(q, 1e-12).ok_or("the quaternion is zero")?;
    Ok(q.to_rotation_matrix())
}

/// `axisangle="x y z angle"`, the angle in the compiler's unit.
pub(super) fn axisangle(v: &[f64], angles: &Angles) -> Result<Rotation3<f64>, String> {
    let axis = unit(Vector3::new(v[0], v[1], v[2]), "the axis")?;
    Ok(Rotation3::from_axis_angle(&axis, v[3] * angles.to_rad))
}

/// `euler="a b c"`: rotations about the axes of `eulerseq` in turn.
pub(super) fn euler(v: &[f64], angles: &Angles) -> Rotation3<f64> {
    let mut r = Rotation3::identity();
    for (i, &axis) in angles.eulerseq.iter().enumerate() {
        let about = match axis.to_ascii_lowercase() {
            b'x' => Vector3::x_axis(),
            b'y' => Vector3::y_axis(),
            _ => Vector3::z_axis(),
        };
        let step = Rotation3::from_axis_angle(&about, v[i] * angles.to_rad);
        // Lower case: about the frame's own (moving) axes; upper case: about the parent's.
        r = if axis.is_ascii_lowercase() {
            r * step
        } else {
            step * r
        };
    }
    r
}

/// `xyaxes="x… y…"`: x normalised, y made orthogonal to it and normalised, z = x × y.
pub(super) fn xyaxes(v: &[f64]) -> Result<Rotation3<f64>, String> {
    let x = unit(Vector3::new(v[0], v[1], v[2]), "the x axis")?.into_inner();
    let y = Vector3::new(v[3], v[4], v[5]);
    let y = unit(y - x * x.dot(&y), "the y axis orthogonal to x")?.into_inner();
    let z = x.cross(&y);
    Ok(Rotation3::from_basis_unchecked(&[x, y, z]))
}

/// `zaxis="x y z"`: the smallest rotation taking (0, 0, 1) to it (π about x when opposite).
pub(super) fn zaxis(v: &[f64]) -> Result<Rotation3<f64>, String> {
    let z = unit(Vector3::new(v[0], v[1], v[2]), "the z axis")?;
    Ok(
        UnitQuaternion::rotation_between_axis(&Vector3::z_axis(), &z)
            .unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            })
            .to_rotation_matrix(),
    )
}

/// `fromto="x1 y1 z1 x2 y2 z2"` (m): the centre (m), the frame with z along the segment, and its
/// half-length (m).
pub(super) fn fromto(v: &[f64]) -> Result<(Vector3<f64>, Rotation3<f64>, f64), String> {
    let from = Vector3::new(v[0], v[1], v[2]);
    let to = Vector3::new(v[3], v[4], v[5]);
    let d = to - from;
    let r = zaxis(d.as_slice()).map_err(|_| "the segment has zero length".to_owned())?;
    Ok(((from + to) / 2.0, r, d.norm() / 2.0))
}
