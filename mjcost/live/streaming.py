"""Streaming execution: the arm replans every frame and is simulated while the person replays.

:func:`run_stream` reveals a :class:`mjcost.live.source.FrameSource` tick by tick to a
:class:`mjcost.live.prediction.HandPredictor`, replans with a
:class:`mjcost.live.receding.RecedingPlanner` and steps the position-servoed arm with ``mj_step``
(``ctrl`` ramps from one command to the next, with the servo's velocity feed-forward as in
:mod:`mjcost.check.validate`) while the *true* person is replayed through the mocap bodies, the
costmap sphere on the hand being a soft contact. Per tick it records the replan time and
iterations, the clearance of the simulated arm to the true sphere (the worst simulation step
of the tick), the penetration, the commanded and achieved configurations and the distance to
the goal. The run ends when the arm rests at the goal after the clip, or ``settle_s`` later.

:func:`oracle_comparison` puts the offline plan (which knew the future) beside it, with the same
metrics (:func:`motion_metrics`); :func:`write_stream_dir` writes ``stream.json``,
``trajectory.npz`` and the plots.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from irl.io import atomic_path, atomic_write_json
from mjcost.check.contact import measure_body
from mjcost.check.playback import interpolate_joints, sphere_clearance
from mjcost.errors import InvalidParameterError
from mjcost.live.prediction import HandPredictor, PredictorConfig
from mjcost.live.receding import MotionLimits, RecedingPlanner, StreamConfig, limit_step
from mjcost.live.source import FrameSource
from mjcost.plan.person import default_start
from mjcost.plan.planner import PlanningProblem, PlanOutcome

__all__ = [
    "StreamResult",
    "StreamStatus",
    "motion_metrics",
    "oracle_comparison",
    "plot_stream",
    "run_stream",
    "write_stream_dir",
]

_REST_SPEED = 0.02  # [rad/s] the command counts as at rest below this joint speed


class StreamStatus(enum.Enum):
    """Outcome of a streamed run (anything but REACHED is a failure)."""

    REACHED = "the goal was reached, the true sphere was respected and the deadlines were kept"
    TOUCHED_PERSON = "the simulated arm entered the true person's body (bone capsules)"
    PENETRATED = "the arm entered the true sphere deeper than penetration_tolerance_m"
    GOAL_MISSED = "the end effector ended farther than goal_tolerance_m from the goal"
    DEADLINE_MISSED = "more replans than max_deadline_miss_rate exceeded the budget"


@dataclasses.dataclass(frozen=True, eq=False)
class StreamResult:
    """A streamed run. K ticks, d joints.

    Attributes:
        times: (K,) [s] tick times (recording time).
        q_cmd: (K + 1, d) [rad] commands; row k + 1 is the one computed at tick k.
        q_sim: (K + 1, d) [rad] simulated joints at the tick times (row 0 the start).
        ee: (K + 1, 3) [m] simulated end effector.
        true_hand: (K + 1, 3) [m] the true sphere centre.
        predicted_centre: (K, 3) [m] centre predicted at tick k for ``k·dt + commit_s``.
        predicted_radius: (K,) [m] its inflated radius.
        clearance: (K,) [m] worst clearance of the simulated arm to the true sphere over tick k.
        replan_ms: (K,) [ms] replan wall time.
        records: Per-tick JSON-ready records.
        summary: JSON-ready summary (see :func:`run_stream`).
        goal_ee: (3,) [m] end effector at the goal configuration.
    """

    times: np.ndarray
    q_cmd: np.ndarray
    q_sim: np.ndarray
    ee: np.ndarray
    true_hand: np.ndarray
    predicted_centre: np.ndarray
    predicted_radius: np.ndarray
    clearance: np.ndarray
    replan_ms: np.ndarray
    records: list[dict[str, Any]]
    summary: dict[str, Any]
    goal_ee: np.ndarray

    @property
    def status(self) -> StreamStatus:
        """The run's status."""
        return StreamStatus[self.summary["status"]]


