"""Benchmark of the distance query the CHOMP loop calls every iteration (run by hand).

Prints microseconds per waypoint for a 100-waypoint trajectory of the built-in arm against the
costmap sphere, for both Jacobian methods, and their ratio; plus the cost of building the scene
and of replaying one human frame. Timings are noisy on a shared machine: best of several runs.

    python benchmarks/bench_scene_distance.py
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from irl.data.synth import reach_recording
from mjcost.sim.distance import ArmDistance
from mjcost.sim.replay import HumanReplay
from mjcost.sim.scene import build_scene

_T = 100  # waypoints, as in MoveIt's CHOMP (3 s at 0.03 s)


def _best(fn: Callable[[], object], repeats: int = 7, number: int = 5) -> float:
    """Best-of-``repeats`` mean seconds per call over ``number`` calls."""
    fn()
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def main() -> None:
    """Run the benchmark and print the table."""
    t0 = time.perf_counter()
    scene = build_scene({"A107": 0.5, "A113": 0.2})
    build_s = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    lo, hi = scene.joint_limits.T
    q = rng.uniform(lo, hi, size=(_T, scene.n_arm))
    centers = rng.normal((0.8, 0.2, 1.2), 0.1, size=(_T, 3))
    axes = ArmDistance(scene, method="axes")
    mj = ArmDistance(scene, method="mujoco")
    p = axes.n_points
    rows = {
        "kinematics (axes)": _best(lambda: axes.kinematics(q)),
        "to_sphere (axes)": _best(lambda: axes.to_sphere(q, centers)),
        "to_sphere (mujoco mj_jacBody)": _best(lambda: mj.to_sphere(q, centers)),
    }
    print(f"scene build: {build_s * 1e3:.0f} ms; {p} body points; T = {_T} waypoints")
    for name, sec in rows.items():
        print(f"  {name:32s} {sec / _T * 1e6:7.1f} us/waypoint  ({sec * 1e3:.2f} ms/trajectory)")
    ratio = rows["to_sphere (mujoco mj_jacBody)"] / rows["to_sphere (axes)"]
    print(f"  ratio mujoco/axes: {ratio:.2f}")

    rec = reach_recording(n_frames=90)
    traj = HumanReplay(rec, 0, 1).sample(rec.times)

    def replay_all() -> None:
        for k in range(len(traj)):
            scene.set_human_frame(traj, k)
            scene.forward()

    per_frame = _best(replay_all, repeats=3, number=2) / len(traj)
    print(f"  set_human_frame + mj_forward    {per_frame * 1e6:7.1f} us/frame")


if __name__ == "__main__":
    main()
