"""A bounded k-dimensional grid over feature space, and rasterization of feature trajectories.

States are integer bin tuples: feature value ``phi`` falls in bin ``floor((phi - lower) / z + 1/2)``
(the paper's ``ROUND_z``), so bin ``j`` is centred on ``lower + j * z``. No float comparison is
ever used to relate states; everything downstream works on integer bins or their flat index.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from irl.errors import DemonstrationError, InvalidParameterError
from irl.ranges import MAX_GRID_STATES

__all__ = [
    "MARGIN_CELLS",
    "FeatureGrid",
    "neighbour_offsets",
    "rasterize",
    "StateActionSequence",
    "episode_bins",
]

#: Empty cells added beyond the data on each upper bound (room for the learned boundary).
MARGIN_CELLS = 2


def neighbour_offsets(k: int) -> np.ndarray:
    """(3**k, k) int offsets to every neighbouring cell, "stay" included, in lexicographic order.

    The stay action ``(0, ..., 0)`` has index ``(3**k - 1) // 2``; offset ``o`` has index
    ``sum((o_i + 1) * 3**(k - 1 - i))``.
    """
    if k < 1:
        raise InvalidParameterError(f"the grid needs at least one feature, got k={k}")
    return np.array(list(itertools.product((-1, 0, 1), repeat=k)), dtype=np.int64)


@dataclasses.dataclass(frozen=True)
class StateActionSequence:
    """A legal path through the grid: ``states[t + 1]`` is ``states[t]`` moved by ``actions[t]``.

    Attributes:
        states: (T,) int flat state indices.
        actions: (T - 1,) int indices into :func:`neighbour_offsets`.
        feature_min: (k,) [m] smallest value of each feature over all continuous frames the
            sequence was made from (:meth:`FeatureGrid.sequence`, :meth:`FeatureGrid.episode`);
            None when it was not made from continuous features. The grid rounds it to a cell;
            :mod:`irl.costmap.radius` uses it to place the boundary inside its cell.
    """

    states: np.ndarray
    actions: np.ndarray
    feature_min: np.ndarray | None = dataclasses.field(default=None, compare=False)

    def __post_init__(self) -> None:
        if self.states.ndim != 1 or len(self.states) == 0:
            raise DemonstrationError("a state sequence needs at least one state")
        if self.actions.shape != (len(self.states) - 1,):
            raise DemonstrationError(
                "expected one fewer actions than states: "
                f"{self.actions.shape[0]} != {len(self.states)} - 1"
            )

    def __len__(self) -> int:
        return len(self.states)


@dataclasses.dataclass(frozen=True)
class FeatureGrid:
    """A bounded grid over k features with per-feature origin and discretization.

    Attributes:
        lower: (k,) [m] feature value at the centre of bin 0 of each axis.
        z: (k,) [m] bin width of each axis.
        shape: (k,) number of bins along each axis.
    """

    lower: tuple[float, ...]
    z: tuple[float, ...]
    shape: tuple[int, ...]

    def __post_init__(self) -> None:
        k = len(self.shape)
        if k < 1 or len(self.lower) != k or len(self.z) != k:
            raise InvalidParameterError(
                f"lower, z and shape must all have k >= 1 entries, got {self.lower}, {self.z}, "
                f"{self.shape}"
            )
        for i, zi in enumerate(self.z):
            if not (np.isfinite(zi) and zi > 0):
                raise InvalidParameterError(
                    f"discretization z[{i}] must be a positive number of metres, got {zi}"
                )
        for i, lo in enumerate(self.lower):
            if not np.isfinite(lo):
                raise InvalidParameterError(f"lower[{i}] must be finite, got {lo}")
        for i, n in enumerate(self.shape):
            if int(n) != n or n < 1:
                raise InvalidParameterError(f"shape[{i}] must be a positive integer, got {n}")
        n_states = int(np.prod([int(n) for n in self.shape], dtype=object))
        if n_states > MAX_GRID_STATES:
            raise InvalidParameterError(
                f"the feature grid would have {n_states} states (shape {tuple(self.shape)}); "
                f"valid: up to {MAX_GRID_STATES} (memory): use a coarser z, or check the "
                "recordings for people metres apart"
            )

    @classmethod
    def from_bounds(
        cls,
        lower: Sequence[float],
        upper: Sequence[float],
        z: float | Sequence[float],
    ) -> FeatureGrid:
        """Grid whose bin centres run from ``lower`` to at least ``upper`` in steps of ``z``.

        Args:
            lower: (k,) [m] centre of the first bin of each axis.
            upper: (k,) [m] largest feature value that must fall inside the grid.
            z: [m] bin width, one for all axes or one per axis.
        """
        lo = np.asarray(lower, dtype=float)
        hi = np.asarray(upper, dtype=float)
        zz = np.broadcast_to(np.asarray(z, dtype=float), lo.shape)
        if lo.shape != hi.shape or lo.ndim != 1:
            raise InvalidParameterError(
                f"lower and upper must be 1-D of equal length, got {lo.shape} and {hi.shape}"
            )
        if np.any(~np.isfinite(zz)) or np.any(zz <= 0):
            raise InvalidParameterError(f"discretization z must be > 0 metres, got {z}")
        if np.any(~np.isfinite(lo)) or np.any(~np.isfinite(hi)) or np.any(hi < lo):
            raise InvalidParameterError(
                f"bounds must be finite with upper >= lower, got lower={lo}, upper={hi}"
            )
        n = np.floor((hi - lo) / zz + 0.5).astype(np.int64) + 1
        return cls(tuple(lo.tolist()), tuple(zz.tolist()), tuple(int(v) for v in n))

    @classmethod
    def covering(
        cls,
        features: Sequence[npt.ArrayLike],
        z: float | Sequence[float],
        *,
        lower: float | Sequence[float] = 0.0,
        margin_cells: int = MARGIN_CELLS,
        quantile: float | None = None,
    ) -> FeatureGrid:
        """Smallest grid from ``lower`` that holds every feature trajectory plus a margin.

        Args:
            features: Trajectories, each (T_i, k) [m].
            z: [m] bin width.
            lower: [m] centre of bin 0 (0 suits distances).
            margin_cells: Extra empty bins beyond the largest value, so the model can move there.
            quantile: Bound each axis by this quantile of all frames' values instead of the
                largest (a few far outliers then do not grow the grid; values beyond it are
                clipped to the last cell by ``to_bins(clip=True)``). None: the largest value.
        """
        arrays = [_as_feature_array(f, i) for i, f in enumerate(features)]
        if not arrays:
            raise DemonstrationError("no demonstrations given: need at least one trajectory")
        k = arrays[0].shape[1]
        if any(a.shape[1] != k for a in arrays):
            raise DemonstrationError("all trajectories must have the same number of features")
        if quantile is None:
            top = np.max([a.max(axis=0) for a in arrays], axis=0)
        else:
            if not 0.0 < quantile <= 1.0:
                raise InvalidParameterError(f"quantile must be in (0, 1], got {quantile}")
            top = np.quantile(np.concatenate(arrays, axis=0), quantile, axis=0)
        zz = np.broadcast_to(np.asarray(z, dtype=float), (k,))
        lo = np.broadcast_to(np.asarray(lower, dtype=float), (k,))
        if np.any(~np.isfinite(zz)) or np.any(zz <= 0):
            raise InvalidParameterError(f"discretization z must be > 0 metres, got {z}")
        low_data = np.min([a.min(axis=0) for a in arrays], axis=0)
        if np.any(low_data < lo - zz / 2):
            raise DemonstrationError(
                f"feature values {low_data} fall below the grid's lower bound {lo}"
            )
        n = np.floor((top - lo) / zz + 0.5).astype(np.int64) + 1 + int(margin_cells)
        return cls(tuple(lo.tolist()), tuple(zz.tolist()), tuple(int(v) for v in n))

    # ------------------------------------------------------------------ geometry
    @property
    def k(self) -> int:
        """Number of features (grid dimensions)."""
        return len(self.shape)

    @property
    def n_states(self) -> int:
        """Number of cells S."""
        return int(np.prod(self.shape))

    @property
    def n_actions(self) -> int:
        """Number of neighbour moves, 3**k (stay included)."""
        return 3**self.k

    @property
    def upper(self) -> tuple[float, ...]:
        """(k,) [m] centre of the last bin of each axis."""
        return tuple(
            lo + (n - 1) * z for lo, n, z in zip(self.lower, self.shape, self.z, strict=True)
        )

    def centers(self, axis: int) -> np.ndarray:
        """(shape[axis],) [m] bin centres along one axis."""
        if not 0 <= axis < self.k:
            raise InvalidParameterError(f"axis must be in 0..{self.k - 1}, got {axis}")
        return self.lower[axis] + self.z[axis] * np.arange(self.shape[axis])

    # ------------------------------------------------------------------ indexing
    def to_bins(self, features: npt.ArrayLike, *, clip: bool = False) -> np.ndarray:
        """Round features to integer bins (the paper's ROUND_z).

        Args:
            features: (..., k) [m] feature values.
            clip: Put values beyond the last cell into the last cell (the far wall) instead
                of raising; values below the first cell still raise.

        Returns:
            (..., k) int bins.

        Raises:
            DemonstrationError: A value is not finite or falls outside the grid; the message
                names the feature, the value and the bounds.
        """
        phi = np.asarray(features, dtype=float)
        if phi.shape[-1:] != (self.k,):
            raise DemonstrationError(
                f"features must have a last axis of size k={self.k}, got shape {phi.shape}"
            )
        if not np.all(np.isfinite(phi)):
            raise DemonstrationError("features contain NaN or infinite values")
        lo = np.asarray(self.lower)
        zz = np.asarray(self.z)
        bins = np.floor((phi - lo) / zz + 0.5).astype(np.int64)
        if clip:
            bins = np.minimum(bins, np.asarray(self.shape) - 1)
        bad = (bins < 0) | (bins >= np.asarray(self.shape))
        if np.any(bad):
            idx = np.argwhere(bad)[0]
            axis = int(idx[-1])
            value = float(phi[tuple(idx)])
            raise DemonstrationError(
                f"feature {axis} value {value:.4f} m is outside the grid "
                f"[{self.lower[axis] - zz[axis] / 2:.4f}, {self.upper[axis] + zz[axis] / 2:.4f}) m; "
                "widen the bounds or let the grid cover the data (FeatureGrid.covering)"
            )
        return bins

    def ravel(self, bins: npt.ArrayLike) -> np.ndarray:
        """(..., k) int bins → (...,) int flat state index (C order)."""
        b = np.asarray(bins, dtype=np.int64)
        return np.ravel_multi_index(tuple(np.moveaxis(b, -1, 0)), self.shape)

    def unravel(self, states: npt.ArrayLike) -> np.ndarray:
        """(...,) int flat state index → (..., k) int bins."""
        return np.stack(np.unravel_index(np.asarray(states, dtype=np.int64), self.shape), axis=-1)

    def action_index(self, delta: npt.ArrayLike) -> np.ndarray:
        """(..., k) int moves with entries in {-1, 0, 1} → (...,) action index."""
        d = np.asarray(delta, dtype=np.int64)
        if np.any(np.abs(d) > 1):
            raise DemonstrationError("a move changes a bin by more than one cell; rasterize first")
        weights = 3 ** np.arange(self.k - 1, -1, -1)
        return ((d + 1) * weights).sum(axis=-1)

    def sequence(self, features: npt.ArrayLike) -> StateActionSequence:
        """Turn a continuous feature trajectory into a legal state/action sequence.

        Frames are rounded to bins, and where consecutive frames jump more than one cell the
        intermediate cells are inserted (:func:`rasterize`), so every step is a neighbour move.

        Args:
            features: (T, k) [m] feature trajectory.
        """
        phi = _as_feature_array(features, None)
        return self.path(self.to_bins(phi), feature_min=phi.min(axis=0))

    def path(
        self, bins: npt.ArrayLike, *, feature_min: np.ndarray | None = None
    ) -> StateActionSequence:
        """(T, k) int bins -> a legal state/action sequence (rasterized, see :func:`rasterize`).

        Args:
            bins: (T, k) int bins.
            feature_min: (k,) [m] smallest continuous feature values, kept on the result.
        """
        b = rasterize(bins)
        states = self.ravel(b)
        actions = self.action_index(np.diff(b, axis=0))
        return StateActionSequence(states=states, actions=actions, feature_min=feature_min)

    def episode(self, features: npt.ArrayLike, *, clip: bool = False) -> StateActionSequence:
        """The episode of a feature trajectory that ends in the goal row (see :func:`episode_bins`).

        Args:
            features: (T, k) [m] feature trajectory; axis 0 is the distance to the goal.
            clip: Clip values beyond the grid's far end to its last cell.
        """
        phi = _as_feature_array(features, None)
        # feature_min over all frames: those after the episode's end are at the goal (the
        # demonstrator's hand still comes closer there), so they still count.
        return self.path(episode_bins(self.to_bins(phi, clip=clip)), feature_min=phi.min(axis=0))


def episode_bins(bins: npt.ArrayLike) -> np.ndarray:
    """Cut a binned trajectory at its **last** entry into the goal row (bin 0 of axis 0).

    An episode of the feature MDP ends when it enters the goal row. A demonstrator can pass near
    the goal and move on before the interaction (the real handshake reaches its final hand
    position, then shakes 0.13 m from the partner, then returns): cutting at the first entry
    would drop the closest approach. So the episode runs to the last entry, and earlier visits
    to the goal row are counted in the row next to it (axis-0 bin 1), which changes the distance
    to the goal by one cell and keeps the distance to the partner. The frames after the last
    entry stay in the goal row (the trajectory ends there) and are not part of the episode.

    Args:
        bins: (T, k) int bins; the last one must be in the goal row.

    Returns:
        (T', k) int bins, T' <= T, whose only goal-row entry is the last.

    Raises:
        DemonstrationError: The trajectory does not end in the goal row.
    """
    b = np.array(bins, dtype=np.int64)
    if b.ndim != 2 or len(b) == 0:
        raise DemonstrationError(f"bins must be a non-empty (T, k) array, got shape {b.shape}")
    goal = b[:, 0] == 0
    if not goal[-1]:
        raise DemonstrationError(
            f"the trajectory ends {int(b[-1, 0])} cells from its goal; the last frame must be "
            "the goal (phi0 = 0)"
        )
    outside = np.flatnonzero(~goal)
    last_entry = 0 if outside.size == 0 else int(outside[-1]) + 1
    out = b[: last_entry + 1]
    early = out[:-1, 0] == 0
    out[:-1, 0][early] = 1
    return out


def rasterize(bins: npt.ArrayLike) -> np.ndarray:
    """Insert intermediate cells wherever consecutive bins are more than one cell apart.

    A jump of ``n`` cells (Chebyshev distance) becomes ``n`` unit moves along the straight line
    (the k-D analogue of Bresenham's line), so every step changes each coordinate by at most one.

    Args:
        bins: (T, k) int bins.

    Returns:
        (T', k) int bins, T' >= T, starting and ending where the input does.
    """
    b = np.asarray(bins, dtype=np.int64)
    if b.ndim != 2 or len(b) == 0:
        raise DemonstrationError(f"bins must be a non-empty (T, k) array, got shape {b.shape}")
    if len(b) == 1:
        return b.copy()
    delta = np.diff(b, axis=0)  # (T-1, k)
    steps = np.maximum(np.abs(delta).max(axis=1), 1)  # (T-1,) unit moves per frame gap
    # For gap i, sub-step j in 0..steps[i]-1 sits at b[i] + round(j / steps[i] * delta[i]).
    seg = np.repeat(np.arange(len(delta)), steps)
    start = np.concatenate(([0], np.cumsum(steps)[:-1]))
    j = np.arange(len(seg)) - start[seg]
    frac = (j / steps[seg])[:, None]
    path = b[seg] + np.floor(frac * delta[seg] + 0.5).astype(np.int64)
    return np.concatenate([path, b[-1:]], axis=0)


def _as_feature_array(features: npt.ArrayLike, index: int | None) -> np.ndarray:
    arr = np.asarray(features, dtype=float)
    label = "trajectory" if index is None else f"trajectory {index}"
    if arr.ndim != 2 or arr.shape[0] == 0:
        raise DemonstrationError(f"{label} must be a non-empty (T, k) array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DemonstrationError(f"{label} contains NaN or infinite feature values")
    return arr
