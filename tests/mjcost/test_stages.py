"""The planner's stages one at a time (mjcost.plan.stages, executed, initial, goals)."""

from __future__ import annotations

import dataclasses
import inspect
from pathlib import Path

import numpy as np
import pytest

from irl.data.synth import reach_recording
from irl.status import Status
from mjcost.errors import InvalidParameterError
from mjcost.plan import stages
from mjcost.plan.chomp import ChompConfig, ChompResult
from mjcost.plan.executed import time_and_check, worst_overlap
from mjcost.plan.initial import initial_trajectory
from mjcost.plan.metrics import trajectory_metrics
from mjcost.plan.planner import PlanningProblem
from mjcost.plan.verdict import PlanStatus
from mjcost.sim.body import PersonBody
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene

PLAN = Path(__file__).resolve().parents[2] / "mjcost" / "plan"


def _request(**kw) -> stages.PlanRequest:
    """A request with plan()'s defaults, ``kw`` replacing some."""
    params = inspect.signature(PlanningProblem.plan).parameters
    args = {k: p.default for k, p in params.items() if k != "self"}
    args["config"] = ChompConfig()
    args.update(kw)
    return stages.PlanRequest(**args)


def _reach(radius: float = 0.15, n: int = 16) -> PlanningProblem:
    rec = reach_recording(n_frames=60)
    pl = Placement.default(rec, 0, 1, base_height_offset=-0.333)
    replay = HumanReplay(rec, 0, 1, pl)
    return PlanningProblem(build_scene(radius, placement=pl), replay, replay.time_grid(n))


def _through_the_costmap(p: PlanningProblem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q0, q1, Q0)``: a joint-space line whose middle waypoint's end effector is the
    centre of the costmap, pinned there for the whole clip (both ends clear of it)."""
    q0 = p.scene.home_q
    q1 = q0 + np.array([0.9, 0.3, -0.2, 0.4, 0.1, -0.3, 0.2])
    Q0 = p.line(q0, q1)
    p.hand = np.tile(p.ee_positions(Q0[p.n // 2])[0], (p.n, 1))
    assert p.costmap_clearance(q0, 0) > 0 and p.costmap_clearance(q1, p.n - 1) > 0
    return q0, q1, Q0


def _facing(n: int = 32) -> PlanningProblem:
    """h stands 0.6 m in front of an arm at the origin (tests/mjcost/test_person.py)."""
    rec = reach_recording(n_frames=45, distance=1.3, reach=0.3, human_body=0)
    pl = Placement.facing_robot(rec, 0, human_xy=(0.6, 0.0), base_pos=(0.0, 0.0, 0.75))
    replay = HumanReplay(rec, 0, 1, pl)
    scene = build_scene(0.1, placement=pl)
    return PlanningProblem(scene, replay, replay.time_grid(n), body=PersonBody("obstacle"))


def _sideways(p: PlanningProblem, yaw: float) -> np.ndarray:
    q = p.scene.home_q.copy()
    q[0], q[1], q[3] = yaw, 1.2, -0.3  # the arm stretched out at chest height
    return q


def _recording_optimizer(p: PlanningProblem, monkeypatch) -> list[ChompResult]:
    """Every CHOMP result the problem's ``optimize`` returns, in order."""
    trials: list[ChompResult] = []
    real = p.optimize

    def optimize(Q0, config=None):
        trials.append(real(Q0, config))
        return trials[-1]

    monkeypatch.setattr(p, "optimize", optimize)
    return trials


def test_plan_request_fields_follow_plan_keywords_and_plan_is_a_short_composition() -> None:
    params = [k for k in inspect.signature(PlanningProblem.plan).parameters if k != "self"]
    assert [f.name for f in dataclasses.fields(stages.PlanRequest)] == params
    lines, _ = inspect.getsourcelines(PlanningProblem.plan)
    assert len(lines) < 60
    for name in ("planner", "problem", "stages", "goals", "initial", "executed", "metrics"):
        text = (PLAN / f"{name}.py").read_text(encoding="utf-8")
        assert len(text.splitlines()) <= 600, name
        assert "nonlocal" not in text, name


