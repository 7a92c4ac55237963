"""Shared test data and the `mmm` CLI for comparing the Python package with it.

`../shared` beside the repository (or `$MMM_SHARED_DIR`, as for the Rust tests) holds the corpus; the CLI is `$MMM_BIN`
or the debug build `target/debug/mmm` that `cargo test` leaves. Under CI (`CI` set) a missing
corpus or CLI fails the tests; locally they are skipped with a message.
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def _require(what, path):
    if path.exists():
        return path
    message = f"{what} not found at {path}"
    if os.environ.get("CI"):
        pytest.fail(message + " (required under CI)")
    pytest.skip(message)


@pytest.fixture(scope="session")
def corpus():
    shared = pathlib.Path(os.environ.get("MMM_SHARED_DIR", REPO.parent / "shared"))
    return _require("the shared corpus", shared / "corpus")


@pytest.fixture(scope="session")
def cli():
    binary = pathlib.Path(os.environ.get("MMM_BIN", REPO / "target" / "debug" / "mmm"))
    _require("the mmm CLI (cargo build)", binary)

    def run(*args, check=True):
        out = subprocess.run([str(binary), *map(str, args)], capture_output=True, text=True)
        if check and out.returncode not in (0, 3):
            raise AssertionError(f"mmm {' '.join(map(str, args))}: {out.stderr}")
        return out

    return run


def read_csv(path):
    """A CLI CSV table: its header and its values (empty fields as NaN)."""
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
    values = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=np.float64)
    return header, np.atleast_2d(values)
