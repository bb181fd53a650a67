#!/usr/bin/env python3
"""Plug-in Gait upper-body reference values from pyCGM2 4.2 (CGM1) on the ktk tennis serve.

Runs pyCGM2's own CGM1 pipeline (pyCGM2.Lib.CGM.cgm1.calibrate + cgm1.fitting) and
writes its joint centres, anatomical segment frames and angle outputs as CSV. Nothing of
the model is computed here: this script only converts the input C3D to the form pyCGM2
needs (labels without the "Derrick:" prefix, millimetres, gaps as BTK invalid points),
calls pyCGM2, and reads back what pyCGM2 produced.

See README.md beside this file for how to rerun it and what every column means.
"""
import argparse
import json
import logging
import os
import sys

import numpy as np

import pyCGM2
from pyCGM2.Tools import btkTools
from pyCGM2.Lib.CGM import cgm1

btk = btkTools.btk  # the BTK module pyCGM2 itself resolved (see check_btk)

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = "/work/shared/data/kineticstoolkit"
PREFIX = "Derrick:"

# Subject measurements (mm, kg). The upper-limb ones are the brief's; the Rust side uses the same.
MARKER_DIAMETER = 14.0
REQUIRED_MP = {
    "Bodymass": 75.0,
    "Height": 1800.0,
    "LeftShoulderOffset": 50.0,
    "RightShoulderOffset": 50.0,
    "LeftElbowWidth": 75.0,
    "RightElbowWidth": 75.0,
    "LeftWristWidth": 55.0,
    "RightWristWidth": 55.0,
    "LeftHandThickness": 30.0,
    "RightHandThickness": 30.0,
    # pyCGM2 4.2's CGM1 is always full body: the lower limb must be calibrated too.
    # These values are placeholders; no upper-limb output depends on them (checked with
    # --check-leg-independence, see README).
    "LeftLegLength": 900.0,
    "RightLegLength": 900.0,
    "LeftKneeWidth": 100.0,
    "RightKneeWidth": 100.0,
    "LeftAnkleWidth": 70.0,
    "RightAnkleWidth": 70.0,
    "LeftSoleDelta": 0.0,
    "RightSoleDelta": 0.0,
}
OPTIONAL_MP = {
    "InterAsisDistance": 0, "LeftAsisTrocanterDistance": 0, "LeftTibialTorsion": 0,
    "LeftThighRotation": 0, "LeftShankRotation": 0, "RightAsisTrocanterDistance": 0,
    "RightTibialTorsion": 0, "RightThighRotation": 0, "RightShankRotation": 0,
}

# Static: frames 1..50 (the first second) of the complete serve. It is the quietest 1-s
# window of the trial (max upper-body marker speed 0.099 m/s). pyCGM2's upper-limb frames
# do not use the static geometrically (README), the window only has to be gap-free.
STATIC_FIRST, STATIC_LAST = 1, 50

POINTS = ["OT", "LVWM", "RVWM",
          "LSJC", "LEJC", "LWJC", "LHO", "LCVM",
          "RSJC", "REJC", "RWJC", "RHO", "RCVM"]

# (segment name in pyCGM2, column prefix, name of the pyCGM2 point its anatomical origin is)
SEGMENTS = [("Thorax", "Thorax", "OT"),
            ("Left Clavicle", "LClavicle", "LSJC"),
            ("Right Clavicle", "RClavicle", "RSJC"),
            ("Left UpperArm", "LUpperArm", "LSJC"),
            ("Right UpperArm", "RUpperArm", "RSJC"),
            ("Left ForeArm", "LForeArm", "LEJC"),
            ("Right ForeArm", "RForeArm", "REJC"),
            ("Left Hand", "LHand", "LWJC"),
            ("Right Hand", "RHand", "LWJC")]  # sic: pyCGM2 4.2 dictRefAnatomical["Right Hand"] origin label
# Each anatomical frame's origin is one of the points above (checked to 0 m, see
# summary.json "origin_check"), so the frames file carries rotations only.

ANGLES = ["LShoulderAngles", "RShoulderAngles", "LElbowAngles", "RElbowAngles",
          "LWristAngles", "RWristAngles", "LThoraxAngles", "RThoraxAngles",
          "LSpineAngles", "RSpineAngles", "LNeckAngles", "RNeckAngles"]


def check_btk():
    """pyCGM2 4.2 embeds a Windows-only BTK; we need the one built from source."""
    path = os.path.abspath(btk.__file__)
    if os.sep + "pyCGM2" + os.sep in path:
        raise SystemExit("pyCGM2 resolved its embedded btk (%s); expected the BTK built by build_btk.sh" % path)
    return path


