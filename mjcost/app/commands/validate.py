"""``mjcost validate``: simulate planned trajectories and write validation.json and plots."""

from __future__ import annotations

import argparse
from pathlib import Path

from mjcost.app.commands._inputs import add_input_arguments
from mjcost.check.config import INTERPOLATIONS, VALIDATION_MODES, ValidationConfig

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``validate`` subcommand."""
    p = sub.add_parser(
        "validate",
        help="simulate a planned trajectory and measure clearance, contact force, tracking",
        description=(
            "Play trajectories on the position-controlled arm with mj_step while the person is "
            "replayed through mocap and the costmap sphere is a soft contact. Records clearance "
            "(planned and simulated), penetration, contact force with the sphere, tracking "
            "error, the clearance to the paper's cylinder baseline, and the per-frame cost of "
            "the sphere vs the cylinder query. With --plan-dir both the initial and the "
            "optimized trajectory are validated. Writes validation.json, clearance.png, "
            "contact_force.png and query_cost.png to --out."
        ),
    )
    add_input_arguments(p)
    p.add_argument("--out", type=Path, default=Path("validation"), help="output directory")
    d = ValidationConfig()
    p.add_argument(
        "--tolerance",
        type=float,
        default=d.penetration_tolerance,
        help=f"penetration tolerance [m] (default {d.penetration_tolerance:g})",
    )
    p.add_argument("--interpolation", choices=INTERPOLATIONS, default=d.interpolation)
    p.add_argument(
        "--mode",
        choices=VALIDATION_MODES,
        default=d.mode,
        help="dynamic: mj_step with the position servos; kinematic: qpos = plan",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Validate and write the report."""
    from mjcost.app.commands._inputs import load_inputs
    from mjcost.check.validate import validate_trajectories
    from mjcost.check.validation_report import write_validation

    config = ValidationConfig(
        interpolation=args.interpolation, penetration_tolerance=args.tolerance, mode=args.mode
    )
    inputs = load_inputs(args)
    results = validate_trajectories(inputs.problem, inputs.trajectories, config)
    files = write_validation(args.out, inputs.problem, results)
    print(
        "min clearance to the costmap sphere at the planner's waypoints (= `mjcost plan`), on "
        "the dense planned path and simulated; max simulated penetration, contact force and "
        "tracking error; min clearance to the cylinder baseline"
    )
    print(
        f"{'':10s} {'waypoints':>9s} {'planned':>9s} {'simulated':>10s} {'penetr.':>8s} "
        f"{'force':>8s} {'tracking':>11s} {'cylinder':>9s}"
    )
    for label, r in results.items():
        s = r.summary
        ok = "ok" if s["within_tolerance"] else f"FAIL (> {args.tolerance * 1000:g} mm)"
        print(
            f"{label:10s} {s['waypoint_min_clearance_m']:+8.3f}m "
            f"{s['kinematic_min_clearance_m']:+8.3f}m {s['simulated_min_clearance_m']:+9.3f}m "
            f"{s['simulated_max_penetration_m'] * 1000:6.1f}mm {s['max_contact_force_n']:7.1f}N "
            f"{s['max_tracking_error_rad'] * 1000:7.1f}mrad {s['cylinder_min_clearance_m']:+8.3f}m"
            f"  {ok}"
        )
        if r.note:
            print(f"  note: {r.note}")
    cost = {
        k: v["median"]
        for k, v in next(iter(results.values())).summary["query_us_per_frame"].items()
    }
    print(
        f"costmap query per frame: sphere {cost['sphere_points']:.1f} us, cylinder "
        f"{cost['cylinder_points']:.1f} us on body points; sphere {cost['sphere_geoms']:.1f} us, "
        f"cylinder {cost['cylinder_geoms']:.1f} us with mj_geomDistance"
    )
    print("wrote " + ", ".join(str(p) for p in files.values()))
    return 0
