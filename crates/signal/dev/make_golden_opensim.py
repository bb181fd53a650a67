#!/usr/bin/env python3
"""Golden values for armdyn-signal's OpenSimLowPass, from OpenSim 4.6 itself.

Run from the repository root:
    python3 -m venv /tmp/osim && /tmp/osim/bin/pip install opensim numpy
    /tmp/osim/bin/python crates/signal/dev/make_golden_opensim.py

Writes crates/signal/tests/golden/opensim_iir.json: for each test signal, its samples, the
rate and cutoff, and what OpenSim's Inverse Dynamics Tool does to a coordinate before
splining it: Storage.pad(size // 2), Storage.lowpassIIR(cutoff), the padding dropped.
Times are written exactly (k / rate in double), so OpenSim does not resample.
"""
import json
import os

import numpy as np
import opensim as osim

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "golden")


def opensim_filtered(x, rate, cutoff):
    labels = osim.ArrayStr()
    labels.append("time")
    labels.append("q")
    st = osim.Storage()
    st.setColumnLabels(labels)
    for k, v in enumerate(x):
        st.append(k / rate, osim.Vector(1, float(v)))
    n = st.getSize()
    st.pad(n // 2)
    st.lowpassIIR(cutoff)
    col = osim.ArrayDouble()
    st.getDataColumn("q", col, -1e9)  # the default start time 0 would drop the pad before it
    y = [col.get(i) for i in range(col.getSize())]
    p = n // 2
    return y[p:p + n]


def main():
    rng = np.random.default_rng(20261224)
    cases = []
    for name, rate, cutoff, n in [
        ("arm26_like", 120.0, 6.0, 121),
        ("gait_100hz", 100.0, 6.0, 300),
        ("fast_1000hz", 1000.0, 15.0, 800),
        ("odd_short", 60.0, 4.0, 25),
    ]:
        t = np.arange(n) / rate
        x = (30.0 * np.sin(2 * np.pi * 0.8 * t) + 5.0 * np.cos(2 * np.pi * 3.1 * t)
             + 0.4 * rng.standard_normal(n) + 12.0 * t)
        cases.append({
            "name": name, "rate_hz": rate, "cutoff_hz": cutoff,
            "x": x.tolist(), "filtered": opensim_filtered(x, rate, cutoff),
        })
    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "opensim_iir.json"), "w") as f:
        json.dump({"opensim": osim.GetVersionAndDate(), "cases": cases}, f)
        f.write("\n")


if __name__ == "__main__":
    main()
