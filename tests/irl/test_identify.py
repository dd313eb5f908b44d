"""Identified or not (issue 23): a part is a costmap only when the demonstrations avoid it."""

from __future__ import annotations

import numpy as np

from irl.costmap.identify import AVOID_MARGIN_M, counterfactual_closest, identify_part


def _demo(rng: np.random.Generator, bend: float):
    """A hand moving from (0, 0, 0) to (1, 0, 0) past a part at (0.5, 0.2, 0), bent away from
    it by ``bend`` metres at mid-way; the goal part sits 0.15 m beyond the goal."""
    s = np.linspace(0.0, 1.0, 60)
    r = np.stack([s, -bend * np.sin(np.pi * s), np.zeros_like(s)], axis=1)
    r += rng.normal(0.0, 0.002, r.shape)
    part = np.tile([0.5, 0.2, 0.0], (s.size, 1))
    goal = r[-1].copy()
    return r, part, goal, goal + np.array([0.15, 0.0, 0.0])


def test_the_counterfactual_is_the_straight_path_walked_with_the_demos_progress() -> None:
    r, part, goal, goal_part = _demo(np.random.default_rng(0), 0.15)
    d, d_cf = counterfactual_closest(r, part, goal, goal)
    assert d > 0.3 and abs(d_cf - 0.2) < 0.01  # the straight line passes 0.2 m from the part


def test_avoided_parts_are_identified_and_ignored_ones_are_not() -> None:
    rng = np.random.default_rng(1)
    bent = [_demo(rng, 0.15) for _ in range(8)]
    straight = [_demo(rng, 0.0) for _ in range(8)]
    yes = identify_part(bent, goal_part=False, n_below=3)  # avoidance, not respect, decides
    assert yes.identified and yes.n_avoiding == 8 and yes.median_gain_m > AVOID_MARGIN_M
    no = identify_part(straight, goal_part=False, n_below=3)
    assert not no.identified and no.n_avoiding == 0 and "not avoided" in no.reason
    # the goal part is identified by the goal; nothing is without a boundary
    assert identify_part(straight, goal_part=True).identified
    assert not identify_part(bent, goal_part=False, has_boundary=False).identified


def test_one_demonstration_identifies_only_the_goal_part() -> None:
    """A single recording respects every boundary drawn at its own closest approach."""
    one = [_demo(np.random.default_rng(2), 0.0)]
    ident = identify_part(one, goal_part=False, n_below=0)
    assert not ident.identified and "cannot show a respected boundary" in ident.reason
    assert identify_part(one, goal_part=True, n_below=0).identified
    assert ident.to_dict()["demos_compared"] == 1
