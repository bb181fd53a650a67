#!/usr/bin/env python3
"""Golden OpenSim inverse kinematics (and, for arm26, inverse dynamics and forward kinematics)
for armdyn's Rust tests, which read the files written here and run without Python.

Run with OpenSim 4.6 from PyPI (not part of CI):

    python3 -m venv /tmp/osim && /tmp/osim/bin/pip install opensim numpy
    /tmp/osim/bin/python crates/armdyn/dev/opensim_ik/opensim_ik.py [case ...]

A case is a directory crates/armdyn/dev/opensim_ik/<case>/ that receives the outputs. With no
arguments every case runs: the built-in ones below, and every directory beside this script
that holds a `model.osim`. An argument is a case name, or a path to a case directory
(e.g. a scratch case under /tmp).

Cases:
- `arm26`: OpenSim's arm26 example, read in place from the shared data folder (found from this
  script's own path as <repo>/../shared; the repo's tests use `../../../shared` from a crate
  directory). Those files are never copied into the repo (licence). Model
  shared/data/opensim-arm26/arm26.osim, markers arm26_elbow_flex.trc, marker weights from
  arm26_Setup_InverseKinematics.xml (all 1.0).
  NB: that .trc was recorded for the OpenSim 3.x model; the 4.0 arm26.osim adds a WeldJoint
  `offset` (ground_offset at (0, 0.8, 0) m), so each marker stays about 0.8 m from the data
  and the fresh IK differs a lot from the shipped arm26_InverseKinematics.mot (that difference is
  recorded, as asked).
- `arm26_ground_offset`: the same, but every marker position in the .trc is moved by
  MARKER_SHIFT_M = (0, 0.8, 0) m (the model's ground_offset) before IK, so the data sit on the
  model; this one reproduces the shipped IK and ID (differences recorded the same way). The
  shifted markers OpenSim saw are in its ik.json (`frames[].markers_observed`).
- any directory <case>/ with `model.osim`, `markers.trc` and `weights.json` ({marker: weight})
  (e.g. armdyn's own chain exported as `virtual_lab`).

IK, per case: InverseKinematicsSolver on a MarkersReference (what InverseKinematicsTool runs,
driven directly for exact control): the given marker weights (markers without a weight are not
tracked), no coordinate tasks, accuracy ACCURACY (tight, so that the solution is the minimiser
of sum_i w_i |model marker i - observed marker i|^2, which armdyn's solver minimises too),
constraint weight infinity; `assemble` at the first frame, then `track` at every later frame
(each frame starts from the previous solution), over every frame of the .trc. The .trc's
units are converted to metres. InverseKinematicsTool is run with the same settings and writes
`ik.mot` (OpenSim's own output, degrees); its distance from the solver's result is recorded.

Written into the case directory:
- `ik.mot`: InverseKinematicsTool's output.
- `ik.json` (JSON numbers are Python's shortest round-trip repr of the doubles):
    generator, case, opensim_version, platform, python, numpy, model, markers (shared
    data as "../shared/..." relative to the repo root; a directory case's as "model.osim",
    "markers.trc", relative to the case directory), marker_shift_m [x, y, z] (m, added to
    every .trc marker), accuracy, constraint_weight ("infinity"), weights {marker: w},
    coordinates {name: {motion_type ("rotational"|"translational"|"coupled"),
      unit ("rad"|"m"|"as-is"), range [min, max], clamped, locked, default}},
    units {...} (what each quantity is in), note (string or null),
    markers_tracked [names, in the order of the solver's errors],
    frames [{time, coordinates {name: value (rad or m, see `coordinates`)},
             marker_errors {marker: |model - observed| (m)},
             objective (sum of w*error^2, m^2),
             markers_in_ground {marker: [x, y, z] (m), every marker of the model,
               from Marker::getLocationInGround after realizePosition},
             markers_observed {marker: [x, y, z] (m), as OpenSim's MarkersReference holds it,
               null if missing},
             bodies {body: {rotation [[row0], [row1], [row2]], origin [x, y, z]}}
               (every body's frame in ground: p_ground = rotation . p_body + origin)}],
    timing {frames, repeats, seconds (best wall time of assemble + track over all frames,
      model loading and solver construction excluded), seconds_all [each repeat],
      frames_per_s},
    gradient_check {h, max_abs_gradient, max_newton_step, max_abs_objective_diff}: central
      differences of the objective at each solution with OpenSim's forward kinematics (how
      far from the minimiser the solution may be: max_newton_step, rad or m),
    tool {file "ik.mot", max_abs_diff_from_solver_deg, max_abs_diff_from_solver_m},
    and for arm26*: shipped_ik {file, per coordinate {rms_deg, max_abs_deg}},
    id {file "id.sto", lowpass_cutoff_hz, excluded_forces,
        shipped {file, per generalized force column {rms, max_abs} (N·m or N)}}.
- `id.sto` (arm26*): InverseDynamicsTool on ik.mot with the model, coordinates low-pass
  filtered at 6 Hz, muscles excluded (as arm26_Setup_InverseDynamics.xml).
- `fk.json` (every case but arm26_ground_offset, whose model is arm26's): forward kinematics at
  FK_SAMPLES coordinate sets (sample 0 the defaults, then a seeded numpy RNG, uniform within
  each coordinate's range), with the model's structure as OpenSim reads it, so that the Rust
  .osim reader can check each step:
    generator, case, opensim_version, platform, seed, sampling, units,
    model {bodies [names], joints {joint: {type, parent_frame, child_frame,
      parent_offset/child_offset {frame, base (body the offset frame is attached to),
        translation, orientation (body-fixed X-Y-Z angles, rad)},
      coordinates [names], transform_axes (CustomJoint) [{name, axis, coordinates, function}]}},
      markers {marker: {body, location}}},
    samples [{coordinates {name: value}, markers_in_ground {marker: [x, y, z]},
              bodies {body: transform}, joints {joint: {parent_in_ground, child_in_ground,
              child_in_parent (the joint's own transform: child frame in parent frame)}}}],
    convention_check {max_abs_diff, tolerance, description}: the largest difference between
      OpenSim's transforms (bodies, joint frames, markers) and the numpy recomposition
      described in `description` (the script stops if it exceeds FK_TOL = 1e-12).

The conventions confirmed numerically (the check above, on every case and on the conventions
model):
- PhysicalOffsetFrame: X_base_frame = (R, p) with R = Rx(o0)·Ry(o1)·Rz(o2) (body-fixed
  X-Y-Z) and p = translation in the base frame.
- CustomJoint SpatialTransform, child frame in parent frame: R = R(a1, f1)·R(a2, f2)·R(a3, f3)
  (rotations about the unit-normalised axes a1..a3, each after the previous: body-fixed),
  p = f4·a4 + f5·a5 + f6·a6 with the translation axes in the *parent* frame (not rotated),
  f_i the TransformAxis function of its coordinates; an axis with no coordinate still
  applies its Constant function (the conventions model's j3 translation3 = 0.015 m shows in
  child_in_parent).
- Body in ground: X_G_child = X_G_parentbody · X_parentbody_PF · X_PF_CF · (X_childbody_CF)^-1.
- A marker: p_G = X_G_body · location.
Besides arm26 (whose offset orientations are all 0 and whose joints turn about one axis each),
they are checked on the conventions model, a three-body chain built here (conventions_model();
no licensed data) with non-zero offset orientations on both sides of every joint,
three-rotation CustomJoints about non-orthogonal axes, coordinate-driven translations and a
Constant translation function. A run with no arguments writes it to
conventions/conventions.osim with its fk.json beside it (not an IK case: no model.osim).
"""
import json
import math
import os
import platform
import shutil
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import numpy as np
import opensim as osim