def read_acq(path):
    reader = btk.btkAcquisitionFileReader()
    reader.SetFilename(path)
    reader.Update()
    return reader.GetOutput()


def write_acq(acq, path):
    writer = btk.btkAcquisitionFileWriter()
    writer.SetInput(acq)
    writer.SetFilename(path)
    writer.Update()


def convert(src, dst, crop=None):
    """Copy of src for pyCGM2: labels without the subject prefix, mm, NaN -> BTK gap.

    Returns a dict describing the conversion (what was found and changed)."""
    acq = read_acq(src)
    unit = acq.GetPointUnit()
    if unit != "m":
        raise SystemExit("%s: POINT:UNITS is %r, expected 'm'" % (src, unit))
    info = {"source": src, "unit_in": unit, "nan_frames": {}, "first_frame": acq.GetFirstFrame()}
    for p in btk.Iterate(acq.GetPoints()):
        label = p.GetLabel()
        if label.startswith(PREFIX):
            p.SetLabel(label[len(PREFIX):])
        values = p.GetValues() * 1000.0
        residuals = p.GetResiduals().copy()
        bad = np.isnan(values).any(axis=1)
        if bad.any():
            # BTK's (and Vicon's) convention for a missing sample: (0,0,0) with residual -1.
            info["nan_frames"][p.GetLabel()] = [int(i) + acq.GetFirstFrame() for i in np.where(bad)[0]]
            values[bad] = 0.0
            residuals[bad] = -1.0
        p.SetValues(values)
        p.SetResiduals(residuals)
    acq.SetPointUnit(btk.btkPoint.Marker, "mm")
    if crop is not None:
        first, last = crop
        ff = acq.GetFirstFrame()
        n = last - first + 1
        for p in btk.Iterate(acq.GetPoints()):
            v = p.GetValues()[first - ff:last - ff + 1].copy()
            r = p.GetResiduals()[first - ff:last - ff + 1].copy()
            p.SetFrameNumber(n)
            p.SetValues(v)
            p.SetResiduals(r)
        acq.ResizeFrameNumber(n)
        acq.SetFirstFrame(first)
        info["crop"] = [first, last]
    write_acq(acq, dst)
    return info


def run_model(workdir, static_name, trial_name, mp):
    model, acq_static, static_anomaly = cgm1.calibrate(
        workdir + os.sep, static_name, {}, dict(mp), dict(OPTIONAL_MP),
        False, False, False, MARKER_DIAMETER, None)
    acq, anomaly = cgm1.fitting(
        model, workdir + os.sep, trial_name, {}, MARKER_DIAMETER, None, None, "Distal")
    return model, acq


def progression(acq):
    """The progression frame pyCGM2's fitting picks (same procedure it runs: LHEE first)."""
    from pyCGM2.Processing.ProgressionFrame import progressionFrameFilters, progressionFrameProcedures
    pfp = progressionFrameProcedures.PointProgressionFrameProcedure(marker="LHEE")
    pff = progressionFrameFilters.ProgressionFrameFilter(acq, pfp)
    pff.compute()
    return {k: pff.outputs[k] for k in ("progressionAxis", "globalFrame", "forwardProgression")}


def extract(model, acq):
    """Columns (name -> 1-D array) of everything we report, in pyCGM2's own values."""
    n = acq.GetPointFrameNumber()
    ff = acq.GetFirstFrame()
    rate = acq.GetPointFrequency()
    frames = np.arange(ff, ff + n)
    base = {"frame": frames, "time_s": (frames - ff) / rate}

    pts = dict(base)
    for label in POINTS:
        p = acq.GetPoint(label)
        v = p.GetValues() / 1000.0  # mm -> m
        invalid = p.GetResiduals().reshape(-1) < 0
        v = v.copy()
        v[invalid] = np.nan  # pyCGM2's "no value" (residual -1, values 0) written as NaN
        for k, ax in enumerate("xyz"):
            pts["%s_%s" % (label, ax)] = v[:, k]

    seg_cols = dict(base)
    origin_check = {}
    for name, prefix, origin_label in SEGMENTS:
        seg = model.getSegment(name)
        motion = seg.anatomicalFrame.motion
        assert len(motion) == n, (name, len(motion), n)
        R = np.array([f.getRotation() for f in motion])        # (n,3,3), columns = X,Y,Z in lab
        t = np.array([f.getTranslation() for f in motion]) / 1000.0
        for j, axis in enumerate("XYZ"):
            for i, comp in enumerate("xyz"):
                seg_cols["%s_%s%s" % (prefix, axis, comp)] = R[:, i, j]
        o = acq.GetPoint(origin_label).GetValues() / 1000.0
        origin_check[prefix] = {"origin_point": origin_label,
                                "max_abs_diff_m": float(np.nanmax(np.abs(o - t)))}

    ang = dict(base)
    missing = []
    for label in ANGLES:
        if not btkTools.isPointExist(acq, label):
            missing.append(label)
            continue
        v = acq.GetPoint(label).GetValues()
        for k, ax in enumerate("XYZ"):
            ang["%s_%s" % (label, ax)] = v[:, k]
    return pts, seg_cols, ang, origin_check, missing


