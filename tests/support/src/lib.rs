//! Where test data lives.
//!
//! Tests on real files read the shared corpus at `../shared/corpus` and the reference outputs at
//! `../shared/oracle`, relative to the workspace root (override with `MMM_SHARED_DIR`). Outside CI a
//! missing corpus skips such a test with a message; when `CI` is set it fails the test, so that a CI
//! run can never pass by testing nothing.

pub mod fuzz;

use std::path::{Path, PathBuf};

/// The workspace root (the folder of the top-level `Cargo.toml`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The repo's own small fixtures, `tests/fixtures/`.
pub fn fixture(rel: &str) -> PathBuf {
    workspace_root().join("tests/fixtures").join(rel)
}

/// The shared data folder (`../shared` beside the workspace, or `$MMM_SHARED_DIR`).
pub fn shared_dir() -> PathBuf {
    match std::env::var_os("MMM_SHARED_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => workspace_root().join("../shared"),
    }
}

fn locate(kind: &str, rel: &str) -> Option<PathBuf> {
    let path = shared_dir().join(kind).join(rel);
    if path.exists() {
        return Some(path);
    }
    if std::env::var_os("CI").is_some() {
        panic!(
            "CI is set but the shared {kind} file {} is missing",
            path.display()
        );
    }
    eprintln!(
        "skipping: shared {kind} file {} not found (set MMM_SHARED_DIR)",
        path.display()
    );
    None
}

/// A file or folder of `../shared/corpus`; `None` (test skipped) when absent outside CI.
///
/// # Panics
/// When `CI` is set and the path does not exist.
pub fn corpus(rel: &str) -> Option<PathBuf> {
    locate("corpus", rel)
}

/// A file or folder of `../shared/oracle`; like [`corpus`].
pub fn oracle(rel: &str) -> Option<PathBuf> {
    locate("oracle", rel)
}

/// A Python with the MCAP validator's packages (`mcap`, `mcap_protobuf`, `mcap_ros2`, used by
/// `tools/check_mcap.py`): `$MMM_PYTHON`, the CI venv `.ci/venv`, or `python3`. `None` (the check is
/// skipped) when there is none; under `CI` that is a failure, since `.ci/run` installs them.
pub fn mcap_python() -> Option<PathBuf> {
    python_with(
        "mcap, mcap_protobuf, mcap_ros2",
        "mcap mcap-protobuf-support mcap-ros2-support",
    )
}

/// A Python with `numpy` and `mujoco` (`tools/check_npz.py`), found and required like
/// [`mcap_python`].
pub fn mujoco_python() -> Option<PathBuf> {
    python_with("numpy, mujoco", "numpy mujoco")
}

/// A Python with `numpy` and `hmmlearn` (`tools/hmm_peer.py`, the HMM peer check of `mmm
/// keypoints`), found and required like [`mcap_python`].
pub fn hmmlearn_python() -> Option<PathBuf> {
    python_with("numpy, hmmlearn", "numpy hmmlearn")
}

/// A Python with `numpy` (numpy reference implementations in `tools/`), found and required like
/// [`mcap_python`].
pub fn numpy_python() -> Option<PathBuf> {
    python_with("numpy", "numpy")
}

/// The first of `$MMM_PYTHON`, `.ci/venv/bin/python` and `python3` that imports `modules`
/// (comma-separated); `packages` is what to install, for the messages.
fn python_with(modules: &str, packages: &str) -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("MMM_PYTHON").map(PathBuf::from),
        Some(workspace_root().join(".ci/venv/bin/python")),
        Some(PathBuf::from("python3")),
    ];
    for python in candidates.into_iter().flatten() {
        let ok = std::process::Command::new(&python)
            .args(["-c", &format!("import {modules}")])
            .output()
            .is_ok_and(|o| o.status.success());
        if ok {
            return Some(python);
        }
    }
    if std::env::var_os("CI").is_some() {
        panic!("CI is set but no Python with {packages} (.ci/run installs them)");
    }
    eprintln!("skipping the Python checks: no Python with {modules} (pip install {packages})");
    None
}

/// A Python with `numpy` and PyPI `movement_primitives` (`tools/dmp_peer.py`, the DMP peer test
/// and benchmark), found and required like [`mcap_python`].
pub fn dmp_python() -> Option<PathBuf> {
    python_with("numpy, movement_primitives", "numpy movement-primitives")
}
