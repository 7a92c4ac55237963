//! The `<visual>` shapes of a URDF's links (the robot loader drops visuals; the page wants them).
//! Units: URDF metres, turned into mm; `origin` is `xyz` + `rpy` (fixed-axis roll, pitch, yaw).

use std::path::Path;

use mmm::dom::Elem;
use mmm::kinematics::RigidTransform;
use nalgebra::{Rotation3, Translation3};

use super::{box_mesh, capsule_mesh, cylinder_mesh, sphere_mesh, Shapes};

/// Every `<link>`'s visuals; a document that does not parse gives no shapes and a note.
pub fn shapes(urdf: &str, model_dir: Option<&Path>) -> Shapes {
    let mut shapes = Shapes::default();
    let root = match mmm::dom::parse(urdf) {
        Ok(root) => root,
        Err(e) => {
            shapes.notes.push(format!("URDF visuals not read: {e:?}"));
            return shapes;
        }
    };
    for link in root.children.iter().filter(|c| c.is("link")) {
        let name = link.attr("name").unwrap_or_default();
        for visual in link.children.iter().filter(|c| c.is("visual")) {
            let origin = origin_mm(visual.child("origin"));
            let Some(geometry) = visual.child("geometry").and_then(|g| g.children.first()) else {
                continue;
            };
            add(&mut shapes, name, &origin, geometry, model_dir);
        }
    }
    shapes
}

fn add(shapes: &mut Shapes, link: &str, origin: &RigidTransform, g: &Elem, dir: Option<&Path>) {
    let number = |key: &str| numbers(g.attr(key)).first().copied().unwrap_or(0.0) * 1000.0;
    let mesh = match g.name.as_str() {
        "box" => {
            let size = numbers(g.attr("size"));
            if size.len() != 3 {
                return shapes
                    .notes
                    .push(format!("link '{link}': a box without 3 sizes"));
            }
            box_mesh([size[0], size[1], size[2]].map(|s| s * 1000.0))
        }
        "cylinder" => cylinder_mesh(number("radius"), number("length")),
        "capsule" => capsule_mesh(number("radius"), number("length")),
        "sphere" => sphere_mesh(number("radius")),
        "mesh" => {
            let scale = match numbers(g.attr("scale")).as_slice() {
                [x, y, z] => [x * 1000.0, y * 1000.0, z * 1000.0],
                _ => [1000.0; 3],
            };
            let file = g.attr("filename").unwrap_or_default();
            return shapes.push_mesh_file(link, origin, file, scale, dir);
        }
        other => {
            return shapes
                .notes
                .push(format!("link '{link}': no drawing for <{other}>"))
        }
    };
    shapes.push(link, origin, mesh);
}

/// Whitespace-separated finite numbers (an unreadable one ends the list).
fn numbers(text: Option<&str>) -> Vec<f64> {
    text.unwrap_or_default()
        .split_whitespace()
        .map_while(|w| w.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect()
}

fn origin_mm(origin: Option<&Elem>) -> RigidTransform {
    let Some(origin) = origin else {
        return RigidTransform::identity();
    };
    let three = |key: &str| match numbers(origin.attr(key)).as_slice() {
        [a, b, c] => [*a, *b, *c],
        _ => [0.0; 3],
    };
    let (xyz, rpy) = (three("xyz"), three("rpy"));
    RigidTransform::from_parts(
        Translation3::new(xyz[0] * 1000.0, xyz[1] * 1000.0, xyz[2] * 1000.0),
        Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visuals_become_shapes_on_their_links() {
        let urdf = r#"<robot name="r">
          <link name="base"><visual><origin xyz="0 0 0.1" rpy="0 0 0"/>
            <geometry><box size="0.2 0.1 0.05"/></geometry></visual>
            <visual><geometry><sphere radius="0.02"/></geometry></visual></link>
          <link name="arm"><visual><geometry><cylinder radius="0.02" length="0.3"/></geometry></visual>
            <visual><geometry><mesh filename="package://r/meshes/arm.stl"/></geometry></visual></link>
          <link name="empty"/>
        </robot>"#;
        let s = shapes(urdf, None);
        let links: Vec<&str> = s.shapes.iter().map(|s| s.link.as_str()).collect();
        assert_eq!(links, ["base", "base", "arm"]);
        let z: Vec<f64> = s.shapes[0].mesh.vertices_mm.iter().map(|v| v[2]).collect();
        assert!(z
            .iter()
            .all(|z| (z - 75.0).abs() < 1e-9 || (z - 125.0).abs() < 1e-9));
        assert_eq!(
            s.notes.len(),
            1,
            "the mesh is not beside the model: {:?}",
            s.notes
        );
        assert!(shapes("<robot", None).shapes.is_empty());
    }
}
