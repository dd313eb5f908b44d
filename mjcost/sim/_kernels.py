"""Numba kernels of the planner's per-evaluation geometry (optional; numpy has the reference).

CHOMP evaluates every body point at every waypoint (64 × ~50 points) once per iteration; in
numpy the static-SDF lookup and the sphere distances are a dozen temporary arrays each, which
costs several times the MuJoCo kinematics they follow. These fused loops do the same arithmetic
in one compiled pass: :func:`sdf_query` is ``mjcost.sim.sdf.GridSDF._interpolate`` (trilinear value
and gradient, box culling of ``query(max_distance=...)``), :func:`spheres_distance` is
``mjcost.sim.signed_distance.spheres_signed_distance``; tests compare them with the numpy paths.
"""

from __future__ import annotations

import functools
import math

import numpy as np

try:  # numba is a declared dependency, but the numpy path must keep working without it.
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba cannot be installed
    numba = None  # type: ignore[assignment]
    AVAILABLE = False

__all__ = [
    "AVAILABLE",
    "warm_up",
    "epsilon_obstacle",
    "jacobian_transpose",
    "point_frames",
    "sdf_query",
    "spheres_distance",
]


def _sdf_query(flat, shape, origin, spacing, p, lo, hi, far):  # pragma: no cover - compiled
    """(N,) distances and (N, 3) gradients of points p (N, 3); points outside every box
    [lo, hi] (k, 3) get ``far`` and a zero gradient (no culling when lo is empty)."""
    n_pts = p.shape[0]
    nx, ny, nz = shape[0], shape[1], shape[2]
    sx = ny * nz
    sy = nz
    inv = 1.0 / spacing
    d = np.empty(n_pts)
    g = np.empty((n_pts, 3))
    n_box = lo.shape[0]
    for i in range(n_pts):
        x, y, z = p[i, 0], p[i, 1], p[i, 2]
        if n_box > 0:
            near = False
            for b in range(n_box):
                if (
                    x >= lo[b, 0]
                    and x <= hi[b, 0]
                    and y >= lo[b, 1]
                    and y <= hi[b, 1]
                    and z >= lo[b, 2]
                    and z <= hi[b, 2]
                ):
                    near = True
                    break
            if not near:
                d[i] = far
                g[i, 0] = 0.0
                g[i, 1] = 0.0
                g[i, 2] = 0.0
                continue
        ux = min(max((x - origin[0]) * inv, 0.0), nx - 1 - 1e-9)
        uy = min(max((y - origin[1]) * inv, 0.0), ny - 1 - 1e-9)
        uz = min(max((z - origin[2]) * inv, 0.0), nz - 1 - 1e-9)
        ix, iy, iz = int(ux), int(uy), int(uz)
        fx, fy, fz = ux - ix, uy - iy, uz - iz
        base = ix * sx + iy * sy + iz
        c000, c001 = flat[base], flat[base + 1]
        c010, c011 = flat[base + sy], flat[base + sy + 1]
        c100, c101 = flat[base + sx], flat[base + sx + 1]
        c110, c111 = flat[base + sx + sy], flat[base + sx + sy + 1]
        dz00, dz01, dz10, dz11 = c001 - c000, c011 - c010, c101 - c100, c111 - c110
        cz00 = c000 + dz00 * fz
        cz01 = c010 + dz01 * fz
        cz10 = c100 + dz10 * fz
        cz11 = c110 + dz11 * fz
        cy0 = cz00 + (cz01 - cz00) * fy
        cy1 = cz10 + (cz11 - cz10) * fy
        dy0 = cz01 - cz00
        dy1 = cz11 - cz10
        dzy0 = dz00 + (dz01 - dz00) * fy
        dzy1 = dz10 + (dz11 - dz10) * fy
        d[i] = cy0 + (cy1 - cy0) * fx
        g[i, 0] = (cy1 - cy0) * inv
        g[i, 1] = (dy0 + (dy1 - dy0) * fx) * inv
        g[i, 2] = (dzy0 + (dzy1 - dzy0) * fx) * inv
    return d, g


