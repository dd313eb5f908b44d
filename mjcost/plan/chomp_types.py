"""CHOMP's data: its parameters (:class:`ChompConfig`), what it reads of a trajectory
(:class:`Evaluation`, :class:`FieldDistances`, an :data:`Evaluator`) and what it returns
(:class:`ChompResult`, one :class:`ChompIterLog` per iteration).

The optimizer itself is :mod:`mjcost.plan.chomp`. Like it, this module imports no MuJoCo (the CLI
reads :class:`ChompConfig` before choosing a GL backend).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from irl.status import IterLog, Status
from mjcost.errors import InvalidParameterError

__all__ = [
    "ChompConfig",
    "ChompIterLog",
    "ChompResult",
    "FieldDistances",
    "Evaluation",
    "Evaluator",
]


@dataclasses.dataclass(frozen=True)
class ChompConfig:
    """Parameters of :func:`optimize` (defaults tuned for 64 waypoints over a few seconds).

    Attributes:
        w_smooth: Weight of the smoothness term.
        w_velocity: Weight of ``∫|q'|^2`` inside the smoothness term.
        w_acceleration: Weight of ``∫|q''|^2`` inside the smoothness term.
        obstacle_weights: Weight of each distance field's term, by field name; fields not
            listed get ``default_obstacle_weight``.
        default_obstacle_weight: Weight of an unlisted field.
        epsilon: [m] clearance band of CHOMP's potential (cost is zero beyond it).
        v_ref: [m/s] speed floor of the arc-length weight.
        max_step: [rad] largest change of any joint in one iteration.
        max_iter: Iteration cap.
        extra_iter_after_free: Iterations to continue (smoothing) once no point penetrates; the
            run also stops earlier when the cost has converged.
        rel_tol: Stop when an accepted step lowers the cost by less than this fraction.
        grow: Step-scale factor after an accepted step.
        shrink: Step-scale factor after a rejected step.
        penalty_growth: When the descent converges with a point still inside a field, every
            obstacle weight is multiplied by this and the descent continues (the penalty
            method of TrajOpt); at most ``max_penalty_increases`` times.
        max_penalty_increases: See ``penalty_growth``.
        penalty_patience: Also raise the penalty after this many iterations still inside.
        limit_margin: [rad] keep joints this far inside their limits (the executed spline
            between waypoints must not cross them either).
        profiles: Penalty shape of a distance field, by field name, instead of the ε potential:
            a callable ``d -> (c, dc/dd)`` with a ``band`` [m] beyond which it is zero (e.g. a
            learned :class:`irl.costmap.profile.RadialProfile`); fields not listed use the ε potential.
    """

    w_smooth: float = 1.0
    w_velocity: float = 0.0
    w_acceleration: float = 1.0
    obstacle_weights: tuple[tuple[str, float], ...] = ()
    default_obstacle_weight: float = 100.0
    epsilon: float = 0.03
    v_ref: float = 0.1
    max_step: float = 0.1
    max_iter: int = 200
    extra_iter_after_free: int = 10
    rel_tol: float = 1e-4
    grow: float = 1.5
    shrink: float = 0.4
    penalty_growth: float = 10.0
    max_penalty_increases: int = 3
    penalty_patience: int = 30
    limit_margin: float = 0.01
    profiles: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        for name in ("epsilon", "v_ref", "max_step", "grow"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InvalidParameterError(f"ChompConfig.{name} must be > 0, got {v!r}")
        for name in (
            "w_smooth",
            "w_velocity",
            "w_acceleration",
            "default_obstacle_weight",
            "rel_tol",
        ):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidParameterError(f"ChompConfig.{name} must be >= 0, got {v!r}")
        if self.w_velocity == 0 and self.w_acceleration == 0:
            raise InvalidParameterError("ChompConfig needs w_velocity > 0 or w_acceleration > 0")
        if not 0 < self.shrink < 1:
            raise InvalidParameterError(f"ChompConfig.shrink must be in (0, 1), got {self.shrink}")
        if self.max_iter < 1 or self.extra_iter_after_free < 0:
            raise InvalidParameterError(
                "ChompConfig.max_iter must be >= 1, extra_iter_after_free >= 0"
            )

    def weight(self, field: str) -> float:
        """The obstacle weight of a distance field."""
        return dict(self.obstacle_weights).get(field, self.default_obstacle_weight)


@dataclasses.dataclass(frozen=True, eq=False)
class FieldDistances:
    """Signed distances of all body points to one field, at every waypoint.

    Attributes:
        distance: (n, P) [m] signed distance of each point sphere (negative inside).
        normal: (n, P, 3) gradient of ``distance`` w.r.t. the point's position.
    """

    distance: np.ndarray
    normal: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class Evaluation:
    """Kinematics of the body points along a whole trajectory, and their distances.

    Attributes:
        positions: (n, P, 3) [m] body-point positions.
        fields: Distances to each named field (costmap sphere, static SDF, ...).
        jacobian_transpose: Maps workspace vectors on the points, (n, P, 3), to joint space,
            (n, d): ``sum_p J_tp^T v_tp``. The optimizer never needs the Jacobians themselves.
    """

    positions: np.ndarray
    fields: dict[str, FieldDistances]
    jacobian_transpose: Callable[[np.ndarray], np.ndarray]

    @classmethod
    def from_jacobians(
        cls, positions: np.ndarray, jacobians: np.ndarray, fields: dict[str, FieldDistances]
    ) -> Evaluation:
        """Build from explicit (n, P, 3, d) point Jacobians."""
        return cls(
            positions=positions,
            fields=fields,
            jacobian_transpose=lambda v: np.einsum("tpk,tpkn->tn", v, jacobians),
        )


#: Computes an :class:`Evaluation` for a full (n, d) trajectory.
Evaluator = Callable[[np.ndarray], Evaluation]


@dataclasses.dataclass(frozen=True)
class ChompIterLog(IterLog):
    """One CHOMP iteration: the shared :class:`irl.status.IterLog` (``objective`` is the total
    cost of the current trajectory, ``grad_norm`` the max-norm of its gradient) and CHOMP's terms.

    Attributes:
        smoothness: Weighted smoothness term.
        obstacle: Weighted obstacle term of each field.
        max_penetration: [m] deepest penetration of any field (0 when none).
        step_scale: Step scale α used for the proposal.
        accepted: Whether the proposal lowered the cost.
        penalty: Multiplier of the obstacle weights in force (see ``penalty_growth``).
    """

    smoothness: float
    obstacle: dict[str, float]
    max_penetration: float
    step_scale: float
    accepted: bool
    penalty: float = 1.0


@dataclasses.dataclass(frozen=True, eq=False)
class ChompResult:
    """Outcome of :func:`optimize`.

    Attributes:
        trajectory: (n, d) [rad] the best trajectory found (endpoints unchanged).
        status: Why it stopped (or what it could not fix).
        iterations: Iterations run.
        cost: Objective of ``trajectory``.
        max_penetration: [m] deepest penetration of ``trajectory``.
        log: Per-iteration records.
        seconds: Wall-clock time [s].
        evaluations: Number of kinematics evaluations (the MuJoCo work done).
    """

    trajectory: np.ndarray
    status: Status
    iterations: int
    cost: float
    max_penetration: float
    log: tuple[ChompIterLog, ...]
    seconds: float
    evaluations: int

    @property
    def collision_free(self) -> bool:
        """No body point penetrates any field at any waypoint."""
        return self.max_penetration <= 0.0
