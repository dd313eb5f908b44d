"""Signed distances of point spheres to the costmaps: pure functions, no MuJoCo.

CHOMP (Ratliff et al. 2009, Sec. III) represents the robot by a set of body points u in B, each a
sphere of radius r_u, and needs for every waypoint q_t and point u its workspace position x_u(q),
its Jacobian J_u = dx_u/dq, and the signed distance d and its workspace gradient to obstacles.
Here the obstacle is the human-centred costmap: the active sphere of radius R on the human's hand
h(t) (or the cylinder baseline), so

    d_u(t) = ||x_u(q_t) - h(t)|| - R - r_u,         dd/dq = n^T J_u,  n = (x_u - h) / ||x_u - h||.

The points, their positions and Jacobians come from :class:`mjcost.sim.distance.ArmDistance`;
these functions take them as arrays.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from mjcost.errors import InvalidParameterError
from mjcost.sim import _kernels
from mjcost.sim.skeleton import SpineCylinder

__all__ = [
    "PointDistances",
    "cylinder_distance",
    "sphere_distance",
    "sphere_signed_distance",
    "spheres_signed_distance",
]

#: Normal of a point exactly at a sphere's centre, unless the caller picks one.
_CENTRE_NORMAL = (0.0, 0.0, 0.0)


@dataclasses.dataclass(frozen=True, eq=False)
class PointDistances:
    """Signed distances of the body points to a costmap, with gradients.

    Attributes:
        distance: (T, P) [m] signed distance from each point's sphere to the costmap surface
            (negative inside).
        normal: (T, P, 3) unit workspace gradient of ``distance`` w.r.t. the point position.
        gradient: (T, P, n) [m/rad] d distance / dq = normal^T J.
        positions: (T, P, 3) [m] point positions.
        jacobians: (T, P, 3, n) [m/rad] point Jacobians.
    """

    distance: np.ndarray
    normal: np.ndarray
    gradient: np.ndarray
    positions: np.ndarray
    jacobians: np.ndarray


def sphere_signed_distance(
    positions: np.ndarray,
    point_radii: np.ndarray,
    centers: np.ndarray,
    radius: npt.ArrayLike,
    *,
    at_centre: tuple[float, float, float] = _CENTRE_NORMAL,
) -> tuple[np.ndarray, np.ndarray]:
    """``d = ||x - c|| - R - r`` (T, P) [m] and the unit normal ``(x - c)/||x - c||`` (T, P, 3).

    Args:
        positions: (T, P, 3) [m] point positions.
        point_radii: (P,) [m] point sphere radii.
        centers: (T, 3) [m] sphere centre per waypoint.
        radius: Sphere radius [m], scalar or (T,).
        at_centre: Normal given to a point exactly at the centre, where it is undefined.
    """
    radius = np.asarray(radius, dtype=float)
    radius = radius[:, None] if radius.ndim == 1 else radius
    v = positions - centers[:, None, :]  # (T, P, 3)
    dist = np.sqrt(np.sum(v * v, axis=-1))
    safe = dist > 1e-12
    normal = np.where(safe[..., None], v / np.where(safe, dist, 1.0)[..., None], at_centre)
    return dist - radius - point_radii, normal


def spheres_signed_distance(
    positions: np.ndarray,
    point_radii: np.ndarray,
    centers: np.ndarray,
    radii: npt.ArrayLike,
    *,
    at_centre: tuple[float, float, float] = _CENTRE_NORMAL,
) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (T, P) [m] of point spheres to the union of S moving spheres, in one
    batched query, and the unit normal (T, P, 3) of the nearest sphere.

    ``d = min_s ||x - c_s|| - R_s - r``: exact for a point outside all spheres (the distance to
    the union), the deepest-sphere penetration inside one.

    Args:
        positions: (T, P, 3) [m] point positions.
        point_radii: (P,) [m] point sphere radii.
        centers: (T, S, 3) [m] sphere centres per waypoint.
        radii: (S,) or (T, S) [m] sphere radii.
        at_centre: Normal given to a point exactly at a centre.
    """
    radii = np.broadcast_to(np.asarray(radii, dtype=float), centers.shape[:2])  # (T, S)
    if _kernels.AVAILABLE:  # the same arithmetic in one compiled pass
        return _kernels.spheres_distance(
            np.ascontiguousarray(positions, dtype=float),
            np.asarray(point_radii, dtype=float),
            np.ascontiguousarray(centers, dtype=float),
            np.ascontiguousarray(radii),
            np.asarray(at_centre, dtype=float),
        )
    v = positions[:, :, None, :] - centers[:, None, :, :]  # (T, P, S, 3)
    dist = np.sqrt(np.sum(v * v, axis=-1))  # (T, P, S)
    gap = dist - radii[:, None, :]  # (T, P, S)
    s = np.argmin(gap, axis=-1)[..., None]  # (T, P, 1) nearest sphere
    near = np.take_along_axis(dist, s, axis=-1)[..., 0]  # (T, P)
    vn = np.take_along_axis(v, s[..., None], axis=2)[:, :, 0]  # (T, P, 3)
    safe = near > 1e-12
    normal = np.where(safe[..., None], vn / np.where(safe, near, 1.0)[..., None], at_centre)
    return np.take_along_axis(gap, s, axis=-1)[..., 0] - point_radii, normal


