//! The `<Visualization>` primitives of a Simox model's nodes (read by the core's Simox parser, mm).
//! Their `<File>`s are Inventor / VRML scenes, which the suite does not read: those nodes are
//! sticks, with a note.

use mmm::kinematics::{rigid_from_matrix, RigidTransform};
use mmm::model::simox::{PrimitiveShape, RobotDescription};
use nalgebra::{Rotation3, Translation3, Vector3};

use super::{box_mesh, cylinder_mesh, sphere_mesh, Shapes};

/// How far from a rotation a primitive's `<Transform>` may be (Simox writes 6–7 digits).
const RIGID_TOLERANCE: f64 = 1e-4;

/// Every node's visualisation primitives, in the node frame.
pub fn shapes(robot: &RobotDescription) -> Shapes {
    let mut shapes = Shapes::default();
    for node in &robot.nodes {
        let visual = &node.visualization;
        for p in &visual.primitives {
            let Some(pose) = rigid_from_matrix(&p.transform_mm, RIGID_TOLERANCE) else {
                shapes.notes.push(format!(
                    "node '{}': a primitive's transform is not rigid; left out",
                    node.name
                ));
                continue;
            };
            let (pose, mesh) = match p.shape {
                PrimitiveShape::Box {
                    width_mm,
                    height_mm,
                    depth_mm,
                } => (pose, box_mesh([width_mm, height_mm, depth_mm])),
                PrimitiveShape::Sphere { radius_mm } => (pose, sphere_mesh(radius_mm)),
                // Coin's cylinders stand on y; ours on z.
                PrimitiveShape::Cylinder {
                    radius_mm,
                    height_mm,
                } => (pose * z_onto_y(), cylinder_mesh(radius_mm, height_mm)),
            };
            shapes.push(&node.name, &pose, mesh);
        }
        if visual.primitives.is_empty() {
            if let Some(file) = visual.files.first() {
                shapes.notes.push(format!(
                    "node '{}': visualisation {file} (Inventor/VRML) is not read; drawn as a stick",
                    node.name
                ));
            }
        }
        for skipped in &visual.skipped {
            shapes.notes.push(format!(
                "node '{}': primitive <{skipped}> is not a Simox primitive; left out",
                node.name
            ));
        }
    }
    shapes
}

/// The rotation taking z onto y (−90° about x).
fn z_onto_y() -> RigidTransform {
    RigidTransform::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::FRAC_PI_2),
    )
}
