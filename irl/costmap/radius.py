r"""Costmap radius from a learned feature-space reward, with a bootstrap interval.

The learned reward ``R̂(phi0, phi1)`` is low where the demonstrator came too close to the other
person and high outside; the radius is where it climbs steeply along ``phi1``. Two definitions:

**paper** (eq. 4, :func:`extract_radius`), kept for reproduction:

.. math:: \psi(\hat R) = \min \{\phi_1 : \partial \hat R(\phi_0 = p) / \partial \phi_1 > Th\}
          \quad \forall p \text{ in the rows the demonstrations visit}

with the backward difference ``(R̂[:, j] - R̂[:, j-1]) / z`` in reward units per metre. Any
visited row counts, so two demonstrations of forty that come closer set the radius, and a
one-hot reward's step grows as 1/z and shrinks with the L2 weight, so a fixed ``Th`` means
something else at every z and regularisation.

**robust** (the default, :func:`extract_radius_robust`): a *step* is a cell-to-cell rise
``R̂[p, j] - R̂[p, j-1]`` of at least :data:`RELATIVE_STEP` times the largest such rise in the
visited rows (normalised: the same at any z and L2 weight, since the optimum's reward is
``(D̄ - D) / l2``). Candidate boundaries are the columns ``j`` of steps, in increasing order;
a boundary is **supported** when at least :data:`MIN_SUPPORT` of the demonstrations come as
close as cell ``j`` (their closest approach, in cells, is ``<= j``). The radius is the first
supported candidate. The outlier rule, stated: demonstrations whose closest approach lies
below the chosen boundary are outliers (counted in ``n_below``); a boundary that fewer than
:data:`MIN_SUPPORT` of the demonstrations reach is theirs, not the task's.

The paper's psi reports the **centre** of cell ``j`` as ``radius_m``. The one-hot reward
cannot place a boundary inside a cell: rasterising the demonstrations keeps only which cell
each frame fell in. The robust psi therefore lets the reward decide *which* cell holds the
boundary (and which demonstrations are outliers), and the demonstrations' own continuous
closest approaches place it *inside* that cell: ``radius_m`` is the :data:`INLIER_QUANTILE`
quantile of the closest approaches of the inliers (closest approach in cell ``j`` or above),
clamped to cell ``j``. Why: the radius is the distance the demonstrators do not go below, so
its estimate is a low quantile of what they kept; the minimum would follow the sensor noise of
the single closest demonstration (about 1.5 cm low on 40 clean ones), the 10th percentile of
the inliers is what nine in ten of them respect. The clamp keeps the reward's decision: the
answer never leaves the boundary cell. Without continuous closest approaches (sequences not
made from features), or without inliers, it falls back to the cell centre. Both estimates also report the cell's
lower edge (the boundary between cells ``j - 1`` and ``j``) as ``boundary_m`` and the centre
as ``centre_m``; ``benchmarks/bench_learn_accuracy.py`` measures the bias of all three.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from irl.errors import InvalidParameterError, MjcostError, NoBoundaryError
from irl.model.grid import FeatureGrid

__all__ = [
    "LEVEL",
    "PAPER_THRESHOLD",
    "PSI_METHODS",
    "RELATIVE_STEP",
    "MIN_SUPPORT",
    "INLIER_QUANTILE",
    "MIN_CI_DEMOS",
    "extract_radius_robust",
    "resample_indices",
    "reward_gradient_phi1",
    "visited_rows",
    "RadiusEstimate",
    "extract_radius",
    "BootstrapInterval",
    "bootstrap_radius",
]

#: The paper's threshold of eq. 4 on dR/dphi1 [reward / m].
PAPER_THRESHOLD = 20.0
#: Coverage of the bootstrap interval.
LEVEL = 0.95

T = TypeVar("T")

#: Radius definitions: the robust default and the paper's eq. 4.
PSI_METHODS = ("robust", "paper")
#: Robust psi: a step counts when it is at least this share of the largest step along phi1.
RELATIVE_STEP = 0.25
#: Robust psi: share of the demonstrations that must come as close as the boundary cell.
MIN_SUPPORT = 0.2
#: Robust psi: the radius is this quantile of the inliers' closest approaches, inside the cell.
INLIER_QUANTILE = 0.1
#: Fewest demonstrations for a bootstrap interval: a bootstrap of one to four demonstrations
#: resamples the same few closest approaches and reports a width of (nearly) zero, which says
#: nothing (one real recording gave [0.296, 0.296]); below it the interval is null with a reason.
MIN_CI_DEMOS = 5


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
        threshold: Threshold used ([reward / m] for the paper's psi, a share of the largest
            step for the robust one).
        gradient: (n0, n1) ``∂R̂/∂phi1`` [reward / m] (column 0 NaN).
        rows: (n0,) bool rows that were searched.
        method: ``"paper"`` or ``"robust"``.
        boundary_m: [m] lower edge of cell ``phi1_bin`` (the boundary between the cells).
        support: Share of the demonstrations whose closest approach is in the boundary cell
            or below (NaN when not known).
        n_below: Demonstrations whose closest approach lies below the boundary (outliers).
        centre_m: [m] centre of cell ``phi1_bin``.
    """

    radius_m: float
    phi1_bin: int
    phi0_bin: int
    threshold: float
    gradient: np.ndarray
    rows: np.ndarray
    method: str = "paper"
    boundary_m: float = float("nan")
    support: float = float("nan")
    n_below: int = 0
    centre_m: float = float("nan")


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
    mask = _row_mask(rows, grid.shape[0])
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
        method="paper",
        boundary_m=float(grid.centers(1)[j] - grid.z[1] / 2),
        centre_m=float(grid.centers(1)[j]),
    )


