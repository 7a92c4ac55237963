//! Writing output files safely, and the file-system facts about paths that go with it.
//!
//! [`write_atomically`] writes to a temporary file beside the target and renames it into place, so
//! that a failed or interrupted write never leaves a partial file, and the input is never opened
//! for writing.
//!
//! - A path that exists and is no regular file (a device such as `/dev/null`, a FIFO) is written
//!   directly: a rename would replace the device node by a regular file.
//! - A symlink to a regular file is followed: the file it points to is replaced, the link stays.
//! - Every live temporary file is registered, so that a signal handler can remove it before the
//!   program exits ([`remove_live_temps`]); an error or a panic removes it on drop.
//! - Temporary files are named after their target ([`temp_target`]), so that a rerun can find
//!   those an interrupted run (kill -9) left.
//!
//! ```
//! use std::io::Write;
//!
//! let dir = tempfile::tempdir()?;
//! let out = dir.path().join("angles.csv");
//! let rows = mmm::io::write_atomically(&out, |w| -> std::io::Result<usize> {
//!     w.write_all(b"time,knee\n0,0.1\n")?;
//!     Ok(1)
//! })?;
//! assert_eq!(rows, 1);
//! assert_eq!(std::fs::read_to_string(&out)?, "time,knee\n0,0.1\n");
//! // Only the output is left: no temporary file beside it.
//! assert_eq!(std::fs::read_dir(dir.path())?.count(), 1);
//! # Ok::<(), std::io::Error>(())
//! ```

pub mod guard;

