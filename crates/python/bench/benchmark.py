"""armdyn's Python benchmarks (a script, not a timed test): run ``python bench/benchmark.py``
in a virtualenv where armdyn (and, for the first figure, ezc3d) is installed.

1. ``armdyn.read_c3d`` against ezc3d's Python reader on one ~100 MB float C3D (60 markers x
   78 125 frames at 200 Hz, 16 analog channels at 1000 Hz, 1.3 % of samples missing), best
   of ``--repeats`` runs each, in one process.
2. ``armdyn.analyze`` on a 100 000-frame in-memory virtual-lab trial (numpy in, numpy out)
   against the Rust in-memory analysis of the same trial timed inside the extension (the
   calls of ``crates/armdyn/benches/analyze.rs``: ``calibrate_subject`` on
   ``StaticTrial::data`` + ``analyze_data``), runs alternating, best of ``--repeats`` each. The Python call includes
   the calibration, the analysis, the table of every column as numpy arrays, the JSON
   summary and the result objects; the conversion of numpy arrays into armdyn's layout
   happens when the ``TrialData`` is made and is timed on its own.

Set ``RAYON_NUM_THREADS=1`` for the one-core figures of the Rust benchmarks.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings

import numpy as np

import armdyn

# The 100 000-frame trial of crates/armdyn/benches/analyze.rs.
ANALYZE_CONFIG = """duration_s = {duration}
marker_noise_mm = 0.3
[shoulder]
fe = {{ kind = "sine", offset_deg = 75, amplitude_deg = 75, period_s = 4, phase_deg = -90 }}
[elbow]
fe = {{ kind = "sine", offset_deg = 45, amplitude_deg = 30, period_s = 3 }}
"""


def best(repeats, f):
    t_best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        t_best = min(t_best, time.perf_counter() - t0)
    return t_best, out


def make_c3d(path, frames=78_125, markers=60, channels=16):
    f = np.arange(frames)
    t = f / 200.0
    pts = np.empty((frames, markers, 3))
    for i in range(markers):
        pts[:, i, 0] = (100.0 * i + np.sin(t)) / 1000
        pts[:, i, 1] = 50.0 * np.cos(t) / 1000
        pts[:, i, 2] = (1000.0 + t) / 1000
        pts[(f * 7 + i) % 97 == 0, i, :] = np.nan
    s = np.arange(frames * 5)
    an = np.stack([(c * s) * 1e-3 for c in range(channels)])
    armdyn.write_c3d(
        path,
        pts,
        [f"M{i:02}" for i in range(markers)],
        200.0,
        an,
        [f"A{c:02}" for c in range(channels)],
        ["V"] * channels,
        1000.0,
        units="mm",
    )


def bench_read(repeats):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "bench.c3d")
        make_c3d(path)
        size = os.path.getsize(path)
        t_armdyn, c = best(repeats, lambda: armdyn.read_c3d(path, warn=False))
        print(f"C3D file: {size / 1e6:.1f} MB, {c.frames} frames x {len(c.labels)} markers, {len(c.analog_labels)} analog channels")
        print(f"armdyn.read_c3d: {t_armdyn:.3f} s = {size / t_armdyn / 1e6:.0f} MB/s")
        try:
            import ezc3d
        except ImportError:
            print("ezc3d not installed: pip install ezc3d")
            return
        t_ezc3d, e = best(repeats, lambda: ezc3d.c3d(path))
        print(f"ezc3d.c3d:       {t_ezc3d:.3f} s = {size / t_ezc3d / 1e6:.0f} MB/s")
        print(f"armdyn / ezc3d speed: {t_ezc3d / t_armdyn:.1f}x")
        ep = e["data"]["points"][:3] / 1000  # (3, markers, frames), mm
        mine = np.transpose(c.points, (2, 1, 0))
        assert np.allclose(np.nan_to_num(mine), np.nan_to_num(ep), atol=1e-9), "readers disagree"


def bench_analyze(repeats, frames):
    """Rust and Python runs alternate (so a change of the machine's load hits both), best of
    ``repeats`` each; neither times the freeing of the previous result."""
    cfg = ANALYZE_CONFIG.format(duration=(frames - 1) / 100.0)
    rust = armdyn._armdyn.RustBench(cfg)
    lab = armdyn.virtual_lab(cfg)
    n = rust.frames
    t_rust = t_py = float("inf")
    r = None
    for _ in range(repeats):
        t_rust = min(t_rust, rust.run())
        r = None
        t0 = time.perf_counter()
        r = armdyn.analyze(lab.subject, lab.static, [lab.dynamic], warn=False)[0]
        t_py = min(t_py, time.perf_counter() - t0)
    assert r.frames == n
    d = lab.dynamic
    t_data, _ = best(repeats, lambda: armdyn.TrialData(d.points, d.labels, d.rate, d.analogs, d.analog_labels, d.analog_rate, name="dynamic"))
    print(f"armdyn.TrialData from numpy ({d.points.shape[1]} markers, {d.analogs.shape[0]} analog channels x {d.analogs.shape[1]} samples): {t_data:.3f} s")
    print(f"analyze in memory, {n} frames: Rust {t_rust:.3f} s ({n / t_rust / 1e3:.0f} k frames/s), "
          f"Python {t_py:.3f} s ({n / t_py / 1e3:.0f} k frames/s): Python / Rust = {t_py / t_rust:.3f}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--frames", type=int, default=100_000)
    p.add_argument("--only", choices=["read", "analyze"])
    a = p.parse_args()
    threads = os.environ.get("RAYON_NUM_THREADS", "default (all cores)")
    print(f"armdyn {armdyn.__version__}, rayon threads: {threads}")
    warnings.simplefilter("ignore", armdyn.ArmdynWarning)
    if a.only in (None, "read"):
        bench_read(a.repeats)
    if a.only in (None, "analyze"):
        bench_analyze(a.repeats, a.frames)


if __name__ == "__main__":
    main()
