"""The Master Motor Map suite from Python: MMM motions, C3D/TRC captures, fitting, robot
retargeting and handover synthesis, with numpy arrays.

Units are in the names or the docstrings: MMM positions are in mm (the MMM file unit), angles in
rad, times in s; robot link positions are in m (URDF). Missing samples are NaN.
"""

from . import _errors
from ._errors import (
    Error,
    FitError,
    FormatError,
    HandoverError,
    MmmWarning,
    ModelError,
    OutputError,
    ReadError,
    RobotError,
)
from ._mmm import (
    Capture,
    Motion,
    MotionFile,
    Robot,
    RobotMotion,
    fit,
    joint_positions,
    read,
    read_capture,
    retarget,
    virtual_markers,
    write,
)
from . import handover

globals().update({cls.__name__: cls for cls in _errors.WARNINGS.values()})

__all__ = [
    "Capture",
    "Error",
    "FitError",
    "FormatError",
    "HandoverError",
    "MmmWarning",
    "ModelError",
    "Motion",
    "MotionFile",
    "OutputError",
    "ReadError",
    "RobotError",
    "Robot",
    "RobotMotion",
    "fit",
    "handover",
    "joint_positions",
    "read",
    "read_capture",
    "retarget",
    "virtual_markers",
    "write",
] + [cls.__name__ for cls in _errors.WARNINGS.values()]

