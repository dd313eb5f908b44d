"""``mjcost demo [--out DIR]``: the whole method on generated data (what ``make demo`` runs)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    p = sub.add_parser(
        "demo",
        help="run the grid world and two synthetic tasks (knife 0.5 m, cheers 0.2 m) end to end",
        description=(
            "Run the paper's grid-world check, generate synthetic NTU recordings of two tasks "
            "(wield knife: demonstrators keep 0.5 m; cheers and drink: 0.2 m), and run both as "
            "task files: learn each radius, plan around recordings, validate and render. "
            "Prints a summary table and where the videos and reports are."
        ),
    )
    p.add_argument("--out", type=Path, default=Path("demo_out"), help="output directory")
    p.add_argument("--quick", action="store_true", help="small sizes (a smoke test)")
    p.add_argument("--no-render", action="store_true", help="skip the videos")
    p.add_argument("--recordings", type=int, help="recordings planned per task")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the demo."""
    import dataclasses

    from mjcost.app.demo import DemoConfig, run_demo

    cfg = DemoConfig()
    if args.quick:
        cfg = DemoConfig(
            n_demos=12, recordings=1, bootstrap=3, size=(160, 120), gridworld_demos=600
        )
    if args.no_render:
        cfg = dataclasses.replace(cfg, render=False)
    if args.recordings is not None:
        cfg = dataclasses.replace(cfg, recordings=args.recordings)
    result = run_demo(args.out, cfg)
    failed = [r for report in result.reports.values() for r in report.failed_plans]
    if failed:
        print(
            f"{len(failed)} plan(s) fall short: "
            + "; ".join(f"{r.recording.name} {r.optimized['status']}" for r in failed)
        )
        return 3
    return 0
