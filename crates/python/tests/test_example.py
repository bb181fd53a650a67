"""The example script runs (and plots when matplotlib is installed)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

from conftest import REPO

EXAMPLE = REPO / "examples" / "python" / "shoulder_force.py"


def test_example_script(tmp_path):
    r = subprocess.run([sys.executable, str(EXAMPLE), str(tmp_path)], capture_output=True, text=True, env={"MPLBACKEND": "Agg", **__import__("os").environ})
    assert r.returncode == 0, r.stderr
    assert "peak shoulder force" in r.stdout
    assert (tmp_path / "dynamic.csv").is_file() and (tmp_path / "dynamic.json").is_file()
    if importlib.util.find_spec("matplotlib") is not None:
        assert (tmp_path / "shoulder_force.png").stat().st_size > 10_000


def test_example_as_a_module(tmp_path):
    spec = importlib.util.spec_from_file_location("shoulder_force", EXAMPLE)
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    peaks = m.main(tmp_path)
    # With the humerus internally rotated 30 degrees, part of the load turns into the
    # flexion/extension axis (README, figure 3).
    assert peaks["fe"] > 1.0 and peaks["aa"] > 1.0