def test_the_start_stage_rejects_bad_options_naming_them() -> None:
    p = _reach()
    with pytest.raises(InvalidParameterError, match="retarget, line"):
        stages.resolve_start(p, _request(init="spline"))
    with pytest.raises(InvalidParameterError, match="not both"):
        stages.resolve_start(p, _request(goal_q=p.scene.home_q, goal_xyz=(0.4, 0.0, 1.0)))
    with pytest.raises(InvalidParameterError, match="goal_tolerance"):
        stages.resolve_start(p, _request(goal_tolerance=0.0))
    with pytest.raises(InvalidParameterError, match="retime_rounds"):
        stages.resolve_start(p, _request(retime_rounds=-1))
    far = p.scene.home_q.copy()
    far[1] = p.upper[1] + 0.5
    with pytest.raises(InvalidParameterError, match=r"q_start\[1\] = .* outside the joint limits"):
        stages.resolve_start(p, _request(q_start=far))
    q = p.scene.home_q + 0.1
    np.testing.assert_array_equal(stages.resolve_start(p, _request(q_start=q)), q)


def test_keep_less_penetrating_keeps_the_shallower_result_and_adds_the_work() -> None:
    def result(pen: float, seconds: float, evaluations: int) -> ChompResult:
        Q = np.full((3, 2), pen)
        return ChompResult(Q, Status.CONVERGED, 5, 1.0, pen, (), seconds, evaluations)

    deep, shallow = result(0.05, 1.0, 10), result(0.01, 0.5, 7)
    for best, trial in ((deep, shallow), (shallow, deep)):
        kept = stages.keep_less_penetrating(best, trial)
        assert kept.max_penetration == 0.01 and np.all(kept.trajectory == 0.01)
        assert kept.seconds == 1.5 and kept.evaluations == 17
    tie = stages.keep_less_penetrating(result(0.02, 1.0, 1), result(0.02, 2.0, 2))
    assert tie.seconds == 3.0 and tie.iterations == 5  # the earlier one on a tie


def test_the_optimize_stage_keeps_the_least_penetrating_trial_and_counts_every_trial(
    monkeypatch,
) -> None:
    p = _reach(0.15)
    q0, q1, Q0 = _through_the_costmap(p)
    trials = _recording_optimizer(p, monkeypatch)
    request = _request(
        q_start=q0,
        goal_q=q1,
        init="line",
        config=ChompConfig(max_iter=1),  # one step: every trial ends somewhere else
        rng=np.random.default_rng(0),
        n_restarts=5,
    )
    goal = stages.resolve_goal(p, request, q0)
    out = stages.optimize_with_restarts(p, request, q0, goal, Q0)
    # CHOMP from the line, the retargeted fallback, then restarts until one is clear
    assert len(trials) == 2 + out.restarts and out.restarts >= 1
    assert all(not t.collision_free for t in trials[:-1])
    assert out.restarts == request.n_restarts or trials[-1].collision_free
    pens = [t.max_penetration for t in trials]
    assert len(set(pens)) > 1  # the choice matters
    best = trials[int(np.argmin(pens))]
    assert not out.kept_initial
    assert out.result.max_penetration == min(pens)
    np.testing.assert_array_equal(out.result.trajectory, best.trajectory)
    assert out.result.evaluations == sum(t.evaluations for t in trials)
    assert out.result.seconds == pytest.approx(sum(t.seconds for t in trials))
    # the fallback started from the retargeted path; it is the start used only when it won
    assert out.init_used == ("retarget" if pens[1] < pens[0] else "line")
    assert out.initial_metrics == trajectory_metrics(p, Q0)


