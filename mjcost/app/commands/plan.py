"""``mjcost plan``: optimize an arm trajectory around a replayed recording's costmap."""

from __future__ import annotations

import argparse
from pathlib import Path

from mjcost.plan.options import GOAL_POLICIES, INIT_METHODS
from mjcost.plan.scenario import Scenario
from mjcost.plan.verdict import DEFAULT_GOAL_TOLERANCE

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``plan`` subcommand."""
    from mjcost.app.commands._inputs import add_scenario_arguments, finite_float

    p = sub.add_parser(
        "plan",
        help="plan a CHOMP trajectory around the human's learned costmap",
        description=(
            "Replay a recording's partner h with a costmap sphere on the hand, put the arm where "
            "the demonstrator r stood, and optimize a trajectory that stays smooth and out of the "
            "costmap. Without --start/--goal-* the paper's scenario: start at the arm's home, "
            "goal = r's terminal hand position, initial trajectory retargeted from r's hand path. "
            "The path is then timed under the arm's joint limits (slower than the recording where "
            "the limits ask for it) and checked at that timing. Exit codes: 0 the plan succeeded "
            "(goal reached within --goal-tolerance, clear of the costmap and obstacles at the "
            "executed timing, every joint limit held); 2 bad input (nothing written); 3 the "
            "outputs were written but the plan falls short: its status (INFEASIBLE, "
            "GOAL_UNREACHABLE, IN_COLLISION, TOUCHES_PERSON, IN_COSTMAP, LIMITS_EXCEEDED, "
            "FAILED) says why. The person's body (bone capsules + --body-margin) is a hard "
            "constraint unless --body ignore."
        ),
    )
    add_scenario_arguments(p)
    p.add_argument(
        "--start", type=finite_float, nargs="+", metavar="Q", help="start configuration [rad]"
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--goal-xyz", type=finite_float, nargs=3, metavar=("X", "Y", "Z"), help="goal [m]"
    )
    g.add_argument(
        "--goal-q", type=finite_float, nargs="+", metavar="Q", help="goal configuration [rad]"
    )
    p.add_argument("--init", choices=INIT_METHODS, default=INIT_METHODS[0])
    p.add_argument("--goal-policy", choices=GOAL_POLICIES, default=GOAL_POLICIES[0])
    p.add_argument(
        "--placement",
        help="demonstrator: the arm stands where r stood (the default); facing: h stands in "
        "front of an arm at the origin (mjcost.plan.scenario.Scenario.placement)",
    )
    p.add_argument(
        "--human-xy",
        type=finite_float,
        nargs=2,
        metavar=("X", "Y"),
        help="with --placement facing: where h stands [m] (default: the scenario's, 1.2 0)",
    )
    p.add_argument(
        "--profile",
        help="penalty shape: epsilon (CHOMP's potential, the default) or learned (the radial "
        "profile stored in --radii by `mjcost learn`)",
    )
    p.add_argument("--waypoints", type=int, default=Scenario.n_waypoints)
    p.add_argument(
        "--goal-tolerance",
        type=finite_float,
        default=DEFAULT_GOAL_TOLERANCE,
        metavar="M",
        help="end-effector goal tolerance of a successful plan [m] (default %(default)s)",
    )
    p.add_argument("--out", type=Path, default=Path("plan_out"), help="output directory")
    p.set_defaults(run=run)


def profile_from_radii(path: Path, action: str | None):
    """The learned :class:`irl.costmap.profile.RadialProfile` of a task in radii.json (its first part's
    with ``"parts"``).

    Raises:
        InvalidParameterError: The file has no profile for the task (learned before profiles).
    """
    import json

    from irl.costmap.profile import RadialProfile
    from mjcost.app.commands._inputs import task_from_radii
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


def goal_line(goal, radius: float) -> str | None:
    """The line ``plan`` prints about the goal (None: nothing to say), from the same
    :class:`mjcost.plan.planner.GoalInfo` that metrics.json's ``goal`` is written from."""
    if goal.projected:
        return (
            f"goal: r's terminal hand lay inside the {radius:.2f} m costmap; moved it "
            f"{goal.shift_m * 100:.1f} cm out to the boundary (--goal-policy keep to keep it)"
        )
    if goal.in_costmap and goal.still_in_costmap:
        return "goal: inside the costmap (kept: --goal-policy keep); the plan cannot be clear"
    if goal.in_costmap:  # the goal IK found a clear arm configuration at the same target
        return (
            "goal: the first IK branch at r's terminal hand lay inside the costmap; the goal IK "
            "found a clear one at the same target (kept: --goal-policy keep)"
        )
    return None


