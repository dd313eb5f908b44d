"""``--jobs`` / ``--dask`` of the commands that fan out (``learn``, ``run``)."""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator, Sequence
from concurrent.futures import Executor

__all__ = ["add_executor_arguments", "executor_from_args"]


def add_executor_arguments(p: argparse.ArgumentParser, *, jobs_help: str) -> None:
    """Add ``--jobs N`` and ``--dask local[:N]|tcp://host:port``."""
    p.add_argument("--jobs", type=int, default=None, metavar="N", help=jobs_help)
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on Dask: local (one worker per core), local:N (N worker processes) or the "
        "address of a running scheduler, e.g. tcp://host:8786 (needs pip install 'mjcost[dask]')",
    )


@contextlib.contextmanager
def executor_from_args(
    args: argparse.Namespace,
    *,
    jobs: int = 1,
    dask: str | None = None,
    preload: Sequence[str] = (),
) -> Iterator[Executor]:
    """The executor of ``--jobs`` / ``--dask`` (falling back to ``jobs`` / ``dask``), closed on
    exit, its workers with ``preload`` imported. ``--jobs`` alone overrides a ``dask`` default
    (the task file's ``[run] dask``)."""
    from irl.executors import open_executor

    if args.dask is not None:
        dask = args.dask
    elif args.jobs is not None:
        dask = None
    with open_executor(
        jobs if args.jobs is None else args.jobs,
        dask,
        log=lambda m: print(m, flush=True),
        preload=preload,
    ) as ex:
        yield ex
