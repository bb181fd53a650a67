"""``armdyn.read_c3d`` and the :class:`C3d` it returns."""

from __future__ import annotations

import os
import warnings as _warnings
from typing import Any, Dict, List, Optional, Union

import numpy as np

from . import _armdyn
from ._errors import ArmdynWarning

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["C3d", "read_c3d", "write_c3d"]


class C3d:
    """What a C3D file holds, as numpy arrays and plain Python values.

    The layout is time-first, as in kineticstoolkit's ``TimeSeries`` and pandas (row = frame),
    rather than ezc3d's ``(4, markers, frames)``; lengths are metres whatever ``POINT:UNITS``
    says. The arrays are the reader's own buffers (no copy): ``points`` is a strided view.

    Attributes:
        path: the file.
        labels: point labels (``POINT:LABELS``, ``LABELS2``...), ``""`` where missing.
        descriptions: point descriptions.
        point_rate: frame rate, Hz.
        first_frame: number of the first frame (1-based, as stored).
        points: ``(frames, markers, 3)`` float64, metres, NaN where a marker is missing.
            When ``POINT:UNITS`` is unknown and ``units`` was not given, the stored values
            (``to_metres`` is then ``None`` and a warning says so).
        residuals: ``(frames, markers)`` float32, ``-1`` where the sample is invalid.
        camera_masks: ``(frames, markers)`` uint8, the 7-bit camera byte.
        point_units: ``POINT:UNITS`` as stored; ``to_metres``: metres per stored unit.
        analogs: ``(channels, samples)`` float64, scaled by
            ``(raw - OFFSET) * SCALE * GEN_SCALE``.
        analog_labels, analog_units, analog_descriptions: per channel.
        analog_rate: ``ANALOG:RATE`` (or the header's), Hz.
        analog_samples_per_frame: analog samples per point frame.
        force_platforms: one dict per plate: ``type``, ``corners`` (4, 3), ``origin``,
            ``channels``, ``cal_matrix``, ``axes``, ``centre``, and per analog sample
            ``force``, ``moment``, ``centre_of_pressure``, ``free_moment`` (samples, 3) in lab
            axes (lengths in the file's units, forces in the channels').
        events: one dict per event: ``label``, ``context``, ``description``, ``time`` (s),
            ``source`` (``header`` or ``event_group``).
        parameters: ``{group: {name: value}}``; numbers as numpy arrays shaped by the
            parameter's dimensions (first dimension fastest, as ezc3d shows them), a scalar for
            a parameter without dimensions; characters as a string or a list of strings.
        header: a few header fields (``processor``, ``point_count``, ``first_frame``...).
        warnings: the reader's warnings (recoverable oddities), one line each.
    """

    path: str
    labels: List[str]
    descriptions: List[str]
    point_rate: float
    first_frame: int
    points: np.ndarray
    residuals: np.ndarray
    camera_masks: np.ndarray
    point_units: str
    to_metres: Optional[float]
    point_scale: float
    analogs: np.ndarray
    analog_labels: List[str]
    analog_units: List[str]
    analog_descriptions: List[str]
    analog_rate: float
    analog_layout_rate: float
    analog_samples_per_frame: int
    force_platforms: List[Dict[str, Any]]
    events: List[Dict[str, Any]]
    parameters: Dict[str, Dict[str, Any]]
    header: Dict[str, Any]
    warnings: List[str]

    def __init__(self, fields: Dict[str, Any]) -> None:
        self.__dict__.update(fields)

    @property
    def frames(self) -> int:
        """Number of frames."""
        return int(self.points.shape[0])

    @property
    def time(self) -> np.ndarray:
        """Frame times, s (0 at the first frame)."""
        return np.arange(self.frames) / self.point_rate if self.point_rate > 0 else np.full(self.frames, np.nan)

    @property
    def analog_time(self) -> np.ndarray:
        """Analog sample times, s (0 at the first frame)."""
        n = self.analogs.shape[1]
        rate = self.analog_layout_rate
        return np.arange(n) / rate if rate > 0 else np.full(n, np.nan)

    def point(self, label: str) -> np.ndarray:
        """The ``(frames, 3)`` trajectory of one marker (a view), by exact label, then ignoring
        case, then ignoring a ``Subject:`` prefix."""
        return self.points[:, _index(self.labels, label), :]

    def analog(self, label: str) -> np.ndarray:
        """The samples of one analog channel (a view), matched like :meth:`point`."""
        return self.analogs[_index(self.analog_labels, label)]

    def to_dict(self) -> Dict[str, Any]:
        """Every field as a plain dict."""
        return dict(self.__dict__)

    def to_timeseries(self) -> Dict[str, Any]:
        """kineticstoolkit ``TimeSeries`` (needs kineticstoolkit): ``{"Points": ts,
        "Analogs": ts}`` as ``ktk.read_c3d`` returns, points as ``(N, 4)`` homogeneous
        arrays in metres, events copied."""
        from ._ktk import c3d_to_timeseries

        return c3d_to_timeseries(self)

    def __repr__(self) -> str:
        return (
            f"C3d({self.path!r}: {self.frames} frames x {len(self.labels)} markers at "
            f"{self.point_rate:g} Hz, {len(self.analog_labels)} analog channels at "
            f"{self.analog_rate:g} Hz, {len(self.force_platforms)} force platforms, "
            f"{len(self.events)} events, {len(self.warnings)} warnings)"
        )


