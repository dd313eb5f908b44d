"""Robust learning: episode rule, robust vs paper psi, invariance to z and L2, the bootstrap's
seeding and statuses, and levelling (feature space and synthetic recordings, kept small)."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from irl.costmap.learn import LearnConfig, learn_radius
from irl.costmap.radius import bootstrap_radius
from irl.data.level import estimate_up, level_rotation
from irl.data.synth import SynthOptions, synth_recording
from irl.model.grid import FeatureGrid, episode_bins


def _approach(rho: float, rng: np.random.Generator, T: int = 40) -> np.ndarray:
    """(T, 2) features: a hand comes from ~1 m to distance rho of the partner and stops."""
    s = np.linspace(0, 1, T)
    s = s**3 * (10 - 15 * s + 6 * s**2)
    start = np.array([rng.uniform(0.8, 1.0), rng.uniform(0.9, 1.1)])
    end = np.array([0.0, rho + rng.uniform(0.0, 0.004)])
    phi = start + (end - start) * s[:, None]
    phi = np.vstack([phi, np.repeat(phi[-1:], 6, axis=0)])
    return np.abs(phi + rng.normal(0, 0.002, phi.shape) * (phi[:, :1] > 0.05))


def test_episode_ends_at_the_last_entry_into_the_goal_row():
    """Reach the goal, move on to the closest approach, return: the approach is kept."""
    bins = np.array([[4, 9], [2, 8], [0, 7], [0, 6], [1, 3], [2, 2], [1, 4], [0, 6], [0, 6]])
    out = episode_bins(bins)
    np.testing.assert_array_equal(out[:, 1], [9, 8, 7, 6, 3, 2, 4, 6])
    assert out[-1, 0] == 0 and np.all(out[:-1, 0] >= 1)  # one goal entry, the last
    grid = FeatureGrid((0.0, 0.0), (0.05, 0.05), (6, 12))
    seq = grid.episode(
        grid.centers(0)[bins[:, 0]][:, None] * [1, 0]
        + grid.centers(1)[bins[:, 1]][:, None] * [0, 1]
    )
    assert grid.unravel(seq.states)[:, 1].min() == 2  # the closest approach (a first-entry cut: 6)


def test_robust_psi_ignores_a_few_closer_demonstrations_the_paper_does_not(rng):
    feats = [_approach(0.3, rng) for _ in range(19)] + [_approach(0.15, rng)]
    robust = learn_radius(feats, LearnConfig(n_boot=0), rng)
    paper = learn_radius(feats, LearnConfig(n_boot=0, psi="paper"), rng)
    # boundary cell 0.30 (edge 0.275); inside it, the inliers' 10th-percentile closest approach
    assert robust.estimate.centre_m == pytest.approx(0.30)
    assert 0.300 <= robust.radius_m <= 0.302  # they stop at 0.300-0.304 m
    assert robust.estimate.n_below == 1 and robust.estimate.support >= 0.2
    assert paper.radius_m <= 0.2 + 1e-9  # one demonstration of twenty sets it
    assert robust.summary()["boundary_m"] == pytest.approx(0.275)


@pytest.mark.parametrize("change", [{"z": 0.025}, {"z": 0.1}, {"l2": 1.0}, {"l2": 0.01}])
def test_robust_radius_does_not_move_with_z_or_l2(rng, change):
    feats = [_approach(0.3, rng) for _ in range(12)]
    base = learn_radius(feats, LearnConfig(n_boot=0), rng).radius_m
    other = learn_radius(feats, LearnConfig(n_boot=0, **change), rng)
    tol = max(other.config.z, 0.05) / 2 + 1e-9  # each answer is a cell centre
    assert abs(other.radius_m - base) <= tol and abs(other.radius_m - 0.3) <= tol


def _mean_radius(xs):
    return float(np.mean(xs)), "NLL_TOL"


def test_bootstrap_streams_do_not_depend_on_workers_or_chunks():
    data = list(np.linspace(0.0, 1.0, 15))
    serial = bootstrap_radius(data, _mean_radius, np.random.default_rng(3), n_boot=24)
    with ThreadPoolExecutor(3) as ex:
        parallel = bootstrap_radius(
            data, _mean_radius, np.random.default_rng(3), n_boot=24, executor=ex, chunks=5
        )
    np.testing.assert_array_equal(serial.samples, parallel.samples)
    assert serial.statuses == {"NLL_TOL": 24}


def test_bootstrap_refits_converge_and_report_statuses(rng):
    feats = [_approach(0.25, rng) for _ in range(10)]
    res = learn_radius(feats, LearnConfig(n_boot=6), rng)
    st = res.summary()["bootstrap_statuses"]
    assert sum(st.values()) == 6 and set(st) <= {"NLL_TOL", "GRADIENT_TOL"}
    assert res.summary()["cell_m"] == 0.05 and res.fit.status.converged


def test_grid_is_bounded_by_a_quantile_not_the_largest_outlier(rng):
    feats = [_approach(0.3, rng) for _ in range(10)]
    feats[0] = feats[0].copy()
    feats[0][3, 1] = 6.0  # one frame metres away (a teleporting body)
    res = learn_radius(feats, LearnConfig(n_boot=0), rng)
    assert res.grid.shape[1] < 30 and res.radius_m == pytest.approx(0.3, abs=0.003)


def test_level_recovers_a_known_tilt():
    opts = SynthOptions(tilt_deg=(20.0, 20.0))
    rec = synth_recording(0.3, np.random.default_rng(4), p_spurious=0.0, options=opts)
    level = estimate_up(rec)
    true_up = rec.extra["synth_tilt"] @ [0.0, 1.0, 0.0]
    err = np.degrees(np.arccos(np.clip(level.up @ true_up, -1, 1)))
    assert err < 2.0 and 17.0 < level.tilt_deg < 23.0
    R = level_rotation(level.up)
    np.testing.assert_allclose(R @ level.up, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
