"""Shared fixtures: the repository, ../shared beside it, and the `armdyn` command line."""

from __future__ import annotations

import os
import shutil
import subprocess
import warnings
from pathlib import Path

import pytest

import armdyn

REPO = Path(__file__).resolve().parents[3]
SHARED = Path(os.environ.get("ARMDYN_SHARED", REPO.parent / "shared"))
DATA = SHARED / "data"
REFERENCE = SHARED / "reference" / "c3d"


def _cli() -> Path:
    """The workspace's `armdyn` binary: $ARMDYN_CLI, else one already built (CI's Rust leg
    builds target/debug/armdyn), else `cargo build -p armdyn-cli`."""
    if os.environ.get("ARMDYN_CLI"):
        return Path(os.environ["ARMDYN_CLI"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("release", "debug"):
        p = target / profile / "armdyn"
        if p.is_file():
            return p
    cargo = shutil.which("cargo")
    if cargo is None:
        pytest.skip("no armdyn binary and no cargo to build it")
    subprocess.run([cargo, "build", "-p", "armdyn-cli"], cwd=REPO, check=True)
    return target / "debug" / "armdyn"


@pytest.fixture(scope="session")
def cli() -> Path:
    return _cli()


@pytest.fixture(scope="session")
def lab(tmp_path_factory):
    """The virtual lab's files (the seed's default configuration)."""
    d = tmp_path_factory.mktemp("lab")
    return armdyn.synth(d)


@pytest.fixture(scope="session")
def subject(lab):
    return armdyn.Subject.from_file(lab["subject"])


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", armdyn.ArmdynWarning)
        yield
