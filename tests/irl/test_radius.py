"""Radius extraction (paper eq. 4), its bootstrap interval, and the grid-world check."""

from __future__ import annotations

import numpy as np
import pytest

from irl.costmap.gridworld import GridWorldConfig, run_gridworld
from irl.costmap.radius import bootstrap_radius, extract_radius, reward_gradient_phi1, visited_rows
from irl.errors import InvalidParameterError, NoBoundaryError
from irl.model.grid import FeatureGrid


def _step_reward(grid: FeatureGrid, radius: float, jump: float) -> np.ndarray:
    phi1 = grid.centers(1)[None, :].repeat(grid.shape[0], axis=0)
    return np.where(phi1 >= radius - 1e-9, 0.0, -jump)


def test_gradient_is_per_metre() -> None:
    R = np.array([[0.0, 1.0, 3.0]])
    assert np.allclose(reward_gradient_phi1(R, 0.05)[0, 1:], [20.0, 40.0])
    assert np.isnan(reward_gradient_phi1(R, 0.05)[0, 0])


@pytest.mark.parametrize("radius", [0.2, 0.35, 0.5])
def test_step_boundary_is_found_at_the_first_high_cell(radius) -> None:
    g = FeatureGrid.from_bounds([0, 0], [1.0, 1.2], 0.05)
    est = extract_radius(_step_reward(g, radius, 2.0), g, threshold=20.0)
    assert est.radius_m == pytest.approx(radius)


def test_threshold_is_independent_of_z() -> None:
    """The same physical slope passes the same per-metre threshold at any discretization."""
    for z in (0.02, 0.05, 0.1):
        g = FeatureGrid.from_bounds([0, 0], [1.0, 1.0], z)
        R = np.tile(
            np.where(g.centers(1) < 0.4, 30.0 * g.centers(1), 12.0 + 5 * g.centers(1)),
            (g.shape[0], 1),
        )
        est = extract_radius(R, g, threshold=20.0)  # slope 30/m below 0.4 m, 5/m above
        assert est.radius_m == pytest.approx(g.centers(1)[1])


def test_only_visited_rows_count() -> None:
    g = FeatureGrid.from_bounds([0, 0], [1.0, 1.0], 0.05)
    R = _step_reward(g, 0.5, 2.0)
    R[3] = _step_reward(g, 0.2, 2.0)[3]  # an unvisited row with an earlier jump
    visits = np.zeros(g.shape)
    visits[[0, 5, 9]] = 1.0
    rows = visited_rows(visits, g)
    assert extract_radius(R, g, threshold=20.0, rows=rows).radius_m == pytest.approx(0.5)
    assert extract_radius(R, g, threshold=20.0).radius_m == pytest.approx(0.2)


def test_no_boundary_is_an_error_not_a_number() -> None:
    g = FeatureGrid.from_bounds([0, 0], [1.0, 1.0], 0.05)
    with pytest.raises(NoBoundaryError, match="largest 0 per metre"):
        extract_radius(np.zeros(g.shape), g, threshold=20.0)
    with pytest.raises(InvalidParameterError, match="threshold must be > 0"):
        extract_radius(np.zeros(g.shape), g, threshold=0.0)


def test_bootstrap_interval_covers_the_spread(rng) -> None:
    values = list(0.5 + 0.05 * rng.standard_normal(60))
    ci = bootstrap_radius(values, lambda xs: float(np.mean(xs)), rng, n_boot=200)
    se = 0.05 / np.sqrt(60)
    assert ci.low < 0.5 < ci.high
    assert ci.high - ci.low == pytest.approx(2 * 1.96 * se, rel=0.35)
    assert ci.n_failed == 0 and len(ci.samples) == 200


def test_bootstrap_counts_failed_resamples(rng) -> None:
    def flaky(xs):
        if xs[0] < 0.3:
            raise NoBoundaryError("none")
        return 0.4

    ci = bootstrap_radius(list(np.linspace(0, 1, 20)), flaky, rng, n_boot=40)
    assert 0 < ci.n_failed < 40 and ci.low == ci.high == 0.4


def test_gridworld_recovers_the_planted_reward_and_radius(rng) -> None:
    """The make-demo configuration: correlation >= 0.9 and the radius within one cell."""
    res = run_gridworld(GridWorldConfig(), rng)
    m = res.metrics
    assert m["reward_correlation"] >= 0.9
    assert abs(m["recovered_radius_m"] - m["true_radius_m"]) <= res.grid.z[1] + 1e-9
    assert res.fit.status.converged


@pytest.mark.parametrize("radius", [0.3, 0.75])
def test_gridworld_radius_follows_the_planted_one(rng, radius) -> None:
    res = run_gridworld(GridWorldConfig(radius=radius, n_demos=1500), rng)
    assert abs(res.metrics["recovered_radius_m"] - radius) <= res.grid.z[1] + 1e-9
