"""Command-line interface: ``mjcost <command> ...`` (also ``python -m mjcost``).

The CLI is a thin layer over the library: every subcommand lives in its own module under
:mod:`mjcost.app.commands` and exposes ``register(subparsers)`` and ``run(args) -> int``. Modules
import their heavy dependencies (MuJoCo, matplotlib) inside ``run`` so ``mjcost --help`` is fast.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from mjcost.app.outputs import check_outputs
from mjcost.app.ranges import apply_option_ranges
from mjcost.errors import MjcostError

__all__ = ["main", "build_parser"]

# Subcommand modules in the order ``mjcost --help`` lists them.
_COMMANDS: tuple[str, ...] = (
    "demo",
    "run",
    "gridworld",
    "synth",
    "learn",
    "plan",
    "validate",
    "render",
    "stream",
    "export",
)


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="mjcost",
        description="Learn human-centred costmaps from two-person mocap and plan around them.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in _COMMANDS:
        module = importlib.import_module(f"mjcost.app.commands.{name}")
        module.register(sub)
    apply_option_ranges(parser)  # every numeric option's valid range (mjcost.app.ranges)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mjcost`` console script; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        check_outputs(args)  # before any work: a run that cannot write fails at once
        return int(args.run(args) or 0)
    except MjcostError as exc:
        print(f"mjcost {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path the user gave cannot be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"mjcost {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mjcost {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: one line, exit 1 (the traceback with -v)
        if args.verbose:
            raise
        print(
            f"mjcost {args.command}: internal error (a bug, please report it): "
            f"{type(exc).__name__}: {exc}; rerun with -v for the traceback",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
