//! The root pose of a model (MMM `ModelPose`): position in mm and roll-pitch-yaw in rad.

use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};

use super::RigidTransform;

/// Root pose: position (mm, world) and orientation as roll, pitch, yaw (rad) with
/// `R = Rz(yaw) · Ry(pitch) · Rx(roll)` (Simox `rpy2eigen4f`, MMM `RootRotation`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModelPose {
    /// Root position `[x, y, z]` in the world frame, mm.
    pub root_position_mm: [f64; 3],
    /// `[roll, pitch, yaw]`.
    pub root_rotation_rpy_rad: [f64; 3],
}

impl ModelPose {
    /// The world origin with no rotation.
    pub const IDENTITY: ModelPose = ModelPose {
        root_position_mm: [0.0; 3],
        root_rotation_rpy_rad: [0.0; 3],
    };

    /// A pose from a root position (mm, world) and `[roll, pitch, yaw]` (rad).
    pub fn new(root_position_mm: [f64; 3], root_rotation_rpy_rad: [f64; 3]) -> Self {
        ModelPose {
            root_position_mm,
            root_rotation_rpy_rad,
        }
    }

    /// Frame `frame` of a motion's `ModelPose` sensor.
    pub fn from_sensor(sensor: &crate::ModelPoseSensor, frame: usize) -> Option<ModelPose> {
        let position = *sensor.root_position_mm.get(frame)?;
        let rotation = *sensor.root_rotation_rpy_rad.get(frame)?;
        Some(ModelPose::new(position, rotation))
    }

    /// The rotation matrix `Rz(yaw) · Ry(pitch) · Rx(roll)`.
    pub fn rotation(&self) -> Matrix3<f64> {
        rpy_matrix(self.root_rotation_rpy_rad)
    }

    /// The pose as a rigid transform (translation in mm).
    pub fn transform(&self) -> RigidTransform {
        RigidTransform::from_parts(
            Translation3::from(Vector3::from(self.root_position_mm)),
            Rotation3::from_matrix_unchecked(self.rotation()),
        )
    }

    /// World axes `ω_roll, ω_pitch, ω_yaw` such that `∂R/∂θ_k · v = ω_k × (R · v)`: the columns of
    /// the Jacobian of the RPY parametrisation (not the angular velocity basis).
    pub fn rpy_derivative_axes(&self) -> [Vector3<f64>; 3] {
        let [_, pitch, yaw] = self.root_rotation_rpy_rad;
        let (sy, cy) = yaw.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        // R = Rz·Ry·Rx: roll turns about Rz·Ry·x, pitch about Rz·y, yaw about z.
        [
            Vector3::new(cy * cp, sy * cp, -sp),
            Vector3::new(-sy, cy, 0.0),
            Vector3::z(),
        ]
    }
}

/// `Rz(yaw) · Ry(pitch) · Rx(roll)` for `[roll, pitch, yaw]` in rad.
pub fn rpy_matrix([roll, pitch, yaw]: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_matches_composed_elementary_rotations() {
        let rpy = [0.3, -0.7, 1.9];
        let expected = Rotation3::from_axis_angle(&Vector3::z_axis(), rpy[2])
            * Rotation3::from_axis_angle(&Vector3::y_axis(), rpy[1])
            * Rotation3::from_axis_angle(&Vector3::x_axis(), rpy[0]);
        assert!((rpy_matrix(rpy) - expected.matrix()).amax() < 1e-15);
    }

    #[test]
    fn derivative_axes_match_finite_differences() {
        let pose = ModelPose::new([0.0; 3], [0.4, 0.5, -2.1]);
        let v = Vector3::new(0.3, -1.2, 0.8);
        let axes = pose.rpy_derivative_axes();
        for (k, axis) in axes.iter().enumerate() {
            let h = 1e-6;
            let mut plus = pose.root_rotation_rpy_rad;
            let mut minus = plus;
            plus[k] += h;
            minus[k] -= h;
            let fd = (rpy_matrix(plus) * v - rpy_matrix(minus) * v) / (2.0 * h);
            let analytic = axis.cross(&(pose.rotation() * v));
            assert!((fd - analytic).amax() < 1e-8, "axis {k}");
        }
    }
}