def motion_metrics(
    problem: PlanningProblem,
    times: np.ndarray,
    q_cmd: np.ndarray,
    ee: np.ndarray,
    clearance: np.ndarray,
    goal_ee: np.ndarray,
    tolerance_m: float,
) -> dict[str, Any]:
    """Clearance, path length, time to goal and jerk of an executed motion, one way for all.

    Args:
        problem: Unused but for the time origin ``problem.times[0]``.
        times: (K,) [s] sample times (uniform).
        q_cmd: (K, d) [rad] commanded joints at those times (jerk).
        ee: (K, 3) [m] achieved end effector (path length, goal).
        clearance: (K,) [m] clearance to the true sphere.
        goal_ee: (3,) [m] the goal end-effector position.
        tolerance_m: [m] goal tolerance.
    """
    dt = float(times[1] - times[0])
    dist = np.linalg.norm(ee - goal_ee, axis=1)
    outside = np.flatnonzero(dist > tolerance_m)
    if outside.size == 0:
        reach = float(times[0] - problem.times[0])
    elif outside[-1] + 1 < len(times):
        reach = float(times[outside[-1] + 1] - problem.times[0])
    else:
        reach = None  # never stays at the goal
    jerk = np.diff(q_cmd, n=3, axis=0) / dt**3
    return {
        "min_clearance_m": float(clearance.min()),
        "max_penetration_m": float(max(0.0, -clearance.min())),
        "path_length_m": float(np.sum(np.linalg.norm(np.diff(ee, axis=0), axis=1))),
        "time_to_goal_s": reach,
        "goal_error_m": float(dist[-1]),
        "mean_sq_jerk": float(np.mean(jerk**2)) if len(jerk) else 0.0,
    }


