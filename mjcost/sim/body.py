"""The replayed person's body as a hard obstacle: the skeleton's bone capsules plus a margin.

The person is the union of the 24 capsules the scene draws (:data:`mjcost.sim.skeleton.BONES`
with :data:`mjcost.sim.skeleton.BONE_RADII`), each grown by a safety margin. An arm body point,
a sphere of radius r at x, has the exact signed distance to that union

    d(x) = min_b ||x - proj_b(x)|| - R_b - margin - r,

with proj_b the closest point of bone b's segment and unit gradient (x - proj_b(x)) / ||...|| of
the nearest bone (a point on a bone's axis gets +z). Outside every capsule this is the distance to
the union; inside one it is the deepest bone's penetration (as for the costmap spheres).

The margin (:data:`BODY_MARGIN`, ``[human] body_margin``) covers what the capsules do not: Kinect
joint error, clothing and flesh beyond the drawn radii, and the ≤ 0.134 r valleys between the
arm's point spheres on a capsule link (see :mod:`mjcost.sim.distance`). docs/person-safety.md
gives the numbers.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from irl.data.recording import JOINT_NAMES
from irl.ranges import RANGES
from mjcost.errors import InvalidParameterError
from mjcost.sim.skeleton import BONE_RADII, BONES

__all__ = [
    "BODY_MARGIN",
    "BODY_MARGIN_MAX",
    "BODY_MODES",
    "BONE_LABELS",
    "BodyDistances",
    "PersonBody",
    "bone_clearances",
    "bone_endpoints",
    "capsules_signed_distance",
    "warm_up",
    "worst_contact",
]

#: [m] safety margin added to every bone capsule of the person (see the module docstring).
BODY_MARGIN = 0.03
#: [m] the largest margin accepted (beyond it the person fills the arm's reach).
BODY_MARGIN_MAX = RANGES["body_margin_m"].high
#: ``[human] body``: the person is a hard obstacle, or ignored (the paper's setting).
BODY_MODES = ("obstacle", "ignore")
#: Human-readable name of every bone, e.g. ``"ShoulderRight-ElbowRight"`` (the upper arm).
BONE_LABELS: tuple[str, ...] = tuple(f"{JOINT_NAMES[p]}-{JOINT_NAMES[c]}" for p, c in BONES)

_PARENT = np.array([p for p, _ in BONES], dtype=np.int64)
_CHILD = np.array([c for _, c in BONES], dtype=np.int64)
_RADII = np.array(BONE_RADII, dtype=float)


@dataclasses.dataclass(frozen=True, eq=False)
class BodyDistances:
    """Signed distances of point spheres to the person's body.

    Attributes:
        distance: (T, P) [m] signed distance (negative inside a capsule + margin).
        normal: (T, P, 3) unit gradient of ``distance`` w.r.t. the point position.
        bone: (T, P) int index into :data:`BONE_LABELS` of the nearest bone.
    """

    distance: np.ndarray
    normal: np.ndarray
    bone: np.ndarray


def _capsules_numpy(
    positions: np.ndarray,
    point_radii: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    radii: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference implementation of :func:`capsules_signed_distance` (the kernel's arithmetic)."""
    ab = b - a  # (T, B, 3)
    len2 = np.sum(ab * ab, axis=-1)  # (T, B)
    ap = positions[:, :, None, :] - a[:, None, :, :]  # (T, P, B, 3)
    s = np.sum(ap * ab[:, None], axis=-1) / np.where(len2 > 1e-18, len2, 1.0)[:, None]
    s = np.clip(np.where(len2[:, None] > 1e-18, s, 0.0), 0.0, 1.0)  # (T, P, B)
    v = ap - s[..., None] * ab[:, None]  # (T, P, B, 3) from the closest axis point
    dist = np.sqrt(np.sum(v * v, axis=-1))
    gap = dist - radii[:, None, :] if radii.ndim == 2 else dist - radii
    k = np.argmin(gap, axis=-1)  # (T, P)
    near = np.take_along_axis(dist, k[..., None], axis=-1)[..., 0]
    vn = np.take_along_axis(v, k[..., None, None], axis=2)[:, :, 0]
    safe = near > 1e-12
    normal = np.where(safe[..., None], vn / np.where(safe, near, 1.0)[..., None], (0.0, 0.0, 1.0))
    d = np.take_along_axis(gap, k[..., None], axis=-1)[..., 0] - point_radii
    return d, normal, k


