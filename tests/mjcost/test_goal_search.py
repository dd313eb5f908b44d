"""Goal IK under clearance constraints, immovable arm points, fast path tracking."""

from __future__ import annotations

import numpy as np

from irl.data.synth import reach_recording
from mjcost.plan.goal_search import REACH_TOLERANCE, closest_clear_configuration
from mjcost.plan.planner import PlanningProblem
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene


def _problem(radius: float = 0.3, n: int = 24) -> PlanningProblem:
    rec = reach_recording(n_frames=60)
    placement = Placement.default(rec, 0, 1, base_height_offset=-0.333)
    replay = HumanReplay(rec, 0, 1, placement)
    return PlanningProblem(build_scene(radius, placement=placement), replay, replay.time_grid(n))


def test_plain_ik_reaches_a_reachable_target_and_not_an_unreachable_one() -> None:
    p = _problem()
    rng = np.random.default_rng(0)
    q_true = rng.uniform(p.lower, p.upper)
    target = p.ee_positions(q_true)[0]
    home = p.scene.home_q
    res = closest_clear_configuration(p, target, [home], costmap=False, static=False)
    assert res.feasible and res.error_m <= REACH_TOLERANCE
    np.testing.assert_allclose(p.ee_positions(res.q)[0], target, atol=REACH_TOLERANCE)
    far = closest_clear_configuration(p, target + [5.0, 0, 0], [home], costmap=False, static=False)
    assert far.error_m > 3.0  # out of reach: it gets as close as it can, no closer


def test_constrained_goal_keeps_every_point_clear_of_costmap_and_obstacles() -> None:
    p = _problem(radius=0.25)
    home = p.scene.home_q
    centre = p.ee_positions(home + np.array([0.4, 0.3, 0, 0.3, 0, 0.2, 0]))[0]
    p.hand = np.tile(centre, (p.n, 1))  # the costmap sphere right on the target
    res = closest_clear_configuration(p, centre, [home], margin=0.005)
    assert res.feasible
    assert p.costmap_clearance(res.q, p.n - 1) >= 0.004
    assert p._static_clear(res.q)
    # the nearest clear end effector lies just outside the sphere, not anywhere
    assert 0.25 - 0.01 < res.error_m < 0.25 + 0.15


def test_an_unreachable_goal_inside_the_costmap_is_not_projected() -> None:
    p = _problem(radius=0.3)
    goal = p.ee_positions(p.scene.home_q)[0] + np.array([3.0, 0.0, 0.0])
    p.hand = np.tile(goal, (p.n, 1))  # the costmap on the far goal: moving it out is no help
    info = p.goal_from_target(goal, p.scene.home_q)
    assert not info.projected
    np.testing.assert_array_equal(info.target_m, goal)  # judged against the requested goal


def test_points_on_the_first_joint_axis_are_immovable_and_block_the_plan() -> None:
    p = _problem(radius=0.3)
    fixed = p.immovable_points
    pos = p.distance.frames(p.scene.home_q).positions[0]
    base = p.scene.base_pos
    on_axis = np.linalg.norm(pos[:, :2] - base[:2], axis=1) < 1e-9
    link1 = p.distance.points.body_ids == p.scene.model.jnt_bodyid[p.scene.arm_joint_ids[0]]
    assert np.all(on_axis[fixed])  # an immovable point is on the first axis (or the base) ...
    assert (link1 & on_axis).any() and np.all(fixed[link1 & on_axis])  # ... and those are
    # a point off the axis moves with some joint
    assert not np.all(fixed)
    assert p.blocked_by_costmap() == 0.0
    top = pos[fixed][np.argmax(pos[fixed, 2])]  # the highest immovable point
    hand = np.tile(top + [1.5, 0.0, 0.2], (p.n, 1))  # far away at the start and the end ...
    hand[10:14] = top + [0.0, 0.0, 0.2]  # ... and a 0.3 m sphere over the shoulder between
    p.hand = hand
    assert p.blocked_by_costmap(1) > 0.05
    out = p.plan(init="line", goal_q=p.scene.home_q + np.array([0.5, 0.2, 0, 0.2, 0, 0, 0]))
    assert out.verdict.status.name == "INFEASIBLE" and "no joint moves" in out.verdict.reason


def test_costmap_centres_equal_the_replay_resampled() -> None:
    p = _problem()
    clock = np.linspace(p.times[0] - 0.2, p.times[-1] + 0.5, 301)
    np.testing.assert_allclose(
        p.costmap_centres(clock), p.sphere_centers(p.replay.sample(clock)), atol=1e-12
    )


def test_path_tracking_follows_a_reachable_path() -> None:
    p = _problem()
    q = p.line(p.scene.home_q, p.scene.home_q + np.array([0.6, 0.3, -0.2, 0.4, 0.1, -0.3, 0.2]))
    targets = p.ee_positions(q)
    Q, err = p.ik.track(targets, q[0])
    assert err.max() <= 2e-3
    np.testing.assert_allclose(p.ee_positions(Q), targets, atol=2e-3)
    assert np.all(Q >= p.lower) and np.all(Q <= p.upper)
    Q2, err2 = p.ik.track(targets[-1:], q[0], tol=1e-5, max_iter=100, posture=False)
    assert err2[0] <= 1e-5  # without the posture pull it converges exactly
