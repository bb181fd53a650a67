"""``armdyn.analyze``, its inputs (:class:`TrialData`) and its results (:class:`TrialResult`)."""

from __future__ import annotations

import os
import warnings as _warnings
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _armdyn
from ._c3d import C3d
from ._errors import ArmdynWarning, ConfigError

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["TrialData", "TrialResult", "analyze"]


class TrialData:
    """A trial held in memory: marker trajectories and, optionally, analog channels.

    Args:
        points: ``(frames, markers, 3)`` positions in metres in the lab frame, NaN where a
            marker is missing (any float array; not copied when already float64).
        labels: one label per marker (the subject file's ``[labels]`` map canonical names to
            these; Vicon ``Subject:`` prefixes are resolved).
        rate: frame rate, Hz.
        analogs: ``(channels, samples)`` analog samples (the force/torque sensor's channels),
            at ``analog_rate``, an integer multiple of ``rate``; ``None`` without a sensor.
        analog_labels: one label per channel (the sensor's ``channels`` name them).
        analog_rate: Hz (default: ``rate``).
        name: the trial's name in results and messages (default ``"trial"``).
        warnings: warnings to carry into the results (e.g. a reader's).
        first_frame: the number of the first frame, as the source counts them (C3D: usually
            1); frame numbers in warnings, ``frames=`` and the summary use it.

    The arrays are converted once, here, into armdyn's own layout (per marker, per frame),
    which ``analyze`` then reads as the Rust API does: later changes to the arrays given are
    not seen (``points`` and ``analogs`` are read-only views of them).
    """

    def __init__(
        self,
        points: Any,
        labels: Sequence[str],
        rate: float,
        analogs: Any = None,
        analog_labels: Optional[Sequence[str]] = None,
        analog_rate: Optional[float] = None,
        name: str = "trial",
        warnings: Optional[Sequence[str]] = None,
        first_frame: int = 1,
        _native: Any = None,
    ) -> None:
        self.points = np.asarray(points, dtype=np.float64)
        if self.points.ndim != 3 or self.points.shape[2] != 3:
            raise ValueError(f"points: shape {self.points.shape} is not (frames, markers, 3)")
        self.labels = [str(l) for l in labels]
        if len(self.labels) != self.points.shape[1]:
            raise ValueError(f"labels: {len(self.labels)} labels for {self.points.shape[1]} markers")
        self.rate = float(rate)
        self.analogs = None if analogs is None else np.asarray(analogs, dtype=np.float64)
        if self.analogs is not None and self.analogs.ndim != 2:
            raise ValueError(f"analogs: shape {self.analogs.shape} is not (channels, samples)")
        self.analog_labels = [str(l) for l in (analog_labels or [])]
        if self.analogs is not None and len(self.analog_labels) != self.analogs.shape[0]:
            raise ValueError(
                f"analog_labels: {len(self.analog_labels)} labels for {self.analogs.shape[0]} channels"
            )
        self.analog_rate = float(analog_rate) if analog_rate is not None else self.rate
        self.name = str(name)
        self.warnings = list(warnings or [])
        self.first_frame = int(first_frame)
        # NativeData copies fallibly: MemoryError (the interpreter still running) where the
        # copy cannot be had.
        self._data = _native if _native is not None else _armdyn.NativeData(
            self.name,
            self.points,
            self.labels,
            self.rate,
            self.analogs,
            self.analog_labels,
            self.analog_rate,
            self.warnings,
            self.first_frame,
        )
        self.points = self.points.view()
        self.points.flags.writeable = False
        if self.analogs is not None:
            self.analogs = self.analogs.view()
            self.analogs.flags.writeable = False

    @classmethod
    def from_c3d(cls, c3d: C3d, name: Optional[str] = None) -> "TrialData":
        """The markers and analog channels of a :class:`C3d` (no copy), as the analysis of
        the file itself would take them (analog rate from the data layout)."""
        return cls(
            c3d.points,
            c3d.labels,
            c3d.point_rate,
            c3d.analogs if len(c3d.analog_labels) else None,
            c3d.analog_labels,
            c3d.analog_layout_rate,
            name=name if name is not None else c3d.path,
            warnings=[w for w in c3d.warnings if not w.startswith("POINT:UNITS ")],
            first_frame=c3d.first_frame,
        )

    @classmethod
    def from_timeseries(
        cls, points: Any, analogs: Any = None, name: str = "trial"
    ) -> "TrialData":
        """From kineticstoolkit ``TimeSeries``: ``points`` with one ``(N, 4)`` (or ``(N, 3)``)
        array per marker in metres, ``analogs`` with one ``(N,)`` array per channel."""
        from ._ktk import trial_from_timeseries

        return trial_from_timeseries(cls, points, analogs, name)

    @property
    def frames(self) -> int:
        """Number of frames."""
        return int(self.points.shape[0])

    def __repr__(self) -> str:
        a = "" if self.analogs is None else f", {self.analogs.shape[0]} analog channels at {self.analog_rate:g} Hz"
        return f"TrialData({self.name!r}: {self.frames} frames x {len(self.labels)} markers at {self.rate:g} Hz{a})"