def test_the_optimize_stage_keeps_the_initial_trajectory_when_chomp_made_it_worse(
    monkeypatch,
) -> None:
    p = _reach(0.15)
    q0, q1, worse = _through_the_costmap(p)  # the line passes through the sphere's centre
    bump = np.sin(np.linspace(0.0, np.pi, p.n))[:, None] * np.array([0, -0.6, 0, -0.6, 0, 0, 0])
    Q0 = worse + bump  # the same ends, around the sphere
    initial_pen = float(trajectory_metrics(p, Q0)["max_penetration_m"])  # type: ignore[arg-type]
    deep = float(trajectory_metrics(p, worse)["max_penetration_m"])  # type: ignore[arg-type]
    assert deep > initial_pen + 0.05

    def optimize(Q, config=None):  # a stub optimizer that makes every start worse
        return ChompResult(worse, Status.MAX_ITER, 3, 1.0, deep, (), 0.25, 4)

    monkeypatch.setattr(p, "optimize", optimize)
    request = _request(q_start=q0, goal_q=q1, rng=np.random.default_rng(1), n_restarts=2)
    goal = stages.resolve_goal(p, request, q0)
    out = stages.optimize_with_restarts(p, request, q0, goal, Q0)
    assert out.kept_initial
    np.testing.assert_array_equal(out.result.trajectory, Q0)
    assert out.result.max_penetration == initial_pen
    assert out.result.evaluations == 4 * (2 + out.restarts) and out.restarts == 2
    # and the re-optimization does not run on a kept initial trajectory
    executed = time_and_check(p, out.result.trajectory, goal, request.goal_tolerance)
    final = stages.reoptimize(p, request, goal, out, executed)
    assert final.rounds == 0 and final.result is out.result and final.executed is executed


def test_time_and_check_flags_a_trajectory_that_enters_the_person_between_waypoints() -> None:
    p = _facing(n=4)
    # four waypoints, each clear of the person and the costmap; between the middle two the
    # stretched arm sweeps through h's chest
    Q = np.array([_sideways(p, yaw) for yaw in (-1.4, -0.8, 0.8, 1.4)])
    on_grid = trajectory_metrics(p, Q)
    assert on_grid["max_body_penetration_m"] == 0.0 and on_grid["max_penetration_m"] == 0.0
    goal = stages.resolve_goal(p, _request(goal_q=Q[-1]), Q[0])
    out = time_and_check(p, Q, goal, 0.01)
    assert out.verdict.status is PlanStatus.TOUCHES_PERSON, out.verdict.reason
    assert out.checks.body_penetration_m > 0.1 and out.checks.body_part.startswith("Spine")
    # the contact is between the middle waypoints' times at the executed timing
    t = out.timing.waypoint_times
    assert t[1] < out.checks.body_time_s < t[2]
    assert worst_overlap(out.checks) >= out.checks.body_penetration_m
    # a non-finite trajectory is judged, not timed
    bad = Q.copy()
    bad[2, 0] = np.nan
    assert time_and_check(p, bad, goal, 0.01).verdict.status is PlanStatus.FAILED


def test_the_reoptimize_stage_is_bounded_and_keeps_the_clearer_plan(monkeypatch) -> None:
    p = _facing()
    qs, qg = _sideways(p, -1.4), _sideways(p, 1.4)
    request = _request(q_start=qs, goal_q=qg, init="line", config=ChompConfig(max_iter=1))
    goal = stages.resolve_goal(p, request, qs)
    Q0 = initial_trajectory(p, "line", qs, qg, None)
    first_opt = stages.optimize_with_restarts(
        p, dataclasses.replace(request, fallback_init=False), qs, goal, Q0
    )
    first = time_and_check(p, first_opt.result.trajectory, goal, request.goal_tolerance)
    assert first.verdict.status is PlanStatus.TOUCHES_PERSON
    none = stages.reoptimize(
        p, dataclasses.replace(request, retime_rounds=0), goal, first_opt, first
    )
    assert none.rounds == 0 and none.executed is first
    final = stages.reoptimize(p, request, goal, first_opt, first)
    assert 1 <= final.rounds <= request.retime_rounds
    assert final.result.evaluations > first_opt.result.evaluations
    assert final.result.iterations > first_opt.result.iterations
    assert worst_overlap(final.executed.checks) <= worst_overlap(first.checks)
    if final.executed is not first:  # the kept round's trajectory is the result's
        again = time_and_check(p, final.result.trajectory, goal, request.goal_tolerance)
        assert again.checks == final.executed.checks