osim.Logger.removeFileSink()
osim.Logger.setLevelString("warn")

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", "..", "..", ".."))
SHARED = os.path.normpath(os.path.join(REPO, "..", "shared"))
ARM26 = os.path.join(SHARED, "data", "opensim-arm26")
GENERATOR = "crates/armdyn/dev/opensim_ik/opensim_ik.py"

ACCURACY = 1e-8
REPEATS = 3
FK_SAMPLES = 20
FK_SEED = 20261224
FK_TOL = 1e-12
# The arm26 .osim's WeldJoint `offset` puts the model 0.8 m above the frame the .trc was
# recorded in (OpenSim 3.x's arm26 had no such offset).
MARKER_SHIFT_M = [0.0, 0.8, 0.0]
LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "dm": 1e-1, "m": 1.0, "meters": 1.0,
                "millimeters": 1e-3}


def rel(path):
    """A path for the JSON: relative to the repo when inside it, to shared data as
    `../shared/...` (relative to the repo root), absolute otherwise."""
    path = os.path.abspath(path)
    for root, prefix in ((REPO, ""), (SHARED, "../shared/")):
        if path.startswith(root + os.sep):
            return prefix + os.path.relpath(path, root)
    return path


def arm26_weights():
    """{marker: weight} of the applied IKMarkerTasks of arm26_Setup_InverseKinematics.xml."""
    root = ET.parse(os.path.join(ARM26, "arm26_Setup_InverseKinematics.xml")).getroot()
    out = {}
    for task in root.iter("IKMarkerTask"):
        if task.findtext("apply", "true").strip().lower() == "true":
            out[task.get("name")] = float(task.findtext("weight"))
    return out


