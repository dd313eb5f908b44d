"""Simulated validation: play a planned trajectory on the position-controlled arm in MuJoCo.

The waypoints are interpolated onto a simulation grid that splits every planner interval into
equal steps no longer than the model's timestep (:func:`mjcost.check.playback.substep_times`, so each
waypoint is a simulated frame). Every step h is replayed through the mocap bodies at that
instant, the arm's position servos get the interpolated joint targets (``ctrl = q_ref(t)``) and
``mj_step`` advances the physics, with the active costmap sphere as a soft contact that pushes a
penetrating arm out. An arm without position actuators on every planned joint is played back
kinematically instead (``qpos = q_ref(t)``, ``mj_forward``), and the result says so.

Recorded per frame (:class:`ValidationResult`):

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

:func:`write_validation` writes ``validation.json`` (atomically) and the plots
``clearance.png``, ``contact_force.png`` and ``query_cost.png``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from irl.io import atomic_path, atomic_write_json
from mjcost.check.config import ValidationConfig
from mjcost.check.contact import arm_collision_geoms, measure_body
from mjcost.check.playback import (
    cylinder_clearance,
    interpolate_joints,
    sphere_clearance,
    substep_times,
)
from mjcost.errors import InvalidParameterError
from mjcost.plan.planner import PlanningProblem, sphere_distance_only, trajectory_metrics
from mjcost.sim.replay import HumanTrajectory
from mjcost.sim.signed_distance import cylinder_distance
from mjcost.sim.skeleton import spine_cylinder

__all__ = [
    "QUERY_NAMES",
    "ValidationResult",
    "plot_clearance",
    "plot_contact_force",
    "plot_query_cost",
    "validate_trajectories",
    "validate_trajectory",
    "validation_report",
    "write_validation",
]

_log = logging.getLogger(__name__)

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

_BIAS_AFFINE = int(mujoco.mjtBias.mjBIAS_AFFINE)
_GEOM_DISTMAX = 10.0  # [m] mj_geomDistance clips beyond this; large, so nothing is cut short
_COLOURS = {"optimized": "tab:blue", "initial": "tab:orange"}
_FALLBACK_COLOURS = ("tab:green", "tab:purple", "tab:brown", "tab:gray")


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


def _rounded(values: np.ndarray, digits: int = 7) -> list[float]:
    return [round(float(v), digits) for v in values]


def validation_report(
    problem: PlanningProblem, results: Mapping[str, ValidationResult]
) -> dict[str, Any]:
    """The JSON-ready content of ``validation.json``.

    For every trajectory: its summary, the planner's metrics of the same waypoints
    (:func:`mjcost.plan.planner.trajectory_metrics`) with their agreement, and per-frame series. Plus
    the costmap query cost over all frames of all trajectories [µs/frame].
    """
    trajectories: dict[str, Any] = {}
    for label, r in results.items():
        planner = trajectory_metrics(problem, r.waypoints)
        trajectories[label] = {
            "summary": r.summary,
            "planner_metrics": planner,
            "agreement": {
                "planner_min_clearance_m": planner["min_clearance_m"],
                "waypoint_min_clearance_m": r.summary["waypoint_min_clearance_m"],
                "abs_difference_m": abs(
                    planner["min_clearance_m"] - r.summary["waypoint_min_clearance_m"]
                ),
                "tracking_effect_m": r.summary["simulated_min_clearance_m"]
                - r.summary["kinematic_min_clearance_m"],
            },
            "frames": {
                "time_s": _rounded(r.times, 6),
                "clearance_kinematic_m": _rounded(r.clearance_kinematic),
                "clearance_sim_m": _rounded(r.clearance_sim),
                "cylinder_clearance_kinematic_m": _rounded(r.cylinder_clearance_kinematic),
                "contact_force_n": _rounded(r.contact_force, 5),
                "body_clearance_sim_m": None
                if r.body_clearance is None
                else _rounded(r.body_clearance.min(axis=1)),
                "tracking_error_rad": _rounded(r.tracking_error),
                "waypoint_frames": [int(i) for i in r.waypoint_frames],
            },
        }
    first = next(iter(results.values()))
    pooled = {k: np.concatenate([r.query_us[k] for r in results.values()]) for k in first.query_us}
    cost: dict[str, Any] = {
        k: {"mean": float(v.mean()), "median": float(np.median(v))} for k, v in pooled.items()
    }
    cost["cylinder_over_sphere_points"] = (
        cost["cylinder_points"]["median"] / cost["sphere_points"]["median"]
    )
    cost["cylinder_over_sphere_geoms"] = (
        cost["cylinder_geoms"]["median"] / cost["sphere_geoms"]["median"]
    )
    cost["frames"] = int(len(pooled["sphere_points"]))
    return {
        "task": problem.scene.active,
        "radius_m": float(problem.radius),
        "penetration_tolerance_m": first.penetration_tolerance,
        "mode": first.mode,
        "timestep_s": first.timestep,
        "waypoints": int(problem.n),
        "trajectories": trajectories,
        "query_cost_us_per_frame": cost,
    }


def _colour(label: str, i: int) -> str:
    return _COLOURS.get(label, _FALLBACK_COLOURS[i % len(_FALLBACK_COLOURS)])


def _save(fig: Any, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def plot_clearance(results: Mapping[str, ValidationResult], path: str | Path) -> Path:
    """Clearance over time: learned sphere (simulated and kinematic) and cylinder baseline.

    The costmap boundary is drawn at 0 and the penetration tolerance below it.
    """
    from matplotlib.figure import Figure

    first = next(iter(results.values()))
    tol = first.penetration_tolerance
    fig = Figure(figsize=(9.0, 6.4), layout="constrained")
    ax, ax_cyl = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    for i, (label, r) in enumerate(results.items()):
        c = _colour(label, i)
        ax.plot(
            r.times,
            r.clearance_sim,
            color=c,
            lw=2,
            label=f"{label}, simulated (min {r.summary['simulated_min_clearance_m']:+.3f} m)",
        )
        ax.plot(r.times, r.clearance_kinematic, color=c, lw=1, ls="--", label=f"{label}, planned")
        wp = r.waypoint_frames
        ax.plot(r.times[wp], r.clearance_kinematic[wp], "o", color=c, ms=3)
        ax_cyl.plot(
            r.times,
            r.cylinder_clearance_kinematic,
            color=c,
            lw=1.5,
            label=f"{label} (min {r.summary['cylinder_min_clearance_m']:+.3f} m)",
        )
    for a in (ax, ax_cyl):
        lo, hi = a.get_ylim()
        a.axhspan(min(lo, -2 * tol), 0.0, color="tab:red", alpha=0.08, lw=0)
        a.axhline(0.0, color="tab:red", lw=1.2)
        a.set_ylim(min(lo, -2 * tol), hi)
        a.grid(alpha=0.3)
    ax.axhline(-tol, color="tab:red", lw=1, ls=":")
    x0 = first.times[0]
    ax.annotate(
        f"costmap boundary (sphere r = {first.radius:.2f} m)",
        (x0, 0.0),
        xytext=(4, 3),
        textcoords="offset points",
        color="tab:red",
        fontsize=8,
        bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 1},
    )
    ax.annotate(
        f"penetration tolerance {tol * 1000:.0f} mm",
        (x0, -tol),
        xytext=(4, -11),
        textcoords="offset points",
        color="tab:red",
        fontsize=8,
        bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 1},
    )
    ax.set_ylabel("clearance to the learned sphere [m]")
    ax.set_title("Arm clearance to the costmap (negative = inside); dots: planner waypoints")
    ax.legend(fontsize=8, loc="upper right")
    ax_cyl.set_ylabel("cylinder baseline [m]")
    ax_cyl.set_xlabel("time [s]")
    ax_cyl.legend(fontsize=8, loc="upper right")
    return _save(fig, Path(path))


def plot_contact_force(results: Mapping[str, ValidationResult], path: str | Path) -> Path:
    """Contact force with the costmap sphere and tracking error over time."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 5.2), layout="constrained")
    ax_f, ax_e = fig.subplots(2, 1, sharex=True)
    for i, (label, r) in enumerate(results.items()):
        c = _colour(label, i)
        ax_f.plot(
            r.times,
            r.contact_force,
            color=c,
            lw=1.5,
            label=f"{label} (max {r.summary['max_contact_force_n']:.1f} N)",
        )
        ax_e.plot(
            r.times,
            r.tracking_error * 1000.0,
            color=c,
            lw=1.5,
            label=f"{label} (max {r.summary['max_tracking_error_rad'] * 1000:.1f} mrad)",
        )
    first = next(iter(results.values()))
    ax_f.set_title(f"Soft contact with the costmap sphere ({first.mode} playback)")
    ax_f.set_ylabel("normal contact force [N]")
    ax_e.set_ylabel("tracking error [mrad]")
    ax_e.set_title("Tracking error max over joints |q_sim - q_ref|", fontsize=10)
    ax_e.set_xlabel("time [s]")
    for a in (ax_f, ax_e):
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    return _save(fig, Path(path))