def run_stream(
    problem: PlanningProblem,
    source: FrameSource,
    goal_q: npt.ArrayLike,
    *,
    q_start: npt.ArrayLike | None = None,
    config: StreamConfig | None = None,
    limits: MotionLimits | None = None,
    predictor: PredictorConfig | None = None,
    startup: bool = True,
) -> StreamResult:
    """Replan at ``config.rate_hz`` around a streamed person and simulate the arm.

    The arm starts at rest at ``q_start`` (default home) at ``problem.times[0]`` and aims to
    arrive at ``goal_q`` at ``problem.times[-1]``; frames up to each tick are revealed. With
    ``startup``, before the arm moves, one full plan (:meth:`PlanningProblem.plan`, with its
    initialisations and restarts) is made against the person as predicted from the frames seen
    so far; it seeds the first replan. Its time is ``startup_ms``, outside the per-tick budget.

    Returns:
        The :class:`StreamResult`. Its ``summary`` holds ``replan_ms_p50``, ``replan_ms_p95``,
        ``replan_ms_max``, ``deadline_misses`` (and ``deadline_miss_rate``),
        ``max_penetration_m``, ``frames_in_costmap`` (ticks with the arm inside the true
        sphere), ``frames_deeper_than_tolerance``, ``goal_error_m``, ``time_to_goal_s``,
        ``path_length_m``, ``mean_sq_jerk``, ``fallbacks`` (counts by kind), ``untracked_frames``,
        ``max_velocity_ratio`` / ``max_acceleration_ratio`` (commanded over limit, <= 1),
        ``startup_ms``,
        ``status`` and ``status_message``.

    Raises:
        InvalidParameterError: The budget cannot fit one iteration (names ``--budget-ms``),
            bad ``goal_q``/``q_start``, or the stream never shows the hand by the start.
    """
    cfg = StreamConfig() if config is None else config
    scene = problem.scene
    m, d = scene.model, scene.data
    q = np.array(default_start(problem) if q_start is None else q_start, dtype=float)
    hand_predictor = HandPredictor(predictor)
    t_start, t_end = float(problem.times[0]), float(problem.times[-1])
    planner = RecedingPlanner(problem, goal_q, t_end, hand_predictor, cfg, limits)
    lim = planner.limits
    if q.shape != lim.velocity.shape:
        raise InvalidParameterError(f"q_start must have shape {lim.velocity.shape}")
    iteration_s = planner.check_budget(q)
    dt = cfg.dt
    n_sub = max(1, math.ceil(dt / float(m.opt.timestep) - 1e-9))
    h = dt / n_sub
    n_ticks = int(math.floor((t_end + cfg.settle_s - t_start) / dt + 1e-9)) + 1
    grid = t_start + np.arange(n_ticks * n_sub + 1) * h
    truth = problem.replay.sample(grid)  # the true person (never shown to the planner)
    goal_ee = problem.ee_positions(planner.goal_q)[0]
    act, qadr = scene.arm_actuator_ids, scene.arm_qpos_adr
    # an arm without a position servo on every joint (motors) is moved kinematically
    servo = bool(np.all(act >= 0))
    lead = -m.actuator_biasprm[act, 2] / m.actuator_gainprm[act, 0] if servo else 0.0  # kv/kp
    radius = problem.radius

    frames = iter(source)
    pending = next(frames, None)
    last_frame_t = -np.inf
    while pending is not None and pending.time <= t_start + 1e-9:  # the past, before the start
        hand_predictor.update(pending)
        planner.observe_body(pending.joints, pending.valid)
        last_frame_t = pending.time
        pending = next(frames, None)
    if not hand_predictor.has_estimate:
        raise InvalidParameterError(
            f"the stream shows no tracked hand up to the start ({t_start:.3f} s): nothing to "
            "keep the costmap around"
        )

    startup_ms = 0.0
    if startup:
        t0 = time.perf_counter()
        seen = hand_predictor.predict(t_start, problem.times, cfg.horizon_s).centres
        true_hand, true_body = problem.hand, problem.body_joints
        problem.hand = seen  # causal: what the frames up to the start say
        held = planner._body_at(problem.n)
        problem.body_joints = true_body if held is None else held
        try:
            first = problem.plan(q_start=q, goal_q=planner.goal_q, rng=np.random.default_rng(0))
        finally:
            problem.hand, problem.body_joints = true_hand, true_body
        planner.seed(problem.times, first.optimized)
        startup_ms = (time.perf_counter() - t0) * 1e3

    q_cmd = [q.copy()]
    q_sim = np.empty((n_ticks * n_sub + 1, len(q)))
    records: list[dict[str, Any]] = []
    pred_c, pred_r, clear, ms = [], [], [], []
    v = np.zeros_like(q)
    saved_step = m.opt.timestep
    wall = time.perf_counter()
    ended = False
    k_done = 0
    try:
        m.opt.timestep = h
        mujoco.mj_resetData(m, d)
        scene.set_arm_q(q)
        mujoco.mj_forward(m, d)
        q_sim[0] = d.qpos[qadr]
        for k in range(n_ticks):
            now = t_start + k * dt
            fresh = False
            while pending is not None and pending.time <= now + 1e-9:
                hand_predictor.update(pending)
                planner.observe_body(pending.joints, pending.valid)
                last_frame_t, fresh = pending.time, True
                pending = next(frames, None)
            if pending is None and not fresh and not ended and now > last_frame_t:
                hand_predictor.end()
                ended = True
            rp = planner.replan(now, q)
            q_next, v_next = limit_step(q, v, rp.target, dt, lim)
            a_cmd = (v_next - v) / dt
            for s in range(n_sub):
                i = k * n_sub + s
                scene.set_human_frame(truth, i)
                if servo:
                    d.ctrl[act] = q + (s / n_sub) * (q_next - q) + lead * v_next
                    mujoco.mj_step(m, d)
                else:
                    d.qpos[qadr] = q + ((s + 1) / n_sub) * (q_next - q)
                    mujoco.mj_forward(m, d)
                q_sim[i + 1] = d.qpos[qadr]
            rows = slice(k * n_sub + 1, (k + 1) * n_sub + 1)
            c = float(sphere_clearance(problem, q_sim[rows], truth.hand[rows]).min())
            q, v = q_next, v_next
            q_cmd.append(q.copy())
            ee = problem.ee_positions(q_sim[rows.stop - 1])[0]
            goal_dist = float(np.linalg.norm(ee - goal_ee))
            pred_c.append(rp.prediction_centre)
            pred_r.append(rp.prediction_radius)
            clear.append(c)
            ms.append(rp.seconds * 1e3)
            records.append(
                {
                    "time_s": round(now, 6),
                    "replan_ms": round(rp.seconds * 1e3, 4),
                    "iterations": rp.iterations,
                    "chomp_status": rp.status.name,
                    "deadline_miss": bool(rp.seconds * 1e3 > cfg.budget_ms),
                    "fallback": rp.fallback.name,
                    "track": rp.track.name,
                    "waypoints": len(rp.times),
                    "commit_penetration_predicted_m": round(rp.commit_penetration_m, 6),
                    "clearance_true_m": round(c, 6),
                    "penetration_true_m": round(max(0.0, -c), 6),
                    "true_hand_m": [round(float(x), 5) for x in truth.hand[rows.stop - 1]],
                    "predicted_centre_m": [round(float(x), 5) for x in rp.prediction_centre],
                    "predicted_radius_m": round(rp.prediction_radius, 5),
                    "speed_margin_m": round(rp.speed_margin_m, 5),
                    "q_cmd_rad": [round(float(x), 6) for x in q],
                    "q_sim_rad": [round(float(x), 6) for x in q_sim[rows.stop - 1]],
                    "max_velocity_ratio": round(float(np.max(np.abs(v) / lim.velocity)), 5),
                    "max_acceleration_ratio": round(
                        float(np.max(np.abs(a_cmd) / lim.acceleration)), 5
                    ),
                    "goal_distance_m": round(goal_dist, 6),
                }
            )
            k_done = k + 1
            at_rest = float(np.max(np.abs(v))) < _REST_SPEED  # the command has come to rest
            if now >= t_end and goal_dist < cfg.goal_tolerance_m and at_rest:
                break
    finally:
        m.opt.timestep = saved_step
        scene.reset()
    sim_seconds = time.perf_counter() - wall

    K = k_done
    times = t_start + np.arange(K) * dt
    q_sim_t = q_sim[: K * n_sub + 1 : n_sub]  # (K + 1, d) at the tick times
    q_cmd_a = np.asarray(q_cmd)
    ee_t = problem.ee_positions(q_sim_t)
    hand_t = truth.hand[: K * n_sub + 1 : n_sub]
    clear_a, ms_a = np.asarray(clear), np.asarray(ms)
    metrics = motion_metrics(
        problem,
        np.r_[times, times[-1] + dt],
        q_cmd_a,
        ee_t,
        np.r_[clear_a, clear_a[-1]],
        goal_ee,
        cfg.goal_tolerance_m,
    )
    misses = int(np.count_nonzero(ms_a > cfg.budget_ms))
    fallbacks: dict[str, int] = {}
    tracks: dict[str, int] = {}
    for r in records:
        fallbacks[r["fallback"]] = fallbacks.get(r["fallback"], 0) + 1
        tracks[r["track"]] = tracks.get(r["track"], 0) + 1
    pen = np.maximum(-clear_a, 0.0)
    # the arm's geoms against the true person's capsules (MuJoCo's distances), at every step
    steps = slice(0, K * n_sub + 1)
    body = measure_body(scene, problem.distance, q_sim[steps], truth.joints[steps]).summary()
    summary: dict[str, Any] = {
        **body,
        "body": problem.person.mode,
        "body_margin_m": problem.person.margin,
        "frames": K,
        "rate_hz": cfg.rate_hz,
        "budget_ms": cfg.budget_ms,
        "horizon_s": cfg.horizon_s,
        "commit_s": cfg.commit_s,
        "radius_m": float(radius),
        "replan_ms_p50": float(np.percentile(ms_a, 50)),
        "replan_ms_p95": float(np.percentile(ms_a, 95)),
        "replan_ms_max": float(ms_a.max()),
        "deadline_misses": misses,
        "deadline_miss_rate": misses / K,
        "iteration_ms_measured": iteration_s * 1e3,
        "startup_ms": startup_ms,
        "iterations_mean": float(np.mean([r["iterations"] for r in records])),
        "max_penetration_m": float(pen.max()),
        "frames_in_costmap": int(np.count_nonzero(clear_a < 0)),
        "frames_deeper_than_tolerance": int(np.count_nonzero(pen > cfg.penetration_tolerance_m)),
        "penetration_tolerance_m": cfg.penetration_tolerance_m,
        "goal_tolerance_m": cfg.goal_tolerance_m,
        "fallbacks": fallbacks,
        "tracks": tracks,
        "untracked_frames": sum(v for k, v in tracks.items() if k != "OBSERVED"),
        "recording_shorter_than_horizon": bool(problem.replay.duration - t_start < cfg.horizon_s),
        "max_velocity_ratio": max(r["max_velocity_ratio"] for r in records),
        "max_acceleration_ratio": max(r["max_acceleration_ratio"] for r in records),
        "sim_seconds": sim_seconds,
        **metrics,
    }
    if problem.person.active and summary["body_max_depth_m"] > 0:
        status = StreamStatus.TOUCHED_PERSON
    elif summary["max_penetration_m"] > cfg.penetration_tolerance_m:
        status = StreamStatus.PENETRATED
    elif summary["goal_error_m"] > cfg.goal_tolerance_m:
        status = StreamStatus.GOAL_MISSED
    elif summary["deadline_miss_rate"] > cfg.max_deadline_miss_rate:
        status = StreamStatus.DEADLINE_MISSED
    else:
        status = StreamStatus.REACHED
    summary["status"] = status.name
    summary["status_message"] = status.value
    return StreamResult(
        times=times,
        q_cmd=q_cmd_a,
        q_sim=q_sim_t,
        ee=ee_t,
        true_hand=hand_t,
        predicted_centre=np.asarray(pred_c),
        predicted_radius=np.asarray(pred_r),
        clearance=clear_a,
        replan_ms=ms_a,
        records=records,
        summary=summary,
        goal_ee=goal_ee,
    )