def builtin(name):
    base = {
        "model": os.path.join(ARM26, "arm26.osim"),
        "markers": os.path.join(ARM26, "arm26_elbow_flex.trc"),
        "weights": arm26_weights(),
        "shift": [0.0, 0.0, 0.0],
        "shipped_ik": os.path.join(ARM26, "arm26_InverseKinematics.mot"),
        # arm26_Setup_InverseDynamics.xml
        "id": {"lowpass_hz": 6.0, "exclude": ["Muscles"],
               "shipped": os.path.join(ARM26, "FilteredResults", "arm26_InverseDynamics.sto")},
        "fk": True,
    }
    if name == "arm26":
        base["note"] = ("arm26_elbow_flex.trc was recorded for the OpenSim 3.x arm26; this "
                        "4.0 model's WeldJoint offset puts the model 0.8 m higher, so every "
                        "marker error is about 0.8 m and the IK differs from the shipped one. "
                        "arm26_ground_offset moves the markers onto the model.")
    if name == "arm26_ground_offset":
        base.update(shift=MARKER_SHIFT_M, fk=False,
                    note="the .trc's markers moved by marker_shift_m (the 4.0 model's "
                         "ground_offset) before IK; reproduces the shipped IK and ID")
    return base


BUILTIN = ["arm26", "arm26_ground_offset"]


def directory_case(d):
    with open(os.path.join(d, "weights.json")) as f:
        weights = {k: float(v) for k, v in json.load(f).items()}
    return {"model": os.path.join(d, "model.osim"), "markers": os.path.join(d, "markers.trc"),
            "weights": weights, "shift": [0.0, 0.0, 0.0], "shipped_ik": None, "id": None,
            "fk": True, "model_as": "model.osim", "markers_as": "markers.trc"}


def cases(args):
    """[(name, case directory, spec)]"""
    if not args:
        found = sorted(d for d in os.listdir(HERE)
                       if d not in BUILTIN and os.path.isfile(os.path.join(HERE, d, "model.osim")))
        args = BUILTIN + found
    out = []
    for a in args:
        if a in BUILTIN:
            out.append((a, os.path.join(HERE, a), builtin(a)))
        else:
            d = a if os.sep in a else os.path.join(HERE, a)
            d = os.path.abspath(d)
            if not os.path.isfile(os.path.join(d, "model.osim")):
                sys.exit(f"{a}: not a built-in case and no {d}/model.osim")
            out.append((os.path.basename(d.rstrip(os.sep)), d, directory_case(d)))
    return out


def load_model(path):
    """The model, quietly (arm26 names geometry files that are not shipped)."""
    osim.Logger.setLevelString("error")
    try:
        model = osim.Model(path)
    finally:
        osim.Logger.setLevelString("warn")
    return model


def vec3(v):
    return [float(v.get(i)) for i in range(3)]


def rotation_np(r):
    return np.array([[r.get(i, j) for j in range(3)] for i in range(3)])


def transform_np(x):
    return rotation_np(x.R()), np.array(vec3(x.p()))


def transform_json(x):
    r, p = transform_np(x) if not isinstance(x, tuple) else x
    return {"rotation": [[float(v) for v in row] for row in r], "origin": [float(v) for v in p]}


def coordinate_info(model):
    kinds = {osim.Coordinate.Rotational: ("rotational", "rad"),
             osim.Coordinate.Translational: ("translational", "m"),
             osim.Coordinate.Coupled: ("coupled", "as-is")}
    out = {}
    for c in model.getCoordinateSet():
        kind, unit = kinds[c.getMotionType()]
        out[c.getName()] = {"motion_type": kind, "unit": unit,
                            "range": [c.getRangeMin(), c.getRangeMax()],
                            "clamped": bool(c.getDefaultClamped()),
                            "locked": bool(c.getDefaultLocked()),
                            "default": c.getDefaultValue()}
    return out


def marker_table(trc, shift):
    """The .trc as OpenSim reads it, converted to metres and moved by `shift` (m)."""
    table = osim.TimeSeriesTableVec3(trc)
    units = table.getTableMetaDataAsString("Units").strip()
    scale = LENGTH_UNITS[units.lower()]
    for i in range(table.getNumRows()):
        row = table.updRowAtIndex(i)
        for j in range(row.size()):
            v = row[j]
            row[j] = osim.Vec3(v[0] * scale + shift[0], v[1] * scale + shift[1],
                               v[2] * scale + shift[2])
    table.removeTableMetaDataKey("Units")
    table.addTableMetaDataString("Units", "m")
    return table


def marker_weights(weights):
    w = osim.SetMarkerWeights()
    for name, v in weights.items():
        w.cloneAndAppend(osim.MarkerWeight(name, v))
    return w