def _row_mask(rows: npt.ArrayLike | None, n0: int) -> np.ndarray:
    if rows is None:
        return np.ones(n0, bool)
    r = np.asarray(rows)
    mask = r.astype(bool) if r.dtype == bool else np.isin(np.arange(n0), r)
    if mask.shape != (n0,):
        raise InvalidParameterError(f"rows must select among {n0} phi0 rows")
    if not mask.any():
        raise InvalidParameterError("no phi0 row selected: the demonstrations visit no row?")
    return mask


def extract_radius_robust(
    reward: npt.ArrayLike,
    grid: FeatureGrid,
    *,
    closest_bins: npt.ArrayLike,
    closest_m: npt.ArrayLike | None = None,
    rows: npt.ArrayLike | None = None,
    relative_step: float = RELATIVE_STEP,
    min_support: float = MIN_SUPPORT,
    quantile: float = INLIER_QUANTILE,
) -> RadiusEstimate:
    """The first step of ``R̂`` along phi1 that enough demonstrations support (module docstring).

    Args:
        reward: (S,) or (n0, n1) learned reward on a 2-D grid (axis 0 phi0, axis 1 phi1).
        grid: The 2-D feature grid.
        closest_bins: (N,) int, each demonstration's smallest phi1 bin.
        closest_m: (N,) [m] each demonstration's smallest phi1 (continuous); places the
            radius inside the boundary cell (module docstring). None: the cell centre.
        rows: (n0,) bool or indices of the phi0 rows to search (the visited ones).
        relative_step: Share of the largest step a step must reach, in (0, 1].
        min_support: Share of demonstrations that must reach the boundary cell, in [0, 1].
        quantile: Quantile of the inliers' closest approaches that is the radius, in [0, 1].

    Raises:
        NoBoundaryError: No step at all, or none that enough demonstrations support; the
            message says which.
    """
    if grid.k != 2:
        raise InvalidParameterError(
            f"radius extraction needs a 2-D (phi0, phi1) grid, got k={grid.k}"
        )
    if not 0.0 < relative_step <= 1.0:
        raise InvalidParameterError(f"relative_step must be in (0, 1], got {relative_step}")
    if not 0.0 <= min_support <= 1.0:
        raise InvalidParameterError(f"min_support must be in [0, 1], got {min_support}")
    if not 0.0 <= quantile <= 1.0:
        raise InvalidParameterError(f"quantile must be in [0, 1], got {quantile}")
    closest = np.asarray(closest_bins, dtype=np.int64)
    if closest.ndim != 1 or closest.size == 0:
        raise InvalidParameterError("closest_bins needs one bin per demonstration")
    dist = None if closest_m is None else np.asarray(closest_m, dtype=np.float64)
    if dist is not None and (dist.shape != closest.shape or not np.all(np.isfinite(dist))):
        raise InvalidParameterError(
            f"closest_m needs one finite distance per demonstration ({closest.size})"
        )
    R = np.asarray(reward, dtype=np.float64).reshape(grid.shape)
    mask = _row_mask(rows, grid.shape[0])
    grad = reward_gradient_phi1(R, grid.z[1])
    step = np.where(mask[:, None], grad * grid.z[1], np.nan)  # (n0, n1) [reward per cell]
    top = np.nanmax(step) if np.any(np.isfinite(step)) else float("nan")
    if not (np.isfinite(top) and top > 0):
        raise NoBoundaryError(
            "no boundary: the learned reward never rises along phi1 in the visited rows; "
            "check that the demonstrations keep a distance"
        )
    with np.errstate(invalid="ignore"):
        hits = np.argwhere(step >= relative_step * top)
    for j in np.unique(hits[:, 1]):
        support = float(np.mean(closest <= j))
        if support >= min_support:
            p = int(hits[hits[:, 1] == j, 0][0])
            centre = float(grid.centers(1)[j])
            lower = centre - grid.z[1] / 2
            radius = centre
            inliers = None if dist is None else dist[closest >= j]  # in cell j or above
            if inliers is not None and inliers.size:
                q = float(np.quantile(inliers, quantile))
                radius = min(max(q, lower), lower + grid.z[1])
            return RadiusEstimate(
                radius_m=radius,
                phi1_bin=int(j),
                phi0_bin=p,
                threshold=float(relative_step),
                gradient=grad,
                rows=mask,
                method="robust",
                boundary_m=lower,
                support=support,
                n_below=int(np.sum(closest < j)),
                centre_m=centre,
            )
    raise NoBoundaryError(
        f"no supported boundary: none of the {np.unique(hits[:, 1]).size} steps of the reward "
        f"along phi1 is reached by {100 * min_support:.0f} % of the {closest.size} "
        "demonstrations; the demonstrations do not keep a common distance"
    )


