"""`armdyn.read_c3d` against the ezc3d/py-c3d oracle of every file in ../shared/data, and
against ezc3d itself where ezc3d reads the file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import armdyn
from conftest import DATA, REFERENCE

JSONS = sorted(REFERENCE.rglob("*.json")) if REFERENCE.is_dir() else []
need_data = pytest.mark.skipif(not JSONS, reason="../shared/reference/c3d not found")


def close(a, b, extra=0.0):
    """The oracle README's tolerance: |a - b| <= 1e-5 max(|a|, |b|) + 1e-6 (+ integer scale)."""
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= 1e-5 * max(abs(a), abs(b)) + 1e-6 + extra


def compare(c: armdyn.C3d, r: dict) -> list:
    diffs = []
    rp = r.get("points")
    if isinstance(rp, dict):
        if rp["count"] != len(c.labels):
            diffs.append(f"point count {len(c.labels)} != {rp['count']}")
        if rp["labels"] != c.labels[: rp.get("labels_available", len(c.labels))]:
            diffs.append("point labels")
        if rp["frame_count"] != c.frames:
            diffs.append(f"frames {c.frames} != {rp['frame_count']}")
        if not close(rp["rate"], c.point_rate):
            diffs.append(f"rate {c.point_rate} != {rp['rate']}")
        scale = rp.get("scale_used") or 1.0
        extra = 1e-3 * abs(scale) if scale > 0 else 0.0
        stored = c.points / (c.to_metres or 1.0)
        for i, m in enumerate(rp.get("markers", [])):
            x = stored[:, i, :]
            # The oracle's valid frames: residual >= 0; some of them may hold NaN coordinates.
            stored_valid = c.residuals[:, i] >= 0
            if int(stored_valid.sum()) != m["valid_frames"]:
                diffs.append(f"{m['label']}: {int(stored_valid.sum())} valid frames != {m['valid_frames']}")
                continue
            valid = stored_valid & np.isfinite(x).all(axis=1)
            if int(valid.sum()) != m["valid_frames"] - m.get("valid_but_nonfinite_frames", 0):
                diffs.append(f"{m['label']}: {int(valid.sum())} finite frames")
                continue
            if not valid.any():
                continue
            v = x[valid]
            for what, mine in (("mean", v.mean(axis=0)), ("min", v.min(axis=0)), ("max", v.max(axis=0))):
                if m.get(what) is None:
                    continue
                if not all(close(a, b, extra) for a, b in zip(mine, m[what])):
                    diffs.append(f"{m['label']} {what}: {list(mine)} != {m[what]}")
            for key in ("first_valid", "middle", "last"):
                s = m.get(key)
                if not s or s.get("xyz") is None:
                    continue
                got = stored[s["frame"], i, :]
                if not all(close(a, b, extra) for a, b in zip(got, s["xyz"])):
                    diffs.append(f"{m['label']} {key} frame {s['frame']}: {list(got)} != {s['xyz']}")
    ra = r.get("analogs")
    if isinstance(ra, dict):
        if ra["count"] != len(c.analog_labels):
            diffs.append(f"analog count {len(c.analog_labels)} != {ra['count']}")
        elif ra["labels"] != c.analog_labels[: ra.get("labels_available", len(c.analog_labels))]:
            diffs.append("analog labels")
        if ra.get("samples_per_channel") is not None and ra["count"] and ra["samples_per_channel"] != c.analogs.shape[1]:
            diffs.append(f"analog samples {c.analogs.shape[1]} != {ra['samples_per_channel']}")
        for i, ch in enumerate(ra.get("channels", [])):
            if i >= c.analogs.shape[0]:
                break
            a = c.analogs[i]
            for what, mine in (("mean", a.mean() if a.size else None), ("min", a.min() if a.size else None), ("max", a.max() if a.size else None)):
                if ch.get(what) is not None and not close(float(mine), ch[what]):
                    diffs.append(f"analog {ch['label']} {what}: {mine} != {ch[what]}")
            first = ch.get("first") or []
            if not all(close(float(x), y) for x, y in zip(a[: len(first)], first)):
                diffs.append(f"analog {ch['label']} first samples")
    return diffs