def solve(spec, table, collect):
    """One IK pass over every frame. Returns (q per frame, seconds of assemble + track,
    per-frame records if `collect`)."""
    model = load_model(spec["model"])
    state = model.initSystem()
    ref = osim.MarkersReference(table, marker_weights(spec["weights"]),
                                osim.Units(osim.Units.Meters))
    solver = osim.InverseKinematicsSolver(model, ref, osim.SimTKArrayCoordinateReference(),
                                          math.inf)
    solver.setAccuracy(ACCURACY)
    times = list(ref.getMarkerTable().getIndependentColumn())
    qs, frames = [], []
    elapsed = 0.0
    coords = list(model.getCoordinateSet())
    bodies = list(model.getBodySet())
    markers = list(model.getMarkerSet())
    ref_table = ref.getMarkerTable()
    ref_labels = list(ref_table.getColumnLabels())
    for k, t in enumerate(times):
        state.setTime(t)
        t0 = time.perf_counter()
        if k == 0:
            solver.assemble(state)
        else:
            solver.track(state)
        elapsed += time.perf_counter() - t0
        qs.append(state.getQ().to_numpy().copy())
        if not collect:
            continue
        model.realizePosition(state)
        n = solver.getNumMarkersInUse()
        errs = osim.SimTKArrayDouble()
        solver.computeCurrentMarkerErrors(errs)
        names = [solver.getMarkerNameForIndex(i) for i in range(n)]
        err = {names[i]: errs.getElt(i) for i in range(n)}
        row = ref_table.getRowAtIndex(k)
        observed = {}
        for j, name in enumerate(ref_labels):
            v = [row[j][a] for a in range(3)]
            observed[name] = None if any(math.isnan(x) for x in v) else v
        ground = {m.getName(): vec3(m.getLocationInGround(state)) for m in markers}
        for m, e in err.items():
            if observed.get(m) is not None:
                d = np.linalg.norm(np.array(ground[m]) - observed[m])
                assert abs(d - e) < 1e-12, f"marker error of {m}: {e} vs {d}"
        frames.append({
            "time": t,
            "coordinates": {c.getName(): c.getValue(state) for c in coords},
            "marker_errors": err,
            "objective": sum(spec["weights"][m] * e * e for m, e in err.items()),
            "markers_in_ground": ground,
            "markers_observed": observed,
            "bodies": {b.getName(): transform_json(b.getTransformInGround(state))
                       for b in bodies},
        })
    info = {"tracked": names if collect else None, "coordinates": coordinate_info(model),
            "times": times}
    return np.array(qs), elapsed, frames, info


GRADIENT_H = 1e-5


def gradient_check(spec, frames):
    """How close each frame's solution is to a stationary point of the objective
    sum_i w_i |model marker i - observed marker i|^2, by central differences (step
    GRADIENT_H rad or m) on every unlocked coordinate, with OpenSim's own forward kinematics:
    the largest |gradient| (m^2 per rad or m) and the largest Newton step |g_i / H_ii| (rad or
    m), an estimate of the distance to the minimiser along each coordinate."""
    model = load_model(spec["model"])
    state = model.initSystem()
    coords = [c for c in model.getCoordinateSet() if not c.getDefaultLocked()]
    markers = {m.getName(): m for m in model.getMarkerSet()}

    def objective(values, observed):
        for c in coords:
            c.setValue(state, values[c.getName()], False)
        model.realizePosition(state)
        total = 0.0
        for name, w in spec["weights"].items():
            if observed.get(name) is None or name not in markers:
                continue
            d = np.array(vec3(markers[name].getLocationInGround(state))) - observed[name]
            total += w * float(d @ d)
        return total

    worst_g, worst_step, worst_obj = 0.0, 0.0, 0.0
    for f in frames:
        q = dict(f["coordinates"])
        obs = f["markers_observed"]
        f0 = objective(q, obs)
        worst_obj = max(worst_obj, abs(f0 - f["objective"]))
        for c in coords:
            n = c.getName()
            fp = objective(dict(q, **{n: q[n] + GRADIENT_H}), obs)
            fm = objective(dict(q, **{n: q[n] - GRADIENT_H}), obs)
            g = (fp - fm) / (2 * GRADIENT_H)
            h = (fp - 2 * f0 + fm) / GRADIENT_H ** 2
            worst_g = max(worst_g, abs(g))
            if h > 0:
                worst_step = max(worst_step, abs(g / h))
    return {"h": GRADIENT_H, "max_abs_gradient": worst_g, "max_newton_step": worst_step,
            "max_abs_objective_diff": worst_obj}


def run_ik_tool(spec, case_dir, table, times, tmp):
    """InverseKinematicsTool with the solver's settings; writes <case_dir>/ik.mot."""
    trc = spec["markers"]
    if any(spec["shift"]):
        trc = os.path.join(tmp, "shifted.trc")
        osim.TRCFileAdapter().write(table, trc)
    model = load_model(spec["model"])
    tool = osim.InverseKinematicsTool()
    tool.setName("ik")
    tool.setModel(model)
    tool.setMarkerDataFileName(trc)
    tasks = tool.getIKTaskSet()
    for name, w in spec["weights"].items():
        task = osim.IKMarkerTask()
        task.setName(name)
        task.setWeight(w)
        task.setApply(True)
        tasks.cloneAndAppend(task)
    tool.set_accuracy(ACCURACY)
    tool.set_constraint_weight(math.inf)
    tool.setStartTime(times[0])
    tool.setEndTime(times[-1])
    tool.set_report_errors(False)
    tool.setResultsDir(tmp)
    out = os.path.join(case_dir, "ik.mot")
    tool.setOutputMotionFileName(out)
    assert tool.run(), "InverseKinematicsTool failed"
    return out