class TrialResult(Mapping[str, np.ndarray]):
    """One analysed trial: the CSV's columns as numpy arrays, and its quality, warnings and
    JSON summary.

    It is a read-only mapping from column name (as in ``<trial>.csv``: ``time_s``, ``frame``,
    ``r_shoulder_angle_fe_deg``, ``r_shoulder_force_fe_N``...) to a ``(frames,)`` array, so
    ``result["r_elbow_moment_fe_Nm"]``, ``list(result)`` and ``dict(result)`` work. Values are
    float64 as computed (the CSV rounds them to float32), NaN where the CSV has an empty cell.

    Attributes:
        name: the trial's name (its file stem).
        file: the trial file (or the in-memory trial's name).
        column_names: the columns in CSV order.
        values: ``(frames, columns)`` float64, every column; ``result[c]`` are views of it.
        time: frame times, s (the ``time_s`` column: the file's own clock, a TRC file's
            ``Time``, a C3D file's ``(frame - 1) / rate``); ``result["frame"]`` are the frame
            numbers as the file counts them.
        summary: the JSON summary (``<trial>.json``) as a dict: peaks and ranges per column,
            tracking quality, suggested low-pass cutoff, warnings.
        quality: per tracked segment, ``segment``, ``tracked_frames``, ``mean_residual_mm``,
            ``max_residual_mm``, ``reconstructed_frames`` (posed from fewer than 3 of its own
            markers)...
        warnings: calibration and trial warnings, one line each (as the command line prints
            them).
        warning_records: the same as typed records: ``kind`` (``gap-cubic-filled``,
            ``gimbal-lock``...), ``message`` and, where known, ``file``, ``side``,
            ``segment``, ``markers``, ``frames`` (first/last as the file counts them, and
            times).
        trial_warnings: the trial's own warnings (``scope`` ``"trial"``; the subject's, shared by
            its trials, have ``"subject"``).
        uncertainty: with the subject file's ``[uncertainty] draws``, the Monte Carlo bands'
            summary (as ``<trial>_mc.json``: draws, seed, the dominant source per joint), as
            ``armdyn analyze`` makes it; else ``None``.
    """

    def __init__(self, d: Dict[str, Any]) -> None:
        self.name: str = d["name"]
        self.file: str = d["file"]
        self.column_names: List[str] = list(d["column_names"])
        self.values: np.ndarray = d["values"]
        self.summary: Dict[str, Any] = d["summary"]
        self._native = d["native"]
        self._index = {c: i for i, c in enumerate(self.column_names)}
        self.warning_records: List[Dict[str, Any]] = list(self.summary["warnings"])
        self.warnings: List[str] = [w["message"] for w in self.warning_records]
        self.trial_warnings: List[str] = [
            w["message"] for w in self.warning_records if w["scope"] == "trial"
        ]
        self.quality: List[Dict[str, Any]] = self.summary["segments"]
        self.uncertainty: Optional[Dict[str, Any]] = d.get("uncertainty")

    def __getitem__(self, column: str) -> np.ndarray:
        try:
            return self.values[:, self._index[column]]
        except KeyError:
            raise KeyError(f"{column!r} is not a column of {self.name} (see .column_names)") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self.column_names)

    def __len__(self) -> int:
        return len(self.column_names)

    @property
    def time(self) -> np.ndarray:
        """Frame times, s."""
        return self["time_s"]

    @property
    def frames(self) -> int:
        """Number of frames."""
        return int(self.values.shape[0])

    @property
    def columns(self) -> Dict[str, np.ndarray]:
        """``{column: array}`` in CSV order (views of :attr:`values`)."""
        return {c: self[c] for c in self.column_names}

    def to_pandas(self, index: Optional[str] = None):
        """A pandas ``DataFrame`` with the CSV's columns (pandas is imported here, and only
        here). ``index="time_s"`` makes time the index."""
        import pandas as pd

        df = pd.DataFrame(self.values, columns=self.column_names)
        return df.set_index(index) if index else df

    def to_timeseries(self):
        """A kineticstoolkit ``TimeSeries`` (needs kineticstoolkit): one ``(N,)`` data array
        per column, units in ``data_info``."""
        from ._ktk import result_to_timeseries

        return result_to_timeseries(self)

    def write(self, out: PathLike) -> Dict[str, Any]:
        """Writes ``<name>.csv``, ``<name>.sto`` and ``<name>.json`` into ``out`` (created if
        needed) with the command line's own writer; returns the JSON summary."""
        return self._native.write(os.fspath(out))

    def __repr__(self) -> str:
        return f"TrialResult({self.name!r}: {self.frames} frames x {len(self.column_names)} columns, {len(self.warnings)} warnings)"


