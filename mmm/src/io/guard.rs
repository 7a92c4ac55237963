//! Every path a run names, checked before any work: outputs must not be an input, a config file
//! or another output of the same run (a hard link or symlink to an input is the input); outputs
//! that choose their format by extension must have a known one; inputs must be regular files (a
//! FIFO would block a reader forever). `-` is standard output where an output allows it.
//!
//! ```
//! use mmm::io::guard::{self, NamedPath, Role};
//! let dir = tempfile::tempdir().unwrap();
//! let input = dir.path().join("walk.xml");
//! std::fs::write(&input, "<MMM/>").unwrap();
//! let paths = [
//!     NamedPath::new("input", &input, Role::Input { folders: None }),
//!     NamedPath::new("-o", &input, Role::Output { formats: Some(&["xml"]), stdout: false }),
//! ];
//! assert!(matches!(guard::check(&paths), Err(guard::GuardError::Refused(_))));
//! ```

use std::path::{Path, PathBuf};

use super::{extension, file_id, is_stdout, kind_of, require_regular, resolve};

/// The label of an input given without a flag (a positional argument), as messages name it.
pub const INPUT_LABEL: &str = "input";

/// What a path is to its run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Read: a file, or with `folders` also a folder (walked for files with these extensions).
    Input {
        /// The extensions of the files a folder input is walked for; `None`: no folders.
        folders: Option<&'static [&'static str]>,
    },
    /// Read: a config file (mapping, profile, static trial).
    Config,
    /// A name or a file (a robot `g1` or a robot file, a marker set `kit` or a TOML file): a
    /// config file when it names one.
    NameOrConfig,
    /// Written: `formats` = the extensions that choose its format (`None`: one format, any
    /// name); `stdout`: `-` writes to standard output.
    Output {
        /// The extensions that choose the output's format; `None`: any name.
        formats: Option<&'static [&'static str]>,
        /// Whether `-` (standard output) is allowed.
        stdout: bool,
    },
    /// A folder written into.
    OutputDir,
}

/// One path of a run, with how the user gave it.
#[derive(Debug, Clone)]
pub struct NamedPath {
    /// How the user named it (a flag such as `-o` or `--report`, or [`INPUT_LABEL`]).
    pub label: String,
    /// The path as given.
    pub path: PathBuf,
    /// What it is to the run.
    pub role: Role,
}

impl NamedPath {
    /// A path given as `label`.
    pub fn new(label: impl Into<String>, path: impl AsRef<Path>, role: Role) -> NamedPath {
        NamedPath {
            label: label.into(),
            path: path.as_ref().to_path_buf(),
            role,
        }
    }
}

/// Why the paths of a run were refused.
#[derive(Debug, thiserror::Error)]
pub enum GuardError {
    /// The paths contradict each other or a path cannot be written as asked (the message says
    /// which and why): a usage error.
    #[error("{0}")]
    Refused(String),
    /// An input is no regular file.
    #[error(transparent)]
    Unreadable(super::Error),
}

fn refused(message: String) -> GuardError {
    GuardError::Refused(message)
}

