"""Planning benchmark: success by status and by simulation, end-to-end times, a strict floor.

A fixed, seeded set of scenarios (``irl.data.synth`` two-person recordings, the built-in 7-DOF arm,
64 waypoints, costmap radii 0.2/0.35/0.5 m) is planned with the default settings. Kinds:

* ``retarget`` / ``line``: the paper's scenario (goal = the demonstrator's terminal hand);
* ``random-start``: a random clear start, goal = the configuration of a random reachable
  end-effector position (forward kinematics of a random configuration: reachable by
  construction);
* ``short``: the last 12-18 frames of a clip (0.4-0.6 s): the recording asks for more speed
  than the arm has;
* ``walking``: the demonstrator walks 0.3-0.6 m towards the partner during the clip;
* ``spurious``: extra short-lived bodies in the recording and sensor noise 3x;
* ``unreachable``: a Cartesian goal 1.3-2.0 m from the arm's shoulder (its reach is < 1.0 m).

A demonstrator goal counts as *reachable* when it lies within 0.75 m of the arm's shoulder
joint, *unreachable* beyond 1.2 m, and is left out of both rates in between (listed). A scenario
is *blocked* (counted with the unreachable ones: it must fail) when, at some time of the clip,
the costmap covers a body point no joint can move (the base, points on the first joint's
axis), judged from the geometry alone before planning
(``PlanningProblem.blocked_by_costmap``). It is *blocked by the person* when the person's
capsules (+ ``body_margin``) cover such a point, or the requested goal (outside the costmap,
which goal projection handles) lies inside the person (``mjcost.plan.person.blocked_by_body``).
A start is drawn clear of the costmap and of the person at t = 0.

For each scenario, timed end to end around ``PlanningProblem.plan`` (goal IK, initialisation,
fallbacks, restarts, CHOMP, time parameterization, the executed-timing check and any
re-optimization; the scene and the problem are built before the clock starts):

* success: the plan's status is SUCCESS (:mod:`mjcost.plan.verdict`) *and* the executed timing
  simulated with ``mjcost.check.validate`` (position servos, the person on the recording's clock)
  stays within the validation's penetration tolerance *and* (with ``--body obstacle``, the
  default) no arm geom enters a bone capsule of the person (``mj_geomDistance`` of every pair at
  every simulated frame, :mod:`mjcost.check.contact`);
* body contact: the same MuJoCo measurement for every SUCCESS, also with ``--body ignore`` (the
  paper's setting), so the rows "SUCCESS that touch the person" compare the two;
* strict floor: (cost evaluations) x (waypoints) x one ``mj_kinematics`` call, the call timed in
  the same run: the least any MuJoCo-based planner doing that many evaluations must spend.

Run by hand: ``.venv/bin/python benchmarks/bench_plan.py [--scenarios 100] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from irl.data.demos import two_person_demo
from irl.data.recording import Recording
from irl.data.synth import ROLE_DEMONSTRATOR, ROLE_PARTNER, synth_recording
from mjcost.check.contact import measure_body
from mjcost.check.validate import validate_trajectory
from mjcost.plan.person import blocked_by_body, body_distances
from mjcost.plan.planner import PlanningProblem
from mjcost.plan.scenario import DEFAULT_BASE_HEIGHT_OFFSET
from mjcost.sim.body import PersonBody
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene

KINDS = ("retarget", "line", "random-start", "short", "walking", "spurious", "unreachable")
REACHABLE_M = 0.75  # [m] from the shoulder joint: reachable demonstrator goal
UNREACHABLE_M = 1.2  # [m] beyond every configuration's reach


def kinematics_seconds(problem: PlanningProblem, repeat: int = 2000) -> float:
    """[s] one ``mj_kinematics`` call on the scene's model (the floor's unit)."""
    m = problem.scene.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    qs = rng.uniform(problem.lower, problem.upper, (16, problem.scene.n_arm))
    adr = problem.scene.arm_qpos_adr
    t0 = time.perf_counter()
    for k in range(repeat):
        d.qpos[adr] = qs[k % 16]
        mujoco.mj_kinematics(m, d)
    return (time.perf_counter() - t0) / repeat


def _slice(rec: Recording, frames: slice) -> Recording:
    return Recording(
        rec.xyz[frames], rec.tracking[frames], rec.present[frames], rec.body_ids, rec.fps
    )


def _walk(rec: Recording, body: int, other: int, metres: float) -> Recording:
    """The demonstrator ``body`` walks ``metres`` towards ``other`` over the clip."""
    xyz = rec.xyz.copy()
    a = np.nanmean(rec.xyz[:, body, 0], axis=0)
    b = np.nanmean(rec.xyz[:, other, 0], axis=0)
    u = b - a
    u[1] = 0.0  # horizontal (camera y is up)
    u /= max(float(np.linalg.norm(u)), 1e-9)
    s = np.linspace(-1.0, 0.0, len(xyz))[:, None, None]  # ends where it ended
    xyz[:, body] += s * metres * u
    return Recording(xyz, rec.tracking, rec.present, rec.body_ids, rec.fps)


def start_clear(problem: PlanningProblem, q: np.ndarray) -> bool:
    """The start keeps 2 cm from the costmap and is clear of the person at t = 0."""
    if problem.costmap_clearance(q, 0) < 0.02:
        return False
    pos = problem.distance.frames(q[None]).positions
    body = body_distances(problem, pos, problem.body_joints[:1])
    return bool(body.distance[0, ~problem.immovable_points].min() >= 0.0)


def scenarios(n: int, seed: int, waypoints: int = 64, body: str = "obstacle"):
    """Yield ``(index, kind, radius, problem, plan_kwargs, label)`` for a seeded scenario set;
    ``label`` is ``"reachable"``, ``"unreachable"``, ``"blocked"``, ``"blocked-person"`` or
    ``"undetermined"``. The scenarios are the same for either ``body`` (the labels decided with
    the body as an obstacle).

    A scenario whose start cannot be made clear of the costmap at t = 0 (no plan could succeed
    from it) is replaced by another recording.
    """
    rng = np.random.default_rng(seed)
    i = 0
    while i < n:
        kind = KINDS[i % len(KINDS)]
        radius = (0.2, 0.35, 0.5)[i % 3]
        rec = synth_recording(
            float(rng.choice([0.2, 0.35, 0.5])),
            rng,
            action=107,
            p_spurious=1.0 if kind == "spurious" else 0.1,
            noise_m=0.0045 if kind == "spurious" else 0.0015,
        )
        role = rec.extra["synth_role"]
        r_body = int(np.flatnonzero(role == ROLE_DEMONSTRATOR)[0])
        if kind == "short":
            rec = _slice(rec, slice(len(rec.xyz) - int(rng.integers(12, 19)), None))
        elif kind == "walking":
            h_body = int(np.flatnonzero(role == ROLE_PARTNER)[0])
            rec = _walk(rec, r_body, h_body, float(rng.uniform(0.3, 0.6)))
        demo = two_person_demo(rec)
        h, r = demo.human_body, demo.robot_body
        placement = Placement.default(rec, h, r, base_height_offset=DEFAULT_BASE_HEIGHT_OFFSET)
        replay = HumanReplay(rec, h, r, placement)
        scene = build_scene(radius, placement=placement)
        problem = PlanningProblem(scene, replay, replay.time_grid(waypoints))  # body: obstacle
        kw: dict = {"init": "line" if kind == "line" else "retarget"}
        start = scene.home_q
        if kind in ("random-start", "spurious") or not start_clear(problem, start):
            for _ in range(100):
                start = np.clip(
                    scene.home_q + rng.uniform(-0.6, 0.6, scene.n_arm), problem.lower, problem.upper
                )
                if start_clear(problem, start):
                    break
            else:
                continue  # no clear start for this recording: draw another
            kw["q_start"] = start
        shoulder = _shoulder(problem)
        if kind == "random-start":
            q = rng.uniform(problem.lower, problem.upper)
            kw["goal_xyz"] = problem.ee_positions(q)[0]
            label = "reachable"
        elif kind == "unreachable":
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            kw["goal_xyz"] = shoulder + u * rng.uniform(1.3, 2.0)
            label = "unreachable"
        else:
            goal = replay.robot_hand_path(problem.times[-1:])[0]
            dist = float(np.linalg.norm(goal - shoulder))
            label = (
                "reachable"
                if dist <= REACHABLE_M
                else "unreachable"
                if dist >= UNREACHABLE_M
                else "undetermined"
            )
        if label != "unreachable" and problem.blocked_by_costmap() > 0:
            label = "blocked"  # the costmap covers a point no joint moves: no plan can succeed
        target = kw.get("goal_xyz", replay.robot_hand_path(problem.times[-1:])[0])
        k = problem.n - 1
        in_costmap = np.linalg.norm(problem.centers[k] - target, axis=1) < problem.sphere_radii
        if (
            label == "reachable"
            and blocked_by_body(problem, None if in_costmap.any() else target)[0] > 0
        ):
            label = "blocked-person"  # the person covers the base or the goal: must fail
        problem.person = PersonBody(body)
        yield i, kind, radius, problem, kw, label
        i += 1


def _shoulder(problem: PlanningProblem) -> np.ndarray:
    """(3,) [m] the arm's shoulder joint (joint2's anchor) in the world."""
    m, d = problem.scene.model, problem.distance.data
    d.qpos[problem.scene.arm_qpos_adr] = problem.scene.home_q
    mujoco.mj_kinematics(m, d)
    return d.xanchor[problem.scene.arm_joint_ids[1]].copy()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--waypoints", type=int, default=64)
    ap.add_argument("--no-sim", action="store_true", help="skip the simulated validation")
    ap.add_argument("--body", choices=("obstacle", "ignore"), default="obstacle")
    args = ap.parse_args()
    rows = []
    sets = scenarios(args.scenarios, args.seed, args.waypoints, args.body)
    for i, kind, radius, problem, kw, label in sets:
        t0 = time.perf_counter()
        out = problem.plan(rng=np.random.default_rng(i), **kw)
        wall = time.perf_counter() - t0
        m1 = out.metrics["optimized"]
        sim_ok = True
        sim_pen = float("nan")
        touch = 0.0  # [m] deepest arm geom in a bone capsule (MuJoCo), SUCCESS plans only
        if out.success:
            executed, q = problem.executed_problem(out.timing)
            if args.no_sim:  # the executed reference alone (kinematic)
                touch = measure_body(problem.scene, problem.distance, q, executed.body_joints)
                touch = touch.max_depth_m
            else:
                v = validate_trajectory(executed, q).summary
                sim_ok, sim_pen = bool(v["within_tolerance"]), v["simulated_max_penetration_m"]
                touch = float(v["body_max_depth_m"])
        ok = out.success and sim_ok and (touch == 0.0 or args.body == "ignore")
        floor = m1["evaluations"] * args.waypoints * kinematics_seconds(problem)
        rows.append((label, ok, out.success, wall, floor, kind, touch))
        print(
            f"{i:3d} {kind:12s} {label:14s} R={radius:.2f} {m1['status']:16s} "
            f"{'sim ok' if sim_ok else 'SIM FAIL'} (pen {sim_pen * 1e3:5.1f} mm) "
            f"body {touch * 1e3:5.1f} mm "
            f"stretch {m1['stretch']:5.2f}  {m1['evaluations']:4d} ev  {wall * 1e3:7.1f} ms "
            f"(floor {floor * 1e3:5.1f} ms)" + ("" if out.success else f"  {m1['status_message']}")
        )
    label = np.array([r[0] for r in rows])
    ok = np.array([r[1] for r in rows])
    status_ok = np.array([r[2] for r in rows])
    t = np.array([r[3] for r in rows])
    fl = np.array([r[4] for r in rows])
    touch = np.array([r[6] for r in rows])
    reach = label == "reachable"
    unreach = (label == "unreachable") | (label == "blocked")
    if args.body == "obstacle":  # with the body ignored these are reachable (the paper's view)
        unreach = unreach | (label == "blocked-person")
    else:
        reach = reach | (label == "blocked-person")
    p50, p95, worst = np.percentile(t, 50), np.percentile(t, 95), t.max()
    print()
    print(
        f"| scenarios | {len(rows)} ({int(reach.sum())} reachable, "
        f"{int((label == 'unreachable').sum())} unreachable, {int((label == 'blocked').sum())} "
        f"blocked, {int((label == 'undetermined').sum())} undetermined); body {args.body} | |"
    )
    print("|---|---|---|")
    print(
        f"| success on reachable (status and simulation) | {ok[reach].mean() * 100:.1f} % | >= 99 % |"
    )
    print(f"| false successes on unreachable or blocked | {int(status_ok[unreach].sum())} | 0 |")
    print(f"| status SUCCESS but simulation fails | {int((status_ok & ~ok).sum())} | 0 |")
    touching = status_ok & (touch > 0)
    deep = f", max {touch.max() * 1e3:.0f} mm" if touching.any() else ""
    print(
        f"| SUCCESS that touch the person (MuJoCo geoms vs bones) | {int(touching.sum())} of "
        f"{int(status_ok.sum())}{deep} | 0 |"
    )
    print(
        f"| reachable scenarios blocked by the person (geometry) | "
        f"{int((label == 'blocked-person').sum())} | |"
    )
    print(
        f"| end-to-end p50 / p95 / worst | {p50 * 1e3:.1f} / {p95 * 1e3:.1f} / {worst * 1e3:.0f} ms | <= 30 / <= 100 ms |"
    )
    print(
        f"| total / strict floor | {t.sum() / fl.sum():.2f}x (median per plan {np.median(t / fl):.2f}x) | <= 3x |"
    )
    by_kind = ", ".join(
        f"{k} {int(ok[np.array([r[5] == k for r in rows]) & reach].sum())}/"
        f"{int((np.array([r[5] == k for r in rows]) & reach).sum())}"
        for k in KINDS
        if k != "unreachable"
    )
    print(f"| successes per kind (reachable) | {by_kind} | |")


if __name__ == "__main__":
    main()