def oracle_comparison(
    problem: PlanningProblem, outcome: PlanOutcome, result: StreamResult, tolerance_m: float
) -> dict[str, Any]:
    """The offline plan (which knew the future) simulated, beside the streamed run.

    The offline trajectory is played with :func:`mjcost.check.validate.validate_trajectory`
    (``mj_step``, same servos) and measured at the streamed run's tick rate with
    :func:`motion_metrics`, like the streamed one.

    Returns:
        ``{"offline": {...}, "stream": {...}, "ratios": {...}}`` with ``min_clearance_m``,
        ``max_penetration_m``, ``path_length_m``, ``time_to_goal_s``, ``goal_error_m``,
        ``mean_sq_jerk``; ratios are stream / offline for path length, time to goal and jerk.
    """
    from mjcost.check.validate import validate_trajectory

    val = validate_trajectory(problem, outcome.optimized, label="offline")
    dt = float(result.times[1] - result.times[0]) if len(result.times) > 1 else 1 / 30
    t = np.arange(problem.times[0], problem.times[-1] + 1e-9, dt)
    k = np.clip(np.searchsorted(val.times, t), 0, len(val.times) - 1)
    q_sim = val.q_sim[k]
    q_cmd = interpolate_joints(problem.times, outcome.optimized, t, "cubic")
    ee = problem.ee_positions(q_sim)
    offline = motion_metrics(
        problem, t, q_cmd, ee, val.clearance_sim[k], result.goal_ee, tolerance_m
    )
    offline["min_clearance_m"] = float(val.clearance_sim.min())  # every simulation step
    offline["max_penetration_m"] = float(max(0.0, -val.clearance_sim.min()))
    offline["status"] = outcome.metrics["optimized"]["status"]
    offline["plan_time_s"] = outcome.metrics["optimized"]["plan_time_s"]
    keys = (
        "min_clearance_m",
        "max_penetration_m",
        "path_length_m",
        "time_to_goal_s",
        "goal_error_m",
        "mean_sq_jerk",
    )
    stream = {k: result.summary[k] for k in keys}

    def ratio(key: str) -> float | None:
        a, b = stream[key], offline[key]
        return None if a is None or b is None or b <= 0 else float(a / b)

    return {
        "offline": offline,
        "stream": stream,
        "ratios": {k: ratio(k) for k in ("path_length_m", "time_to_goal_s", "mean_sq_jerk")},
    }


