//! The inputs of a batch: files, folders (walked recursively) and glob patterns, in a deterministic
//! order, each with the path relative to its root that its output mirrors.
//!
//! Folders are walked with `std::fs::read_dir` (symlinked folders are not followed, so a link loop
//! cannot hang the walk); patterns go through the `glob` crate, which handles `**` and character
//! classes and has no dependencies of its own.

use std::path::{Component, Path, PathBuf};

use crate::Error;

/// One input file and where its output goes below the output folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Input {
    /// The file.
    pub path: PathBuf,
    /// `path` relative to its root: the folder given, a pattern's literal prefix, or the file's
    /// own folder for a file given by name.
    pub relative: PathBuf,
    /// Why the file is no input although its extension is ([`Selection::not_input`]): it is
    /// reported `skipped` with this reason.
    pub not_input: Option<String>,
}

/// What to take from folders and patterns.
pub struct Selection<'a> {
    /// Lower-case extensions (no dot) taken from folders and patterns; files named explicitly are
    /// always taken.
    pub extensions: &'a [String],
    /// Never descend into this folder (the output folder, when it lies inside an input folder).
    pub exclude: Option<&'a Path>,
    /// For a file taken from a folder or pattern, why it is no input after all (its first bytes
    /// say it is another kind of file); `None` takes every file with a wanted extension.
    pub not_input: Option<&'a NotInput>,
}

/// Says why a file is no input after all, or `None` when it is one ([`Selection::not_input`]).
pub type NotInput = dyn Fn(&Path) -> Option<String>;

/// Every input file, sorted by path (so that shards are the same on every machine), each once.
pub fn list(arguments: &[PathBuf], selection: &Selection) -> Result<Vec<Input>, Error> {
    let exclude = selection.exclude.and_then(|p| p.canonicalize().ok());
    let mut inputs = Vec::new();
    let several = arguments.len() > 1;
    for argument in arguments {
        let first = inputs.len();
        if argument.is_dir() {
            walk(
                argument,
                argument,
                selection,
                exclude.as_deref(),
                &mut inputs,
            )?;
        } else if argument.is_file() {
            let relative = PathBuf::from(argument.file_name().unwrap_or_default());
            inputs.push(Input {
                path: argument.clone(),
                relative,
                not_input: None,
            });
        } else if is_pattern(argument) {
            expand(argument, selection, exclude.as_deref(), &mut inputs)?;
        } else {
            return Err(Error::Missing {
                path: argument.clone(),
            });
        }
        // With several folders or patterns, each keeps its own subtree below its name, so that
        // `a/x.c3d` and `b/x.c3d` do not meet in one output.
        if several && !argument.is_file() {
            let name = root_name(argument);
            for input in &mut inputs[first..] {
                input.relative = name.join(&input.relative);
            }
        }
    }
    inputs.sort_by(|a, b| a.path.cmp(&b.path));
    inputs.dedup_by(|b, a| a.path == b.path);
    Ok(inputs)
}

/// The folder name an input root keeps in the output tree: its last component (the pattern's
/// literal prefix for a pattern).
fn root_name(argument: &Path) -> PathBuf {
    let root = if is_pattern(argument) {
        literal_prefix(argument)
    } else {
        argument.to_path_buf()
    };
    let absolute = root.canonicalize().unwrap_or(root);
    PathBuf::from(absolute.file_name().unwrap_or_default())
}

fn is_pattern(path: &Path) -> bool {
    path.to_string_lossy().contains(['*', '?', '['])
}

fn wanted(path: &Path, selection: &Selection) -> bool {
    if mmm::io::temp_target(path).is_some() {
        return false;
    }
    mmm::io::extension(path).is_some_and(|e| selection.extensions.contains(&e))
}

fn walk(
    root: &Path,
    dir: &Path,
    selection: &Selection,
    exclude: Option<&Path>,
    inputs: &mut Vec<Input>,
) -> Result<(), Error> {
    if exclude.is_some() && dir.canonicalize().ok().as_deref() == exclude {
        return Ok(());
    }
    let cannot_list = |source| Error::List {
        path: dir.to_path_buf(),
        source,
    };
    for entry in std::fs::read_dir(dir).map_err(cannot_list)? {
        let entry = entry.map_err(cannot_list)?;
        let path = entry.path();
        let kind = entry.file_type().map_err(|source| Error::Stat {
            path: path.clone(),
            source,
        })?;
        if kind.is_dir() {
            walk(root, &path, selection, exclude, inputs)?;
        } else if (kind.is_file() || (kind.is_symlink() && path.is_file()))
            && wanted(&path, selection)
        {
            take(path, root, selection, inputs);
        }
    }
    Ok(())
}

