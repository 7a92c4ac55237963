//! Every fenced `sh` example of the README that uses the repo's fixtures or the shared corpus runs
//! as written: its `mmm …` and `cargo run --release -- …` lines, in order, in one temporary
//! folder, each ending with exit 0 (or 3, finished with warnings).

use std::path::{Path, PathBuf};

/// The command lines of the README's runnable `sh` blocks, one block per entry.
fn runnable_blocks(readme: &str) -> Vec<Vec<String>> {
    let mut blocks = Vec::new();
    let mut current: Option<Vec<String>> = None;
    for line in readme.lines() {
        match (&mut current, line.trim()) {
            (None, "```sh") => current = Some(Vec::new()),
            (Some(_), "```") => blocks.extend(current.take()),
            (Some(block), text) => block.extend(
                text.split("&&")
                    .map(|c| c.split(" #").next().unwrap_or("").trim().to_owned())
                    .filter(|c| c.starts_with("mmm ") || c.starts_with("cargo run --release -- ")),
            ),
            _ => {}
        }
    }
    blocks
        .into_iter()
        .filter(|b| {
            b.iter()
                .any(|c| c.contains("tests/fixtures") || c.contains("../shared"))
        })
        .collect()
}

/// A README path argument as a path for a process running elsewhere.
fn resolve(arg: &str, root: &Path) -> String {
    if let Some(rel) = arg.strip_prefix("../shared/") {
        return mmm_testdata::shared_dir().join(rel).display().to_string();
    }
    let local = root.join(arg);
    if arg.contains('/') && local.exists() {
        return local.display().to_string();
    }
    arg.to_owned()
}

#[test]
fn readme_examples_run_as_written() {
    let root = mmm_testdata::workspace_root();
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README");
    let blocks = runnable_blocks(&readme);
    assert!(blocks.len() >= 2, "{blocks:?}");
    if blocks.iter().flatten().any(|c| c.contains("../shared"))
        && mmm_testdata::corpus("c3d/pig/PiG_Motion-FlatFoot-Full.c3d").is_none()
    {
        return;
    }
    for block in blocks {
        let dir = tempfile::tempdir().expect("tmp");
        for command in &block {
            let words: Vec<&str> = command
                .strip_prefix("cargo run --release -- ")
                .or_else(|| command.strip_prefix("mmm "))
                .expect("a command")
                .split_whitespace()
                .collect();
            let args: Vec<String> = words.iter().map(|w| resolve(w, &root)).collect();
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_mmm"))
                .args(&args)
                .current_dir(dir.path())
                .output()
                .expect("run mmm");
            let code = out.status.code();
            assert!(
                matches!(code, Some(0 | 3)),
                "README example `{command}` exited {code:?}:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        let written: Vec<PathBuf> = std::fs::read_dir(dir.path())
            .expect("dir")
            .flatten()
            .map(|e| e.path())
            .collect();
        assert!(!written.is_empty(), "{block:?} wrote nothing");
    }
}
