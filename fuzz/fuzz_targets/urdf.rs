//! The tolerant URDF loader (pre-pass + urdf-rs + tree building) and robot profiles on arbitrary
//! bytes, then FK at the zero pose of whatever loads: `cargo fuzz run urdf`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mmm_robots::{urdf, MimicMode};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    for mode in [MimicMode::Enforce, MimicMode::Independent] {
        if let Ok(robot) = urdf::load_str(&text, mode) {
            let mut ws = robot.tree().workspace();
            let q = vec![0.0; robot.dof_count()];
            let _ = robot.link_poses(&mmm::ModelPose::IDENTITY, &q, &mut ws);
        }
    }
    let _ = mmm_robots::profile::Profile::from_toml(&text, "fuzz.toml");
});
