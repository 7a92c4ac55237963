//! The BVH reader (and the writer, TRC and MCAP of what it reads) on arbitrary bytes:
//! `cargo fuzz run bvh`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| mmm_converters::fuzz::bvh_target(data));