def sphere_distance(
    positions: np.ndarray,
    jacobians: np.ndarray,
    point_radii: np.ndarray,
    centers: npt.ArrayLike,
    radius: float | npt.ArrayLike,
) -> PointDistances:
    """Signed distance of point spheres to a moving sphere, and its gradient.

    Args:
        positions: (T, P, 3) [m] point positions.
        jacobians: (T, P, 3, n) point Jacobians.
        point_radii: (P,) [m] point sphere radii.
        centers: (T, 3) [m] sphere centre per waypoint (the human's hand h(t)).
        radius: Sphere radius [m], scalar or (T,).

    Returns:
        d = ||x - c|| - R - r and n = (x - c)/||x - c|| (a point exactly at the centre gets a
        zero normal and gradient).
    """
    centers = np.asarray(centers, dtype=float)
    if centers.shape != (positions.shape[0], 3):
        raise InvalidParameterError(
            f"centers must have shape ({positions.shape[0]}, 3), got {centers.shape}"
        )
    distance, normal = sphere_signed_distance(positions, point_radii, centers, radius)
    gradient = np.einsum("tpi,tpin->tpn", normal, jacobians, optimize=False)
    return PointDistances(
        distance=distance,
        normal=normal,
        gradient=gradient,
        positions=positions,
        jacobians=jacobians,
    )


def _quat_z_axis(quat: np.ndarray) -> np.ndarray:
    w, x, y, z = np.moveaxis(quat, -1, 0)
    return np.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=-1)


def cylinder_distance(
    positions: np.ndarray,
    jacobians: np.ndarray,
    point_radii: np.ndarray,
    cylinder: SpineCylinder,
) -> PointDistances:
    """Signed distance of point spheres to the (moving, resizing) cylinder baseline.

    Exact signed distance to a finite solid cylinder (nearest point on the side, a cap or a
    rim), minus the point radius.

    Args:
        positions: (T, P, 3) [m] point positions.
        jacobians: (T, P, 3, n) point Jacobians.
        point_radii: (P,) [m] point sphere radii.
        cylinder: The cylinder per waypoint (fields of leading shape (T,)).
    """
    center = np.asarray(cylinder.center, dtype=float)[:, None, :]  # (T, 1, 3)
    axis = _quat_z_axis(np.asarray(cylinder.quat, dtype=float))[:, None, :]
    half = np.asarray(cylinder.half_height, dtype=float)[:, None]
    rad = np.asarray(cylinder.radius, dtype=float)[:, None]
    v = positions - center
    a = np.sum(v * axis, axis=-1)  # (T, P) axial coordinate
    w = v - a[..., None] * axis  # radial vector
    rho = np.linalg.norm(w, axis=-1)
    w_hat = w / np.where(rho > 1e-12, rho, np.inf)[..., None]
    dr, da = rho - rad, np.abs(a) - half
    s_axis = np.where(a >= 0, 1.0, -1.0)[..., None] * axis
    out_r, out_a = np.maximum(dr, 0.0), np.maximum(da, 0.0)
    outside = np.hypot(out_r, out_a)
    is_out = outside > 0
    dist = np.where(is_out, outside, np.maximum(dr, da))
    n_out = (out_r[..., None] * w_hat + out_a[..., None] * s_axis) / np.where(is_out, outside, 1.0)[
        ..., None
    ]
    n_in = np.where((dr >= da)[..., None], w_hat, s_axis)
    normal = np.where(is_out[..., None], n_out, n_in)
    gradient = np.einsum("tpi,tpin->tpn", normal, jacobians)
    return PointDistances(
        distance=dist - point_radii,
        normal=normal,
        gradient=gradient,
        positions=positions,
        jacobians=jacobians,
    )
