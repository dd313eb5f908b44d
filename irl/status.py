"""The optimizers' one vocabulary: why an iterative optimizer stopped, and one iteration's record.

ME-IRL's minimisers (:mod:`irl.model.optimize`) and CHOMP (:mod:`mjcost.plan.chomp`) both return a
:class:`Status` and a tuple of :class:`IterLog` records instead of raising when they do not
converge, in the manner of ``mujoco.minimize``. The names are what ``radii.json`` and
``metrics.json`` record, so they are stable.
"""

from __future__ import annotations

import dataclasses
import enum

__all__ = ["Status", "IterLog"]


class Status(enum.Enum):
    """Why an optimizer stopped, or what it could not fix."""

    GRADIENT_TOL = "gradient norm below gtol"
    NLL_TOL = "relative NLL change below ftol"
    CONVERGED = "cost converged"
    COLLISION_FREE = "no penetration, stopped after the extra iterations"
    MAX_ITER = "reached max_iter"
    TIME_LIMIT = "stopped before an iteration that would have exceeded time_limit"
    START_IN_COSTMAP = "the fixed start configuration penetrates a costmap"
    GOAL_IN_COSTMAP = "the fixed goal configuration penetrates a costmap"
    FAILED = "the objective became non-finite or the line search failed"

    @property
    def converged(self) -> bool:
        """True when a convergence criterion stopped the optimizer (not a budget or a failure)."""
        return self in (
            Status.GRADIENT_TOL,
            Status.NLL_TOL,
            Status.CONVERGED,
            Status.COLLISION_FREE,
        )


@dataclasses.dataclass(frozen=True)
class IterLog:
    """One optimizer iteration (CHOMP adds its terms in :class:`mjcost.plan.chomp_types.ChompIterLog`).

    Attributes:
        iteration: 1-based iteration number.
        objective: Objective after the iteration (ME-IRL: NLL per demonstration; CHOMP: cost).
        grad_norm: Max-norm of the objective's gradient after the iteration.
        seconds: Wall-clock time since the start [s].
    """

    iteration: int
    objective: float
    grad_norm: float
    seconds: float
