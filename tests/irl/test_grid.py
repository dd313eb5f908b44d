"""Feature grid: rounding to bins, rasterization into legal moves, input validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irl.errors import DemonstrationError, InvalidParameterError
from irl.model.grid import FeatureGrid, neighbour_offsets, rasterize
from irl.model.mdp import grid_mdp


def test_round_z_matches_the_paper() -> None:
    """ROUND_z: 0.124 -> bin 2 (0.10 m), 0.126 -> bin 3 (0.15 m) at z = 0.05."""
    g = FeatureGrid.from_bounds([0, 0], [1.0, 1.0], 0.05)
    assert g.shape == (21, 21)
    assert g.to_bins([[0.124, 0.126]]).tolist() == [[2, 3]]
    assert np.allclose(g.centers(1)[[2, 3]], [0.10, 0.15])


def test_neighbour_offsets_include_stay() -> None:
    off = neighbour_offsets(2)
    assert off.shape == (9, 2)
    assert off[4].tolist() == [0, 0]
    assert len({tuple(o) for o in off}) == 9
    assert len(neighbour_offsets(3)) == 27


def test_grid_mdp_clips_at_walls() -> None:
    g = FeatureGrid.from_bounds([0, 0], [0.2, 0.2], 0.1)  # 3x3
    mdp = grid_mdp(g)
    corner = g.ravel([0, 0])
    # From the corner, moving down/left stays in the corner: 4 of 9 actions lead there.
    assert np.sum(mdp.nxt[corner] == corner) == 4
    assert mdp.successor_matrix[corner, corner] == 4
    assert mdp.successor_matrix.sum() == 9 * 9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 2.0), st.floats(0.0, 2.0)), min_size=1, max_size=30))
def test_rasterized_sequences_use_only_legal_actions(points) -> None:
    """Any continuous trajectory, however jumpy, becomes a chain of neighbour moves."""
    g = FeatureGrid.from_bounds([0, 0], [2.0, 2.0], 0.05)
    mdp = grid_mdp(g)
    phi = np.array(points)
    seq = g.sequence(phi)
    mdp.check_sequence(seq)  # raises on any illegal step
    assert seq.states[0] == g.ravel(g.to_bins(phi[0]))
    assert seq.states[-1] == g.ravel(g.to_bins(phi[-1]))
    # Every original frame's cell appears in order along the rasterized path.
    cells = g.ravel(g.to_bins(phi))
    pos = 0
    for c in cells:
        hits = np.flatnonzero(seq.states[pos:] == c)
        assert len(hits), "an observed cell is missing from the rasterized path"
        pos += int(hits[0])


def test_rasterize_inserts_the_straight_line() -> None:
    path = rasterize(np.array([[0, 0], [4, 2]]))
    assert path.tolist() == [[0, 0], [1, 0], [2, 1], [3, 1], [4, 2]] or path.tolist() == [
        [0, 0],
        [1, 1],
        [2, 1],
        [3, 2],
        [4, 2],
    ]
    assert np.abs(np.diff(path, axis=0)).max() == 1


def test_repeated_frames_become_stay_actions() -> None:
    g = FeatureGrid.from_bounds([0, 0], [1, 1], 0.1)
    seq = g.sequence(np.array([[0.5, 0.5], [0.51, 0.52], [0.6, 0.5]]))
    assert seq.actions.tolist() == [4, 7]  # stay, then +1 along phi0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"lower": [0, 0], "upper": [1, 1], "z": 0.0}, "z must be > 0"),
        ({"lower": [0, 0], "upper": [1, 1], "z": -0.05}, "z must be > 0"),
        ({"lower": [0, 0], "upper": [1, np.nan], "z": 0.05}, "bounds must be finite"),
        ({"lower": [0, 0], "upper": [1, -1], "z": 0.05}, "upper >= lower"),
    ],
)
def test_bad_grid_parameters(kwargs, match) -> None:
    with pytest.raises(InvalidParameterError, match=match):
        FeatureGrid.from_bounds(**kwargs)


def test_bad_demonstrations_raise_clear_errors() -> None:
    g = FeatureGrid.from_bounds([0, 0], [1, 1], 0.05)
    with pytest.raises(DemonstrationError, match="outside the grid"):
        g.sequence(np.array([[0.5, 0.5], [0.5, 1.3]]))
    with pytest.raises(DemonstrationError, match="NaN"):
        g.sequence(np.array([[0.5, np.nan]]))
    with pytest.raises(DemonstrationError, match="non-empty"):
        g.sequence(np.zeros((0, 2)))
    with pytest.raises(DemonstrationError, match="no demonstrations"):
        FeatureGrid.covering([], 0.05)


def test_covering_grid_holds_all_data_with_margin() -> None:
    data = [np.array([[0.0, 0.3], [0.7, 1.21]]), np.array([[0.2, 0.9]])]
    g = FeatureGrid.covering(data, 0.05, margin_cells=2)
    top = g.to_bins([[0.7, 1.21]])[0]
    assert (top + 2 == np.array(g.shape) - 1).all()
    for d in data:
        g.to_bins(d)  # no error