def write_csv(path, cols, rows=None):
    names = list(cols.keys())
    data = np.column_stack([np.asarray(cols[k], dtype=float) for k in names])
    if rows is not None:
        data = data[rows]
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in data:
            out = ["%d" % row[0], "%.6f" % row[1]]
            out += ["nan" if np.isnan(x) else "%.6f" % x for x in row[2:]]
            f.write(",".join(out) + "\n")
    return data.shape


def lengths(pts):
    def seg_len(a, b):
        A = np.column_stack([pts[a + "_" + c] for c in "xyz"])
        B = np.column_stack([pts[b + "_" + c] for c in "xyz"])
        return np.linalg.norm(A - B, axis=1)
    out = {}
    for s in "LR":
        for a, b, name in (("SJC", "EJC", "upper_arm"), ("EJC", "WJC", "forearm"), ("WJC", "HO", "wrist_to_hand_origin")):
            d = seg_len(s + a, s + b)
            d = d[~np.isnan(d)]
            out["%s_%s_m" % (s, name)] = {"median": float(np.median(d)), "min": float(d.min()),
                                          "max": float(d.max()), "n": int(d.size)}
    return out


def angle_stats(ang):
    out = {}
    for k, v in ang.items():
        if k in ("frame", "time_s"):
            continue
        v = np.asarray(v)
        out[k] = {"mean": float(v.mean()), "min": float(v.min()), "max": float(v.max())}
    return out


