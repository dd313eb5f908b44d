"""From feature-space demonstrations of one task to its costmap radius with a bootstrap interval.

The steps of the paper's Fig. 2 after feature extraction: bound and discretise the
(phi0, phi1) feature space, rasterize each demonstration into legal neighbour moves, learn the
reward with ME-IRL (the phi0 = 0 row is where every demonstration ends), read the radius off
``∂R̂/∂phi1`` (eq. 4) in the rows the demonstrations visit, and repeat the fit on bootstrap
resamples of the demonstrations for a confidence interval.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from irl.errors import DemonstrationError, InvalidParameterError
from irl.grid import FeatureGrid, StateActionSequence
from irl.maxent import IrlResult, MaxEntIRL
from irl.mdp import DeterministicMDP, goal_row_terminals, grid_mdp
from irl.optimize import OPTIMIZERS
from irl.radius import (
    BootstrapInterval,
    RadiusEstimate,
    bootstrap_radius,
    extract_radius,
    visited_rows,
)

__all__ = ["LearnConfig", "TaskRadius", "learn_radius"]


@dataclasses.dataclass(frozen=True)
class LearnConfig:
    """Parameters of radius learning (the defaults are what ``mjcost learn`` uses).

    Attributes:
        z: [m] discretization of both features (the paper's z).
        threshold: [reward / m] minimum ``∂R̂/∂phi1`` of the costmap boundary (eq. 4's Th).
        l2: L2 regularisation of the one-hot reward.
        optimizer: ``"lbfgs"``, ``"adam"`` or ``"eg"``.
        max_iter: Iteration cap of the full fit.
        n_boot: Bootstrap resamples for the interval (0 to skip it).
        boot_max_iter: Iteration cap of each bootstrap fit; they start from the full fit's
            reward, so a few L-BFGS iterations move it to the resample's optimum closely
            enough for the boundary (the radius only moves in whole cells).
        level: Coverage of the interval.
        margin_cells: Empty cells added beyond the largest feature value.
        phi_max: [m] optional fixed upper bounds (phi0, phi1) instead of covering the data.
    """

    z: float = 0.05
    threshold: float = 20.0
    l2: float = 1e-2
    optimizer: str = "lbfgs"
    max_iter: int = 300
    n_boot: int = 20
    boot_max_iter: int = 15
    level: float = 0.95
    margin_cells: int = 2
    phi_max: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("z", "threshold"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise InvalidParameterError(f"{name} must be a number > 0, got {v!r}")
        if not (np.isfinite(self.l2) and self.l2 >= 0):
            raise InvalidParameterError(f"l2 must be >= 0, got {self.l2!r}")
        if self.optimizer not in OPTIMIZERS:
            raise InvalidParameterError(
                f"unknown optimizer {self.optimizer!r}; valid choices: {', '.join(OPTIMIZERS)}"
            )
        if self.max_iter < 1 or self.boot_max_iter < 1:
            raise InvalidParameterError("max_iter and boot_max_iter must be >= 1")
        if self.n_boot < 0 or self.n_boot == 1:
            raise InvalidParameterError(
                f"n_boot must be 0 (no interval) or >= 2, got {self.n_boot}"
            )
        if not 0 < self.level < 1:
            raise InvalidParameterError(f"level must be in (0, 1), got {self.level}")
        if self.margin_cells < 0:
            raise InvalidParameterError(f"margin_cells must be >= 0, got {self.margin_cells}")


@dataclasses.dataclass(frozen=True, eq=False)
class TaskRadius:
    """The learned costmap radius of one task and how it was obtained.

    Attributes:
        radius_m: Radius [m].
        ci_m: (low, high) bootstrap interval [m]; (nan, nan) when ``n_boot == 0``.
        n_demos: Demonstrations used.
        config: The configuration.
        grid: The feature grid.
        mdp: The feature MDP.
        fit: The full-data ME-IRL fit (reward, training curve, status).
        estimate: The radius extraction (gradient map, searched rows).
        bootstrap: The bootstrap result, if any.
        seconds: Wall-clock time including the bootstrap [s].
    """

    radius_m: float
    ci_m: tuple[float, float]
    n_demos: int
    config: LearnConfig
    grid: FeatureGrid
    mdp: DeterministicMDP
    fit: IrlResult
    estimate: RadiusEstimate
    bootstrap: BootstrapInterval | None
    seconds: float

    @property
    def iterations(self) -> int:
        """Iterations of the full fit."""
        return self.fit.iterations

    def summary(self) -> dict[str, object]:
        """JSON-ready summary of the result (no arrays)."""

        def r(
            x: float,
        ) -> float | None:  # whole cells: drop float noise such as 0.35000000000000003
            return round(float(x), 9) if np.isfinite(x) else None

        return {
            "radius_m": r(self.radius_m),
            "ci95_m": [r(self.ci_m[0]), r(self.ci_m[1])],
            "n_demos": self.n_demos,
            "z_m": self.config.z,
            "threshold": self.config.threshold,
            "iterations": self.iterations,
            "status": self.fit.status.name,
            "seconds": self.seconds,
            "bootstrap_failed": 0 if self.bootstrap is None else self.bootstrap.n_failed,
        }


def learn_radius(
    features: Sequence[npt.ArrayLike],
    config: LearnConfig,
    rng: np.random.Generator,
) -> TaskRadius:
    """Learn one task's radius from its demonstrations in feature space.

    Args:
        features: One (T_i, 2) [m] trajectory per demonstration: column 0 is phi0 (distance
            of r's hand to its goal), column 1 is phi1 (distance to h's hand). Each must end at
            its goal (phi0 rounds to 0 on its last frame).
        config: Learning parameters.
        rng: Source of the bootstrap resampling.

    Raises:
        DemonstrationError: No demonstrations, a bad trajectory, or one that never reaches
            its goal.
        NoBoundaryError: The learned reward has no boundary above the threshold.
    """
    t0 = time.perf_counter()
    arrays = [np.asarray(f, dtype=np.float64) for f in features]
    if not arrays:
        raise DemonstrationError("no demonstrations given: a task needs at least one")
    for i, a in enumerate(arrays):
        if a.ndim != 2 or a.shape[1] != 2:
            raise DemonstrationError(
                f"demonstration {i} must be a (T, 2) array of (phi0, phi1), got shape {a.shape}"
            )
    if config.phi_max is None:
        grid = FeatureGrid.covering(arrays, config.z, lower=0.0, margin_cells=config.margin_cells)
    else:
        grid = FeatureGrid.from_bounds([0.0, 0.0], list(config.phi_max), config.z)
    sequences = [grid.sequence(a) for a in arrays]
    mdp = grid_mdp(grid, goal_row_terminals(grid))
    for i, seq in enumerate(sequences):
        if not mdp.terminal[seq.states[-1]]:
            raise DemonstrationError(
                f"demonstration {i} ends {arrays[i][-1, 0]:.3f} m from its goal; the last frame "
                "must be the goal (phi0 = 0)"
            )
    learner = MaxEntIRL(mdp, l2=config.l2, optimizer=config.optimizer, max_iter=config.max_iter)
    fit = learner.fit(sequences)
    estimate = _extract(fit, grid, config)

    boot: BootstrapInterval | None = None
    ci = (float("nan"), float("nan"))
    if config.n_boot:
        warm = MaxEntIRL(
            mdp, l2=config.l2, optimizer=config.optimizer, max_iter=config.boot_max_iter
        )

        def refit(sample: list[StateActionSequence]) -> float:
            f = warm.fit(sample, theta0=fit.theta)
            return _extract(f, grid, config).radius_m

        boot = bootstrap_radius(sequences, refit, rng, n_boot=config.n_boot, level=config.level)
        ci = (boot.low, boot.high)
    return TaskRadius(
        radius_m=estimate.radius_m,
        ci_m=ci,
        n_demos=len(arrays),
        config=config,
        grid=grid,
        mdp=mdp,
        fit=fit,
        estimate=estimate,
        bootstrap=boot,
        seconds=time.perf_counter() - t0,
    )


def _extract(fit: IrlResult, grid: FeatureGrid, config: LearnConfig) -> RadiusEstimate:
    rows = visited_rows(fit.problem.empirical, grid)
    return extract_radius(fit.reward, grid, threshold=config.threshold, rows=rows)
