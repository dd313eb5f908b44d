"""Radius learning from feature-space demonstrations (no mocap parsing involved)."""

from __future__ import annotations

import numpy as np
import pytest

from irl.costmap.learn import LearnConfig, learn_radius
from irl.errors import DemonstrationError, InvalidParameterError


def _approach(rho: float, rng: np.random.Generator) -> np.ndarray:
    """(T, 2) features of a hand that approaches another hand and stops at distance rho."""
    T = int(rng.integers(50, 110))
    h0 = rng.normal(0, 0.05, 3)
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    start = h0 + d * rng.uniform(0.9, 1.4)
    e = d + rng.normal(0, 0.3, 3)
    end = h0 + e / np.linalg.norm(e) * rho
    s = np.linspace(0, 1, T)
    s = np.concatenate([10 * s**3 - 15 * s**4 + 6 * s**5, np.ones(int(rng.integers(5, 20)))])
    r = start + (end - start) * s[:, None]
    h = h0 + 0.01 * np.sin(np.arange(len(s))[:, None] * 0.1 + rng.uniform(0, 6, 3))
    v = r - h
    n = np.linalg.norm(v, axis=1, keepdims=True)
    r = np.where(n < rho, h + v / n * rho, r) + rng.normal(0, 0.003, r.shape)
    return np.column_stack([np.linalg.norm(r - r[-1], axis=1), np.linalg.norm(r - h, axis=1)])


@pytest.mark.parametrize("rho", [0.2, 0.35, 0.5])
def test_radius_is_recovered_within_one_cell(rng, rho) -> None:
    feats = [_approach(rho, rng) for _ in range(40)]
    res = learn_radius(feats, LearnConfig(n_boot=8), rng)
    assert abs(res.radius_m - rho) <= res.config.z + 1e-9
    lo, hi = res.ci_m
    assert lo <= res.radius_m <= hi
    assert hi - lo <= 2 * res.config.z + 1e-9
    assert res.summary()["n_demos"] == 40


def test_demonstration_must_end_at_its_goal(rng) -> None:
    f = _approach(0.3, rng)
    with pytest.raises(DemonstrationError, match="demonstration 1 ends"):
        learn_radius([f, f[:-30]], LearnConfig(n_boot=0), rng)


def test_bad_configuration_names_the_parameter() -> None:
    with pytest.raises(InvalidParameterError, match="z must be a number > 0"):
        LearnConfig(z=0)
    with pytest.raises(InvalidParameterError, match="valid choices: lbfgs, adam, eg"):
        LearnConfig(optimizer="newton")
    with pytest.raises(DemonstrationError, match="at least one"):
        learn_radius([], LearnConfig(), np.random.default_rng(0))


def test_no_interval_below_the_minimum_and_a_widened_one_above(rng) -> None:
    """Issue 23: a bootstrap of one demonstration gave [0.296, 0.296]."""
    config = LearnConfig(n_boot=8)
    one = learn_radius([_approach(0.3, rng)], config, rng)
    s = one.summary()
    assert s["ci95_m"] is None and s["ci95_bootstrap_m"] is None
    assert s["ci95_reason"] == "1 demonstration: a bootstrap interval needs at least 5"
    assert one.ci_label == "n/a (1 demonstration)" and one.bootstrap is None
    few = learn_radius([_approach(0.3, rng) for _ in range(config.min_ci_demos - 1)], config, rng)
    assert few.summary()["ci95_m"] is None and few.ci_label == "n/a (4 demonstrations)"
    many = learn_radius([_approach(0.3, rng) for _ in range(config.min_ci_demos)], config, rng)
    lo, hi = many.ci_m
    blo, bhi = many.ci_bootstrap_m
    half = config.z / 2
    assert lo == pytest.approx(max(blo - half, 0.0)) and hi == pytest.approx(bhi + half)
    assert many.summary()["ci95_m"] == [pytest.approx(lo), pytest.approx(hi)]
    assert many.summary()["ci95_reason"] is None and many.ci_label.startswith("[")
    assert learn_radius([_approach(0.3, rng)] * 6, LearnConfig(n_boot=0), rng).ci_label == "-"
