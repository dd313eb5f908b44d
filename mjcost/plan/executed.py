"""Time and check: the executed timing of a trajectory and the verdict's dense check of it.

MoveIt's response adapters ``AddTimeOptimalParameterization`` and ``ValidateSolution`` as one
stage: :func:`time_and_check` times the trajectory under the joint limits (toppra,
:mod:`mjcost.plan.timing`), measures it on the executed timing's dense grid with the person on
the recording's clock (:func:`executed_checks`: goal error, costmap, static and body clearance,
every limit) and judges it (:func:`mjcost.plan.verdict.judge`). A dip into the person or the
costmap between waypoints, which the waypoint grid cannot see, is caught here.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mjcost.plan.goals import GoalInfo, verdict_target
from mjcost.plan.initial import line
from mjcost.plan.person import body_checks
from mjcost.plan.problem import ProblemGeometry, sphere_distance_only
from mjcost.plan.timing import Timing, time_parameterize
from mjcost.plan.verdict import DEFAULT_GOAL_TOLERANCE, PlanChecks, Verdict, judge

__all__ = ["Executed", "executed_checks", "time_and_check", "worst_overlap"]


@dataclasses.dataclass(frozen=True)
class Executed:
    """A trajectory as executed: its timing, the dense check's numbers and their verdict.

    Attributes:
        timing: The executed timing (:func:`mjcost.plan.timing.time_parameterize`).
        checks: The verdict's numbers on the timing's dense grid.
        verdict: :func:`mjcost.plan.verdict.judge` of ``checks``.
    """

    timing: Timing
    checks: PlanChecks
    verdict: Verdict


def time_and_check(
    problem: ProblemGeometry, Q: np.ndarray, goal: GoalInfo, goal_tolerance: float
) -> Executed:
    """Time-parameterize ``Q`` (n, d) [rad] and judge it at the executed timing (dense grid); a
    trajectory with a non-finite value is judged from a held start (status NOT_FINITE)."""
    if not np.all(np.isfinite(Q)):
        nan = float("nan")
        timing = time_parameterize(problem.times, line(problem, Q[0], Q[0]), problem.limits)
        checks = PlanChecks(False, 0, 0, 0, nan, goal_tolerance, nan, None, 0, 0, 0, 0)
    else:
        timing = time_parameterize(problem.times, Q, problem.limits)
        checks = executed_checks(problem, timing, goal, goal_tolerance)
    return Executed(timing, checks, judge(checks))


def executed_checks(
    problem: ProblemGeometry,
    timing: Timing,
    goal: GoalInfo,
    goal_tolerance: float = DEFAULT_GOAL_TOLERANCE,
) -> PlanChecks:
    """The verdict's numbers of an executed timing, on its dense grid: the person moves on
    the recording's clock (starting with the plan, holding the last pose after the clip)."""
    # the person moves until the recording's last frame (a pinned costmap: the grid's end)
    last = (
        problem.times[-1] if problem._pinned else max(problem.times[-1], problem.replay.times[-1])
    )
    t = timing.check_times(last - problem.times[0])  # (T,) [s]
    q = timing.spline(t)  # (T, d) [rad]
    clock = problem.times[0] + t
    pos = problem.distance.frames(q).positions  # (T, P, 3) [m]
    centres = problem.costmap_centres(clock)  # (T, S, 3) [m]
    d = sphere_distance_only(pos, problem.point_radii, centres, problem.sphere_radii).distance
    min_static = None
    if problem.sdf is not None:
        min_static = float(problem._static(pos, None).distance.min())
    fixed = d[:, problem._fixed_points]
    viol = np.maximum(q - problem.upper, 0) + np.maximum(problem.lower - q, 0)
    ee = problem.ee_positions(q[-1])[0]
    target = verdict_target(problem, goal)
    ratios = timing.ratios(problem.limits)
    return PlanChecks(
        **body_checks(problem, pos, clock, goal.requested_m),  # type: ignore[arg-type]
        finite=bool(np.all(np.isfinite(q))),
        start_penetration_m=float(max(0.0, -d[0].min())),
        goal_penetration_m=float(max(0.0, -d[-1].min())),
        base_penetration_m=float(max(0.0, -fixed.min())) if fixed.size else 0.0,
        goal_error_m=float(np.linalg.norm(ee - target)),
        goal_tolerance_m=float(goal_tolerance),
        max_penetration_m=float(max(0.0, -d.min())),
        min_static_clearance_m=min_static,
        position_violation_rad=float(viol.max()),
        velocity_ratio=ratios["velocity"],
        acceleration_ratio=ratios["acceleration"],
        jerk_ratio=ratios["jerk"],
    )


def worst_overlap(c: PlanChecks) -> float:
    """[m] the deepest of the costmap, the static and (as an obstacle) the body penetration of
    an executed check."""
    static = 0.0 if c.min_static_clearance_m is None else max(0.0, -c.min_static_clearance_m)
    body = c.body_penetration_m if c.body_obstacle else 0.0
    return max(c.max_penetration_m, static, body)
