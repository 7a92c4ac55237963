//! The handover database reader on arbitrary bytes: `cargo fuzz run handover_db`. Every input must
//! give a database or a typed error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = mmm_handover::Database::from_bytes(data);
});
