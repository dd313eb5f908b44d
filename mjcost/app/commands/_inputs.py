"""Inputs shared by ``mjcost render`` and ``mjcost validate``: a plan directory or a trajectory.

``--plan-dir DIR`` (written by ``mjcost plan``) gives the scenario, the optimized and the initial
trajectory and the planner's metrics. ``--trajectory FILE --recording FILE --radius R`` gives a
bare trajectory: an ``.npz`` with ``q`` (n, d) [rad] and optionally ``t`` (n,) [s] (default: the
recording's planning grid with n waypoints) and ``q_init`` (n, d) [rad].
"""

from __future__ import annotations

import argparse
import dataclasses
import zipfile
from pathlib import Path
from typing import Any

from irl.errors import MjcostError

__all__ = [
    "Inputs",
    "add_costmap_arguments",
    "add_input_arguments",
    "add_limit_arguments",
    "add_robot_arguments",
    "add_scenario_arguments",
    "costmap_parts",
    "finite_float",
    "load_inputs",
    "plan_dir_scenario",
    "recording_path",
    "scenario_from_args",
    "task_from_radii",
]


def finite_float(text: str) -> float:
    """argparse type: a finite number (``nan`` and ``inf`` are refused with a one-line error)."""
    import math

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def add_limit_arguments(p: argparse.ArgumentParser) -> None:
    """Add the joint-limit overrides (one value for all joints or one per joint)."""
    for name, unit in (("velocity", "rad/s"), ("acceleration", "rad/s^2"), ("jerk", "rad/s^3")):
        p.add_argument(
            f"--{name}-limit",
            type=finite_float,
            nargs="+",
            metavar="L",
            help=f"override the arm's joint {name} limits [{unit}]: one value or one per joint",
        )


def add_robot_arguments(p: argparse.ArgumentParser) -> None:
    """Add the demonstrator and user-arm options shared by plan, validate and render."""
    p.add_argument("--robot-body", type=int, help="body index of the demonstrator (default: auto)")
    p.add_argument("--robot", type=Path, help="MJCF of your own arm (default: built-in 7-DOF)")
    p.add_argument(
        "--ee-site",
        help="end-effector site (or body) of --robot (default: the only site on its chain's "
        "last body)",
    )
    p.add_argument(
        "--joints",
        nargs="+",
        help="arm joint names of --robot (default: the hinge/slide joints of its chain)",
    )


def add_costmap_arguments(p: argparse.ArgumentParser, *, required: bool) -> None:
    """Add ``--radius R | --radii FILE``, ``--action ID`` and ``--part JOINT=R`` (see
    :func:`costmap_parts`)."""
    r = p.add_mutually_exclusive_group(required=required)
    r.add_argument("--radius", type=finite_float, help="costmap radius [m]")
    r.add_argument("--radii", type=Path, help="radii.json written by `mjcost learn`")
    p.add_argument("--action", type=str, help="task in --radii, e.g. 107 or A107")
    p.add_argument(
        "--part",
        action="append",
        metavar="JOINT=R",
        help="a costmap sphere of radius R [m] on h's JOINT (Kinect name, e.g. Head=0.6; "
        "repeatable; with --radius the right hand keeps R, with --radii the file's parts are "
        "replaced)",
    )


def task_from_radii(
    path: Path, action: str | None
) -> tuple[str, float, tuple[tuple[str, float], ...]]:
    """(task, radius, parts) for ``action`` from a radii.json file (version 1 or 2).

    ``parts`` are the (joint name, radius [m]) pairs of a version-2 entry's ``"parts"``, empty
    for version 1 (one sphere on the right hand); parts written with ``"costmap": false`` (not
    identified by the demonstrations, :mod:`irl.costmap.identify`) are left out.
    """
    import json

    from mjcost.errors import InvalidParameterError

    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError as exc:
        raise InvalidParameterError(
            f"radii file {path} does not exist (run `mjcost learn`)"
        ) from exc
    except json.JSONDecodeError as exc:
        raise InvalidParameterError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from exc
    tasks = data.get("tasks", {}) if isinstance(data, dict) else {}
    if not tasks:
        raise InvalidParameterError(f"{path} lists no tasks")
    if action is None:
        if len(tasks) == 1:
            action = next(iter(tasks))
        else:
            raise InvalidParameterError(
                f"{path} has several tasks; choose one with --action: {', '.join(tasks)}"
            )
    key = action if action in tasks else f"A{int(action):03d}" if action.isdigit() else action
    if key not in tasks:
        raise InvalidParameterError(
            f"task {action!r} is not in {path}; valid choices: {', '.join(tasks)}"
        )
    entry = tasks[key]
    parts = tuple(
        (str(name), float(part["radius_m"]))
        for name, part in (entry.get("parts") or {}).items()
        if part.get("radius_m") is not None and part.get("costmap", True) is not False
    )
    return key, float(parts[0][1] if parts else entry["radius_m"]), parts


