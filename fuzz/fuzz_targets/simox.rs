//! The Simox model reader (MMM reference model files, ARMAR-III) on arbitrary bytes, then FK at
//! the zero pose of whatever loads: `cargo fuzz run simox`. Includes are not followed from a
//! string, so this covers the parser and the tree building.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(tree) = mmm::model::simox::load_str(&text) {
        let mut ws = tree.workspace();
        let q = vec![0.0; tree.dof_count()];
        tree.forward(&mmm::ModelPose::IDENTITY, &q, &mut ws);
    }
});
