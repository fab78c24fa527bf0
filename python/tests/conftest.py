"""Shared fixtures: the repository root, the `crocus` command-line binary."""

import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def crocus_bin():
    """The command-line binary the bindings are compared with: $CROCUS_BIN,
    or target/release/crocus (build it with `cargo build --release`)."""
    path = os.environ.get("CROCUS_BIN") or str(ROOT / "target" / "release" / "crocus")
    if not (os.path.isfile(path) and os.access(path, os.X_OK)) and shutil.which(path) is None:
        raise FileNotFoundError(
            f"{path}: the crocus binary is missing; build it with `cargo build --release` or set CROCUS_BIN"
        )
    return path
