"""The exceptions and the warning category of armdyn.

Every exception is the library's one ``armdyn::Error``: the class is its kind, ``str(e)`` its
one line (the text after the command line's ``armdyn: error:``, the same by construction), and
the attributes its location: ``file`` always (``None`` when no file is involved), and ``key``,
``offset``, ``parameter``, ``line``, ``segment``, ``marker``, ``label``, ``landmark``,
``subject``, ``units``, ``errno`` and ``frames`` (``(first, last)`` as the file counts
them) where the library knows them.
"""

from __future__ import annotations

from typing import Any, Optional

__all__ = [
    "ArmdynError",
    "ConfigError",
    "C3dError",
    "FileError",
    "MarkerError",
    "KinematicsError",
    "SensorError",
    "AnalysisError",
    "SimulationError",
    "StudyError",
    "ArmdynWarning",
]


class ArmdynError(Exception):
    """Base class of armdyn's errors.

    Attributes:
        message: the one-line message (also ``str(error)``).
        file: the file concerned, or ``None``.
    """

    message: str
    file: Optional[str]

    def __init__(self, message: str, file: Optional[str] = None, **attrs: Any) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        for name, value in attrs.items():
            setattr(self, name, value)

    def __str__(self) -> str:
        return self.message

    def __reduce__(self):  # picklable (multiprocessing)
        attrs = {k: v for k, v in self.__dict__.items() if k not in ("message", "file")}
        return (_rebuild, (type(self), self.message, self.file, attrs))


def _rebuild(cls, message, file, attrs):
    return cls(message, file, **attrs)


class ConfigError(ArmdynError, ValueError):
    """A bad subject, simulation, virtual-lab or study configuration, or a bad argument.

    Attributes:
        key: the dotted key (``segments.r_hand.mass_kg``), the TOML location, or the argument.
    """

    key: Optional[str] = None


class C3dError(ArmdynError):
    """A C3D file that cannot be decoded consistently (or a recoverable oddity in strict mode).

    Attributes:
        offset: the byte offset of the offending structure, when known.
        parameter: ``GROUP:NAME`` of the offending parameter, when known.
    """

    offset: Optional[int] = None
    parameter: Optional[str] = None


class FileError(ArmdynError, OSError):
    """A file that cannot be read or written. ``errno`` is the OS error number, when known."""


class MarkerError(ArmdynError):
    """Marker data that cannot be used: unknown point units (``key = "point_units"``,
    ``units``), no frame rate, a malformed TRC file (``line``)."""

    line: Optional[int] = None
    key: Optional[str] = None


class KinematicsError(ArmdynError):
    """Calibration or tracking failed: a missing landmark (``landmark``, ``label``), too few
    markers, a degenerate frame (``segment``)."""

    landmark: Optional[str] = None
    label: Optional[str] = None


class SensorError(ArmdynError):
    """The force/torque sensor's channels cannot be used (missing channel, rate, bias)."""


class AnalysisError(ArmdynError):
    """Any other analysis failure (two trials with one output name, inconsistent arrays)."""


class SimulationError(ArmdynError):
    """A simulation or the virtual lab failed."""


class StudyError(ArmdynError):
    """A study failed (``subject`` names the subject when one did)."""

    subject: Optional[str] = None


class ArmdynWarning(UserWarning):
    """A warning of the library (marker gaps, fills, assumptions, reader oddities)."""