def read_columns(path):
    table = osim.TimeSeriesTable(path)
    return (np.array(table.getIndependentColumn()),
            {c: table.getDependentColumn(c).to_numpy().copy() for c in table.getColumnLabels()})


def rms_max(a, b):
    d = np.asarray(a) - np.asarray(b)
    return {"rms": float(np.sqrt(np.mean(d * d))), "max_abs": float(np.abs(d).max())}


def run_id(spec, case_dir, mot, times):
    model = load_model(spec["model"])
    tool = osim.InverseDynamicsTool()
    tool.setName("id")
    tool.setModel(model)
    tool.setCoordinatesFileName(mot)
    tool.setLowpassCutoffFrequency(spec["id"]["lowpass_hz"])
    tool.setStartTime(times[0])
    tool.setEndTime(times[-1])
    excluded = osim.ArrayStr()
    for e in spec["id"]["exclude"]:
        excluded.append(e)
    tool.setExcludedForces(excluded)
    tool.setResultsDir(case_dir)
    tool.setOutputGenForceFileName("id.sto")
    assert tool.run(), "InverseDynamicsTool failed"
    path = os.path.join(case_dir, "id.sto")
    t, got = read_columns(path)
    st, shipped = read_columns(spec["id"]["shipped"])
    assert len(t) == len(st) and np.abs(t - st).max() < 1e-6, "ID time columns differ"
    return {"file": "id.sto", "lowpass_cutoff_hz": spec["id"]["lowpass_hz"],
            "excluded_forces": spec["id"]["exclude"],
            "shipped": {"file": rel(spec["id"]["shipped"]),
                        "columns": {c: rms_max(got[c], shipped[c]) for c in shipped}}}


def run_case(name, case_dir, spec):
    os.makedirs(case_dir, exist_ok=True)
    table = marker_table(spec["markers"], spec["shift"])
    q_ref, _, frames, info = solve(spec, table, collect=True)
    runs = []
    for _ in range(REPEATS):
        q, seconds, _, _ = solve(spec, table, collect=False)
        assert np.array_equal(q, q_ref), "IK repeats differ"
        runs.append(seconds)
    times = info["times"]
    best = min(runs)
    coords = info["coordinates"]
    out = {
        "generator": GENERATOR, "case": name,
        "opensim_version": osim.__version__, "platform": platform.platform(),
        "python": platform.python_version(), "numpy": np.__version__,
        "model": spec.get("model_as", rel(spec["model"])),
        "markers": spec.get("markers_as", rel(spec["markers"])),
        "marker_shift_m": spec["shift"],
        "accuracy": ACCURACY, "constraint_weight": "infinity",
        "weights": spec["weights"],
        "coordinates": coords,
        "units": {"time": "s", "coordinates": "rad (rotational) or m (translational), "
                  "per coordinates[name].unit", "marker_errors": "m", "objective": "m^2",
                  "markers_in_ground": "m", "markers_observed": "m", "bodies.origin": "m"},
        "note": spec.get("note"),
        "markers_tracked": info["tracked"],
        "frames": frames,
        "timing": {"frames": len(times), "repeats": REPEATS, "seconds": best,
                   "seconds_all": runs, "frames_per_s": len(times) / best,
                   "what": "wall time of InverseKinematicsSolver assemble (first frame) + "
                           "track (every later frame); model loading, initSystem and "
                           "solver construction excluded"},
    }
    tmp = tempfile.mkdtemp()
    try:
        mot = run_ik_tool(spec, case_dir, table, times, tmp)
    finally:
        shutil.rmtree(tmp)
    t_mot, tool_cols = read_columns(mot)
    assert len(t_mot) == len(times) and np.abs(t_mot - np.array(times)).max() < 1e-6
    worst_deg, worst_m = 0.0, 0.0
    for c, col in tool_cols.items():
        mine = np.array([f["coordinates"][c] for f in frames])
        if coords[c]["unit"] == "rad":
            worst_deg = max(worst_deg, float(np.abs(col - np.degrees(mine)).max()))
        else:
            worst_m = max(worst_m, float(np.abs(col - mine).max()))
    out["gradient_check"] = gradient_check(spec, frames)
    out["tool"] = {"file": "ik.mot", "max_abs_diff_from_solver_deg": worst_deg,
                   "max_abs_diff_from_solver_m": worst_m}
    if spec["shipped_ik"]:
        st, shipped = read_columns(spec["shipped_ik"])
        assert len(st) == len(times) and np.abs(st - np.array(times)).max() < 1e-6
        per = {}
        for c, col in shipped.items():
            mine = np.degrees([f["coordinates"][c] for f in frames])
            d = rms_max(mine, col)
            per[c] = {"rms_deg": d["rms"], "max_abs_deg": d["max_abs"]}
        out["shipped_ik"] = {"file": rel(spec["shipped_ik"]), "columns": per}
    if spec["id"]:
        out["id"] = run_id(spec, case_dir, mot, times)
    with open(os.path.join(case_dir, "ik.json"), "w") as f:
        json.dump(out, f, separators=(",", ":"))
        f.write("\n")
    if spec["fk"]:
        fk = fk_goldens(load_model(spec["model"]), name)
        write_json(os.path.join(case_dir, "fk.json"), fk)
    return out


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f, separators=(",", ":"))
        f.write("\n")


