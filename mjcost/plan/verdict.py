"""Whether a plan succeeded, and if not the first reason why: :class:`PlanStatus`.

A plan succeeds only when, at the timing the arm executes (:mod:`mjcost.plan.timing`) and checked
densely between waypoints, it

* reaches its goal: end-effector error ≤ the goal tolerance (default 1 cm) from the requested
  target, or from the projected target when ``goal_policy="project"`` moved the goal out of the
  costmap, as long as the move is at most the radius + 0.15 m (farther, the arm reached some
  other point and the error is measured from the requested target);
* stays out of the static obstacles, out of the person's body (the bone capsules plus
  ``body_margin``, :mod:`mjcost.sim.body`; never any penetration) and out of the costmap (signed
  distance of every body point ≥ ``-penetration_tolerance_m``, default 0: no penetration at all);
* respects every joint limit: position, velocity, acceleration and jerk.

Otherwise the status names the first failing check in this order: ``FAILED`` (non-finite
values), ``INFEASIBLE`` (a part of the problem no trajectory can change is inside the person or
the costmap: the fixed start, the goal, or the arm's immovable base), ``GOAL_UNREACHABLE``,
``IN_COLLISION``, ``TOUCHES_PERSON``, ``IN_COSTMAP``, ``LIMITS_EXCEEDED``. With
``body_obstacle=False`` (``[human] body = "ignore"``, the paper's setting) the person's body is
measured and reported but not judged. :func:`judge` is pure: it turns :class:`PlanChecks` (the
measured numbers) into a :class:`Verdict`.
"""

from __future__ import annotations

import dataclasses
import enum
import math

__all__ = ["DEFAULT_GOAL_TOLERANCE", "PlanStatus", "PlanChecks", "Verdict", "judge"]

#: [m] default end-effector goal tolerance.
DEFAULT_GOAL_TOLERANCE = 0.01
# Limit ratios up to this count as held (floating-point round-off of the dense check).
_RATIO_SLACK = 1e-6
# [rad] position-limit slack (round-off of the spline through clipped waypoints).
_POSITION_SLACK = 1e-6


class PlanStatus(enum.Enum):
    """Outcome of a plan (see the module docstring for the order of the checks)."""

    SUCCESS = "goal reached, clear of the costmap and the obstacles, every joint limit held"
    FAILED = "the planner produced non-finite values"
    INFEASIBLE = "a fixed part of the problem is inside the costmap: no trajectory can be clear"
    GOAL_UNREACHABLE = "the end effector misses the goal by more than the tolerance"
    IN_COLLISION = "the arm hits a static obstacle"
    TOUCHES_PERSON = "the arm enters the person's body (bone capsules plus the safety margin)"
    IN_COSTMAP = "the arm enters the costmap at the executed timing"
    LIMITS_EXCEEDED = "a joint position, velocity, acceleration or jerk limit is exceeded"


@dataclasses.dataclass(frozen=True)
class PlanChecks:
    """The measured numbers a verdict rests on (executed timing, dense grid).

    Attributes:
        finite: Every trajectory value is finite.
        start_penetration_m: [m] penetration of the fixed start at t = 0 (0: clear).
        goal_penetration_m: [m] penetration of the goal configuration at the final time.
        base_penetration_m: [m] deepest penetration of the arm's immovable base over time.
        goal_error_m: [m] end-effector distance from the (possibly projected) target.
        goal_tolerance_m: [m] allowed goal error.
        max_penetration_m: [m] deepest costmap penetration on the dense executed grid.
        min_static_clearance_m: [m] smallest clearance to static obstacles (None: none).
        position_violation_rad: [rad] worst joint position limit violation.
        velocity_ratio, acceleration_ratio, jerk_ratio: largest |derivative| / limit.
        penetration_tolerance_m: [m] allowed costmap penetration (default 0).
        body_obstacle: The person's body is judged (False: ``[human] body = "ignore"``).
        body_margin_m: [m] the safety margin on the person's capsules.
        body_penetration_m: [m] deepest entry of a movable arm point into the person.
        min_body_clearance_m: [m] smallest signed distance to the person (inf: not measured).
        body_time_s: [s] executed time of that deepest point.
        body_part: The bone nearest to it (:data:`mjcost.sim.body.BONE_LABELS`).
        body_samples_inside: Dense samples with some arm point inside the person.
        body_parts_touched: Every bone entered.
        start_body_penetration_m, goal_body_penetration_m: [m] the fixed start and goal inside
            the person.
        base_body_penetration_m: [m] the arm's immovable base inside the person.
        goal_target_in_body: The bone whose capsule (+ margin) holds the requested target at
            the final time ("" when the target is clear of the person).
        goal_target_body_depth_m: [m] how deep the target lies in it.
    """

    finite: bool
    start_penetration_m: float
    goal_penetration_m: float
    base_penetration_m: float
    goal_error_m: float
    goal_tolerance_m: float
    max_penetration_m: float
    min_static_clearance_m: float | None
    position_violation_rad: float
    velocity_ratio: float
    acceleration_ratio: float
    jerk_ratio: float
    penetration_tolerance_m: float = 0.0
    body_obstacle: bool = True
    body_margin_m: float = 0.0
    body_penetration_m: float = 0.0
    min_body_clearance_m: float = math.inf
    body_time_s: float = 0.0
    body_part: str = ""
    body_samples_inside: int = 0
    body_parts_touched: tuple[str, ...] = ()
    start_body_penetration_m: float = 0.0
    goal_body_penetration_m: float = 0.0
    base_body_penetration_m: float = 0.0
    goal_target_in_body: str = ""
    goal_target_body_depth_m: float = 0.0

    def summary(self) -> dict[str, object]:
        """JSON-ready fields (non-finite numbers become None)."""
        out: dict[str, object] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            v = list(v) if isinstance(v, tuple) else v
            out[f.name] = None if isinstance(v, float) and not math.isfinite(v) else v
        return out


