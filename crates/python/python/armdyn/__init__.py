"""armdyn: upper-limb inverse dynamics from motion capture, numpy in and out.

Net wrist, elbow and shoulder forces and moments, in the lab and in each joint's anatomical
axes (flexion/extension, abduction/adduction, axial rotation), from C3D/TRC markers, a
force/torque sensor at the hand and the subject's anthropometry. A Rust core (the ``armdyn``
library and command line) in one abi3 wheel.

>>> import armdyn
>>> lab = armdyn.synth("lab")
>>> subject = armdyn.Subject.from_file(lab["subject"])
>>> result = armdyn.analyze(subject, lab["static"], [lab["dynamic"]])[0]
>>> result["r_shoulder_force_fe_N"]          # doctest: +SKIP

Functions: :func:`read_c3d`, :func:`bsp`, :func:`analyze`, :func:`simulate`, :func:`study`,
:func:`synth`, :func:`virtual_lab`. Classes: :class:`Subject`, :class:`C3d`,
:class:`TrialData`, :class:`TrialResult`, :class:`Simulation`. Errors: :class:`ArmdynError`
and its subclasses; warnings: :class:`ArmdynWarning`.
"""

from ._armdyn import __version__
from ._errors import (
    AnalysisError,
    ArmdynError,
    ArmdynWarning,
    C3dError,
    ConfigError,
    FileError,
    KinematicsError,
    MarkerError,
    SensorError,
    SimulationError,
    StudyError,
)
from ._c3d import C3d, read_c3d, write_c3d
from ._analysis import TrialData, TrialResult, analyze
from ._api import (
    Simulation,
    StudyResult,
    Subject,
    VirtualLab,
    bsp,
    demo_cohort,
    simulate,
    study,
    synth,
    virtual_lab,
)

__all__ = [
    "__version__",
    "read_c3d",
    "write_c3d",
    "C3d",
    "bsp",
    "Subject",
    "analyze",
    "TrialData",
    "TrialResult",
    "simulate",
    "Simulation",
    "study",
    "demo_cohort",
    "StudyResult",
    "synth",
    "virtual_lab",
    "VirtualLab",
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
