#!/usr/bin/env python3
"""Independent joint angles of the Theia3D example (C3DRotationExample.c3d) from its ROTATION
poses, read by ezc3d (dev only; the CLI test crates/cli/tests/it/poses.rs reads the output).

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install ezc3d==1.7.2 numpy
    /tmp/venv/bin/python crates/armdyn/dev/theia_poses/angles.py \
        ../shared/data/ezc3d-testfiles/C3DRotationExample.c3d > crates/armdyn/dev/theia_poses/angles.json

Written from the conventions alone (docs/conventions.md §2.1), not from armdyn's code:
- a Theia3D/Visual3D pose R (local -> lab, columns X right, Y anterior, Z distal -> proximal)
  has the ISB axes [Y, Z, X] for a right segment and [Y, Z, -X] for a left one (its lateral
  axis is the subject's left); the reflection armdyn applies to a left arm cancels in the
  relative rotation R_p^T R_d, so it is not needed here;
- joint angles are R_p^T R_d decomposed, for the Cardan sequences of armdyn's defaults,
  shoulder, elbow, wrist ZXY: R = Rz(fe) Rx(aa) Ry(rot), hence aa = asin(R[2,1]),
  fe = atan2(-R[0,1], R[1,1]), rot = atan2(-R[2,0], R[2,2]); sternoclavicular YXZ:
  R = Ry(a) Rx(b) Rz(c), hence b = asin(-R[1,2]), a = atan2(R[0,2], R[2,2]),
  c = atan2(R[1,0], R[1,1]) (a -> rot, b -> aa, c -> fe);
- no filter (armdyn is run with lowpass_hz = 0 for the comparison); frames without a pose
  are null.
Also written: the median distances between consecutive origins (the segment lengths), and
the frames where the left upper arm's pose turns by more than 30 degrees from one frame to
the next (artefacts of the input itself: the spikes the analysis must name).
"""
import json
import sys

import ezc3d
import numpy as np


def cardan_zxy(r):
    return {
        "fe": np.degrees(np.arctan2(-r[0, 1], r[1, 1])),
        "aa": np.degrees(np.arcsin(np.clip(r[2, 1], -1, 1))),
        "rot": np.degrees(np.arctan2(-r[2, 0], r[2, 2])),
    }


def cardan_yxz(r):
    return {
        "rot": np.degrees(np.arctan2(r[0, 2], r[2, 2])),
        "aa": np.degrees(np.arcsin(np.clip(-r[1, 2], -1, 1))),
        "fe": np.degrees(np.arctan2(r[1, 0], r[1, 1])),
    }


def main(path):
    c = ezc3d.c3d(path)
    labels = [s.strip() for s in c["parameters"]["ROTATION"]["LABELS"]["value"]]
    rot = c["data"]["rotations"]  # 4, 4, signals, frames
    n = rot.shape[3]

    def pose(label, k):
        m = rot[:, :, labels.index(label), k]
        return None if np.isnan(m).any() else m

    def isb(m, side):
        x, y, z = m[:3, 0], m[:3, 1], m[:3, 2]
        lateral = x if side == "r" else -x
        return np.column_stack([y, z, lateral])

    out = {"file": "ezc3d-testfiles/C3DRotationExample.c3d", "frames": n, "angles": {}, "lengths_m": {}}
    chains = {
        "sc": ("torso", "clavicle", cardan_yxz),
        "shoulder": ("torso", "uarm", cardan_zxy),
        "elbow": ("uarm", "larm", cardan_zxy),
        "wrist": ("larm", "hand", cardan_zxy),
    }
    for side in ["r", "l"]:
        name = lambda s: "torso_4X4" if s == "torso" else f"{side}_{s}_4X4"
        for joint, (p, d, dec) in chains.items():
            cols = {"fe": [], "aa": [], "rot": []}
            for k in range(n):
                mp, md = pose(name(p), k), pose(name(d), k)
                if mp is None or md is None:
                    for v in cols.values():
                        v.append(None)
                    continue
                a = dec(isb(mp, side).T @ isb(md, side))
                for key in cols:
                    cols[key].append(round(float(a[key]), 9))
            for key, v in cols.items():
                out["angles"][f"{side}_{joint}_angle_{key}_deg"] = v
        for seg, (p, d) in {"upper_arm": ("uarm", "larm"), "forearm": ("larm", "hand")}.items():
            ls = []
            for k in range(n):
                mp, md = pose(name(p), k), pose(name(d), k)
                if mp is not None and md is not None:
                    ls.append(np.linalg.norm(md[:3, 3] - mp[:3, 3]) / 1000.0)
            out["lengths_m"][f"{side}_{seg}"] = float(np.median(ls))
    jumps = []
    for k in range(n - 1):
        a, b = pose("l_uarm_4X4", k), pose("l_uarm_4X4", k + 1)
        if a is None or b is None:
            continue
        r = a[:3, :3].T @ b[:3, :3]
        deg = np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))
        if deg > 30:
            jumps.append({"frame_0based": k, "deg": round(float(deg), 2)})
    out["l_upper_arm_jumps_over_30_deg"] = jumps
    json.dump(out, sys.stdout, separators=(",", ":"))
    print()


if __name__ == "__main__":
    main(sys.argv[1])
