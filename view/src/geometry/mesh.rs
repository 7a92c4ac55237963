//! Triangle meshes: read from STL (binary and ASCII) and Wavefront OBJ files, moved, scaled and
//! decimated by vertex clustering. Any input gives a mesh or a [`MeshError`], never a panic (the
//! `mesh` fuzz target checks this).

use std::collections::HashMap;
use std::path::Path;

use mmm::kinematics::RigidTransform;

/// Mesh files larger than this are not read (a page shows a few hundred triangles of each).
pub const MAX_MESH_BYTES: u64 = 64 << 20;

/// Vertices and triangles (indices into the vertices), mm unless said otherwise.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices_mm: Vec<[f64; 3]>,
    /// Each triangle's three vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

/// Why a mesh file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The file could not be read.
    #[error("cannot read: {0}")]
    Io(#[from] std::io::Error),
    /// Larger than [`MAX_MESH_BYTES`].
    #[error("{bytes} bytes, more than the {MAX_MESH_BYTES} a page reads")]
    TooLarge {
        /// The file's size.
        bytes: u64,
    },
    /// Not an STL or OBJ file (by extension), or unlike one.
    #[error("not an STL or OBJ mesh ({0})")]
    Unknown(String),
    /// Malformed content, at a 1-based line (ASCII formats) or byte offset (binary STL).
    #[error("{what} at {place}")]
    Malformed {
        /// What is wrong.
        what: String,
        /// `line N` or `byte N`.
        place: String,
    },
}

/// The mesh of an `.stl` or `.obj` file (by extension), in the file's units.
pub fn read_file(path: &Path) -> Result<Mesh, MeshError> {
    let bytes = std::fs::metadata(path)?.len();
    if bytes > MAX_MESH_BYTES {
        return Err(MeshError::TooLarge { bytes });
    }
    let data = std::fs::read(path)?;
    match mmm::io::extension(path).as_deref() {
        Some("stl") => read_stl(&data),
        Some("obj") => read_obj(&data),
        other => Err(MeshError::Unknown(other.unwrap_or("no extension").into())),
    }
}

/// A binary or ASCII STL (ASCII when it starts with `solid` and is not exactly the size its
/// binary triangle count says).
pub fn read_stl(data: &[u8]) -> Result<Mesh, MeshError> {
    let binary_size = data
        .get(80..84)
        .map(|c| 84 + 50 * u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
    let ascii =
        data.trim_ascii_start().starts_with(b"solid") && binary_size != Some(data.len() as u64);
    if ascii {
        read_ascii_stl(data)
    } else {
        read_binary_stl(data)
    }
}

fn read_binary_stl(data: &[u8]) -> Result<Mesh, MeshError> {
    let malformed = |what: &str, at: usize| MeshError::Malformed {
        what: what.into(),
        place: format!("byte {at}"),
    };
    let count = data
        .get(80..84)
        .ok_or_else(|| malformed("no triangle count", 80))?;
    let count = u32::from_le_bytes([count[0], count[1], count[2], count[3]]) as usize;
    let body = &data[84..];
    if body.len() / 50 < count {
        return Err(malformed("truncated triangle", 84 + body.len()));
    }
    let mut soup = Vec::with_capacity(count * 3);
    for t in body.chunks_exact(50).take(count) {
        for v in 0..3 {
            let at = 12 + 12 * v;
            let f = |k: usize| {
                let b = &t[at + 4 * k..at + 4 * k + 4];
                f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            };
            soup.push([f(0), f(1), f(2)]);
        }
    }
    Ok(Mesh::from_soup(&soup))
}

fn read_ascii_stl(data: &[u8]) -> Result<Mesh, MeshError> {
    let text = String::from_utf8_lossy(data);
    let mut soup = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("vertex") {
            continue;
        }
        soup.push(three_numbers(words, k + 1)?);
    }
    if soup.len() % 3 != 0 {
        return Err(MeshError::Malformed {
            what: format!("{} vertices, not whole triangles", soup.len()),
            place: format!("line {}", text.lines().count()),
        });
    }
    Ok(Mesh::from_soup(&soup))
}

