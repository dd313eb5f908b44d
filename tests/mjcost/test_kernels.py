"""The compiled planner kernels agree with their numpy references."""

from __future__ import annotations

import numpy as np

from mjcost import _kernels
from mjcost.distance import spheres_signed_distance
from mjcost.sdf import GridSDF


def test_kernels_are_compiled() -> None:
    assert _kernels.AVAILABLE  # numba is a dependency: the fast path must be the one tested


def test_sdf_query_matches_the_numpy_reference() -> None:
    rng = np.random.default_rng(0)
    boxes = np.array([[[0.1, 0.1, 0.1], [0.3, 0.2, 0.4]], [[0.5, 0.4, 0.0], [0.7, 0.6, 0.2]]])
    sdf = GridSDF(np.array([-0.1, 0.0, 0.05]), 0.03, rng.normal(size=(30, 25, 20)), boxes)
    pts = rng.uniform(-0.3, 1.0, size=(4000, 3))  # inside and outside the grid
    for far in (None, 0.1):
        d, g = sdf.query(pts, max_distance=far)
        d0, g0 = sdf._query_numpy(pts, far)
        np.testing.assert_allclose(d, d0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(g, g0, rtol=0, atol=1e-9)
    assert np.any(d == 0.1) and np.any(d != 0.1)  # both branches were exercised


def test_spheres_distance_matches_the_numpy_reference() -> None:
    rng = np.random.default_rng(1)
    pos = rng.normal(size=(9, 11, 3))
    centres = rng.normal(size=(9, 3, 3))
    centres[2, 1] = pos[2, 4]  # a point exactly at a centre
    radii = np.array([0.2, 0.5, 0.3])
    pr = rng.uniform(0.0, 0.05, 11)
    d, n = _kernels.spheres_distance(
        pos, pr, centres, np.tile(radii, (9, 1)), np.array([0.0, 0.0, 1.0])
    )
    # the numpy reference, as spheres_signed_distance computes it without the kernel
    v = pos[:, :, None] - centres[:, None]
    dist = np.linalg.norm(v, axis=-1)
    s = np.argmin(dist - radii, axis=-1)
    near = np.take_along_axis(dist, s[..., None], -1)[..., 0]
    np.testing.assert_allclose(d, near - radii[s] - pr, atol=1e-12)
    safe = near > 1e-12
    vn = np.take_along_axis(v, s[..., None, None], 2)[:, :, 0]
    np.testing.assert_allclose(n[safe], vn[safe] / near[safe][:, None], atol=1e-12)
    np.testing.assert_array_equal(n[~safe], [[0.0, 0.0, 1.0]] * int((~safe).sum()))
    d2, n2 = spheres_signed_distance(pos, pr, centres, radii, at_centre=(0.0, 0.0, 1.0))
    np.testing.assert_array_equal(d2, d)
