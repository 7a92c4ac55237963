//! The motion `.npz` reader (zip, `.npy` headers, shapes, dtypes, names) and the Unitree CSV
//! parser on arbitrary bytes, each with a write-and-read-back check: `cargo fuzz run npz`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| mmm_converters::fuzz::npz_target(data));
