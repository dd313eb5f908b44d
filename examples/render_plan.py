"""Plan around a synthetic two-person recording, validate in simulation, render a comparison.

The robot takes the demonstrator r's place; the partner h is replayed with the costmap sphere on
its right hand. The paper's scenario is planned (start at home, goal at r's terminal hand,
initial trajectory retargeted from r's hand path, CHOMP), then both trajectories are simulated
and rendered side by side (initial left, optimized right; the sphere turns red while the arm is
inside it). Writes into --out:

    trajectory.npz              t, q (optimized), q_init (initial)
    video.mp4                   side-by-side video
    video_contact_sheet.png     12 frames with timestamps and clearances
    validation/                 validation.json, clearance.png, contact_force.png, query_cost.png

    python examples/render_plan.py --out out/render_plan [--radius 0.6] [--size 640x480]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # off-screen rendering; must precede importing mujoco

import numpy as np

from irl.data.synth import reach_recording
from irl.io import atomic_path
from mjcost.check.config import RenderConfig
from mjcost.check.render import render_video
from mjcost.check.validate import validate_trajectories, write_validation
from mjcost.plan.planner import PlanningProblem
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene

HUMAN_BODY, ROBOT_BODY = 0, 1


def main(argv: list[str] | None = None) -> int:
    """Plan, validate, render; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/render_plan"), help="output folder")
    parser.add_argument("--radius", type=float, default=0.6, help="costmap sphere radius [m]")
    parser.add_argument("--size", default="640x480", help="size of one view, WxH [px]")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--camera", default="front", choices=("front", "side", "top"))
    parser.add_argument("--frames", type=int, default=90, help="recording length (30 Hz)")
    parser.add_argument("--waypoints", type=int, default=32)
    parser.add_argument("--seed", type=int, default=0, help="seed of the recording's jitter")
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.lower().split("x"))

    rng = np.random.default_rng(args.seed)
    recording = reach_recording(n_frames=args.frames, noise=0.002, rng=rng, human_body=HUMAN_BODY)
    placement = Placement.default(recording, HUMAN_BODY, ROBOT_BODY, base_height_offset=-0.333)
    replay = HumanReplay(recording, HUMAN_BODY, ROBOT_BODY, placement)
    scene = build_scene({"task": args.radius}, placement=placement)
    problem = PlanningProblem(scene, replay, replay.time_grid(args.waypoints))
    plan = problem.plan()
    m0, m1 = plan.metrics["initial"], plan.metrics["optimized"]
    print(
        f"planned {problem.n} waypoints over {m1['duration_s']:.2f} s: {m1['status']}; min "
        f"clearance initial {m0['min_clearance_m']:+.3f} m, optimized {m1['min_clearance_m']:+.3f} m"
    )
    args.out.mkdir(parents=True, exist_ok=True)
    with atomic_path(args.out / "trajectory.npz") as tmp:
        np.savez(tmp, t=plan.times, q=plan.optimized, q_init=plan.initial)

    trajectories = {"initial": plan.initial, "optimized": plan.optimized}
    results = validate_trajectories(problem, trajectories)
    files = write_validation(args.out / "validation", problem, results)
    for label, r in results.items():
        s = r.summary
        print(
            f"  {label:9s} simulated min clearance {s['simulated_min_clearance_m']:+.3f} m "
            f"(planned {s['kinematic_min_clearance_m']:+.3f} m), max contact force "
            f"{s['max_contact_force_n']:.1f} N, max tracking error "
            f"{s['max_tracking_error_rad'] * 1000:.1f} mrad"
        )
    cost = results["optimized"].summary["query_us_per_frame"]
    print(
        f"  costmap query per frame: sphere {cost['sphere_points']['median']:.1f} us, cylinder "
        f"baseline {cost['cylinder_points']['median']:.1f} us"
    )

    config = RenderConfig(camera=args.camera, width=width, height=height, fps=args.fps)
    video = render_video(problem, trajectories, args.out / "video.mp4", config=config)
    scene.close()
    print(
        f"wrote {video.video} ({video.n_frames} frames at {video.render_fps:.1f} frames/s), "
        f"{video.contact_sheet}, {', '.join(str(p) for p in files.values())}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
