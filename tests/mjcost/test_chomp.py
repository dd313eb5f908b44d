"""CHOMP core on a toy planar arm with analytic kinematics (the MuJoCo-backed planner has its own tests)."""

from __future__ import annotations

import numpy as np
import pytest

from irl.status import Status
from mjcost.plan.chomp import (
    ChompConfig,
    Evaluation,
    FieldDistances,
    chomp_potential,
    obstacle_cost,
    optimize,
    project_joint_limits,
    smoothness_cost,
    smoothness_matrix,
)

LINKS = np.array([0.4, 0.3, 0.2])


def _planar_points(Q: np.ndarray):
    """Three-link planar arm in the xy plane: points at 3 places per link, with Jacobians."""
    n, d = Q.shape
    cum = np.cumsum(Q, axis=1)  # (n, 3) absolute link angles
    joints = np.zeros((n, 4, 3))
    for k in range(3):
        joints[:, k + 1, 0] = joints[:, k, 0] + LINKS[k] * np.cos(cum[:, k])
        joints[:, k + 1, 1] = joints[:, k, 1] + LINKS[k] * np.sin(cum[:, k])
    pts, jac = [], []
    for k in range(3):
        for f in (0.33, 0.66, 1.0):
            p = joints[:, k] + f * (joints[:, k + 1] - joints[:, k])  # (n, 3)
            J = np.zeros((n, 3, d))
            for j in range(k + 1):  # joints 0..k move this point
                r = p - joints[:, j]
                J[:, 0, j] = -r[:, 1]
                J[:, 1, j] = r[:, 0]
            pts.append(p)
            jac.append(J)
    return np.stack(pts, axis=1), np.stack(jac, axis=1)


def _sphere_field(positions, centre, radius, point_radius=0.02):
    v = positions - centre
    dist = np.linalg.norm(v, axis=-1)
    return FieldDistances(
        distance=dist - radius - point_radius, normal=v / np.maximum(dist, 1e-9)[..., None]
    )


def _evaluator(centre, radius):
    def evaluate(Q):
        x, J = _planar_points(Q)
        return Evaluation.from_jacobians(x, J, {"sphere": _sphere_field(x, centre, radius)})

    return evaluate


def _line(q0, q1, n=32):
    s = np.linspace(0, 1, n)[:, None]
    return (1 - s) * np.asarray(q0) + s * np.asarray(q1)


def test_potential_matches_the_paper() -> None:
    c, dc = chomp_potential([-0.1, 0.0, 0.05, 0.2], 0.1)
    assert np.allclose(c, [0.15, 0.05, 0.0125, 0.0])
    assert np.allclose(dc, [-1.0, -1.0, -0.5, 0.0])


def test_smoothness_gradient_matches_finite_differences(rng) -> None:
    n, dt = 12, 0.1
    Q = rng.normal(size=(n, 3))
    A, C = smoothness_matrix(n, dt, w_velocity=0.3, w_acceleration=1.0)
    g = A @ Q[1:-1] + C @ Q[[0, -1]]
    eps = 1e-6
    for i, k in [(1, 0), (5, 2), (10, 1)]:
        Qp, Qm = Q.copy(), Q.copy()
        Qp[i, k] += eps
        Qm[i, k] -= eps
        fd = (
            smoothness_cost(Qp, dt, w_velocity=0.3, w_acceleration=1.0)
            - smoothness_cost(Qm, dt, w_velocity=0.3, w_acceleration=1.0)
        ) / (2 * eps)
        assert g[i - 1, k] == pytest.approx(fd, rel=1e-6)
    assert np.all(np.linalg.eigvalsh(A) > 0)


def test_obstacle_gradient_matches_finite_differences(rng) -> None:
    centre, radius = np.array([0.45, 0.35, 0.0]), 0.15
    evaluate = _evaluator(centre, radius)
    Q = _line([0.2, 0.3, 0.1], [1.3, 0.4, -0.2], n=16) + 0.05 * rng.normal(size=(16, 3))
    ev = evaluate(Q)
    assert np.any(ev.fields["sphere"].distance < 0.03), "the test must touch the band"

    def f(Qf):
        return obstacle_cost(evaluate(Qf), "sphere", 0.1, epsilon=0.03, v_ref=0.1)

    _assert_gradient(f, Q, abs_tol=1e-8)


def _assert_gradient(f, Q, *, abs_tol: float) -> None:
    """f(Q) -> (cost, grad over the interior waypoints) agrees with central differences."""
    _, grad = f(Q)
    eps = 1e-6
    for i in range(1, len(Q) - 1):
        for k in range(Q.shape[1]):
            Qp, Qm = Q.copy(), Q.copy()
            Qp[i, k] += eps
            Qm[i, k] -= eps
            fd = (f(Qp)[0] - f(Qm)[0]) / (2 * eps)
            assert grad[i - 1, k] == pytest.approx(fd, rel=1e-4, abs=abs_tol)