/// Check the paths of one run (see the module doc); the first problem found is the error.
pub fn check(named: &[NamedPath]) -> Result<(), GuardError> {
    let mut read: Vec<(&NamedPath, PathBuf)> = Vec::new();
    let mut folders: Vec<(&NamedPath, PathBuf, &[&str])> = Vec::new();
    for n in named {
        let folder_files = match n.role {
            Role::Input { folders } => folders,
            Role::Config => None,
            Role::NameOrConfig if n.path.exists() && !n.path.is_dir() => None,
            _ => continue,
        };
        let Ok(meta) = std::fs::metadata(&n.path) else {
            continue; // the command says it is missing
        };
        if let (true, Some(exts)) = (meta.is_dir(), folder_files) {
            folders.push((n, resolve(&n.path), exts));
            continue;
        }
        require_regular(&n.path).map_err(GuardError::Unreadable)?;
        read.push((n, resolve(&n.path)));
    }
    let mut written: Vec<(&NamedPath, Option<PathBuf>)> = Vec::new();
    for n in named {
        match n.role {
            Role::Output { formats, stdout } => {
                check_output(n, formats, stdout)?;
                let resolved = (!is_stdout(&n.path)).then(|| resolve(&n.path));
                written.push((n, resolved));
            }
            Role::OutputDir if std::fs::metadata(&n.path).is_ok_and(|m| !m.is_dir()) => {
                return Err(refused(format!(
                    "{} {}: exists and is not a directory",
                    n.label,
                    n.path.display()
                )));
            }
            _ => {}
        }
    }
    for (i, (out, target)) in written.iter().enumerate() {
        let out_id = target.as_deref().and_then(file_id);
        for (input, source) in &read {
            if target.as_ref() == Some(source) || (out_id.is_some() && out_id == file_id(source)) {
                let what = match input.role {
                    Role::Input { .. } if input.label == INPUT_LABEL => "the input".to_owned(),
                    _ => format!("the file given to {}", input.label),
                };
                return Err(refused(format!(
                    "{} {} is {what} {}: refusing to overwrite it",
                    out.label,
                    out.path.display(),
                    input.path.display()
                )));
            }
        }
        if let Some(target) = target {
            for (input, folder, exts) in &folders {
                let taken = target.starts_with(folder)
                    && target.is_file()
                    && extension(target).is_some_and(|e| exts.contains(&e.as_str()));
                if taken {
                    return Err(refused(format!(
                        "{} {} is one of the inputs in folder {}: refusing to overwrite it",
                        out.label,
                        out.path.display(),
                        input.path.display()
                    )));
                }
            }
        }
        for (other, other_target) in &written[..i] {
            let same = match (target, other_target) {
                (None, None) => true,
                // Devices (/dev/null) may take several outputs.
                (Some(a), Some(b)) => a == b && !std::fs::metadata(a).is_ok_and(|m| !m.is_file()),
                _ => false,
            };
            if same {
                let place = if target.is_none() {
                    "stdout".to_owned()
                } else {
                    out.path.display().to_string()
                };
                return Err(refused(format!(
                    "{} and {} both write {place}: give each output its own file",
                    other.label, out.label
                )));
            }
        }
    }
    Ok(())
}

