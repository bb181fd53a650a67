#!/usr/bin/env python3
"""Golden output of the ROTATION group of C3DRotationExample.c3d (Theia3D), read by ezc3d
(dev only; the Rust tests read the output, not Python).

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install ezc3d==1.7.2 numpy
    /tmp/venv/bin/python crates/c3d/dev/verify_rotations.py \
        ../shared/data/ezc3d-testfiles/C3DRotationExample.c3d > crates/c3d/dev/verify_rotations.json

ezc3d returns data["rotations"] as a 4×4×signals×frames array, NaN where a frame has no pose,
in the file's units (POINT:UNITS, mm here). Written here, per signal: the label, the number
of frames with a pose, the sum and the sum of squares of each of the 12 upper entries over
those frames (row-major r00 r01 r02 t0 r10 … t2), and every entry of every 17th frame (0-based
frames 0, 17, …, 340 − 1 clipped), NaN written as null. The Rust test
(crates/c3d/tests/it/rotations.rs) compares samples exactly (ezc3d widens the stored f32 to
double, as armdyn-c3d does) and the sums to 1e-12 relative (summation order).
"""
import json
import sys

import ezc3d
import numpy as np


def main(path):
    c = ezc3d.c3d(path)
    p = c["parameters"]["ROTATION"]
    labels = [s.strip() for s in p["LABELS"]["value"]]
    rot = c["data"]["rotations"]  # 4, 4, signals, frames
    frames = rot.shape[3]
    picked = sorted(set(list(range(0, frames, 17)) + [frames - 1]))
    out = {
        "file": "ezc3d-testfiles/C3DRotationExample.c3d",
        "reader": "ezc3d " + getattr(ezc3d, "__version__", "?"),
        "rate_hz": float(p["RATE"]["value"][0]),
        "frames": int(frames),
        "units": c["parameters"]["POINT"]["UNITS"]["value"][0],
        "picked_frames": picked,
        "signals": [],
    }
    for i, label in enumerate(labels):
        m = rot[:3, :, i, :]  # 3, 4, frames: row-major entries r00 r01 r02 t0 …
        flat = m.reshape(12, frames)
        valid = ~np.isnan(flat).any(axis=0)
        v = flat[:, valid]
        samples = [
            [None if np.isnan(x) else float(x) for x in flat[:, k]] for k in picked
        ]
        out["signals"].append(
            {
                "label": label,
                "valid_frames": int(valid.sum()),
                "invalid": [int(k) for k in np.where(~valid)[0]],
                "sum": [float(x) for x in v.sum(axis=1)],
                "sum_sq": [float(x) for x in (v * v).sum(axis=1)],
                "samples": samples,
            }
        )
    json.dump(out, sys.stdout, separators=(",", ":"))
    print()


if __name__ == "__main__":
    main(sys.argv[1])