def test_straight_line_is_kept_with_nothing_nearby() -> None:
    Q0 = _line([0.2, 0.3, 0.1], [1.3, 0.4, -0.2])
    res = optimize(
        Q0, _evaluator(np.array([5.0, 5.0, 0.0]), 0.1), 0.1, -np.pi * np.ones(3), np.pi * np.ones(3)
    )
    assert np.abs(res.trajectory - Q0).max() < 1e-9
    assert res.status is Status.CONVERGED and res.collision_free and res.iterations == 0


def test_obstacle_across_the_line_is_cleared_with_endpoints_fixed() -> None:
    Q0 = _line([0.2, 0.3, 0.1], [1.3, 0.4, -0.2])
    x, _ = _planar_points(Q0)
    centre = x[16, 8] + np.array([0.004, -0.003, 0.0])  # right on the path of the tip
    res = optimize(Q0, _evaluator(centre, 0.1), 0.1, -np.pi * np.ones(3), np.pi * np.ones(3))
    ev = _evaluator(centre, 0.1)(res.trajectory)
    assert ev.fields["sphere"].distance.min() >= -1e-3
    assert res.collision_free
    assert np.array_equal(res.trajectory[[0, -1]], Q0[[0, -1]])
    assert res.status in (Status.COLLISION_FREE, Status.CONVERGED)


def test_joint_limits_hold() -> None:
    Q0 = _line([0.2, 0.3, 0.1], [1.3, 0.4, -0.2])
    x, _ = _planar_points(Q0)
    lower, upper = np.array([-0.5, -0.2, -0.5]), np.array([1.5, 0.45, 0.5])
    res = optimize(Q0, _evaluator(x[16, 8] + 0.004, 0.12), 0.1, lower, upper)
    assert np.all(res.trajectory >= lower - 1e-12) and np.all(res.trajectory <= upper + 1e-12)


def test_smooth_projection_moves_the_violation_exactly_to_the_limit(rng) -> None:
    A, _ = smoothness_matrix(20, 0.1)
    A_inv = np.linalg.inv(A)
    X = np.zeros((18, 1))
    X[7, 0] = 1.3
    out = project_joint_limits(X, A_inv, np.array([-1.0]), np.array([1.0]))
    assert out.max() <= 1.0 + 1e-12
    assert out[7, 0] == pytest.approx(1.0, abs=1e-6)


def test_start_inside_the_costmap_is_a_status_with_finite_output() -> None:
    Q0 = _line([0.2, 0.3, 0.1], [1.3, 0.4, -0.2])
    x, _ = _planar_points(Q0)
    res = optimize(Q0, _evaluator(x[0, 8], 0.1), 0.1, -np.pi * np.ones(3), np.pi * np.ones(3))
    assert res.status is Status.START_IN_COSTMAP
    assert np.all(np.isfinite(res.trajectory)) and np.isfinite(res.cost)


def test_config_errors_name_the_parameter() -> None:
    with pytest.raises(ValueError, match="epsilon must be > 0"):
        ChompConfig(epsilon=0)
    with pytest.raises(ValueError, match="at least 3 waypoints"):
        smoothness_matrix(2, 0.1)


def test_a_profile_replaces_the_epsilon_potential_with_an_exact_gradient(rng) -> None:
    from irl.costmap.profile import RadialProfile
    from mjcost.plan.chomp import obstacle_workspace_gradient

    profile = RadialProfile(np.array([-0.1, -0.05, 0.0, 0.02]), np.array([0.12, 0.05, 0.01, 0.0]))
    centre, radius = np.array([0.45, 0.35, 0.0]), 0.15
    evaluate = _evaluator(centre, radius)
    Q = _line([0.2, 0.3, 0.1], [1.3, 0.4, -0.2], n=16) + 0.05 * rng.normal(size=(16, 3))
    assert np.any(evaluate(Q).fields["sphere"].distance < 0), "the test must enter the sphere"

    def f(Qf):
        ev = evaluate(Qf)
        c, gx = obstacle_workspace_gradient(
            ev.positions, ev.fields["sphere"], 0.1, epsilon=0.03, v_ref=0.1, potential=profile
        )
        return c, ev.jacobian_transpose(gx)[1:-1]

    _assert_gradient(f, Q, abs_tol=1e-7)
    # the optimizer uses it by field name and clears the sphere with it
    Q0 = _line([0.2, 0.3, 0.1], [1.3, 0.4, -0.2])
    x, _ = _planar_points(Q0)
    centre = x[16, 8] + np.array([0.004, -0.003, 0.0])
    config = ChompConfig(profiles=(("sphere", profile),))
    res = optimize(
        Q0, _evaluator(centre, 0.1), 0.1, -np.pi * np.ones(3), np.pi * np.ones(3), config
    )
    assert _evaluator(centre, 0.1)(res.trajectory).fields["sphere"].distance.min() >= -1e-3
