"""Typed containers for two-person motion-capture recordings.

The NTU RGB+D reader (:mod:`irl.data.ntu`), the synthetic generator (:mod:`irl.data.synth`) and the MuJoCo
replay (:mod:`mjcost.sim.replay`) all exchange these objects. Coordinates are Kinect v2 camera space:
metres, +Y up, +Z away from the sensor, sampled at 30 Hz. The C3D and BVH readers
(:mod:`irl.data.c3d_format`, :mod:`irl.data.bvh_format`) and :meth:`Recording.from_arrays` convert their
units and up axis into this frame and keep their own frame rate.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from irl.errors import InvalidParameterError
from irl.ranges import RATE_HZ

__all__ = [
    "JOINT_NAMES",
    "N_JOINTS",
    "ROLE_DEMONSTRATOR",
    "ROLE_PARTNER",
    "ROLE_SPURIOUS",
    "UNITS",
    "UP_AXES",
    "NtuName",
    "Recording",
    "from_camera_frame",
    "joint_index",
    "to_camera_frame",
]

#: Kinect v2 joint names in file order (0-based index = NTU joint number - 1).
JOINT_NAMES: tuple[str, ...] = (
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
)
N_JOINTS = len(JOINT_NAMES)

#: Length units a recording can come in -> metres per unit.
UNITS: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001}
#: Up axes a recording can come in: ``"y"`` (Kinect camera space, BVH) or ``"z"`` (C3D labs).
UP_AXES: tuple[str, ...] = ("y", "z")
#: Values of ``extra["synth_role"]`` (B,) of a generated recording (:mod:`irl.data.synth`, read
#: by its format writers): which body plays which part.
ROLE_DEMONSTRATOR, ROLE_PARTNER, ROLE_SPURIOUS = 1, 0, -1


def to_camera_frame(xyz: npt.ArrayLike, *, units: str, up: str) -> np.ndarray:
    """(..., 3) points in ``units`` with ``up`` as the up axis -> (..., 3) [m], +Y up.

    A z-up frame is turned by the proper rotation (x, y, z) -> (x, z, -y) (the inverse of the
    replay's camera-to-z-up turn), so nothing is mirrored.

    Raises:
        InvalidParameterError: Unknown units or up axis (the message lists the valid ones).
    """
    if units not in UNITS:
        raise InvalidParameterError(f"unknown units {units!r}; valid choices: {', '.join(UNITS)}")
    if up not in UP_AXES:
        raise InvalidParameterError(f"unknown up axis {up!r}; valid choices: {', '.join(UP_AXES)}")
    p = np.asarray(xyz, dtype=np.float64) * UNITS[units]
    if up == "z":
        p = np.stack([p[..., 0], p[..., 2], -p[..., 1]], axis=-1)
    return p


def from_camera_frame(xyz: npt.ArrayLike, *, units: str, up: str) -> np.ndarray:
    """Inverse of :func:`to_camera_frame`: (..., 3) [m] +Y up -> (..., 3) in ``units``, ``up``."""
    to_camera_frame(np.zeros(3), units=units, up=up)  # validates both names
    p = np.asarray(xyz, dtype=np.float64) / UNITS[units]
    if up == "z":
        p = np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)
    return p


_NAME_RE = re.compile(r"S(\d{3})C(\d{3})P(\d{3})R(\d{3})A(\d{3})")


def joint_index(name: str | int) -> int:
    """Return the 0-based joint index for a Kinect joint name or index.

    Names match in any case and in snake case (``"HandRight"``, ``"hand_right"``, ``"head"``): a
    body part of h is one of these joints.

    Raises:
        InvalidParameterError: The name is unknown; the message lists the valid names.
    """
    if isinstance(name, (int, np.integer)):
        if 0 <= int(name) < N_JOINTS:
            return int(name)
        raise InvalidParameterError(f"joint index {name} is out of range 0..{N_JOINTS - 1}")
    lowered = {n.lower(): i for i, n in enumerate(JOINT_NAMES)}
    key = str(name).strip().replace("_", "").replace("-", "").lower()
    if key not in lowered:
        raise InvalidParameterError(
            f"unknown joint {name!r} (names match in any case or snake_case); valid choices: "
            f"{', '.join(JOINT_NAMES)}"
        )
    return lowered[key]


@dataclasses.dataclass(frozen=True)
class NtuName:
    """Fields of an NTU file name ``SsssCcccPpppRrrrAaaa``."""

    setup: int
    camera: int
    performer: int
    replication: int
    action: int

    @classmethod
    def parse(cls, name: str) -> NtuName | None:
        """Parse the fields from a file name or path; ``None`` when it does not match."""
        m = _NAME_RE.search(Path(name).name)
        if m is None:
            return None
        return cls(*(int(g) for g in m.groups()))

    def __str__(self) -> str:
        return (
            f"S{self.setup:03d}C{self.camera:03d}P{self.performer:03d}"
            f"R{self.replication:03d}A{self.action:03d}"
        )


@dataclasses.dataclass(frozen=True, eq=False)
class Recording:
    """A multi-body skeleton recording.

    Bodies are indexed by their tracking ID in order of first appearance; a body that is absent
    from a frame has ``present[f, b] == False`` and NaN coordinates there. Untracked joints keep
    the coordinates the sensor reported (often zeros) with ``tracking == 0``: consumers decide
    whether to use them (see :func:`Recording.valid_joint`).

    Attributes:
        xyz: (F, B, 25, 3) [m] joint positions in camera space; NaN where the body is absent.
        tracking: (F, B, 25) int8 joint tracking state: 0 not tracked, 1 inferred, 2 tracked;
            -1 where the body is absent.
        present: (F, B) bool, whether body b appears in frame f.
        body_ids: (B,) int64 tracking IDs as written in the file.
        fps: Sampling rate [Hz].
        path: Source file, if any.
        name: Parsed NTU name fields, if the file name follows the convention.
        extra: Reader-specific per-frame arrays (e.g. depth/colour pixel coordinates, joint
            orientations, body-line fields), keyed by name; may be empty.
    """

    xyz: np.ndarray
    tracking: np.ndarray
    present: np.ndarray
    body_ids: np.ndarray
    fps: float = 30.0
    path: Path | None = None
    name: NtuName | None = None
    extra: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        xyz = np.asarray(self.xyz, dtype=np.float64)
        if xyz.ndim != 4 or xyz.shape[2:] != (N_JOINTS, 3):
            raise InvalidParameterError(
                f"Recording.xyz must have shape (frames, bodies, {N_JOINTS}, 3), got {xyz.shape}"
            )
        n_frames, n_bodies = xyz.shape[:2]
        if self.tracking.shape != (n_frames, n_bodies, N_JOINTS):
            raise InvalidParameterError(
                f"Recording.tracking must have shape {(n_frames, n_bodies, N_JOINTS)}, "
                f"got {self.tracking.shape}"
            )
        if self.present.shape != (n_frames, n_bodies):
            raise InvalidParameterError(
                f"Recording.present must have shape {(n_frames, n_bodies)}, got {self.present.shape}"
            )
        if self.body_ids.shape != (n_bodies,):
            raise InvalidParameterError(
                f"Recording.body_ids must have shape ({n_bodies},), got {self.body_ids.shape}"
            )
        if not RATE_HZ.contains(self.fps):
            where = f"{self.path}: " if self.path is not None else ""
            raise InvalidParameterError(
                f"{where}frame rate {self.fps!r} Hz is out of range; valid: {RATE_HZ.describe()}"
            )
        object.__setattr__(self, "xyz", xyz)

    @classmethod
    def from_arrays(
        cls,
        xyz: npt.ArrayLike,
        fps: float,
        *,
        valid: npt.ArrayLike | None = None,
        joints: Sequence[str | int] | None = None,
        units: str = "m",
        up: str = "y",
        path: str | Path | None = None,
    ) -> Recording:
        """A recording from plain arrays (AMASS, a live tracker, a CSV, ...).

        Args:
            xyz: (F, B, J, 3) positions of J joints of B people over F frames, in ``units``;
                NaN marks a missing sample.
            fps: Sampling rate [Hz].
            valid: (F, B, J) or (F, B) bool, which samples are real (default: the finite ones).
                Invalid samples are dropped by every consumer, never interpolated.
            joints: Kinect joint name (or index) of each of the J columns; default: the 25
                Kinect joints in :data:`JOINT_NAMES` order. Joints not listed are invalid.
                Learning needs ``HandRight`` (the end effector); planning also needs
                ``SpineBase``, ``ShoulderRight`` and a foot or ankle.
            units: ``"m"``, ``"cm"`` or ``"mm"``.
            up: ``"y"`` (y up, as the Kinect) or ``"z"`` (z up, as most optical systems).
            path: Where the data came from (labels error messages; an NTU-style name in it
                gives the action).

        Raises:
            InvalidParameterError: Bad shapes, units, up axis, fps or joint names.
        """
        arr = np.asarray(xyz, dtype=np.float64)
        if arr.ndim != 4 or arr.shape[-1] != 3:
            raise InvalidParameterError(
                f"xyz must have shape (frames, bodies, joints, 3), got {arr.shape}"
            )
        n_f, n_b, n_j = arr.shape[:3]
        cols = list(range(N_JOINTS)) if joints is None else [joint_index(j) for j in joints]
        if len(cols) != n_j:
            raise InvalidParameterError(
                f"xyz has {n_j} joint columns but {len(cols)} joint names were given"
            )
        if len(set(cols)) != len(cols):
            raise InvalidParameterError(f"joints lists a joint twice: {list(joints or [])}")
        ok = np.all(np.isfinite(arr), axis=-1)  # (F, B, J)
        if valid is not None:
            v = np.asarray(valid, dtype=bool)
            if v.shape == (n_f, n_b):
                v = np.broadcast_to(v[:, :, None], (n_f, n_b, n_j))
            if v.shape != (n_f, n_b, n_j):
                raise InvalidParameterError(
                    f"valid must have shape {(n_f, n_b, n_j)} or {(n_f, n_b)}, got {v.shape}"
                )
            ok = ok & v
        out = np.full((n_f, n_b, N_JOINTS, 3), np.nan)
        out[:, :, cols] = to_camera_frame(arr, units=units, up=up)
        good = np.zeros((n_f, n_b, N_JOINTS), dtype=bool)
        good[:, :, cols] = ok
        out[~good] = np.nan
        return cls.from_tracked(out, good, fps=fps, path=path)

    @classmethod
    def from_tracked(
        cls,
        xyz: np.ndarray,
        good: np.ndarray,
        *,
        fps: float,
        path: str | Path | None,
        body_ids: np.ndarray | None = None,
    ) -> Recording:
        """The recording of a reader's camera-frame points and which of them are real.

        Args:
            xyz: (F, B, 25, 3) [m] camera-frame points, NaN where ``good`` is False.
            good: (F, B, 25) bool, the real samples (tracked, state 2); a body with none in a
                frame is absent there (state -1).
            fps: Sampling rate [Hz].
            path: Where the data came from (an NTU-style name in it gives the action).
            body_ids: (B,) the source's body ids (default 0..B-1).
        """
        present = np.asarray(good.any(axis=2))  # (F, B)
        tracking = np.where(good, 2, 0).astype(np.int8)
        tracking[~present] = -1
        p = None if path is None else Path(path)
        return cls(
            xyz=xyz,
            tracking=tracking,
            present=present,
            body_ids=np.arange(xyz.shape[1], dtype=np.int64) if body_ids is None else body_ids,
            fps=float(fps),
            path=p,
            name=None if p is None else NtuName.parse(str(p)),
        )

    @property
    def n_frames(self) -> int:
        """Number of frames F (including frames with no body)."""
        return int(self.xyz.shape[0])

    @property
    def n_bodies(self) -> int:
        """Number of distinct bodies B."""
        return int(self.xyz.shape[1])

    @property
    def times(self) -> np.ndarray:
        """(F,) [s] frame time stamps."""
        return np.arange(self.n_frames) / self.fps

    def valid_joints(self, *, min_tracking: int = 1) -> np.ndarray:
        """(F, B, 25) bool: joint present, finite, not all-zero and tracked at least this well."""
        return (
            self.present[:, :, None]
            & np.all(np.isfinite(self.xyz), axis=-1)
            & np.any(self.xyz != 0.0, axis=-1)
            & (self.tracking >= min_tracking)
        )

    def valid_joint(self, joint: int, *, min_tracking: int = 1) -> np.ndarray:
        """(F, B) bool: the joint is present, finite, not all-zero and tracked at least this well."""
        return self.valid_joints(min_tracking=min_tracking)[:, :, joint]
