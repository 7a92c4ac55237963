//! The viewer's mesh readers (STL binary and ASCII, OBJ) and the decimation on arbitrary bytes:
//! `cargo fuzz run mesh`. Every triangle must index an existing vertex.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mmm_view::geometry::mesh;

fuzz_target!(|data: &[u8]| {
    for read in [mesh::read_stl, mesh::read_obj] {
        if let Ok(m) = read(data) {
            let n = m.vertices_mm.len() as u32;
            assert!(m.triangles.iter().flatten().all(|&v| v < n));
            let small = m.decimated(50);
            let n = small.vertices_mm.len() as u32;
            assert!(small.triangles.iter().flatten().all(|&v| v < n));
        }
    }
});
