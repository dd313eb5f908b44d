"""The MuJoCo-backed planner: cost gradients on the real arm, clearing, limits, statuses."""

from __future__ import annotations

import numpy as np
import pytest

from irl.data.synth import reach_recording
from irl.status import Status
from mjcost.plan.chomp import ChompConfig, obstacle_cost, smoothness_cost, smoothness_matrix
from mjcost.plan.planner import PlanningProblem, trajectory_metrics
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene


def _problem(radius=0.3, n=24, **rec_kwargs) -> PlanningProblem:
    rec = reach_recording(n_frames=60, **rec_kwargs)
    placement = Placement.default(rec, 0, 1, base_height_offset=-0.333)
    replay = HumanReplay(rec, 0, 1, placement)
    scene = build_scene(radius, placement=placement)
    return PlanningProblem(scene, replay, replay.time_grid(n))


@pytest.fixture(scope="module")
def problem() -> PlanningProblem:
    return _problem()


def _near_line(problem: PlanningProblem, rng) -> np.ndarray:
    q0 = problem.scene.home_q
    q1 = q0 + np.array([0.6, 0.3, -0.2, 0.4, 0.1, -0.3, 0.2])
    return problem.line(q0, q1) + 0.02 * rng.standard_normal((problem.n, 7))


def _hold_hand(problem: PlanningProblem, point: np.ndarray) -> None:
    """Pin the costmap centre at a fixed point for the whole clip."""
    problem.hand = np.tile(point, (problem.n, 1))


@pytest.mark.parametrize("field", ["costmap", "static"])
def test_cost_gradients_on_the_real_arm_match_finite_differences(rng, field) -> None:
    p = _problem(n=12)
    Q = _near_line(p, rng)
    ee = p.ee_positions(Q)
    if field == "costmap":
        _hold_hand(p, ee[6] + np.array([0.05, 0.0, 0.0]))
        eps_band = 0.05
    else:  # lower the whole path towards the table/floor band by choosing a low goal
        eps_band = 5.0  # a wide band reaches the table from the arm's workspace
    cfg = dict(epsilon=eps_band, v_ref=0.1)

    def f(Qf):
        return obstacle_cost(p.evaluate(Qf), field, p.dt, **cfg)

    cost, grad = f(Q)
    assert cost > 0
    h = 1e-6
    for i, k in [(1, 0), (4, 1), (6, 3), (9, 5), (10, 6)]:
        Qp, Qm = Q.copy(), Q.copy()
        Qp[i, k] += h
        Qm[i, k] -= h
        fd = (f(Qp)[0] - f(Qm)[0]) / (2 * h)
        assert grad[i - 1, k] == pytest.approx(fd, rel=1e-4, abs=1e-7)


def test_smoothness_gradient_on_the_planner_grid(problem, rng) -> None:
    Q = _near_line(problem, rng)
    A, C = smoothness_matrix(problem.n, problem.dt)
    g = A @ Q[1:-1] + C @ Q[[0, -1]]
    Qp = Q.copy()
    Qp[5, 2] += 1e-6
    Qm = Q.copy()
    Qm[5, 2] -= 1e-6
    fd = (
        smoothness_cost(Qp, problem.dt, w_velocity=0, w_acceleration=1)
        - smoothness_cost(Qm, problem.dt, w_velocity=0, w_acceleration=1)
    ) / 2e-6
    assert g[4, 2] == pytest.approx(fd, rel=1e-6)


def test_straight_line_with_nothing_nearby_is_kept() -> None:
    p = _problem(radius=0.05)
    _hold_hand(p, p.scene.base_pos + np.array([0.0, 3.0, 0.0]))  # 3 m to the side
    Q0 = p.line(p.scene.home_q, p.scene.home_q + np.array([0.5, 0.2, 0, 0.3, 0, -0.2, 0]))
    res = p.optimize(Q0)
    assert np.abs(res.trajectory - Q0).max() < 1e-9
    assert res.collision_free