use std::io::{BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// What failed on the file system, and on which path.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The output is a directory.
    #[error("cannot write {}: it is a directory", path.display())]
    IsDirectory {
        /// The output asked for.
        path: PathBuf,
    },
    /// The symlink given as the output could not be followed.
    #[error("cannot resolve {}", path.display())]
    Resolve {
        /// The output asked for.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// No temporary file could be made in the output's folder.
    #[error("cannot create a file in {}", dir.display())]
    CreateTemp {
        /// The output's folder.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A device or FIFO output could not be opened.
    #[error("cannot open {} for writing", path.display())]
    Open {
        /// The output asked for.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The buffered data could not be written out.
    #[error("writing {}", path.display())]
    Write {
        /// The output asked for.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The temporary file could not be renamed into place.
    #[error("cannot write {}", path.display())]
    Replace {
        /// The output asked for.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The output is the input file ([`check_distinct`]).
    #[error("output {} is the input file", path.display())]
    OutputIsInput {
        /// The output asked for.
        path: PathBuf,
    },
    /// A folder given where a file is read ([`require_regular`]).
    #[error("{}: is a directory, not a file", path.display())]
    NotAFile {
        /// The path given.
        path: PathBuf,
    },
    /// A FIFO, device or socket given where a file is read ([`require_regular`]).
    #[error("{}: not a regular file ({kind}); mmm reads only regular files", path.display())]
    NotRegular {
        /// The path given.
        path: PathBuf,
        /// What it is instead ([`kind_of`]).
        kind: &'static str,
    },
}

impl Error {
    /// The path the error is about (the folder, for [`Error::CreateTemp`]).
    pub fn path(&self) -> &Path {
        match self {
            Error::IsDirectory { path }
            | Error::Resolve { path, .. }
            | Error::Open { path, .. }
            | Error::Write { path, .. }
            | Error::Replace { path, .. }
            | Error::OutputIsInput { path }
            | Error::NotAFile { path }
            | Error::NotRegular { path, .. } => path,
            Error::CreateTemp { dir, .. } => dir,
        }
    }
}

/// So that a closure of [`write_atomically`] may return `std::io::Result`.
impl From<Error> for std::io::Error {
    fn from(e: Error) -> Self {
        let kind = match &e {
            Error::Resolve { source, .. }
            | Error::CreateTemp { source, .. }
            | Error::Open { source, .. }
            | Error::Write { source, .. }
            | Error::Replace { source, .. } => source.kind(),
            Error::IsDirectory { .. } | Error::NotAFile { .. } => std::io::ErrorKind::IsADirectory,
            Error::OutputIsInput { .. } | Error::NotRegular { .. } => {
                std::io::ErrorKind::InvalidInput
            }
        };
        std::io::Error::new(kind, e)
    }
}

/// Write `path` atomically through `write`, which gets a buffered writer; its value is returned.
///
/// An error of `write` is returned as it is (no file is left); a failure of the file system
/// becomes an [`Error`] naming the path, converted into `E`.
pub fn write_atomically<T, E>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<Error>,
{
    let mut target = path.to_path_buf();
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err(Error::IsDirectory { path: target }.into());
        }
        if !meta.is_file() {
            return write_directly(path, write);
        }
        let is_link = std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
        if is_link {
            target = path.canonicalize().map_err(|source| Error::Resolve {
                path: path.to_path_buf(),
                source,
            })?;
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
            .map_err(|source| Error::CreateTemp { dir, source })?;
        let path = temp.path().to_path_buf();
        live.push(path.clone());
        (temp, Live(path))
    };
    let value = write_buffered(path, temp.as_file_mut(), write)?;
    let permissions = output_permissions(&target);
    {
        // Under the registry's lock, so that a signal sees the file either live or in place.
        let _live = live();
        temp.persist(&target).map_err(|e| Error::Replace {
            path: path.to_path_buf(),
            source: e.error,
        })?;
    }
    if let Some(p) = permissions {
        // Best effort: the data is in place either way.
        let _ = std::fs::set_permissions(&target, p);
    }
    Ok(value)
}

/// `write` into `file` through a buffer, flushed before returning (`path` names it in errors).
fn write_buffered<T, E>(
    path: &Path,
    file: impl Write,
    write: impl FnOnce(&mut dyn Write) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<Error>,
{
    let mut w = BufWriter::with_capacity(1 << 16, file);
    let value = write(&mut w)?;
    w.flush().map_err(|source| Error::Write {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(value)
}

/// A device or FIFO: written in place (no temporary file, no rename, no permission change).
fn write_directly<T, E>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> Result<T, E>,
) -> Result<T, E>
where
    E: From<Error>,
{
    let file = std::fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|source| Error::Open {
            path: path.to_path_buf(),
            source,
        })?;
    write_buffered(path, file, write)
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

/// Holds the registry of temporary files after [`remove_live_temps`]: while it lives, no
/// temporary file is created and none is renamed into place.
#[must_use = "keep it until the process exits, or outputs may be renamed into place after all"]
pub struct TempsRemoved {
    _registry: MutexGuard<'static, Vec<PathBuf>>,
}

/// Remove every temporary file being written now (for a SIGINT / SIGTERM handler, just before it
/// exits). The guard it returns blocks every write from creating or renaming a temporary file, so
/// hold it until the process ends.
pub fn remove_live_temps() -> TempsRemoved {
    let live = live();
    for path in live.iter() {
        let _ = std::fs::remove_file(path);
    }
    TempsRemoved { _registry: live }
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
/// ```
/// use std::path::Path;
/// let temp = Path::new("out/.a.csv.mmm-x1Y2z3.part");
/// assert_eq!(mmm::io::temp_target(temp), Some("out/a.csv".into()));
/// assert_eq!(mmm::io::temp_target(Path::new("out/a.csv")), None);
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

/// The path that means standard output where an output allows it.
pub const STDOUT: &str = "-";

/// Whether `path` is [`STDOUT`].
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == STDOUT
}

/// A path's extension in lower case (`None` without one): the one place extensions are compared.
pub fn extension(path: &Path) -> Option<String> {
    Some(path.extension()?.to_string_lossy().to_ascii_lowercase())
}

/// Refuse to overwrite the input with the output, also through a symlink or `..` (a per-file
/// check for callers that take their paths one file at a time).
pub fn check_distinct(input: &Path, output: &Path) -> Result<(), Error> {
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(Error::OutputIsInput {
            path: output.to_path_buf(),
        });
    }
    Ok(())
}

/// Device and inode of an existing file: a hard link to an input is the input. `None` for a
/// missing file, and on systems without inodes.
#[cfg(unix)]
pub fn file_id(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(path).ok()?;
    Some((m.dev(), m.ino()))
}

/// Device and inode of an existing file: a hard link to an input is the input. `None` for a
/// missing file, and on systems without inodes.
#[cfg(not(unix))]
pub fn file_id(_path: &Path) -> Option<(u64, u64)> {
    None
}

/// What a file that is no regular file is, for messages: "FIFO", "socket", "device",
/// "directory", else "special file".
pub fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "FIFO";
        }
        if t.is_socket() {
            return "socket";
        }
        if t.is_char_device() || t.is_block_device() {
            return "device";
        }
    }
    if meta.is_dir() {
        "directory"
    } else {
        "special file"
    }
}

/// The real path of `path`, following symlinks; for a file that does not exist yet, its folder's
/// real path and its name (and for a folder that does not exist either, the path made absolute
/// with `.` and `..` taken out). Two paths of one file resolve alike (hard links aside: see
/// [`file_id`]).
pub fn resolve(path: &Path) -> PathBuf {
    if let Ok(real) = path.canonicalize() {
        return real;
    }
    let absolute = std::env::current_dir()
        .map(|d| d.join(path))
        .unwrap_or_else(|_| path.to_path_buf());
    let mut clean = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::ParentDir => {
                clean.pop();
            }
            Component::CurDir => {}
            other => clean.push(other),
        }
    }
    match (clean.parent(), clean.file_name()) {
        (Some(dir), Some(name)) => match dir.canonicalize() {
            Ok(dir) => dir.join(name),
            Err(_) => clean,
        },
        _ => clean,
    }
}

