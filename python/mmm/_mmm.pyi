"""Type stubs of the native module `mmm._mmm` (re-exported by `mmm`). Units: MMM positions mm,
angles rad, times s; robot link positions m. NaN marks a missing sample."""

from os import PathLike
from typing import Any, Literal, Optional, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]
_F64 = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike

class Motion:
    def __init__(
        self,
        name: str,
        timesteps: _ArrayLike,
        *,
        root_position: Optional[_ArrayLike] = None,
        root_rotation: Optional[_ArrayLike] = None,
        joint_names: Optional[Sequence[str]] = None,
        joint_angles: Optional[_ArrayLike] = None,
        marker_names: Optional[Sequence[str]] = None,
        markers: Optional[_ArrayLike] = None,
        model: Optional[str] = "mmm.xml",
        height_m: Optional[float] = None,
        mass_kg: Optional[float] = None,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str:
        """`human`, `object` or `robot`."""
    @property
    def model(self) -> Optional[str]: ...
    @property
    def height_m(self) -> Optional[float]: ...
    @property
    def mass_kg(self) -> Optional[float]: ...
    # The array properties are made on first access and then shared read-only.
    @property
    def timesteps(self) -> _F64:
        """(T,) s."""
    @property
    def root_position(self) -> _F64:
        """(T, 3) mm, world frame."""
    @property
    def root_rotation(self) -> _F64:
        """(T, 3) roll, pitch, yaw rad (R = Rz·Ry·Rx)."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_angles(self) -> _F64:
        """(T, J) rad (mm for prismatic joints)."""
    @property
    def marker_names(self) -> list[str]: ...
    @property
    def marker_timesteps(self) -> _F64:
        """(T_m,) s."""
    @property
    def markers(self) -> _F64:
        """(T_m, M, 3) mm, world frame."""

class MotionFile:
    def __init__(self, motions: Sequence[Motion]) -> None: ...
    @property
    def motions(self) -> list[Motion]: ...
    @property
    def format(self) -> str:
        """`mmm-2.0` or `mmm-legacy`."""
    def motion(self, name: str) -> Motion: ...
    def __len__(self) -> int: ...

class Capture:
    @property
    def points(self) -> _F64:
        """(T, P, 3) mm, MMM world frame (z up)."""
    @property
    def times(self) -> _F64:
        """(T,) s."""
    @property
    def labels(self) -> list[str]: ...
    @property
    def rate_hz(self) -> float: ...
    @property
    def units(self) -> str:
        """The unit the file stores points in; `points` are mm."""
    @property
    def format(self) -> str: ...
    @property
    def up(self) -> str: ...
    @property
    def analog(self) -> _F64:
        """(T_a, C), scaled analog samples."""
    @property
    def analog_labels(self) -> list[str]: ...
    @property
    def analog_rate_hz(self) -> float: ...
    @property
    def events(self) -> list[dict[str, Any]]:
        """Dicts of `label`, `time_s`, `context`, `subject`."""
    def to_motion_file(self) -> MotionFile: ...

class Robot:
    def __init__(self, name_or_path: str) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def limits(self) -> _F64:
        """(dof, 2) lower, upper: rad (mm for prismatic joints)."""
    @property
    def velocity_limits(self) -> _F64:
        """(dof,) rad/s (mm/s)."""
    def fk(self, q: _ArrayLike) -> dict[str, tuple[_F64, _F64]]:
        """{link: (position (3,) m, rotation (3, 3))}, base at the world origin."""
    def fk_batch(
        self,
        q: _ArrayLike,
        links: Optional[Sequence[str]] = None,
        out: Optional[_F64] = None,
    ) -> _F64:
        """(T, dof) rad → (T, L, 4, 4) link poses (all links, or `links` in that order),
        translation m."""

class RobotMotion:
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def timesteps(self) -> _F64: ...
    @property
    def joint_positions(self) -> _F64:
        """(T, dof) rad (mm for prismatic joints)."""
    @property
    def base_position(self) -> Optional[_F64]:
        """(T, 3) mm, MMM world."""
    @property
    def base_rotation(self) -> Optional[_F64]:
        """(T, 3) roll, pitch, yaw rad."""
    @property
    def tcp_names(self) -> list[str]: ...
    @property
    def tcp_errors(self) -> _F64:
        """(T, K) mm."""
    def to_motion_file(self) -> MotionFile: ...
    def write_csv(self, path: _Path) -> None: ...
    def tracking(self, fps: Optional[float] = None) -> dict[str, Any]:
        """The trainers' npz arrays as float64 (joint_pos (T, J) rad, body_pos_w (T, B, 3) m, …)."""
    def to_npz(self, path: _Path, fps: Optional[float] = None) -> None:
        """The BeyondMimic / mjlab motion npz (float32), as `mmm retarget -o OUT.npz`."""

class Database:
    @staticmethod
    def build(
        motions: Sequence[Union[MotionFile, tuple[str, MotionFile]]],
        passer: str,
        receiver: str,
        markers: str = "all",
        min_frames: Optional[int] = None,
    ) -> Database: ...
    @staticmethod
    def load(path: _Path) -> Database: ...
    def save(self, path: _Path) -> None: ...
    def synthesize(
        self, observed: MotionFile, window_s: float = 0.1, wc: float = 0.1, m: int = 10
    ) -> tuple[MotionFile, dict[str, Any]]: ...
    @property
    def frames(self) -> int: ...
    @property
    def roles(self) -> tuple[str, str]: ...

def read(path: _Path) -> MotionFile: ...
def write(motion_file: MotionFile, path: _Path, legacy: bool = False) -> None: ...
def read_capture(path: _Path, up: Optional[str] = None) -> Capture: ...
def fit(
    capture_or_motion: Union[Capture, Motion],
    marker_set: Optional[str] = "kit",
    height: Optional[float] = None,
    mass: Optional[float] = None,
    calibrate: Union[None, bool, _Path, Capture, Motion] = None,
    subject: Optional[str] = None,
    smoothness: float = 0.0,
) -> tuple[MotionFile, dict[str, Any]]:
    """`marker_set="auto"` (or None) picks the built-in set matching most labels."""
@overload
def joint_positions(
    motion: Motion, return_names: Literal[False] = False, model_dir: Optional[_Path] = None
) -> _F64:
    """(T, N, 3) mm."""
@overload
def joint_positions(
    motion: Motion, return_names: Literal[True], model_dir: Optional[_Path] = None
) -> tuple[_F64, list[str]]: ...
@overload
def virtual_markers(
    motion: Motion, return_names: Literal[False] = False, model_dir: Optional[_Path] = None
) -> _F64:
    """(T, N, 3) mm."""
@overload
def virtual_markers(
    motion: Motion, return_names: Literal[True], model_dir: Optional[_Path] = None
) -> tuple[_F64, list[str]]: ...
def retarget(
    motion: Motion,
    robot: Robot,
    smooth: bool = False,
    profile: Optional[_Path] = None,
    ground: str = "per-contact",
) -> tuple[RobotMotion, dict[str, Any]]: ...
