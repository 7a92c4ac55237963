//! Robot geometry for the page: the shapes a model file gives its links (URDF `<visual>`, MJCF
//! `<geom>`, Simox `<Visualization><Primitives>`), as small triangle meshes in the link frame (mm). Primitives (box, cylinder,
//! capsule, sphere) are tessellated here; mesh files (STL binary and ASCII, OBJ) are read when
//! they are beside the model ([`mesh`]) and decimated ([`Mesh::decimated`]) so the page stays
//! small. A link without geometry is drawn as a stick.

pub mod mesh;
mod primitives;
mod simox;
mod urdf;

use std::path::{Path, PathBuf};

use mmm::kinematics::RigidTransform;
use nalgebra::Point3;

pub use mesh::{Mesh, MeshError};
pub use primitives::{box_mesh, capsule_mesh, cylinder_mesh, sphere_mesh};

/// At most this many triangles per mesh file on the page (a G1 link's STL has ~5,000).
pub const MAX_MESH_TRIANGLES: usize = 400;
/// At most this many triangles per robot on the page (the browser sorts them every frame).
pub const MAX_ROBOT_TRIANGLES: usize = 12_000;

/// A shape of one link, in that link's frame, mm.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkShape {
    /// The link's name.
    pub link: String,
    /// The triangles, link frame, mm.
    pub mesh: Mesh,
}

/// What loading the shapes of a model found: the shapes, and notes on what was not drawn
/// (mesh files not beside the model, unreadable meshes, types without a drawing).
#[derive(Debug, Default, Clone)]
pub struct Shapes {
    /// The links' shapes.
    pub shapes: Vec<LinkShape>,
    /// What was left out, one line each.
    pub notes: Vec<String>,
}

impl Shapes {
    /// `mesh` at `origin_mm` (the shape's pose in the link frame) on `link`.
    fn push(&mut self, link: &str, origin_mm: &RigidTransform, mesh: Mesh) {
        self.shapes.push(LinkShape {
            link: link.to_string(),
            mesh: mesh.transformed(origin_mm),
        });
    }

    /// A mesh file (`file` as the model writes it; `scale` per axis) read from beside the model
    /// and decimated, or a note saying why not.
    fn push_mesh_file(
        &mut self,
        link: &str,
        origin_mm: &RigidTransform,
        file: &str,
        scale_to_mm: [f64; 3],
        model_dir: Option<&Path>,
    ) {
        let Some(path) = model_dir.and_then(|d| find_mesh(d, file)) else {
            self.notes.push(format!(
                "link '{link}': mesh {file} is not beside the model; drawn as a stick"
            ));
            return;
        };
        match mesh::read_file(&path) {
            Ok(mesh) => {
                let mesh = mesh.scaled(scale_to_mm).decimated(MAX_MESH_TRIANGLES);
                self.push(link, origin_mm, mesh);
            }
            Err(e) => self.notes.push(format!(
                "link '{link}': mesh {}: {e}; drawn as a stick",
                path.display()
            )),
        }
    }

    /// Drops the last shapes beyond [`MAX_ROBOT_TRIANGLES`], with a note.
    fn capped(mut self) -> Shapes {
        let mut total = 0;
        let before = self.shapes.len();
        self.shapes.retain(|s| {
            total += s.mesh.triangles.len();
            total <= MAX_ROBOT_TRIANGLES
        });
        if self.shapes.len() < before {
            self.notes.push(format!(
                "{} shapes left out: more than {MAX_ROBOT_TRIANGLES} triangles for one robot",
                before - self.shapes.len()
            ));
        }
        self
    }
}

/// The shapes of a URDF's links (`urdf`: the document; meshes looked for in `model_dir`).
pub fn of_urdf(urdf: &str, model_dir: Option<&Path>) -> Shapes {
    urdf::shapes(urdf, model_dir).capped()
}

