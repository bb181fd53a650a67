"""``Subject``, ``bsp``, ``simulate``, ``study``, ``synth`` and ``virtual_lab``."""

from __future__ import annotations

import os
import warnings as _warnings
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _armdyn
from ._analysis import TrialData
from ._errors import ArmdynWarning

PathLike = Union[str, "os.PathLike[str]"]

Subject = _armdyn.Subject

__all__ = ["Subject", "bsp", "demo_cohort", "simulate", "Simulation", "study", "StudyResult", "synth", "virtual_lab", "VirtualLab"]


def _config(config: Any):
    """(text or path, is_path) of a configuration argument: a path to an existing file (or a
    PathLike), else TOML text."""
    if config is None:
        return None, False
    if isinstance(config, os.PathLike):
        return os.fspath(config), True
    if isinstance(config, str):
        if "\n" not in config and "=" not in config and (config.endswith(".toml") or os.path.isfile(config)):
            return config, True
        return config, False
    raise TypeError(f"config is a path or TOML text, not {type(config).__name__}")


def bsp(mass_kg: float, height_m: float, sex: str, table: str = "de-leva") -> Dict[str, Any]:
    """Body segment parameters of a subject, segment lengths from stature (``armdyn bsp
    --json``).

    Args:
        mass_kg: body mass, kg.
        height_m: stature, m.
        sex: ``"male"`` or ``"female"``.
        table: ``"de-leva"`` (default), ``"zatsiorsky-seluyanov"``,
            ``"zatsiorsky-seluyanov-scaled"`` or ``"dumas-2007"``.

    Returns:
        ``{"table", "upper_arm", "forearm", "hand", "thorax", "warnings"}``; each segment a
        dict of ``mass_kg``, ``com_m``, inertia and ``length_m``.

    Raises:
        armdyn.ConfigError: a value outside what the table accepts (``.key`` names it).
    """
    return _armdyn.bsp(float(mass_kg), float(height_m), sex, table)


class Simulation:
    """A prescribed-motion simulation (``armdyn simulate``): ``simulation.csv`` as arrays.

    Attributes:
        column_names: ``iro_deg``, ``time_s``, the angles, then the 36 load columns.
        values: ``(rows, columns)``, one run after the other.
        iro_deg: the internal rotations simulated.
        peaks: per run, the peak shoulder force components (``fe_n``, ``aa_n``, ``rot_n``,
            ``magnitude_n``).
        peak_table: the command line's table of those peaks.
        bsp: the body segment parameters used; ``warnings`` theirs.
        files: the files written (with ``out``).
    """

    def __init__(self, d: Dict[str, Any]) -> None:
        self.column_names: List[str] = list(d["column_names"])
        self.values: np.ndarray = d["values"]
        self.iro_deg: List[float] = d["iro_deg"]
        self.peaks: List[Dict[str, float]] = d["peaks"]
        self.peak_table: str = d["peak_table"]
        self.bsp: Dict[str, Any] = d["bsp"]
        self.warnings: List[str] = d["warnings"]
        self.files: List[str] = d.get("files", [])
        self._index = {c: i for i, c in enumerate(self.column_names)}

    def __getitem__(self, column: str) -> np.ndarray:
        return self.values[:, self._index[column]]

    @property
    def columns(self) -> Dict[str, np.ndarray]:
        """``{column: array}`` over all runs."""
        return {c: self[c] for c in self.column_names}

    def run(self, iro_deg: float) -> Dict[str, np.ndarray]:
        """The columns of the run at one internal rotation."""
        rows = self.values[:, 0] == iro_deg
        if not rows.any():
            raise KeyError(f"no run at iro_deg = {iro_deg} (runs: {self.iro_deg})")
        return {c: self.values[rows, i] for i, c in enumerate(self.column_names)}

    def to_pandas(self):
        """A pandas ``DataFrame`` of ``simulation.csv`` (pandas imported lazily)."""
        import pandas as pd

        return pd.DataFrame(self.values, columns=self.column_names)

    def __repr__(self) -> str:
        return f"Simulation({len(self.iro_deg)} runs, {self.values.shape[0]} rows x {len(self.column_names)} columns)"