# ---------------------------------------------------------------- forward kinematics goldens

def rot_axis(axis, angle):
    """Rotation by `angle` about the unit vector `axis` (Rodrigues)."""
    a = np.asarray(axis, float)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * (k @ k)


def body_xyz(o):
    """OpenSim's frame `orientation`: body-fixed X-Y-Z."""
    return rot_axis([1, 0, 0], o[0]) @ rot_axis([0, 1, 0], o[1]) @ rot_axis([0, 0, 1], o[2])


def names_of(array_str):
    return [array_str.get(i) for i in range(array_str.getSize())]


def offset_info(frame):
    """A joint's frame: a PhysicalOffsetFrame on a body (or the body/ground itself)."""
    pof = osim.PhysicalOffsetFrame.safeDownCast(frame)
    if pof is None:
        return {"frame": frame.getName(), "base": frame.getName(),
                "translation": [0.0, 0.0, 0.0], "orientation": [0.0, 0.0, 0.0]}
    return {"frame": frame.getName(), "base": pof.getParentFrame().getName(),
            "translation": vec3(pof.get_translation()),
            "orientation": vec3(pof.get_orientation())}


def function_info(f):
    name = f.getConcreteClassName()
    out = {"type": name}
    if name == "LinearFunction":
        lf = osim.LinearFunction.safeDownCast(f)
        out.update(slope=lf.getSlope(), intercept=lf.getIntercept())
    elif name == "Constant":
        out.update(value=osim.Constant.safeDownCast(f).getValue())
    return out


def model_info(model):
    joints = {}
    for j in model.getJointSet():
        info = {"type": j.getConcreteClassName(),
                "parent_frame": j.getParentFrame().getName(),
                "child_frame": j.getChildFrame().getName(),
                "parent_offset": offset_info(j.getParentFrame()),
                "child_offset": offset_info(j.getChildFrame()),
                "coordinates": [j.get_coordinates(i).getName()
                                for i in range(j.numCoordinates())]}
        cj = osim.CustomJoint.safeDownCast(j)
        if cj is not None:
            st = cj.getSpatialTransform()
            axes = []
            for i in range(6):
                ax = st.getTransformAxis(i)
                axes.append({"name": ax.getName(), "axis": vec3(ax.getAxis()),
                             "coordinates": names_of(ax.getCoordinateNamesInArray()),
                             "function": function_info(ax.getFunction())
                             if ax.hasFunction() else None})
            info["transform_axes"] = axes
        elif info["type"] != "WeldJoint":
            raise SystemExit(f"joint {j.getName()}: {info['type']} not handled by the check")
        joints[j.getName()] = info
    markers = {m.getName(): {"body": m.getParentFrame().getName(),
                             "location": vec3(m.get_location())} for m in model.getMarkerSet()}
    return {"bodies": [b.getName() for b in model.getBodySet()], "joints": joints,
            "markers": markers}


CONVENTION = (
    "X = (R, p) maps frame to ground/parent: p_out = R p_in + p. Offset frame in its base: "
    "R = Rx(o0) Ry(o1) Rz(o2), p = translation. CustomJoint child frame in parent frame: "
    "R = R(a1, f1) R(a2, f2) R(a3, f3), p = f4 a4 + f5 a5 + f6 a6 (a_i the TransformAxis axes "
    "normalised, f_i their functions of their coordinates, 0 without a function). "
    "X_G_child = X_G_parentbody X_parentbody_PF X_PF_CF inverse(X_childbody_CF). "
    "Marker: p_G = X_G_body location.")


def compose(a, b):
    return a[0] @ b[0], a[0] @ b[1] + a[1]


def inverse(a):
    return a[0].T, -a[0].T @ a[1]


