"""From feature-space demonstrations of one task to its costmap radius with a bootstrap interval.

The steps of the paper's Fig. 2 after feature extraction: bound and discretise the
(phi0, phi1) feature space (up to a robust quantile of the data, so a few far frames do not
grow the grid; values beyond are clipped to the far wall), cut each demonstration into its
episode (it ends at its **last** entry into the goal row, :func:`irl.model.grid.episode_bins`) and
rasterize it into legal neighbour moves, learn the reward with ME-IRL, read the radius off
``∂R̂/∂phi1`` (:mod:`irl.costmap.radius`, robust or the paper's eq. 4) in the rows the demonstrations
visit, and repeat the fit on bootstrap resamples of the demonstrations for a confidence
interval: each refit starts from the full fit's reward and runs to convergence; resamples whose
refit does not converge are counted (``statuses``) and left out. The resamples can run in
parallel on any :class:`concurrent.futures.Executor`.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Sequence
from concurrent.futures import Executor, ProcessPoolExecutor

import numpy as np
import numpy.typing as npt

from irl.costmap.radius import (
    INLIER_QUANTILE,
    LEVEL,
    MIN_CI_DEMOS,
    MIN_SUPPORT,
    PAPER_THRESHOLD,
    PSI_METHODS,
    RELATIVE_STEP,
    BootstrapInterval,
    RadiusEstimate,
    bootstrap_radius,
    extract_radius,
    extract_radius_robust,
    visited_rows,
)
from irl.errors import DemonstrationError, InvalidParameterError
from irl.executors import executor_workers
from irl.model.grid import MARGIN_CELLS, FeatureGrid, StateActionSequence
from irl.model.maxent import IrlResult, MaxEntIRL
from irl.model.mdp import DeterministicMDP, goal_row_terminals, grid_mdp
from irl.model.optimize import OPTIMIZERS, LbfgsMemory
from irl.status import Status

__all__ = ["LearnConfig", "TaskRadius", "closest_bins", "closest_distances", "learn_radius"]


@dataclasses.dataclass(frozen=True)
class LearnConfig:
    """Parameters of radius learning (the defaults are what ``mjcost learn`` uses).

    Attributes:
        z: [m] discretization of both features (the paper's z).
        threshold: [reward / m] minimum ``∂R̂/∂phi1`` of the paper's psi (eq. 4's Th).
        l2: L2 regularisation of the one-hot reward.
        optimizer: ``"lbfgs"``, ``"adam"`` or ``"eg"``.
        max_iter: Iteration cap of the full fit.
        n_boot: Bootstrap resamples for the interval (0 to skip it).
        boot_max_iter: Iteration cap of each bootstrap refit (warm-started from the full fit;
            refits that reach it are counted and left out of the interval).
        level: Coverage of the interval.
        margin_cells: Empty cells added beyond the grid's upper bound.
        phi_max: [m] optional fixed upper bounds (phi0, phi1) instead of covering the data.
        psi: ``"robust"`` (default) or ``"paper"`` (eq. 4 with ``threshold``); see
            :mod:`irl.costmap.radius`.
        relative_step: Robust psi: a step is at least this share of the largest one.
        min_support: Robust psi: share of demonstrations that must reach the boundary cell.
        inlier_quantile: Robust psi: the radius is this quantile of the inliers' closest
            approaches, inside the boundary cell (:mod:`irl.costmap.radius`).
        grid_quantile: The grid covers this quantile of all frames' features (plus the margin);
            1.0 for the largest value.
        ftol: Relative NLL change at which the full fit has converged.
        min_ci_demos: Fewest demonstrations for an interval (:data:`irl.costmap.radius.MIN_CI_DEMOS`);
            below it ``ci95_m`` is null with ``ci95_reason``.
        boot_ftol: The same for a bootstrap refit. It starts at the full fit's optimum with its
            curvature pairs, so it converges in a few iterations; the looser tolerance halves
            them again without changing the boundary cell (identical radii at 1e-4, 1e-5 and
            1e-6 on the messy corpora of ``benchmarks/bench_learn_accuracy.py``).
    """

    z: float = 0.05
    threshold: float = PAPER_THRESHOLD
    l2: float = 0.1
    optimizer: str = OPTIMIZERS[0]
    max_iter: int = 300
    n_boot: int = 100
    boot_max_iter: int = 200
    level: float = LEVEL
    margin_cells: int = MARGIN_CELLS
    phi_max: tuple[float, float] | None = None
    psi: str = "robust"
    relative_step: float = RELATIVE_STEP
    min_support: float = MIN_SUPPORT
    inlier_quantile: float = INLIER_QUANTILE
    grid_quantile: float = 0.99
    ftol: float = 1e-6
    boot_ftol: float = 1e-5
    min_ci_demos: int = MIN_CI_DEMOS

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
        if self.psi not in PSI_METHODS:
            raise InvalidParameterError(
                f"unknown psi {self.psi!r}; valid choices: {', '.join(PSI_METHODS)}"
            )
        if not 0.0 < self.relative_step <= 1.0:
            raise InvalidParameterError(
                f"relative_step must be in (0, 1], got {self.relative_step!r}"
            )
        if not 0.0 <= self.min_support <= 1.0:
            raise InvalidParameterError(f"min_support must be in [0, 1], got {self.min_support!r}")
        if not 0.0 <= self.inlier_quantile <= 1.0:
            raise InvalidParameterError(
                f"inlier_quantile must be in [0, 1], got {self.inlier_quantile!r}"
            )
        if not 0.0 < self.grid_quantile <= 1.0:
            raise InvalidParameterError(
                f"grid_quantile must be in (0, 1], got {self.grid_quantile!r}"
            )
        if self.min_ci_demos < 2:
            raise InvalidParameterError(f"min_ci_demos must be >= 2, got {self.min_ci_demos!r}")
        for name in ("ftol", "boot_ftol"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidParameterError(f"{name} must be >= 0, got {v!r}")


@dataclasses.dataclass(frozen=True, eq=False)
class TaskRadius:
    """The learned costmap radius of one task and how it was obtained.

    Attributes:
        radius_m: Radius [m].
        ci_m: (low, high) reported interval [m]: the bootstrap percentile interval widened by
            half a grid cell on each side (the reward places the boundary only to a cell; the
            bootstrap sees the cell choice, not where in the cell the truth lies), low clamped
            at 0; (nan, nan) when ``n_boot == 0`` or with fewer than ``min_ci_demos``
            demonstrations (``ci_reason`` says which).
        n_demos: Demonstrations used.
        config: The configuration.
        grid: The feature grid.
        mdp: The feature MDP.
        fit: The full-data ME-IRL fit (reward, training curve, status).
        estimate: The radius extraction (gradient map, searched rows).
        bootstrap: The bootstrap result, if any.
        seconds: Wall-clock time including the bootstrap [s].
        ci_reason: Why there is no interval (None when there is one).
        ci_bootstrap_m: (low, high) the bootstrap percentile interval before widening [m].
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
    ci_reason: str | None = None
    ci_bootstrap_m: tuple[float, float] = (float("nan"), float("nan"))

    @property
    def ci_label(self) -> str:
        """The interval as a table shows it: ``[0.21, 0.33]``, ``n/a (1 demonstration)`` or ``-``."""
        if np.isfinite(self.ci_m[0]):
            return f"[{self.ci_m[0]:.2f}, {self.ci_m[1]:.2f}]"
        if self.config.n_boot and self.n_demos < self.config.min_ci_demos:
            return f"n/a ({self.n_demos} demonstration{'' if self.n_demos == 1 else 's'})"
        return "-"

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
            "ci95_m": None if not np.isfinite(self.ci_m[0]) else [r(self.ci_m[0]), r(self.ci_m[1])],
            "ci95_reason": self.ci_reason,
            "ci95_bootstrap_m": None
            if not np.isfinite(self.ci_bootstrap_m[0])
            else [r(self.ci_bootstrap_m[0]), r(self.ci_bootstrap_m[1])],
            "ci95_widened_by_m": None if not np.isfinite(self.ci_m[0]) else self.config.z / 2,
            "n_demos": self.n_demos,
            "z_m": self.config.z,
            "cell_m": self.config.z,
            "boundary_m": r(self.estimate.boundary_m),
            "cell_centre_m": r(self.estimate.centre_m),
            "psi": self.estimate.method,
            "threshold": self.estimate.threshold,
            "support": r(self.estimate.support),
            "demos_below_boundary": self.estimate.n_below,
            "iterations": self.iterations,
            "status": self.fit.status.name,
            "seconds": self.seconds,
            "bootstrap": 0 if self.bootstrap is None else self.config.n_boot,
            "bootstrap_failed": 0 if self.bootstrap is None else self.bootstrap.n_failed,
            "bootstrap_statuses": {} if self.bootstrap is None else self.bootstrap.statuses,
            "grid_shape": list(self.grid.shape),
        }