def plot_stream(
    result: StreamResult, path: str | Path, *, oracle_clearance: np.ndarray | None = None
) -> Path:
    """Clearance to the true sphere and replan time over time, with the budget."""
    from matplotlib.figure import Figure

    s = result.summary
    fig = Figure(figsize=(9.0, 6.4), layout="constrained")
    ax, ax_t = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    ax.plot(result.times, result.clearance, lw=2, color="tab:blue", label="streamed (simulated)")
    if oracle_clearance is not None:
        ax.plot(*oracle_clearance, lw=1, ls="--", color="tab:gray", label="offline oracle")
    tol = s["penetration_tolerance_m"]
    ax.axhline(0.0, color="tab:red", lw=1.2)
    ax.axhline(-tol, color="tab:red", lw=1, ls=":", label=f"tolerance {tol * 1e3:.0f} mm")
    lo, hi = ax.get_ylim()
    ax.axhspan(min(lo, -2 * tol), 0.0, color="tab:red", alpha=0.08, lw=0)
    ax.set_ylim(min(lo, -2 * tol), hi)
    ax.set_ylabel("clearance to the true sphere [m]")
    ax.set_title(
        f"Streamed at {s['rate_hz']:g} Hz: max penetration {s['max_penetration_m'] * 1e3:.1f} mm, "
        f"goal error {s['goal_error_m'] * 1e3:.1f} mm, {s['status']}"
    )
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    ax_t.plot(result.times, result.replan_ms, lw=1.2, color="tab:purple", label="replan time")
    ax_t.axhline(s["budget_ms"], color="tab:red", lw=1, ls="--", label="budget")
    ax_t.set_ylabel("replan [ms]")
    ax_t.set_xlabel("time [s]")
    ax_t.set_title(
        f"p50 {s['replan_ms_p50']:.1f} ms, p95 {s['replan_ms_p95']:.1f} ms, "
        f"{s['deadline_misses']} deadline misses of {s['frames']}",
        fontsize=10,
    )
    ax_t.legend(fontsize=8, loc="upper right")
    ax_t.grid(alpha=0.3)
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def write_stream_dir(
    out: str | Path,
    result: StreamResult,
    *,
    oracle: dict[str, Any] | None = None,
    scenario: dict[str, Any] | None = None,
) -> dict[str, Path]:
    """Write ``stream.json``, ``trajectory.npz`` and ``stream.png`` (all atomically).

    Returns:
        ``{"stream": ..., "trajectory": ..., "plot": ...}``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {
        "stream": out / "stream.json",
        "trajectory": out / "trajectory.npz",
        "plot": out / "stream.png",
    }
    with atomic_path(files["trajectory"]) as tmp:
        np.savez(
            tmp,
            t=np.r_[result.times, result.times[-1] + (result.times[1] - result.times[0])]
            if len(result.times) > 1
            else result.times,
            q=result.q_cmd,
            q_sim=result.q_sim,
            ee=result.ee,
            true_hand=result.true_hand,
            predicted_centre=result.predicted_centre,
            predicted_radius=result.predicted_radius,
            clearance=result.clearance,
            replan_ms=result.replan_ms,
        )
    atomic_write_json(
        files["stream"],
        {
            "summary": result.summary,
            "oracle": oracle,
            "scenario": scenario,
            "frames": result.records,
        },
    )
    plot_stream(result, files["plot"])
    return files