def diff_rows(full, other, tol=1e-9):
    """Rows where any column of `other` differs from `full` (NaN vs number counts as a difference)."""
    rows = np.zeros(len(next(iter(full.values()))), dtype=bool)
    for k in full:
        a = np.asarray(full[k], dtype=float)
        b = np.asarray(other[k], dtype=float)
        na, nb = np.isnan(a), np.isnan(b)
        rows |= na != nb
        both = ~na & ~nb
        rows[both] |= np.abs(a[both] - b[both]) > tol
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--workdir", default="/tmp/pycgm2_pig_work",
                    help="where the converted C3D copies go (outside the repo)")
    ap.add_argument("--out", default=HERE, help="output folder (default: beside this script)")
    ap.add_argument("--check-leg-independence", action="store_true",
                    help="also rerun with other leg measurements and report the largest change of any output")
    args = ap.parse_args()
    logging.getLogger().setLevel(logging.WARNING)
    os.makedirs(args.workdir, exist_ok=True)
    os.makedirs(args.out, exist_ok=True)
    btk_path = check_btk()

    conv = {}
    conv["static"] = convert(os.path.join(DATA, "kinematics_tennis_serve.c3d"),
                             os.path.join(args.workdir, "static_serve_1_50.c3d"),
                             crop=(STATIC_FIRST, STATIC_LAST))
    conv["serve"] = convert(os.path.join(DATA, "kinematics_tennis_serve.c3d"),
                            os.path.join(args.workdir, "serve.c3d"))
    conv["serve_nan"] = convert(os.path.join(DATA, "kinematics_tennis_serve_nan.c3d"),
                                os.path.join(args.workdir, "serve_nan.c3d"))

    results = {}
    for key, fname in (("serve", "serve.c3d"), ("serve_nan", "serve_nan.c3d")):
        model, acq = run_model(args.workdir, "static_serve_1_50.c3d", fname, REQUIRED_MP)
        pts, segs, ang, ocheck, missing = extract(model, acq)
        results[key] = dict(points=pts, frames=segs, angles=ang, origin_check=ocheck,
                            missing_angles=missing, progression=progression(acq),
                            n_frames=acq.GetPointFrameNumber(), first_frame=acq.GetFirstFrame(),
                            rate=acq.GetPointFrequency())

    full = results["serve"]
    summary = {
        "pyCGM2_version": getattr(pyCGM2, "__version__", "4.2 (pip)"),
        "btk_module": btk_path,
        "measurements_mm_kg": REQUIRED_MP, "marker_diameter_mm": MARKER_DIAMETER,
        "static_frames": [STATIC_FIRST, STATIC_LAST],
        "conversion": conv,
        "progression_frame": full["progression"],
        "origin_check": full["origin_check"],
        "missing_angle_outputs": full["missing_angles"],
        "lengths": lengths(full["points"]),
        "angle_stats": angle_stats(full["angles"]),
        "n_frames": full["n_frames"], "first_frame": full["first_frame"], "rate_hz": full["rate"],
    }

    shapes = {}
    shapes["serve_points.csv"] = write_csv(os.path.join(args.out, "serve_points.csv"), full["points"])
    shapes["serve_frames.csv"] = write_csv(os.path.join(args.out, "serve_frames.csv"), full["frames"])
    shapes["serve_angles.csv"] = write_csv(os.path.join(args.out, "serve_angles.csv"), full["angles"])

    # _nan variant: only the rows and columns that differ from the complete run are written
    # (difference > 1e-9 in the written units before rounding, or NaN on one side only);
    # every other value is identical to the complete run's.
    nan = results["serve_nan"]
    gap_frames = sorted(set(f for fr in conv["serve_nan"]["nan_frames"].values() for f in fr))
    nan_report = {"gap_frames_by_marker": conv["serve_nan"]["nan_frames"],
                  "progression_frame": nan["progression"], "files": {}}
    for part in ("points", "frames", "angles"):
        rows = diff_rows(full[part], nan[part])
        differing = [int(f) for f in np.asarray(full[part]["frame"])[rows]]
        changed_cols = sorted(k for k in full[part] if k not in ("frame", "time_s") and
                              diff_rows({k: full[part][k]}, {k: nan[part][k]}).any())
        fname = "nan_%s.csv" % part
        keep = {k: nan[part][k] for k in ["frame", "time_s"] + changed_cols}  # only the columns that change
        shapes[fname] = write_csv(os.path.join(args.out, fname), keep, rows=rows)
        nan_report["files"][fname] = {
            "rows_written": len(differing),
            "rows_outside_gap": [f for f in differing if f not in gap_frames],
            "gap_frames_not_differing": [f for f in gap_frames if f not in differing],
            "columns_that_change": changed_cols,
        }
    # what the gap looks like in pyCGM2's outputs
    g = np.isin(np.asarray(nan["points"]["frame"]), gap_frames)
    nan_report["in_gap"] = {
        lab: {"nan_frames": int(np.isnan(np.asarray(nan["points"][lab + "_x"])[g]).sum()),
              "gap_frames": int(g.sum())}
        for lab in ("RVWM", "RSJC", "REJC", "RWJC", "RHO", "RCVM", "LSJC", "OT")}
    R = np.array([[nan["frames"]["RUpperArm_%s%s" % (a, c)] for a in "XYZ"] for c in "xyz"])  # (3,3,n)
    dets = np.linalg.det(np.moveaxis(R, 2, 0))
    nan_report["in_gap"]["RUpperArm_det_in_gap"] = sorted(set(np.round(dets[g], 6).tolist()))
    for a in ("RShoulderAngles", "RElbowAngles", "RWristAngles"):
        vals = np.column_stack([np.asarray(nan["angles"]["%s_%s" % (a, ax)])[g] for ax in "XYZ"])
        nan_report["in_gap"][a + "_unique_rows_in_gap"] = len({tuple(np.round(r, 6)) for r in vals})
    summary["nan_variant"] = nan_report
    summary["csv_shapes"] = {k: list(v) for k, v in shapes.items()}

    if args.check_leg_independence:
        mp2 = dict(REQUIRED_MP, LeftLegLength=820.0, RightLegLength=840.0, LeftKneeWidth=110.0,
                   RightKneeWidth=105.0, LeftAnkleWidth=75.0, RightAnkleWidth=72.0)
        model2, acq2 = run_model(args.workdir, "static_serve_1_50.c3d", "serve.c3d", mp2)
        p2, s2, a2, _, _ = extract(model2, acq2)
        worst = 0.0
        for part, other in (("points", p2), ("frames", s2), ("angles", a2)):
            for k in full[part]:
                d = np.nanmax(np.abs(np.asarray(full[part][k]) - np.asarray(other[k])))
                worst = max(worst, float(d))
        summary["leg_independence_max_abs_change"] = worst

    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1, sort_keys=True)
    print(json.dumps({k: summary[k] for k in ("progression_frame", "lengths", "origin_check",
                                              "missing_angle_outputs", "csv_shapes")}, indent=1))
    print(json.dumps(nan_report["files"], indent=1)[:3000])
    print(json.dumps(nan_report["in_gap"], indent=1))
    if "leg_independence_max_abs_change" in summary:
        print("leg independence: max abs change", summary["leg_independence_max_abs_change"])


if __name__ == "__main__":
    main()
