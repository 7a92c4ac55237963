//! The primitive and segments file readers (`PRIM.json`, `SEGMENTS.json`) on arbitrary bytes:
//! `cargo fuzz run primitives_json`. Every input must give a file or a typed error, never a
//! panic; a file read back must write the same file.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    mmm_primitives::dmp::fuzz_target(data);
});