def _capsules_kernel(positions, point_radii, a, b, radii, far, groups):  # pragma: no cover
    """(T, P) signed distance, (T, P, 3) normal and (T, P) nearest bone of point spheres to
    the union of capsules with axis a -> b (T, B, 3) and radii (B,). With ``far`` > 0, for
    each group of points ``groups[g]:groups[g + 1]`` (e.g. one arm link) the bones whose box
    lies farther than ``far`` from the group's box at t are skipped, and a point with every
    bone skipped reads ``far`` with a zero normal (beyond the cost band)."""
    n_t, n_p, n_b = positions.shape[0], positions.shape[1], a.shape[1]
    d = np.empty((n_t, n_p))
    normal = np.zeros((n_t, n_p, 3))
    bone = np.zeros((n_t, n_p), dtype=np.int64)
    near = np.empty(n_b, dtype=np.int64)
    for t in range(n_t):
        for gi in range(groups.shape[0] - 1):
            q0, q1 = groups[gi], groups[gi + 1]
            n_near = n_b
            if far > 0.0:  # the bones near the group's box (inline: one compiled function)
                pos = positions[t]
                lo0 = hi0 = pos[q0, 0]
                lo1 = hi1 = pos[q0, 1]
                lo2 = hi2 = pos[q0, 2]
                rmax = point_radii[q0]
                for q in range(q0 + 1, q1):
                    lo0, hi0 = min(lo0, pos[q, 0]), max(hi0, pos[q, 0])
                    lo1, hi1 = min(lo1, pos[q, 1]), max(hi1, pos[q, 1])
                    lo2, hi2 = min(lo2, pos[q, 2]), max(hi2, pos[q, 2])
                    rmax = max(rmax, point_radii[q])
                n_near = 0
                for k in range(n_b):
                    g = far + radii[k] + rmax
                    if (
                        min(a[t, k, 0], b[t, k, 0]) - g <= hi0
                        and max(a[t, k, 0], b[t, k, 0]) + g >= lo0
                        and min(a[t, k, 1], b[t, k, 1]) - g <= hi1
                        and max(a[t, k, 1], b[t, k, 1]) + g >= lo1
                        and min(a[t, k, 2], b[t, k, 2]) - g <= hi2
                        and max(a[t, k, 2], b[t, k, 2]) + g >= lo2
                    ):
                        near[n_near] = k
                        n_near += 1
            else:
                for k in range(n_b):
                    near[k] = k
            for q in range(q0, q1):
                if n_near == 0:
                    d[t, q] = far
                    continue
                x, y, z = positions[t, q, 0], positions[t, q, 1], positions[t, q, 2]
                best = np.inf
                bd = bx = by = bz = 0.0
                bk = 0
                for kk in range(n_near):
                    k = near[kk]
                    ax, ay, az = a[t, k, 0], a[t, k, 1], a[t, k, 2]
                    ux, uy, uz = b[t, k, 0] - ax, b[t, k, 1] - ay, b[t, k, 2] - az
                    px, py, pz = x - ax, y - ay, z - az
                    len2 = ux * ux + uy * uy + uz * uz
                    s = 0.0
                    if len2 > 1e-18:
                        s = min(max((px * ux + py * uy + pz * uz) / len2, 0.0), 1.0)
                    vx, vy, vz = px - s * ux, py - s * uy, pz - s * uz
                    dist = math.sqrt(vx * vx + vy * vy + vz * vz)
                    gap = dist - radii[k]
                    if gap < best:
                        best, bd, bx, by, bz, bk = gap, dist, vx, vy, vz, k
                d[t, q] = best - point_radii[q]
                bone[t, q] = bk
                if bd > 1e-12:
                    normal[t, q, 0] = bx / bd
                    normal[t, q, 1] = by / bd
                    normal[t, q, 2] = bz / bd
                else:
                    normal[t, q, 2] = 1.0
    return d, normal, bone


@functools.cache
def _compiled() -> Callable[..., Any] | None:
    """The compiled kernel (None without numba), built on first use so that task files and the
    CLI can read this module's defaults without loading numba."""
    from mjcost.sim import _kernels

    if not _kernels.AVAILABLE:
        return None
    kernel: Callable[..., Any] = _kernels.numba.njit(cache=True, nogil=True)(_capsules_kernel)
    return kernel


@functools.cache
def warm_up() -> None:
    """Load the capsule kernel for the argument types the planner passes (numba's on-disk cache
    after the first run, compiled once otherwise: ~1.3 s), so that a process's first plan does
    not count it as planning time. Idempotent and cheap after the first call."""
    if _compiled() is None:
        return
    joints = np.zeros((1, len(JOINT_NAMES), 3))
    joints[..., 2] = np.linspace(0.0, 1.0, len(JOINT_NAMES))  # bones of some length
    capsules_signed_distance(np.zeros((1, 2, 3)), np.full(2, 0.05), joints, BODY_MARGIN)