/// The shapes of an MJCF model's geoms (meshes looked for in `model_dir`, its `meshdir` being
/// unknown here: as written, then under `assets/` and `meshes/`). Planes are not drawn.
pub fn of_mjcf(geoms: &[mmm_robots::mjcf::MjcfGeom], model_dir: Option<&Path>) -> Shapes {
    let mut shapes = Shapes::default();
    for g in geoms {
        let size = |k: usize| g.size.get(k).copied().unwrap_or(0.0) * 1000.0;
        let mesh = match g.kind.as_str() {
            "box" => box_mesh([2.0 * size(0), 2.0 * size(1), 2.0 * size(2)]),
            "sphere" | "ellipsoid" => sphere_mesh(size(0)),
            "capsule" => capsule_mesh(size(0), 2.0 * size(1)),
            "cylinder" => cylinder_mesh(size(0), 2.0 * size(1)),
            "mesh" => {
                if let Some(file) = &g.mesh_file {
                    shapes.push_mesh_file(&g.body, &g.local_mm, file, [1000.0; 3], model_dir);
                }
                continue;
            }
            _ => continue,
        };
        shapes.push(&g.body, &g.local_mm, mesh);
    }
    shapes.capped()
}

/// The `<Visualization>` primitives of a Simox model's nodes (their Inventor/VRML files are not
/// read: a note each).
pub fn of_simox(robot: &mmm::model::simox::RobotDescription) -> Shapes {
    simox::shapes(robot).capped()
}

/// `file` (a URDF `filename`, maybe `package://pkg/…` or `file://…`) beside the model: as
/// written relative to `dir`, without its package, or by its file name in `dir`, `dir/meshes`
/// and `dir/assets`.
fn find_mesh(dir: &Path, file: &str) -> Option<PathBuf> {
    let bare = file
        .strip_prefix("file://")
        .or_else(|| {
            file.strip_prefix("package://")
                .map(|rest| rest.split_once('/').map_or(rest, |(_, p)| p))
        })
        .unwrap_or(file);
    let name = Path::new(bare).file_name()?;
    [
        dir.join(bare),
        dir.join(name),
        dir.join("meshes").join(name),
        dir.join("assets").join(name),
    ]
    .into_iter()
    .find(|p| p.is_file())
}

fn point(p: &[f64; 3]) -> Point3<f64> {
    Point3::new(p[0], p[1], p[2])
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn mjcf_geoms_become_shapes_and_meshes_are_found_beside_the_model() {
        let xml = r#"<mujoco><worldbody><geom type="plane" size="1 1 0.1"/>
          <body name="torso" pos="0 0 1"><freejoint/>
            <geom type="box" size="0.1 0.1 0.2"/><geom type="capsule" fromto="0 0 0 0 0 0.4" size="0.05"/>
            <geom type="mesh" mesh="m"/></body></worldbody>
          <asset><mesh name="m" file="part.obj"/></asset></mujoco>"#;
        let model = mmm_robots::mjcf::read_str(xml, mmm_robots::MimicMode::Enforce).unwrap();
        let none = of_mjcf(&model.geoms, None);
        let kinds: Vec<usize> = none.shapes.iter().map(|s| s.mesh.triangles.len()).collect();
        assert_eq!(
            kinds.len(),
            2,
            "box and capsule; the plane is not drawn: {kinds:?}"
        );
        assert!(none.shapes.iter().all(|s| s.link == "torso"));
        assert_eq!(none.notes.len(), 1, "the mesh file is not there");
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("assets")).unwrap();
        std::fs::write(
            dir.path().join("assets/part.obj"),
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        )
        .unwrap();
        let found = of_mjcf(&model.geoms, Some(dir.path()));
        assert_eq!((found.shapes.len(), found.notes.len()), (3, 0));
        // The OBJ is in metres, like the model.
        assert_eq!(found.shapes[2].mesh.vertices_mm[1], [1000.0, 0.0, 0.0]);
        assert_eq!(
            find_mesh(dir.path(), "package://pkg/assets/part.obj"),
            Some(dir.path().join("assets/part.obj"))
        );
    }
}
