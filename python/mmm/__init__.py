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


def _to_npz(self, path, fps=None):
    """Writes the RL trainers' motion file (BeyondMimic / mjlab ``.npz``) of the arrays of
    :meth:`RobotMotion.tracking`, float32 as ``mmm retarget -o OUT.npz`` writes them (``fps`` as
    float64, names as unicode arrays). The file is written beside its target and renamed into
    place: a failed write leaves no partial file."""
    import os
    import tempfile

    import numpy as np

    arrays = self.tracking(fps)
    members = {"fps": np.array([arrays.pop("fps")], dtype=np.float64)}
    for name in ("joint_names", "body_names"):
        members[name] = np.asarray(arrays.pop(name))
    members.update({name: value.astype(np.float32) for name, value in arrays.items()})
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    handle, temp = tempfile.mkstemp(prefix=".mmm-", suffix=".npz", dir=folder)
    try:
        with os.fdopen(handle, "wb") as f:
            np.savez(f, **members)
        os.replace(temp, path)
    except BaseException:
        os.unlink(temp)
        raise


RobotMotion.to_npz = _to_npz