@need_data
def test_every_file_reads_as_the_oracle_says():
    """64 files: readable ones match the oracle's points and analogs, expected errors raise
    C3dError naming the file (never crash), lenient-only files fail cleanly or recover."""
    assert len(JSONS) == 64
    failures, ok, failed, recovered = [], 0, 0, 0
    for j in JSONS:
        r = json.loads(j.read_text())
        path = DATA / r["file"]
        try:
            c = armdyn.read_c3d(path)
        except armdyn.ArmdynError as e:
            assert path.name in str(e), str(e)
            assert e.file is not None and path.name in e.file
            if "expect_error" in r or "lenient_read_only" in r:
                failed += 1
            else:
                failures.append(f"{r['file']}: {e}")
            continue
        if "expect_error" in r:
            if r["file"].endswith("mocap36.c3d"):  # allowed recovery (parameters by offsets)
                assert len(c.labels) == 36 and c.frames == 1380
                recovered += 1
            else:
                failures.append(f"{r['file']}: should fail")
            continue
        d = compare(c, r)
        if d:
            failures.append(f"{r['file']}: " + "; ".join(d[:5]))
        elif "lenient_read_only" in r:
            recovered += 1
        else:
            ok += 1
    assert not failures, "\n".join(failures)
    assert ok >= 55, (ok, recovered, failed)


DISAGREE = {}


def ezc3d_readable():
    """Files ezc3d reads in strict mode, with what the oracle records as ezc3d's own
    deviations from the standard there (its residual decoding, unsigned offsets)."""
    out = []
    for j in JSONS:
        r = json.loads(j.read_text())
        att = r.get("library_attempts", {}).get("ezc3d", {})
        if att.get("ok") and "expect_error" not in r and "lenient_read_only" not in r:
            out.append(r["file"])
            DISAGREE[r["file"]] = set((r.get("disagreements") or {}).keys())
    return out


@need_data
@pytest.mark.parametrize("rel", ezc3d_readable() or ["none"])
def test_agrees_with_ezc3d(rel):
    """Points (in the file's units; ezc3d's NaN where invalid) and analog samples equal
    ezc3d's, for every file ezc3d reads in strict mode."""
    ezc3d = pytest.importorskip("ezc3d")
    path = DATA / rel
    e = ezc3d.c3d(str(path))
    c = armdyn.read_c3d(path)
    ea = e["data"]["analogs"]  # (1, channels, samples)
    if ea.shape[1] != len(c.analog_labels):
        # sample28/type1.C3D: no ANALOG:RATE, so ezc3d drops the 6 analog words of each
        # frame and misreads the frames (the oracle's README: "ezc3d then reports 0 analog
        # channels. The analog rate must come from the header").
        pytest.skip(f"ezc3d sees {ea.shape[1]} analog channels, the header {len(c.analog_labels)}")
    ep = e["data"]["points"][:3]  # (3, markers, frames), file units
    mine = np.transpose(c.points / (c.to_metres or 1.0), (2, 1, 0))
    assert mine.shape == ep.shape
    valid = np.isfinite(mine) & np.isfinite(ep)
    known = DISAGREE.get(rel, set())
    if mine.size and not any(k.startswith("points") for k in known):
        assert (np.isfinite(mine) == np.isfinite(ep)).mean() > 0.99
    scale = abs(c.point_scale)
    tol = 1e-6 + (1e-3 * scale if c.point_scale > 0 else 0.0)
    assert np.allclose(mine[valid], ep[valid], rtol=1e-5, atol=tol)
    if ea.size and c.analogs.size and "analogs" not in known:
        assert ea.shape[1:] == c.analogs.shape
        assert np.allclose(c.analogs, ea[0], rtol=1e-5, atol=1e-6)
    assert [l.strip() for l in e["parameters"]["POINT"]["LABELS"]["value"][: len(c.labels)]] == [l.strip() for l in c.labels]


