"""Simulated validation: play a planned trajectory on the position-controlled arm in MuJoCo.

The waypoints are interpolated onto a simulation grid that splits every planner interval into
equal steps no longer than the model's timestep (:func:`mjcost.check.playback.substep_times`, so each
waypoint is a simulated frame). Every step h is replayed through the mocap bodies at that
instant, the arm's position servos get the interpolated joint targets (``ctrl = q_ref(t)``) and
``mj_step`` advances the physics, with the active costmap sphere as a soft contact that pushes a
penetrating arm out. An arm without position actuators on every planned joint is played back
kinematically instead (``qpos = q_ref(t)``, ``mj_forward``), and the result says so.

Recorded per frame (:class:`mjcost.check.validation_result.ValidationResult`):

* clearance: the smallest signed distance of the arm's body points (the planner's own points) to
  the sphere, for the reference (kinematic) and the simulated configuration; penetration is its
  negative part. At the waypoints the kinematic clearance is exactly the planner's
  (:func:`mjcost.plan.planner.trajectory_metrics`); between them it can dip lower, and simulated
  tracking adds a small error;
* the same against the paper's cylinder baseline (Sec. V: "a cylinder-like costmap based on
  human's head, spine, and end effector"), which is not simulated as a contact;
* the normal contact force between the arm and the costmap sphere (``mj_contactForce``);
* the tracking error ``max_j |q_sim - q_ref|``;
* the cost of one costmap query per frame, sphere vs cylinder, timed on the simulated arm with
  equal work (both from prepared geometry, as ``benchmarks/bench_costmap_query.py`` times them):
  (a) on the planner's body points (the sphere centred on the hand joint, the cylinder of the
  replay) and (b) with MuJoCo's ``mj_geomDistance`` between every arm collision geom and the
  sphere or cylinder geom. The shared point kinematics and the cylinder's rebuild from
  SpineBase, Head, SpineMid and the hand (which the paper's baseline needs every frame) are
  timed separately.

:func:`mjcost.check.validation_report.write_validation` writes ``validation.json`` (atomically)
and the plots ``clearance.png``, ``contact_force.png`` and ``query_cost.png``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from mjcost.check.config import ValidationConfig
from mjcost.check.contact import arm_collision_geoms, measure_body
from mjcost.check.playback import (
    cylinder_clearance,
    interpolate_joints,
    sphere_clearance,
    substep_times,
)

# Explicit re-exports (``X as X``): each name is documented once, in its own module, and stays
# importable from here.
# ruff: noqa: PLC0414
from mjcost.check.validation_report import plot_clearance as plot_clearance
from mjcost.check.validation_report import plot_contact_force as plot_contact_force
from mjcost.check.validation_report import plot_query_cost as plot_query_cost
from mjcost.check.validation_report import validation_report as validation_report
from mjcost.check.validation_report import write_validation as write_validation
from mjcost.check.validation_result import QUERY_NAMES as QUERY_NAMES
from mjcost.check.validation_result import ValidationResult as ValidationResult
from mjcost.errors import InvalidParameterError
from mjcost.plan.planner import PlanningProblem, sphere_distance_only
from mjcost.sim.replay import HumanTrajectory
from mjcost.sim.signed_distance import cylinder_distance
from mjcost.sim.skeleton import spine_cylinder

__all__ = ["validate_trajectories", "validate_trajectory"]

_log = logging.getLogger(__name__)


_BIAS_AFFINE = int(mujoco.mjtBias.mjBIAS_AFFINE)
_GEOM_DISTMAX = 10.0  # [m] mj_geomDistance clips beyond this; large, so nothing is cut short


def _resolve_mode(problem: PlanningProblem, mode: str) -> tuple[str, str]:
    """(mode, note): dynamic needs a position servo on every planned joint."""
    scene = problem.scene
    m = scene.model
    act = scene.arm_actuator_ids
    servo = [
        a >= 0
        and int(m.actuator_biastype[a]) == _BIAS_AFFINE
        and m.actuator_biasprm[a, 1] < 0  # a position servo: force = kp (ctrl - q) - kv qdot
        for a in act
    ]
    if mode == "kinematic":
        return "kinematic", ""
    if all(servo):
        return "dynamic", ""
    missing = [n for n, ok in zip(scene.arm_joint_names, servo, strict=True) if not ok]
    note = (
        f"joints {', '.join(missing)} have no position actuator: played back kinematically "
        "(qpos = reference, mj_forward), so tracking error is zero and contact forces are the "
        "constraint forces that would hold the arm in place"
    )
    if mode == "dynamic":
        raise InvalidParameterError(
            f"cannot simulate the arm dynamically: {note.split(':', maxsplit=1)[0]}"
        )
    return "kinematic", note


def validate_trajectory(
    problem: PlanningProblem,
    Q: npt.ArrayLike,
    *,
    label: str = "trajectory",
    config: ValidationConfig | None = None,
) -> ValidationResult:
    """Simulate one trajectory and record clearance, contact force, tracking and query cost.

    Runs on ``problem.scene.data`` with the scene's active sphere as the soft-contact costmap
    and resets that state (arm at home) afterwards; the model's timestep is restored.

    Args:
        problem: The planning problem the trajectory was planned on (scene, replay, grid,
            body points).
        Q: (n, d) [rad] waypoints on ``problem.times``.
        label: Name used in reports and plots.
        config: Playback settings (default :class:`ValidationConfig`).

    Returns:
        The :class:`ValidationResult`. Its ``summary`` holds: ``waypoint_min_clearance_m``
        (kinematic, at the waypoints: the planner's ``min_clearance_m``),
        ``kinematic_min_clearance_m`` and ``simulated_min_clearance_m`` (all frames),
        ``simulated_min_clearance_at_waypoints_m``, ``geom_min_clearance_m``,
        ``kinematic_max_penetration_m``, ``simulated_max_penetration_m``,
        ``simulated_time_penetrating_s``, ``within_tolerance``, ``max_contact_force_n``,
        ``contact_impulse_ns``, ``max_tracking_error_rad``, ``rms_tracking_error_rad``,
        ``cylinder_min_clearance_m`` / ``cylinder_time_inside_s`` (kinematic), per-query mean
        and median cost [µs/frame] and the run's settings.

    Raises:
        InvalidParameterError: Bad ``Q``, no active costmap, or ``mode="dynamic"`` on an arm
            without position servos.
    """
    cfg = ValidationConfig() if config is None else config
    Q = _checked_trajectory(problem, Q, label)
    mode, note = _resolve_mode(problem, cfg.mode)
    if note:
        _log.warning("%s: %s", label, note)
    play = _playback(problem, Q, cfg, mode)
    wall = time.perf_counter()
    sim = _simulate(problem, play, dynamic=mode == "dynamic")
    sim_seconds = time.perf_counter() - wall

    scene = problem.scene
    grid, step, wp_frames, q_ref = play.grid, play.step, play.waypoint_frames, play.q_ref
    clear_kin = sphere_clearance(problem, q_ref, play.centers)
    cyl_kin = cylinder_clearance(problem, q_ref, play.human.cylinder)
    track = np.abs(sim.q - q_ref).max(axis=1)
    query_us = {k: v / 1e3 for k, v in sim.query_ns.items()}
    pen_sim = np.maximum(-sim.clearance, 0.0)
    radius = problem.radius
    # the simulated arm's geoms against the person's capsules, every frame (MuJoCo's distances)
    body = measure_body(scene, problem.distance, sim.q, play.human.joints)
    summary: dict[str, Any] = {
        "label": label,
        "mode": mode,
        "note": note,
        "frames": int(len(grid)),
        "timestep_s": step,
        "duration_s": float(grid[-1] - grid[0]),
        "interpolation": cfg.interpolation,
        "velocity_feedforward": bool(cfg.velocity_feedforward and mode == "dynamic"),
        "radius_m": float(radius),
        "part_radii_m": {
            sp.part: float(r)
            for sp, r in zip(scene.active_spheres, problem.sphere_radii, strict=True)
        },
        "waypoint_min_clearance_m": float(clear_kin[wp_frames].min()),
        "kinematic_min_clearance_m": float(clear_kin.min()),
        "simulated_min_clearance_m": float(sim.clearance.min()),
        "simulated_min_clearance_at_waypoints_m": float(sim.clearance[wp_frames].min()),
        "geom_min_clearance_m": float(sim.geom_clearance.min()),
        "kinematic_max_penetration_m": float(max(0.0, -clear_kin.min())),
        "simulated_max_penetration_m": float(pen_sim.max()),
        "simulated_time_penetrating_s": float(np.count_nonzero(sim.clearance < 0) * step),
        "penetration_tolerance_m": cfg.penetration_tolerance,
        "within_tolerance": bool(pen_sim.max() <= cfg.penetration_tolerance),
        "max_contact_force_n": float(sim.force.max()),
        "contact_impulse_ns": float(sim.force.sum() * step),
        "max_tracking_error_rad": float(track.max()),
        "rms_tracking_error_rad": float(np.sqrt(np.mean(track**2))),
        "cylinder_min_clearance_m": float(cyl_kin.min()),
        "cylinder_time_inside_s": float(np.count_nonzero(cyl_kin < 0) * step),
        "query_us_per_frame": {
            k: {"mean": float(v.mean()), "median": float(np.median(v))} for k, v in query_us.items()
        },
        "sim_seconds": sim_seconds,
        "body": problem.person.mode,
        "body_clear": bool(body.max_depth_m == 0.0),
        **body.summary(),
    }
    return ValidationResult(
        label=label,
        mode=mode,
        note=note,
        waypoints=Q.copy(),
        times=grid,
        timestep=step,
        waypoint_frames=wp_frames,
        q_ref=q_ref,
        q_sim=sim.q,
        clearance_kinematic=clear_kin,
        clearance_sim=sim.clearance,
        geom_clearance_sim=sim.geom_clearance,
        cylinder_clearance_kinematic=cyl_kin,
        cylinder_clearance_sim=sim.cylinder_clearance,
        contact_force=sim.force,
        tracking_error=track,
        query_us=query_us,
        radius=float(radius),
        penetration_tolerance=cfg.penetration_tolerance,
        summary=summary,
        body_clearance=body.clearance,
    )


def _checked_trajectory(problem: PlanningProblem, Q: npt.ArrayLike, label: str) -> np.ndarray:
    """(n, d) [rad] ``Q`` as floats, after checking it and the scene's active costmap."""
    scene = problem.scene
    if scene.active is None:
        raise InvalidParameterError(
            f"the scene has no active costmap sphere; call scene.set_active with one of "
            f"{list(scene.tasks)}"
        )
    arr = np.asarray(Q, dtype=float)
    if arr.shape != (problem.n, scene.n_arm) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(
            f"trajectory {label!r} must be a finite ({problem.n}, {scene.n_arm}) array "
            f"(one row per waypoint of the problem's grid), got {arr.shape}"
        )
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class _Playback:
    """What the simulation plays: the dense time grid, the arm's reference and the person.

    Attributes:
        grid: (F,) [s] simulation frames; ``step`` [s] apart.
        waypoint_frames: (n,) frame of each waypoint.
        q_ref: (F, d) [rad] interpolated reference; ``ctrl`` (F, d) what the servos get.
        human: The person sampled on ``grid``; ``centers`` (F, S, 3) [m] the costmap spheres.
    """

    grid: np.ndarray
    step: float
    waypoint_frames: np.ndarray
    q_ref: np.ndarray
    ctrl: np.ndarray
    human: HumanTrajectory
    centers: np.ndarray


def _playback(
    problem: PlanningProblem, Q: np.ndarray, cfg: ValidationConfig, mode: str
) -> _Playback:
    m = problem.scene.model
    max_step = float(m.opt.timestep if cfg.max_timestep is None else cfg.max_timestep)
    grid, wp_frames, step = substep_times(problem.times, max_step)
    q_ref = interpolate_joints(problem.times, Q, grid, cfg.interpolation)
    human = problem.replay.sample(grid)
    ctrl = q_ref
    if mode == "dynamic" and cfg.velocity_feedforward:
        act = problem.scene.arm_actuator_ids
        lead = -m.actuator_biasprm[act, 2] / m.actuator_gainprm[act, 0]  # (d,) kv / kp [s]
        ctrl = q_ref + lead * np.gradient(q_ref, grid, axis=0)
    centers = problem.sphere_centers(human)  # (F, S, 3)
    return _Playback(grid, step, wp_frames, q_ref, ctrl, human, centers)


@dataclasses.dataclass(frozen=True, eq=False)
class _Simulated:
    """Per-frame results of :func:`_simulate` (F frames).

    Attributes:
        q: (F, d) [rad] simulated arm joints.
        clearance, cylinder_clearance, geom_clearance: (F,) [m] to the sphere(s) and the
            cylinder from the body points, and to the sphere geoms from the arm geoms.
        force: (F,) [N] contact force between the arm and the costmap.
        query_ns: Query name -> (F,) [ns] time of each per-frame query.
    """

    q: np.ndarray
    clearance: np.ndarray
    cylinder_clearance: np.ndarray
    geom_clearance: np.ndarray
    force: np.ndarray
    query_ns: dict[str, np.ndarray]


def _simulate(problem: PlanningProblem, play: _Playback, *, dynamic: bool) -> _Simulated:
    """Play ``play`` on ``problem.scene.data`` and measure every frame; the scene's state and
    the model's timestep are restored afterwards."""
    scene = problem.scene
    m, d = scene.model, scene.data
    q_ref, ctrl, human, centers = play.q_ref, play.ctrl, play.human, play.centers
    n_frames = len(play.grid)
    radii = problem.point_radii
    sphere_geoms = np.array([sp.geom_id for sp in scene.active_spheres])  # one per body part
    sphere_radii = problem.sphere_radii
    cyl_geom = scene.cylinder_geom_id
    arm_geoms = arm_collision_geoms(problem.scene)
    qadr, act = scene.arm_qpos_adr, scene.arm_actuator_ids

    q_sim = np.empty_like(q_ref)
    clear_sim = np.empty(n_frames)
    cyl_sim = np.empty(n_frames)
    geom_clear = np.empty(n_frames)
    force = np.zeros(n_frames)
    ns = {k: np.empty(n_frames, dtype=np.int64) for k in QUERY_NAMES}
    f6 = np.zeros(6)
    frames_of = problem.distance.frames
    no_jac = np.empty((1, len(radii), 3, 0))  # distances only: an empty Jacobian
    clock = time.perf_counter_ns
    geom_distance = mujoco.mj_geomDistance

    saved_step = m.opt.timestep
    try:
        m.opt.timestep = play.step
        mujoco.mj_resetData(m, d)
        scene.set_arm_q(q_ref[0])
        for k in range(n_frames):
            scene.set_human_frame(human, k)
            if dynamic:
                d.ctrl[act] = ctrl[k]
                q_sim[k] = d.qpos[qadr]
                # mj_step computes contacts and forces at this state, then integrates
                if k + 1 < n_frames:
                    mujoco.mj_step(m, d)
                else:
                    mujoco.mj_forward(m, d)
            else:
                d.qpos[qadr] = q_ref[k]
                d.qvel[:] = 0.0
                q_sim[k] = q_ref[k]
                mujoco.mj_forward(m, d)

            # contact force between the arm and the costmap sphere
            if d.ncon:
                pair = d.contact.geom[: d.ncon]
                for i in np.flatnonzero(np.isin(pair, sphere_geoms).any(axis=1)):
                    mujoco.mj_contactForce(m, d, int(i), f6)
                    force[k] += abs(f6[0])

            # per-frame costmap queries on the simulated arm (timed); equal work: both from
            # prepared geometry (benchmarks/bench_costmap_query.py), the cylinder's per-frame
            # rebuild from the skeleton timed on its own
            cyl_k = human.cylinder[k : k + 1]
            t0 = clock()
            pos = frames_of(q_sim[k : k + 1]).positions  # (1, P, 3), shared by both queries
            t1 = clock()
            ds = sphere_distance_only(pos, radii, centers[k : k + 1], sphere_radii).distance
            t2 = clock()
            dc = cylinder_distance(pos, no_jac, radii, cyl_k).distance
            t3 = clock()
            spine_cylinder(human.joints[k : k + 1])  # the paper's rebuild, every frame
            t_fit = clock()
            gs = min(
                geom_distance(m, d, g, int(s), _GEOM_DISTMAX, None)
                for g in arm_geoms
                for s in sphere_geoms
            )
            t4 = clock()
            for g in arm_geoms:
                geom_distance(m, d, g, cyl_geom, _GEOM_DISTMAX, None)
            t5 = clock()
            clear_sim[k], cyl_sim[k], geom_clear[k] = ds.min(), dc.min(), gs
            ns["kinematics"][k] = t1 - t0
            ns["sphere_points"][k] = t2 - t1
            ns["cylinder_points"][k] = t3 - t2
            ns["cylinder_fit"][k] = t_fit - t3
            ns["sphere_geoms"][k] = t4 - t_fit
            ns["cylinder_geoms"][k] = t5 - t4
    finally:
        m.opt.timestep = saved_step
        scene.reset()
    return _Simulated(q_sim, clear_sim, cyl_sim, geom_clear, force, ns)


def validate_trajectories(
    problem: PlanningProblem,
    trajectories: Mapping[str, npt.ArrayLike],
    config: ValidationConfig | None = None,
) -> dict[str, ValidationResult]:
    """:func:`validate_trajectory` for each named trajectory (e.g. initial and optimized)."""
    if not trajectories:
        raise InvalidParameterError("no trajectory to validate")
    return {
        label: validate_trajectory(problem, Q, label=label, config=config)
        for label, Q in trajectories.items()
    }
