"""``mjcost run TASK.toml``: a task end to end (learn, plan, validate, render, report)."""

from __future__ import annotations

import argparse
from pathlib import Path

from mjcost.app.commands._executor import add_executor_arguments

__all__ = ["register", "run"]


def _recordings(value: str) -> int | str:
    if value == "all":
        return value
    try:
        n = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected an integer >= 0 or all, got {value!r}"
        ) from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0 or all, got {value!r}")
    return n


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``run`` subcommand."""
    p = sub.add_parser(
        "run",
        help="run a task file: learn its radius, plan around its recordings, validate, render",
        description=(
            "Read a TOML task file (see `mjcost run --show-defaults` for every key and its "
            "default), learn the task's costmap radius from its recordings (or reuse a cached "
            "result, or use a fixed radius), plan around the first recordings, validate the "
            "plans in simulation, render videos, and write report.md and report.json. "
            "Exit codes: 0 every plan succeeded; 2 bad input (nothing planned); 3 the outputs "
            "were written but at least one plan falls short (its status in the report says why)."
        ),
    )
    p.add_argument("task", type=Path, nargs="?", metavar="TASK.toml", help="the task file")
    p.add_argument("--out", type=Path, help="output directory (default: runs/<task name>)")
    p.add_argument(
        "--recordings",
        type=_recordings,
        metavar="N|all",
        help="how many recordings to plan around, or all",
    )
    p.add_argument("--no-render", action="store_true", help="skip the videos")
    p.add_argument("--check", action="store_true", help="only validate the task file")
    p.add_argument("--show-defaults", action="store_true", help="print every key's default")
    add_executor_arguments(p, jobs_help="worker processes for the recordings (default: [run] jobs)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Validate and run the task."""
    from mjcost.app.tasks import default_task_dict, load_task, toml_value
    from mjcost.errors import TaskFileError

    if args.show_defaults:
        for section, keys in default_task_dict().items():
            print(f"[{section}]")
            for key, value in keys.items():
                print(f"# {key} = (not set)" if value is None else f"{key} = {toml_value(value)}")
            print()
        return 0
    if args.task is None:
        raise TaskFileError("give a task file: mjcost run TASK.toml (see examples/tasks/)")
    task = load_task(args.task)
    if args.check:
        print(f"{args.task}: valid task {task.task.name!r}")
        return 0
    from mjcost.app.batch import WORKER_MODULES
    from mjcost.app.commands._executor import executor_from_args
    from mjcost.app.runner import run_task

    out = args.out if args.out is not None else Path("runs") / task.slug
    with executor_from_args(
        args, jobs=task.run.jobs, dask=task.run.dask, preload=WORKER_MODULES
    ) as executor:
        report = run_task(
            task,
            out,
            recordings=args.recordings,
            render=False if args.no_render else None,
            executor=executor,
        )
    print(f"wrote {report.report_md} and {report.report_json} in {report.seconds:.1f} s")
    sources = report.recordings[0].optimized.get("limits_source", {}) if report.recordings else {}
    defaulted = [k for k, v in sources.items() if "default" in str(v)]
    if defaulted:  # one line, as `mjcost plan` says it
        print(
            f"limits: the arm file gives no {'/'.join(defaulted)} limits; planned with mjcost's "
            "conservative defaults (robot.velocity_limit ... to give yours; docs/your-arm.md)"
        )
    if report.failed:
        print(
            f"{len(report.failed)} recording(s) failed (listed in {report.report_md}); rerun to retry them"
        )
        # Bad input in every failed recording is exit 2; a job that crashed is a bug: exit 1.
        return 2 if all(f.get("bad_input") for f in report.failed) else 1
    if report.failed_plans:
        print(
            f"{len(report.failed_plans)} of {len(report.recordings)} plans fall short: "
            + "; ".join(f"{r.recording.name} {r.optimized['status']}" for r in report.failed_plans)
        )
        return 3
    return 0
