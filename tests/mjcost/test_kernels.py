"""The compiled planner kernels agree with their numpy references."""

from __future__ import annotations

import numpy as np

from mjcost.sim import _kernels
from mjcost.sim.sdf import GridSDF
from mjcost.sim.signed_distance import spheres_signed_distance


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


def test_epsilon_obstacle_matches_the_numpy_reference() -> None:
    from mjcost.plan.chomp import FieldDistances, chomp_potential, obstacle_workspace_gradient

    rng = np.random.default_rng(2)
    x = np.cumsum(rng.normal(scale=0.01, size=(20, 7, 3)), axis=0)
    d = rng.uniform(-0.05, 0.08, size=(20, 7))  # inside, in the band and beyond it
    nrm = rng.normal(size=(20, 7, 3))
    field = FieldDistances(distance=d, normal=nrm)
    c, g = obstacle_workspace_gradient(x, field, 0.05, epsilon=0.03, v_ref=0.1)
    c0, g0 = obstacle_workspace_gradient(
        x, field, 0.05, epsilon=0.03, v_ref=0.1, potential=lambda u: chomp_potential(u, 0.03)
    )
    assert abs(c - c0) <= 1e-12 * abs(c0) and c0 > 0
    np.testing.assert_allclose(g, g0, rtol=0, atol=1e-12)


def test_frames_and_jacobian_transpose_match_mujoco_jacobians() -> None:
    from mjcost.sim.distance import ArmDistance
    from mjcost.sim.scene import build_scene

    scene = build_scene(0.3)
    dist = ArmDistance(scene, spacing=0.06)
    rng = np.random.default_rng(3)
    lo, hi = scene.joint_limits[:, 0], scene.joint_limits[:, 1]
    q = rng.uniform(lo, hi, size=(5, scene.n_arm))
    kin = ArmDistance(scene, spacing=0.06, method="mujoco").kinematics(q)  # mj_jacBody
    frames = dist.frames(q)
    np.testing.assert_allclose(frames.positions, kin.positions, atol=1e-12)
    np.testing.assert_allclose(dist.jacobians(frames), kin.jacobians, atol=1e-12)
    v = rng.normal(size=kin.positions.shape)
    np.testing.assert_allclose(
        dist.apply_jacobian_transpose(frames, v),
        np.einsum("tpi,tpin->tn", v, kin.jacobians),
        atol=1e-10,
    )
