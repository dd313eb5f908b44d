r"""Costmap radius from a learned feature-space reward (the paper's eq. 4), with a bootstrap.

The learned reward ``R̂(phi0, phi1)`` is low where the demonstrator came too close to the other
person and high outside; the radius is the smallest ``phi1`` at which the reward climbs steeply:

.. math:: \psi(\hat R) = \min \{\phi_1 : \partial \hat R(\phi_0 = p) / \partial \phi_1 > Th\}
          \quad \forall p \text{ in the rows the demonstrations visit}

The derivative is the backward difference ``(R̂[:, j] - R̂[:, j-1]) / z`` in reward units per
metre, so the threshold does not depend on the discretization, and the reported radius is the
centre of cell ``j``: the first cell on the high side of the jump.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from irl.errors import InvalidParameterError, IrlError, NoBoundaryError
from irl.grid import FeatureGrid

__all__ = [
    "reward_gradient_phi1",
    "visited_rows",
    "RadiusEstimate",
    "extract_radius",
    "BootstrapInterval",
    "bootstrap_radius",
]

T = TypeVar("T")


def reward_gradient_phi1(reward: npt.ArrayLike, z: float) -> np.ndarray:
    """Backward difference of a (n0, n1) reward grid along phi1, per metre.

    Returns:
        (n0, n1) array whose column j is ``(R[:, j] - R[:, j-1]) / z``; column 0 is NaN.
    """
    R = np.asarray(reward, dtype=np.float64)
    if R.ndim != 2:
        raise InvalidParameterError(f"reward must be a (n_phi0, n_phi1) grid, got {R.shape}")
    if not (np.isfinite(z) and z > 0):
        raise InvalidParameterError(f"z must be > 0 metres, got {z}")
    g = np.full_like(R, np.nan)
    g[:, 1:] = np.diff(R, axis=1) / z
    return g


def visited_rows(
    visits: npt.ArrayLike, grid: FeatureGrid, *, min_visits: float = 1e-12
) -> np.ndarray:
    """(n0,) bool: the phi0 rows in which the demonstrations spend more than ``min_visits``.

    Args:
        visits: (S,) or (n0, n1) empirical state visitation (counts or mean counts).
        grid: The 2-D feature grid.
        min_visits: Visits a row needs to count as visited.
    """
    v = np.asarray(visits, dtype=np.float64).reshape(grid.shape)
    return v.sum(axis=1) > min_visits


@dataclasses.dataclass(frozen=True)
class RadiusEstimate:
    """Result of :func:`extract_radius`.

    Attributes:
        radius_m: The costmap radius [m].
        phi1_bin: Bin index of the radius along phi1.
        phi0_bin: The phi0 row in which the boundary was found.
        threshold: Threshold used [reward / m].
        gradient: (n0, n1) ``∂R̂/∂phi1`` [reward / m] (column 0 NaN).
        rows: (n0,) bool rows that were searched.
    """

    radius_m: float
    phi1_bin: int
    phi0_bin: int
    threshold: float
    gradient: np.ndarray
    rows: np.ndarray


def extract_radius(
    reward: npt.ArrayLike,
    grid: FeatureGrid,
    *,
    threshold: float,
    rows: npt.ArrayLike | None = None,
) -> RadiusEstimate:
    """The smallest phi1 at which ``∂R̂/∂phi1`` exceeds ``threshold`` in any searched row.

    Args:
        reward: (S,) or (n0, n1) learned reward on a 2-D grid (axis 0 phi0, axis 1 phi1).
        grid: The 2-D feature grid.
        threshold: [reward / m] minimum climb rate of the boundary (> 0).
        rows: (n0,) bool or integer indices of the phi0 rows to search; default all. Pass the
            rows the demonstrations visit (see :func:`visited_rows`).

    Raises:
        NoBoundaryError: No searched cell exceeds the threshold; the message gives the largest
            rate found so a caller can pick a sensible threshold.
    """
    if grid.k != 2:
        raise InvalidParameterError(
            f"radius extraction needs a 2-D (phi0, phi1) grid, got k={grid.k}"
        )
    if not (np.isfinite(threshold) and threshold > 0):
        raise InvalidParameterError(
            f"threshold must be > 0 reward units per metre, got {threshold}"
        )
    R = np.asarray(reward, dtype=np.float64).reshape(grid.shape)
    n0 = grid.shape[0]
    if rows is None:
        mask = np.ones(n0, bool)
    else:
        r = np.asarray(rows)
        mask = r.astype(bool) if r.dtype == bool else np.isin(np.arange(n0), r)
        if mask.shape != (n0,):
            raise InvalidParameterError(f"rows must select among {n0} phi0 rows")
    if not mask.any():
        raise InvalidParameterError("no phi0 row selected: the demonstrations visit no row?")
    grad = reward_gradient_phi1(R, grid.z[1])
    searched = np.where(mask[:, None], grad, np.nan)
    with np.errstate(invalid="ignore"):
        hits = np.argwhere(searched > threshold)
    if len(hits) == 0:
        best = np.nanmax(searched) if np.any(np.isfinite(searched)) else float("nan")
        raise NoBoundaryError(
            f"no boundary: dR/dphi1 never exceeds the threshold {threshold:g} per metre in the "
            f"{int(mask.sum())} searched rows (largest {best:.3g} per metre); lower the threshold "
            "or check that the demonstrations keep a distance"
        )
    j = int(hits[:, 1].min())
    p = int(hits[hits[:, 1] == j, 0][0])
    return RadiusEstimate(
        radius_m=float(grid.centers(1)[j]),
        phi1_bin=j,
        phi0_bin=p,
        threshold=float(threshold),
        gradient=grad,
        rows=mask,
    )


@dataclasses.dataclass(frozen=True)
class BootstrapInterval:
    """Percentile bootstrap interval of a radius.

    Attributes:
        low: Lower end [m].
        high: Upper end [m].
        level: Coverage (0.95 for a 95 % interval).
        samples: (B_ok,) radii of the resamples that produced one [m].
        n_failed: Resamples without a boundary (excluded from the interval).
    """

    low: float
    high: float
    level: float
    samples: np.ndarray
    n_failed: int


def bootstrap_radius(
    demonstrations: Sequence[T],
    estimate: Callable[[list[T]], float],
    rng: np.random.Generator,
    *,
    n_boot: int = 30,
    level: float = 0.95,
) -> BootstrapInterval:
    """Resample demonstrations with replacement and re-estimate the radius each time.

    Args:
        demonstrations: The demonstrations of one task.
        estimate: Maps a list of demonstrations to a radius [m]; may raise :class:`IrlError`
            (e.g. :class:`NoBoundaryError`) for a resample, which is then counted as failed.
        rng: Source of the resampling.
        n_boot: Number of resamples (>= 2).
        level: Interval coverage in (0, 1).

    Raises:
        NoBoundaryError: Fewer than half of the resamples produced a radius.
    """
    if n_boot < 2:
        raise InvalidParameterError(f"n_boot must be >= 2, got {n_boot}")
    if not 0 < level < 1:
        raise InvalidParameterError(f"level must be in (0, 1), got {level}")
    n = len(demonstrations)
    if n == 0:
        raise InvalidParameterError("no demonstrations to resample")
    radii: list[float] = []
    failed = 0
    for _ in range(n_boot):
        pick = rng.integers(0, n, size=n)
        try:
            radii.append(float(estimate([demonstrations[i] for i in pick])))
        except IrlError:
            failed += 1
    if len(radii) < max(2, n_boot // 2):
        raise NoBoundaryError(
            f"only {len(radii)} of {n_boot} bootstrap resamples found a boundary; the radius "
            "is not stable for these demonstrations"
        )
    samples = np.asarray(radii)
    alpha = (1 - level) / 2
    low, high = np.quantile(samples, [alpha, 1 - alpha])
    return BootstrapInterval(float(low), float(high), float(level), samples, failed)
