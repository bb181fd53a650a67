"""Converters to and from kineticstoolkit ``TimeSeries`` (kineticstoolkit is optional and is
imported only here, when a converter is called)."""

from __future__ import annotations

from typing import Any, Dict

import numpy as np


def _ktk():
    try:
        import kineticstoolkit as ktk
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("this converter needs kineticstoolkit: pip install kineticstoolkit") from e
    return ktk


def c3d_to_timeseries(c3d) -> Dict[str, Any]:
    """``{"Points": TimeSeries, "Analogs": TimeSeries}`` as ``ktk.read_c3d`` returns them."""
    ktk = _ktk()
    points = ktk.TimeSeries(time=c3d.time)
    n = c3d.frames
    for i, label in enumerate(c3d.labels):
        p = np.ones((n, 4))
        p[:, :3] = c3d.points[:, i, :]
        p[np.isnan(p[:, 0]), 3] = np.nan
        name = label or f"point{i}"
        points.data[name] = p
        points.data_info[name] = {"Unit": "m" if c3d.to_metres is not None else c3d.point_units}
    analogs = ktk.TimeSeries(time=c3d.analog_time)
    for i, label in enumerate(c3d.analog_labels):
        name = label or f"analog{i}"
        analogs.data[name] = np.array(c3d.analogs[i])
        unit = c3d.analog_units[i] if i < len(c3d.analog_units) else ""
        analogs.data_info[name] = {"Unit": unit}
    for e in c3d.events:
        points.add_event(e["time"], e["label"])
        analogs.add_event(e["time"], e["label"])
    return {"Points": points, "Analogs": analogs}


def _unit(column: str) -> str:
    return column.rsplit("_", 1)[-1] if "_" in column else ""


def result_to_timeseries(result) -> Any:
    """One ``(N,)`` data array per column (``time_s`` becomes the time)."""
    ktk = _ktk()
    ts = ktk.TimeSeries(time=np.array(result.time))
    for c in result.column_names[1:]:
        ts.data[c] = np.array(result[c])
        ts.data_info[c] = {"Unit": {"deg": "deg", "N": "N", "Nm": "N·m"}.get(_unit(c), _unit(c))}
    return ts


def trial_from_timeseries(cls, points, analogs, name):
    """A ``TrialData`` from ktk ``TimeSeries`` of markers (``(N, 4)`` or ``(N, 3)``, metres)
    and analog channels (``(N,)``)."""
    t = np.asarray(points.time, dtype=float)
    if len(t) < 2:
        raise ValueError("points: a TimeSeries with at least two samples is needed")
    rate = 1.0 / float(np.median(np.diff(t)))
    labels = list(points.data)
    xyz = np.stack([np.asarray(points.data[k], dtype=float)[:, :3] for k in labels], axis=1)
    if analogs is None:
        return cls(xyz, labels, rate, name=name)
    ta = np.asarray(analogs.time, dtype=float)
    arate = 1.0 / float(np.median(np.diff(ta)))
    alabels = list(analogs.data)
    a = np.stack([np.asarray(analogs.data[k], dtype=float).reshape(len(ta)) for k in alabels])
    return cls(xyz, labels, rate, a, alabels, arate, name=name)
