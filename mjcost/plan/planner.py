"""Plan arm trajectories around a replayed human with the learned costmap: the paper's scenario.

A :class:`PlanningProblem` is the problem's geometry (:class:`mjcost.plan.problem.ProblemGeometry`:
the scene, the replayed person, the waypoint clock, the costmap, static and person fields) with
the planner on top: :meth:`PlanningProblem.plan` runs one request through the stages of
:mod:`mjcost.plan.stages` (start, goal, initial trajectory, CHOMP with restarts and fallback,
time and check, re-optimization, verdict). The stages live in their own modules:

* :mod:`mjcost.plan.goals`: the goal IK, a goal in the costmap moved out (:class:`GoalInfo`);
* :mod:`mjcost.plan.initial`: the straight line and r's retargeted hand path;
* :mod:`mjcost.plan.executed`: the executed timing and its dense check;
* :mod:`mjcost.plan.metrics`: :func:`trajectory_metrics` of any trajectory on the grid.

The names other modules import from here (:class:`GoalInfo`, :class:`PlanOutcome`,
:func:`trajectory_metrics`, :func:`sphere_distance_only`) are re-exported from those modules.
"""

from __future__ import annotations

# Explicit re-exports (``X as X``, so not in ``__all__``): each name is documented once, in its
# own module; with ``__all__`` the API reference would render every object a second time here.
# ruff: noqa: PLC0414
import time

import numpy as np
import numpy.typing as npt

from mjcost.plan import stages
from mjcost.plan.chomp_types import ChompConfig
from mjcost.plan.executed import executed_checks, time_and_check
from mjcost.plan.goals import GOAL_MARGIN, goal_from_target
from mjcost.plan.goals import GoalInfo as GoalInfo
from mjcost.plan.initial import (
    RETARGET_BLEND,
    RETARGET_SMOOTH_S,
    initial_trajectory,
    line,
    retarget,
)
from mjcost.plan.metrics import trajectory_metrics as trajectory_metrics
from mjcost.plan.options import GOAL_POLICIES, INIT_METHODS
from mjcost.plan.problem import ProblemGeometry
from mjcost.plan.problem import sphere_distance_only as sphere_distance_only
from mjcost.plan.stages import DEFAULT_RETIME_ROUNDS as DEFAULT_RETIME_ROUNDS
from mjcost.plan.stages import PlanOutcome as PlanOutcome
from mjcost.plan.stages import PlanRequest
from mjcost.plan.timing import Timing
from mjcost.plan.verdict import DEFAULT_GOAL_TOLERANCE, PlanChecks

__all__ = ["PlanningProblem"]


