"""armdyn from Python: read a C3D file, analyse a virtual-lab trial, plot the shoulder force
in the humerus's anatomical axes.

    python examples/python/shoulder_force.py [OUT_DIR]

The virtual lab records a 30 kg, 1.35 m child flexing the right shoulder 0-150-0 degrees with
the humerus internally rotated 30 degrees and a force/torque sensor at the hand; armdyn
calibrates on the static trial, tracks the marker clusters, computes the loads and writes
``OUT_DIR/shoulder_force.png`` (when matplotlib is installed) and the trial's CSV/STO/JSON.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

import armdyn


def main(out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    warnings.simplefilter("ignore", armdyn.ArmdynWarning)

    # 1. The virtual lab writes a static and a dynamic C3D trial and the subject file.
    files = armdyn.synth(out / "lab", "iro_deg = 30\nmarker_noise_mm = 0.3\n")

    # 2. Read a C3D file: (frames, markers, 3) in metres, analog channels (channels, samples).
    c3d = armdyn.read_c3d(files["dynamic"])
    print(c3d)
    print("first markers:", c3d.labels[:4], "sensor channels:", c3d.analog_labels)

    # 3. Analyse it (here from the arrays just read; a path works the same).
    subject = armdyn.Subject.from_file(files["subject"])
    result = armdyn.analyze(subject, files["static"], [c3d])[0]
    result.write(out)  # <trial>.csv, .sto, .json, as `armdyn analyze` writes them
    t = result.time
    fe, aa, rot = (result[f"r_shoulder_force_{c}_N"] for c in ("fe", "aa", "rot"))
    flexion = result["r_shoulder_angle_fe_deg"]
    peaks = {c: float(np.nanmax(np.abs(result[f"r_shoulder_force_{c}_N"]))) for c in ("fe", "aa", "rot")}
    print(f"{result.frames} frames; peak shoulder force |F_fe| {peaks['fe']:.2f} N, |F_aa| {peaks['aa']:.2f} N, |F_rot| {peaks['rot']:.2f} N")
    print("tracking:", [(q["segment"], round(q["mean_residual_mm"], 3)) for q in result.quality])

    # 4. Plot (matplotlib is optional).
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no figure")
        return peaks
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    ax1.plot(t, flexion, color="k")
    ax1.set_ylabel("shoulder flexion (deg)")
    for y, label in ((fe, "flexion/extension axis"), (aa, "ab/adduction axis"), (rot, "long axis")):
        ax2.plot(t, y, label=label)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("shoulder force (N)\nhumeral axes")
    ax2.legend(fontsize=8)
    fig.suptitle("Net shoulder force of a virtual child, humerus internally rotated 30°")
    fig.tight_layout()
    png = out / "shoulder_force.png"
    fig.savefig(png, dpi=100)
    print("wrote", png)
    return peaks


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "python-example"))
