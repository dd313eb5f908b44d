"""``mjcost export``: write a costmap as a mesh, a MuJoCo scene with keyframes, or spheres.json."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``export`` subcommand."""
    from mjcost.app.commands._inputs import add_costmap_arguments, add_robot_arguments

    p = sub.add_parser(
        "export",
        help="export a costmap: mesh (glb/stl/obj), MJCF scene with keyframes, spheres.json",
        description=(
            "Sample the costmap spheres of a plan directory (or of a recording with a radius) at "
            "the recording's frames and write them for other tools: --mesh (trimesh; one frame, "
            "or with --frames a glTF scene with one node per frame, or a folder for stl/obj), "
            "--mjcf (the whole scene written by MjSpec with one keyframe per frame: the "
            "person's mocap poses and the plan's arm configuration; open it with "
            "`python -m mujoco.viewer --mjcf FILE`), --spheres (per frame, centre and radius of "
            "each sphere in the robot's base frame; schema in mjcost.check.export.SPHERES_SCHEMA). "
            "Meshes and spheres.json are in the robot's base frame (x forward, z up, metres)."
        ),
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--plan-dir", type=Path, help="plan directory written by `mjcost plan`")
    src.add_argument("--recording", type=Path, help="recording file (.skeleton)")
    add_costmap_arguments(p, required=False)
    add_robot_arguments(p)
    f = p.add_mutually_exclusive_group()
    f.add_argument(
        "--frame",
        type=int,
        metavar="K",
        help="recording frame to export (default: every frame for --mjcf/--spheres; for "
        "--mesh the frame where r's end effector comes closest to the costmap)",
    )
    f.add_argument("--frames", action="store_true", help="every frame (also for --mesh)")
    p.add_argument("--mesh", type=Path, help="mesh file: .glb, .gltf, .stl, .obj or .ply")
    p.add_argument("--mjcf", type=Path, help="MJCF scene file (.xml) with one keyframe per frame")
    p.add_argument("--spheres", type=Path, help="spheres.json (robot base frame)")
    p.set_defaults(run=run)


def _world(args: argparse.Namespace):
    """(world, plan files or None) from the command's source options."""
    from mjcost.app.commands._inputs import plan_dir_scenario, scenario_from_args

    if args.plan_dir is not None:
        names = ("radius", "radii", "action", "part", "robot", "ee_site", "joints", "robot_body")
        files, scenario = plan_dir_scenario(args, "--recording", names)
        return scenario.build(), files
    return scenario_from_args(args).build(), None


def run(args: argparse.Namespace) -> int:
    """Export and report what was written."""
    from mjcost.check import export
    from mjcost.errors import InvalidParameterError

    if args.mesh is None and args.mjcf is None and args.spheres is None:
        raise InvalidParameterError("nothing to export: give --mesh F, --mjcf F and/or --spheres F")
    if args.mesh is not None:
        export.check_mesh_suffix(args.mesh)
    world, files = _world(args)
    all_frames = export.costmap_frames(world, None if args.frame is None else args.frame)
    written = []
    if args.mesh is not None:
        if args.frame is None and not args.frames:
            k = export.closest_frame(world)
            mesh_frames = export.costmap_frames(world, k)
        else:
            mesh_frames = all_frames
        out = export.export_mesh(mesh_frames, args.mesh, per_frame=args.frames)
        what = f"{len(mesh_frames)} frame(s)" if args.frames else f"frame {mesh_frames.frames[0]}"
        written.append(f"mesh {out} ({what})")
    if args.spheres is not None:
        out = export.export_spheres(all_frames, args.spheres)
        written.append(f"spheres {out} ({len(all_frames)} frame(s))")
    if args.mjcf is not None:
        q = None
        if files is not None:
            q = export.plan_configurations(files.times, files.optimized, all_frames.times)
        out = export.export_mjcf(world, all_frames, args.mjcf, arm_q=q)
        arm = "the plan's arm configuration" if q is not None else "the arm at home"
        written.append(f"MJCF {out} ({len(all_frames)} keyframe(s), {arm})")
    spheres = ", ".join(
        f"{p} {r:.2f} m" for p, r in zip(all_frames.parts, all_frames.radii, strict=True)
    )
    print(f"costmap spheres: {spheres}")
    for line in written:
        print(f"wrote {line}")
    return 0
