"""``mjcost export``: write a costmap as a mesh, a MuJoCo scene with keyframes, spheres.json, or a
plan (or stream run) with its person and costmap as a ROS 2 bag."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``export`` subcommand."""
    from mjcost.app.commands._inputs import add_costmap_arguments, add_robot_arguments

    p = sub.add_parser(
        "export",
        help="export a costmap: mesh (glb/stl/obj), MJCF scene with keyframes, spheres.json, "
        "ROS 2 bag",
        description=(
            "Sample the costmap spheres of a plan directory (or of a recording with a radius) at "
            "the recording's frames and write them for other tools: --mesh (trimesh; one frame, "
            "or with --frames a glTF scene with one node per frame, or a folder for stl/obj), "
            "--mjcf (the whole scene written by MjSpec with one keyframe per frame: the "
            "person's mocap poses and the plan's arm configuration; open it with "
            "`python -m mujoco.viewer --mjcf FILE`), --spheres (per frame, centre and radius of "
            "each sphere in the robot's base frame; schema in mjcost.check.export.SPHERES_SCHEMA). "
            "--rosbag (a plan or stream directory as a ROS 2 bag, MCAP: /joint_states, "
            "/mjcost/trajectory, /mjcost/person, /mjcost/costmap, /tf, /tf_static; see "
            "mjcost.check.rosbag_export). "
            "Meshes and spheres.json are in the robot's base frame (x forward, z up, metres)."
        ),
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--plan-dir", type=Path, help="plan directory written by `mjcost plan`")
    src.add_argument("--recording", type=Path, help="recording file (.skeleton)")
    src.add_argument(
        "--stream-dir", type=Path, help="output directory of `mjcost stream` (for --rosbag)"
    )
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
    p.add_argument(
        "--rosbag",
        type=Path,
        metavar="OUT",
        help="ROS 2 bag directory (MCAP) of the executed trajectory, person and costmap "
        "(needs --plan-dir or --stream-dir; needs the extra mjcost[ros])",
    )
    p.set_defaults(run=run)


def _world(args: argparse.Namespace):
    """(world, plan files or None) from the command's source options."""
    import dataclasses

    from mjcost.app.commands._inputs import plan_dir_scenario, recording_path, scenario_from_args

    names = ("radius", "radii", "action", "part", "robot", "ee_site", "joints", "robot_body")
    if args.plan_dir is not None:
        files, scenario = plan_dir_scenario(args, "--recording", names)
        return scenario.build(), files
    if args.stream_dir is not None:
        from mjcost.check.rosbag_export import stream_scenario

        scenario = stream_scenario(args.stream_dir)
        rec = recording_path(scenario.recording, args.stream_dir)
        return dataclasses.replace(scenario, recording=rec).build(), None
    return scenario_from_args(args).build(), None


def run(args: argparse.Namespace) -> int:
    """Export and report what was written."""
    from mjcost.check import export
    from mjcost.errors import InvalidParameterError

    if args.mesh is None and args.mjcf is None and args.spheres is None and args.rosbag is None:
        raise InvalidParameterError(
            "nothing to export: give --mesh F, --mjcf F, --spheres F and/or --rosbag DIR"
        )
    if args.rosbag is not None and args.plan_dir is None and args.stream_dir is None:
        raise InvalidParameterError("--rosbag needs --plan-dir or --stream-dir (a trajectory)")
    if args.stream_dir is not None and (args.mesh or args.mjcf or args.spheres):
        raise InvalidParameterError("--stream-dir exports --rosbag only")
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
    if args.rosbag is not None:
        from mjcost.check import rosbag_export

        if args.plan_dir is not None:
            executed = rosbag_export.plan_trajectory(args.plan_dir)
        else:
            executed = rosbag_export.stream_trajectory(args.stream_dir)
        out = rosbag_export.export_rosbag(world, executed, args.rosbag)
        written.append(
            f"ROS 2 bag {out} ({len(executed.times)} samples over "
            f"{executed.times[-1] - executed.times[0]:.2f} s; topics "
            f"{', '.join(rosbag_export.TOPICS)})"
        )
    spheres = ", ".join(
        f"{p} {r:.2f} m" for p, r in zip(all_frames.parts, all_frames.radii, strict=True)
    )
    print(f"costmap spheres: {spheres}")
    for line in written:
        print(f"wrote {line}")
    return 0
