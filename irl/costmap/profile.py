r"""A learned radial cost profile: how much closer is worse, read off the learned reward.

The radius ψ (:mod:`irl.costmap.radius`) says where the costmap boundary is; the reward ``R̂`` around it
also says how steeply the demonstrations' preference falls off. Along phi1, in the phi0 rows the
demonstrations visit, the mean reward ``R̄(phi1)`` is high outside the boundary and drops inside.
The profile is that drop as a cost of the signed distance ``d = phi1 - ψ`` to the boundary:

.. math:: c(d) = \frac{\bar R_\text{out} - \bar R(\psi + d)}{g}, \qquad
          g = \frac{\bar R(\psi) - \bar R(\psi - z)}{z},

with ``R̄_out`` the highest mean reward of the outer knots (where the profile ends), so ``c`` is in metres of
"penetration-equivalent" and has slope about 1 at the boundary, like CHOMP's ε potential
(:func:`mjcost.plan.chomp.chomp_potential` has slope 1 inside). It is made monotone (non-increasing in
``d``: a cumulative maximum from the outside in), zero at the outermost knot, stored as a few
knots, and evaluated with a monotone cubic (PCHIP) between them; deeper than the innermost knot
it continues with the mean slope of the knots (so a deep point is still pushed out), beyond the
outermost it is 0.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from irl.errors import InvalidParameterError
from irl.model.grid import FeatureGrid

if TYPE_CHECKING:
    from irl.costmap.learn import TaskRadius

__all__ = ["PROFILE_CELLS", "RadialProfile", "learn_profile", "task_profile"]

#: Grid cells of the profile inside and outside the boundary (knots at whole cells).
PROFILE_CELLS = (3, 3)


@dataclasses.dataclass(frozen=True, eq=False)
class RadialProfile:
    """A monotone cost of the signed distance to a costmap boundary.

    Attributes:
        distance_m: (K,) [m] increasing knot distances ``d`` (negative: inside the boundary).
        cost: (K,) non-increasing, non-negative costs [m-equivalent]; the last is 0.
    """

    distance_m: np.ndarray
    cost: np.ndarray

    def __post_init__(self) -> None:
        d = np.asarray(self.distance_m, dtype=np.float64)
        c = np.asarray(self.cost, dtype=np.float64)
        object.__setattr__(self, "distance_m", d)
        object.__setattr__(self, "cost", c)
        if d.ndim != 1 or d.shape != c.shape or d.size < 2:
            raise InvalidParameterError(
                f"a profile needs >= 2 knots with one cost each, got {d.shape} and {c.shape}"
            )
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(c))):
            raise InvalidParameterError("profile knots must be finite")
        if np.any(np.diff(d) <= 0):
            raise InvalidParameterError(f"profile distances must increase, got {d.tolist()}")
        if np.any(np.diff(c) > 1e-12) or np.any(c < 0) or abs(c[-1]) > 1e-12:
            raise InvalidParameterError(
                "profile costs must be non-negative, non-increasing in distance and end at 0, "
                f"got {c.tolist()}"
            )

    @property
    def band(self) -> float:
        """[m] beyond this distance the cost is zero."""
        return float(self.distance_m[-1])

    @property
    def inner_slope(self) -> float:
        """Cost per metre deeper than the innermost knot (the knots' mean slope, > 0)."""
        span = float(self.distance_m[-1] - self.distance_m[0])
        return max(float(self.cost[0] - self.cost[-1]) / span, 1e-6)

    def __call__(self, d: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Cost c(d) and its derivative dc/dd, like :func:`mjcost.plan.chomp.chomp_potential`."""
        from scipy.interpolate import PchipInterpolator

        d = np.asarray(d, dtype=np.float64)
        x, y = self.distance_m, self.cost
        f = PchipInterpolator(x, y, extrapolate=False)
        inside = d < x[0]
        outside = d >= x[-1]
        mid = ~(inside | outside)
        c = np.zeros_like(d)
        dc = np.zeros_like(d)
        c[mid] = f(d[mid])
        dc[mid] = f.derivative()(d[mid])
        slope = self.inner_slope
        c[inside] = y[0] + slope * (x[0] - d[inside])
        dc[inside] = -slope
        return c, np.minimum(dc, 0.0)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready knots (see :meth:`from_dict`)."""
        return {
            "distance_m": [round(float(v), 9) for v in self.distance_m],
            "cost": [round(float(v), 9) for v in self.cost],
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Sequence[float]]) -> RadialProfile:
        """Read knots written by :meth:`to_dict`.

        Raises:
            InvalidParameterError: Missing keys or knots that are not a valid profile.
        """
        try:
            return cls(np.asarray(d["distance_m"], float), np.asarray(d["cost"], float))
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidParameterError(
                f"a profile needs 'distance_m' and 'cost' lists of numbers: {exc}"
            ) from exc


def learn_profile(
    reward: npt.ArrayLike,
    grid: FeatureGrid,
    rows: npt.ArrayLike,
    radius_m: float,
    *,
    cells: tuple[int, int] = PROFILE_CELLS,
) -> RadialProfile:
    """The radial cost profile around a learned radius (see the module docstring).

    Args:
        reward: (S,) or (n0, n1) learned reward.
        grid: The 2-D feature grid.
        rows: (n0,) bool phi0 rows the demonstrations visit.
        radius_m: [m] the learned radius ψ (a cell centre along phi1).
        cells: Knots inside and outside the boundary, in grid cells (clipped to the grid).

    Raises:
        InvalidParameterError: No visited row, or a radius off the grid.
    """
    R = np.asarray(reward, dtype=np.float64).reshape(grid.shape)
    mask = np.asarray(rows, dtype=bool)
    if not mask.any():
        raise InvalidParameterError("learn_profile needs at least one visited phi0 row")
    centers = grid.centers(1)
    z = float(grid.z[1])
    j = int(np.argmin(np.abs(centers - radius_m)))
    if abs(centers[j] - radius_m) > 0.5 * z:
        raise InvalidParameterError(f"radius {radius_m} m is not on the grid's phi1 axis")
    lo, hi = max(j - cells[0], 0), min(j + cells[1], len(centers) - 1)
    mean = R[mask].mean(axis=0)  # (n1,) mean reward along phi1 in the visited rows
    # Outside, the reward may fall again far from h (the goal term): that is not about being
    # close, so the profile ends at the highest outer reward, its zero.
    peak = j + int(np.argmax(mean[j : hi + 1]))
    seg = mean[lo : peak + 1]
    g = (mean[j] - mean[j - 1]) / z if j > 0 else 0.0
    g = g if g > 0 else max(float(np.ptp(seg)) / max(z * (peak - lo), z), 1e-9)
    cost = (mean[peak] - seg) / g  # (K,) [m-equivalent], 0 at the peak
    cost = np.maximum.accumulate(cost[::-1])[::-1]  # non-increasing in d, from the outside in
    cost = np.maximum(cost, 0.0)
    d = centers[lo : peak + 1] - centers[j]
    if d.size < 2:  # the boundary is the grid's first cell: one cell inside it, at cost z
        d, cost = np.array([-z, 0.0]), np.array([z, 0.0])
    return RadialProfile(distance_m=d, cost=cost)


def task_profile(task: TaskRadius) -> RadialProfile:
    """The radial profile of a learned task (:func:`learn_profile` on its fit and its boundary
    cell: the robust radius lies inside that cell, up to its edges, so its centre is passed)."""
    c = task.estimate.centre_m
    return learn_profile(
        task.fit.reward, task.grid, task.estimate.rows, c if np.isfinite(c) else task.radius_m
    )
