"""Plan around a costmap on two body parts of the partner (hand and head) and render one frame.

A synthetic demonstrator keeps 0.2 m from the partner's right hand and 0.5 m from the head;
the arm stands facing the partner (``placement="facing"``), plans with CHOMP around both spheres,
and the frame where it comes closest to them is rendered off-screen (the README's picture).

    python examples/multi_part.py --out docs/multi_part.png
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # off-screen rendering; must precede importing mujoco

import imageio.v3 as iio
import numpy as np

from irl.data.synth import synth_recording
from irl.io import atomic_path
from mjcost.plan.planner import sphere_distance_only
from mjcost.plan.scenario import Scenario


def main(argv: list[str] | None = None) -> int:
    """Plan, report each part's clearance, render; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/multi_part.png"))
    parser.add_argument("--hand", type=float, default=0.2, help="hand sphere radius [m]")
    parser.add_argument("--head", type=float, default=0.5, help="head sphere radius [m]")
    parser.add_argument("--width", type=int, default=480)
    parser.add_argument("--height", type=int, default=360)
    parser.add_argument("--camera", default="side")
    parser.add_argument("--seed", type=int, default=4)
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    rec = synth_recording(args.hand, rng, keep_m={"Head": args.head})
    scenario = Scenario(
        recording="<synthetic>",
        radii=(("A107", args.hand),),
        parts=(("HandRight", args.hand), ("Head", args.head)),
        placement="facing",
        human_xy=(0.9, 0.0),  # h within the arm's reach of r's terminal hand
    )
    world = scenario.build(recording=rec)
    problem = world.problem()
    outcome = problem.plan()
    pos = problem.distance.frames(outcome.optimized).positions  # (n, P, 3)
    per_part = [
        sphere_distance_only(pos, problem.point_radii, problem.centers[:, i], r).distance
        for i, r in enumerate(problem.sphere_radii)
    ]
    for sphere, d in zip(world.scene.active_spheres, per_part, strict=True):
        print(f"{sphere.part}: min clearance {d.min():+.3f} m")
    print(f"status {outcome.metrics['optimized']['status']}")
    k = int(np.argmin(np.min([d.min(axis=1) for d in per_part], axis=0)))
    scene = world.scene
    scene.set_human_frame(problem.human, k)
    scene.set_arm_q(outcome.optimized[k], ctrl=False)
    scene.forward()
    image = scene.render(args.camera, width=args.width, height=args.height)
    with atomic_path(args.out) as tmp:
        iio.imwrite(tmp, image)
    scene.close()
    print(f"wrote {args.out} (waypoint {k} of {problem.n})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