def _spheres_distance(positions, point_radii, centers, radii, at_centre):  # pragma: no cover
    """(T, P) signed distance of point spheres to the union of S moving spheres (T, S, 3) of
    radii (T, S) and the unit normal (T, P, 3) of the nearest one (``at_centre`` exactly at a
    centre)."""
    n_t, n_p = positions.shape[0], positions.shape[1]
    n_s = centers.shape[1]
    d = np.empty((n_t, n_p))
    normal = np.empty((n_t, n_p, 3))
    for t in range(n_t):
        for q in range(n_p):
            x, y, z = positions[t, q, 0], positions[t, q, 1], positions[t, q, 2]
            best_gap = np.inf
            bx = by = bz = 0.0
            bd = 0.0
            for s in range(n_s):
                vx = x - centers[t, s, 0]
                vy = y - centers[t, s, 1]
                vz = z - centers[t, s, 2]
                dist = math.sqrt(vx * vx + vy * vy + vz * vz)
                gap = dist - radii[t, s]
                if gap < best_gap:
                    best_gap, bd, bx, by, bz = gap, dist, vx, vy, vz
            d[t, q] = best_gap - point_radii[q]
            if bd > 1e-12:
                normal[t, q, 0] = bx / bd
                normal[t, q, 1] = by / bd
                normal[t, q, 2] = bz / bd
            else:
                normal[t, q, 0] = at_centre[0]
                normal[t, q, 1] = at_centre[1]
                normal[t, q, 2] = at_centre[2]
    return d, normal


def _point_frames(xpos, xmat, pb, local, jb, jpos, jaxis):  # pragma: no cover - compiled
    """Point positions (T, P, 3) and joint anchors/axes (T, n, 3) from body frames xpos
    (T, B, 3) and xmat (T, B, 9): ``x = xpos[b] + R[b] local``, as mj_kinematics does."""
    n_t, n_p, n_j = xpos.shape[0], pb.shape[0], jb.shape[0]
    pos = np.empty((n_t, n_p, 3))
    anchor = np.empty((n_t, n_j, 3))
    axis = np.empty((n_t, n_j, 3))
    for t in range(n_t):
        for q in range(n_p):
            b = pb[q]
            for i in range(3):
                pos[t, q, i] = (
                    xpos[t, b, i]
                    + xmat[t, b, 3 * i] * local[q, 0]
                    + xmat[t, b, 3 * i + 1] * local[q, 1]
                    + xmat[t, b, 3 * i + 2] * local[q, 2]
                )
        for k in range(n_j):
            b = jb[k]
            for i in range(3):
                r0, r1, r2 = xmat[t, b, 3 * i], xmat[t, b, 3 * i + 1], xmat[t, b, 3 * i + 2]
                anchor[t, k, i] = (
                    xpos[t, b, i] + r0 * jpos[k, 0] + r1 * jpos[k, 1] + r2 * jpos[k, 2]
                )
                axis[t, k, i] = r0 * jaxis[k, 0] + r1 * jaxis[k, 1] + r2 * jaxis[k, 2]
    return pos, anchor, axis


def _jacobian_transpose(x, v, mask, anchor, axis, is_hinge):  # pragma: no cover - compiled
    """(T, n) ``sum_p J_tp^T v_tp``: hinge ``a_k · ((x_p − o_k) × v_p)``, slide ``a_k · v_p``,
    over the points p each joint k moves (``mask`` (P, n) > 0)."""
    n_t, n_p, n_j = x.shape[0], x.shape[1], mask.shape[1]
    out = np.zeros((n_t, n_j))
    for t in range(n_t):
        for k in range(n_j):
            s1x = s1y = s1z = 0.0  # sum of x × v
            s2x = s2y = s2z = 0.0  # sum of v
            for q in range(n_p):
                if mask[q, k] == 0.0:
                    continue
                vx, vy, vz = v[t, q, 0], v[t, q, 1], v[t, q, 2]
                if vx == 0.0 and vy == 0.0 and vz == 0.0:
                    continue
                px, py, pz = x[t, q, 0], x[t, q, 1], x[t, q, 2]
                s1x += py * vz - pz * vy
                s1y += pz * vx - px * vz
                s1z += px * vy - py * vx
                s2x += vx
                s2y += vy
                s2z += vz
            ax, ay, az = axis[t, k, 0], axis[t, k, 1], axis[t, k, 2]
            if is_hinge[k]:
                ox, oy, oz = anchor[t, k, 0], anchor[t, k, 1], anchor[t, k, 2]
                cx = s1x - (oy * s2z - oz * s2y)
                cy = s1y - (oz * s2x - ox * s2z)
                cz = s1z - (ox * s2y - oy * s2x)
                out[t, k] = ax * cx + ay * cy + az * cz
            else:
                out[t, k] = ax * s2x + ay * s2y + az * s2z
    return out