def test_hand_across_the_line_is_cleared_with_endpoints_fixed() -> None:
    p = _problem(radius=0.15, n=32)
    q0 = p.scene.home_q
    q1 = q0 + np.array([1.0, 0.3, 0.0, 0.5, 0.0, -0.2, 0.0])
    Q0 = p.line(q0, q1)
    ee = p.ee_positions(Q0)
    _hold_hand(p, ee[16] + np.array([0.0, 0.0, 0.01]))  # right on the end effector's path
    before = trajectory_metrics(p, Q0)
    assert before["max_penetration_m"] > 0.1
    out = p.optimize(Q0)
    after = trajectory_metrics(p, out.trajectory)
    assert after["max_penetration_m"] <= 1e-3
    assert np.array_equal(out.trajectory[[0, -1]], Q0[[0, -1]])
    assert after["joint_limit_violation_rad"] == 0.0


def test_joint_limits_hold_when_the_line_leaves_them() -> None:
    p = _problem(radius=0.1)
    lo, hi = p.lower, p.upper
    q0 = p.scene.home_q
    q1 = q0.copy()
    q1[3] = hi[3] - 1e-3  # joint 4 near its upper limit
    Q0 = p.line(q0, q1)
    Q0[8:16, 3] = hi[3] + 0.3  # an initial bump beyond it
    res = p.optimize(Q0)
    assert np.all(res.trajectory >= lo - 1e-12) and np.all(res.trajectory <= hi + 1e-12)


def test_start_inside_the_costmap_gives_a_status_and_finite_output() -> None:
    p = _problem(radius=0.3)
    start = p.ee_positions(p.scene.home_q)[0]
    _hold_hand(p, start)
    out = p.plan(init="line", goal_q=p.scene.home_q + np.array([0.8, 0.3, 0, 0.3, 0, 0, 0]))
    assert out.metrics["optimized"]["chomp_status"] == Status.START_IN_COSTMAP.name
    assert out.metrics["optimized"]["status"] == "INFEASIBLE" and not out.success
    assert "start" in out.verdict.reason
    assert np.all(np.isfinite(out.optimized))
    assert np.isfinite(out.metrics["optimized"]["min_clearance_m"])


def test_goal_inside_the_costmap_is_projected_to_the_boundary() -> None:
    p = _problem(radius=0.5, reach=0.7)
    out = p.plan()
    goal = out.goal
    assert goal.in_costmap and goal.projected and not goal.still_in_costmap
    assert goal.shift_m > 0
    assert p.costmap_clearance(out.optimized[-1], p.n - 1) >= 0
    kept = p.plan(goal_policy="keep")
    assert kept.goal.in_costmap and not kept.goal.projected
    assert kept.metrics["optimized"]["chomp_status"] == Status.GOAL_IN_COSTMAP.name
    assert kept.metrics["optimized"]["status"] == "INFEASIBLE" and "goal" in kept.verdict.reason
    assert out.success, out.verdict.reason


def test_paper_scenario_clears_the_costmap_and_lowers_jerk() -> None:
    p = _problem(radius=0.5, reach=0.7, n=64)
    out = p.plan()
    m0, m1 = out.metrics["initial"], out.metrics["optimized"]
    assert m0["max_penetration_m"] > 0.05  # the retargeted input enters the costmap
    assert m1["max_penetration_m"] <= 1e-3
    assert m1["mean_sq_jerk"] <= m0["mean_sq_jerk"]
    assert m1["static_collision_free"]


def test_same_seed_same_trajectory() -> None:
    p = _problem(radius=0.5, reach=0.5)
    a = p.plan(rng=np.random.default_rng(3), config=ChompConfig(max_iter=15))
    b = p.plan(rng=np.random.default_rng(3), config=ChompConfig(max_iter=15))
    assert np.array_equal(a.optimized, b.optimized)
