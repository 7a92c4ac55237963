//! Output files are written to a temporary file beside the target and renamed into place, so a
//! failed or interrupted conversion never leaves a partial file, and the input is never opened for
//! writing.
//!
//! - `-` is standard output (for the outputs that allow it: see `crate::paths`).
//! - A path that exists and is no regular file (a device such as `/dev/null`, a FIFO) is written
//!   directly: a rename would replace the device node by a regular file.
//! - A symlink to a regular file is followed: the file it points to is replaced, the link stays.
//! - Every live temporary file is registered, so that SIGINT / SIGTERM can remove it before the
//!   program exits ([`remove_temps_and_exit`]); an error or a panic removes it on drop.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use anyhow::{bail, Context};

/// The path that means standard output.
pub const STDOUT: &str = "-";

/// Whether `path` is `-`, standard output.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == STDOUT
}

/// Write `path` atomically through `write`, which gets a buffered writer.
pub fn write_atomically<T>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    if is_stdout(path) {
        return write_stdout(write);
    }
    let mut target = path.to_path_buf();
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            bail!("cannot write {}: it is a directory", path.display());
        }
        if !meta.is_file() {
            return write_directly(path, write);
        }
        let is_link = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
        if is_link {
            target = path
                .canonicalize()
                .with_context(|| format!("cannot resolve {}", path.display()))?;
        }
    }
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let (mut temp, _live) = {
        let mut live = live();
        let temp = tempfile::Builder::new()
            .prefix(&temp_prefix(&target))
            .suffix(TEMP_SUFFIX)
            .tempfile_in(&dir)
            .with_context(|| format!("cannot create a file in {}", dir.display()))?;
        let path = temp.path().to_path_buf();
        live.push(path.clone());
        (temp, Live(path))
    };
    let value = {
        let mut w = BufWriter::with_capacity(1 << 16, temp.as_file_mut());
        let value = write(&mut w).with_context(|| format!("writing {}", path.display()))?;
        w.flush()
            .with_context(|| format!("writing {}", path.display()))?;
        value
    };
    let permissions = output_permissions(&target);
    {
        // Under the registry's lock, so that a signal sees the file either live or in place.
        let _live = live();
        temp.persist(&target)
            .map_err(|e| e.error)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(p) = permissions {
        // Best effort: the data is in place either way.
        let _ = std::fs::set_permissions(&target, p);
    }
    Ok(value)
}

/// `-o -`: the output on stdout; a closed pipe is an error like any other failed write.
fn write_stdout<T>(write: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>) -> anyhow::Result<T> {
    let stdout = std::io::stdout();
    let mut w = BufWriter::with_capacity(1 << 16, stdout.lock());
    let value = write(&mut w).context("writing to stdout")?;
    w.flush().context("writing to stdout")?;
    Ok(value)
}

/// A device or FIFO: written in place (no temporary file, no rename, no permission change).
fn write_directly<T>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    let file = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .with_context(|| format!("cannot open {} for writing", path.display()))?;
    let mut w = BufWriter::with_capacity(1 << 16, file);
    let value = write(&mut w).with_context(|| format!("writing {}", path.display()))?;
    w.flush()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(value)
}

/// The temporary files being written now.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Takes a temporary file off the registry when it is persisted or dropped.
struct Live(PathBuf);

impl Drop for Live {
    fn drop(&mut self) {
        live().retain(|p| p != &self.0);
    }
}

/// Remove every temporary file being written and exit with `code`; no output is renamed into
/// place after this started (for the signal handler).
pub fn remove_temps_and_exit(code: i32) -> ! {
    let live = live();
    for path in live.iter() {
        let _ = std::fs::remove_file(path);
    }
    std::process::exit(code)
}

const TEMP_SUFFIX: &str = ".part";

/// Output names longer than this (in bytes) are shortened in their temporary file's name, which
/// must stay within NAME_MAX (255 bytes): `.` + name + `.mmm-` + 6 random + `.part`.
const LONGEST_TAG: usize = 200;

/// Temporary files are named after their target (`.NAME.mmm-XXXXXX.part`), so that a rerun can
/// tell which output an interrupted run (kill -9) was writing: see [`temp_target`]. A name longer
/// than [`LONGEST_TAG`] bytes is shortened to its start, `~` and a hash of the whole name.
fn temp_prefix(path: &Path) -> String {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    format!(".{}.mmm-", temp_tag(&name))
}

fn temp_tag(name: &str) -> String {
    if name.len() <= LONGEST_TAG {
        return name.to_owned();
    }
    let mut end = LONGEST_TAG - 17;
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}~{:016x}", &name[..end], fnv1a(name.as_bytes()))
}