def _epsilon_obstacle(x, distance, normal, dt, epsilon, v_ref):  # pragma: no cover - compiled
    """Cost and (n, P, 3) position gradient of CHOMP's ε potential weighted by arc length,
    ``dt Σ c(d_ip) s_ip`` over the interior waypoints (the numpy reference is
    ``mjcost.plan.chomp.obstacle_workspace_gradient`` without a ``potential``)."""
    n, n_p = x.shape[0], x.shape[1]
    gx = np.zeros((n, n_p, 3))
    cost = 0.0
    inv2dt = 1.0 / (2.0 * dt)
    for i in range(1, n - 1):
        for q in range(n_p):
            d = distance[i, q]
            if d > epsilon:
                continue  # c = dc = 0: no cost, no gradient
            if d < 0.0:
                c = -d + 0.5 * epsilon
                dc = -1.0
            else:
                c = (d - epsilon) ** 2 / (2.0 * epsilon)
                dc = (d - epsilon) / epsilon
            vx = (x[i + 1, q, 0] - x[i - 1, q, 0]) * inv2dt
            vy = (x[i + 1, q, 1] - x[i - 1, q, 1]) * inv2dt
            vz = (x[i + 1, q, 2] - x[i - 1, q, 2]) * inv2dt
            s = math.sqrt(vx * vx + vy * vy + vz * vz + v_ref * v_ref)
            cost += c * s
            a = dt * dc * s
            gx[i, q, 0] += a * normal[i, q, 0]
            gx[i, q, 1] += a * normal[i, q, 1]
            gx[i, q, 2] += a * normal[i, q, 2]
            w = 0.5 * c / s  # s_i depends on +x_{i+1} and -x_{i-1}
            if i + 1 < n - 1:
                gx[i + 1, q, 0] += w * vx
                gx[i + 1, q, 1] += w * vy
                gx[i + 1, q, 2] += w * vz
            if i - 1 > 0:
                gx[i - 1, q, 0] -= w * vx
                gx[i - 1, q, 1] -= w * vy
                gx[i - 1, q, 2] -= w * vz
    return dt * cost, gx


@functools.cache
def warm_up() -> None:
    """Load every kernel for the argument types the planner passes (from numba's on-disk
    cache after the first run; compiled once otherwise), so the first plan of a process does
    not pay it. Idempotent and cheap after the first call."""
    if not AVAILABLE:
        return
    f3 = np.zeros((2, 1, 3))
    f2 = np.zeros((2, 1))
    one = np.zeros(1)
    ints = np.zeros(1, dtype=np.int64)
    sdf_query(
        np.zeros(8), np.array([2, 2, 2]), np.zeros(3), 1.0, np.zeros((1, 3)), f3[0], f3[0], 0.0
    )
    sdf_query(
        np.zeros(8),
        np.array([2, 2, 2]),
        np.zeros(3),
        1.0,
        np.zeros((1, 3)),
        np.zeros((0, 3)),
        np.zeros((0, 3)),
        0.0,
    )
    spheres_distance(f3, one, f3, f2, np.zeros(3))
    point_frames(
        f3, np.zeros((2, 1, 9)), ints, np.zeros((1, 3)), ints, np.zeros((1, 3)), np.zeros((1, 3))
    )
    jacobian_transpose(f3, f3, np.zeros((1, 1)), f3, f3, np.zeros(1, dtype=bool))
    epsilon_obstacle(np.zeros((3, 1, 3)), np.zeros((3, 1)), np.zeros((3, 1, 3)), 1.0, 1.0, 1.0)


if AVAILABLE:
    _jit = numba.njit(cache=True, nogil=True)
    sdf_query = _jit(_sdf_query)
    spheres_distance = _jit(_spheres_distance)
    point_frames = _jit(_point_frames)
    jacobian_transpose = _jit(_jacobian_transpose)
    epsilon_obstacle = _jit(_epsilon_obstacle)
else:  # pragma: no cover
    sdf_query = spheres_distance = point_frames = None  # type: ignore[assignment]
    jacobian_transpose = epsilon_obstacle = None  # type: ignore[assignment]
