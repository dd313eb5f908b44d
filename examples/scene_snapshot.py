"""Replay a synthetic two-person recording in the MuJoCo scene and write one PNG per camera.

The robot takes the demonstrator's place (arm base at r's right shoulder, facing the partner h);
h is replayed as a capsule skeleton with the costmap sphere of the given radius on its right
hand. The whole clip is replayed (mj_forward per frame) and the last frame is rendered.

    python examples/scene_snapshot.py --radius 0.5 --out out/scene_snapshot
    python examples/scene_snapshot.py --radius 0.2 --part Head=0.5 --cameras side  # two parts
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # off-screen rendering; must precede importing mujoco

import imageio.v3 as iio
import numpy as np

from irl.data.demos import two_person_demo
from irl.data.ntu import read_skeleton, write_skeleton
from irl.data.synth import synth_recording
from irl.io import atomic_path
from mjcost.plan.scenario import DEFAULT_BASE_HEIGHT_OFFSET
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene


def main(argv: list[str] | None = None) -> int:
    """Build, replay, render; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radius", type=float, default=0.5, help="costmap sphere radius [m]")
    parser.add_argument(
        "--out", type=Path, default=Path("out/scene_snapshot"), help="output folder"
    )
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--height", type=int, default=720)
    parser.add_argument("--cameras", nargs="+", default=["front", "side"])
    parser.add_argument("--cylinder", action="store_true", help="also show the cylinder baseline")
    parser.add_argument(
        "--part",
        action="append",
        default=[],
        metavar="JOINT=R",
        help="another costmap sphere on h's JOINT (e.g. Head=0.5; the demonstrator keeps it too)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--recording", type=Path, help="a .skeleton file (default: synthetic)")
    args = parser.parse_args(argv)
    parts = {"HandRight": args.radius}
    for item in args.part:
        joint, _, value = item.partition("=")
        parts[joint] = float(value)

    if args.recording is None:  # a synthetic NTU file whose demonstrator keeps 0.5 m
        args.recording = args.out / "S001C001P001R001A107.skeleton"
        keep = {j: r for j, r in parts.items() if j != "HandRight"}
        rec = synth_recording(0.5, np.random.default_rng(args.seed), keep_m=keep or None)
        write_skeleton(args.recording, rec)
    recording = read_skeleton(args.recording)
    demo = two_person_demo(recording)  # roles: r = the demonstrator, h = the partner
    placement = Placement.default(
        recording, demo.human_body, demo.robot_body, base_height_offset=DEFAULT_BASE_HEIGHT_OFFSET
    )
    replay = HumanReplay.from_demo(demo, placement)
    traj = replay.sample(recording.times)
    with build_scene(
        {"task": args.radius}, placement=replay.placement, parts={"task": parts}
    ) as scene:
        scene.set_cylinder_enabled(args.cylinder)
        for k in range(len(traj)):
            scene.set_human_frame(traj, k)
            scene.forward()
        r_hand = replay.robot_hand_path(recording.times)[-1]
        print(
            f"{len(traj)} frames replayed; pedestal {scene.base_pos[2]:.2f} m; "
            f"h's hand at {np.round(scene.hand_pos(), 2)}, r's hand at {np.round(r_hand, 2)} "
            f"({np.linalg.norm(r_hand - scene.hand_pos()):.2f} m apart, radius {args.radius} m)"
        )
        for camera in args.cameras:
            image = scene.render(camera, width=args.width, height=args.height)
            path = args.out / f"{camera}.png"
            with atomic_path(path) as tmp:
                iio.imwrite(tmp, image)
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