@need_data
def test_layout_is_time_first_and_zero_copy():
    c = armdyn.read_c3d(DATA / "pyomeca" / "markers_analogs.c3d")
    assert c.points.shape == (c.frames, len(c.labels), 3)
    assert c.residuals.shape == (c.frames, len(c.labels))
    assert c.analogs.shape == (len(c.analog_labels), c.analogs.shape[1])
    # The reader's buffers, not copies: points are a strided view (markers, 3, frames) storage.
    assert not c.points.flags.owndata and c.points.base is not None
    assert c.points.strides == (8, 3 * 8 * c.frames, 8 * c.frames)
    assert c.analogs.flags.c_contiguous and not c.analogs.flags.owndata
    assert np.shares_memory(c.point("gauche_ext"), c.points)
    assert c.point_units == "mm" and c.to_metres == 0.001
    assert math.isclose(np.nanmax(np.abs(c.points)), np.nanmax(np.abs(c.points)))
    assert c.parameters["POINT"]["USED"] == len(c.labels)
    assert c.parameters["SUBJECTS"]["NAMES"] == ["boite", "Daphnee"]
    assert np.array_equal(c.parameters["TRIAL"]["ACTUAL_START_FIELD"], [1, 0])
    assert np.allclose(c.time[:3], [0, 0.01, 0.02])


@need_data
def test_force_platforms_events_and_warnings():
    c = armdyn.read_c3d(DATA / "c3d-org-samples" / "sample01" / "Eb015pr.c3d")
    assert len(c.force_platforms) == 2
    fp = c.force_platforms[0]
    assert fp["type"] == 2 and fp["corners"].shape == (4, 3)
    assert fp["force"].shape == (c.analogs.shape[1], 3)
    assert [e["label"] for e in c.events][:3] == ["RIC", "RHS", "RTO"]
    assert math.isclose(c.events[1]["time"], 5.40, abs_tol=0.01)
    assert c.analog_units[:2] == ["nt", "nt"] or c.analog_units[0].strip().lower() == "nt"


@need_data
def test_errors_carry_file_and_offset():
    with pytest.raises(armdyn.C3dError) as e:
        armdyn.read_c3d(DATA / "btkdata-others" / "Empty.c3d")
    assert e.value.offset == 0 and e.value.file.endswith("Empty.c3d")
    assert str(e.value).startswith(str(DATA / "btkdata-others" / "Empty.c3d"))
    with pytest.raises(armdyn.FileError) as e:
        armdyn.read_c3d(DATA / "no-such-file.c3d")
    assert isinstance(e.value, OSError) and e.value.file.endswith("no-such-file.c3d")
    # Strict mode refuses what the lenient reader warns about.
    lenient = armdyn.read_c3d(DATA / "c3d-org-samples" / "sample28" / "type1.C3D")
    assert lenient.warnings
    with pytest.raises(armdyn.C3dError) as e:
        armdyn.read_c3d(DATA / "c3d-org-samples" / "sample28" / "type1.C3D", strict=True)
    assert "strict mode" in str(e.value)


def test_warnings_are_python_warnings_too(tmp_path):
    import warnings

    p = tmp_path / "t.c3d"
    armdyn.write_c3d(p, np.zeros((10, 1, 3)), ["A"], 100.0)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        c = armdyn.read_c3d(p)
    assert [str(x.message) for x in w if issubclass(x.category, armdyn.ArmdynWarning)] == [f"{c.path}: {m}" for m in c.warnings]


def test_write_read_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(50, 2, 3))
    pts[7, 1] = np.nan
    an = rng.normal(size=(3, 500))
    p = tmp_path / "rt.c3d"
    armdyn.write_c3d(p, pts, ["A", "B"], 100.0, an, ["x", "y", "z"], ["V"] * 3, 1000.0, units="m", events=[("Go", 0.1)])
    c = armdyn.read_c3d(p, strict=True)
    assert c.labels == ["A", "B"] and c.point_rate == 100.0
    assert np.allclose(c.points, pts.astype(np.float32), equal_nan=True)
    assert np.isnan(c.points[7, 1]).all() and c.residuals[7, 1] == -1
    assert np.allclose(c.analogs, an.astype(np.float32))
    assert c.events[0]["label"] == "Go"