def plot_query_cost(results: Mapping[str, ValidationResult], path: str | Path) -> Path:
    """Per-frame cost of the sphere and the cylinder queries (box plot, log scale)."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    keys = QUERY_NAMES
    pooled = [np.concatenate([r.query_us[k] for r in results.values()]) for k in keys]
    fig = Figure(figsize=(9.0, 4.0), layout="constrained")
    ax = fig.subplots()
    ax.boxplot(pooled, showfliers=False, widths=0.4)
    ticks = {
        "sphere_points": "sphere\n(body points)",
        "cylinder_points": "cylinder\n(body points)",
        "cylinder_fit": "cylinder fit\n(part of it)",
        "sphere_geoms": "sphere\n(mj_geomDistance)",
        "cylinder_geoms": "cylinder\n(mj_geomDistance)",
        "kinematics": "arm kinematics\n(shared)",
    }
    ax.set_xticks(range(1, len(keys) + 1), [ticks[k] for k in keys], fontsize=8)
    for i, v in enumerate(pooled, start=1):
        ax.annotate(
            f"{np.median(v):.1f} µs",
            (i + 0.22, np.median(v)),
            xytext=(3, 0),
            textcoords="offset points",
            fontsize=8,
            va="center",
        )
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_ylabel("µs per frame")
    ax.set_title("Costmap query cost per frame: learned sphere vs cylinder baseline")
    ax.grid(alpha=0.3, axis="y")
    return _save(fig, Path(path))


def write_validation(
    out: str | Path, problem: PlanningProblem, results: Mapping[str, ValidationResult]
) -> dict[str, Path]:
    """Write ``validation.json`` and the plots into the directory ``out``.

    Returns:
        ``{"validation": ..., "clearance": ..., "contact_force": ..., "query_cost": ...}``.
    """
    if not results:
        raise InvalidParameterError("no validation results to write")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {
        "validation": atomic_write_json(
            out / "validation.json", validation_report(problem, results)
        ),
        "clearance": plot_clearance(results, out / "clearance.png"),
        "contact_force": plot_contact_force(results, out / "contact_force.png"),
        "query_cost": plot_query_cost(results, out / "query_cost.png"),
    }
    return {k: Path(v) for k, v in files.items()}
