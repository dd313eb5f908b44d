"""Cost of one costmap query, learned sphere vs the paper's cylinder baseline, with equal work.

Both queries start from prepared geometry: the sphere from its centre (h's hand at the frame),
the cylinder from its centre, orientation, half height and radius (the replay's
:class:`~mjcost.sim.skeleton.SpineCylinder` at the frame); both return the signed distance and the
normal of every arm body point, or the distance from every arm collision geom through MuJoCo's
``mj_geomDistance``. The cylinder's rebuild from the skeleton (which the paper's baseline needs
every frame; the sphere only reads the hand joint) is timed on its own, not inside the query.

The frames are those :func:`mjcost.check.validate.validate_trajectory` simulates for a planned
trajectory of the toy recording; per frame, as validation does (one frame per call: the median
over the frames, robust to preemption on a shared machine), and for all frames at once (one
call: its time / frames). Same repeat policy for every contender: ``--repeat`` rounds, the
contenders interleaved frame by frame within each round; best and median over the rounds. Also prints what validation itself reports for the same trajectory.

Run by hand: ``.venv/bin/python benchmarks/bench_costmap_query.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from irl.data.synth import reach_recording
from mjcost.check.contact import arm_collision_geoms
from mjcost.check.playback import interpolate_joints, substep_times
from mjcost.check.validate import (
    _GEOM_DISTMAX,
    ValidationConfig,
    validate_trajectory,
)
from mjcost.plan.planner import PlanningProblem, sphere_distance_only
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene
from mjcost.sim.signed_distance import cylinder_distance
from mjcost.sim.skeleton import spine_cylinder

_RADIUS = 0.6  # [m] as in tests/mjcost/test_validate.py: the initial trajectory enters it


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7, help="rounds, the same for every contender")
    args = ap.parse_args()

    rec = reach_recording(n_frames=60)
    placement = Placement.default(rec, 0, 1, base_height_offset=-0.333)
    replay = HumanReplay(rec, 0, 1, placement)
    scene = build_scene(_RADIUS, placement=placement)
    problem = PlanningProblem(scene, replay, replay.time_grid(16))
    Q = problem.plan().optimized
    m, d = scene.model, scene.data
    grid, _, _ = substep_times(problem.times, m.opt.timestep)
    q = interpolate_joints(problem.times, Q, grid, ValidationConfig().interpolation)  # (T, n)
    human = replay.sample(grid)
    T = len(grid)
    pos = problem.distance.frames(q).positions  # (T, P, 3) [m] prepared body points
    radii, radius = problem.point_radii, problem.radius
    hand, cyl = human.hand, human.cylinder  # prepared geometry of both costmaps
    no_jac = np.empty((1, len(radii), 3, 0))
    no_jac_all = np.empty(pos.shape + (0,))
    arm_geoms = arm_collision_geoms(problem.scene)
    sphere_geom, cyl_geom = scene.costmap_geom_ids[scene.active], scene.cylinder_geom_id
    gd = mujoco.mj_geomDistance

    # the same answers (the timing means nothing otherwise)
    ds = sphere_distance_only(pos, radii, hand, radius)
    dc = cylinder_distance(pos, no_jac_all, radii, cyl)
    assert np.allclose(ds.distance[3], sphere_distance_only(pos[3:4], radii, hand[3:4], radius).distance[0])  # fmt: skip
    assert np.allclose(dc.distance[3], cylinder_distance(pos[3:4], no_jac, radii, cyl[3:4]).distance[0])  # fmt: skip
    assert ds.normal.shape == dc.normal.shape == pos.shape  # both give distance and normal

    per_frame = {
        "sphere_points": lambda k: sphere_distance_only(pos[k : k + 1], radii, hand[k : k + 1], radius),
        "cylinder_points": lambda k: cylinder_distance(pos[k : k + 1], no_jac, radii, cyl[k : k + 1]),
        "cylinder_fit": lambda k: spine_cylinder(human.joints[k : k + 1]),
        "sphere_geoms": lambda k: [gd(m, d, g, sphere_geom, _GEOM_DISTMAX, None) for g in arm_geoms],
        "cylinder_geoms": lambda k: [gd(m, d, g, cyl_geom, _GEOM_DISTMAX, None) for g in arm_geoms],
    }  # fmt: skip
    batched = {
        "sphere_points": lambda: sphere_distance_only(pos, radii, hand, radius),
        "cylinder_points": lambda: cylinder_distance(pos, no_jac_all, radii, cyl),
        "cylinder_fit": lambda: spine_cylinder(human.joints),
    }
    clock = time.perf_counter_ns
    rounds = {k: np.zeros(args.repeat) for k in per_frame}  # median ns per frame, per round
    rounds_all = {k: np.zeros(args.repeat) for k in batched}
    ns = {k: np.zeros(T) for k in per_frame}
    for i in range(args.repeat):
        for k in range(T):
            scene.set_human_frame(human, k)  # the geoms of both costmaps at frame k
            scene.set_arm_q(q[k])
            mujoco.mj_kinematics(m, d)
            for name, fn in per_frame.items():
                t0 = clock()
                fn(k)
                ns[name][k] = clock() - t0
        for name, v in ns.items():  # the median over frames, as validation reports it
            rounds[name][i] = np.median(v)
        for name, fn in batched.items():
            t0 = clock()
            fn()
            rounds_all[name][i] = (clock() - t0) / T
    scene.reset()

    def row(label: str, v: np.ndarray) -> str:
        return f"  {label:32s} {v.min() / 1e3:8.2f} {np.median(v) / 1e3:8.2f}"

    print(f"{T} frames, {len(radii)} body points, {len(arm_geoms)} arm geoms; {args.repeat} rounds")
    print(f"  {'per frame (median over frames)':32s} {'best':>8s} {'median':>8s}  [us/frame]")
    for name, v in rounds.items():
        print(row(name, v))
    print(f"  {'all frames in one call':32s} {'best':>8s} {'median':>8s}  [us/frame]")
    for name, v in rounds_all.items():
        print(row(name, v))
    b = {k: v.min() for k, v in rounds.items()}
    ba = {k: v.min() for k, v in rounds_all.items()}
    print("ratios cylinder / sphere (best of rounds, equal work: both from prepared geometry):")
    print(f"  body points, per frame    : {b['cylinder_points'] / b['sphere_points']:6.2f}x")
    print(f"  body points, all frames   : {ba['cylinder_points'] / ba['sphere_points']:6.2f}x")
    print(f"  mj_geomDistance, per frame: {b['cylinder_geoms'] / b['sphere_geoms']:6.2f}x")
    print(f"  body points incl. the cylinder's rebuild, per frame: {(b['cylinder_points'] + b['cylinder_fit']) / b['sphere_points']:6.2f}x")  # fmt: skip

    r = validate_trajectory(problem, Q, label="optimized")
    med = {k: v["median"] for k, v in r.summary["query_us_per_frame"].items()}
    print("validation's own report for the same trajectory (median us/frame, one pass):")
    print("  " + ", ".join(f"{k} {v:.1f}" for k, v in med.items()))
    print(f"  cylinder/sphere: points {med['cylinder_points'] / med['sphere_points']:.2f}x, geoms {med['cylinder_geoms'] / med['sphere_geoms']:.2f}x")  # fmt: skip


if __name__ == "__main__":
    main()