@dataclasses.dataclass(frozen=True)
class BootstrapInterval:
    """Percentile bootstrap interval of a radius.

    Attributes:
        low: Lower end [m].
        high: Upper end [m].
        level: Coverage (0.95 for a 95 % interval).
        samples: (B_ok,) radii of the resamples that produced one [m], in resample order.
        n_failed: Resamples without a radius (no boundary, or a refit that did not converge),
            excluded from the interval.
        statuses: How each resample ended: optimizer status name (e.g. ``"NLL_TOL"``) or
            ``"NO_BOUNDARY"`` -> count.
    """

    low: float
    high: float
    level: float
    samples: np.ndarray
    n_failed: int
    statuses: dict[str, int] = dataclasses.field(default_factory=dict)


def resample_indices(n: int, n_boot: int, seed: np.random.SeedSequence) -> list[np.ndarray]:
    """``n_boot`` resamples (each (n,) int indices, with replacement), resample ``i`` drawn from
    ``seed.spawn(n_boot)[i]``: the same for any number of workers and any completion order."""
    return [np.random.default_rng(c).integers(0, n, size=n) for c in seed.spawn(n_boot)]


def _run_chunk(
    estimate: Callable[[list[T]], float | tuple[float, str]],
    demonstrations: Sequence[T],
    picks: list[np.ndarray],
) -> list[tuple[float, str]]:
    """Estimate on each resample of a chunk; (nan, reason) for a resample without a radius."""
    out: list[tuple[float, str]] = []
    for pick in picks:
        try:
            r = estimate([demonstrations[i] for i in pick])
        except MjcostError as exc:
            out.append(
                (
                    float("nan"),
                    "NO_BOUNDARY" if isinstance(exc, NoBoundaryError) else type(exc).__name__,
                )
            )
            continue
        out.append((float(r[0]), str(r[1])) if isinstance(r, tuple) else (float(r), "OK"))
    return out


def bootstrap_radius(
    demonstrations: Sequence[T],
    estimate: Callable[[list[T]], float | tuple[float, str]],
    rng: np.random.Generator,
    *,
    n_boot: int = 30,
    level: float = LEVEL,
    executor: Executor | None = None,
    chunks: int = 1,
    converged: Callable[[str], bool] | None = None,
) -> BootstrapInterval:
    """Resample demonstrations with replacement and re-estimate the radius each time.

    The resamples come from one seed drawn from ``rng`` and split with
    :meth:`numpy.random.SeedSequence.spawn` (:func:`resample_indices`), so the interval does
    not depend on ``executor``, ``chunks`` or the order in which chunks finish.

    Args:
        demonstrations: The demonstrations of one task.
        estimate: Maps a list of demonstrations to a radius [m], or to (radius, status name);
            may raise :class:`MjcostError` (e.g. :class:`NoBoundaryError`) for a resample, which
            is then counted as failed. Must be picklable when ``executor`` runs processes.
        rng: Source of the resampling seed.
        n_boot: Number of resamples (>= 2).
        level: Interval coverage in (0, 1).
        executor: Runs the chunks (``concurrent.futures`` or compatible, e.g. a Dask client's
            executor); None runs them here, one after the other.
        chunks: Number of pieces the resamples are split into for the executor.
        converged: Which status names count (default: all); the others are failures.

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
    seed = np.random.SeedSequence(int(rng.integers(0, 2**63)))
    picks = resample_indices(n, n_boot, seed)
    k = max(1, min(int(chunks), n_boot))
    parts = [picks[i::k] for i in range(k)]  # resample i -> part i % k, position i // k
    if executor is None:
        results = [_run_chunk(estimate, demonstrations, p) for p in parts]
    else:
        futures = [executor.submit(_run_chunk, estimate, demonstrations, p) for p in parts]
        results = [f.result() for f in futures]
    ordered = [results[i % k][i // k] for i in range(n_boot)]
    statuses = Counter(status for _, status in ordered)
    ok = [r for r, status in ordered if np.isfinite(r) and (converged is None or converged(status))]
    failed = n_boot - len(ok)
    if len(ok) < max(2, n_boot // 2):
        raise NoBoundaryError(
            f"only {len(ok)} of {n_boot} bootstrap resamples found a boundary "
            f"({', '.join(f'{k_}: {v}' for k_, v in sorted(statuses.items()))}); the radius "
            "is not stable for these demonstrations"
        )
    samples = np.asarray(ok)
    alpha = (1 - level) / 2
    low, high = np.quantile(samples, [alpha, 1 - alpha])
    return BootstrapInterval(
        float(low), float(high), float(level), samples, failed, dict(sorted(statuses.items()))
    )
