#!/usr/bin/env python3
"""Builds, with OpenSim's own API, the OpenSim model of an armdyn chain exported as JSON
(`ChainModel::to_json`), for the comparison of armdyn's chain solver with OpenSim's inverse
kinematics (crates/armdyn/tests/it/chain.rs).

Run with OpenSim 4.6 from PyPI, after the Rust export test wrote the case's inputs:

    cargo test -p armdyn --test it chain::export_the_virtual_lab_chain -- --ignored
    python3 -m venv /tmp/osim && /tmp/osim/bin/pip install opensim numpy
    /tmp/osim/bin/python crates/armdyn/dev/opensim_ik/chain_to_osim.py virtual_lab
    /tmp/osim/bin/python crates/armdyn/dev/opensim_ik/opensim_ik.py virtual_lab

Reads <case>/chain.json, writes <case>/model.osim. The mapping, one CustomJoint per body:
- a `fixed` step (a pure translation in armdyn's chains) is the joint's parent offset frame;
- `translation` steps with a coordinate are the SpatialTransform's translation axes, driven
  by a coordinate of that name (LinearFunction 1, 0); absent ones are Constant 0;
- a `ball` is three rotations about Z, X, Y (the Z-X-Y angles of armdyn's conventions §3.1),
  each driven by a coordinate `<ball>_fe`, `_aa`, `_rot`; the angles stay far from the
  sequence's gimbal lock (the middle angle) in the exported movements;
- `rotation` steps are the rotation axes in order, driven by their coordinate or Constant.
OpenSim composes a CustomJoint as Translation(Σ tᵢaᵢ, parent axes)·R1·R2·R3 (checked by
opensim_ik.py's conventions model): the translations before the rotations, as armdyn's chains
order them. Bodies get 1 kg (inverse kinematics does not use mass); coordinates are unclamped
with ranges wide enough never to bind; defaults are the chain's static-trial state.
"""
import json
import os
import sys

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))


def osim_name(n):
    return n.replace(" ", "_")


def build(chain):
    model = osim.Model()
    model.setName("armdyn_chain")
    model.setGravity(osim.Vec3(0, 0, 0))
    bodies = []
    defaults = {}
    state = chain["state"]
    for c, v in zip(chain["coordinates"], state["q"]):
        defaults[c["name"]] = v
    for b, angles in zip(chain["balls"], state["balls_zxy"]):
        for k, v in zip(["fe", "aa", "rot"], angles):
            defaults[f"{osim_name(b)}_{k}"] = v
    for b in chain["bodies"]:
        body = osim.Body(osim_name(b["name"]), 1.0, osim.Vec3(0, 0, 0), osim.Inertia(0.01, 0.01, 0.01))
        model.addBody(body)
        bodies.append(body)
        st = osim.SpatialTransform()
        rotations = []  # (axis, coordinate name or None, constant)
        translations = {}
        offset = [0.0, 0.0, 0.0]
        for step in b["steps"]:
            (kind, v), = step.items()
            if kind == "fixed":
                assert v["rotation"] == [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "a fixed step turns"
                offset = v["translation"]
            elif kind == "translation":
                axis = v["axis"].index(1.0)
                name = chain["coordinates"][v["drive"]["coordinate"]]["name"]
                assert not rotations, "a translation after a rotation"
                translations[axis] = name
            elif kind == "ball":
                ball = osim_name(chain["balls"][v])
                for axis, k in [([0, 0, 1], "fe"), ([1, 0, 0], "aa"), ([0, 1, 0], "rot")]:
                    rotations.append((axis, f"{ball}_{k}", None))
            else:
                d = v["drive"]
                if "coordinate" in d:
                    assert d["scale"] == 1.0 and d["offset"] == 0.0
                    rotations.append((v["axis"], chain["coordinates"][d["coordinate"]]["name"], None))
                else:
                    rotations.append((v["axis"], None, d["constant"]))
        assert len(rotations) == 3, b["name"]
        for i, (axis, coord, const) in enumerate(rotations):
            ax = st.updTransformAxis(i)
            ax.setAxis(osim.Vec3(*axis))
            if coord is not None:
                ax.setCoordinateNames(osim.ArrayStr(coord, 1))
                f = osim.LinearFunction(1.0, 0.0)
            else:
                f = osim.Constant(const)
            f.thisown = False
            ax.setFunction(f)
        for i in range(3):
            ax = st.updTransformAxis(3 + i)
            ax.setAxis(osim.Vec3(*[1.0 if j == i else 0.0 for j in range(3)]))
            f = osim.Constant(0.0)
            if i in translations:
                ax.setCoordinateNames(osim.ArrayStr(translations[i], 1))
                f = osim.LinearFunction(1.0, 0.0)
            f.thisown = False
            ax.setFunction(f)
        parent = model.getGround() if b["parent"] is None else bodies[b["parent"]]
        j = osim.CustomJoint(osim_name(b["joint"]).replace("(", "").replace(")", ""), parent,
                             osim.Vec3(*offset), osim.Vec3(0, 0, 0), body, osim.Vec3(0, 0, 0),
                             osim.Vec3(0, 0, 0), st)
        model.addJoint(j)
    for m in chain["markers"]:
        model.addMarker(osim.Marker(m["name"], bodies[m["body"]], osim.Vec3(*m["local"])))
    model.finalizeConnections()
    model.initSystem()
    for c in model.getCoordinateSet():
        c.setRangeMin(-100.0)
        c.setRangeMax(100.0)
        c.set_clamped(False)
        c.setDefaultValue(defaults[c.getName()])
    return model


def main():
    for case in sys.argv[1:] or ["virtual_lab"]:
        d = os.path.join(HERE, case)
        with open(os.path.join(d, "chain.json")) as f:
            chain = json.load(f)
        model = build(chain)
        model.printToXML(os.path.join(d, "model.osim"))
        print(f"{case}: model.osim with {model.getNumBodies()} bodies, "
              f"{model.getNumCoordinates()} coordinates, {model.getMarkerSet().getSize()} markers")


if __name__ == "__main__":
    main()
