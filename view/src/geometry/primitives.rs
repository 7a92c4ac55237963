//! Primitive shapes as coarse triangle meshes (mm), centred on the origin; cylinders and capsules
//! along z, as URDF and MJCF define them.

use std::f64::consts::PI;

use super::Mesh;

/// Segments around a round shape: enough to read as round at a page's size.
const AROUND: usize = 12;
/// Rings over a hemisphere.
const RINGS: usize = 4;

/// A box of `size_mm` (full edge lengths).
pub fn box_mesh(size_mm: [f64; 3]) -> Mesh {
    let h = size_mm.map(|s| s / 2.0);
    let vertices_mm = (0..8)
        .map(|k| {
            let sign = |bit: usize| if k >> bit & 1 == 1 { 1.0 } else { -1.0 };
            [sign(0) * h[0], sign(1) * h[1], sign(2) * h[2]]
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let triangles = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Mesh {
        vertices_mm,
        triangles,
    }
}

/// A cylinder of `radius_mm` and `length_mm` along z, capped.
pub fn cylinder_mesh(radius_mm: f64, length_mm: f64) -> Mesh {
    let h = length_mm / 2.0;
    let rings = [ring(radius_mm, -h), ring(radius_mm, h)];
    let mut mesh = Mesh::default();
    mesh.vertices_mm.extend(rings.iter().flatten());
    let n = AROUND as u32;
    for k in 0..n {
        let next = (k + 1) % n;
        mesh.triangles.push([k, next, n + next]);
        mesh.triangles.push([k, n + next, n + k]);
    }
    cap(&mut mesh, 0, -h, false);
    cap(&mut mesh, n, h, true);
    mesh
}

/// A sphere of `radius_mm`.
pub fn sphere_mesh(radius_mm: f64) -> Mesh {
    capsule_mesh(radius_mm, 0.0)
}

/// A capsule: a cylinder of `radius_mm` and `length_mm` (between the centres of its end
/// spheres) along z, with hemispherical ends.
pub fn capsule_mesh(radius_mm: f64, length_mm: f64) -> Mesh {
    let h = length_mm / 2.0;
    let mut mesh = Mesh::default();
    // Rings from the bottom pole to the top pole.
    let mut rings = Vec::new();
    for k in 1..=RINGS {
        let a = -PI / 2.0 + PI / 2.0 * k as f64 / RINGS as f64;
        rings.push((radius_mm * a.cos(), radius_mm * a.sin() - h));
    }
    for k in 0..RINGS {
        let a = PI / 2.0 * k as f64 / RINGS as f64;
        rings.push((radius_mm * a.cos(), radius_mm * a.sin() + h));
    }
    for (r, z) in &rings {
        mesh.vertices_mm.extend(ring(*r, *z));
    }
    let n = AROUND as u32;
    for k in 0..rings.len() as u32 - 1 {
        for j in 0..n {
            let (a, b) = (k * n + j, k * n + (j + 1) % n);
            mesh.triangles.push([a, b, b + n]);
            mesh.triangles.push([a, b + n, a + n]);
        }
    }
    let top = (rings.len() as u32 - 1) * n;
    cap(&mut mesh, 0, -h - radius_mm, false);
    cap(&mut mesh, top, h + radius_mm, true);
    mesh
}

fn ring(radius_mm: f64, z_mm: f64) -> Vec<[f64; 3]> {
    (0..AROUND)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / AROUND as f64;
            [radius_mm * a.cos(), radius_mm * a.sin(), z_mm]
        })
        .collect()
}

/// A fan from a new vertex at `(0, 0, z_mm)` to the ring starting at vertex `first`.
fn cap(mesh: &mut Mesh, first: u32, z_mm: f64, up: bool) {
    let centre = mesh.vertices_mm.len() as u32;
    mesh.vertices_mm.push([0.0, 0.0, z_mm]);
    let n = AROUND as u32;
    for k in 0..n {
        let (a, b) = (first + k, first + (k + 1) % n);
        mesh.triangles
            .push(if up { [centre, a, b] } else { [centre, b, a] });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_have_their_sizes() {
        let extent = |m: &Mesh, axis: usize| {
            let v = m.vertices_mm.iter().map(|p| p[axis]);
            v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
        };
        let b = box_mesh([100.0, 200.0, 300.0]);
        assert_eq!(
            (b.triangles.len(), extent(&b, 0), extent(&b, 2)),
            (12, 100.0, 300.0)
        );
        let c = cylinder_mesh(50.0, 400.0);
        assert!((extent(&c, 2) - 400.0).abs() < 1e-9 && (extent(&c, 0) - 100.0).abs() < 1e-9);
        let k = capsule_mesh(50.0, 400.0);
        assert!((extent(&k, 2) - 500.0).abs() < 1e-9);
        let s = sphere_mesh(30.0);
        assert!((extent(&s, 2) - 60.0).abs() < 1e-9);
        for m in [b, c, k, s] {
            let n = m.vertices_mm.len() as u32;
            assert!(m.triangles.iter().flatten().all(|&v| v < n));
        }
    }
}
