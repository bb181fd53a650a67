#!/usr/bin/env python3
"""OpenSim's inverse dynamics of a three-segment arm whose shoulder, elbow and wrist are
CustomJoints with the rotation axes of armdyn's angle sequences, for
crates/armdyn/tests/it/jcs_projection.rs (which runs without Python and compares armdyn's
`load_axes = "jcs-projection"` with what OpenSim reports here).

Run with OpenSim 4.6 from PyPI:

    python3 -m venv /tmp/osim && /tmp/osim/bin/pip install opensim
    /tmp/osim/bin/python crates/armdyn/dev/jcs_projection/opensim_id.py

Writes opensim_id.json and, per case, the InverseDynamicsTool's output <case>_id.sto beside
this script.

The model. Ground is the (static) thorax's lab; the shoulder centre is the origin. Each body's
frame is armdyn's anatomical frame of that segment (origin at its proximal joint centre, Y from
the distal to the proximal joint centre), with armdyn's mass, centre of mass and inertia tensor
about the centre of mass. Each joint is a CustomJoint: parent frame at the joint centre with the
parent's axes (the thorax's orientation in the lab for the shoulder), child frame = the child's
body frame; rotation1..3 about the axes a1, a2, a3 of the joint's sequence (OpenSim composes
them body-fixed: R = R_a1(q1)·R_a2(q2)·R_a3(q3), armdyn's convention), then translations along
the parent's X, Y, Z, held at 0, so that their generalized forces are the joint's reaction.

The motion. Every angle is q(t) = offset + amplitude·sin(2π t/period + phase) (degrees), the
`sine` profile of armdyn's profile.rs. Its exact q, q̇, q̈ go to InverseDynamicsSolver (what
InverseDynamicsTool runs per frame): that output is the golden one. The InverseDynamicsTool is
also run on the sampled coordinates (it fits splines and differentiates them); its distance
from the exact-kinematics solver is recorded, not used as the reference.

Recorded per case, per frame (JSON numbers, Python's shortest round-trip repr):
- `tau`: OpenSim's generalized forces per coordinate (N·m for rotations, N for translations):
  the load the parent side exerts on the child along/about each coordinate's axis;
- `rotation_axes` (every AXES_EVERY-th frame): OpenSim's own axis of each rotational coordinate in ground, found by setting that
  coordinate's speed to 1 (the others 0) and reading the child's angular velocity relative to
  the parent; and of each translational one, from the child origin's motion;
- `force_projection`: the joint force on the child in ground (from the translational
  generalized forces and their axes), dotted with the rotation axes.
"""
import json
import math
import os
import platform
import shutil
import tempfile

import numpy as np
import opensim as osim

osim.Logger.removeFileSink()
osim.Logger.setLevelString("warn")

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "opensim_id.json")

GRAVITY = [0.0, -9.81, 0.0]
LENGTHS = {"upper_arm": 0.26, "forearm": 0.22, "hand": 0.08}
# A child's arm (about 30 kg): masses, COM (body frame, m), inertia about the COM
# (body frame, kg·m²: xx, yy, zz, xy, xz, yz), with products of inertia so that no axis is
# principal.
SEGMENTS = {
    "upper_arm": {"mass_kg": 0.84, "com_m": [0.004, -0.15, 0.003],
                  "inertia": [4.4e-3, 0.9e-3, 4.1e-3, 1.1e-4, -0.6e-4, 0.8e-4]},
    "forearm": {"mass_kg": 0.48, "com_m": [-0.003, -0.10, 0.002],
                "inertia": [2.1e-3, 0.4e-3, 1.9e-3, -0.7e-4, 0.3e-4, 0.5e-4]},
    "hand": {"mass_kg": 0.18, "com_m": [0.002, -0.035, -0.004],
             "inertia": [2.1e-4, 0.9e-4, 1.7e-4, 0.2e-4, -0.1e-4, 0.15e-4]},
}
# Thorax (the shoulder joint's parent frame) in the lab: body-fixed X-Y-Z angles, rad
# (OpenSim's frame `orientation`; armdyn's Sequence XYZ).
THORAX_XYZ = [0.10, -0.25, 0.05]

RATE_HZ = 100.0
# The rotation axes are recorded at every AXES_EVERY-th frame (0, AXES_EVERY, ...).
AXES_EVERY = 5
DURATION_S = 2.0


def sine(offset, amplitude, period, phase):
    return {"offset_deg": offset, "amplitude_deg": amplitude, "period_s": period,
            "phase_deg": phase}