def run(args: argparse.Namespace) -> int:
    """Plan and write the plan directory."""
    from mjcost.app.commands._inputs import scenario_from_args
    from mjcost.errors import InvalidParameterError
    from mjcost.plan.files import write_plan_dir

    placement = {} if args.placement is None else {"placement": args.placement}
    if args.human_xy is not None:
        placement["human_xy"] = tuple(args.human_xy)
    scenario = scenario_from_args(args, n_waypoints=args.waypoints, **placement)
    radius = scenario.radius
    if not args.goal_tolerance > 0:
        raise InvalidParameterError(f"--goal-tolerance must be > 0 [m], got {args.goal_tolerance}")
    config = None
    if args.profile not in (None, "epsilon"):
        if args.profile != "learned":
            raise InvalidParameterError(
                f"unknown --profile {args.profile!r}; valid choices: epsilon, learned"
            )
        if args.radii is None:
            raise InvalidParameterError("--profile learned reads the profile from --radii FILE")
        from mjcost.plan.chomp_types import ChompConfig

        config = ChompConfig(profiles=(("costmap", profile_from_radii(args.radii, args.action)),))
    world = scenario.build()
    problem = world.problem()
    from mjcost.app.arm_info import arm_lines, arm_metrics

    for line in arm_lines(world, problem.limits, start_given=args.start is not None):
        print(line)
    try:
        outcome = problem.plan(
            config=config,
            q_start=args.start,
            goal_q=args.goal_q,
            goal_xyz=args.goal_xyz,
            init=args.init,
            goal_policy=args.goal_policy,
            goal_tolerance=args.goal_tolerance,
        )
    except InvalidParameterError as exc:  # name the options, not the library's arguments
        msg = str(exc).replace("q_start", "--start").replace("goal_q", "--goal-q")
        raise InvalidParameterError(msg.replace("goal_xyz", "--goal-xyz")) from None
    arm = arm_metrics(world, outcome, start_given=args.start is not None)
    files = write_plan_dir(args.out, scenario, outcome, arm=arm)
    m0, m1 = outcome.metrics["initial"], outcome.metrics["optimized"]
    goal_text = goal_line(outcome.goal, radius)
    if goal_text is not None:
        print(goal_text)
    print(
        f"{'':10s} {'penetration':>12s} {'clearance':>10s} {'jerk':>10s} {'path':>7s}\n"
        f"{'initial':10s} {m0['max_penetration_m'] * 1000:9.1f} mm {m0['min_clearance_m']:8.3f} m "
        f"{m0['mean_sq_jerk']:10.3g} {m0['path_length_m']:5.2f} m\n"
        f"{'optimized':10s} {m1['max_penetration_m'] * 1000:9.1f} mm {m1['min_clearance_m']:8.3f} m "
        f"{m1['mean_sq_jerk']:10.3g} {m1['path_length_m']:5.2f} m"
    )

    def ratio(key: str) -> str:  # an absent limit is said so, never "0.00x" of nothing
        return "no limit" if m1[key] is None else f"{m1[key]:.2f}x"

    print(
        f"executed in {m1['executed_duration_s']:.2f} s for a {m1['recording_duration_s']:.2f} s "
        f"clip (stretch {m1['stretch']:.2f}); peak joint speed {ratio('max_velocity_ratio')}, "
        f"acceleration {ratio('max_acceleration_ratio')}, jerk {ratio('max_jerk_ratio')} "
        "the limits"
    )
    c = m1["checks"]
    if c["min_body_clearance_m"] is not None:  # the clearance to the capsules themselves
        gap = (c["min_body_clearance_m"] + c["body_margin_m"]) * 100
        kind = "a hard constraint" if c["body_obstacle"] else "ignored (--body ignore)"
        print(f"person: the arm keeps {gap:+.1f} cm from the person's body ({kind})")
    print(
        f"status {m1['status']} after {m1['iterations']} iterations in "
        f"{m1['plan_time_s'] * 1000:.0f} ms; wrote {files['trajectory']} and {files['metrics']}"
    )
    if not outcome.success:
        print(f"the plan falls short: {m1['status']}: {m1['status_message']}")
        return 3
    return 0
