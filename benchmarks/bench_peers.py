"""Peer benchmark: mjcost's CHOMP beside OMPL's RRTConnect, same problems, one run, one table.

The scenarios are ``bench_plan.py``'s (seeded synthetic recordings, the built-in 7-DOF arm, the
person's body as an obstacle), reachable and not blocked by the costmap or the person. For each,
mjcost plans first (``PlanningProblem.plan``: goal IK, CHOMP, timing, executed check); OMPL then
plans from the same start to the same goal configuration:

* RRTConnect (``ompl`` from PyPI, nanobind bindings) with ``simplifySolution``, 1 s budget,
  validity checking resolution 1 %; validity = the static obstacles + the person's body
  (capsules + ``body_margin``) + the costmap sphere(s), in two models of a moving person:
  ``frozen`` (the scene at t = 0) and ``all times`` (clear at every waypoint time at once: the
  union over the clip, conservative);
* its path is resampled to the planner's waypoints by arc length, timed by the same toppra
  timing and judged by the same executed-timing check at the true times
  (``PlanningProblem._execute`` and :func:`mjcost.plan.verdict.judge`), like CHOMP's plans.

Also a body-blind CHOMP (``[human] body = "ignore"``, the paper's setting) judged with the body.
Per planner: success, time p50 / p95 (end to end for CHOMP; OMPL: solve + simplify + timing
and check, the goal configuration given), end-effector path length, mean squared jerk of the
executed spline, min clearance to the person's capsules. The OMPL validity callback is Python
(tens of µs per state): its times include that.

Run by hand: ``.venv/bin/python benchmarks/bench_peers.py [--scenarios 28] [--seed 11]``
(needs the ``bench`` extra: ``pip install -e .[bench]``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from bench_plan import scenarios  # noqa: E402

from mjcost.plan.person import person_field  # noqa: E402
from mjcost.plan.planner import PlanningProblem  # noqa: E402
from mjcost.plan.verdict import DEFAULT_GOAL_TOLERANCE, judge  # noqa: E402
from mjcost.sim.body import PersonBody  # noqa: E402
from mjcost.sim.signed_distance import spheres_signed_distance  # noqa: E402


def validity(problem: PlanningProblem, model: str):
    """A state validity callable ``q -> bool`` of the problem's obstacles in ``model``."""
    ks = [0] if model == "frozen" else list(range(problem.n))
    centres = problem.centers[ks]  # (K, S, 3)
    joints = problem.body_joints[ks]  # (K, 25, 3)
    movable = ~problem.immovable_points

    def ok(q: np.ndarray) -> bool:
        pos = problem.distance.frames(q[None]).positions  # (1, P, 3)
        if problem.sdf is not None and problem._static(pos, None).distance.min() < 0:
            return False
        tiled = np.repeat(pos, len(ks), axis=0)
        d, _ = spheres_signed_distance(tiled, problem.point_radii, centres, problem.sphere_radii)
        if d[:, movable].min() < 0:
            return False
        return bool(person_field(problem, tiled, joints=joints).distance.min() >= 0)

    return ok


