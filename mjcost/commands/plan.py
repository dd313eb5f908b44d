"""``mjcost plan``: optimize an arm trajectory around a replayed recording's costmap."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``plan`` subcommand."""
    from mjcost.commands._inputs import add_costmap_arguments, add_robot_arguments

    p = sub.add_parser(
        "plan",
        help="plan a CHOMP trajectory around the human's learned costmap",
        description=(
            "Replay a recording's partner h with a costmap sphere on the hand, put the arm where "
            "the demonstrator r stood, and optimize a trajectory that stays smooth and out of the "
            "costmap. Without --start/--goal-* the paper's scenario: start at the arm's home, "
            "goal = r's terminal hand position, initial trajectory retargeted from r's hand path."
        ),
    )
    p.add_argument("--recording", type=Path, required=True, help="recording file (.skeleton)")
    add_costmap_arguments(p, required=True)
    add_robot_arguments(p)
    p.add_argument("--start", type=float, nargs="+", metavar="Q", help="start configuration [rad]")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--goal-xyz", type=float, nargs=3, metavar=("X", "Y", "Z"), help="goal [m]")
    g.add_argument("--goal-q", type=float, nargs="+", metavar="Q", help="goal configuration [rad]")
    p.add_argument("--init", choices=("retarget", "line"), default="retarget")
    p.add_argument("--goal-policy", choices=("project", "keep"), default="project")
    p.add_argument(
        "--placement",
        help="demonstrator: the arm stands where r stood (the default); facing: h stands in "
        "front of an arm at the origin (mjcost.scenario.Scenario.placement)",
    )
    p.add_argument(
        "--profile",
        help="penalty shape: epsilon (CHOMP's potential, the default) or learned (the radial "
        "profile stored in --radii by `mjcost learn`)",
    )
    p.add_argument("--waypoints", type=int, default=64)
    p.add_argument("--out", type=Path, default=Path("plan_out"), help="output directory")
    p.set_defaults(run=run)


def radius_from_radii(path: Path, action: str | None) -> tuple[str, float]:
    """(task, radius) for ``action`` from a radii.json file."""
    task, radius, _ = task_from_radii(path, action)
    return task, radius


def task_from_radii(
    path: Path, action: str | None
) -> tuple[str, float, tuple[tuple[str, float], ...]]:
    """(task, radius, parts) for ``action`` from a radii.json file (version 1 or 2).

    ``parts`` are the (joint name, radius [m]) pairs of a version-2 entry's ``"parts"``, empty
    for version 1 (one sphere on the right hand).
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
        if part.get("radius_m") is not None
    )
    return key, float(parts[0][1] if parts else entry["radius_m"]), parts


def profile_from_radii(path: Path, action: str | None):
    """The learned :class:`irl.profile.RadialProfile` of a task in radii.json (its first part's
    with ``"parts"``).

    Raises:
        InvalidParameterError: The file has no profile for the task (learned before profiles).
    """
    import json

    from irl.profile import RadialProfile
    from mjcost.errors import InvalidParameterError

    key, _, parts = task_from_radii(path, action)
    entry = json.loads(Path(path).read_text())["tasks"][key]
    if parts:
        entry = entry["parts"][parts[0][0]]
    if "profile" not in entry:
        raise InvalidParameterError(
            f"{path}: task {key} has no learned profile; run `mjcost learn` again to add one"
        )
    return RadialProfile.from_dict(entry["profile"])


def run(args: argparse.Namespace) -> int:
    """Plan and write the plan directory."""
    from mjcost.commands._inputs import costmap_parts
    from mjcost.errors import InvalidParameterError
    from mjcost.plan_io import write_plan_dir
    from mjcost.scenario import Scenario

    task, radius, parts = costmap_parts(args)
    if args.robot is not None and (args.ee_site is None or not args.joints):
        raise InvalidParameterError("--robot needs --ee-site NAME and --joints J1 J2 ...")
    scenario = Scenario(
        recording=str(args.recording),
        radii=((task, radius),),
        parts=parts,
        robot_body=args.robot_body,
        arm_path=None if args.robot is None else str(args.robot),
        ee_site=args.ee_site,
        arm_joints=None if args.joints is None else tuple(args.joints),
        n_waypoints=args.waypoints,
        **({} if args.placement is None else {"placement": args.placement}),
    )
    config = None
    if args.profile not in (None, "epsilon"):
        if args.profile != "learned":
            raise InvalidParameterError(
                f"unknown --profile {args.profile!r}; valid choices: epsilon, learned"
            )
        if args.radii is None:
            raise InvalidParameterError("--profile learned reads the profile from --radii FILE")
        from mjcost.chomp import ChompConfig

        config = ChompConfig(profiles=(("costmap", profile_from_radii(args.radii, args.action)),))
    world = scenario.build()
    problem = world.problem()
    outcome = problem.plan(
        config=config,
        q_start=args.start,
        goal_q=args.goal_q,
        goal_xyz=args.goal_xyz,
        init=args.init,
        goal_policy=args.goal_policy,
    )
    files = write_plan_dir(args.out, scenario, outcome)
    m0, m1 = outcome.metrics["initial"], outcome.metrics["optimized"]
    goal = outcome.goal
    if goal.projected:
        print(
            f"goal: r's terminal hand lay inside the {radius:.2f} m costmap; moved it "
            f"{goal.shift_m * 100:.1f} cm out to the boundary (--goal-policy keep to keep it)"
        )
    elif goal.in_costmap:
        print("goal: inside the costmap (kept: --goal-policy keep); the plan cannot be clear")
    print(
        f"{'':10s} {'penetration':>12s} {'clearance':>10s} {'jerk':>10s} {'path':>7s}\n"
        f"{'initial':10s} {m0['max_penetration_m'] * 1000:9.1f} mm {m0['min_clearance_m']:8.3f} m "
        f"{m0['mean_sq_jerk']:10.3g} {m0['path_length_m']:5.2f} m\n"
        f"{'optimized':10s} {m1['max_penetration_m'] * 1000:9.1f} mm {m1['min_clearance_m']:8.3f} m "
        f"{m1['mean_sq_jerk']:10.3g} {m1['path_length_m']:5.2f} m"
    )
    print(
        f"status {m1['status']} after {m1['iterations']} iterations in "
        f"{m1['plan_time_s'] * 1000:.0f} ms; wrote {files['trajectory']} and {files['metrics']}"
    )
    return 0
