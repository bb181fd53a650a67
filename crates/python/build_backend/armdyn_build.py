"""pip's build backend for armdyn: maturin, after one check that maturin cannot make itself.

Building the wheel compiles the Rust core, so it needs Rust's `cargo`. Without it maturin
stops with a traceback of some 55 lines; this backend stops first, with one line that says
what to install. Every hook is maturin's own (PEP 517: `build-backend` with `backend-path`).
"""

from __future__ import annotations

import os
import shutil
import sys

import maturin

_MESSAGE = (
    "armdyn: building this package compiles Rust, and `cargo` is not on PATH: "
    "install Rust from https://rustup.rs (or your system's `cargo` package), then run pip again"
)


def _cargo_found() -> bool:
    cargo = os.environ.get("CARGO")
    return bool(cargo and os.path.isfile(cargo)) or shutil.which("cargo") is not None


def _require_cargo() -> None:
    if not _cargo_found():
        print(_MESSAGE, file=sys.stderr)
        raise SystemExit(1)


def get_requires_for_build_wheel(config_settings=None):
    _require_cargo()
    return maturin.get_requires_for_build_wheel(config_settings)


def get_requires_for_build_editable(config_settings=None):
    _require_cargo()
    return maturin.get_requires_for_build_editable(config_settings)


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    _require_cargo()
    return maturin.prepare_metadata_for_build_wheel(metadata_directory, config_settings)


def prepare_metadata_for_build_editable(metadata_directory, config_settings=None):
    _require_cargo()
    return maturin.prepare_metadata_for_build_editable(metadata_directory, config_settings)


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    _require_cargo()
    return maturin.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    _require_cargo()
    return maturin.build_editable(wheel_directory, config_settings, metadata_directory)


# A source distribution needs no compiler.
get_requires_for_build_sdist = maturin.get_requires_for_build_sdist
build_sdist = maturin.build_sdist
