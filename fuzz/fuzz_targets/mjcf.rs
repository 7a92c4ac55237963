//! The MJCF reader (element tree, defaults, orientations, joints, equalities) on arbitrary bytes,
//! then FK at the rest pose of whatever loads: `cargo fuzz run mjcf` (seed: `fuzz/seeds/mjcf/`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| mmm_robots::fuzz::mjcf_target(data));