@dataclasses.dataclass(frozen=True)
class Verdict:
    """A plan's status and the reason, in one line with the numbers.

    Attributes:
        status: The first failing check, or SUCCESS.
        reason: What failed and by how much (``"ok"`` on success).
        checks: The numbers.
    """

    status: PlanStatus
    reason: str
    checks: PlanChecks

    @property
    def success(self) -> bool:
        """The plan is one a real arm can execute and that does what was asked."""
        return self.status is PlanStatus.SUCCESS


def judge(c: PlanChecks) -> Verdict:
    """The verdict of a plan from its checks (pure)."""
    tol = c.penetration_tolerance_m

    def out(status: PlanStatus, reason: str) -> Verdict:
        return Verdict(status, reason, c)

    if not c.finite:
        return out(PlanStatus.FAILED, "the trajectory has non-finite values")
    body = c.body_obstacle
    if body and c.start_body_penetration_m > 0:
        return out(
            PlanStatus.INFEASIBLE,
            f"the start configuration is {c.start_body_penetration_m * 1000:.0f} mm inside the "
            f"person at t = 0{f' ({c.body_part})' if c.body_time_s == 0 else ''} (capsules + "
            f"{c.body_margin_m * 1000:.0f} mm margin): choose another start",
        )
    if body and c.base_body_penetration_m > 0:
        return out(
            PlanStatus.INFEASIBLE,
            f"the person comes {c.base_body_penetration_m * 1000:.0f} mm into a part of the arm "
            "no joint moves (its base): the person stands where the arm stands",
        )
    if c.start_penetration_m > tol:
        return out(
            PlanStatus.INFEASIBLE,
            f"the start configuration is {c.start_penetration_m * 1000:.0f} mm inside the "
            "costmap at t = 0 (choose another start, or a smaller radius)",
        )
    if c.base_penetration_m > tol:
        return out(
            PlanStatus.INFEASIBLE,
            f"the costmap covers a part of the arm no joint moves (its base, or the first "
            f"joint's axis) {c.base_penetration_m * 1000:.1f} mm deep: the person comes where "
            "the arm stands, no motion can clear it",
        )
    if c.goal_penetration_m > tol:
        return out(
            PlanStatus.INFEASIBLE,
            f"the goal configuration is {c.goal_penetration_m * 1000:.0f} mm inside the costmap "
            "and no clear goal was found (goal_policy 'project' moves it out when it can)",
        )
    if body and c.goal_body_penetration_m > 0:
        return out(
            PlanStatus.INFEASIBLE,
            f"the goal configuration is {c.goal_body_penetration_m * 1000:.0f} mm inside the "
            "person at the final time and no goal clear of the body reaches the target",
        )
    if not c.goal_error_m <= c.goal_tolerance_m and body and c.goal_target_in_body:
        return out(
            PlanStatus.GOAL_UNREACHABLE,
            f"the goal lies {c.goal_target_body_depth_m * 1000:.0f} mm inside the person's "
            f"{c.goal_target_in_body} (capsules + {c.body_margin_m * 1000:.0f} mm margin): the "
            f"arm clear of the body ends {c.goal_error_m * 100:.1f} cm from it",
        )
    if not c.goal_error_m <= c.goal_tolerance_m:
        return out(
            PlanStatus.GOAL_UNREACHABLE,
            f"the end effector ends {c.goal_error_m * 100:.1f} cm from the goal (tolerance "
            f"{c.goal_tolerance_m * 100:.1f} cm): the goal is out of the arm's reach",
        )
    if c.min_static_clearance_m is not None and c.min_static_clearance_m < 0:
        return out(
            PlanStatus.IN_COLLISION,
            f"the arm enters a static obstacle by {-c.min_static_clearance_m * 1000:.1f} mm",
        )
    if body and c.body_penetration_m > 0:
        return out(
            PlanStatus.TOUCHES_PERSON,
            f"the arm enters the person's {c.body_part} by {c.body_penetration_m * 1000:.1f} mm "
            f"at t = {c.body_time_s:.2f} s (capsules + {c.body_margin_m * 1000:.0f} mm margin; "
            f"{c.body_samples_inside} dense samples inside)",
        )
    if c.max_penetration_m > tol:
        return out(
            PlanStatus.IN_COSTMAP,
            f"the arm enters the costmap by {c.max_penetration_m * 1000:.1f} mm at the "
            "executed timing",
        )
    if c.position_violation_rad > _POSITION_SLACK:
        return out(
            PlanStatus.LIMITS_EXCEEDED,
            f"a joint leaves its position range by {c.position_violation_rad:.4f} rad",
        )
    for name, ratio in (
        ("velocity", c.velocity_ratio),
        ("acceleration", c.acceleration_ratio),
        ("jerk", c.jerk_ratio),
    ):
        if not ratio <= 1.0 + _RATIO_SLACK:
            return out(PlanStatus.LIMITS_EXCEEDED, f"a joint reaches {ratio:.2f}× its {name} limit")
    if not body and c.body_penetration_m > 0:
        return out(
            PlanStatus.SUCCESS,
            f"ok (the person's body was ignored: the arm enters its {c.body_part} by "
            f"{c.body_penetration_m * 1000:.1f} mm)",
        )
    return out(PlanStatus.SUCCESS, "ok")
