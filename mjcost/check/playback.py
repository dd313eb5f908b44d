"""Playing a planned trajectory back on a denser time grid: what validation and rendering share.

A plan is ``n`` waypoints ``Q`` (n, d) on the planner's uniform grid ``times`` (n,). Simulation
and video need it at many more instants: :func:`interpolate_joints` evaluates a clamped cubic
spline through the waypoints (the arm starts and ends at rest; it passes through every waypoint
exactly) or a piecewise-linear path. :func:`substep_times` and :func:`frame_times` build the
simulation and video grids, and :func:`sphere_clearance` / :func:`cylinder_clearance` evaluate
the arm's body points (the planner's own :class:`mjcost.sim.distance.ArmDistance`) against the
costmap sphere on h's hand and the paper's cylinder baseline, exactly as the planner does at its
waypoints (:func:`mjcost.plan.planner.trajectory_metrics`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import scipy.interpolate

from mjcost.check.config import INTERPOLATIONS
from mjcost.errors import InvalidParameterError
from mjcost.plan.planner import PlanningProblem, sphere_distance_only
from mjcost.sim.signed_distance import cylinder_distance
from mjcost.sim.skeleton import SpineCylinder

__all__ = [
    "cylinder_clearance",
    "frame_times",
    "interpolate_joints",
    "sphere_clearance",
    "substep_times",
]

#: Values of ``interpolation``.


def _check_grid(times: npt.ArrayLike) -> np.ndarray:
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or len(t) < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise InvalidParameterError(
            f"times must be a finite increasing (n,) array with n >= 2 [s], got shape {t.shape}"
        )
    return t


def interpolate_joints(
    times: npt.ArrayLike, Q: npt.ArrayLike, query: npt.ArrayLike, method: str = "cubic"
) -> np.ndarray:
    """Joint positions between the waypoints.

    Args:
        times: (n,) [s] waypoint times (increasing).
        Q: (n, d) [rad] waypoints.
        query: (T,) [s] query times; values outside ``[times[0], times[-1]]`` hold the ends.
        method: ``"cubic"`` (clamped cubic spline: zero velocity at both ends) or ``"linear"``.

    Returns:
        (T, d) [rad] joint positions; equal to ``Q[k]`` (bit for bit) where ``query`` equals
        ``times[k]``.

    Raises:
        InvalidParameterError: Bad shapes, non-finite values or an unknown method.
    """
    t = _check_grid(times)
    Q = np.asarray(Q, dtype=float)
    if Q.ndim != 2 or Q.shape[0] != len(t) or not np.all(np.isfinite(Q)):
        raise InvalidParameterError(
            f"Q must be a finite ({len(t)}, d) array (one row per waypoint), got {Q.shape}"
        )
    if method not in INTERPOLATIONS:
        raise InvalidParameterError(
            f"unknown interpolation {method!r}; valid choices: {', '.join(INTERPOLATIONS)}"
        )
    s = np.clip(np.atleast_1d(np.asarray(query, dtype=float)), t[0], t[-1])
    if method == "cubic" and len(t) >= 3:
        out = scipy.interpolate.CubicSpline(t, Q, axis=0, bc_type="clamped")(s)
    else:
        k = np.clip(np.searchsorted(t, s, side="right") - 1, 0, len(t) - 2)
        w = ((s - t[k]) / (t[k + 1] - t[k]))[:, None]
        out = (1.0 - w) * Q[k] + w * Q[k + 1]
    # the waypoints themselves, exactly (the spline reproduces them only to rounding)
    k = np.clip(np.searchsorted(t, s), 0, len(t) - 1)
    on = t[k] == s
    out[on] = Q[k[on]]
    return out


def substep_times(times: npt.ArrayLike, max_step: float) -> tuple[np.ndarray, np.ndarray, float]:
    """A simulation grid that subdivides every waypoint interval into equal steps.

    Args:
        times: (n,) [s] uniform waypoint grid.
        max_step: [s] largest allowed simulation step (e.g. the model's timestep).

    Returns:
        ``(grid, waypoint_frames, step)``: (T,) [s] times with T = (n - 1) S + 1, (n,) int
        indices of the waypoints in ``grid`` (``grid[waypoint_frames] == times`` exactly) and the
        step [s] = interval / S, S = ceil(interval / max_step).
    """
    t = _check_grid(times)
    if not (np.isfinite(max_step) and max_step > 0):
        raise InvalidParameterError(f"max_step must be > 0 [s], got {max_step}")
    dt = np.diff(t)
    if np.ptp(dt) > 1e-9 * max(1.0, float(dt.mean())):
        raise InvalidParameterError("times must be evenly spaced")
    n_sub = max(1, int(np.ceil(float(dt.max()) / max_step - 1e-9)))
    frac = np.arange(n_sub) / n_sub
    grid = np.concatenate([(t[:-1, None] + frac[None, :] * dt[:, None]).ravel(), t[-1:]])
    frames = np.arange(len(t)) * n_sub
    return grid, frames, float(dt.mean() / n_sub)


def frame_times(times: npt.ArrayLike, fps: float) -> np.ndarray:
    """Video frame times over the plan: ``round(duration * fps)`` frames, ``1 / fps`` apart.

    Args:
        times: (n,) [s] waypoint times.
        fps: Frames per second.

    Returns:
        (N,) [s] ``times[0] + i / fps``, N = max(1, round((times[-1] - times[0]) fps)).
    """
    t = _check_grid(times)
    if not (np.isfinite(fps) and fps > 0):
        raise InvalidParameterError(f"fps must be > 0, got {fps}")
    n = max(1, int(round((t[-1] - t[0]) * fps)))
    return t[0] + np.arange(n) / fps


def _positions(problem: PlanningProblem, Q: npt.ArrayLike) -> np.ndarray:
    return problem.distance.frames(np.atleast_2d(np.asarray(Q, dtype=float))).positions


def sphere_clearance(
    problem: PlanningProblem, Q: npt.ArrayLike, centers: npt.ArrayLike
) -> np.ndarray:
    """(T,) [m] smallest signed distance of the arm's body points to the costmap sphere.

    Args:
        problem: Its body points, active radius and distance data are used.
        Q: (T, d) [rad] configurations.
        centers: (T, 3) [m] sphere centres (h's hand at the same instants), or (T, S, 3) for
            all the active task's spheres (:meth:`PlanningProblem.sphere_centers`).
    """
    pos = _positions(problem, Q)
    c = np.asarray(centers, dtype=float)
    if c.ndim == 3:
        d = sphere_distance_only(pos, problem.point_radii, c, problem.sphere_radii).distance
        return d.min(axis=1)
    c = c.reshape(len(pos), 3)
    d = sphere_distance_only(pos, problem.point_radii, c, problem.radius).distance
    return d.min(axis=1)


def cylinder_clearance(
    problem: PlanningProblem, Q: npt.ArrayLike, cylinder: SpineCylinder
) -> np.ndarray:
    """(T,) [m] smallest signed distance of the arm's body points to the cylinder baseline.

    Args:
        problem: Its body points are used.
        Q: (T, d) [rad] configurations.
        cylinder: The cylinder at the same instants (fields of leading shape (T,)).
    """
    pos = _positions(problem, Q)
    no_jac = np.empty(pos.shape + (0,))  # distances only: an empty Jacobian skips the gradient
    return cylinder_distance(pos, no_jac, problem.point_radii, cylinder).distance.min(axis=1)