def learn_radius(
    features: Sequence[npt.ArrayLike],
    config: LearnConfig,
    rng: np.random.Generator,
    *,
    jobs: int = 1,
    executor: Executor | None = None,
) -> TaskRadius:
    """Learn one task's radius from its demonstrations in feature space.

    Args:
        features: One (T_i, 2) [m] trajectory per demonstration: column 0 is phi0 (distance
            of r's hand to its goal), column 1 is phi1 (distance to h's hand). Each must end at
            its goal (phi0 rounds to 0 on its last frame).
        config: Learning parameters.
        rng: Source of the bootstrap resampling (one seed, split per resample).
        jobs: Processes for the bootstrap refits when no ``executor`` is given (a
            :class:`~concurrent.futures.ProcessPoolExecutor` is made when > 1).
        executor: Runs the bootstrap refits (any :class:`concurrent.futures.Executor`), two
            chunks per worker it runs at once.

    Raises:
        DemonstrationError: No demonstrations, a bad trajectory, or one that never reaches
            its goal.
        NoBoundaryError: The learned reward has no (supported) boundary.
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
    if jobs < 1:
        raise InvalidParameterError(f"jobs must be >= 1, got {jobs}")
    if config.phi_max is None:
        q = None if config.grid_quantile >= 1.0 else config.grid_quantile
        grid = FeatureGrid.covering(
            arrays, config.z, lower=0.0, margin_cells=config.margin_cells, quantile=q
        )
    else:
        grid = FeatureGrid.from_bounds([0.0, 0.0], list(config.phi_max), config.z)
    sequences = []
    for i, a in enumerate(arrays):
        if grid.to_bins(a[-1], clip=True)[0] != 0:
            raise DemonstrationError(
                f"demonstration {i} ends {a[-1, 0]:.3f} m from its goal; the last frame "
                "must be the goal (phi0 = 0)"
            )
        sequences.append(grid.episode(a, clip=True))
    mdp = grid_mdp(grid, goal_row_terminals(grid))
    learner = _learner(mdp, config, config.max_iter)
    fit = learner.fit(sequences)
    estimate = _extract(fit, grid, config, sequences)

    boot: BootstrapInterval | None = None
    ci = raw = (float("nan"), float("nan"))
    n = len(arrays)
    reason: str | None = None
    if not config.n_boot:
        reason = "no bootstrap asked for (n_boot 0)"
    elif n < config.min_ci_demos:
        reason = (
            f"{n} demonstration{'' if n == 1 else 's'}: a bootstrap interval needs at least "
            f"{config.min_ci_demos}"
        )
    else:
        refit = functools.partial(_refit, grid, config, fit.theta, memory=fit.optimization.memory)
        own = None
        if executor is None and jobs > 1:
            own = executor = ProcessPoolExecutor(max_workers=jobs)
        try:
            boot = bootstrap_radius(
                sequences,
                refit,
                rng,
                n_boot=config.n_boot,
                level=config.level,
                executor=executor,
                chunks=1 if executor is None else 2 * (executor_workers(executor) or jobs),
                converged=_converged,
            )
        finally:
            if own is not None:
                own.shutdown()
        raw = (boot.low, boot.high)
        half = grid.z[1] / 2
        ci = (max(boot.low - half, 0.0), boot.high + half)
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
        ci_reason=reason,
        ci_bootstrap_m=raw,
    )


def _converged(status: str) -> bool:
    return status in (Status.GRADIENT_TOL.name, Status.NLL_TOL.name)


def _learner(
    mdp: DeterministicMDP, config: LearnConfig, max_iter: int, ftol: float | None = None
) -> MaxEntIRL:
    return MaxEntIRL(
        mdp,
        l2=config.l2,
        optimizer=config.optimizer,
        max_iter=max_iter,
        ftol=config.ftol if ftol is None else ftol,
    )


@functools.lru_cache(maxsize=4)
def _grid_mdp(grid: FeatureGrid) -> DeterministicMDP:
    return grid_mdp(grid, goal_row_terminals(grid))


def _refit(
    grid: FeatureGrid,
    config: LearnConfig,
    theta0: np.ndarray,
    sample: list[StateActionSequence],
    *,
    memory: LbfgsMemory | None = None,
) -> tuple[float, str]:
    """One bootstrap refit (top level, so process pools can pickle it): (radius, status).

    It starts from the full fit's weights ``theta0`` and L-BFGS curvature pairs ``memory``.
    """
    learner = _learner(_grid_mdp(grid), config, config.boot_max_iter, config.boot_ftol)
    fit = learner.fit(sample, theta0=theta0, memory=memory)
    return _extract(fit, grid, config, sample).radius_m, fit.status.name


def closest_bins(grid: FeatureGrid, sequences: Sequence[StateActionSequence]) -> np.ndarray:
    """(N,) int: each episode's smallest phi1 bin (its closest approach, in cells)."""
    return np.array([int(grid.unravel(s.states)[:, 1].min()) for s in sequences])


def closest_distances(sequences: Sequence[StateActionSequence]) -> np.ndarray | None:
    """(N,) [m] each episode's smallest continuous phi1, or None if a sequence lacks it."""
    mins = [s.feature_min for s in sequences]
    if any(m is None for m in mins):
        return None
    return np.array([float(m[1]) for m in mins if m is not None])


def _extract(
    fit: IrlResult, grid: FeatureGrid, config: LearnConfig, sequences: Sequence[StateActionSequence]
) -> RadiusEstimate:
    rows = visited_rows(fit.problem.empirical, grid)
    if config.psi == "paper":
        return extract_radius(fit.reward, grid, threshold=config.threshold, rows=rows)
    return extract_radius_robust(
        fit.reward,
        grid,
        closest_bins=closest_bins(grid, sequences),
        closest_m=closest_distances(sequences),
        rows=rows,
        relative_step=config.relative_step,
        min_support=config.min_support,
        quantile=config.inlier_quantile,
    )
