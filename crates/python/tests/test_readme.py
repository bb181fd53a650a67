"""The README's Python commands, exactly as written, in a clean virtualenv: `pip install
maturin`, `pip install ./crates/python`, then the README's example. Slow (it builds the
wheel with pip) and needs PyPI: CI runs it (ARMDYN_TEST_README=1)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import venv

import pytest

from conftest import REPO


def readme_python_section():
    text = (REPO / "README.md").read_text()
    m = re.search(r"^## Python\n(.*?)(?=^## )", text, re.S | re.M)
    assert m, "README.md has no '## Python' section"
    section = m.group(1)
    sh = re.search(r"```sh\n(.*?)```", section, re.S).group(1)
    py = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    commands = [line.split("#")[0].strip() for line in sh.splitlines() if line.split("#")[0].strip()]
    return commands, py


def test_readme_section_is_two_commands_and_five_lines():
    commands, example = readme_python_section()
    assert commands == ["pip install maturin", "pip install ./crates/python"]
    assert len([l for l in example.splitlines() if l.strip()]) == 5


@pytest.mark.skipif(os.environ.get("ARMDYN_TEST_README") != "1", reason="set ARMDYN_TEST_README=1 (CI does): builds the wheel with pip from PyPI")
def test_readme_commands_in_a_clean_virtualenv(tmp_path):
    commands, example = readme_python_section()
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    env = dict(os.environ)
    env["VIRTUAL_ENV"] = str(env_dir)
    env["PATH"] = f"{env_dir / 'bin'}{os.pathsep}{env['PATH']}"
    env.pop("PYTHONPATH", None)
    for c in commands:
        r = subprocess.run(c, shell=True, cwd=REPO, env=env, capture_output=True, text=True)
        assert r.returncode == 0, f"{c}:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    (tmp_path / "example.py").write_text(example)
    r = subprocess.run([str(env_dir / "bin" / "python"), "example.py"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip(), "the example printed nothing"
    assert sys.prefix != str(env_dir)


@pytest.mark.skipif(os.environ.get("ARMDYN_TEST_README") != "1", reason="set ARMDYN_TEST_README=1 (CI does): fetches maturin from PyPI")
def test_pip_install_without_rust_says_what_to_install_in_one_line(tmp_path):
    """`pip install ./crates/python` on a machine without cargo: the build backend's one line
    (install Rust), not maturin's traceback."""
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    # PATH without cargo: the virtualenv and the system's own folders only.
    path = os.pathsep.join([str(env_dir / "bin"), "/usr/bin", "/bin"])
    env = {"HOME": str(tmp_path), "PATH": path, "VIRTUAL_ENV": str(env_dir)}
    assert subprocess.run(["sh", "-c", "command -v cargo"], env=env, capture_output=True).returncode != 0
    r = subprocess.run([str(env_dir / "bin" / "pip"), "install", str(REPO / "crates" / "python")],
                       env=env, capture_output=True, text=True)
    assert r.returncode != 0
    ours = [l.strip() for l in (r.stdout + r.stderr).splitlines() if l.strip().startswith("armdyn:")]
    assert ours == [ours[0]] * len(ours) and len(ours) >= 1, r.stderr[-3000:]
    assert "install Rust from https://rustup.rs" in ours[0]
    assert "Traceback" not in r.stdout + r.stderr, r.stderr[-3000:]
