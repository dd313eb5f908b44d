"""ME-IRL core: invariants of the passes, agreement with a dense reference, gradients, recovery."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from irl.errors import DemonstrationError, InvalidParameterError
from irl.model.dense import dense_soft_value_iteration, dense_state_visitation, dense_transitions
from irl.model.grid import FeatureGrid, StateActionSequence
from irl.model.maxent import MaxEntIRL, build_problem, nll_and_gradient
from irl.model.mdp import DeterministicMDP, goal_row_terminals, grid_mdp
from irl.model.passes import policy, sample_trajectories, soft_value_iteration, state_visitation
from irl.status import Status


def _random_mdp(rng, S=25, A=5, p_term=0.2) -> DeterministicMDP:
    nxt = rng.integers(0, S, size=(S, A))
    term = rng.random(S) < p_term
    term[0] = True
    return DeterministicMDP(nxt, term)


def _p0(rng, S):
    p = rng.random(S)
    return p / p.sum()


def test_policy_rows_sum_to_one(rng) -> None:
    g = FeatureGrid.from_bounds([0, 0], [0.5, 0.5], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    back = soft_value_iteration(mdp, rng.normal(size=g.n_states), 30)
    for t in (0, 10, 28):
        pi = policy(mdp, back, t)
        live = ~mdp.terminal & np.isfinite(back.V[t])
        assert np.allclose(pi[live].sum(axis=1), 1.0, atol=1e-12)
        assert np.all(pi[mdp.terminal] == 0)


def test_visitation_sums_to_the_horizon_without_terminals(rng) -> None:
    g = FeatureGrid.from_bounds([0, 0], [0.45, 0.45], 0.05)
    mdp = grid_mdp(g)
    H = 40
    back = soft_value_iteration(mdp, 3 * rng.normal(size=g.n_states), H)
    D = state_visitation(mdp, back, _p0(rng, g.n_states))
    assert D.shape == (H, g.n_states)
    assert np.allclose(D.sum(axis=1), 1.0)
    assert D.sum() == pytest.approx(H, abs=1e-9)


def test_terminal_mass_is_absorbed_once(rng) -> None:
    g = FeatureGrid.from_bounds([0, 0], [0.5, 0.5], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    back = soft_value_iteration(mdp, rng.normal(size=g.n_states), 30)
    p0 = np.zeros(g.n_states)
    p0[-1] = 1.0
    D = state_visitation(mdp, back, p0)
    assert D[:, mdp.terminal].sum() == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("seed", range(6))
def test_sparse_path_equals_dense_reference_on_random_mdps(seed) -> None:
    rng = np.random.default_rng(seed)
    mdp = _random_mdp(rng, S=20 + seed, A=3 + seed % 3)
    r = 2.0 * rng.normal(size=mdp.n_states)
    H = 15
    p0 = _p0(rng, mdp.n_states)
    back = soft_value_iteration(mdp, r, H)
    D = state_visitation(mdp, back, p0)
    T = dense_transitions(mdp)
    V_ref, pi_ref = dense_soft_value_iteration(T, mdp.terminal, r, H)
    D_ref = dense_state_visitation(T, mdp.terminal, pi_ref, p0)
    assert np.array_equal(np.isfinite(back.V), np.isfinite(V_ref))
    fin = np.isfinite(V_ref)
    assert np.allclose(back.V[fin], V_ref[fin], atol=1e-10)
    assert np.allclose(D, D_ref, atol=1e-12)
    for t in (0, H // 2, H - 2):
        live = np.isfinite(back.V[t])
        assert np.allclose(policy(mdp, back, t)[live], pi_ref[t][live], atol=1e-12)


def test_no_overflow_for_large_rewards(rng) -> None:
    """|r| >= 50 over a long horizon spans thousands of nats; results stay finite and exact."""
    g = FeatureGrid.from_bounds([0, 0], [0.6, 0.6], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    r = 80.0 * rng.choice([-1.0, 1.0], size=g.n_states) + rng.normal(size=g.n_states)
    H = 60
    p0 = np.zeros(g.n_states)
    p0[-1] = 1.0
    back = soft_value_iteration(mdp, r, H)
    assert sum(len(f) for f in back.fallback) > 0, "the test should exercise the exact path"
    D = state_visitation(mdp, back, p0)
    T = dense_transitions(mdp)
    V_ref, pi_ref = dense_soft_value_iteration(T, mdp.terminal, r, H)
    D_ref = dense_state_visitation(T, mdp.terminal, pi_ref, p0)
    assert np.all(np.isfinite(D))
    fin = np.isfinite(V_ref)
    assert np.allclose(back.V[fin], V_ref[fin], rtol=1e-12, atol=1e-9)
    assert np.allclose(D, D_ref, atol=1e-9)
    assert D[:, mdp.terminal].sum() == pytest.approx(1.0, abs=1e-9)


def _demo_problem(rng, l2=0.1):
    g = FeatureGrid.from_bounds([0, 0], [0.4, 0.4], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    true_r = rng.normal(size=g.n_states) - 1.0
    back = soft_value_iteration(mdp, true_r, 25)
    p0 = np.zeros(g.n_states)
    p0[g.ravel([[8, 8], [8, 3], [6, 0]])] = 1 / 3
    demos = sample_trajectories(mdp, back, p0, 40, rng)
    return mdp, demos, build_problem(mdp, demos, l2=l2)


def test_gradient_matches_finite_differences(rng) -> None:
    mdp, demos, problem = _demo_problem(rng)
    theta = 0.5 * rng.normal(size=problem.n_params)
    f, g = nll_and_gradient(problem, theta)
    eps = 1e-6
    for i in rng.choice(problem.n_params, size=12, replace=False):
        e = np.zeros_like(theta)
        e[i] = eps
        fd = (nll_and_gradient(problem, theta + e)[0] - nll_and_gradient(problem, theta - e)[0]) / (
            2 * eps
        )
        assert g[i] == pytest.approx(fd, rel=1e-5, abs=1e-7)


def test_gradient_with_linear_features_matches_finite_differences(rng) -> None:
    g = FeatureGrid.from_bounds([0, 0], [0.4, 0.4], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    F = rng.normal(size=(g.n_states, 4))
    back = soft_value_iteration(mdp, F @ np.array([1.0, -0.5, 0.2, -1.0]), 25)
    p0 = np.full(g.n_states, 1 / g.n_states)
    demos = sample_trajectories(mdp, back, p0, 30, rng)
    problem = build_problem(mdp, demos, features=F)
    theta = rng.normal(size=4)
    f, grad = nll_and_gradient(problem, theta)
    eps = 1e-6
    fd = [
        (
            nll_and_gradient(problem, theta + eps * e)[0]
            - nll_and_gradient(problem, theta - eps * e)[0]
        )
        / (2 * eps)
        for e in np.eye(4)
    ]
    assert np.allclose(grad, fd, rtol=1e-5, atol=1e-7)


def test_planted_linear_reward_is_recovered(rng) -> None:
    """With two features and many demonstrations the MLE lands near the planted weights."""
    g = FeatureGrid.from_bounds([0, 0], [0.6, 0.6], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    phi = g.unravel(np.arange(g.n_states)) * 0.05
    F = np.column_stack([np.ones(g.n_states), phi[:, 0], (phi[:, 1] < 0.25).astype(float)])
    w_true = np.array([-1.0, -3.0, -2.0])
    H = 40
    back = soft_value_iteration(mdp, F @ w_true, H)
    p0 = np.zeros(g.n_states)
    p0[g.ravel([[12, 12], [12, 6], [10, 9]])] = [0.5, 0.25, 0.25]
    demos = sample_trajectories(mdp, back, p0, 3000, rng)
    fit = MaxEntIRL(mdp, features=F, l2=0.0).fit(demos, horizon=H)
    assert fit.status.converged
    assert np.abs(fit.theta - w_true).max() < 0.25


def test_planted_tabular_reward_is_recovered_on_a_grid(rng) -> None:
    """Identity features (the paper's map): learned reward correlates with the planted one."""
    g = FeatureGrid.from_bounds([0, 0], [0.5, 0.5], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    phi = g.unravel(np.arange(g.n_states)) * 0.05
    R = -0.5 - 2.0 * phi[:, 0] - 3.0 * (phi[:, 1] < 0.2)
    H = 30
    back = soft_value_iteration(mdp, R, H)
    p0 = np.where((phi[:, 0] >= 0.35) & (phi[:, 1] >= 0.25), 1.0, 0.0)
    demos = sample_trajectories(mdp, back, p0 / p0.sum(), 2000, rng)
    fit = MaxEntIRL(mdp, l2=1e-3).fit(demos, horizon=H)
    visited = (fit.problem.empirical > 0) & ~mdp.terminal
    assert np.corrcoef(fit.reward[visited], R[visited])[0, 1] > 0.85


@pytest.mark.parametrize("method", ["lbfgs", "adam", "eg"])
def test_optimizers_reduce_the_nll_and_log_every_iteration(rng, method) -> None:
    mdp, demos, problem = _demo_problem(rng)
    x0 = np.ones(problem.n_params) if method == "eg" else np.zeros(problem.n_params)
    f0 = nll_and_gradient(problem, x0)[0]
    fit = MaxEntIRL(mdp, l2=0.1, optimizer=method, max_iter=60, lr=0.1).fit(demos)
    assert fit.nll < f0 - 1.0
    assert len(fit.optimization.log) == fit.iterations >= 1
    assert [e.iteration for e in fit.optimization.log] == list(range(1, fit.iterations + 1))
    assert isinstance(fit.status, Status)


def test_max_iter_is_a_status_not_an_exception(rng) -> None:
    mdp, demos, _ = _demo_problem(rng)
    fit = MaxEntIRL(mdp, optimizer="adam", max_iter=3).fit(demos)
    assert fit.status is Status.MAX_ITER and fit.iterations == 3


def test_same_inputs_give_the_same_fit(rng) -> None:
    mdp, demos, _ = _demo_problem(rng)
    a = MaxEntIRL(mdp).fit(demos, rng=np.random.default_rng(5), init_scale=0.1)
    b = MaxEntIRL(mdp).fit(demos, rng=np.random.default_rng(5), init_scale=0.1)
    assert np.array_equal(a.theta, b.theta)


def test_bad_inputs_raise_clear_errors(rng) -> None:
    g = FeatureGrid.from_bounds([0, 0], [0.3, 0.3], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    with pytest.raises(DemonstrationError, match="no demonstrations"):
        build_problem(mdp, [])
    never_done = StateActionSequence(np.array([g.ravel([3, 3]), g.ravel([3, 3])]), np.array([4]))
    with pytest.raises(DemonstrationError, match="never enters a terminal"):
        build_problem(mdp, [never_done])
    illegal = StateActionSequence(np.array([g.ravel([3, 3]), g.ravel([0, 0])]), np.array([0]))
    with pytest.raises(DemonstrationError, match="step 0"):
        build_problem(mdp, [illegal])
    ok = StateActionSequence(np.array([g.ravel([1, 1]), g.ravel([0, 1])]), np.array([1]))
    with pytest.raises(DemonstrationError, match="raise the horizon"):
        build_problem(mdp, [ok], horizon=1)
    with pytest.raises(InvalidParameterError, match="reward must be finite"):
        soft_value_iteration(mdp, np.full(g.n_states, np.nan), 5)
    with pytest.raises(InvalidParameterError, match="valid choices: lbfgs, adam, eg"):
        MaxEntIRL(mdp, optimizer="sgd").fit([ok])
    with pytest.raises(InvalidParameterError, match="horizon must be >= 1"):
        soft_value_iteration(mdp, np.zeros(g.n_states), 0)


@pytest.mark.parametrize("scale", [0.5, 5.0, 20.0])
def test_scaled_recursion_equals_the_log_space_one(rng, scale) -> None:
    """The fast exp-space pass and the exact log-space pass agree wherever both are valid."""
    g = FeatureGrid.from_bounds([0, 0], [0.6, 0.6], 0.05)
    for terminal in (None, goal_row_terminals(g)):
        mdp = grid_mdp(g, terminal)
        r = scale * rng.normal(size=g.n_states)
        fast = soft_value_iteration(mdp, r, 40)
        exact = soft_value_iteration(mdp, r, 40, exact=True)
        assert exact.exact_V is not None
        fin = np.isfinite(exact.V)
        assert np.array_equal(np.isfinite(fast.V), fin)
        assert np.allclose(fast.V[fin], exact.V[fin], rtol=1e-12, atol=1e-9)
        p0 = np.full(g.n_states, 1 / g.n_states)
        assert np.allclose(
            state_visitation(mdp, fast, p0), state_visitation(mdp, exact, p0), atol=1e-10
        )


@pytest.mark.parametrize("terminal", [False, True])
def test_numba_kernels_equal_the_numpy_reference(rng, terminal) -> None:
    """The compiled passes compute the same numbers as the tested numpy path."""
    from irl.model import _kernels

    assert _kernels.AVAILABLE, "numba is a declared dependency and must be importable"
    g = FeatureGrid.from_bounds([0, 0], [0.7, 0.5], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g) if terminal else None)
    r = 3.0 * rng.normal(size=g.n_states)
    p0 = np.zeros(g.n_states)
    p0[[-1, -5, -20]] = [0.5, 0.3, 0.2]
    a = soft_value_iteration(mdp, r, 45, backend="numba")
    b = soft_value_iteration(mdp, r, 45, backend="numpy")
    assert np.allclose(a.W, b.W, rtol=1e-13, atol=0) and np.allclose(a.shift, b.shift, rtol=1e-14)
    Da = state_visitation(mdp, a, p0, backend="numba")
    Db = state_visitation(mdp, b, p0, backend="numpy")
    assert np.allclose(Da, Db, rtol=1e-12, atol=1e-15)


def test_numba_kernel_hands_underflow_to_the_exact_path(rng) -> None:
    g = FeatureGrid.from_bounds([0, 0], [0.6, 0.6], 0.05)
    mdp = grid_mdp(g, goal_row_terminals(g))
    r = 80.0 * rng.choice([-1.0, 1.0], size=g.n_states)
    a = soft_value_iteration(mdp, r, 60, backend="numba")
    b = soft_value_iteration(mdp, r, 60, exact=True)
    assert a.exact_V is not None
    fin = np.isfinite(b.V)
    assert np.allclose(a.V[fin], b.V[fin], rtol=1e-12)


def test_lbfgs_memory_warm_starts_a_resampled_refit(rng) -> None:
    mdp, demos, _ = _demo_problem(rng)
    learner = MaxEntIRL(mdp, l2=0.1, max_iter=300, ftol=1e-9)
    full = learner.fit(demos)
    assert full.status.converged and full.optimization.memory is not None
    sample = [demos[i] for i in rng.integers(0, len(demos), len(demos))]
    cold = learner.fit(sample, theta0=full.theta)
    warm = learner.fit(sample, theta0=full.theta, memory=full.optimization.memory)
    assert warm.status.converged and warm.nll == pytest.approx(cold.nll, abs=1e-6)
    assert warm.optimization.evaluations <= cold.optimization.evaluations
    with pytest.raises(InvalidParameterError, match="memory"):
        bad = dataclasses.replace(full.optimization.memory, s=full.optimization.memory.s[:, :2])
        learner.fit(sample, memory=bad)


def test_the_passes_are_still_importable_from_maxent() -> None:
    """The passes moved to irl.model.passes; the old import path names the same objects."""
    from irl.model import maxent, passes

    for name in passes.__all__:
        assert getattr(maxent, name) is getattr(passes, name)
