//! Output files: `-` is standard output (for the outputs that allow it: see `crate::paths`);
//! every other path is written atomically by `mmm::io` (a temporary file beside the target,
//! renamed into place), so a failed or interrupted command never leaves a partial file.

use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::Context;

pub use mmm::io::check_distinct;

pub use mmm::io::is_stdout;

/// Write `path` (or stdout for `-`) through `write`, which gets a buffered writer; its errors
/// name the output.
pub fn write_atomically<T>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    if is_stdout(path) {
        return write_stdout(write);
    }
    mmm::io::write_atomically(path, |w| {
        write(w).with_context(|| format!("writing {}", path.display()))
    })
}

/// `-o -`: the output on stdout; a closed pipe is an error like any other failed write.
fn write_stdout<T>(write: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>) -> anyhow::Result<T> {
    let stdout = std::io::stdout();
    let mut w = BufWriter::with_capacity(1 << 16, stdout.lock());
    let value = write(&mut w).context("writing to stdout")?;
    w.flush().context("writing to stdout")?;
    Ok(value)
}

/// Remove every temporary file being written and exit with `code`; no output is renamed into
/// place after this started (for the signal handler).
pub fn remove_temps_and_exit(code: i32) -> ! {
    let _no_more_writes = mmm::io::remove_live_temps();
    std::process::exit(code)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_failed_write_names_its_output() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.csv");
        let e = write_atomically(&out, |w| -> anyhow::Result<()> {
            w.write_all(b"partial")?;
            anyhow::bail!("no more data")
        })
        .unwrap_err();
        let message = format!("{e:#}");
        assert!(
            message.contains("writing") && message.contains("a.csv"),
            "{message}"
        );
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}
