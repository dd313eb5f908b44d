"""The goal: a Cartesian target solved by IK clear of the obstacles, or moved out of the costmap.

* :class:`GoalInfo`: what happened to the goal (the configuration used, the target asked for and
  the one used, whether it was in the costmap and moved out);
* :func:`goal_from_target`: the goal IK of an end-effector target
  (:mod:`mjcost.plan.goal_search`), another IK branch when the first solution is in the costmap
  or an obstacle, and ``goal_policy="project"``, which moves it to the nearest configuration
  clear of the costmap;
* :func:`verdict_target`: the end-effector position the verdict measures the goal error to.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from mjcost.errors import InvalidParameterError
from mjcost.plan.goal_search import (
    REACH_TOLERANCE,
    GoalSearchResult,
    closest_clear_configuration,
)
from mjcost.plan.options import GOAL_POLICIES
from mjcost.plan.problem import ProblemGeometry

__all__ = ["GOAL_MARGIN", "GoalInfo", "goal_from_target", "verdict_target"]

# [m] a projected goal counts as the goal while it moved at most radius + this (out of the
# sphere and past the hand's own extent); farther, the arm reached some other point.
_PROJECTION_SLACK = 0.15
#: [m] clearance every body point of a constrained (projected or re-branched) goal keeps.
GOAL_MARGIN = 0.005
# [m] the projected goal's first seed: IK of the target moved this far beyond the sphere radius.
_RADIAL_SEED_M = 0.1


@dataclasses.dataclass(frozen=True)
class GoalInfo:
    """What happened to the goal.

    Attributes:
        q: (n,) [rad] goal configuration used.
        target_m: (3,) [m] Cartesian end-effector target used (None for a joint goal).
        requested_m: (3,) [m] the target asked for (None for a joint goal).
        in_costmap: The requested goal put an arm point inside the costmap at the final time.
        projected: The goal was moved out to the costmap boundary.
        shift_m: [m] how far the target moved.
        ik_error_m: [m] end-effector error of the goal IK.
        still_in_costmap: The goal used still penetrates (then the plan cannot be clear).
    """

    q: np.ndarray
    target_m: np.ndarray | None
    requested_m: np.ndarray | None
    in_costmap: bool
    projected: bool
    shift_m: float
    ik_error_m: float
    still_in_costmap: bool

    def summary(self) -> dict[str, object]:
        """JSON-ready fields."""
        return {
            "goal_in_costmap": self.in_costmap,
            "goal_projected": self.projected,
            "goal_shift_m": self.shift_m,
            "goal_ik_error_m": self.ik_error_m if np.isfinite(self.ik_error_m) else None,
            "goal_still_in_costmap": self.still_in_costmap,
            "goal_target_m": None if self.target_m is None else self.target_m.tolist(),
            "goal_requested_m": None if self.requested_m is None else self.requested_m.tolist(),
        }


def goal_from_target(
    problem: ProblemGeometry,
    target: npt.ArrayLike,
    q_seed: npt.ArrayLike,
    *,
    policy: str = GOAL_POLICIES[0],
    margin: float = GOAL_MARGIN,
    extra_seeds: tuple[np.ndarray, ...] = (),
) -> GoalInfo:
    """Solve the goal IK for a Cartesian target, clear of the static obstacles, moving it
    out of the costmap if asked.

    The IK (:func:`mjcost.plan.goal_search.closest_clear_configuration`) runs from ``q_seed``,
    then ``extra_seeds``, then the home pose. When its solution puts the arm into the
    costmap at the final time or into a static obstacle, the search runs again under
    clearance constraints for every body point: another IK branch may reach the target
    clear (the goal is kept); otherwise, for a goal in the costmap under ``"project"``, the
    clear configuration whose end effector is closest to the target becomes the projected
    goal. A target the arm cannot reach at all is never projected: it stays the goal and
    the plan ends GOAL_UNREACHABLE.

    Args:
        target: (3,) [m] requested end-effector position at the final time.
        q_seed: (n,) [rad] IK warm start.
        policy: ``"project"`` or ``"keep"`` (a goal in the costmap stays, the plan is then
            infeasible).
        margin: [m] clearance every body point of a constrained goal keeps.
        extra_seeds: Further configurations to start the search from (e.g. the start).
    """
    if policy not in GOAL_POLICIES:
        raise InvalidParameterError(
            f"unknown goal_policy {policy!r}; valid choices: {', '.join(GOAL_POLICIES)}"
        )
    req = np.asarray(target, dtype=float)
    k = problem.n - 1
    seeds = [np.asarray(q_seed, dtype=float), *extra_seeds, problem.scene.home_q]
    # Plain IK first: damped least squares from the seed (a millisecond when the seed is
    # near, as the end of the retargeted path is), SLSQP from every seed when it stalls.
    q_dls, e_dls = problem.ik.track(req[None], seeds[0], tol=0.5 * REACH_TOLERANCE, posture=False)
    if e_dls[0] <= REACH_TOLERANCE:
        reach = GoalSearchResult(q_dls[0], float(e_dls[0]), True, np.inf)
    else:
        reach = closest_clear_configuration(problem, req, seeds, costmap=False, static=False)
    reached = reach.error_m <= REACH_TOLERANCE
    inside = problem.costmap_clearance(reach.q, k) < 0
    if inside and policy == "keep":
        return GoalInfo(reach.q, req, req, True, False, 0.0, reach.error_m, True)
    if not inside and problem._static_clear(reach.q):
        return GoalInfo(reach.q, req, req, False, False, 0.0, reach.error_m, False)
    starts = [reach.q, *seeds]
    if inside:  # a near-clear start: IK of the target moved radially out of the spheres
        centre = problem.hand[k]
        u = req - centre
        u = u / max(float(np.linalg.norm(u)), 1e-9)
        out_of = centre + u * (problem.radius + _RADIAL_SEED_M)
        starts.insert(0, problem.ik.track(out_of[None], reach.q)[0][0])
    clear = closest_clear_configuration(
        problem,
        req,
        _distinct(starts),
        costmap=True,
        static=True,
        margin=margin,
        first_feasible=inside and reached,  # a projection: the nearest clear one will do
    )
    if not clear.feasible:  # nothing clear near: keep the IK solution (the plan fails)
        return GoalInfo(reach.q, req, req, inside, False, 0.0, reach.error_m, inside)
    if not inside or not reached or clear.error_m <= REACH_TOLERANCE:
        # another branch reaches the target clear, or it is out of reach, or only a static
        # obstacle is in the way: the plan is judged against the requested target
        return GoalInfo(clear.q, req, req, inside, False, 0.0, clear.error_m, False)
    ee = problem.ee_positions(clear.q)[0]
    shift = float(np.linalg.norm(ee - req))
    return GoalInfo(clear.q, ee, req, True, True, shift, shift, False)


def _distinct(qs: list[np.ndarray], tol: float = 1e-3) -> list[np.ndarray]:
    """``qs`` without the configurations within ``tol`` [rad] of an earlier one."""
    out: list[np.ndarray] = []
    for q in qs:
        if all(float(np.max(np.abs(q - o))) > tol for o in out):
            out.append(q)
    return out


def verdict_target(problem: ProblemGeometry, goal: GoalInfo) -> np.ndarray:
    """(3,) [m] the end-effector position the verdict measures the goal error to: the target
    used (the requested one, or where the goal was projected to), the forward kinematics of a
    joint goal, or, when a projection moved the goal farther than out of the costmap (the arm
    then reaches some other point), the requested target."""
    if goal.projected and goal.shift_m > problem.radius + _PROJECTION_SLACK:
        assert goal.requested_m is not None  # a projection has a Cartesian target
        return goal.requested_m  # not moved out of the costmap: replaced by another goal
    if goal.target_m is not None:
        return goal.target_m
    return problem.ee_positions(goal.q)[0]
