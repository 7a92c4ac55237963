//! The inputs of a batch: files, folders (walked recursively) and glob patterns, in a deterministic
//! order, each with the path relative to its root that its output mirrors.
//!
//! Folders are walked with `std::fs::read_dir` (symlinked folders are not followed, so a link loop
//! cannot hang the walk); patterns go through the `glob` crate, which handles `**` and character
//! classes and has no dependencies of its own.

use std::path::{Component, Path, PathBuf};

use anyhow::{bail, Context};

/// One input file and where its output goes below the output folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Input {
    pub path: PathBuf,
    /// `path` relative to its root: the folder given, a pattern's literal prefix, or the file's
    /// own folder for a file given by name.
    pub relative: PathBuf,
    /// Why the file is no input although its extension is (its first bytes are no capture, MMM
    /// or BVH file): it is reported `skipped` with this reason.
    pub not_input: Option<String>,
}

/// What to take from folders and patterns.
pub struct Selection<'a> {
    /// Lower-case extensions (no dot) taken from folders and patterns; files named explicitly are
    /// always taken.
    pub extensions: &'a [String],
    /// Never descend into this folder (the output folder, when it lies inside an input folder).
    pub exclude: Option<&'a Path>,
}

/// Every input file, sorted by path (so that shards are the same on every machine), each once.
pub fn list(arguments: &[PathBuf], selection: &Selection) -> anyhow::Result<Vec<Input>> {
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
            bail!("input {} does not exist", argument.display());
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

/// For a table picked by its extension alone (`.csv`, `.tsv`: provenance lists, force-plate
/// exports), why its first bytes are no capture; for an `.xml` file, why it is no MMM motion (a
/// Simox, URDF or MuJoCo robot model beside the motions); `None` when it is an input. Files of
/// the other extensions (`.c3d`, `.trc`, `.bvh`) have a signature: one without it is a broken
/// input, whose job fails and says why.
fn sniff(path: &Path) -> Option<String> {
    use mmm_converters::probe::{probe, Kind, Unrecognised};
    let extension_is = |names: &[&str]| {
        let e = path.extension().unwrap_or_default();
        names.iter().any(|n| e.eq_ignore_ascii_case(n))
    };
    let (table, xml) = (extension_is(&["csv", "tsv", "txt"]), extension_is(&["xml"]));
    if !table && !xml {
        return None;
    }
    // An unreadable or empty input is a broken one: its job fails and says why.
    match probe(path).ok()? {
        Ok(Kind::SimoxModel | Kind::Urdf | Kind::Mjcf) if xml => {
            Some("a robot or model file, not an MMM motion".to_string())
        }
        Err(Unrecognised::Unknown(first)) if table => Some(format!(
            "not a capture, BVH or MMM file (line 1 is {:?})",
            first.chars().take(40).collect::<String>()
        )),
        _ => None,
    }
}

fn is_pattern(path: &Path) -> bool {
    path.to_string_lossy().contains(['*', '?', '['])
}

fn wanted(path: &Path, selection: &Selection) -> bool {
    if mmm::io::temp_target(path).is_some() {
        return false;
    }
    path.extension().is_some_and(|e| {
        let e = e.to_string_lossy().to_ascii_lowercase();
        selection.extensions.contains(&e)
    })
}

fn walk(
    root: &Path,
    dir: &Path,
    selection: &Selection,
    exclude: Option<&Path>,
    inputs: &mut Vec<Input>,
) -> anyhow::Result<()> {
    if exclude.is_some() && dir.canonicalize().ok().as_deref() == exclude {
        return Ok(());
    }
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
    for entry in entries {
        let entry = entry.with_context(|| format!("cannot list {}", dir.display()))?;
        let path = entry.path();
        let kind = entry
            .file_type()
            .with_context(|| format!("cannot stat {}", path.display()))?;
        if kind.is_dir() {
            walk(root, &path, selection, exclude, inputs)?;
        } else if (kind.is_file() || (kind.is_symlink() && path.is_file()))
            && wanted(&path, selection)
        {
            let relative = path.strip_prefix(root).unwrap_or(&path).to_path_buf();
            let not_input = sniff(&path);
            inputs.push(Input {
                path,
                relative,
                not_input,
            });
        }
    }
    Ok(())
}

/// Files matching a pattern, relative to its literal prefix (`data/**/*.c3d` → below `data`).
fn expand(
    pattern: &Path,
    selection: &Selection,
    exclude: Option<&Path>,
    inputs: &mut Vec<Input>,
) -> anyhow::Result<()> {
    let text = pattern.to_string_lossy();
    let matches =
        glob::glob(&text).with_context(|| format!("invalid pattern {}", pattern.display()))?;
    let root = literal_prefix(pattern);
    let before = inputs.len();
    for entry in matches {
        let path = entry.with_context(|| format!("expanding {}", pattern.display()))?;
        if path.is_dir() {
            walk(&root, &path, selection, exclude, inputs)?;
        } else if path.is_file() && wanted(&path, selection) {
            let relative = path.strip_prefix(&root).unwrap_or(&path).to_path_buf();
            let not_input = sniff(&path);
            inputs.push(Input {
                path,
                relative,
                not_input,
            });
        }
    }
    if inputs.len() == before {
        bail!("pattern {} matches no input file", pattern.display());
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
    pub index: usize,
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