CASES = {
    # armdyn's default sequences.
    "zxy": {
        "sequences": {"shoulder": "ZXY", "elbow": "ZXY", "wrist": "ZXY"},
        "motion": {
            "shoulder": [sine(40, 50, 1.6, 0), sine(15, 20, 1.1, 30), sine(-10, 35, 1.3, 60)],
            "elbow": [sine(60, 45, 1.4, 20), sine(5, 4, 0.9, 0), sine(20, 40, 1.7, 90)],
            "wrist": [sine(0, 30, 0.8, 45), sine(-5, 15, 1.2, 10), sine(0, 5, 1.5, 0)],
        },
    },
    # The ISB humerothoracic Y-X-Y (Euler, elevation 35-105°), and a Cardan order whose
    # axes do not come in Z, X, Y order.
    "yxy_xzy": {
        "sequences": {"shoulder": "YXY", "elbow": "ZXY", "wrist": "XZY"},
        "motion": {
            "shoulder": [sine(30, 40, 1.5, 0), sine(70, 35, 1.2, 40), sine(-20, 40, 1.0, 70)],
            "elbow": [sine(70, 40, 1.3, 0), sine(8, 5, 1.1, 30), sine(30, 35, 1.6, 0)],
            "wrist": [sine(-5, 15, 1.1, 0), sine(10, 30, 0.9, 20), sine(0, 8, 1.4, 50)],
        },
    },
}

JOINTS = ["shoulder", "elbow", "wrist"]
BODIES = {"shoulder": "upper_arm", "elbow": "forearm", "wrist": "hand"}
PARENT_OFFSET = {"shoulder": [0.0, 0.0, 0.0],
                 "elbow": [0.0, -LENGTHS["upper_arm"], 0.0],
                 "wrist": [0.0, -LENGTHS["forearm"], 0.0]}
UNIT = {"X": [1.0, 0.0, 0.0], "Y": [0.0, 1.0, 0.0], "Z": [0.0, 0.0, 1.0]}


def s(v):
    return repr(float(v))


def angle(p, t):
    w = 2.0 * math.pi / p["period_s"]
    ph = math.radians(p["phase_deg"])
    a = math.radians(p["amplitude_deg"])
    x = w * t + ph
    return (math.radians(p["offset_deg"]) + a * math.sin(x), a * w * math.cos(x),
            -a * w * w * math.sin(x))


def rot(axis, q):
    c, sn = math.cos(q), math.sin(q)
    if axis == "X":
        return np.array([[1, 0, 0], [0, c, -sn], [0, sn, c]])
    if axis == "Y":
        return np.array([[c, 0, sn], [0, 1, 0], [-sn, 0, c]])
    return np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1]])


def coord_names(joint):
    return [f"{joint}_q{i}" for i in (1, 2, 3)] + [f"{joint}_t{a}" for a in "xyz"]


def linear():
    """q ↦ q. Disowned: the TransformAxis takes ownership (a Python-owned temporary would be
    freed under it)."""
    f = osim.LinearFunction(1.0, 0.0)
    f.thisown = False
    return f


def other_axes(used):
    """Axis letters for a TransformAxis slot with no coordinate, none collinear with `used`."""
    return [a for a in "XYZ" if a not in used]


def custom_joint(name, parent, location, orientation, child, rotations, translations):
    """A CustomJoint with `rotations` [(coordinate, axis letter)] and, if `translations`,
    coordinates <name>_tx/ty/tz along X, Y, Z; unused rotation slots get the remaining axes
    (OpenSim refuses collinear axes) and no coordinate (held at 0)."""
    st = osim.SpatialTransform()
    letters = [a for _, a in rotations]
    free = other_axes(letters)
    for i in range(3):
        ax = st.updTransformAxis(i)
        if i < len(rotations):
            ax.setCoordinateNames(osim.ArrayStr(rotations[i][0], 1))
            ax.setAxis(osim.Vec3(*UNIT[rotations[i][1]]))
            ax.setFunction(linear())
        else:
            ax.setAxis(osim.Vec3(*UNIT[free.pop(0)]))
    for i, a in enumerate("xyz"):
        ax = st.updTransformAxis(3 + i)
        ax.setAxis(osim.Vec3(*UNIT[a.upper()]))
        if translations:
            ax.setCoordinateNames(osim.ArrayStr(f"{translations}_t{a}", 1))
            ax.setFunction(linear())
    return osim.CustomJoint(name, parent, osim.Vec3(*location), osim.Vec3(*orientation),
                            child, osim.Vec3(0, 0, 0), osim.Vec3(0, 0, 0), st)