def _index(labels: List[str], label: str) -> int:
    if label in labels:
        return labels.index(label)
    low = label.lower()
    for i, l in enumerate(labels):
        if l.lower() == low:
            return i
    strip = low.split(":")[-1]
    for i, l in enumerate(labels):
        if l.lower().split(":")[-1] == strip:
            return i
    raise KeyError(label)


def read_c3d(path: PathLike, strict: bool = False, units: Optional[str] = None, warn: bool = True) -> C3d:
    """Reads a C3D file (Intel, DEC or SGI; integer or float; any vendor's oddities).

    Args:
        path: the file.
        strict: refuse recoverable oddities (raise :class:`armdyn.C3dError`) instead of
            warning about them.
        units: the point unit (``"mm"``, ``"cm"``, ``"m"``) to use when ``POINT:UNITS`` is
            missing or unknown.
        warn: also issue the reader's warnings as Python warnings (:class:`ArmdynWarning`).

    Returns:
        a :class:`C3d`; its arrays are the reader's buffers, handed over without a copy.

    Raises:
        armdyn.C3dError: the file cannot be decoded (``.file``, ``.offset``, ``.parameter``).
        armdyn.FileError: the file cannot be read.
    """
    c = C3d(_armdyn.read_c3d(os.fspath(path), strict, units))
    if c.to_metres is None:
        c.warnings.append(
            f"POINT:UNITS {c.point_units!r} is not a known length unit: points are in the file's units (pass units=)"
        )
    if warn:
        for w in c.warnings:
            _warnings.warn(f"{c.path}: {w}", ArmdynWarning, stacklevel=2)
    return c


def write_c3d(
    path: PathLike,
    points: Any,
    labels: List[str],
    rate: float,
    analogs: Any = None,
    analog_labels: Optional[List[str]] = None,
    analog_units: Optional[List[str]] = None,
    analog_rate: Optional[float] = None,
    units: str = "mm",
    events: Optional[List[tuple]] = None,
) -> None:
    """Writes a C3D file (Intel, float storage).

    Args:
        path: the file (written atomically).
        points: ``(frames, markers, 3)`` positions in metres, NaN where missing.
        labels: one per marker.
        rate: frame rate, Hz.
        analogs: ``(channels, samples)``, ``samples = frames * analog_rate / rate``.
        analog_labels, analog_units: one per channel.
        analog_rate: Hz (an integer multiple of ``rate``; default ``rate``).
        units: the ``POINT:UNITS`` to store (``"mm"``, ``"cm"`` or ``"m"``).
        events: ``(label, time_s)`` pairs.
    """
    _armdyn.write_c3d(
        os.fspath(path),
        np.asarray(points, dtype=np.float64),
        list(labels),
        float(rate),
        None if analogs is None else np.asarray(analogs, dtype=np.float64),
        list(analog_labels or []),
        list(analog_units or []),
        analog_rate,
        units,
        [(str(l), float(t)) for l, t in (events or [])],
    )
