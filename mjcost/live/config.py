"""Parameters of the streaming planner and its execution (no MuJoCo import: the CLI reads the
defaults when it builds its parser)."""

from __future__ import annotations

import dataclasses

import numpy as np

from mjcost.errors import InvalidParameterError
from mjcost.plan.chomp_types import ChompConfig

__all__ = ["StreamConfig"]


@dataclasses.dataclass(frozen=True)
class StreamConfig:
    """Parameters of the streaming planner and its execution.

    Attributes:
        rate_hz: [Hz] control (replanning) rate.
        budget_ms: [ms] time budget of one replan (prediction, warm start and CHOMP).
        horizon_s: [s] prediction horizon: beyond it the hand is held where predicted there.
        max_waypoints: Largest number of waypoints of a plan.
        commit_s: [s] the part of a plan checked against the predicted sphere before use.
        blend_s: [s] how fast the warm start is bent onto the current command.
        settle_s: [s] time allowed after the clip's end to reach the goal.
        goal_tolerance_m: [m] end-effector distance that counts as at the goal.
        penetration_tolerance_m: [m] deepest true-sphere penetration that still passes.
        max_deadline_miss_rate: Largest fraction of replans over budget that still passes.
        chomp: Optimizer parameters (run under the budget).
    """

    rate_hz: float = 30.0
    budget_ms: float = 33.0
    horizon_s: float = 1.0
    max_waypoints: int = 16
    commit_s: float = 0.3
    blend_s: float = 0.3
    settle_s: float = 1.5
    goal_tolerance_m: float = 0.02
    penetration_tolerance_m: float = 0.01
    max_deadline_miss_rate: float = 0.01
    chomp: ChompConfig = ChompConfig(extra_iter_after_free=5)

    def __post_init__(self) -> None:
        for name in ("rate_hz", "budget_ms", "horizon_s", "commit_s", "blend_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                flag = f" ({_FLAGS[name]})" if name in _FLAGS else ""
                raise InvalidParameterError(f"{name}{flag} must be > 0, got {v}")
        for name in ("settle_s", "goal_tolerance_m", "penetration_tolerance_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidParameterError(f"StreamConfig.{name} must be >= 0, got {v}")
        if self.max_waypoints < 3:
            raise InvalidParameterError(f"max_waypoints must be >= 3, got {self.max_waypoints}")

    @property
    def dt(self) -> float:
        """[s] control period."""
        return 1.0 / self.rate_hz


_FLAGS = {"rate_hz": "--rate", "budget_ms": "--budget-ms", "horizon_s": "--horizon-s"}
