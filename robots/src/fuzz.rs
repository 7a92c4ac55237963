//! Bodies of the fuzz targets, shared by `fuzz/fuzz_targets/mjcf.rs` (libFuzzer) and the
//! stable-Rust mutation smoke test (`tests/fuzz_smoke.rs`), so both exercise the same code.

use crate::{mjcf, Configuration, MimicMode};

/// MJCF bytes (lossily as UTF-8): read them with mimics enforced and independent, and run FK at
/// the rest pose of whatever loads. Never panics unless the reader or the tree breaks its
/// contract.
pub fn mjcf_target(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    for mode in [MimicMode::Enforce, MimicMode::Independent] {
        if let Ok(robot) = mjcf::load_str(&text, mode) {
            let mut ws = robot.tree().workspace();
            if let Ok(config) = Configuration::new(&robot, []) {
                let _ = robot.link_poses_from(&config.base_mm, &config.q, &mut ws);
            }
        }
    }
}
