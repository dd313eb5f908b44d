"""Planning benchmark: success rate, median plan time and the ratio to the "MuJoCo floor".

A fixed set of scenarios (synthetic two-person recordings × start/goal pairs × costmap radii,
the built-in 7-DOF arm, 64 waypoints) is planned with the default settings. For each:

* success: max penetration of the costmap <= 1 mm, no static collision, joint limits held;
* plan time: CHOMP's wall-clock time (the initial IK is reported separately);
* MuJoCo floor: the same number of kinematics evaluations × waypoints × (``mj_kinematics`` +
  ``mj_comPos`` + ``mj_jac`` for every body point), measured in the same run: the cost of just
  asking MuJoCo for the body points and their Jacobians, with no optimization at all.

Run by hand: ``.venv/bin/python benchmarks/bench_plan.py [--scenarios 100] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from mjcost.planner import PlanningProblem
from mjcost.replay import HumanReplay, Placement
from mjcost.scenario import DEFAULT_BASE_HEIGHT_OFFSET
from mjcost.scene import build_scene


def _recording(i: int, rng: np.random.Generator):
    """A synthetic recording: irl.synth when available, else the toy generator."""
    try:
        from irl.demos import two_person_demo
        from irl.synth import synth_recording

        rec = synth_recording(float(rng.choice([0.2, 0.35, 0.5])), rng, action=107)
        demo = two_person_demo(rec)
        return rec, demo.human_body, demo.robot_body
    except ImportError:  # pragma: no cover - before irl.synth existed
        from mjcost.toy import toy_two_person_recording

        rec = toy_two_person_recording(
            reach=rng.uniform(0.35, 0.75),
            distance=rng.uniform(1.0, 1.5),
            pair_yaw=rng.uniform(-0.6, 0.6),
            noise=0.004,
            rng=rng,
        )
        return rec, 0, 1


def mujoco_floor_per_waypoint(
    problem: PlanningProblem, repeat: int = 400, *, per_body: bool = False
) -> float:
    """[s] mj_kinematics + mj_comPos + one mj_jac per body point (or, with ``per_body``, one
    mj_jacBody per body that carries points: the cheapest way to get them from MuJoCo)."""
    m = problem.scene.model
    d = mujoco.MjData(m)
    pts = problem.distance.points
    jacp = np.zeros((3, m.nv))
    q = problem.scene.home_q
    adr = problem.scene.arm_qpos_adr
    bodies = pts.body_ids
    local = pts.local_pos
    jacr = np.zeros((3, m.nv))
    unique = [int(b) for b in np.unique(bodies)]
    t0 = time.perf_counter()
    for _ in range(repeat):
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        if per_body:
            for b in unique:
                mujoco.mj_jacBody(m, d, jacp, jacr, b)
        else:
            for b, p in zip(bodies, local, strict=True):
                x = d.xpos[b] + d.xmat[b].reshape(3, 3) @ p
                mujoco.mj_jac(m, d, jacp, None, x, int(b))
    return (time.perf_counter() - t0) / repeat


def scenarios(n: int, seed: int, waypoints: int = 64):
    """Yield ``(index, kind, radius, problem, plan_kwargs)`` for a fixed, seeded scenario set.

    A scenario whose start cannot be made clear of the costmap at t = 0 (the fixed start would
    make any plan fail) is replaced by another recording.
    """
    rng = np.random.default_rng(seed)
    i = 0
    while i < n:
        rec, h, r = _recording(i, rng)
        placement = Placement.default(rec, h, r, base_height_offset=DEFAULT_BASE_HEIGHT_OFFSET)
        replay = HumanReplay(rec, h, r, placement)
        radius = (0.2, 0.35, 0.5)[i % 3]
        scene = build_scene(radius, placement=placement)
        problem = PlanningProblem(scene, replay, replay.time_grid(waypoints))
        kind = ("retarget", "line", "random-start")[i % 3]
        kw: dict = {"init": "line" if kind == "line" else "retarget"}
        start = scene.home_q
        if kind == "random-start" or problem.costmap_clearance(start, 0) < 0.02:
            lo, hi = problem.lower, problem.upper
            for _ in range(100):
                start = np.clip(scene.home_q + rng.uniform(-0.6, 0.6, scene.n_arm), lo, hi)
                if problem.costmap_clearance(start, 0) > 0.02:
                    break
            else:
                continue  # no clear start for this recording: draw another
            kw["q_start"] = start
        yield i, kind, radius, problem, kw
        i += 1


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--waypoints", type=int, default=64)
    args = ap.parse_args()
    rows = []
    for i, kind, radius, problem, kw in scenarios(args.scenarios, args.seed, args.waypoints):
        out = problem.plan(rng=np.random.default_rng(i), **kw)
        m0, m1 = out.metrics["initial"], out.metrics["optimized"]
        ok = (
            m1["max_penetration_m"] <= 1e-3
            and m1["static_collision_free"]
            and m1["joint_limit_violation_rad"] <= 1e-9
        )
        work = args.waypoints * m1["evaluations"]
        floor = mujoco_floor_per_waypoint(problem) * work
        floor_body = mujoco_floor_per_waypoint(problem, per_body=True) * work
        rows.append((ok, m1["plan_time_s"], floor, m0["max_penetration_m"], m1, kind, floor_body))
        print(
            f"{i:3d} {kind:12s} R={radius:.2f}  pen {m0['max_penetration_m'] * 1e3:6.1f} -> "
            f"{m1['max_penetration_m'] * 1e3:5.2f} mm  jerk {m0['mean_sq_jerk']:9.3g} -> "
            f"{m1['mean_sq_jerk']:8.3g}  {m1['iterations']:3d} it  "
            f"{m1['plan_time_s'] * 1e3:6.1f} ms (floor {floor * 1e3:5.1f} ms)  "
            f"{m1['status']}{'' if ok else '  FAIL'}"
        )
    ok = np.array([r[0] for r in rows])
    t = np.array([r[1] for r in rows])
    fl = np.array([r[2] for r in rows])
    entered = np.array([r[3] > 1e-3 for r in rows])
    fb = np.array([r[6] for r in rows])
    print(
        f"\nscenarios: {len(rows)} ({int(entered.sum())} whose initial trajectory enters the costmap)"
    )
    print(f"success rate        : {ok.mean() * 100:.1f} %   (target >= 99 %)")
    print(f"median plan time    : {np.median(t) * 1e3:.1f} ms (target <= 100 ms; cuRobo GPU 31 ms)")
    print(
        f"plan / MuJoCo floor : {t.sum() / fl.sum():.2f}x total, median {np.median(t / fl):.2f}x "
        "(target <= 3x; floor = mj_kinematics + mj_jac per body point)"
    )
    print(
        f"plan / cheaper floor: {t.sum() / fb.sum():.2f}x total, median {np.median(t / fb):.2f}x "
        "(floor = mj_kinematics + mj_jacBody per point-carrying body)"
    )


if __name__ == "__main__":
    main()