def build(case):
    """The model, and per joint the OpenSim frames whose relative motion each coordinate
    measures: {coordinate: (parent frame, child frame)}."""
    model = osim.Model()
    model.setName(case)
    model.setGravity(osim.Vec3(*GRAVITY))
    bodies = {}
    for name, p in SEGMENTS.items():
        i = p["inertia"]
        bodies[name] = osim.Body(name, p["mass_kg"], osim.Vec3(*p["com_m"]),
                                 osim.Inertia(i[0], i[1], i[2], i[3], i[4], i[5]))
        model.addBody(bodies[name])
    parents = {"shoulder": model.getGround(), "elbow": bodies["upper_arm"],
               "wrist": bodies["forearm"]}
    frames = {}
    for joint in JOINTS:
        seq = CASES[case]["sequences"][joint]
        names = coord_names(joint)
        rotations = list(zip(names[:3], seq))
        orient = THORAX_XYZ if joint == "shoulder" else [0.0, 0.0, 0.0]
        child = bodies[BODIES[joint]]
        if seq[0] != seq[2]:
            j = custom_joint(joint, parents[joint], PARENT_OFFSET[joint], orient, child,
                             rotations, joint)
            model.addJoint(j)
            for n in names:
                frames[n] = (j.getParentFrame(), j.getChildFrame())
        else:
            # An Euler sequence (a1 = a3): OpenSim refuses collinear axes in one CustomJoint,
            # so its first two rotations (and the translations) go to a massless intermediate
            # body and the third to a second CustomJoint, as OpenSim's shoulder models do.
            mid = osim.Body(f"{joint}_floating", 0.0, osim.Vec3(0), osim.Inertia(0, 0, 0))
            model.addBody(mid)
            bodies[mid.getName()] = mid
            j1 = custom_joint(joint, parents[joint], PARENT_OFFSET[joint], orient, mid,
                              rotations[:2], joint)
            j2 = custom_joint(f"{joint}_axial", mid, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], child,
                              rotations[2:], None)
            model.addJoint(j1)
            model.addJoint(j2)
            for n in names:
                frames[n] = (j1.getParentFrame(), j1.getChildFrame())
            frames[names[2]] = (j2.getParentFrame(), j2.getChildFrame())
    model.finalizeConnections()
    return model, frames


def q_at(case, t):
    """Per coordinate name: (q, u, udot) of the prescribed motion (translations 0)."""
    out = {}
    for joint in JOINTS:
        names = coord_names(joint)
        for i, p in enumerate(CASES[case]["motion"][joint]):
            out[names[i]] = angle(p, t)
        for n in names[3:]:
            out[n] = (0.0, 0.0, 0.0)
    return out


def vec3(v):
    return np.array([v.get(0), v.get(1), v.get(2)])


def run_case(case):
    model, joint_frames = build(case)
    state = model.initSystem()
    coords = {c.getName(): c for c in model.getCoordinateSet()}
    nu = state.getNU()
    ground = model.getGround()
    # Check: the shoulder's parent frame has armdyn's thorax orientation R = Rx·Ry·Rz.
    r_thorax = rot("X", THORAX_XYZ[0]) @ rot("Y", THORAX_XYZ[1]) @ rot("Z", THORAX_XYZ[2])
    model.realizePosition(state)
    pf = joint_frames["shoulder_q1"][0]
    r = pf.getTransformInGround(state).R()
    got = np.array([[r.get(i, j) for j in range(3)] for i in range(3)])
    assert np.abs(got - r_thorax).max() < 1e-15, got

    def u_order(values):
        """A per-coordinate dict as a Vector in the state's U order."""
        scratch = osim.State(state)
        for n, v in values.items():
            coords[n].setSpeedValue(scratch, v)
        return osim.Vector(scratch.getU())

    def per_coordinate(vec):
        scratch = osim.State(state)
        scratch.setU(vec)
        return {n: coords[n].getSpeedValue(scratch) for n in coords}

    solver = osim.InverseDynamicsSolver(model)
    n = int(round(DURATION_S * RATE_HZ)) + 1
    times = [k / RATE_HZ for k in range(n)]
    out_tau, out_axes, out_proj = {}, {}, {}
    for t in times:
        qs = q_at(case, t)
        for name, (q, u, _) in qs.items():
            coords[name].setValue(state, q, False)
            coords[name].setSpeedValue(state, u)
        state.setTime(t)
        model.realizeVelocity(state)
        tau = per_coordinate(solver.solve(state, u_order({k: v[2] for k, v in qs.items()})))
        # OpenSim's axes: one coordinate speed at 1, the others 0.
        axes = {}
        probe = osim.State(state)
        for name, (parent, child) in joint_frames.items():
            for m in coords:
                coords[m].setSpeedValue(probe, 0.0)
            coords[name].setSpeedValue(probe, 1.0)
            model.realizeVelocity(probe)
            if "_q" in name:
                axes[name] = (vec3(child.getAngularVelocityInGround(probe))
                              - vec3(parent.getAngularVelocityInGround(probe)))
            else:
                axes[name] = (vec3(child.getLinearVelocityInGround(probe))
                              - vec3(parent.getLinearVelocityInGround(probe)))
        proj = {}
        for joint in JOINTS:
            names = coord_names(joint)
            f_child = sum(tau[names[3 + a]] * axes[names[3 + a]] for a in range(3))
            proj[joint] = [float(axes[names[i]] @ f_child) for i in range(3)]
        for name, v in tau.items():
            out_tau.setdefault(name, []).append(v)
        for name, v in axes.items():
            if "_q" in name and len(out_tau[name]) % AXES_EVERY == 1:
                out_axes.setdefault(name, []).append([float(x) for x in v])
        for joint, v in proj.items():
            out_proj.setdefault(joint, []).append(v)
    tool = run_tool(case, model, times, out_tau)
    return {"times_s": times, "tau": out_tau, "rotation_axes": out_axes,
            "force_projection": out_proj, "tool": tool}


