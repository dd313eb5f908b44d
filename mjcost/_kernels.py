"""Numba kernels of the planner's per-evaluation geometry (optional; numpy has the reference).

CHOMP evaluates every body point at every waypoint (64 × ~50 points) once per iteration; in
numpy the static-SDF lookup and the sphere distances are a dozen temporary arrays each, which
costs several times the MuJoCo kinematics they follow. These fused loops do the same arithmetic
in one compiled pass: :func:`sdf_query` is ``mjcost.sdf.GridSDF._interpolate`` (trilinear value
and gradient, box culling of ``query(max_distance=...)``), :func:`spheres_distance` is
``mjcost.distance.spheres_signed_distance``; tests compare them with the numpy paths.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numba is a declared dependency, but the numpy path must keep working without it.
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba cannot be installed
    numba = None
    AVAILABLE = False

__all__ = ["AVAILABLE", "sdf_query", "spheres_distance"]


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


if AVAILABLE:
    sdf_query = numba.njit(cache=True, nogil=True)(_sdf_query)
    spheres_distance = numba.njit(cache=True, nogil=True)(_spheres_distance)
else:  # pragma: no cover
    sdf_query = None
    spheres_distance = None