/// Whether `path` can be read as a file: refuse FIFOs, devices and sockets (reading a FIFO blocks
/// until a writer comes) and folders, with an error naming the file. A missing file passes (its
/// reader says it is missing).
pub fn require_regular(path: &Path) -> Result<(), Error> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(m) if m.is_dir() => Err(Error::NotAFile {
            path: path.to_path_buf(),
        }),
        Ok(m) => Err(Error::NotRegular {
            path: path.to_path_buf(),
            kind: kind_of(&m),
        }),
        Err(_) => Ok(()),
    }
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
            let value = write_atomically(&out, |w| -> std::io::Result<i32> {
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
        let e = write_atomically(&out, |w| -> std::io::Result<()> {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("no more data"))
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "no more data");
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
        write_atomically(&fifo, |w| -> std::io::Result<()> { w.write_all(b"{}") }).unwrap();
        assert_eq!(reader.join().unwrap(), b"{}");
        assert!(!std::fs::metadata(&fifo).unwrap().is_file());
        assert!(require_regular(&fifo).is_err());

        let real = dir.path().join("real.csv");
        std::fs::write(&real, "old").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomically(&link, |w| -> std::io::Result<()> { w.write_all(b"new") }).unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        assert!(check_distinct(&real, &link).is_err());

        let e = write_atomically(dir.path(), |w| -> Result<(), Error> {
            w.write_all(b"x").map_err(|source| Error::Write {
                path: dir.path().to_path_buf(),
                source,
            })
        })
        .unwrap_err();
        assert!(e.to_string().contains("is a directory"), "{e}");
        assert_eq!(e.path(), dir.path());
    }

    #[test]
    fn a_missing_output_resolves_through_its_folder() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().canonicalize().unwrap();
        assert_eq!(resolve(&dir.path().join("new.csv")), real.join("new.csv"));
        assert_eq!(
            resolve(&dir.path().join("sub/../new.csv")),
            real.join("new.csv")
        );
    }
}