def run_tool(case, model, times, exact):
    """InverseDynamicsTool on the sampled coordinates (written to a temporary folder); its
    output <case>_id.sto is kept beside this script. Returns its largest distance from the
    exact-kinematics solver over the whole trial and over its middle 80 % (the splines' ends
    are free), relative to the coordinate's peak |τ|."""
    tmp = tempfile.mkdtemp()
    mot = os.path.join(tmp, f"{case}_coordinates.mot")
    names = [c.getName() for c in model.getCoordinateSet()]
    rows = []
    for t in times:
        qs = q_at(case, t)
        rows.append([t] + [math.degrees(qs[n][0]) if "_q" in n else qs[n][0] for n in names])
    with open(mot, "w") as f:
        f.write(f"{case}\nversion=1\nnRows={len(rows)}\nnColumns={len(names) + 1}\n"
                "inDegrees=yes\nendheader\n")
        f.write("\t".join(["time"] + names) + "\n")
        for r in rows:
            f.write("\t".join(repr(x) for x in r) + "\n")
    tool = osim.InverseDynamicsTool()
    tool.setModel(model)
    tool.setCoordinatesFileName(mot)
    tool.setLowpassCutoffFrequency(-1)
    tool.setStartTime(times[0])
    tool.setEndTime(times[-1])
    tool.setResultsDir(HERE)
    tool.setOutputGenForceFileName(f"{case}_id.sto")
    excluded = osim.ArrayStr()
    excluded.append("Muscles")
    tool.setExcludedForces(excluded)
    assert tool.run()
    table = osim.TimeSeriesTable(os.path.join(HERE, f"{case}_id.sto"))
    labels = list(table.getColumnLabels())
    got_t = np.array(table.getIndependentColumn())
    assert np.abs(got_t - np.array(times)).max() < 1e-12
    n = len(times)
    middle = slice(n // 10, n - n // 10)
    worst, worst_middle = 0.0, 0.0
    for name, ref in exact.items():
        suffix = "_moment" if "_q" in name else "_force"
        col = table.getDependentColumn(name + suffix).to_numpy()
        ref = np.array(ref)
        peak = np.abs(ref).max()
        worst = max(worst, np.abs(col - ref).max() / peak)
        worst_middle = max(worst_middle, np.abs(col - ref)[middle].max() / peak)
    shutil.rmtree(tmp)
    return {"file": f"{case}_id.sto", "labels": labels,
            "max_relative_to_solver": worst, "max_relative_to_solver_middle_80pct": worst_middle}


def main():
    out = {
        "generator": "crates/armdyn/dev/jcs_projection/opensim_id.py",
        "opensim": osim.__version__,
        "python": platform.python_version(),
        "gravity": GRAVITY,
        "lengths_m": LENGTHS,
        "segments": SEGMENTS,
        "thorax_xyz_rad": THORAX_XYZ,
        "rate_hz": RATE_HZ,
        "axes_every": AXES_EVERY,
        "cases": {},
    }
    for case, spec in CASES.items():
        out["cases"][case] = dict(spec, **run_case(case))
    with open(OUT, "w") as f:
        json.dump(out, f, separators=(",", ":"))
        f.write("\n")
    for case, c in out["cases"].items():
        print(case, {k: v for k, v in c["tool"].items() if k.startswith("max")})


if __name__ == "__main__":
    main()
