//! SIGINT and SIGTERM: no temporary file is left behind, and `mmm batch` stops cleanly.
//!
//! A thread of its own takes the signals (signal-hook's iterator: no code runs in the signal
//! handler itself). Normally a signal removes every temporary file being written
//! (`crate::output`) and exits with 128 + the signal: 130 for SIGINT, 143 for SIGTERM. While a
//! batch runs ([`graceful`]), the first signal only asks it to stop ([`requested`]): it starts no
//! new file, lets the running ones finish, writes its summary and exits with the same code; a
//! second signal stops at once, like a single command.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static GRACEFUL: AtomicBool = AtomicBool::new(false);
static REQUESTED: AtomicI32 = AtomicI32::new(0);

/// Take SIGINT and SIGTERM from now on.
pub fn install() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
            return; // the default handlers stay: no cleanup, but nothing worse
        };
        let spawned = std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || {
                for signal in signals.forever() {
                    let first = REQUESTED
                        .compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst)
                        .is_ok();
                    if first && GRACEFUL.load(Ordering::SeqCst) {
                        eprintln!(
                            "\nmmm: {}: finishing the running files (again to stop now)",
                            name(signal)
                        );
                        continue;
                    }
                    crate::output::remove_temps_and_exit(128 + signal);
                }
            });
        drop(spawned);
    }
}

/// While `on`, a first signal asks the program to stop ([`requested`]) instead of ending it.
pub fn graceful(on: bool) {
    GRACEFUL.store(on, Ordering::SeqCst);
}

/// The signal received, if any.
pub fn requested() -> Option<i32> {
    match REQUESTED.load(Ordering::SeqCst) {
        0 => None,
        signal => Some(signal),
    }
}

/// The exit code for a run stopped by `signal`.
pub fn exit_code(signal: i32) -> i32 {
    128 + signal
}

fn name(signal: i32) -> &'static str {
    match signal {
        2 => "SIGINT",
        15 => "SIGTERM",
        _ => "signal",
    }
}
