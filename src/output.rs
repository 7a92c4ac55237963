//! Output files are written to a temporary file beside the target and renamed into place, so a
//! failed or interrupted conversion never leaves a partial file, and the input is never opened for
//! writing.

use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::{bail, Context};

/// Write `path` atomically through `write`, which gets a buffered writer.
pub fn write_atomically<T>(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>,
) -> anyhow::Result<T> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut temp = tempfile::Builder::new()
        .prefix(&temp_prefix(path))
        .suffix(TEMP_SUFFIX)
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a file in {}", dir.display()))?;
    let value = {
        let mut w = BufWriter::with_capacity(1 << 16, temp.as_file_mut());
        let value = write(&mut w)?;
        w.flush()
            .with_context(|| format!("writing {}", path.display()))?;
        value
    };
    let permissions = output_permissions(path);
    temp.persist(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    if let Some(p) = permissions {
        // Best effort: the data is in place either way.
        let _ = std::fs::set_permissions(path, p);
    }
    Ok(value)
}

const TEMP_SUFFIX: &str = ".part";

/// Temporary files are named after their target (`.NAME.mmm-XXXXXX.part`), so that a rerun can
/// tell which output an interrupted run (kill -9) was writing: see [`temp_target`].
fn temp_prefix(path: &Path) -> String {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    format!(".{name}.mmm-")
}

/// For one of our temporary files, the output it was to become; `None` for any other file.
///
/// ```ignore
/// assert_eq!(temp_target(Path::new("out/.a.csv.mmm-x1Y2z3.part")), Some("out/a.csv".into()));
/// ```
pub fn temp_target(temp: &Path) -> Option<std::path::PathBuf> {
    let name = temp.file_name()?.to_str()?;
    let (target, _random) = name
        .strip_prefix('.')?
        .strip_suffix(TEMP_SUFFIX)?
        .rsplit_once(".mmm-")?;
    (!target.is_empty()).then(|| temp.with_file_name(target))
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

/// Refuse to overwrite the input with the output.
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
        assert_eq!(temp_target(temp.path()), Some(out));
        assert_eq!(temp_target(&dir.path().join("a.csv")), None);
        assert_eq!(temp_target(&dir.path().join(".mmm-x.part")), None);
    }
}