fn three_numbers<'a>(
    mut words: impl Iterator<Item = &'a str>,
    line: usize,
) -> Result<[f64; 3], MeshError> {
    let mut p = [0.0; 3];
    for v in &mut p {
        *v = words
            .next()
            .and_then(|w| w.parse::<f64>().ok())
            .filter(|v| v.is_finite())
            .ok_or_else(|| MeshError::Malformed {
                what: "a vertex needs three finite numbers".into(),
                place: format!("line {line}"),
            })?;
    }
    Ok(p)
}

/// A Wavefront OBJ: `v x y z` and `f a b c …` (1-based or negative indices, `a/t/n` forms;
/// polygons as fans). Other statements are ignored.
pub fn read_obj(data: &[u8]) -> Result<Mesh, MeshError> {
    let text = String::from_utf8_lossy(data);
    let mut mesh = Mesh::default();
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => mesh.vertices_mm.push(three_numbers(words, k + 1)?),
            Some("f") => {
                let n = mesh.vertices_mm.len();
                let corners = words
                    .map(|w| obj_index(w, n))
                    .collect::<Option<Vec<u32>>>()
                    .filter(|c| c.len() >= 3)
                    .ok_or_else(|| MeshError::Malformed {
                        what: "a face needs three or more vertices that exist".into(),
                        place: format!("line {}", k + 1),
                    })?;
                for j in 1..corners.len() - 1 {
                    mesh.triangles
                        .push([corners[0], corners[j], corners[j + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok(mesh)
}

/// `a`, `a/t` or `a/t/n`: the vertex index, 0-based, checked against `n` vertices so far.
fn obj_index(word: &str, n: usize) -> Option<u32> {
    let i: i64 = word.split('/').next()?.parse().ok()?;
    let i = if i < 0 { n as i64 + i } else { i - 1 };
    (0..n as i64).contains(&i).then_some(i as u32)
}

impl Mesh {
    /// Triangles given as 3 vertices each, shared vertices merged.
    fn from_soup(soup: &[[f64; 3]]) -> Mesh {
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut mesh = Mesh::default();
        let mut corners = Vec::with_capacity(soup.len());
        for p in soup {
            let key = p.map(f64::to_bits);
            let next = mesh.vertices_mm.len() as u32;
            let k = *index.entry(key).or_insert_with(|| {
                mesh.vertices_mm.push(*p);
                next
            });
            corners.push(k);
        }
        mesh.triangles = corners
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        mesh
    }

    /// Every vertex scaled per axis (a file in m by `[1000.0; 3]`).
    pub fn scaled(mut self, scale: [f64; 3]) -> Mesh {
        for v in &mut self.vertices_mm {
            for c in 0..3 {
                v[c] *= scale[c];
            }
        }
        self
    }

    /// Every vertex moved by `pose_mm`.
    pub fn transformed(mut self, pose_mm: &RigidTransform) -> Mesh {
        for v in &mut self.vertices_mm {
            let p = pose_mm * super::point(v);
            *v = [p.x, p.y, p.z];
        }
        self
    }

    /// At most `max_triangles` triangles: vertices clustered on an ever coarser grid over the
    /// mesh's box (each cluster at its vertices' mean), triangles that collapse dropped. The
    /// mesh itself when small enough.
    pub fn decimated(self, max_triangles: usize) -> Mesh {
        if self.triangles.len() <= max_triangles {
            return self;
        }
        let (lo, hi) = self.bounds();
        let size = (0..3).map(|c| hi[c] - lo[c]).fold(0.0, f64::max).max(1e-9);
        let mut cells = 64.0;
        loop {
            let mesh = self.clustered(lo, size / cells);
            if mesh.triangles.len() <= max_triangles || cells <= 1.0 {
                return mesh;
            }
            cells /= 1.5;
        }
    }

    fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices_mm {
            for c in 0..3 {
                lo[c] = lo[c].min(v[c]);
                hi[c] = hi[c].max(v[c]);
            }
        }
        (lo, hi)
    }

    fn clustered(&self, lo: [f64; 3], cell: f64) -> Mesh {
        let mut cluster_of: HashMap<[i64; 3], u32> = HashMap::new();
        let mut sums: Vec<([f64; 3], f64)> = Vec::new();
        let remap: Vec<u32> = self
            .vertices_mm
            .iter()
            .map(|v| {
                let key = [0, 1, 2].map(|c| ((v[c] - lo[c]) / cell).floor() as i64);
                let next = sums.len() as u32;
                let k = *cluster_of.entry(key).or_insert_with(|| {
                    sums.push(([0.0; 3], 0.0));
                    next
                });
                let (sum, n) = &mut sums[k as usize];
                for c in 0..3 {
                    sum[c] += v[c];
                }
                *n += 1.0;
                k
            })
            .collect();
        let mut seen = std::collections::HashSet::new();
        let triangles = self
            .triangles
            .iter()
            .filter_map(|t| {
                t.iter()
                    .map(|&i| remap.get(i as usize).copied())
                    .collect::<Option<Vec<u32>>>()
            })
            .map(|t| [t[0], t[1], t[2]])
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .filter(|t| {
                let mut key = *t;
                key.sort_unstable();
                seen.insert(key)
            })
            .collect();
        Mesh {
            vertices_mm: sums.iter().map(|(s, n)| s.map(|v| v / n)).collect(),
            triangles,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A binary STL of `triangles` (ours, written here).
    pub fn binary_stl(triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
        let mut out = vec![0u8; 80];
        out.extend((triangles.len() as u32).to_le_bytes());
        for t in triangles {
            out.extend([0u8; 12]);
            for v in t {
                for c in v {
                    out.extend(c.to_le_bytes());
                }
            }
            out.extend([0u8; 2]);
        }
        out
    }

    #[test]
    fn stl_binary_and_ascii_and_obj_give_the_same_tetrahedron() {
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let faces = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let tris: Vec<[[f32; 3]; 3]> = faces.iter().map(|f| f.map(|i| v[i])).collect();
        let binary = read_stl(&binary_stl(&tris)).unwrap();
        let mut ascii = String::from("solid t\n");
        for t in &tris {
            ascii.push_str("facet normal 0 0 0\nouter loop\n");
            for p in t {
                ascii.push_str(&format!("vertex {} {} {}\n", p[0], p[1], p[2]));
            }
            ascii.push_str("endloop\nendfacet\n");
        }
        ascii.push_str("endsolid t\n");
        let ascii = read_stl(ascii.as_bytes()).unwrap();
        let obj = read_obj(b"# t\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1/1 2/2 4/4\nf 2//1 3//1 4//1\nf -4 -1 -2\n").unwrap();
        for m in [&binary, &ascii, &obj] {
            assert_eq!((m.vertices_mm.len(), m.triangles.len()), (4, 4));
        }
        assert_eq!(binary, ascii);
        let corners = |m: &Mesh| -> Vec<[[f64; 3]; 3]> {
            m.triangles
                .iter()
                .map(|t| t.map(|i| m.vertices_mm[i as usize]))
                .collect()
        };
        assert_eq!(corners(&binary), corners(&obj));
    }

    #[test]
    fn malformed_meshes_are_errors_not_panics() {
        assert!(read_stl(b"").is_err());
        assert!(read_stl(&binary_stl(&[[[0.0; 3]; 3]])[..100]).is_err());
        assert!(matches!(
            read_stl(b"solid x\nvertex 1 2\n"),
            Err(MeshError::Malformed { .. })
        ));
        assert!(read_obj(b"v 0 0 0\nf 1 2 3\n").is_err());
        assert!(read_obj(b"v 0 0 nan\n").is_err());
    }

    #[test]
    fn decimation_keeps_the_shape_within_the_budget() {
        // A finely tessellated sphere.
        let mut soup = Vec::new();
        let (n, m) = (60, 40);
        let at = |i: usize, j: usize| {
            let (a, b) = (
                2.0 * std::f64::consts::PI * i as f64 / n as f64,
                std::f64::consts::PI * j as f64 / m as f64,
            );
            [
                100.0 * a.cos() * b.sin(),
                100.0 * a.sin() * b.sin(),
                100.0 * b.cos(),
            ]
        };
        for i in 0..n {
            for j in 0..m {
                soup.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                soup.extend([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let fine = Mesh::from_soup(&soup);
        assert!(fine.triangles.len() > 4000);
        let coarse = fine.clone().decimated(400);
        assert!(
            coarse.triangles.len() <= 400 && coarse.triangles.len() > 50,
            "{}",
            coarse.triangles.len()
        );
        let (lo, hi) = coarse.bounds();
        assert!(
            hi[2] - lo[2] > 150.0 && hi[0] - lo[0] > 150.0,
            "still a 200 mm ball"
        );
        let n = coarse.vertices_mm.len() as u32;
        assert!(coarse.triangles.iter().flatten().all(|&v| v < n));
    }
}
