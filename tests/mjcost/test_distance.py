"""Distance queries: body points, Jacobians and signed-distance gradients vs finite differences."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjcost.errors import InvalidParameterError
from mjcost.sim.distance import ArmDistance, ArmPoints
from mjcost.sim.scene import Scene
from mjcost.sim.signed_distance import cylinder_distance, sphere_distance
from mjcost.sim.skeleton import SpineCylinder

_EPS = 1e-6  # [rad] central-difference step


def _fd_gradient(fn, q: np.ndarray) -> np.ndarray:
    """(T, P, n) central differences of fn(q) -> (T, P) w.r.t. every joint of every waypoint."""
    grad = np.empty(fn(q).shape + (q.shape[1],))
    for k in range(q.shape[1]):
        step = np.zeros_like(q)
        step[:, k] = _EPS
        grad[..., k] = (fn(q + step) - fn(q - step)) / (2 * _EPS)
    return grad


def _random_cylinder(rng: np.random.Generator, n: int) -> SpineCylinder:
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    return SpineCylinder(
        center=rng.normal((0.5, 0.0, 1.2), 0.15, size=(n, 3)),
        quat=quat,
        half_height=rng.uniform(0.2, 0.4, size=n),
        radius=rng.uniform(0.15, 0.3, size=n),
    )


@pytest.mark.parametrize("method", ["axes", "mujoco"])
def test_sphere_distance_gradient_matches_finite_differences(
    scene: Scene, rng, random_q, method
) -> None:
    q = random_q(scene, rng, 6)
    centers = rng.normal((0.5, 0.0, 1.3), 0.25, size=(6, 3))
    dist = ArmDistance(scene, method=method)
    out = dist.to_sphere(q, centers, 0.3)
    n_p = dist.n_points
    assert out.distance.shape == (6, n_p) and out.gradient.shape == (6, n_p, 7)
    assert out.positions.shape == (6, n_p, 3) and out.jacobians.shape == (6, n_p, 3, 7)
    fd = _fd_gradient(lambda x: dist.to_sphere(x, centers, 0.3).distance, q)
    np.testing.assert_allclose(out.gradient, fd, atol=1e-5)
    fd_pos = np.stack(
        [
            (
                dist.kinematics(q + _EPS * np.eye(7)[k]).positions
                - dist.kinematics(q - _EPS * np.eye(7)[k]).positions
            )
            / (2 * _EPS)
            for k in range(7)
        ],
        axis=-1,
    )
    np.testing.assert_allclose(out.jacobians, fd_pos, atol=1e-5)


def test_both_jacobian_methods_agree_with_mj_jac(scene: Scene, rng, random_q) -> None:
    q = random_q(scene, rng, 3)
    fast = ArmDistance(scene).kinematics(q)
    ref = ArmDistance(scene, method="mujoco").kinematics(q)
    np.testing.assert_allclose(fast.jacobians, ref.jacobians, atol=1e-12)
    m, d = scene.model, mujoco.MjData(scene.model)
    points = ArmPoints.from_scene(scene)
    jacp = np.zeros((3, m.nv))
    for t in range(3):
        d.qpos[scene.arm_qpos_adr] = q[t]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for p, body in enumerate(points.body_ids):
            local = d.xpos[body] + d.xmat[body].reshape(3, 3) @ points.local_pos[p]
            np.testing.assert_allclose(fast.positions[t, p], local, atol=1e-12)
            mujoco.mj_jac(m, d, jacp, None, fast.positions[t, p], body)
            np.testing.assert_allclose(fast.jacobians[t, p], jacp[:, scene.arm_dof_adr], atol=1e-12)


def test_cylinder_distance_gradient_matches_finite_differences(scene: Scene, rng, random_q) -> None:
    q = random_q(scene, rng, 6)
    cyl = _random_cylinder(rng, 6)
    dist = ArmDistance(scene)
    out = dist.to_cylinder(q, cyl)
    fd = _fd_gradient(lambda x: dist.to_cylinder(x, cyl).distance, q)
    np.testing.assert_allclose(out.gradient, fd, atol=1e-5)
    assert (out.distance < 0).any() or (out.distance > 0).all()


def test_cylinder_distance_known_points() -> None:
    cyl = SpineCylinder(
        np.zeros((1, 3)), np.array([[1.0, 0, 0, 0]]), np.array([0.5]), np.array([0.2])
    )
    pts = np.array([[[0.5, 0, 0], [0, 0, 0.9], [0.3, 0.4, 0.9], [0.05, 0, 0.1], [0, 0, -0.45]]])
    jac = np.zeros((1, 5, 3, 1))
    out = cylinder_distance(pts, jac, np.zeros(5), cyl)
    np.testing.assert_allclose(out.distance[0], [0.3, 0.4, np.hypot(0.3, 0.4), -0.15, -0.05])
    np.testing.assert_allclose(out.normal[0, 0], (1, 0, 0))
    np.testing.assert_allclose(out.normal[0, 4], (0, 0, -1))


def test_sphere_distance_known_values_and_radius_per_waypoint() -> None:
    pos = np.array([[[1.0, 0, 0]], [[0, 2.0, 0]]])  # (T=2, P=1, 3)
    jac = np.ones((2, 1, 3, 2))
    out = sphere_distance(pos, jac, np.array([0.1]), np.zeros((2, 3)), np.array([0.5, 1.0]))
    np.testing.assert_allclose(out.distance[:, 0], [0.4, 0.9])
    np.testing.assert_allclose(out.normal[:, 0], [[1, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose(out.gradient[:, 0], [[1, 1], [1, 1]])
    with pytest.raises(InvalidParameterError, match="centers"):
        sphere_distance(pos, jac, np.array([0.1]), np.zeros((3, 3)), 0.5)


def test_points_bound_the_arm_geoms_like_mj_geom_distance(
    fresh_scene: Scene, rng, random_q
) -> None:
    s = fresh_scene
    s.set_radius("A107", 0.25)
    sphere = s.costmap_geom_ids["A107"]
    dist = ArmDistance(s)
    pts = dist.points
    m = s.model
    for q in random_q(s, rng, 4):
        center = rng.normal((0.5, 0.0, 1.3), 0.2)
        s.set_arm_q(q)
        s.data.mocap_pos[s.hand_mocap_id] = center
        s.forward()
        d_pts = dist.to_sphere(q[None], center[None], 0.25).distance[0]
        for g in np.unique(pts.geom_ids):
            exact = mujoco.mj_geomDistance(m, s.data, int(g), sphere, 10.0, None)
            approx = d_pts[pts.geom_ids == g].min()
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
                # spheres along the axis with the capsule radius: never closer than the capsule,
                # and within the sagitta of the point spacing
                assert exact - 1e-9 <= approx <= exact + 0.01, m.geom(g).name
            else:  # boxes: covered by bounding spheres, conservative by at most a few cm
                assert exact - 0.03 <= approx <= exact + 1e-9, m.geom(g).name


def test_points_cover_every_moving_collision_geom(scene: Scene) -> None:
    m = scene.model
    pts = ArmPoints.from_scene(scene)
    moving = {
        g
        for b in scene.arm_body_ids
        if m.body_weldid[b] != 0
        for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b])
        if m.geom_contype[g] or m.geom_conaffinity[g]
    }
    assert set(pts.geom_ids) == moving
    assert m.body("arm/link0").id not in pts.body_ids  # welded to the world: no joint moves it
    with_base = ArmPoints.from_scene(scene, include_static=True)
    assert m.body("arm/link0").id in with_base.body_ids
    coarse = ArmPoints.from_scene(scene, spacing=0.2)
    assert len(coarse) < len(pts)
    for g in moving:  # capsule end caps are covered by the end points' spheres
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            on = pts.local_pos[pts.geom_ids == g] - m.geom_pos[g]
            span = np.linalg.norm(on[0] - on[-1])
            assert span == pytest.approx(2 * m.geom_size[g, 1], abs=1e-9)


def test_default_radius_is_the_active_one_and_bad_q_is_refused(fresh_scene: Scene) -> None:
    dist = ArmDistance(fresh_scene)
    q = fresh_scene.home_q[None]
    c = np.array([[0.5, 0.0, 1.3]])
    fresh_scene.set_active("A113")
    np.testing.assert_allclose(dist.to_sphere(q, c).distance, dist.to_sphere(q, c, 0.2).distance)
    before = fresh_scene.arm_q()
    dist.to_sphere(np.zeros((3, 7)), np.zeros((3, 3)))
    np.testing.assert_array_equal(fresh_scene.arm_q(), before)  # own MjData: scene untouched
    with pytest.raises(InvalidParameterError, match=r"\(T, 7\)"):
        dist.kinematics(np.zeros((4, 6)))


_SHAPES_ARM = """
<mujoco>
  <compiler angle="radian"/>
  <worldbody>
    <body name="b">
      <joint name="j" axis="0 0 1"/>
      <geom name="box" type="box" size="0.05 0.12 0.03" pos="0.1 0 0" euler="0.3 0.2 0.1"/>
      <geom name="cyl" type="cylinder" size="0.04 0.15" pos="0 0.3 0"/>
      <geom name="disc" type="cylinder" size="0.1 0.02" pos="0 -0.3 0"/>
      <geom name="ell" type="ellipsoid" size="0.03 0.08 0.05" pos="0.3 0.3 0"/>
      <site name="tip" pos="0.2 0 0"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_bounding_spheres_contain_every_solid(tmp_path, rng) -> None:
    from mjcost.sim.scene import ArmConfig, build_scene

    path = tmp_path / "shapes.xml"
    path.write_text(_SHAPES_ARM)
    scene = build_scene(0.2, arm=ArmConfig(path, "tip", ("j",)))
    m = scene.model
    pts = ArmPoints.from_scene(scene, spacing=0.05)
    for name in ("box", "cyl", "disc", "ell"):
        g = m.geom(f"arm/{name}").id
        size = m.geom_size[g]
        # random points inside the solid, geom frame
        u = rng.uniform(-1, 1, size=(4000, 3))
        if name == "box":
            inside = u * size
        elif name in ("cyl", "disc"):
            u = u[np.hypot(u[:, 0], u[:, 1]) <= 1]
            inside = u * (size[0], size[0], size[1])
        else:
            inside = u[np.linalg.norm(u, axis=1) <= 1] * size
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, m.geom_quat[g])
        body_frame = inside @ mat.reshape(3, 3).T + m.geom_pos[g]
        mine = pts.geom_ids == g
        gap = (
            np.linalg.norm(body_frame[:, None] - pts.local_pos[mine][None], axis=-1)
            - pts.radii[mine]
        )
        assert gap.min(axis=1).max() <= 1e-12, name


def test_jacobian_transpose_from_frames_equals_explicit_jacobians(rng) -> None:
    """The planner's J^T v from joint frames matches the explicit MuJoCo-checked Jacobians."""
    from mjcost.sim.distance import ArmDistance
    from mjcost.sim.scene import build_scene

    scene = build_scene(0.4)
    dist = ArmDistance(scene, spacing=0.06)
    q = scene.home_q + 0.4 * rng.standard_normal((9, scene.n_arm))
    q = np.clip(q, scene.joint_limits[:, 0], scene.joint_limits[:, 1])
    kin = dist.kinematics(q)
    frames = dist.frames(q)
    assert np.allclose(frames.positions, kin.positions, atol=1e-12)
    v = rng.standard_normal(frames.positions.shape)
    expected = np.einsum("tpi,tpin->tn", v, kin.jacobians)
    assert np.allclose(dist.apply_jacobian_transpose(frames, v), expected, atol=1e-10)


def test_the_distance_functions_are_still_importable_from_distance() -> None:
    """They moved to mjcost.sim.signed_distance; the old import path names the same objects."""
    from mjcost.sim import distance, signed_distance

    for name in signed_distance.__all__:
        assert getattr(distance, name) is getattr(signed_distance, name)
