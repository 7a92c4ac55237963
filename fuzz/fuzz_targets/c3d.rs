//! The C3D reader on arbitrary bytes: `cargo fuzz run c3d`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| mmm_converters::fuzz::c3d_target(data));
