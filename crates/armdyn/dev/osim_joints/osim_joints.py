#!/usr/bin/env python3
"""OpenSim 4.6's forward kinematics of joints.osim (a BallJoint, a FreeJoint and a
UniversalJoint below offset frames with non-zero orientations) for armdyn's
tests/it/osim.rs, which read fk.json without Python.

Run with OpenSim 4.6 from PyPI (not part of CI):

    python3 -m venv /tmp/osim && /tmp/osim/bin/pip install opensim numpy
    /tmp/osim/bin/python crates/armdyn/dev/osim_joints/osim_joints.py

fk.json: opensim_version, coordinates {name: motion type (1 rotational, 2 translational)} in the
model's order, samples [{coordinates {name: value (rad or m)}, bodies {body: {rotation [[row0],
[row1], [row2]], origin [x, y, z]}}}] (each body's frame in ground: p_ground = rotation .
p_body + origin); sample 0 is the default pose, then seeded uniform values in [-2, 2] rad
(rotations) and [-0.3, 0.3] m (translations).
"""
import json
import os

import numpy as np
import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
osim.Logger.setLevelString("warn")
m = osim.Model(os.path.join(HERE, "joints.osim"))
s = m.initSystem()
cs = m.getCoordinateSet()
coords = {cs.get(i).getName(): int(cs.get(i).getMotionType()) for i in range(cs.getSize())}
rng = np.random.default_rng(20261224)
samples = []
for k in range(8):
    values = {}
    for name, mt in coords.items():
        v = 0.0 if k == 0 else float(rng.uniform(-2, 2) if mt == 1 else rng.uniform(-0.3, 0.3))
        cs.get(name).setValue(s, v, False)
        values[name] = v
    m.realizePosition(s)
    bodies = {}
    for i in range(m.getBodySet().getSize()):
        b = m.getBodySet().get(i)
        X = b.getTransformInGround(s)
        bodies[b.getName()] = {
            "rotation": [[X.R().get(r, c) for c in range(3)] for r in range(3)],
            "origin": [X.p()[r] for r in range(3)],
        }
    samples.append({"coordinates": values, "bodies": bodies})
with open(os.path.join(HERE, "fk.json"), "w") as f:
    json.dump({"generator": "crates/armdyn/dev/osim_joints/osim_joints.py",
               "opensim_version": osim.GetVersion(), "coordinates": coords,
               "samples": samples}, f, indent=1)
    f.write("\n")
