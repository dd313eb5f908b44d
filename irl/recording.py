"""Typed containers for two-person motion-capture recordings.

The NTU RGB+D reader (:mod:`irl.ntu`), the synthetic generator (:mod:`irl.synth`) and the MuJoCo
replay (:mod:`mjcost.replay`) all exchange these objects. Coordinates are Kinect v2 camera space:
metres, +Y up, +Z away from the sensor, sampled at 30 Hz.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np

from irl.errors import InvalidParameterError

__all__ = ["JOINT_NAMES", "N_JOINTS", "NtuName", "Recording", "joint_index"]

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

_NAME_RE = re.compile(r"S(\d{3})C(\d{3})P(\d{3})R(\d{3})A(\d{3})")


def joint_index(name: str | int) -> int:
    """Return the 0-based joint index for a Kinect joint name (case-insensitive) or index.

    Raises:
        InvalidParameterError: The name is unknown; the message lists the valid names.
    """
    if isinstance(name, (int, np.integer)):
        if 0 <= int(name) < N_JOINTS:
            return int(name)
        raise InvalidParameterError(f"joint index {name} is out of range 0..{N_JOINTS - 1}")
    lowered = {n.lower(): i for i, n in enumerate(JOINT_NAMES)}
    key = str(name).replace("_", "").lower()
    if key not in lowered:
        raise InvalidParameterError(
            f"unknown joint {name!r}. Valid joint names: {', '.join(JOINT_NAMES)}"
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
        if not self.fps > 0:
            raise InvalidParameterError(f"Recording.fps must be > 0, got {self.fps}")
        object.__setattr__(self, "xyz", xyz)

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

    def valid_joint(self, joint: int, *, min_tracking: int = 1) -> np.ndarray:
        """(F, B) bool: the joint is present, finite, not all-zero and tracked at least this well."""
        p = self.xyz[:, :, joint, :]
        nonzero = np.any(p != 0.0, axis=-1)
        return (
            self.present
            & np.all(np.isfinite(p), axis=-1)
            & nonzero
            & (self.tracking[:, :, joint] >= min_tracking)
        )
