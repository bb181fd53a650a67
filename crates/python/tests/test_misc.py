"""`armdyn.simulate`, `armdyn.study`, `armdyn.synth`, the stubs and `help()`."""

from __future__ import annotations

import csv
import subprocess
from pathlib import Path

import numpy as np
import pytest

import armdyn
from conftest import REPO


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) if x != "" else np.nan for x in r] for r in rows[1:]])


def test_simulate_equals_the_command_line(cli, tmp_path):
    subprocess.run([str(cli), "simulate", "--iro", "0,25", "--out", str(tmp_path / "cli")], check=True, capture_output=True)
    header, values = read_csv(tmp_path / "cli" / "simulation.csv")
    sim = armdyn.simulate(iro=[0, 25], out=tmp_path / "py")
    assert sim.column_names == header
    assert np.array_equal(sim.values.astype(np.float32), values.astype(np.float32), equal_nan=True)
    assert (tmp_path / "py" / "simulation.csv").read_bytes() == (tmp_path / "cli" / "simulation.csv").read_bytes()
    assert sim.iro_deg == [0.0, 25.0] and len(sim.peaks) == 2
    run = sim.run(25)
    assert np.all(run["iro_deg"] == 25)
    # The seed: peak |F_fe| grows from 0 N at IRO 0 with the internal rotation, |F| does not.
    assert sim.peaks[0]["fe_n"] < 1e-9 < sim.peaks[1]["fe_n"]
    assert abs(sim.peaks[0]["magnitude_n"] - sim.peaks[1]["magnitude_n"]) < 1e-9


def test_simulate_config_text_and_errors(tmp_path):
    sim = armdyn.simulate("duration_s = 2\niro_deg = [10]\n")
    assert sim.iro_deg == [10.0] and sim.values.shape[0] == 201
    p = tmp_path / "sim.toml"
    p.write_text("duration_s = -2\n")
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.simulate(p)
    assert e.value.file == str(p) and e.value.key == "duration_s"
    with pytest.raises(armdyn.ConfigError):
        armdyn.simulate("no_such_key = 1\n")


def test_study_runs_a_study_file(tmp_path, cli):
    """The demo's cohort written as a study file, compared as the command line does."""
    study = armdyn.demo_cohort(tmp_path / "cohort", trials=1)
    r = armdyn.study(study, out=tmp_path / "py")
    assert Path(r.report).is_file() and len(r.groups) == 2 and r.files
    assert [len(g["subjects"]) for g in r.groups] == [4, 4]
    assert "shoulder_force_fe_abs_N" in r.variables and r.spm
    subprocess.run([str(cli), "study", study, "--out", str(tmp_path / "cli")], check=True, capture_output=True)
    for f in (tmp_path / "cli").glob("*.csv"):
        assert (tmp_path / "py" / f.name).read_bytes() == f.read_bytes(), f.name


def test_synth_writes_the_virtual_lab(tmp_path):
    o = armdyn.synth(tmp_path, "iro_deg = 20\n")
    for k in ("static", "dynamic", "subject", "truth"):
        assert Path(o[k]).is_file()
    s = armdyn.Subject.from_file(o["subject"])
    r = armdyn.analyze(s, o["static"], o["dynamic"])[0]
    assert r.frames > 100


def test_help_and_stubs():
    import pydoc

    text = pydoc.render_doc(armdyn.analyze)
    assert "Calibrates the subject" in text
    assert "validated with the" in (armdyn.Subject.__doc__ or "")
    stub = Path(armdyn.__file__).with_name("_armdyn.pyi")
    assert stub.is_file() and (Path(armdyn.__file__).parent / "py.typed").is_file()
    src = stub.read_text()
    for name in ("def read_c3d", "def analyze", "class Subject", "class NativeData", "def bsp", "def simulate", "def study"):
        assert name in src, name
    assert armdyn.__version__ == "0.1.0"