def capsules_signed_distance(
    positions: np.ndarray,
    point_radii: np.ndarray,
    joints: np.ndarray,
    margin: float,
    *,
    use_kernel: bool = True,
    far: float | None = None,
    groups: np.ndarray | None = None,
    endpoints: tuple[np.ndarray, np.ndarray] | None = None,
) -> BodyDistances:
    """Signed distance of point spheres to the person's bone capsules grown by ``margin``.

    Args:
        positions: (T, P, 3) [m] point positions.
        point_radii: (P,) [m] point sphere radii.
        joints: (T, 25, 3) [m] the person's joints at the same T instants.
        margin: [m] added to every bone radius.
        use_kernel: Use the compiled kernel when numba is available (False: the numpy path).
        far: [m] skip the bones farther than this from the box of all points at an instant (a
            point with every bone skipped reads ``far``, normal 0); None: exact everywhere.
        groups: (G + 1,) offsets of contiguous point groups culled together (e.g. the points
            of one arm body); None: one group.
        endpoints: ``bone_endpoints(joints)`` when the caller has them already.
    """
    positions = np.ascontiguousarray(positions, dtype=float)
    joints = np.asarray(joints, dtype=float)
    if joints.shape[0] != positions.shape[0] or joints.shape[1:] != (len(JOINT_NAMES), 3):
        raise InvalidParameterError(
            f"joints must be ({positions.shape[0]}, {len(JOINT_NAMES)}, 3), got {joints.shape}"
        )
    a, b = bone_endpoints(joints) if endpoints is None else endpoints
    radii = _RADII + float(margin)
    pr = np.asarray(point_radii, dtype=float)
    kernel = _compiled() if use_kernel else None
    if kernel is not None:
        cut = np.array([0, len(pr)], dtype=np.int64) if groups is None else groups
        f = 0.0 if far is None else float(far)
        d, normal, bone = kernel(positions, pr, a, b, radii, f, np.asarray(cut, dtype=np.int64))
    else:
        d, normal, bone = _capsules_numpy(positions, pr, a, b, radii)
    return BodyDistances(distance=d, normal=normal, bone=bone)


def bone_endpoints(joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 24, 3) [m] parent and child joint of every bone (C-contiguous)."""
    return np.ascontiguousarray(joints[:, _PARENT]), np.ascontiguousarray(joints[:, _CHILD])


def bone_clearances(
    positions: np.ndarray, point_radii: np.ndarray, joints: np.ndarray, margin: float = 0.0
) -> np.ndarray:
    """(T, 24) [m] smallest signed distance of any point sphere to each bone capsule (+ margin),
    e.g. to screen which bones an arm comes near (numpy, in chunks of samples)."""
    positions = np.asarray(positions, dtype=float)
    joints = np.asarray(joints, dtype=float)
    out = np.empty((len(positions), len(BONES)))
    radii = _RADII + float(margin)
    chunk = max(1, 200_000 // max(1, positions.shape[1] * len(BONES)))
    for s0 in range(0, len(positions), chunk):
        sl = slice(s0, s0 + chunk)
        a, b = joints[sl][:, _PARENT], joints[sl][:, _CHILD]  # (t, B, 3)
        ab = b - a
        len2 = np.sum(ab * ab, axis=-1)[:, None]  # (t, 1, B)
        ap = positions[sl][:, :, None, :] - a[:, None]  # (t, P, B, 3)
        u = np.sum(ap * ab[:, None], axis=-1) / np.where(len2 > 1e-18, len2, 1.0)
        u = np.clip(np.where(len2 > 1e-18, u, 0.0), 0.0, 1.0)
        v = ap - u[..., None] * ab[:, None]
        d = np.sqrt(np.sum(v * v, axis=-1)) - radii - np.asarray(point_radii)[:, None]
        out[sl] = d.min(axis=1)
    return out


@dataclasses.dataclass(frozen=True)
class PersonBody:
    """The ``[human] body`` settings of a planning problem.

    Attributes:
        mode: One of :data:`BODY_MODES`.
        margin: [m] safety margin on every bone capsule (>= 0).
    """

    mode: str = BODY_MODES[0]
    margin: float = BODY_MARGIN

    def __post_init__(self) -> None:
        if self.mode not in BODY_MODES:
            raise InvalidParameterError(
                f"unknown body mode {self.mode!r}; valid choices: {', '.join(BODY_MODES)}"
            )
        if not (math.isfinite(self.margin) and 0.0 <= self.margin <= BODY_MARGIN_MAX):
            raise InvalidParameterError(
                f"body_margin must be in [0, {BODY_MARGIN_MAX}] m, got {self.margin!r}"
            )

    @property
    def active(self) -> bool:
        """The body is an obstacle of the plan."""
        return self.mode == "obstacle"

    def distances(
        self,
        positions: np.ndarray,
        point_radii: np.ndarray,
        joints: np.ndarray,
        far: float | None = None,
        groups: np.ndarray | None = None,
        endpoints: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> BodyDistances:
        """:func:`capsules_signed_distance` with this margin."""
        return capsules_signed_distance(
            positions,
            point_radii,
            joints,
            self.margin,
            far=far,
            groups=groups,
            endpoints=endpoints,
        )


def worst_contact(distances: BodyDistances, times: np.ndarray) -> tuple[float, float, str]:
    """``(depth [m] >= 0, time [s], bone label)`` of the deepest point inside the body."""
    d = distances.distance
    t, p = np.unravel_index(int(np.argmin(d)), d.shape)
    return float(max(0.0, -d[t, p])), float(times[t]), BONE_LABELS[int(distances.bone[t, p])]
