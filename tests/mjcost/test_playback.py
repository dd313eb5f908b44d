"""Playback grids and interpolation shared by validation and rendering."""

from __future__ import annotations

import numpy as np
import pytest

from mjcost.check.playback import frame_times, interpolate_joints, substep_times
from mjcost.errors import InvalidParameterError


def _waypoints(rng, n: int = 9, d: int = 3) -> tuple[np.ndarray, np.ndarray]:
    return np.linspace(0.2, 2.6, n), rng.uniform(-1, 1, size=(n, d))


@pytest.mark.parametrize("method", ["cubic", "linear"])
def test_interpolation_passes_through_every_waypoint_exactly(rng, method) -> None:
    t, Q = _waypoints(rng)
    query = np.concatenate([t, np.linspace(t[0], t[-1], 101)])
    q = interpolate_joints(t, Q, query, method)
    np.testing.assert_array_equal(q[: len(t)], Q)
    assert q.shape == (len(query), Q.shape[1])


def test_linear_interpolation_is_the_chord_and_holds_the_ends(rng) -> None:
    t, Q = _waypoints(rng)
    mid = 0.5 * (t[3] + t[4])
    q = interpolate_joints(t, Q, [t[0] - 1.0, mid, t[-1] + 1.0], "linear")
    np.testing.assert_allclose(q[1], 0.5 * (Q[3] + Q[4]), atol=1e-15)
    np.testing.assert_array_equal(q[0], Q[0])
    np.testing.assert_array_equal(q[2], Q[-1])


def test_cubic_interpolation_starts_and_ends_at_rest(rng) -> None:
    t, Q = _waypoints(rng)
    h = 1e-6
    q = interpolate_joints(t, Q, [t[0], t[0] + h, t[-1] - h, t[-1]], "cubic")
    np.testing.assert_allclose((q[1] - q[0]) / h, 0.0, atol=1e-4)
    np.testing.assert_allclose((q[3] - q[2]) / h, 0.0, atol=1e-4)
    # and it is smooth in between: the velocity at an interior waypoint is continuous
    k = 4
    left = interpolate_joints(t, Q, [t[k] - h, t[k]], "cubic")
    right = interpolate_joints(t, Q, [t[k], t[k] + h], "cubic")
    np.testing.assert_allclose((left[1] - left[0]) / h, (right[1] - right[0]) / h, rtol=1e-3)


def test_interpolation_rejects_bad_input(rng) -> None:
    t, Q = _waypoints(rng)
    with pytest.raises(InvalidParameterError, match="valid choices: cubic, linear"):
        interpolate_joints(t, Q, t, "quintic")
    with pytest.raises(InvalidParameterError, match=r"one row per waypoint"):
        interpolate_joints(t, Q[:-1], t)
    with pytest.raises(InvalidParameterError, match="increasing"):
        interpolate_joints(t[::-1], Q, t)


def test_substep_grid_contains_the_waypoints_and_respects_the_step() -> None:
    t = np.linspace(0.5, 3.5, 31)  # 0.1 s intervals
    grid, frames, step = substep_times(t, 0.002)
    assert step <= 0.002 and step == pytest.approx(0.1 / 50)
    np.testing.assert_array_equal(grid[frames], t)
    assert len(grid) == 30 * 50 + 1
    np.testing.assert_allclose(np.diff(grid), step, rtol=1e-9)
    _, _, coarse = substep_times(t, 0.03)  # not a divisor: rounds the count up
    assert coarse == pytest.approx(0.1 / 4)
    with pytest.raises(InvalidParameterError, match="evenly spaced"):
        substep_times(np.array([0.0, 0.1, 0.3]), 0.01)


@pytest.mark.parametrize(("duration", "fps", "expected"), [(2.9667, 30, 89), (2.0, 15, 30)])
def test_frame_count_is_duration_times_fps(duration, fps, expected) -> None:
    t = frame_times(np.linspace(1.0, 1.0 + duration, 20), fps)
    assert len(t) == expected == round(duration * fps)
    assert t[0] == 1.0
    np.testing.assert_allclose(np.diff(t), 1.0 / fps)
    with pytest.raises(InvalidParameterError, match="fps"):
        frame_times(np.linspace(0, 1, 5), 0.0)