/// FNV-1a, 64 bits: stable across Rust releases (unlike `DefaultHasher`), so a rerun by another
/// build still recognises the temporary files of an interrupted run.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// For one of our temporary files, the key of the output it was to become (compare it with
/// [`temp_key`] of the output): the output's path itself unless its name was shortened; `None`
/// for any other file.
///
/// ```ignore
/// assert_eq!(temp_target(Path::new("out/.a.csv.mmm-x1Y2z3.part")), Some("out/a.csv".into()));
/// ```
pub fn temp_target(temp: &Path) -> Option<PathBuf> {
    let name = temp.file_name()?.to_str()?;
    let (target, _random) = name
        .strip_prefix('.')?
        .strip_suffix(TEMP_SUFFIX)?
        .rsplit_once(".mmm-")?;
    (!target.is_empty()).then(|| temp.with_file_name(target))
}

/// What [`temp_target`] gives for the temporary files of `output`.
pub fn temp_key(output: &Path) -> PathBuf {
    let name = output.file_name().unwrap_or_default().to_string_lossy();
    output.with_file_name(temp_tag(&name))
}

/// The mode an output should get: that of the file it replaces, else rw-r--r-- (temporary files
/// are created private, which would surprise a user sharing results).
#[cfg(unix)]
fn output_permissions(path: &Path) -> Option<std::fs::Permissions> {
    use std::os::unix::fs::PermissionsExt;
    match std::fs::metadata(path) {
        Ok(m) => Some(m.permissions()),
        Err(_) => Some(std::fs::Permissions::from_mode(0o644)),
    }
}

#[cfg(not(unix))]
fn output_permissions(_path: &Path) -> Option<std::fs::Permissions> {
    None
}

/// Refuse to overwrite the input with the output (`crate::paths` checks every output of a
/// command line against every input before any work; this is the per-file check of library-style
/// callers such as `mmm demo` and `mmm batch`).
pub fn check_distinct(input: &Path, output: &Path) -> anyhow::Result<()> {
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        bail!("output {} is the input file", output.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_temporary_file_names_its_target() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.csv");
        let temp = tempfile::Builder::new()
            .prefix(&temp_prefix(&out))
            .suffix(TEMP_SUFFIX)
            .tempfile_in(dir.path())
            .unwrap();
        assert_eq!(temp_target(temp.path()), Some(out.clone()));
        assert_eq!(temp_key(&out), out);
        assert_eq!(temp_target(&dir.path().join("a.csv")), None);
        assert_eq!(temp_target(&dir.path().join(".mmm-x.part")), None);
    }

    #[test]
    fn a_long_name_gets_a_short_temporary_name_that_maps_back() {
        let dir = tempfile::tempdir().unwrap();
        for stem in ["é".repeat(125), "a".repeat(250)] {
            let out = dir.path().join(format!("{stem}.csv"));
            let name_len = out.file_name().unwrap().len();
            assert!((250..=255).contains(&name_len), "{name_len}");
            let value = write_atomically(&out, |w| {
                let temps: Vec<PathBuf> = std::fs::read_dir(dir.path())
                    .unwrap()
                    .map(|e| e.unwrap().path())
                    .filter(|p| temp_target(p).is_some())
                    .collect();
                assert_eq!(temps.len(), 1);
                assert!(temps[0].file_name().unwrap().len() <= 255);
                assert_eq!(temp_target(&temps[0]), Some(temp_key(&out)));
                w.write_all(b"x")?;
                Ok(7)
            })
            .unwrap();
            assert_eq!(value, 7);
            assert_eq!(std::fs::read(&out).unwrap(), b"x");
        }
        let other = dir.path().join(format!("{}.trc", "a".repeat(250)));
        assert_ne!(
            temp_key(&other),
            temp_key(&dir.path().join(format!("{}.csv", "a".repeat(250))))
        );
    }

    #[test]
    fn a_failed_write_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.csv");
        let e = write_atomically(&out, |w| -> anyhow::Result<()> {
            w.write_all(b"partial")?;
            bail!("no more data")
        })
        .unwrap_err();
        assert!(format!("{e:#}").contains("a.csv"), "{e:#}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        assert!(!live().iter().any(|p| p.starts_with(dir.path())));
    }

    #[cfg(unix)]
    #[test]
    fn a_fifo_is_written_in_place_and_a_symlink_followed() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe.json");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("no mkfifo: skipped");
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write_atomically(&fifo, |w| Ok(w.write_all(b"{}")?)).unwrap();
        assert_eq!(reader.join().unwrap(), b"{}");
        assert!(!std::fs::metadata(&fifo).unwrap().is_file());

        let real = dir.path().join("real.csv");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomically(&link, |w| Ok(w.write_all(b"new")?)).unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");

        let e = write_atomically(dir.path(), |w| Ok(w.write_all(b"x")?)).unwrap_err();
        assert!(format!("{e:#}").contains("is a directory"), "{e:#}");
    }
}