def ompl_path(problem: PlanningProblem, qs: np.ndarray, qg: np.ndarray, model: str, budget: float):
    """(n, d) RRTConnect + simplify path resampled to the grid, or None when OMPL fails."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_ERROR)
    d = len(qs)
    space = ob.RealVectorStateSpace(d)
    bounds = ob.RealVectorBounds(d)
    for i in range(d):
        bounds.setLow(i, float(problem.lower[i]))
        bounds.setHigh(i, float(problem.upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    check = validity(problem, model)
    ss.setStateValidityChecker(lambda s: check(np.array([s[i] for i in range(d)])))
    ss.getSpaceInformation().setStateValidityCheckingResolution(0.01)
    start, goal = space.allocState(), space.allocState()
    for i in range(d):
        start[i], goal[i] = float(qs[i]), float(qg[i])
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(ss.getSpaceInformation()))
    if not (ss.solve(budget) and ss.haveExactSolutionPath()):
        return None
    ss.simplifySolution()
    p = ss.getSolutionPath()
    pts = np.array([[p.getState(k)[i] for i in range(d)] for k in range(p.getStateCount())])
    seg = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    s = np.linspace(0.0, seg[-1], problem.n)
    return np.column_stack([np.interp(s, seg, pts[:, i]) for i in range(d)])


def measures(problem: PlanningProblem, Q: np.ndarray, timing, checks) -> dict:
    """Path length (end effector, waypoints), mean squared jerk of the executed spline,
    clearance to the person's capsules (the margin added back)."""
    t = np.linspace(0.0, timing.duration_s, 400)
    jerk = timing.spline(t, 3)
    ee = problem.ee_positions(Q)
    return {
        "path_m": float(np.sum(np.linalg.norm(np.diff(ee, axis=0), axis=1))),
        "jerk": float(np.mean(jerk**2)),
        "body_m": float(checks.min_body_clearance_m + problem.person.margin),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=28)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--budget", type=float, default=1.0, help="OMPL solve budget [s]")
    args = ap.parse_args()
    names = ("mjcost CHOMP (body)", "OMPL frozen t=0", "OMPL all times", "CHOMP body-blind")
    rows: dict[str, list[dict]] = {k: [] for k in names}
    used = 0
    for i, kind, _radius, problem, kw, label in scenarios(args.scenarios, args.seed):
        if label != "reachable":
            continue
        used += 1
        t0 = time.perf_counter()
        out = problem.plan(rng=np.random.default_rng(i), **kw)
        wall = time.perf_counter() - t0
        qs, qg = out.optimized[0], out.goal.q
        rows[names[0]].append(
            {
                "ok": out.success,
                "s": wall,
                **measures(problem, out.optimized, out.timing, out.verdict.checks),
            }
        )
        for name, model in ((names[1], "frozen"), (names[2], "all")):
            t0 = time.perf_counter()
            Q = ompl_path(problem, qs, qg, model, args.budget)
            if Q is None:
                rows[name].append({"ok": False, "s": time.perf_counter() - t0})
                continue
            timing, checks = problem._execute(Q, out.goal, DEFAULT_GOAL_TOLERANCE)
            v = judge(checks)
            rows[name].append(
                {
                    "ok": v.success,
                    "s": time.perf_counter() - t0,
                    **measures(problem, Q, timing, checks),
                }
            )
        body = problem.person
        problem.person = PersonBody("ignore", body.margin)
        t0 = time.perf_counter()
        b = problem.plan(rng=np.random.default_rng(i), **kw)
        wall = time.perf_counter() - t0
        problem.person = body
        judged = judge(dataclasses.replace(b.verdict.checks, body_obstacle=True))
        rows[names[3]].append(
            {
                "ok": judged.success,
                "s": wall,
                **measures(problem, b.optimized, b.timing, b.verdict.checks),
            }
        )
        print(
            f"{i:3d} {kind:12s} "
            + "  ".join(
                f"{k.split()[0][:6]}:{'ok' if r[-1]['ok'] else '--'} {r[-1]['s'] * 1e3:6.0f} ms"
                for k, r in rows.items()
            ),
            flush=True,
        )
    print(f"\n{used} reachable scenarios (bench_plan.py seed {args.seed}, {args.scenarios} drawn)")
    print(
        "| planner | success | time p50 / p95 [ms] | path length [m] | mean sq. jerk [rad²/s⁶] | min clearance to the person [cm] |"
    )
    print("|---|---|---|---|---|---|")
    for name, r in rows.items():
        ok = np.array([x["ok"] for x in r])
        s = np.array([x["s"] for x in r]) * 1e3
        good = [x for x in r if x["ok"]]
        med = {
            k: float(np.median([x[k] for x in good])) if good else float("nan")
            for k in ("path_m", "jerk")
        }
        worst = min((x["body_m"] for x in r if "body_m" in x), default=float("nan"))
        print(
            f"| {name} | {ok.mean() * 100:.0f} % ({int(ok.sum())}/{len(ok)}) | "
            f"{np.percentile(s, 50):.0f} / {np.percentile(s, 95):.0f} | {med['path_m']:.2f} | "
            f"{med['jerk']:.3g} | {worst * 100:+.1f} (worst, all plans) |"
        )
    print("(path length and jerk: medians over each planner's successes)")


if __name__ == "__main__":
    main()
