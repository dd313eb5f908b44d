"""The learned radial profile: monotone knots read off a reward, evaluated smoothly."""

from __future__ import annotations

import numpy as np
import pytest

from irl.costmap.profile import RadialProfile, learn_profile
from irl.errors import InvalidParameterError
from irl.model.grid import FeatureGrid


def _grid() -> FeatureGrid:
    return FeatureGrid.from_bounds([0.0, 0.0], [1.0, 1.0], 0.05)


def test_profile_is_monotone_zero_outside_and_round_trips() -> None:
    p = RadialProfile(np.array([-0.15, -0.1, -0.05, 0.0]), np.array([0.2, 0.12, 0.05, 0.0]))
    d = np.linspace(-0.5, 0.3, 801)
    c, dc = p(d)
    assert np.all(np.diff(c) <= 1e-12) and np.all(dc <= 0) and np.all(c >= 0)
    assert np.all(c[d >= 0] == 0) and p.band == 0.0
    assert np.allclose(p(p.distance_m)[0], p.cost)  # through the knots
    inner = d < -0.15
    assert np.allclose(dc[inner], -p.inner_slope) and p.inner_slope == pytest.approx(0.2 / 0.15)
    # dc is the derivative of c (central differences away from the knots)
    h = 1e-6
    x = np.array([-0.3, -0.12, -0.07, -0.02])
    fd = (p(x + h)[0] - p(x - h)[0]) / (2 * h)
    assert np.allclose(fd, p(x)[1], atol=1e-5)
    q = RadialProfile.from_dict(p.to_dict())
    assert np.allclose(q.distance_m, p.distance_m) and np.allclose(q.cost, p.cost)
    with pytest.raises(InvalidParameterError, match="non-increasing"):
        RadialProfile(np.array([-0.1, 0.0]), np.array([0.0, 0.1]))
    with pytest.raises(InvalidParameterError, match="'distance_m' and 'cost'"):
        RadialProfile.from_dict({"cost": [1, 0]})


def test_learn_profile_reads_the_reward_drop_around_the_radius() -> None:
    g = _grid()
    phi1 = g.centers(1)
    psi = 0.4
    # planted: flat outside up to 0.55, then falling (the goal term); a ramp of 30/m inside
    col = np.where(phi1 >= psi, -np.maximum(phi1 - 0.55, 0) * 5, -(psi - phi1) * 30 - 1.0)
    R = np.tile(col, (g.shape[0], 1))
    rows = np.zeros(g.shape[0], bool)
    rows[3:8] = True
    p = learn_profile(R, g, rows, psi)
    # knots from 3 cells inside to the highest outer reward (here the boundary cell itself)
    assert np.allclose(p.distance_m, [-0.15, -0.1, -0.05, 0.0])
    # normalised by the boundary slope g = (R(psi) - R(psi - z)) / z = (1 + 1.5) / 0.05 = 50 / m
    want = np.array([1 + 4.5, 1 + 3.0, 1 + 1.5, 0]) / 50.0
    assert np.allclose(p.cost, want)
    # a reward that climbs again deeper inside (unvisited cells) is made monotone
    R2 = R.copy()
    R2[:, phi1 < 0.25] = 0.0
    p2 = learn_profile(R2, g, rows, psi)
    assert np.all(np.diff(p2.cost) <= 0)
    with pytest.raises(InvalidParameterError, match="visited"):
        learn_profile(R, g, np.zeros(g.shape[0], bool), psi)
