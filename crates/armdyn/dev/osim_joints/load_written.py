#!/usr/bin/env python3
"""Checks that OpenSim 4.6 loads the .osim files armdyn writes (`OsimModel::to_xml`) and that
its forward kinematics of them is the goldens' (not part of CI).

    ARMDYN_OSIM_WRITTEN=/tmp/written cargo test -p armdyn --test it osim::written
    /tmp/osim/bin/python crates/armdyn/dev/osim_joints/load_written.py /tmp/written

(`written_models_read_back_the_same` writes arm26.osim, conventions.osim and b.osim, the
models read from shared data, dev/opensim_ik/conventions and dev/osim_joints, written back.)
Prints, per model, the largest difference of body origins, rotation entries and marker
positions from the fk.json recorded on the original model. Last run (OpenSim
4.6-2026-06-22-85aaf64): 0.0 for all three.
"""
import json
import os
import sys

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
DEV = os.path.dirname(HERE)
CASES = [("arm26", os.path.join(DEV, "opensim_ik", "arm26", "fk.json")),
         ("conventions", os.path.join(DEV, "opensim_ik", "conventions", "fk.json")),
         ("b", os.path.join(HERE, "fk.json"))]

osim.Logger.setLevelString("warn")
written = sys.argv[1]
for case, fk in CASES:
    path = os.path.join(written, case + ".osim")
    if not os.path.isfile(path):
        print(case, "not written (skipped)")
        continue
    m = osim.Model(path)
    s = m.initSystem()
    worst = 0.0
    for smp in json.load(open(fk))["samples"]:
        for name, v in smp["coordinates"].items():
            m.getCoordinateSet().get(name).setValue(s, v, False)
        m.realizePosition(s)
        for mk, p in smp.get("markers_in_ground", {}).items():
            q = m.getMarkerSet().get(mk).getLocationInGround(s)
            worst = max(worst, max(abs(q[i] - p[i]) for i in range(3)))
        for b, t in smp["bodies"].items():
            X = m.getBodySet().get(b).getTransformInGround(s)
            worst = max(worst, max(abs(X.p()[i] - t["origin"][i]) for i in range(3)))
            worst = max(worst, max(abs(X.R().get(i, j) - t["rotation"][i][j])
                                   for i in range(3) for j in range(3)))
    print(case, "loaded by OpenSim", osim.GetVersion(), "- largest FK difference", worst)
