"""Type stubs of the native module ``armdyn._armdyn`` (PyO3). The public API is the
``armdyn`` package, which wraps these functions; its own modules carry their annotations."""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]

def read_c3d(path: _Path, strict: bool = False, units: Optional[str] = None) -> Dict[str, Any]:
    """Reads a C3D file: a dict of the fields of ``armdyn.C3d`` (arrays handed over without a copy)."""

def write_c3d(
    path: _Path,
    points: npt.NDArray[np.float64],
    labels: List[str],
    rate: float,
    analogs: Optional[npt.NDArray[np.float64]] = None,
    analog_labels: List[str] = ...,
    analog_units: List[str] = ...,
    analog_rate: Optional[float] = None,
    units: str = "mm",
    events: List[Tuple[str, float]] = ...,
) -> None:
    """Writes a float C3D file from (frames, markers, 3) points in metres."""

class Subject:
    """A validated subject file (docs/conventions.md §9): from keyword arguments named as its keys,
    ``Subject.from_file(path)`` or ``Subject.from_toml(text)``; a ``preset`` is expanded as
    the command line expands it."""

    def __init__(self, **kwargs: Any) -> None: ...
    @staticmethod
    def from_file(path: _Path) -> "Subject":
        """Reads and validates a subject file."""
    @staticmethod
    def from_toml(text: str, path: Optional[_Path] = None) -> "Subject":
        """Parses and validates subject TOML text."""
    @property
    def id(self) -> str: ...
    @property
    def mass_kg(self) -> float: ...
    @property
    def height_m(self) -> float: ...
    @property
    def sex(self) -> str: ...
    @property
    def sides(self) -> List[str]: ...
    @property
    def bsp(self) -> str: ...
    @property
    def preset(self) -> Optional[str]:
        """The file's ``preset`` (``isb-clusters``, ``theia3d``, ``plug-in-gait-upper``) or ``None``; already expanded."""
    @property
    def posed(self) -> bool:
        """True when the trials pose the segments (``[poses]`` or ``[plug_in_gait]``): no static trial."""
    @property
    def path(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]:
        """Every key and value, defaults included."""
    def to_toml(self) -> str:
        """The subject as subject-file TOML."""

class NativeData:
    """An in-memory trial in armdyn's layout (made by ``armdyn.TrialData``)."""

    def __init__(
        self,
        name: str,
        points: npt.NDArray[np.float64],
        labels: List[str],
        rate: float,
        analogs: Optional[npt.NDArray[np.float64]],
        analog_labels: List[str],
        analog_rate: float,
        warnings: List[str],
        first_frame: int = 1,
    ) -> None: ...
    @property
    def name(self) -> str: ...

class NativeTrial:
    """An analysed trial, kept for the library's writer."""

    def write(self, dir: _Path) -> Dict[str, Any]:
        """Writes <name>.csv, .sto and .json into dir; returns the JSON summary."""

def analyze(
    subject: Subject,
    static_trial: Optional[Union[str, NativeData]],
    trials: Sequence[Union[str, NativeData]],
    functional: Optional[Union[str, NativeData]] = None,
    sequences: Sequence[Tuple[str, str]] = ...,
    load_axes: Optional[str] = None,
    units: Optional[str] = None,
    crop: Optional[Tuple[str, bool]] = None,
    static_frames: Optional[Tuple[int, int]] = None,
) -> Tuple[List[Dict[str, Any]], List[Dict[str, Any]]]:
    """Calibration warning records and, per trial, name, file, column_names, values, summary, native.

    ``static_trial`` is ``None`` exactly when ``subject.posed`` (the model then comes from the
    first trial's poses; the trials must be paths); otherwise a ``ConfigError`` names it."""

class RustBench:
    """The Rust in-memory analysis of a virtual-lab trial, timed inside the module."""

    def __init__(self, config: str) -> None: ...
    @property
    def frames(self) -> int: ...
    def run(self) -> float:
        """Seconds of one calibration + analysis."""

def bsp(mass_kg: float, height_m: float, sex: str, table: str = "de-leva") -> Dict[str, Any]:
    """The segment table (as ``armdyn bsp --json``)."""

def simulate(
    config: Optional[str] = None,
    is_path: bool = False,
    iro: Optional[List[float]] = None,
    out: Optional[_Path] = None,
) -> Dict[str, Any]:
    """A simulation: column_names, values, peaks, peak_table, bsp, warnings, iro_deg, files."""

def study(path: _Path, out: Optional[_Path] = None) -> Dict[str, Any]:
    """Runs a study file."""

def synth(out: _Path, config: Optional[str] = None, is_path: bool = False) -> Dict[str, str]:
    """Writes the virtual lab's files; returns their paths."""

def virtual_lab(config: Optional[str] = None, is_path: bool = False) -> Dict[str, Any]:
    """The virtual lab in memory: static, dynamic (NativeData and arrays) and subject."""

def demo_cohort(dir: _Path, trials: int = 1) -> str:
    """Writes the demo cohort and its study file; returns the study file."""
