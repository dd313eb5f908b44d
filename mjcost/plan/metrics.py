"""Safety and quality numbers of a trajectory on a planning problem's waypoint grid.

:func:`trajectory_metrics` reads the problem's fields (:meth:`ProblemGeometry.evaluate`): the
costmap, the static obstacles and the person. The verdict's numbers are measured elsewhere, on
the executed timing's dense grid (:mod:`mjcost.plan.executed`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from mjcost.plan.problem import ProblemGeometry

__all__ = ["trajectory_metrics"]


def trajectory_metrics(problem: ProblemGeometry, Q: npt.ArrayLike) -> dict[str, object]:
    """Safety and quality numbers of a trajectory on the problem's time grid.

    Returns:
        ``min_clearance_m`` (smallest signed distance of any body point to the costmap over
        time, negative inside), ``max_penetration_m``, ``static_collision_free`` and
        ``min_static_clearance_m``, ``joint_limit_violation_rad``, ``mean_sq_jerk``
        [rad²/s⁶, mean over joints and waypoints of the squared third derivative],
        ``path_length_m`` (end-effector), ``duration_s``.
    """
    Q = np.asarray(Q, dtype=float)
    ev = problem.evaluate(Q)
    d = ev.fields["costmap"].distance
    static = ev.fields.get("static")
    min_static = float(static.distance.min()) if static is not None else float("inf")
    viol = np.maximum(Q - problem.upper, 0) + np.maximum(problem.lower - Q, 0)
    jerk = np.diff(Q, n=3, axis=0) / problem.dt**3
    ee = problem.ee_positions(Q)
    person = ev.fields.get("person")
    body = (
        {}
        if person is None
        else {"max_body_penetration_m": float(max(0.0, -person.distance.min()))}
    )
    return {
        **body,
        "min_clearance_m": float(d.min()),
        "max_penetration_m": float(max(0.0, -d.min())),
        "static_collision_free": bool(min_static >= 0.0),
        "min_static_clearance_m": min_static if np.isfinite(min_static) else None,
        "joint_limit_violation_rad": float(viol.max()),
        "mean_sq_jerk": float(np.mean(jerk**2)) if len(jerk) else 0.0,
        "path_length_m": float(np.sum(np.linalg.norm(np.diff(ee, axis=0), axis=1))),
        "duration_s": float(problem.times[-1] - problem.times[0]),
    }