def costmap_parts(args: argparse.Namespace) -> tuple[str, float, tuple[tuple[str, float], ...]]:
    """(task, radius, parts) from ``--radius``/``--radii``/``--action`` and ``--part``.

    Raises:
        InvalidParameterError: Inconsistent options or a malformed ``--part``.
    """
    from irl.data.recording import JOINT_NAMES, joint_index
    from mjcost.errors import InvalidParameterError

    if args.radii is not None:
        task, radius, parts = task_from_radii(args.radii, args.action)
    elif args.radius is not None:
        if args.action is not None:
            raise InvalidParameterError("--action selects a task of --radii; with --radius omit it")
        task, radius, parts = "default", float(args.radius), ()
    else:
        raise InvalidParameterError("give --radius R [m] or --radii radii.json")
    if not getattr(args, "part", None):
        return task, radius, parts
    given = []
    for item in args.part:
        name, sep, value = item.partition("=")
        try:
            j = joint_index(name.strip())
            r = float(value)
        except (ValueError, LookupError, MjcostError) as exc:
            raise InvalidParameterError(
                f"--part {item!r}: expected JOINT=R with R in metres and JOINT one of "
                f"{', '.join(JOINT_NAMES)}"
            ) from exc
        if not sep or not (r > 0 and r < float("inf")):
            raise InvalidParameterError(f"--part {item!r}: expected JOINT=R with R > 0 [m]")
        given.append((JOINT_NAMES[j], r))
    if args.radii is None:
        given.insert(0, ("HandRight", radius))
    return task, given[0][1], tuple(dict(given).items())


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--recording``, the costmap options (:func:`add_costmap_arguments`), the robot
    options, the joint-limit overrides and the recording format (``mjcost plan``, ``mjcost
    stream``)."""
    from mjcost.app.commands._formats import add_format_arguments

    p.add_argument(
        "--recording",
        type=Path,
        required=True,
        help="recording (.skeleton, .c3d, first .bvh of a pair, ROS bag directory or .mcap)",
    )
    add_costmap_arguments(p, required=True)
    add_robot_arguments(p)
    p.add_argument(
        "--mount",
        help="auto (the default: on the floor when --robot brings its own pedestal), pedestal "
        "or floor (docs/your-arm.md)",
    )
    p.add_argument(
        "--base-yaw-offset",
        type=finite_float,
        metavar="RAD",
        help="turn the arm's base this much beyond facing the person [rad] (default 0)",
    )
    add_limit_arguments(p)
    add_format_arguments(p)
    add_body_arguments(p)


def add_body_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--body`` and ``--body-margin`` (the person's body as an obstacle, docs/person-safety.md)."""
    from mjcost.sim.body import BODY_MARGIN, BODY_MODES

    p.add_argument(
        "--body",
        choices=BODY_MODES,
        help="the person's body: a hard constraint (obstacle, the default) or ignored (the "
        "paper's setting: only the costmap)",
    )
    p.add_argument(
        "--body-margin",
        type=finite_float,
        metavar="M",
        help=f"[m] safety margin on the person's bone capsules (default {BODY_MARGIN:g})",
    )


def scenario_from_args(args: argparse.Namespace, **kwargs: Any) -> Any:
    """The :class:`mjcost.plan.scenario.Scenario` of :func:`add_scenario_arguments`' options
    (keywords such as ``n_waypoints`` passed on).

    Raises:
        InvalidParameterError: Inconsistent options (named).
    """
    from mjcost.errors import InvalidParameterError
    from mjcost.plan.scenario import Scenario

    task, radius, parts = costmap_parts(args)
    if args.robot is None and (args.ee_site is not None or args.joints):
        raise InvalidParameterError("--ee-site and --joints describe --robot FILE; give it too")
    if hasattr(args, "topic") and "data" not in kwargs:  # the recording-format options
        from irl.data.formats import DataFormat
        from mjcost.app.commands._formats import format_from_args

        data = format_from_args(args)
        if data != DataFormat():
            kwargs["data"] = data.to_dict()
    return Scenario(
        recording=str(args.recording),
        radii=((task, radius),),
        parts=parts,
        robot_body=args.robot_body,
        # absolute: render/validate read scenario.json from anywhere
        arm_path=None if args.robot is None else str(Path(args.robot).resolve()),
        ee_site=args.ee_site,
        arm_joints=None if args.joints is None else tuple(args.joints),
        **{
            k: getattr(args, k)
            for k in ("mount", "base_yaw_offset")
            if getattr(args, k, None) is not None
        },
        # commands without the limit overrides (export) keep the arm model's limits
        velocity_limit=getattr(args, "velocity_limit", None),
        acceleration_limit=getattr(args, "acceleration_limit", None),
        jerk_limit=getattr(args, "jerk_limit", None),
        **{  # commands without the body options keep the scenario's defaults
            k: v for k in ("body", "body_margin") if (v := getattr(args, k, None)) is not None
        },
        **kwargs,
    )


