"""The plain log-sum-exp baseline agrees with the scaled recursion of irl.model.passes."""

from __future__ import annotations

import numpy as np
import pytest

from irl.model.grid import FeatureGrid
from irl.model.mdp import DeterministicMDP, goal_row_terminals, grid_mdp
from irl.model.passes import soft_value_iteration, state_visitation
from irl.model.plain import (
    max_shifted_logsumexp,
    plain_soft_value_iteration,
    plain_state_visitation,
)


def _check_agreement(mdp: DeterministicMDP, r: np.ndarray, H: int, p0: np.ndarray) -> None:
    back = soft_value_iteration(mdp, r, H, backend="numpy")
    D = state_visitation(mdp, back, p0, backend="numpy")
    for lse in (None, max_shifted_logsumexp):  # scipy's and the hand-written log-sum-exp
        V_plain, pi = plain_soft_value_iteration(mdp.nxt, mdp.terminal, r, H, lse=lse)
        D_plain = plain_state_visitation(mdp.nxt, mdp.terminal, pi, p0)
        assert np.array_equal(np.isfinite(back.V), np.isfinite(V_plain))
        fin = np.isfinite(V_plain)
        assert np.allclose(back.V[fin], V_plain[fin], rtol=1e-12, atol=1e-9)
        assert np.allclose(D, D_plain, atol=1e-10)
        assert np.allclose(D.sum(axis=0), D_plain.sum(axis=0), atol=1e-9)  # the gradient term


@pytest.mark.parametrize("seed", range(4))
def test_plain_baseline_matches_on_random_mdps_with_terminals(seed) -> None:
    rng = np.random.default_rng(seed)
    S, A = 30 + seed, 3 + seed % 3
    term = rng.random(S) < 0.2
    term[0] = True
    mdp = DeterministicMDP(rng.integers(0, S, size=(S, A)), term)
    p0 = rng.random(S)
    _check_agreement(mdp, 2.0 * rng.normal(size=S), 15, p0 / p0.sum())


def test_plain_baseline_matches_on_a_grid(rng) -> None:
    g = FeatureGrid.from_bounds([0, 0], [9, 9], 1.0)
    p0 = np.zeros(g.n_states)
    p0[-1] = 1.0
    r = rng.normal(size=g.n_states)
    _check_agreement(grid_mdp(g), r, 30, p0)  # fixed-length episodes
    _check_agreement(grid_mdp(g, goal_row_terminals(g)), r, 30, p0)  # the goal row ends them


def test_plain_baseline_detects_a_wrong_reward(rng) -> None:
    """The agreement check can fail: another reward gives another visitation."""
    g = FeatureGrid.from_bounds([0, 0], [9, 9], 1.0)
    mdp = grid_mdp(g)
    p0 = np.full(g.n_states, 1.0 / g.n_states)
    r = rng.normal(size=g.n_states)
    back = soft_value_iteration(mdp, r, 20, backend="numpy")
    D = state_visitation(mdp, back, p0, backend="numpy").sum(axis=0)
    _, pi = plain_soft_value_iteration(mdp.nxt, mdp.terminal, 1.1 * r, 20)
    D_other = plain_state_visitation(mdp.nxt, mdp.terminal, pi, p0).sum(axis=0)
    assert not np.allclose(D, D_other, atol=1e-6)
