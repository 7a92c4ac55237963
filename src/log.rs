//! Diagnostics on stderr that do not break a progress bar.
//!
//! While `mmm batch` shows a bar, lines are printed above it through the bar; otherwise they go
//! straight to stderr. Per-file work running on a batch thread gets its file named in front of its
//! notes ([`in_file`]), since lines of parallel jobs interleave.

use std::cell::RefCell;
use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use indicatif::ProgressBar;

static BAR: Mutex<Option<ProgressBar>> = Mutex::new(None);
static QUIET: AtomicBool = AtomicBool::new(false);

thread_local! {
    static FILE: RefCell<Option<PathBuf>> = const { RefCell::new(None) };
    /// The notes of this thread's work while [`collecting_notes`] runs it.
    static NOTES: RefCell<Option<Vec<String>>> = const { RefCell::new(None) };
}

/// Run `f` and return, with its value, the notes it gave (printed as ever, and kept even with
/// `--quiet`): `mmm batch` lists them per file in its summary.
pub fn collecting_notes<T>(f: impl FnOnce() -> T) -> (T, Vec<String>) {
    let previous = Restore::new(&NOTES, Some(Vec::new()));
    let value = f();
    let notes = previous.restore().unwrap_or_default();
    (value, notes)
}

/// Puts a thread-local back as it was when dropped, also when a panic unwinds through it (the
/// batch engine catches a file's panic further out and goes on on the same thread).
struct Restore<T: 'static> {
    slot: &'static std::thread::LocalKey<RefCell<T>>,
    previous: Option<T>,
}

impl<T: Default + 'static> Restore<T> {
    /// Set `slot` to `value` until the guard drops.
    fn new(slot: &'static std::thread::LocalKey<RefCell<T>>, value: T) -> Self {
        let previous = Some(slot.with(|c| c.replace(value)));
        Restore { slot, previous }
    }

    /// Put the previous value back now and return the current one.
    fn restore(mut self) -> T {
        // `previous` is only taken here and on drop, so it is still there.
        let previous = self.previous.take().unwrap_or_default();
        self.slot.with(|c| c.replace(previous))
    }
}

impl<T: 'static> Drop for Restore<T> {
    fn drop(&mut self) {
        if let Some(p) = self.previous.take() {
            self.slot.with(|c| *c.borrow_mut() = p);
        }
    }
}

/// Route lines through `bar` (or back to plain stderr with `None`).
pub fn set_bar(bar: Option<ProgressBar>) {
    if let Ok(mut slot) = BAR.lock() {
        *slot = bar;
    }
}

/// With `quiet`, notes and warnings are dropped; errors are still printed.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

pub fn is_quiet() -> bool {
    QUIET.load(Ordering::Relaxed)
}

/// Run `f` with notes of this thread prefixed by `path`.
pub fn in_file<T>(path: &Path, f: impl FnOnce() -> T) -> T {
    let _previous = Restore::new(&FILE, Some(path.to_path_buf()));
    f()
}

/// An informative line: `note: …`.
pub fn note(message: impl Display) {
    NOTES.with(|n| {
        if let Some(notes) = n.borrow_mut().as_mut() {
            notes.push(message.to_string());
        }
    });
    if !is_quiet() {
        line(&format!("note: {}{message}", file_prefix()));
    }
}

/// A typed warning: `warning[kind]: …`, once per distinct warning with `(×N)` when it repeats.
pub fn warnings(warnings: &[mmm::Warning]) {
    if is_quiet() {
        return;
    }
    for (w, n) in grouped(warnings) {
        let times = if n > 1 {
            format!(" (×{n})")
        } else {
            String::new()
        };
        line(&format!("warning[{}]: {}{w}{times}", w.kind, file_prefix()));
    }
}

/// Distinct warnings in order of first appearance, with how often each came.
pub fn grouped(warnings: &[mmm::Warning]) -> Vec<(&mmm::Warning, usize)> {
    let mut out: Vec<(&mmm::Warning, usize)> = Vec::new();
    for w in warnings {
        match out.iter_mut().find(|(seen, _)| *seen == w) {
            Some((_, n)) => *n += 1,
            None => out.push((w, 1)),
        }
    }
    out
}

/// A failure: `error: …`, printed even when quiet.
pub fn error(message: impl Display) {
    line(&format!("error: {}{message}", file_prefix()));
}

fn file_prefix() -> String {
    FILE.with(|c| match &*c.borrow() {
        Some(p) => format!("{}: ", p.display()),
        None => String::new(),
    })
}

/// One line on stderr, above the bar when one is drawn.
pub fn line(text: &str) {
    let bar = BAR.lock().ok().and_then(|slot| slot.clone());
    match bar {
        // A hidden bar drops printed lines: print those ourselves.
        Some(bar) if !bar.is_hidden() => bar.println(text),
        _ => eprintln!("{text}"),
    }
}
