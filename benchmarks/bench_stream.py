"""Streaming benchmark: replanning at 30 Hz around a person revealed frame by frame.

A fixed, seeded set of recordings (``irl.data.synth``, three radii; half of them clean — no sensor
dropouts — and half messy: the generator's dropouts plus this file's own perturbations: h's
hand untracked for a run of frames, extra jitter, and h's hand reaching towards the arm midway)
is streamed with the default settings (``mjcost stream``: 33 ms budget, 1 s horizon). For each:

* the streamed run, simulated with ``mj_step``: replan times, deadline misses, max penetration
  of the *true* sphere, frames deeper than 1 cm, goal error;
* the offline oracle (``mjcost plan``, which knows the future), simulated the same way;
  all three start at home, or at a perturbed home when home is inside the costmap at the
  start (as in ``bench_plan.py``: every plan would fail by construction);
* a naive causal baseline: plan once on the first frame (the person assumed to stay as first
  seen) and execute it blind;
* the hand prediction error (hold / constant velocity / damped velocity) at several look-aheads
  and how often the inflated sphere covers it.

A recording in which the true sphere enters the arm's immovable points (its base, the first
link's axis: :meth:`PlanningProblem.blocked_by_costmap` deeper than the 1 cm tolerance) cannot
meet the penetration target with any motion; such recordings are counted, and the targets are
printed over all recordings and over the others. The path ratio is a comparison with a plan
that works: it is printed over the recordings where the oracle itself met the penetration and
goal targets, and over all.

The person's body (issue 21): the stream keeps the latest tracked pose's capsules (+
``body_margin``) out of its plans, committed check and retreat; every run is judged with
MuJoCo's geom distances of the simulated arm against the true person's capsules
(``body_*`` in ``stream.json``). Rows: streams that touch the person, REACHED streams that touch
it (target 0), the offline oracle's executed plan measured the same way, and the recordings
blocked by the person from the geometry (its capsules cover the arm's immovable points).

Targets (issue 13): replan p95 <= 33 ms, deadline misses <= 1 % of frames, max penetration
<= 1 cm and 0 frames deeper in >= 95 % of recordings, goal (<= 2 cm) reached in >= 95 %, path
length <= 1.3x the offline oracle.

Run by hand: ``.venv/bin/python benchmarks/bench_stream.py [--recordings 24] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from irl.data.demos import two_person_demo
from irl.data.recording import Recording
from irl.data.synth import synth_recording
from mjcost.check.contact import measure_body
from mjcost.check.validate import validate_trajectory
from mjcost.live.prediction import MODELS, PredictorConfig, prediction_errors
from mjcost.live.source import HAND_JOINT, RecordingStream
from mjcost.live.streaming import oracle_comparison, run_stream
from mjcost.plan.person import blocked_by_body, joints_at
from mjcost.plan.planner import PlanningProblem
from mjcost.plan.scenario import DEFAULT_BASE_HEIGHT_OFFSET
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene

sys.path.insert(0, str(Path(__file__).parent))
from bench_plan import start_clear  # noqa: E402

_RADII = (0.2, 0.35, 0.5)
_HAND_CHAIN = (10, 11, 23, 24)  # WristRight, HandRight, HandTipRight, ThumbRight


def messy(rec: Recording, human: int, robot: int, rng: np.random.Generator) -> Recording:
    """Perturb a recording: h's hand untracked for 3-8 frames, 4 mm extra jitter on h, and h's
    hand reaching 5-15 cm towards r's hand over the middle of the clip (min-jerk, back
    half-way)."""
    xyz, tracking = rec.xyz.copy(), rec.tracking.copy()
    n = rec.n_frames
    xyz[:, human] += rng.normal(0.0, 0.004, xyz[:, human].shape)
    # a reach of h's hand towards r's (camera space), up and back over the middle of the clip
    towards = np.nanmean(xyz[:, robot, HAND_JOINT] - xyz[:, human, HAND_JOINT], axis=0)
    towards /= max(float(np.linalg.norm(towards)), 1e-9)
    t = np.arange(n) / n
    lo, hi = rng.uniform(0.2, 0.4), rng.uniform(0.6, 0.8)
    s = np.clip((t - lo) / (hi - lo), 0.0, 1.0)
    bump = np.sin(np.pi * s) ** 2 * rng.uniform(0.05, 0.15)  # (F,) [m]
    for j in _HAND_CHAIN:
        xyz[:, human, j] += bump[:, None] * towards
    first = int(rng.integers(5, max(6, n - 10)))
    lost = slice(first, min(n, first + int(rng.integers(3, 9))))
    tracking[lost, human, HAND_JOINT] = 0
    xyz[lost, human, HAND_JOINT] = 0.0  # the SDK reports zeros for a lost joint
    return Recording(
        xyz=xyz,
        tracking=tracking,
        present=rec.present,
        body_ids=rec.body_ids,
        fps=rec.fps,
        name=rec.name,
        extra=rec.extra,
    )


def recordings(n: int, seed: int):
    """Yield ``(index, kind, radius, recording, human, robot)``."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        radius = _RADII[i % 3]
        kind = "clean" if (i // 3) % 2 == 0 else "messy"
        if kind == "clean":
            rec = synth_recording(radius, rng, p_untracked=0.0, p_dropped=0.0, p_spurious=0.0)
        else:
            rec = synth_recording(radius, rng)
        demo = two_person_demo(rec)
        h, r = demo.human_body, demo.robot_body
        if kind == "messy":
            rec = messy(rec, h, r, rng)
        yield i, kind, radius, rec, h, r


def clear_start(problem: PlanningProblem, rng: np.random.Generator) -> np.ndarray:
    """Home, or (as in bench_plan.py) a perturbed home when home starts inside the costmap,
    where every plan fails by construction."""
    home = problem.scene.home_q
    if start_clear(problem, home):
        return home
    for _ in range(100):
        q = np.clip(home + rng.uniform(-0.6, 0.6, len(home)), problem.lower, problem.upper)
        if start_clear(problem, q):
            return q
    return home


def naive_plan_once(problem: PlanningProblem, start: np.ndarray, goal: np.ndarray) -> dict:
    """Plan on the first frame (the person held as first seen), execute blind, measure truth."""
    true_hand = problem.hand
    problem.hand = np.tile(true_hand[0], (problem.n, 1))
    try:
        out = problem.plan(q_start=start, goal_q=goal, rng=np.random.default_rng(0))
    finally:
        problem.hand = true_hand
    val = validate_trajectory(problem, out.optimized, label="naive")
    ee = problem.ee_positions(out.optimized[-1])[0]
    return {"max_penetration_m": val.summary["simulated_max_penetration_m"], "goal_ee": ee}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, default=24)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rows, streams = [], []
    wall = time.perf_counter()
    for i, kind, radius, rec, h, r in recordings(args.recordings, args.seed):
        placement = Placement.default(rec, h, r, base_height_offset=DEFAULT_BASE_HEIGHT_OFFSET)
        replay = HumanReplay(rec, h, r, placement)
        scene = build_scene(radius, placement=placement)
        problem = PlanningProblem(scene, replay, replay.time_grid(64))
        start = clear_start(problem, np.random.default_rng(1000 + i))
        offline = problem.plan(q_start=start)
        blocked = problem.blocked_by_costmap()
        by_person = blocked_by_body(problem)[0] > 0
        t_off, q_off, _, _ = offline.timing.dense()
        off_body = measure_body(
            scene, problem.distance, q_off, joints_at(problem, problem.times[0] + t_off)
        ).max_depth_m
        res = run_stream(problem, RecordingStream(replay), offline.goal.q, q_start=start)
        tol = res.summary["goal_tolerance_m"]
        cmp = oracle_comparison(problem, offline, res, tol)
        naive = naive_plan_once(problem, start, offline.goal.q)
        s, off = res.summary, cmp["offline"]
        naive_goal = float(np.linalg.norm(naive["goal_ee"] - res.goal_ee))
        streams.append(list(RecordingStream(replay)))
        row = {
            "kind": kind,
            "radius": radius,
            "frames": s["frames"],
            "ms": res.replan_ms,
            "misses": s["deadline_misses"],
            "pen": s["max_penetration_m"],
            "deep": s["frames_deeper_than_tolerance"],
            "goal": s["goal_error_m"],
            "path_ratio": cmp["ratios"]["path_length_m"],
            "off_pen": off["max_penetration_m"],
            "off_goal": off["goal_error_m"],
            "naive_pen": naive["max_penetration_m"],
            "naive_goal": naive_goal,
            "fallbacks": s["fallbacks"],
            "untracked": s["untracked_frames"],
            "blocked": blocked > s["penetration_tolerance_m"],
            "by_person": by_person,
            "body": s["body_max_depth_m"],
            "reached": s["status"] == "REACHED",
            "off_body": off_body,
            "off_success": offline.success,
        }
        rows.append(row)
        ratio = "  n/a" if row["path_ratio"] is None else f"{row['path_ratio']:5.2f}"
        print(
            f"{i:3d} {kind:5s} R={radius:.2f} {s['frames']:4d} fr  replan p50 "
            f"{s['replan_ms_p50']:5.1f} p95 {s['replan_ms_p95']:5.1f} ms  miss {s['deadline_misses']:3d}  "
            f"pen {s['max_penetration_m'] * 1e3:5.1f} mm (offline {off['max_penetration_m'] * 1e3:5.1f}, "
            f"naive {naive['max_penetration_m'] * 1e3:6.1f})  goal {s['goal_error_m'] * 1e3:6.1f} mm "
            f"(offline {off['goal_error_m'] * 1e3:5.1f})  path x{ratio}  {s['status']}  "
            f"body {s['body_max_depth_m'] * 1e3:5.1f} mm (offline {off_body * 1e3:5.1f})  "
            f"fallbacks {s['fallbacks']}"
            + ("  BLOCKED" if row["blocked"] else "")
            + ("  BLOCKED-BY-PERSON" if by_person else ""),
            flush=True,
        )

    n = len(rows)
    ms = np.concatenate([r["ms"] for r in rows])
    frames = sum(r["frames"] for r in rows)
    misses = sum(r["misses"] for r in rows)
    pen_ok = np.array([r["pen"] <= 0.01 and r["deep"] == 0 for r in rows])
    goal_ok = np.array([r["goal"] <= 0.02 for r in rows])
    off_pen_ok = np.array([r["off_pen"] <= 0.01 for r in rows])
    off_goal_ok = np.array([r["off_goal"] <= 0.02 for r in rows])
    free = ~np.array([r["blocked"] for r in rows])
    has_ratio = np.array([r["path_ratio"] is not None for r in rows])
    ratios = np.array([r["path_ratio"] for r in rows if r["path_ratio"] is not None])
    works = has_ratio & off_pen_ok & off_goal_ok
    ratios_ok = np.array([r["path_ratio"] for r, w in zip(rows, works, strict=True) if w])
    naive_pen_ok = np.array([r["naive_pen"] <= 0.01 for r in rows])
    naive_goal_ok = np.array([r["naive_goal"] <= 0.02 for r in rows])
    kinds = {k: sum(r["kind"] == k for r in rows) for k in ("clean", "messy")}
    print(
        f"\nrecordings: {n} ({kinds['clean']} clean, {kinds['messy']} messy; radii "
        f"{', '.join(f'{x:g}' for x in _RADII)} m), {frames} streamed frames, "
        f"{time.perf_counter() - wall:.0f} s wall; {int((~free).sum())} blocked (the sphere "
        "enters the arm's immovable points deeper than 1 cm: no motion can meet the target)"
    )
    print("| metric | streamed | offline oracle | naive: plan once, blind | target |")
    print("|---|---|---|---|---|")
    print(
        f"| replan time p50 / p95 / max [ms] | {np.percentile(ms, 50):.1f} / "
        f"{np.percentile(ms, 95):.1f} / {ms.max():.1f} | – | – | p95 <= 33 |"
    )
    print(
        f"| deadline misses (> 33 ms) | {misses} of {frames} ({misses / frames * 100:.1f} %) | – | – "
        "| <= 1 % |"
    )
    print(
        f"| recordings with max penetration <= 1 cm and 0 frames deeper | "
        f"{pen_ok.mean() * 100:.0f} % | {off_pen_ok.mean() * 100:.0f} % | "
        f"{naive_pen_ok.mean() * 100:.0f} % | >= 95 % |"
    )
    if not free.all() and free.any():
        print(
            f"| the same, {int(free.sum())} recordings not blocked | "
            f"{pen_ok[free].mean() * 100:.0f} % | {off_pen_ok[free].mean() * 100:.0f} % | "
            f"{naive_pen_ok[free].mean() * 100:.0f} % | >= 95 % |"
        )
    print(
        f"| worst max penetration [mm] | {max(r['pen'] for r in rows) * 1e3:.1f} | "
        f"{max(r['off_pen'] for r in rows) * 1e3:.1f} | {max(r['naive_pen'] for r in rows) * 1e3:.1f} "
        "| <= 10 |"
    )
    print(
        f"| goal reached (<= 2 cm) | {goal_ok.mean() * 100:.0f} % | {off_goal_ok.mean() * 100:.0f} % "
        f"| {naive_goal_ok.mean() * 100:.0f} % (planned end) | >= 95 % |"
    )
    if ratios_ok.size:
        print(
            f"| path length / oracle, median (max), {ratios_ok.size} recordings where the oracle "
            f"met the targets | {np.median(ratios_ok):.2f} ({ratios_ok.max():.2f}) | 1 | – | "
            "<= 1.3 |"
        )
    if ratios.size:
        print(
            f"| path length / oracle, median (max), all {ratios.size} | {np.median(ratios):.2f} "
            f"({ratios.max():.2f}) | 1 | – | |"
        )
    body = np.array([r["body"] for r in rows])
    off_body = np.array([r["off_body"] for r in rows])
    reached = np.array([r["reached"] for r in rows])
    off_ok = np.array([r["off_success"] for r in rows])
    print(
        f"| runs that touch the person (MuJoCo geoms vs bones), max depth [mm] | "
        f"{int((body > 0).sum())}, {body.max() * 1e3:.1f} | {int((off_body > 0).sum())}, "
        f"{off_body.max() * 1e3:.1f} | – | 0 |"
    )
    print(
        f"| REACHED (streamed) / SUCCESS (oracle) that touch the person | "
        f"{int((reached & (body > 0)).sum())} of {int(reached.sum())} | "
        f"{int((off_ok & (off_body > 0)).sum())} of {int(off_ok.sum())} | – | 0 |"
    )
    print(
        f"| recordings blocked by the person (geometry) | "
        f"{sum(r['by_person'] for r in rows)} | | | |"
    )
    print(
        f"| fallback ticks (previous / retreat / stop) | "
        f"{sum(r['fallbacks'].get('PREVIOUS', 0) for r in rows)} / "
        f"{sum(r['fallbacks'].get('RETREAT', 0) for r in rows)} / "
        f"{sum(r['fallbacks'].get('STOP', 0) for r in rows)} | – | – | |"
    )

    print("\nhand prediction error on these recordings [mm], median / p95, and inflation coverage")
    look = (0.1, 0.3, 0.5, 1.0)
    print("| model | " + " | ".join(f"{a:g} s ahead" for a in look) + " |")
    print("|---|" + "---|" * len(look))
    for model in MODELS:
        cfg = PredictorConfig(model=model)
        err = prediction_errors(streams, look, cfg)
        cells = []
        for a in look:
            e = err[a]
            cover = np.mean(e <= min(cfg.sigma_max_m, cfg.sigma0_m + cfg.sigma_rate_m_s * a))
            cells.append(
                f"{np.median(e) * 1e3:.1f} / {np.percentile(e, 95) * 1e3:.1f} ({cover * 100:.0f} %)"
            )
        print(f"| {model} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