/// A file found below `root` (a folder, a pattern's literal prefix).
fn take(path: PathBuf, root: &Path, selection: &Selection, inputs: &mut Vec<Input>) {
    let relative = path.strip_prefix(root).unwrap_or(&path).to_path_buf();
    let not_input = selection.not_input.and_then(|why| why(&path));
    inputs.push(Input {
        path,
        relative,
        not_input,
    });
}

/// Files matching a pattern, relative to its literal prefix (`data/**/*.c3d` → below `data`).
fn expand(
    pattern: &Path,
    selection: &Selection,
    exclude: Option<&Path>,
    inputs: &mut Vec<Input>,
) -> Result<(), Error> {
    let text = pattern.to_string_lossy();
    let matches = glob::glob(&text).map_err(|source| Error::Pattern {
        pattern: pattern.to_path_buf(),
        source,
    })?;
    let root = literal_prefix(pattern);
    let before = inputs.len();
    for entry in matches {
        let path = entry.map_err(|source| Error::Glob {
            pattern: pattern.to_path_buf(),
            source,
        })?;
        if path.is_dir() {
            walk(&root, &path, selection, exclude, inputs)?;
        } else if path.is_file() && wanted(&path, selection) {
            take(path, &root, selection, inputs);
        }
    }
    if inputs.len() == before {
        return Err(Error::NoMatch {
            pattern: pattern.to_path_buf(),
        });
    }
    Ok(())
}

/// The leading components of a pattern without wildcards.
fn literal_prefix(pattern: &Path) -> PathBuf {
    pattern
        .components()
        .take_while(|c| !matches!(c, Component::Normal(n) if is_pattern(Path::new(n))))
        .collect()
}

/// The `I/N` of `--shard`: inputs whose index in the sorted list is `I` modulo `N` (round robin,
/// so that shards get similar mixes of file sizes). `I` counts from 0, like Kubernetes'
/// `JOB_COMPLETION_INDEX` and a Slurm array `--array=0-(N-1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `I`, from 0.
    pub index: usize,
    /// `N`.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("expected I/N (e.g. 0/4), not {text:?}"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|e| format!("shard index {i:?}: {e}"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|e| format!("shard count {n:?}: {e}"))?;
        if count == 0 || index >= count {
            return Err(format!(
                "shard {index}/{count}: need 0 <= I < N (I counts from 0)"
            ));
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Whether the input at `position` of the sorted list is this shard's.
    pub fn contains(&self, position: usize) -> bool {
        position % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn touch(path: &Path) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, b"x").unwrap();
    }

    #[test]
    fn folders_patterns_and_files_mirror_their_roots() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for f in [
            "a/x.c3d",
            "a/sub/y.TRC",
            "a/readme.txt",
            "a/out/z.c3d",
            "b/w.xml",
        ] {
            touch(&d.join(f));
        }
        let extensions = vec!["c3d".to_string(), "trc".into(), "xml".into()];
        let out = d.join("a/out");
        let selection = Selection {
            extensions: &extensions,
            exclude: Some(&out),
            not_input: None,
        };
        let args = [d.join("a"), d.join("b/*.xml"), d.join("a/readme.txt")];
        let inputs = list(&args, &selection).unwrap();
        let relative: Vec<_> = inputs.iter().map(|i| i.relative.clone()).collect();
        // Several roots: each folder or pattern keeps its own name; a file given by name its own.
        assert_eq!(
            relative,
            [
                PathBuf::from("readme.txt"),
                "a/sub/y.TRC".into(),
                "a/x.c3d".into(),
                "b/w.xml".into()
            ]
        );
        let one = list(&[d.join("a")], &selection).unwrap();
        assert_eq!(one[0].relative, PathBuf::from("sub/y.TRC"));
        assert!(list(&[d.join("missing")], &selection).is_err());
        assert!(list(&[d.join("b/*.c3d")], &selection).is_err());
    }

    #[test]
    fn shards_partition_the_inputs() {
        let shards: Vec<Shard> = (0..3).map(|i| format!("{i}/3").parse().unwrap()).collect();
        for position in 0..10 {
            assert_eq!(shards.iter().filter(|s| s.contains(position)).count(), 1);
        }
        assert!("3/3".parse::<Shard>().is_err());
        assert!("1".parse::<Shard>().is_err());
        assert!("0/0".parse::<Shard>().is_err());
    }
}