def expected(model_desc, funcs, q):
    """numpy recomposition of every body's and joint frame's transform in ground (CONVENTION);
    `funcs[joint][i]` evaluates TransformAxis i of a CustomJoint (OpenSim's own Function)."""
    ident = (np.eye(3), np.zeros(3))
    bodies = {"ground": ident}
    joints = {}
    pending = dict(model_desc["joints"])
    while pending:
        for name, j in list(pending.items()):
            po, co = j["parent_offset"], j["child_offset"]
            if po["base"] not in bodies:
                continue
            x_pf = compose(bodies[po["base"]], (body_xyz(po["orientation"]),
                                                np.array(po["translation"])))
            if j["type"] == "CustomJoint":
                r, p = np.eye(3), np.zeros(3)
                for i, ax in enumerate(j["transform_axes"]):
                    a = np.array(ax["axis"]) / np.linalg.norm(ax["axis"])
                    v = funcs[name][i]([q[c] for c in ax["coordinates"]])
                    if i < 3:
                        r = r @ rot_axis(a, v)
                    else:
                        p = p + v * a
                x_joint = (r, p)
            else:
                x_joint = ident
            x_cf = compose(x_pf, x_joint)
            x_body = compose(x_cf, inverse((body_xyz(co["orientation"]),
                                            np.array(co["translation"]))))
            bodies[co["base"]] = x_body
            joints[name] = {"parent_in_ground": x_pf, "child_in_ground": x_cf,
                            "child_in_parent": x_joint}
            del pending[name]
    markers = {m: bodies[d["body"]][0] @ np.array(d["location"]) + bodies[d["body"]][1]
               for m, d in model_desc["markers"].items()}
    return bodies, joints, markers


def axis_function(ax):
    if not ax.hasFunction():
        return lambda args: 0.0
    f = ax.getFunction()

    def ev(args):
        return f.calcValue(osim.Vector(args)) if args else f.calcValue(osim.Vector(1, 0.0))
    return ev


def fk_goldens(model, name):
    state = model.initSystem()
    desc = model_info(model)
    funcs = {}
    for j in model.getJointSet():
        cj = osim.CustomJoint.safeDownCast(j)
        if cj is not None:
            st = cj.getSpatialTransform()
            funcs[j.getName()] = [axis_function(st.getTransformAxis(i)) for i in range(6)]
    coords = list(model.getCoordinateSet())
    rng = np.random.default_rng(FK_SEED)
    samples = []
    worst = 0.0
    for k in range(FK_SAMPLES):
        if k == 0:
            values = {c.getName(): c.getDefaultValue() for c in coords}
        else:
            values = {c.getName(): float(rng.uniform(c.getRangeMin(), c.getRangeMax()))
                      for c in coords}
        for c in coords:
            c.setValue(state, values[c.getName()], False)
        model.realizePosition(state)
        sample = {
            "coordinates": values,
            "markers_in_ground": {m.getName(): vec3(m.getLocationInGround(state))
                                  for m in model.getMarkerSet()},
            "bodies": {b.getName(): transform_json(b.getTransformInGround(state))
                       for b in model.getBodySet()},
            "joints": {},
        }
        for j in model.getJointSet():
            pf, cf = j.getParentFrame(), j.getChildFrame()
            sample["joints"][j.getName()] = {
                "parent_in_ground": transform_json(pf.getTransformInGround(state)),
                "child_in_ground": transform_json(cf.getTransformInGround(state)),
                "child_in_parent": transform_json(cf.findTransformBetween(state, pf)),
            }
        # The check.
        eb, ej, em = expected(desc, funcs, values)
        for b, x in sample["bodies"].items():
            worst = max(worst, diff(x, eb[b]))
        for jn, js in sample["joints"].items():
            for key, x in js.items():
                worst = max(worst, diff(x, ej[jn][key]))
        for m, p in sample["markers_in_ground"].items():
            worst = max(worst, float(np.abs(np.array(p) - em[m]).max()))
        samples.append(sample)
    assert worst < FK_TOL, f"{name}: convention check off by {worst}"
    return {"generator": GENERATOR, "case": name, "opensim_version": osim.__version__,
            "platform": platform.platform(), "seed": FK_SEED,
            "sampling": "sample 0: default coordinate values; then numpy "
                        "default_rng(seed).uniform(range_min, range_max) per coordinate, in "
                        "coordinate-set order",
            "units": "coordinates rad (rotational) or m (translational); lengths m",
            "model": desc, "samples": samples,
            "convention_check": {"max_abs_diff": worst, "tolerance": FK_TOL,
                                 "description": CONVENTION}}


def diff(x, e):
    return max(float(np.abs(np.array(x["rotation"]) - e[0]).max()),
               float(np.abs(np.array(x["origin"]) - e[1]).max()))


# ---------------------------------------------------------------- the conventions model

