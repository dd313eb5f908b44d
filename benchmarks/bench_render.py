"""Benchmark of ``mjcost render`` against a bare ``mujoco.Renderer`` loop (run by hand).

Both render the same frames of a planned trajectory around a toy recording with the same
renderer settings (shadows off, the default of ``mjcost render``):

* mjcost: :func:`mjcost.check.render.render_video` — interpolation of q and of the person onto the
  video grid, the clearance of every frame, state setting (mocap, bone sizes, arm), the sphere's
  colour switch, ``mj_forward``, ``update_scene``, ``render``, the panel labels, H.264 encoding
  through imageio-ffmpeg and the contact sheet;
* bare: the same precomputed qpos and mocap poses, ``mj_forward``, ``update_scene``, ``render``
  (no interpolation, no colours, no encoding, no file).

Prints frames per second of each and the ratio mjcost / bare (target >= 0.8), for a single view
and for the side-by-side comparison (two renders per frame). Runs alternate between the two and
the best of ``--repeats`` is kept (the machine is shared: timings are noisy).

    python benchmarks/bench_render.py [--size 640x480] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported

import mujoco
import numpy as np

from irl.data.synth import reach_recording
from mjcost.check.config import RenderConfig
from mjcost.check.playback import frame_times, interpolate_joints
from mjcost.check.render import render_video
from mjcost.plan.planner import PlanningProblem
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene


def _problem() -> tuple[PlanningProblem, dict[str, np.ndarray]]:
    rec = reach_recording(n_frames=90)
    placement = Placement.default(rec, 0, 1, base_height_offset=-0.333)
    replay = HumanReplay(rec, 0, 1, placement)
    scene = build_scene(0.6, placement=placement)
    problem = PlanningProblem(scene, replay, replay.time_grid(32))
    plan = problem.plan()
    return problem, {"initial": plan.initial, "optimized": plan.optimized}


def _bare_states(problem: PlanningProblem, trajs: dict[str, np.ndarray], fps: float):
    """Per frame: qpos per panel and the mocap arrays, precomputed (not timed)."""
    scene = problem.scene
    t = frame_times(problem.times, fps)
    human = problem.replay.sample(t)
    qs = [interpolate_joints(problem.times, Q, t) for Q in trajs.values()]
    mocap_pos, mocap_quat = [], []
    for k in range(len(t)):
        scene.set_human_frame(human, k)
        mocap_pos.append(scene.data.mocap_pos.copy())
        mocap_quat.append(scene.data.mocap_quat.copy())
    return qs, mocap_pos, mocap_quat


def _bare(problem: PlanningProblem, states, width: int, height: int, camera: str) -> float:
    """Seconds for the bare loop over the same frames."""
    m = problem.scene.model
    d = mujoco.MjData(m)
    adr = problem.scene.arm_qpos_adr
    qs, mocap_pos, mocap_quat = states
    with mujoco.Renderer(m, height=height, width=width) as r:
        r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
        t0 = time.perf_counter()
        for k in range(len(mocap_pos)):
            d.mocap_pos[:] = mocap_pos[k]
            d.mocap_quat[:] = mocap_quat[k]
            for q in qs:
                d.qpos[adr] = q[k]
                mujoco.mj_forward(m, d)
                r.update_scene(d, camera=camera)
                r.render()
        return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--camera", default="front")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.split("x"))

    problem, trajs = _problem()
    cases = {
        "single view": {"optimized": trajs["optimized"]},
        "side by side": trajs,
    }
    print(
        f"{width}x{height}, {args.fps:g} fps, camera {args.camera}, shadows off, "
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}, best of {args.repeats}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for name, case in cases.items():
            states = _bare_states(problem, case, args.fps)
            n_frames = len(states[1])
            config = RenderConfig(
                camera=args.camera, width=width, height=height, fps=args.fps, shadows=False
            )
            ours, bare = [], []
            for _ in range(args.repeats):  # alternate, so both see the same machine load
                res = render_video(
                    problem, case, Path(tmp) / "v.mp4", config=config, progress=False
                )
                ours.append(n_frames / res.seconds)
                bare.append(n_frames / _bare(problem, states, width, height, args.camera))
            fps_ours, fps_bare = max(ours), max(bare)
            paired = np.median(np.array(ours) / np.array(bare))
            print(
                f"  {name:13s} {n_frames} frames: mjcost render {fps_ours:6.2f} fps, bare "
                f"mujoco.Renderer loop {fps_bare:6.2f} fps, ratio {fps_ours / fps_bare:.2f} "
                f"(median of paired runs {paired:.2f}; target >= 0.8)"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