def add_input_arguments(p: argparse.ArgumentParser) -> None:
    """Add the plan-directory / trajectory-file options."""
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--plan-dir", type=Path, help="plan directory written by `mjcost plan`")
    src.add_argument(
        "--trajectory",
        type=Path,
        help="trajectory .npz: q (n, d) [rad], optional t (n,) [s] and q_init (n, d)",
    )
    p.add_argument("--recording", type=Path, help="recording (.skeleton) of --trajectory")
    p.add_argument("--radius", type=finite_float, help="costmap sphere radius [m] of --trajectory")
    add_robot_arguments(p)


@dataclasses.dataclass(eq=False)
class Inputs:
    """What the commands work on.

    Attributes:
        problem: The planning problem rebuilt from the scenario on the trajectory's grid.
        trajectories: Label -> (n, d) [rad] waypoints: ``initial`` (when known) first, then
            ``optimized`` (plan directory) or ``trajectory`` (file).
        main: Label of the trajectory that was planned/given.
        scenario: The scenario.
        metrics: The plan directory's metrics.json (None for a file).
        source: Where the trajectories came from.
    """

    problem: Any
    trajectories: dict[str, Any]
    main: str
    scenario: Any
    metrics: dict[str, Any] | None
    source: Path


def recording_path(recorded: str, plan_dir: Path) -> str:
    """The scenario's recording, also looked up relative to the plan directory."""
    p = Path(recorded)
    if p.exists() or p.is_absolute():
        return str(p)
    beside = plan_dir / p
    return str(beside) if beside.exists() else str(p)


def plan_dir_scenario(args: argparse.Namespace, other: str, names: tuple[str, ...]):
    """(plan files, scenario with its recording resolved) of ``--plan-dir``.

    Raises:
        InvalidParameterError: One of the options ``names`` (which belong to ``other``) is set.
    """
    from mjcost.errors import InvalidParameterError
    from mjcost.plan.files import read_plan_dir

    extra = [f"--{n.replace('_', '-')}" for n in names if getattr(args, n, None) is not None]
    if extra:
        raise InvalidParameterError(
            f"{', '.join(extra)} belong to {other}; --plan-dir takes them from "
            f"{args.plan_dir / 'scenario.json'}"
        )
    files = read_plan_dir(args.plan_dir)
    scenario = dataclasses.replace(
        files.scenario, recording=recording_path(files.scenario.recording, args.plan_dir)
    )
    return files, scenario


def load_inputs(args: argparse.Namespace) -> Inputs:
    """Build the problem and collect the trajectories (imports MuJoCo).

    Raises:
        InvalidParameterError: Missing or inconsistent options and files (named).
    """
    import numpy as np

    from mjcost.errors import InvalidParameterError
    from mjcost.plan.planner import PlanningProblem
    from mjcost.plan.scenario import Scenario

    if args.plan_dir is not None:
        files, scenario = plan_dir_scenario(
            args, "--trajectory", ("recording", "radius", "robot", "ee_site", "joints")
        )
        world = scenario.build()
        problem = PlanningProblem(world.scene, world.replay, files.times, limits=world.limits())
        return Inputs(
            problem=problem,
            trajectories={"initial": files.initial, "optimized": files.optimized},
            main="optimized",
            scenario=scenario,
            metrics=files.metrics,
            source=files.directory,
        )

    if args.recording is None or args.radius is None:
        raise InvalidParameterError("--trajectory needs --recording FILE and --radius R [m]")
    path = Path(args.trajectory)
    try:
        with np.load(path) as z:
            data = {k: np.asarray(z[k], dtype=float) for k in z.files}
    except FileNotFoundError as exc:
        raise InvalidParameterError(f"trajectory file {path} does not exist") from exc
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise InvalidParameterError(f"{path} is not an .npz trajectory file: {exc}") from exc
    if "q" not in data:
        raise InvalidParameterError(
            f"{path} has no array 'q' (n, d) [rad]; arrays found: {', '.join(data) or '(none)'}"
        )
    q = data["q"]
    if q.ndim != 2 or q.shape[0] < 3:
        raise InvalidParameterError(f"{path}: q must be (n, d) with n >= 3, got {q.shape}")
    scenario = Scenario(
        recording=str(args.recording),
        radii=(("default", float(args.radius)),),
        robot_body=args.robot_body,
        # absolute: render/validate read scenario.json from anywhere
        arm_path=None if args.robot is None else str(Path(args.robot).resolve()),
        ee_site=args.ee_site,
        arm_joints=None if args.joints is None else tuple(args.joints),
        n_waypoints=int(q.shape[0]),
    )
    world = scenario.build()
    times = data.get("t", world.times)
    if times.shape != (q.shape[0],):
        raise InvalidParameterError(f"{path}: t {times.shape} and q {q.shape} disagree")
    trajectories = {}
    if "q_init" in data:
        if data["q_init"].shape != q.shape:
            raise InvalidParameterError(
                f"{path}: q_init {data['q_init'].shape} and q {q.shape} disagree"
            )
        trajectories["initial"] = data["q_init"]
    trajectories["trajectory"] = q
    problem = PlanningProblem(world.scene, world.replay, times, limits=world.limits())
    return Inputs(
        problem=problem,
        trajectories=trajectories,
        main="trajectory",
        scenario=scenario,
        metrics=None,
        source=path,
    )
