//! The MJCF reader (element tree, defaults, orientations, joints, equalities) on arbitrary bytes,
//! then FK at the rest pose of whatever loads: `cargo fuzz run mjcf`. Seed:
//! `fuzz/seeds/mjcf/arm.xml`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mmm_robots::{mjcf, Configuration, MimicMode};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    for mode in [MimicMode::Enforce, MimicMode::Independent] {
        if let Ok(robot) = mjcf::load_str(&text, mode) {
            let mut ws = robot.tree().workspace();
            if let Ok(config) = Configuration::new(&robot, []) {
                let _ = robot.link_poses_from(&config.base_mm, &config.q, &mut ws);
            }
        }
    }
});