def test_a_fifo_is_refused_not_waited_on(tmp_path):
    """A FIFO is refused by the reader before it is opened (opening it would block until a
    writer appears); a regular file at the same path reads. Run in a subprocess with a
    timeout, so that a regression fails instead of hanging the test run."""
    import os
    import subprocess
    import sys

    fifo = tmp_path / "trial.c3d"
    os.mkfifo(fifo)
    code = (
        "import sys, armdyn\n"
        "try:\n"
        "    armdyn.read_c3d(sys.argv[1])\n"
        "except armdyn.FileError as e:\n"
        "    print(type(e).__name__, e.file, '|', e)\n"
    )
    r = subprocess.run([sys.executable, "-c", code, str(fifo)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"FileError {fifo} |"), r.stdout
    assert "the C3D file is a FIFO (named pipe), not a regular file" in r.stdout
    fifo.unlink()
    armdyn.write_c3d(fifo, np.zeros((10, 1, 3)), ["A"], 100.0)
    assert armdyn.read_c3d(fifo).labels == ["A"]


def test_an_unknown_units_argument_names_the_argument(tmp_path):
    """`units=` names itself and the units allowed, not an internal Rust API."""
    p = tmp_path / "t.c3d"
    armdyn.write_c3d(p, np.zeros((10, 1, 3)), ["A"], 100.0)
    with pytest.raises(armdyn.ConfigError) as e:
        armdyn.read_c3d(p, units="furlong")
    assert str(e.value) == "units: unknown unit 'furlong' (mm, cm or m)"
    assert e.value.key == "units" and "ReadOptions" not in str(e.value)
    with pytest.raises(armdyn.ConfigError, match=r"^units: unknown unit 'furlong' \(mm, cm or m\)$"):
        armdyn.write_c3d(p, np.zeros((10, 1, 3)), ["A"], 100.0, units="furlong")
    assert armdyn.read_c3d(p, units="cm").labels == ["A"]


def test_an_absurd_rate_is_refused(tmp_path):
    """rate=1e300 had stored infinity as the frame rate; the writer refuses it with the value
    and the range, and the highest rate accepted writes."""
    p = tmp_path / "t.c3d"
    with pytest.raises(armdyn.C3dError, match=r"point rate 1e300 Hz is not a frame rate \(more than 0 and at most 1e6 Hz\)"):
        armdyn.write_c3d(p, np.zeros((10, 1, 3)), ["A"], 1e300)
    assert not p.exists()
    armdyn.write_c3d(p, np.zeros((10, 1, 3)), ["A"], 1e6)
    assert armdyn.read_c3d(p).point_rate == 1e6


_HUGE = r"""
import resource, sys
import numpy as np
import armdyn
# 1.5 GB of address space: the 10^8-frame copy (2.4 GB) cannot be had.
limit = 1500 * 1024 * 1024
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
points = np.broadcast_to(np.zeros(3), (100_000_000, 1, 3))  # no memory of its own
for name, call in [
    ("write_c3d", lambda: armdyn.write_c3d(sys.argv[1], points, ["A"], 100.0)),
    ("TrialData", lambda: armdyn.TrialData(points, ["A"], 100.0)),
]:
    try:
        call()
        print(name, "no error")
    except MemoryError as e:
        print(name, "MemoryError", e)
# The interpreter is still running and can work.
armdyn.write_c3d(sys.argv[1], np.zeros((10, 1, 3)), ["A"], 100.0)
print("ok", armdyn.read_c3d(sys.argv[1]).labels)
"""


def test_an_array_too_large_for_the_memory_raises_memory_error(tmp_path):
    """10^8 frames given to write_c3d or TrialData, with the address space limited to
    1.5 GB: a MemoryError (the allocator had aborted the interpreter, SIGABRT, "memory
    allocation of 2400000000 bytes failed"), and the interpreter keeps working."""
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-c", _HUGE, str(tmp_path / "t.c3d")], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, (r.returncode, r.stdout, r.stderr)
    lines = r.stdout.splitlines()
    assert lines[0].startswith("write_c3d MemoryError points: 100000000 frames × 1 markers: cannot allocate 2.2 GiB"), r.stdout
    assert lines[1].startswith("TrialData MemoryError TrialData: 100000000 frames × 1 markers"), r.stdout
    assert lines[2] == "ok ['A']", r.stdout
