"""Reads pyCGM2 4.2's Dempster table (its Plug-in Gait port) and writes it as JSON.

pyCGM2's `pyCGM2/Model/bodySegmentParameters.py` holds `Bsp.TABLE` (percent of body mass, COM
and radius of gyration in percent of segment length) and `Bsp.setParameters(label, length,
bodymass)`, which returns (mass, com, Ixx, Iyy, Izz) in pyCGM2's segment frame (Z the long
axis, pointing proximally). This script only imports that module (no C3D, no BTK), evaluates
`setParameters` for the arm segments at a test subject, and writes `pycgm2_dempster.json`
beside itself; `crates/bsp/src/tests.rs::dempster_matches_pycgm2` compares it with armdyn's
`dempster-plug-in-gait` table.

Rerun (CPython 3.11, pyCGM2 4.2 installed without its 2020 pins):

    python3 -m venv .venv && .venv/bin/pip install --no-deps pycgm2==4.2
    .venv/bin/pip install numpy
    .venv/bin/python crates/bsp/dev/dempster/check_pycgm2.py

pyCGM2's package `__init__` imports more than this module needs, so the module is loaded from
its file on its own, with a stand-in for the `pyCGM2.LOGGER` it refers to.
"""

import importlib.util
import json
import pathlib
import sys
import types

import numpy as np


def load_bsp():
    spec = importlib.util.find_spec("pyCGM2")
    root = pathlib.Path(spec.submodule_search_locations[0])
    stub = types.ModuleType("pyCGM2")
    stub.LOGGER = types.SimpleNamespace(logger=None)
    sys.modules["pyCGM2"] = stub
    path = root / "Model" / "bodySegmentParameters.py"
    s = importlib.util.spec_from_file_location("pycgm2_bsp", path)
    m = importlib.util.module_from_spec(s)
    s.loader.exec_module(m)
    version = None
    try:
        from importlib.metadata import version as v

        version = v("pycgm2")
    except Exception:
        pass
    return m.Bsp, str(path.relative_to(root.parent)), version


def main():
    bsp, source, version = load_bsp()
    out = {
        "source": source,
        "pycgm2_version": version,
        "note": "TABLE: percent of body mass, COM and radii in percent of segment length "
        "(sagittal, transversal, longitudinal); evaluated: setParameters(label, length_mm, "
        "bodymass_kg) -> mass kg, com mm (pyCGM2 frame, Z proximal), Ixx Iyy Izz kg*mm^2",
        "table": {},
        "evaluated": [],
    }
    for label in ["UpperArm", "ForeArm", "Hand", "Thorax"]:
        t = bsp.TABLE[label]
        out["table"][label] = {
            "mass_percent": float(t["mass"]),
            "com_percent": [float(x) for x in t["com"]],
            "radius_percent": [float(x) for x in t["inertia"]],
        }
    # A test subject: 85 kg, the pyCGM recording's right-arm lengths (mm). pyCGM2's hand length
    # is 2 * |WJC - HO| (cgm.py::_hand_Anatomicalcalibrate).
    body = 85.0
    for label, length in [("UpperArm", 274.578), ("ForeArm", 252.196), ("Hand", 2 * 90.096)]:
        mass, com, ixx, iyy, izz = bsp.setParameters(label, length, body)
        out["evaluated"].append(
            {
                "label": label,
                "length_mm": length,
                "bodymass_kg": body,
                "mass_kg": float(mass),
                "com_mm": [float(x) for x in np.asarray(com)],
                "inertia_kgmm2": [float(ixx), float(iyy), float(izz)],
            }
        )
    dest = pathlib.Path(__file__).with_name("pycgm2_dempster.json")
    dest.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {dest}")


if __name__ == "__main__":
    main()
