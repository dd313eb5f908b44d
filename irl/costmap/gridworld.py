"""The paper's grid-world check (Fig. 1) on the (phi0, phi1) feature grid.

A planted ground-truth reward rewards approaching the goal (phi0 → 0) and penalises coming closer
than a radius to the human (phi1 < radius). Demonstrations are sampled from its soft-optimal
policy, ME-IRL learns a reward from them alone, and the radius is read off the learned reward
with the paper's eq. 4. The metrics say how well the reward and the radius were recovered.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from irl.costmap.learn import LearnConfig
from irl.costmap.radius import PAPER_THRESHOLD, RadiusEstimate, extract_radius, visited_rows
from irl.errors import InvalidParameterError
from irl.model.grid import FeatureGrid
from irl.model.maxent import IrlResult, MaxEntIRL
from irl.model.mdp import DeterministicMDP, goal_row_terminals, grid_mdp
from irl.model.passes import sample_trajectories, soft_value_iteration

__all__ = [
    "GridWorldConfig",
    "GridWorldResult",
    "true_reward",
    "start_distribution",
    "run_gridworld",
]


@dataclasses.dataclass(frozen=True)
class GridWorldConfig:
    """Parameters of the grid-world experiment (defaults: the values ``make demo`` uses).

    Attributes:
        z: [m] discretization of both features.
        phi0_max: [m] largest distance to the goal on the grid.
        phi1_max: [m] largest distance to the human on the grid.
        radius: [m] planted costmap radius.
        step_reward: Reward of every cell (a cost of time).
        goal_slope: Reward lost per metre of distance to the goal.
        penalty: Reward added to cells closer than ``radius`` to the human (negative).
        horizon: Maximum episode length in states.
        start_phi0: [m] lowest phi0 of the start region.
        start_phi1: [m] lowest phi1 of the start region.
        n_demos: Number of sampled demonstrations.
        l2: L2 weight of the learner.
        threshold: [reward / m] radius threshold of eq. 4.
        max_iter: Iteration cap of the learner.
    """

    z: float = LearnConfig.z
    phi0_max: float = 1.5
    phi1_max: float = 1.5
    radius: float = 0.5
    step_reward: float = -0.5
    goal_slope: float = 2.0
    penalty: float = -3.0
    horizon: int = 60
    start_phi0: float = 1.0
    start_phi1: float = 0.6
    n_demos: int = 3000
    l2: float = 3e-4
    threshold: float = PAPER_THRESHOLD
    max_iter: int = 500

    def __post_init__(self) -> None:
        for name in ("z", "phi0_max", "phi1_max", "radius", "threshold"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InvalidParameterError(f"GridWorldConfig.{name} must be > 0, got {v}")
        if not self.radius < self.phi1_max:
            raise InvalidParameterError("GridWorldConfig.radius must lie inside the phi1 range")
        if self.start_phi0 > self.phi0_max or self.start_phi1 > self.phi1_max:
            raise InvalidParameterError("the start region must lie inside the grid")
        if self.n_demos < 1 or self.horizon < 2:
            raise InvalidParameterError("n_demos must be >= 1 and horizon >= 2")

    def grid(self) -> FeatureGrid:
        """The (phi0, phi1) grid from 0 to the configured maxima."""
        return FeatureGrid.from_bounds([0.0, 0.0], [self.phi0_max, self.phi1_max], self.z)


def true_reward(grid: FeatureGrid, config: GridWorldConfig) -> np.ndarray:
    """(S,) planted reward: ``step - slope * phi0 + penalty * [phi1 < radius]``."""
    bins = grid.unravel(np.arange(grid.n_states))
    phi = bins * np.asarray(grid.z) + np.asarray(grid.lower)
    inside = bins[:, 1] < _first_outside_bin(grid, config.radius)
    return config.step_reward - config.goal_slope * phi[:, 0] + config.penalty * inside


def _first_outside_bin(grid: FeatureGrid, radius: float) -> int:
    """Index of the first phi1 cell whose centre is at or beyond ``radius`` (bins, not floats)."""
    return int(np.ceil((radius - grid.lower[1]) / grid.z[1] - 1e-9))


def start_distribution(grid: FeatureGrid, config: GridWorldConfig) -> np.ndarray:
    """(S,) initial distribution: far from goal and human, weighted by ``phi0² + phi1²``."""
    bins = grid.unravel(np.arange(grid.n_states))
    phi = bins * np.asarray(grid.z) + np.asarray(grid.lower)
    region = (bins[:, 0] >= round(config.start_phi0 / grid.z[0])) & (
        bins[:, 1] >= round(config.start_phi1 / grid.z[1])
    )
    p = np.where(region, (phi**2).sum(axis=1), 0.0)
    return p / p.sum()


@dataclasses.dataclass(frozen=True, eq=False)
class GridWorldResult:
    """Everything the grid-world experiment produced.

    Attributes:
        config: The configuration.
        grid: The feature grid.
        mdp: The neighbour-move MDP with the phi0 = 0 row terminal.
        reward_true: (S,) planted reward.
        p0: (S,) start distribution.
        fit: The learner's result (learned reward, training curve).
        radius: The extracted radius.
        metrics: JSON-ready summary (see :func:`run_gridworld`).
    """

    config: GridWorldConfig
    grid: FeatureGrid
    mdp: DeterministicMDP
    reward_true: np.ndarray
    p0: np.ndarray
    fit: IrlResult
    radius: RadiusEstimate
    metrics: dict[str, object]


def run_gridworld(config: GridWorldConfig, rng: np.random.Generator) -> GridWorldResult:
    """Sample demonstrations from the planted reward, learn it back, extract the radius.

    ``metrics`` holds ``reward_correlation`` (Pearson between learned and planted reward over
    the states the demonstrations visit), ``true_radius_m``, ``recovered_radius_m``,
    ``radius_error_m``, ``iterations``, ``status``, ``seconds`` (learning time) and sizes.
    """
    grid = config.grid()
    mdp = grid_mdp(grid, goal_row_terminals(grid))
    R = true_reward(grid, config)
    p0 = start_distribution(grid, config)
    backward = soft_value_iteration(mdp, R, config.horizon)
    demos = sample_trajectories(mdp, backward, p0, config.n_demos, rng)
    t0 = time.perf_counter()
    learner = MaxEntIRL(mdp, l2=config.l2, max_iter=config.max_iter)
    fit = learner.fit(demos, horizon=config.horizon)
    seconds = time.perf_counter() - t0
    visited = fit.problem.empirical > 0
    rows = visited_rows(fit.problem.empirical, grid)
    radius = extract_radius(fit.reward, grid, threshold=config.threshold, rows=rows)
    corr = float(np.corrcoef(fit.reward[visited], R[visited])[0, 1])
    true_r = float(config.radius)
    metrics: dict[str, object] = {
        "reward_correlation": corr,
        "true_radius_m": true_r,
        "recovered_radius_m": radius.radius_m,
        "radius_error_m": abs(radius.radius_m - true_r),
        "z_m": grid.z[1],
        "threshold_per_m": config.threshold,
        "iterations": fit.iterations,
        "status": fit.status.name,
        "seconds": seconds,
        "n_demos": config.n_demos,
        "n_states": grid.n_states,
        "n_actions": mdp.n_actions,
        "horizon": config.horizon,
        "visited_states": int(visited.sum()),
        "final_nll": fit.nll,
    }
    return GridWorldResult(config, grid, mdp, R, p0, fit, radius, metrics)