class PlanningProblem(ProblemGeometry):
    """A scene, a replayed human and a time grid, and the planner that plans on them.

    The constructor's arguments and the geometry (fields, distances, the costmap's clock) are
    :class:`mjcost.plan.problem.ProblemGeometry`'s; the methods below are the planner's
    pipeline (:meth:`plan`) and its stages on this problem.
    """

    def plan(
        self,
        *,
        q_start: npt.ArrayLike | None = None,
        goal_q: npt.ArrayLike | None = None,
        goal_xyz: npt.ArrayLike | None = None,
        init: str = INIT_METHODS[0],
        goal_policy: str = GOAL_POLICIES[0],
        config: ChompConfig | None = None,
        rng: np.random.Generator | None = None,
        n_restarts: int = 3,
        restart_sigma: float = 0.3,
        fallback_init: bool = True,
        goal_tolerance: float = DEFAULT_GOAL_TOLERANCE,
        retime_rounds: int = DEFAULT_RETIME_ROUNDS,
    ) -> PlanOutcome:
        """The whole pipeline: start, goal, initial trajectory, CHOMP, executed timing, verdict.

        Defaults follow the paper's scenario (home start, r's terminal hand as the goal, r's
        hand path retargeted). The stages are :mod:`mjcost.plan.stages`' functions.

        Args:
            q_start: (n,) [rad] start (default home, moved clear of the person).
            goal_q: (n,) [rad] goal configuration (exclusive with ``goal_xyz``).
            goal_xyz: (3,) [m] end-effector goal (default r's terminal hand).
            init: ``"retarget"`` or ``"line"``.
            goal_policy: ``"project"`` or ``"keep"`` for a goal inside the costmap.
            config: CHOMP parameters.
            rng: Enables perturbed restarts (the same state gives the same trajectory).
            n_restarts: Restart budget.
            restart_sigma: [rad] scale of the restart perturbation.
            fallback_init: Also optimize from the other initialisation when CHOMP ends inside.
            goal_tolerance: [m] end-effector goal tolerance of the verdict.
            retime_rounds: Re-optimizations at the executed timing (each option in full:
                :class:`mjcost.plan.stages.PlanRequest`).

        Returns:
            The outcome; ``outcome.verdict`` says whether it succeeded and why not (bad
            options raise :class:`mjcost.errors.InvalidParameterError` before any work).
        """
        config = ChompConfig() if config is None else config
        request = PlanRequest(
            q_start, goal_q, goal_xyz, init, goal_policy, config, rng,
            n_restarts, restart_sigma, fallback_init, goal_tolerance, retime_rounds,
        )  # fmt: skip
        t0 = time.perf_counter()
        qs = stages.resolve_start(self, request)
        goal = stages.resolve_goal(self, request, qs)
        Q0 = initial_trajectory(self, init, qs, goal.q, goal.target_m)
        init_seconds = time.perf_counter() - t0
        optimized = stages.optimize_with_restarts(self, request, qs, goal, Q0)
        first = time_and_check(self, optimized.result.trajectory, goal, goal_tolerance)
        final = stages.reoptimize(self, request, goal, optimized, first)
        seconds = time.perf_counter() - t0
        return stages.make_outcome(self, request, goal, Q0, optimized, final, init_seconds, seconds)

    # ------------------------------------------------------------------ single stages
    def goal_from_target(
        self,
        target: npt.ArrayLike,
        q_seed: npt.ArrayLike,
        *,
        policy: str = GOAL_POLICIES[0],
        margin: float = GOAL_MARGIN,
        extra_seeds: tuple[np.ndarray, ...] = (),
    ) -> GoalInfo:
        """The goal IK of a Cartesian target (:func:`mjcost.plan.goals.goal_from_target`)."""
        return goal_from_target(
            self, target, q_seed, policy=policy, margin=margin, extra_seeds=extra_seeds
        )

    def line(self, q_start: npt.ArrayLike, q_goal: npt.ArrayLike) -> np.ndarray:
        """(n, d) straight line in joint space (:func:`mjcost.plan.initial.line`)."""
        return line(self, q_start, q_goal)

    def retarget(
        self,
        q_start: npt.ArrayLike,
        q_goal: npt.ArrayLike,
        *,
        goal_target: npt.ArrayLike | None = None,
        blend: float = RETARGET_BLEND,
        smooth_s: float = RETARGET_SMOOTH_S,
    ) -> np.ndarray:
        """(n, d) IK of r's recorded hand path, blended from the start and into the goal
        (:func:`mjcost.plan.initial.retarget`)."""
        return retarget(
            self, q_start, q_goal, goal_target=goal_target, blend=blend, smooth_s=smooth_s
        )

    def executed_checks(
        self, timing: Timing, goal: GoalInfo, goal_tolerance: float = DEFAULT_GOAL_TOLERANCE
    ) -> PlanChecks:
        """The verdict's numbers of an executed timing on its dense grid
        (:func:`mjcost.plan.executed.executed_checks`)."""
        return executed_checks(self, timing, goal, goal_tolerance)

    def _execute(
        self, Q: np.ndarray, goal: GoalInfo, goal_tolerance: float
    ) -> tuple[Timing, PlanChecks]:
        """``(timing, checks)`` of ``Q`` (:func:`mjcost.plan.executed.time_and_check`)."""
        executed = time_and_check(self, Q, goal, goal_tolerance)
        return executed.timing, executed.checks