def conventions_model():
    """A three-body chain with what arm26 lacks: offset frames with non-zero orientations on
    both sides of each joint, CustomJoints turning about three non-orthogonal axes,
    coordinate-driven translations, and a Constant translation function."""
    model = osim.Model()
    model.setName("conventions")
    bodies = []
    for i, (mass, com) in enumerate([(2.0, [0.01, -0.12, 0.02]), (1.2, [-0.01, -0.1, 0.0]),
                                     (0.4, [0.0, -0.04, 0.01])]):
        b = osim.Body(f"b{i + 1}", mass, osim.Vec3(*com), osim.Inertia(0.01, 0.008, 0.012))
        model.addBody(b)
        bodies.append(b)
    parents = [model.getGround(), bodies[0], bodies[1]]
    specs = [
        # (parent offset translation, orientation, child offset translation, orientation,
        #  rotation axes, translation coordinates?, constant translation3)
        ([0.1, 1.2, -0.05], [0.3, -0.5, 0.2], [0.02, 0.05, -0.01], [-0.1, 0.25, 0.4],
         [[0.2, 0.1, 1.0], [1.0, 0.0, 0.1], [0.0, 1.0, 0.3]], True, None),
        ([0.01, -0.3, 0.02], [-0.2, 0.1, 0.6], [0.0, 0.04, 0.0], [0.5, 0.0, -0.3],
         [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], False, None),
        ([0.0, -0.25, 0.01], [0.05, 0.4, -0.15], [-0.01, 0.02, 0.005], [0.2, -0.35, 0.1],
         [[1.0, 0.2, 0.0], [0.0, 0.3, 1.0], [0.1, 1.0, 0.0]], False, 0.015),
    ]
    for k, (pt, po, ct, co, axes, trans, const) in enumerate(specs):
        jn = f"j{k + 1}"
        st = osim.SpatialTransform()
        for i in range(3):
            ax = st.updTransformAxis(i)
            ax.setCoordinateNames(osim.ArrayStr(f"{jn}_r{i + 1}", 1))
            ax.setAxis(osim.Vec3(*axes[i]))
            f = osim.LinearFunction(1.0, 0.0)
            f.thisown = False
            ax.setFunction(f)
        for i, a in enumerate("xyz"):
            ax = st.updTransformAxis(3 + i)
            ax.setAxis(osim.Vec3(*[1.0 if b == a else 0.0 for b in "xyz"]))
            if trans:
                ax.setCoordinateNames(osim.ArrayStr(f"{jn}_t{a}", 1))
                f = osim.LinearFunction(1.0, 0.0)
                f.thisown = False
                ax.setFunction(f)
            elif const is not None and i == 2:
                f = osim.Constant(const)
                f.thisown = False
                ax.setFunction(f)
        j = osim.CustomJoint(jn, parents[k], osim.Vec3(*pt), osim.Vec3(*po), bodies[k],
                             osim.Vec3(*ct), osim.Vec3(*co), st)
        model.addJoint(j)
    for k, loc in enumerate([[0.03, -0.05, 0.02], [-0.02, -0.2, 0.03], [0.04, -0.15, -0.02],
                             [0.01, -0.06, 0.03]]):
        body = bodies[[0, 0, 1, 2][k]]
        model.addMarker(osim.Marker(f"m{k + 1}", body, osim.Vec3(*loc)))
    model.finalizeConnections()
    state = model.initSystem()
    for c in model.getCoordinateSet():
        if c.getMotionType() == osim.Coordinate.Translational:
            c.setRangeMin(-0.05)
            c.setRangeMax(0.05)
        else:
            c.setRangeMin(-2.0)
            c.setRangeMax(2.0)
    del state
    return model


def run_conventions():
    d = os.path.join(HERE, "conventions")
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "conventions.osim")
    conventions_model().printToXML(path)
    fk = fk_goldens(load_model(path), "conventions")
    fk["model_file"] = "conventions.osim"
    write_json(os.path.join(d, "fk.json"), fk)
    return fk


def main():
    for name, case_dir, spec in cases(sys.argv[1:]):
        out = run_case(name, case_dir, spec)
        print(f"{name}: {out['timing']['frames']} frames, "
              f"{out['timing']['frames_per_s']:.1f} frames/s (best of {REPEATS}); "
              f"ik.mot vs solver {out['tool']['max_abs_diff_from_solver_deg']:.2e} deg")
        if "shipped_ik" in out:
            print("  vs shipped IK (deg):", out["shipped_ik"]["columns"])
        if "id" in out:
            print("  vs shipped ID:", out["id"]["shipped"]["columns"])
        if os.path.isfile(os.path.join(case_dir, "fk.json")) and spec["fk"]:
            with open(os.path.join(case_dir, "fk.json")) as f:
                print("  fk convention check:", json.load(f)["convention_check"]["max_abs_diff"])
    if not sys.argv[1:]:
        fk = run_conventions()
        print("conventions: fk convention check:", fk["convention_check"]["max_abs_diff"])


if __name__ == "__main__":
    main()
