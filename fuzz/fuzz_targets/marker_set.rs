//! Marker-set TOML files of the fitter (`--marker-set FILE.toml`) on arbitrary bytes:
//! `cargo fuzz run marker_set`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| mmm_fit::fuzz::marker_set_target(data));
