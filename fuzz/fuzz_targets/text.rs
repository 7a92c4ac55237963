//! The text capture readers (TRC, QTM TSV, Vicon/Motive/KTH CSV) on arbitrary bytes:
//! `cargo fuzz run text`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| mmm_converters::fuzz::text_target(data));
