"""What one simulated validation recorded: :class:`ValidationResult`, its per-frame series and
the names of the timed costmap queries (:data:`QUERY_NAMES`).

:func:`mjcost.check.validate.validate_trajectory` makes it; :mod:`mjcost.check.validation_report`
writes it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

__all__ = ["QUERY_NAMES", "ValidationResult"]

#: Per-frame query timings of :attr:`ValidationResult.query_us`: ``sphere_points`` (sphere
#: centred on the hand, distance of every body point), ``cylinder_points`` (the same for the
#: cylinder; both from prepared geometry), ``cylinder_fit`` (rebuilding the cylinder from the
#: skeleton, which the paper's baseline needs every frame, timed separately),
#: ``sphere_geoms`` / ``cylinder_geoms`` (``mj_geomDistance`` from every arm collision geom) and
#: ``kinematics`` (body-point positions, shared by the point queries).
QUERY_NAMES = (
    "sphere_points",
    "cylinder_points",
    "cylinder_fit",
    "sphere_geoms",
    "cylinder_geoms",
    "kinematics",
)


@dataclasses.dataclass(frozen=True, eq=False)
class ValidationResult:
    """One trajectory played back in simulation. T frames, n waypoints, d joints.

    Attributes:
        label: Name of the trajectory (``"optimized"``, ``"initial"``, ...).
        mode: ``"dynamic"`` or ``"kinematic"``.
        note: Why the mode was chosen when it is not the requested one ("" otherwise).
        waypoints: (n, d) [rad] the trajectory validated.
        times: (T,) [s] frame times (recording time).
        timestep: [s] simulation step.
        waypoint_frames: (n,) int frame index of each waypoint (``times[...] == grid``).
        q_ref: (T, d) [rad] interpolated reference.
        q_sim: (T, d) [rad] simulated joint positions (``q_ref`` in kinematic mode).
        clearance_kinematic: (T,) [m] arm-to-sphere signed distance at ``q_ref``.
        clearance_sim: (T,) [m] the same at ``q_sim``.
        geom_clearance_sim: (T,) [m] smallest ``mj_geomDistance`` between the arm's collision
            geoms and the sphere at ``q_sim`` (exact capsules rather than body points).
        cylinder_clearance_kinematic: (T,) [m] arm-to-cylinder-baseline distance at ``q_ref``.
        cylinder_clearance_sim: (T,) [m] the same at ``q_sim``.
        contact_force: (T,) [N] total normal contact force between arm and sphere.
        tracking_error: (T,) [rad] ``max_j |q_sim - q_ref|``.
        query_us: :data:`QUERY_NAMES` -> (T,) [µs] time per frame.
        radius: [m] the sphere's radius.
        penetration_tolerance: [m] from the config.
        body_clearance: (T, 24) [m] simulated arm geoms to each of the person's bone capsules
            (``mj_geomDistance``; negative: in contact), see :mod:`mjcost.check.contact`.
        summary: JSON-ready scalars (see :func:`validate_trajectory`).
    """

    label: str
    mode: str
    note: str
    waypoints: np.ndarray
    times: np.ndarray
    timestep: float
    waypoint_frames: np.ndarray
    q_ref: np.ndarray
    q_sim: np.ndarray
    clearance_kinematic: np.ndarray
    clearance_sim: np.ndarray
    geom_clearance_sim: np.ndarray
    cylinder_clearance_kinematic: np.ndarray
    cylinder_clearance_sim: np.ndarray
    contact_force: np.ndarray
    tracking_error: np.ndarray
    query_us: dict[str, np.ndarray]
    radius: float
    penetration_tolerance: float
    summary: dict[str, Any]
    body_clearance: np.ndarray | None = None

    @property
    def penetration_sim(self) -> np.ndarray:
        """(T,) [m] simulated penetration depth (0 while clear)."""
        return np.maximum(-self.clearance_sim, 0.0)

    @property
    def penetration_kinematic(self) -> np.ndarray:
        """(T,) [m] penetration depth of the reference."""
        return np.maximum(-self.clearance_kinematic, 0.0)