def simulate(
    config: Union[PathLike, str, None] = None,
    iro: Optional[Sequence[float]] = None,
    out: Optional[PathLike] = None,
) -> Simulation:
    """Simulates prescribed arm movements through the Newton-Euler chain (``armdyn
    simulate``): by default the original study's shoulder flexion 0-150-0 degrees in 4 s of a 30 kg,
    1.35 m boy at internal rotations 0-50 degrees.

    Args:
        config: a simulation configuration: a TOML file's path or TOML text (see the
            ``armdyn::simulate`` docs); ``None`` for the original study's.
        iro: internal rotations, degrees (overrides the configuration's).
        out: a folder to also write ``simulation.csv``, ``figure3.svg`` and ``figure4.svg``.

    Raises:
        armdyn.ConfigError: a bad configuration (``.file``, ``.key``).
    """
    text, is_path = _config(config)
    d = _armdyn.simulate(text, is_path, None if iro is None else [float(x) for x in iro], None if out is None else os.fspath(out))
    sim = Simulation(d)
    for w in sim.warnings:
        _warnings.warn(w, ArmdynWarning, stacklevel=2)
    return sim


class StudyResult:
    """What ``armdyn.study`` computed and wrote.

    Attributes:
        title, study_file, out_dir, report (the HTML report), files (every file written),
        alpha, variables, groups (``name``, ``subjects``, ``peak_abs_mean``, ``peak_abs_sd``
        per variable), spm (per variable: the RFT and permutation SPM{t} results), warnings,
        summary (the command line's text).
    """

    def __init__(self, d: Dict[str, Any]) -> None:
        self.__dict__.update(d)

    def __repr__(self) -> str:
        return f"StudyResult({self.title!r}, {len(self.groups)} groups, report={self.report!r})"


def study(path: PathLike, out: Optional[PathLike] = None) -> StudyResult:
    """Runs a study file (``armdyn study``): every trial analysed, repetitions detected, groups
    compared with SPM{t}, figures and ``report.html`` written.

    Args:
        path: the study file (TOML; see the ``armdyn_study`` docs).
        out: the output folder (default: the study file's ``out``).
    """
    r = StudyResult(_armdyn.study(os.fspath(path), None if out is None else os.fspath(out)))
    for w in r.warnings:
        _warnings.warn(w, ArmdynWarning, stacklevel=2)
    return r


def synth(out: PathLike, config: Union[PathLike, str, None] = None) -> Dict[str, str]:
    """The virtual lab on disk (``armdyn synth``): a virtual subject's ``static.c3d``,
    ``dynamic.c3d`` (marker clusters and the sensor's channels), ``subject.toml`` and the true
    angles and loads ``truth.csv``, written into ``out``.

    Args:
        out: the folder (created if needed).
        config: a virtual-lab configuration (a file's path or TOML text; see the
            ``armdyn::synth`` docs); ``None`` for the original study's child flexing the right shoulder.

    Returns:
        ``{"static", "dynamic", "subject", "truth"}``: the paths written.
    """
    text, is_path = _config(config)
    return _armdyn.synth(os.fspath(out), text, is_path)


class VirtualLab:
    """A virtual-lab session in memory: ``static`` and ``dynamic`` (:class:`TrialData`) and the
    ``subject`` (:class:`Subject`), for data that never was a file."""

    def __init__(self, d: Dict[str, Any]) -> None:
        self.static = _trial(d["static"])
        self.dynamic = _trial(d["dynamic"])
        self.subject = d["subject"]

    def __repr__(self) -> str:
        return f"VirtualLab(static={self.static!r}, dynamic={self.dynamic!r}, subject={self.subject!r})"


def _trial(t: tuple) -> TrialData:
    native, name, points, labels, rate, analogs, analog_labels, analog_rate, warnings, first_frame = t
    return TrialData(points, labels, rate, analogs, analog_labels, analog_rate or None, name, warnings, first_frame, _native=native)


def virtual_lab(config: Union[PathLike, str, None] = None) -> VirtualLab:
    """The virtual lab without files: the same trials as :func:`synth`, as arrays.

    Args:
        config: a virtual-lab configuration (a file's path or TOML text), ``None`` for the
            original study's.
    """
    text, is_path = _config(config)
    return VirtualLab(_armdyn.virtual_lab(text, is_path))


def demo_cohort(out: PathLike, trials: int = 1) -> str:
    """Records the demo's virtual cohort (four healthy children and four with an
    internal-rotation coping posture, ``trials`` flexion trials each) into ``out`` and writes
    its study file; returns the study file's path, for :func:`study`."""
    return _armdyn.demo_cohort(os.fspath(out), int(trials))