TrialInput = Union[PathLike, TrialData, C3d]


def _input(x: Any) -> Any:
    if isinstance(x, TrialData):
        return x._data
    if isinstance(x, C3d):
        return TrialData.from_c3d(x)._data
    if isinstance(x, (str, os.PathLike)):
        return os.fspath(x)
    raise TypeError(f"a trial is a path, an armdyn.TrialData or an armdyn.C3d, not {type(x).__name__}")


def analyze(
    subject: Any,
    static: Optional[TrialInput] = None,
    trials: Union[TrialInput, Sequence[TrialInput], None] = None,
    *,
    functional: Optional[TrialInput] = None,
    shoulder_sequence: Optional[str] = None,
    elbow_sequence: Optional[str] = None,
    wrist_sequence: Optional[str] = None,
    sc_sequence: Optional[str] = None,
    load_axes: Optional[str] = None,
    units: Optional[str] = None,
    frames: Optional[Tuple[int, int]] = None,
    time: Optional[Tuple[float, float]] = None,
    static_frames: Optional[Tuple[int, int]] = None,
    warn: bool = True,
) -> List[TrialResult]:
    """Calibrates the subject on the static trial (or, for a subject posed from the trials,
    builds its model from the first trial's poses), then analyses every trial (in parallel,
    without the GIL): joint angles and the net wrist, elbow and shoulder loads.

    ``analyze(subject, static, trials)`` for the marker model (a static calibration);
    ``analyze(subject, None, trials)`` or ``analyze(subject, trials=trials)`` for a subject
    whose trials pose the segments (:attr:`Subject.posed`: a ``[poses]`` table or
    ``preset = "theia3d"``, Theia3D/Visual3D ROTATION poses; ``[plug_in_gait]`` or
    ``preset = "plug-in-gait-upper"``, Plug-in Gait's upper body built from the markers in
    every frame), as the command line's ``armdyn analyze`` without ``--static``.

    Args:
        subject: an :class:`armdyn.Subject` (or a path to a subject file).
        static: the static calibration trial: a C3D/TRC path, a :class:`TrialData` or a
            :class:`C3d`; ``None`` for a posed subject (which refuses one).
        trials: one dynamic trial or a list of them (paths, :class:`TrialData`, :class:`C3d`;
            a posed subject's trials are paths, their poses being read from the files, and
            its upper arm and forearm lengths come from the first trial).
        functional: the functional trial for ``shoulder_centre = "score"`` (default: the
            subject file's ``[processing] functional_trial``); refused for a posed subject.
        shoulder_sequence, elbow_sequence, wrist_sequence, sc_sequence: angle sequences
            (``"ZXY"``, ISB ``"YXY"``... any of the 12), as the command line's flags.
        load_axes: ``"distal"``, ``"proximal"``, ``"jcs"`` or ``"jcs-projection"`` (overrides the subject file).
        units: the point unit for files without a known ``POINT:UNITS`` (and, for poses, the
            ROTATION translations').
        frames: analyse only frames ``(first, last)`` of each trial, as the file counts them
            (``--frames``); ``time_s`` stays the uncropped file's time.
        time: analyse only the frames in ``(start, end)`` seconds (``--time``).
        static_frames: calibrate on frames ``(first, last)`` of the static trial
            (``--static-frames``; default its stillest window); refused for a posed subject.
        warn: issue the warnings as Python warnings (:class:`ArmdynWarning`) too.

    Returns:
        one :class:`TrialResult` per trial, in order.

    Raises:
        armdyn.ConfigError, armdyn.C3dError, armdyn.MarkerError, armdyn.KinematicsError,
        armdyn.SensorError, armdyn.FileError, armdyn.AnalysisError: the first trial (in
        order) that failed, with the command line's message. A static trial given for a
        posed subject, or missing for one calibrated from it, and ``functional``,
        ``static_frames`` or an in-memory trial for a posed subject, are a
        :class:`ConfigError` whose ``.key`` names the argument (``static``, ``functional``,
        ``static_frames``, ``trials``).
    """
    from ._api import Subject

    if not isinstance(subject, Subject):
        subject = Subject.from_file(os.fspath(subject))
    if trials is None:
        hint = (
            " (a posed subject takes no static trial: analyze(subject, None, trials) or analyze(subject, trials=trials))"
            if subject.posed and static is not None
            else ""
        )
        raise ConfigError(f"trials: no trials given{hint}", subject.path, key="trials")
    if isinstance(trials, (str, os.PathLike, TrialData, C3d)):
        trials = [trials]
    sequences = [
        (joint, s)
        for joint, s in (
            ("shoulder", shoulder_sequence),
            ("elbow", elbow_sequence),
            ("wrist", wrist_sequence),
            ("sc", sc_sequence),
        )
        if s is not None
    ]
    if frames is not None and time is not None:
        raise ConfigError("frames and time: give one of them", key="frames")
    crop = None
    if frames is not None:
        crop = (f"{int(frames[0])}:{int(frames[1])}", False)
    elif time is not None:
        crop = (f"{float(time[0])!r}:{float(time[1])!r}", True)
    calibration, dicts = _armdyn.analyze(
        subject,
        None if static is None else _input(static),
        [_input(t) for t in trials],
        None if functional is None else _input(functional),
        sequences,
        load_axes,
        units,
        crop,
        None if static_frames is None else (int(static_frames[0]), int(static_frames[1])),
    )
    results = [TrialResult(d) for d in dicts]
    if warn:
        for w in calibration:
            _warnings.warn(w["message"], ArmdynWarning, stacklevel=2)
        for r in results:
            for w in r.trial_warnings:
                _warnings.warn(w, ArmdynWarning, stacklevel=2)
    return results