/// An output path on its own: stdout where allowed, no directory, a known extension.
fn check_output(
    n: &NamedPath,
    formats: Option<&'static [&'static str]>,
    stdout: bool,
) -> Result<(), GuardError> {
    let (flag, path) = (&n.label, n.path.display());
    let known = |formats: &[&str]| {
        formats
            .iter()
            .map(|f| format!(".{f}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if is_stdout(&n.path) {
        return match (stdout, formats) {
            (true, _) => Ok(()),
            (false, Some(f)) => Err(refused(format!(
                "{flag} -: the output's extension chooses its format ({}), so it needs a file name",
                known(f)
            ))),
            (false, None) => Err(refused(format!(
                "{flag} -: this output cannot go to stdout"
            ))),
        };
    }
    let meta = std::fs::metadata(&n.path).ok();
    if meta.as_ref().is_some_and(|m| m.is_dir())
        || n.path.as_os_str().to_string_lossy().ends_with('/')
    {
        return Err(refused(format!("{flag} {path}: is a directory")));
    }
    let parent = n.path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = parent {
        match std::fs::metadata(dir) {
            Ok(m) if !m.is_dir() => {
                return Err(refused(format!(
                    "{flag} {path}: {} is not a directory",
                    dir.display()
                )))
            }
            Err(_) => {
                return Err(refused(format!(
                    "{flag} {path}: folder {} does not exist",
                    dir.display()
                )))
            }
            Ok(_) => {}
        }
    }
    let Some(formats) = formats else {
        return Ok(());
    };
    let device = meta.filter(|m| !m.is_file()).map(|m| kind_of(&m));
    match extension(&n.path) {
        Some(ext) if formats.contains(&ext.as_str()) => Ok(()),
        None if device.is_some() => Err(refused(format!(
            "{flag} {path}: is a {}, and its name has no extension to choose the format by ({})",
            device.unwrap_or_default(),
            known(formats)
        ))),
        None => Err(refused(format!(
            "{flag} {path}: no extension; the extension chooses the format ({})",
            known(formats)
        ))),
        Some(ext) => Err(refused(format!(
            "{flag} {path}: cannot write .{ext} files (known: {})",
            known(formats)
        ))),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const XML: Role = Role::Output {
        formats: Some(&["xml", "csv"]),
        stdout: false,
    };
    const ANY: Role = Role::Output {
        formats: None,
        stdout: true,
    };
    const INPUT: Role = Role::Input { folders: None };

    fn refusal(paths: &[NamedPath]) -> String {
        match check(paths) {
            Err(GuardError::Refused(message)) => message,
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[cfg(unix)]
    #[test]
    fn an_output_may_not_be_an_input_a_config_or_another_output() {
        let dir = tempfile::tempdir().unwrap();
        let w = dir.path().join("w.xml");
        std::fs::write(&w, "<MMM/>").unwrap();
        let f = dir.path().join("f.xml");
        let input = NamedPath::new(INPUT_LABEL, &w, INPUT);
        let m = refusal(&[input.clone(), NamedPath::new("--report", &w, ANY)]);
        assert!(m.contains("--report") && m.contains("is the input"), "{m}");
        let config = NamedPath::new("--calibrate", &w, Role::Config);
        let m = refusal(&[config, NamedPath::new("-o", &w, XML)]);
        assert!(m.contains("the file given to --calibrate"), "{m}");
        let twice = [
            NamedPath::new("-o", &f, XML),
            NamedPath::new("--report", &f, ANY),
        ];
        assert!(refusal(&twice).contains("both write"));
        let stdout = [
            NamedPath::new("--report", "-", ANY),
            NamedPath::new("--tcp", "-", ANY),
        ];
        assert!(refusal(&stdout).contains("stdout"));
        // Through a symlink, a hard link and a `..`: the same file.
        let link = dir.path().join("link.xml");
        std::os::unix::fs::symlink(&w, &link).unwrap();
        refusal(&[
            NamedPath::new(INPUT_LABEL, &link, INPUT),
            NamedPath::new("-o", &w, XML),
        ]);
        let hard = dir.path().join("hard.xml");
        std::fs::hard_link(&w, &hard).unwrap();
        refusal(&[input.clone(), NamedPath::new("-o", &hard, XML)]);
        let folder = dir.path().file_name().unwrap().to_str().unwrap();
        let dotted = dir.path().join("..").join(folder).join("w.xml");
        refusal(&[input.clone(), NamedPath::new("-o", &dotted, XML)]);
        // Devices take several outputs; stdout where allowed.
        let null = [
            NamedPath::new("--report", "/dev/null", ANY),
            NamedPath::new("--tcp", "/dev/null", ANY),
        ];
        assert!(check(&null).is_ok());
        assert!(check(&[input, NamedPath::new("--report", "-", ANY)]).is_ok());
    }

    #[test]
    fn an_output_needs_a_file_name_a_folder_and_a_known_extension() {
        let dir = tempfile::tempdir().unwrap();
        let m = refusal(&[NamedPath::new("-o", "-", XML)]);
        assert!(m.contains("needs a file name") && m.contains(".csv"), "{m}");
        let m = refusal(&[NamedPath::new("-o", dir.path(), XML)]);
        assert!(m.contains("is a directory"), "{m}");
        let m = refusal(&[NamedPath::new("-o", dir.path().join("out"), XML)]);
        assert!(m.contains("no extension"), "{m}");
        let m = refusal(&[NamedPath::new("-o", dir.path().join("out.png"), XML)]);
        assert!(m.contains("cannot write .png"), "{m}");
        let m = refusal(&[NamedPath::new("-o", dir.path().join("none/out.xml"), XML)]);
        assert!(m.contains("does not exist"), "{m}");
        assert!(check(&[NamedPath::new("-o", dir.path().join("OUT.XML"), XML)]).is_ok());
    }

    #[test]
    fn an_output_may_not_replace_a_file_of_an_input_folder() {
        let dir = tempfile::tempdir().unwrap();
        let taken = dir.path().join("a.xml");
        std::fs::write(&taken, "<MMM/>").unwrap();
        let folder = Role::Input {
            folders: Some(&["xml"]),
        };
        let paths = [
            NamedPath::new(INPUT_LABEL, dir.path(), folder),
            NamedPath::new("-o", &taken, XML),
        ];
        assert!(refusal(&paths).contains("one of the inputs in folder"));
    }
}
