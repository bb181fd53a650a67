"""`armdyn.analyze` against the command line (`armdyn analyze`), in memory against files,
warnings, errors and the result's views."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import threading
import warnings

import numpy as np
import pytest

import armdyn
from conftest import DATA


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    values = np.array([[float(x) if x != "" else np.nan for x in r] for r in body])
    return header, values


@pytest.fixture(scope="session")
def cli_out(cli, lab, tmp_path_factory):
    """The command line's outputs for the virtual lab's dynamic trial."""
    out = tmp_path_factory.mktemp("cli")
    subprocess.run(
        [str(cli), "analyze", "--subject", lab["subject"], "--static", lab["static"], lab["dynamic"], "--out", str(out)],
        check=True,
        capture_output=True,
    )
    return out


@pytest.fixture(scope="session")
def result(subject, lab):
    return armdyn.analyze(subject, lab["static"], [lab["dynamic"]])[0]


def same(a, b):
    return np.array_equal(a, b, equal_nan=True)


def test_columns_equal_the_command_lines_csv(result, cli_out):
    """Same columns in the same order; every value equals the CSV's to float32 (the CSV holds
    the shortest text that reads back to the same float32), time exactly; empty cells are NaN."""
    header, values = read_csv(cli_out / "dynamic.csv")
    assert result.column_names == header
    assert result.values.shape == values.shape
    assert same(result.time, values[:, 0])
    assert same(result.values.astype(np.float32), values.astype(np.float32))
    for i, c in enumerate(header):
        assert same(result[c].astype(np.float32), values[:, i].astype(np.float32)), c


def test_summary_equals_the_command_lines_json(result, cli_out):
    with open(cli_out / "dynamic.json") as f:
        want = json.load(f)
    assert result.summary == want
    assert result.quality == want["segments"]
    assert result.warning_records == want["warnings"]
    assert result.warnings == [w["message"] for w in want["warnings"]]


def test_write_uses_the_command_lines_writer(result, cli_out, tmp_path):
    s = result.write(tmp_path / "py")
    for ext in ("csv", "sto", "json"):
        assert (tmp_path / "py" / f"dynamic.{ext}").read_bytes() == (cli_out / f"dynamic.{ext}").read_bytes(), ext
    assert s == result.summary


def test_in_memory_equals_files_exactly(subject, lab, result):
    """read_c3d's arrays (or TrialData built from them) analysed in memory give exactly the
    values of the analysis of the files."""
    static = armdyn.read_c3d(lab["static"])
    dynamic = armdyn.read_c3d(lab["dynamic"])
    for trial in (dynamic, armdyn.TrialData.from_c3d(dynamic)):
        r = armdyn.analyze(subject, static, trial)[0]
        assert r.name == "dynamic"
        assert r.column_names == result.column_names
        assert same(r.values, result.values)
        assert r.summary["columns"] == result.summary["columns"]
    # Arrays that never were a file.
    d = armdyn.TrialData(
        np.array(dynamic.points), dynamic.labels, dynamic.point_rate,
        np.array(dynamic.analogs), dynamic.analog_labels, dynamic.analog_layout_rate, name="memory",
    )
    s = armdyn.TrialData(np.array(static.points), static.labels, static.point_rate, name="static")
    r = armdyn.analyze(subject, s, [d])[0]
    assert r.name == "memory" and same(r.values, result.values)


def test_virtual_lab_in_memory_tracks_the_truth(lab):
    """The virtual lab without files: loads close to the known truth of the default trial."""
    vl = armdyn.virtual_lab()
    r = armdyn.analyze(vl.subject, vl.static, [vl.dynamic])[0]
    header, truth = read_csv(lab["truth"])
    col = header.index("r_shoulder_force_aa_N")
    got = r["r_shoulder_force_aa_N"]
    peak = np.nanmax(np.abs(truth[:, col]))
    err = got - truth[: len(got), col]
    assert np.nanmax(np.abs(err)) < 0.1 * peak and np.sqrt(np.nanmean(err**2)) < 0.03 * peak


def test_several_trials_in_parallel_in_order(subject, lab, tmp_path):
    dyn = armdyn.read_c3d(lab["dynamic"])
    trials = [armdyn.TrialData.from_c3d(dyn, name=f"t{i}") for i in range(4)]
    rs = armdyn.analyze(subject, lab["static"], trials)
    assert [r.name for r in rs] == ["t0", "t1", "t2", "t3"]
    assert all(same(r.values, rs[0].values) for r in rs)


def test_the_gil_is_released(subject, lab):
    """Another Python thread runs while a long analysis is computing."""
    cfg = 'duration_s = 300\n'
    vl = armdyn.virtual_lab(cfg)
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)

    t = threading.Thread(target=count)
    t.start()
    try:
        before = len(ticks)
        armdyn.analyze(vl.subject, vl.static, [vl.dynamic])
        during = len(ticks) - before
    finally:
        done.set()
        t.join()
    assert during > 1000


def test_warnings_are_data_and_python_warnings(subject, lab):
    cfg = 'gaps = [{ marker = "TH1", start_frame = 50, frames = 5 }]\n'
    vl = armdyn.virtual_lab(cfg)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        r = armdyn.analyze(vl.subject, vl.static, [vl.dynamic])[0]
    got = [str(x.message) for x in w if issubclass(x.category, armdyn.ArmdynWarning)]
    assert got == r.warnings, got
    gap = [x for x in r.warning_records if x["kind"] == "gap-cubic-filled"]
    assert gap and gap[0]["markers"] == ["TH1"] and (gap[0]["frames"]["first"], gap[0]["frames"]["last"]) == (51, 55), gap
    assert gap[0]["message"] in r.trial_warnings
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        armdyn.analyze(vl.subject, vl.static, [vl.dynamic], warn=False)
    assert not [x for x in w if issubclass(x.category, armdyn.ArmdynWarning)]


def test_options_as_the_command_line(subject, lab, cli, tmp_path):
    subprocess.run(
        [str(cli), "analyze", "--subject", lab["subject"], "--static", lab["static"], lab["dynamic"], "--out", str(tmp_path),
         "--shoulder-sequence", "YXY", "--load-axes", "jcs"],
        check=True, capture_output=True,
    )
    header, values = read_csv(tmp_path / "dynamic.csv")
    r = armdyn.analyze(subject, lab["static"], lab["dynamic"], shoulder_sequence="YXY", load_axes="jcs")[0]
    assert r.column_names == header
    assert same(r.values.astype(np.float32), values.astype(np.float32))
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.analyze(subject, lab["static"], lab["dynamic"], load_axes="sideways")
    assert e.value.key == "load_axes"


def test_to_pandas_and_mapping(result):
    pd = pytest.importorskip("pandas")
    df = result.to_pandas()
    assert list(df.columns) == result.column_names
    assert np.array_equal(df.to_numpy(), result.values, equal_nan=True)
    assert result.to_pandas(index="time_s").index.name == "time_s"
    assert set(result) == set(result.column_names) and len(result) == len(result.column_names)
    assert np.shares_memory(result["r_elbow_moment_fe_Nm"], result.values)
    assert result["r_elbow_moment_fe_Nm"].flags.c_contiguous
    with pytest.raises(KeyError):
        result["nope"]


def test_errors_are_typed_with_attributes(subject, lab, tmp_path, cli):
    # A missing sensor channel.
    dyn = armdyn.read_c3d(lab["dynamic"])
    no_sensor = armdyn.TrialData(dyn.points, dyn.labels, dyn.point_rate, dyn.analogs, ["a", "b", "c", "d", "e", "f"], dyn.analog_layout_rate, name="bad")
    with pytest.raises(armdyn.SensorError) as e:
        armdyn.analyze(subject, lab["static"], no_sensor)
    assert e.value.file == "bad" and "channel 'Fx' not found" in str(e.value)
    # A cluster marker missing from the static trial: too few calibrated markers to track.
    st = armdyn.read_c3d(lab["static"])
    keep = [i for i, l in enumerate(st.labels) if l != "TH1"]
    bad_static = armdyn.TrialData(st.points[:, keep], [st.labels[i] for i in keep], st.point_rate, name="static.c3d")
    with pytest.raises(armdyn.KinematicsError) as e:
        armdyn.analyze(subject, bad_static, lab["dynamic"])
    assert e.value.file == lab["dynamic"] and "r thorax" in str(e.value)
    # A static trial that moves: the window's frames and the marker at fault.
    moving = st.points.copy()
    rel = st.labels.index("REL")
    moving[:, rel, 0] += 0.015 * np.sin(2 * np.pi * 3 * np.arange(len(moving)) / len(moving))
    with pytest.raises(armdyn.KinematicsError) as e:
        armdyn.analyze(subject, armdyn.TrialData(moving, st.labels, st.point_rate, name="static.c3d"), lab["dynamic"])
    first, last = e.value.frames
    assert e.value.marker == "REL" and e.value.key == "static" and last > first, vars(e.value)
    assert f"frames {first}–{last}" in str(e.value) and "not still" in str(e.value), str(e.value)
    # A file that is not there: the command line's line.
    missing = str(tmp_path / "missing.c3d")
    with pytest.raises(armdyn.FileError) as e:
        armdyn.analyze(subject, lab["static"], [missing])
    p = subprocess.run([str(cli), "analyze", "--subject", lab["subject"], "--static", lab["static"], missing, "--out", str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 1
    assert p.stderr.strip().endswith(str(e.value)), (p.stderr, str(e.value))
    assert e.value.file == missing
    # Two trials with one output name.
    with pytest.raises(armdyn.AnalysisError):
        armdyn.analyze(subject, lab["static"], [lab["dynamic"], str(tmp_path / "x" / "dynamic.c3d")])


def test_ktk_converters():
    ktk = pytest.importorskip("kineticstoolkit")
    vl = armdyn.virtual_lab()
    r = armdyn.analyze(vl.subject, vl.static, [vl.dynamic])[0]
    ts = r.to_timeseries()
    assert isinstance(ts, ktk.TimeSeries)
    assert np.array_equal(ts.data["r_shoulder_force_fe_N"], r["r_shoulder_force_fe_N"], equal_nan=True)
    d = vl.dynamic
    pts = ktk.TimeSeries(time=np.arange(d.frames) / d.rate)
    for i, l in enumerate(d.labels):
        pts.data[l] = np.c_[d.points[:, i], np.ones(d.frames)]
    an = ktk.TimeSeries(time=np.arange(d.analogs.shape[1]) / d.analog_rate)
    for i, l in enumerate(d.analog_labels):
        an.data[l] = d.analogs[i]
    back = armdyn.TrialData.from_timeseries(pts, an, name="dynamic.c3d")
    r2 = armdyn.analyze(vl.subject, vl.static, [back])[0]
    assert np.allclose(r2.values, r.values, equal_nan=True, rtol=1e-9, atol=1e-9)


def test_c3d_to_timeseries(lab):
    ktk = pytest.importorskip("kineticstoolkit")
    c = armdyn.read_c3d(lab["dynamic"])
    ts = c.to_timeseries()
    points, analogs = ts["Points"], ts["Analogs"]
    assert isinstance(points, ktk.TimeSeries) and list(points.data) == c.labels
    assert np.array_equal(points.data["RUA1"][:, :3], c.point("RUA1"), equal_nan=True)
    assert points.data["RUA1"].shape == (c.frames, 4)
    assert np.array_equal(analogs.data["Fx"], c.analog("Fx"))
    assert np.allclose(analogs.time[1] - analogs.time[0], 1 / c.analog_layout_rate)


def test_crop_and_static_frames_as_the_command_line(subject, lab, cli, tmp_path):
    subprocess.run(
        [str(cli), "analyze", "--subject", lab["subject"], "--static", lab["static"], lab["dynamic"], "--out", str(tmp_path),
         "--frames", "101:300", "--static-frames", "10:60"],
        check=True, capture_output=True,
    )
    header, values = read_csv(tmp_path / "dynamic.csv")
    r = armdyn.analyze(subject, lab["static"], lab["dynamic"], frames=(101, 300), static_frames=(10, 60))[0]
    assert r.frames == 200 and r.column_names == header
    assert same(r.values.astype(np.float32), values.astype(np.float32))
    assert r.summary["first_frame"] == 101 and r.summary["last_frame"] == 300
    with open(tmp_path / "dynamic.json") as f:
        assert r.summary == json.load(f)
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.analyze(subject, lab["static"], lab["dynamic"], frames=(300, 101))
    assert e.value.key == "frames"


def test_the_command_line_and_python_refuse_alike(subject, lab, cli, tmp_path):
    """The input rules live in the library's trial run: the command line and Python refuse the
    same inputs with the same message (a lowercase sequence, a duplicated marker label, a crop
    outside the file, an implausible body mass)."""

    def cli_error(*args, code=1):
        p = subprocess.run([str(cli), "analyze", *args, "--out", str(tmp_path / "out")], capture_output=True, text=True)
        assert p.returncode == code, p.stderr
        return p.stderr

    base = ["--subject", lab["subject"], "--static", lab["static"], lab["dynamic"]]
    # Lowercase means extrinsic axes in scipy: refused, not read as intrinsic Y-X-Y.
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.analyze(subject, lab["static"], lab["dynamic"], shoulder_sequence="yxy")
    message = "'yxy': write the axes in capitals (YXY), the intrinsic sequence about the moving axes; lowercase means extrinsic axes in other tools"
    assert e.value.key == "shoulder_sequence" and message in str(e.value), str(e.value)
    assert message in cli_error(*base, "--shoulder-sequence", "yxy", code=2)
    # Two markers labelled RUA1 in a trial: which one to track is a guess.
    dyn = armdyn.read_c3d(lab["dynamic"])
    i = dyn.labels.index("RUA1")
    labels = dyn.labels + ["RUA1"]
    points = np.concatenate([dyn.points, dyn.points[:, i : i + 1] + 0.01], axis=1)
    twice = str(tmp_path / "twice.c3d")
    armdyn.write_c3d(twice, points, labels, dyn.point_rate, analogs=dyn.analogs, analog_labels=dyn.analog_labels, analog_rate=dyn.analog_rate)
    memory = armdyn.TrialData(points, labels, dyn.point_rate, dyn.analogs, dyn.analog_labels, dyn.analog_layout_rate, name=twice)
    with pytest.raises(armdyn.MarkerError) as e:
        armdyn.analyze(subject, lab["static"], memory)
    err = cli_error("--subject", lab["subject"], "--static", lab["static"], twice)
    assert "RUA1" in str(e.value) and err.strip().endswith(str(e.value)), (err, str(e.value))
    # A crop that reaches past the trial's last frame.
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.analyze(subject, lab["static"], lab["dynamic"], frames=(500, 600))
    err = cli_error(*base, "--frames", "500:600")
    assert "reach outside the file's frames" in str(e.value) and err.strip().endswith(str(e.value)), (err, str(e.value))
    # A body mass in grams.
    text = open(lab["subject"]).read()
    heavy = tmp_path / "heavy.toml"
    heavy.write_text(re.sub(r"mass_kg = [0-9.]+", "mass_kg = 2000.0", text, count=1))
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.Subject.from_file(str(heavy))
    err = cli_error("--subject", str(heavy), "--static", lab["static"], lab["dynamic"])
    assert e.value.key == "mass_kg" and err.strip().endswith(str(e.value)), (err, str(e.value))


def test_an_error_is_the_same_line_from_the_command_line_and_python(subject, lab, cli, tmp_path):
    """Both print the library's one `armdyn::Error`: the command line's whole stderr line is
    `armdyn: error: ` and the exception's message, and the exception's class and attributes
    come from the same error's kind and location (a C3D byte offset and parameter, a TRC line,
    a subject file's key)."""

    def cli_line(*args):
        p = subprocess.run([str(cli), *args], capture_output=True, text=True)
        assert p.returncode == 1, p.stderr
        return p.stderr.strip()

    # A C3D parameter record that runs past its block.
    bad = DATA / "c3d-org-samples" / "sample18" / "bad_parameter_section.c3d"
    if bad.is_file():
        with pytest.raises(armdyn.C3dError) as e:
            armdyn.read_c3d(str(bad))
        assert cli_line("c3d", str(bad)) == f"armdyn: error: {e.value}"
        assert (e.value.file, e.value.offset, e.value.parameter) == (str(bad), 5564, "EVENT:LABELS")
    # A TRC value that is not a number, as a trial.
    trc = tmp_path / "bad.trc"
    trc.write_text(
        "PathFileType\t4\t(X/Y/Z)\tbad.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
        "100\t100\t2\t1\tmm\nFrame#\tTime\tRAC\t\t\nx\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\n2\t0.01\t1\tabc\t3\n"
    )
    with pytest.raises(armdyn.MarkerError) as e:
        armdyn.analyze(subject, lab["static"], str(trc))
    assert cli_line("c3d", str(trc)) == f"armdyn: error: {e.value}"
    assert (e.value.file, e.value.line) == (str(trc), 7)
    # A subject file without its stature.
    text = open(lab["subject"]).read()
    short = tmp_path / "short.toml"
    short.write_text(re.sub(r"(?m)^height_m = .*$", "", text, count=1))
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.Subject.from_file(str(short))
    err = cli_line("analyze", "--subject", str(short), "--static", lab["static"], lab["dynamic"], "--out", str(tmp_path / "out"))
    assert err == f"armdyn: error: {e.value}" and "height_m" in err, err
    assert e.value.file == str(short) and e.value.key


def test_uncertainty_draws_of_the_subject_file_are_not_ignored(lab, tmp_path):
    """`[uncertainty] draws` in the subject file makes the bands, as `armdyn analyze` does
    (Python used to ignore the key)."""
    text = open(lab["subject"]).read()
    path = tmp_path / "subject.toml"
    path.write_text(text + "\n[uncertainty]\ndraws = 3\nseed = 5\n")
    r = armdyn.analyze(armdyn.Subject.from_file(str(path)), lab["static"], lab["dynamic"])[0]
    assert r.uncertainty is not None and r.uncertainty["draws"] == 3 and r.uncertainty["seed"] == 5
    plain = armdyn.analyze(armdyn.Subject.from_file(lab["subject"]), lab["static"], lab["dynamic"])[0]
    assert plain.uncertainty is None
