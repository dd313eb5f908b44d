"""Levelling a recording: the up direction estimated from the skeletons, and the rotation to it.

A Kinect usually looks down at the people, so in camera space the floor is tilted and people
lean (by 16-19 degrees in the real NTU handshake recording). Two estimates of the up direction,
in camera coordinates:

* **feet**: a plane fitted (least squares, SVD) to the ankles and feet of the given bodies over
  the whole clip; its normal is up. Used when the feet span the floor in two directions (two
  people a step apart, or one who walks), i.e. the plane's second singular value is at least
  :data:`MIN_FLOOR_SPREAD_M` per point.
* **spine**: otherwise, the mean direction from SpineBase to SpineShoulder over all valid frames.

The feet estimate is preferred because it does not move when a person leans in to reach. The
sign is chosen so that up points from the feet towards the heads. :func:`level_rotation` is the
smallest rotation that takes that direction to camera +Y; distances (the IRL features) do not
change under it, but body-shape rules and a replay in a z-up world do.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from irl.data.recording import Recording
from irl.errors import DemonstrationError

__all__ = ["MIN_FLOOR_SPREAD_M", "Level", "estimate_up", "level_rotation", "level_points"]

_FEET = (14, 15, 18, 19)  # AnkleLeft, FootLeft, AnkleRight, FootRight
_SPINE_BASE, _SPINE_SHOULDER = 0, 20
#: [m] RMS spread the feet need along the floor's second direction for a plane fit.
MIN_FLOOR_SPREAD_M = 0.05
_Y = np.array([0.0, 1.0, 0.0])


@dataclasses.dataclass(frozen=True)
class Level:
    """The estimated up direction of a recording and the rotation that levels it.

    Attributes:
        up: (3,) unit up direction in camera coordinates.
        rotation: (3, 3) rotation taking ``up`` to (0, 1, 0): level = rotation @ camera.
        method: ``"feet"`` or ``"spine"``.
        tilt_deg: [deg] angle between ``up`` and camera +Y.
    """

    up: np.ndarray
    rotation: np.ndarray
    method: str
    tilt_deg: float

    @classmethod
    def of(cls, up: np.ndarray, method: str) -> Level:
        """The level of the unit direction ``up`` (found by ``method``)."""
        return cls(
            up=up,
            rotation=level_rotation(up),
            method=method,
            tilt_deg=float(np.degrees(np.arccos(np.clip(up @ _Y, -1.0, 1.0)))),
        )


def _valid(rec: Recording, joint: int, bodies: list[int]) -> np.ndarray:
    return rec.valid_joint(joint, min_tracking=1)[:, bodies]  # (F, b)


def estimate_up(recording: Recording, bodies: npt.ArrayLike | None = None) -> Level:
    """Estimate the up direction from the feet (or the spines) of ``bodies`` (default all).

    Raises:
        DemonstrationError: No valid spine in any frame of the given bodies.
    """
    rec = recording
    b = list(range(rec.n_bodies)) if bodies is None else [int(x) for x in np.atleast_1d(bodies)]
    base_ok = _valid(rec, _SPINE_BASE, b) & _valid(rec, _SPINE_SHOULDER, b)
    spine = rec.xyz[:, b, _SPINE_SHOULDER] - rec.xyz[:, b, _SPINE_BASE]  # (F, b, 3) [m]
    spine = spine[base_ok]
    if spine.shape[0] == 0:
        raise DemonstrationError(
            f"{rec.path or rec.name or '<recording>'}: no frame with a valid SpineBase and "
            "SpineShoulder to estimate the up direction from"
        )
    spine_up = spine.sum(axis=0)
    if not np.linalg.norm(spine_up) > 1e-6 * spine.shape[0]:  # all joints at one point
        raise DemonstrationError(
            f"{rec.path or rec.name or '<recording>'}: the spine (SpineBase to SpineShoulder) "
            "has no length: a degenerate skeleton gives no up direction"
        )
    spine_up /= np.linalg.norm(spine_up)
    pts = [rec.xyz[:, b, j][_valid(rec, j, b)] for j in _FEET]
    feet = np.concatenate(pts, axis=0)  # (N, 3) [m]
    up, method = spine_up, "spine"
    if feet.shape[0] >= 8:
        centred = feet - feet.mean(axis=0)
        _, sv, vt = np.linalg.svd(centred, full_matrices=False)
        if sv[1] / np.sqrt(feet.shape[0]) >= MIN_FLOOR_SPREAD_M:
            normal = vt[2] * np.sign(vt[2] @ spine_up)
            # A near-vertical "floor" (feet in one line along the spine) is no floor.
            if normal @ spine_up > np.cos(np.deg2rad(30.0)):
                up, method = normal, "feet"
    return Level.of(up, method)


def level_rotation(up: npt.ArrayLike) -> np.ndarray:
    """(3, 3) smallest rotation taking the unit direction ``up`` to (0, 1, 0) (Rodrigues)."""
    u = np.asarray(up, dtype=np.float64)
    u = u / np.linalg.norm(u)
    v = np.cross(u, _Y)
    s, c = np.linalg.norm(v), float(u @ _Y)
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = v / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def level_points(xyz: npt.ArrayLike, rotation: npt.ArrayLike) -> np.ndarray:
    """(..., 3) camera-space points rotated into the levelled frame (NaN stays NaN)."""
    return np.asarray(xyz, dtype=np.float64) @ np.asarray(rotation, dtype=np.float64).T
