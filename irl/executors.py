"""The executor seam: where independent tasks run (this process, a process pool, or Dask).

Everything that fans out (parsing files, learning tasks, planning recordings) takes a
:class:`concurrent.futures.Executor` and submits top-level functions to it; only
:func:`open_executor` knows which implementation runs:

* ``jobs = 1`` and no ``dask``: :class:`SerialExecutor`, every task in this process, in order;
* ``jobs = N > 1``: a :class:`~concurrent.futures.ProcessPoolExecutor` of N processes;
* ``dask = "local"`` / ``"local:N"``: a ``distributed.LocalCluster`` of N worker processes
  (default: one per core) on this machine, through ``Client.get_executor()``, its workers'
  statistical profiler off;
* ``dask = "tcp://host:8786"`` (or another scheme Dask speaks): an existing scheduler.

``preload`` names the modules the tasks need (for ``mjcost run``: the planner, MuJoCo...).
They are imported here before any worker starts, so the workers of a process pool and of a
LocalCluster, both forked from this process (``fork`` where the platform has it, as the pool
does), start with them; on an existing cluster a worker plugin imports them on every worker,
before the first task and on workers that join or restart later. The executor is handed out
once every worker has them: start-up is paid when the executor is opened, not by the first
tasks.

Dask is the optional extra ``mjcost[dask]``; asking for it without it installed raises
:class:`~irl.errors.MissingDependencyError` with the install command. A task whose worker
process dies is resubmitted by Dask (up to ``distributed.scheduler.allowed-failures`` times);
:func:`fan_out` turns what still fails into a per-task :class:`Outcome` with the reason, so one
bad item never loses the others. On Dask it sends all tasks in one ``client.map`` message and
fetches the results of the tasks that finished together with one ``gather``, instead of the
executor's message and round trip per task.

Results never depend on which executor ran them or in which order tasks finished: random
streams come from :func:`task_seed`, derived from one seed and the task's own key.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import logging
import multiprocessing
import os
import sys
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from typing import Any, Generic, TypeVar

import numpy as np

from irl.errors import InvalidParameterError, MissingDependencyError

__all__ = [
    "DASK_INSTALL_HINT",
    "SerialExecutor",
    "Outcome",
    "ExecutorSpec",
    "parse_dask",
    "open_executor",
    "fan_out",
    "task_seed",
    "executor_workers",
]

T = TypeVar("T")
R = TypeVar("R")

#: What to run when ``--dask`` is asked for and Dask is missing.
DASK_INSTALL_HINT = (
    "running on Dask needs the optional extra: pip install 'mjcost[dask]' "
    "(installs dask and distributed)"
)

_MP_METHOD = "distributed.worker.multiprocessing-method"
_PROFILE = "distributed.worker.profile.enabled"
_FORK = "fork" in multiprocessing.get_all_start_methods()

_DASK_FORMS = '"local" (one worker per core), "local:N" (N worker processes) or a scheduler address such as "tcp://host:8786"'


class SerialExecutor(Executor):
    """Runs each task when it is submitted, in this process (the ``jobs = 1`` executor)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._shutdown = False

    def submit(self, fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> Future[R]:
        with self._lock:
            if self._shutdown:
                raise RuntimeError("cannot submit to a SerialExecutor after shutdown")
        fut: Future[R] = Future()
        fut.set_running_or_notify_cancel()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - a Future carries any failure
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            fut.set_exception(exc)
        return fut

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        with self._lock:
            self._shutdown = True


@dataclasses.dataclass(frozen=True)
class ExecutorSpec:
    """A parsed ``--dask`` value.

    Attributes:
        local: Start a LocalCluster on this machine (else connect to ``address``).
        n_workers: LocalCluster worker processes (None: one per core).
        address: Scheduler address of an existing cluster.
    """

    local: bool
    n_workers: int | None = None
    address: str | None = None


def parse_dask(value: str) -> ExecutorSpec:
    """Parse ``"local"``, ``"local:N"`` or a scheduler address (``"tcp://host:8786"``).

    Raises:
        InvalidParameterError: Anything else (the message lists the valid forms).
    """
    v = value.strip()
    if v == "local":
        return ExecutorSpec(local=True)
    if v.startswith("local:"):
        n = v.split(":", 1)[1]
        if not n.isdigit() or int(n) < 1:
            raise InvalidParameterError(
                f"dask {value!r}: the number of local workers must be an integer >= 1; "
                f"valid forms: {_DASK_FORMS}"
            )
        return ExecutorSpec(local=True, n_workers=int(n))
    if "://" in v and v.split("://", 1)[1]:
        return ExecutorSpec(local=False, address=v)
    raise InvalidParameterError(f"dask {value!r} is not understood; valid forms: {_DASK_FORMS}")


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise MissingDependencyError(DASK_INSTALL_HINT) from exc
    return distributed


@contextlib.contextmanager
def open_executor(
    jobs: int = 1,
    dask: str | None = None,
    *,
    dashboard: bool = True,
    log: Callable[[str], None] | None = None,
    preload: Sequence[str] = (),
) -> Iterator[Executor]:
    """The executor for ``jobs`` / ``dask``, closed (with any cluster it started) on exit.

    Args:
        jobs: Worker processes of a local process pool (1: run in this process). Ignored when
            ``dask`` is given.
        dask: ``"local"``, ``"local:N"`` or a scheduler address (see :func:`parse_dask`).
        dashboard: Serve the dashboard of a LocalCluster (on 127.0.0.1, port 8787 or the next
            free one; needs bokeh). Off for tests.
        log: Where the dashboard link is reported (default: nowhere).
        preload: Modules every worker imports before the executor is handed out (see the
            module docstring).

    Raises:
        InvalidParameterError: ``jobs`` < 1 or a malformed ``dask``.
        MissingDependencyError: ``dask`` is given and dask/distributed are not installed.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InvalidParameterError(f"jobs must be an integer >= 1, got {jobs!r}")
    for m in preload:  # forked workers (pool, LocalCluster) inherit them
        importlib.import_module(m)
    if dask is None:
        if jobs == 1:
            with SerialExecutor() as ex:
                yield ex
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                yield pool
        return
    spec = parse_dask(dask)
    distributed = _import_distributed()
    if not logging.getLogger().isEnabledFor(logging.DEBUG):  # Dask's INFO lines are noise here
        logging.getLogger("distributed").setLevel(logging.WARNING)
    import dask as dask_config

    with contextlib.ExitStack() as stack:
        if spec.local:
            if _FORK and dask_config.config.get(_MP_METHOD) == "spawn":  # Dask's default
                # Fork the workers from this process like the process pool does: they start
                # with what it imported instead of a fresh interpreter importing everything.
                stack.enter_context(dask_config.config.set({_MP_METHOD: "fork"}))
            # The workers' statistical profiler samples every thread's stack every 10 ms: about
            # a tenth of a worker's time here, for a dashboard page a batch run does not need.
            stack.enter_context(dask_config.config.set({_PROFILE: False}))
            cluster = stack.enter_context(
                distributed.LocalCluster(
                    n_workers=spec.n_workers or os.cpu_count() or 1,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address="127.0.0.1:8787" if dashboard else None,
                )
            )
            client = stack.enter_context(distributed.Client(cluster))
        else:
            try:
                client = stack.enter_context(distributed.Client(spec.address, timeout="10s"))
            except OSError as exc:
                raise InvalidParameterError(
                    f"dask {dask}: cannot reach the Dask scheduler ({exc}); start one with "
                    f"`dask scheduler` or give {_DASK_FORMS}"
                ) from None
        if preload:
            from irl._dask_preload import ImportModules

            client.register_plugin(ImportModules(preload))  # waits for the running workers
        if log is not None and dashboard:
            link = getattr(client, "dashboard_link", None)
            if link:
                log(f"Dask dashboard: {link}")
        executor = client.get_executor(pure=False)
        try:
            yield executor
        finally:
            executor.shutdown(wait=False)


@dataclasses.dataclass(frozen=True)
class Outcome(Generic[R]):
    """The result of one task of :func:`fan_out`.

    Attributes:
        value: What the task returned (None when it failed).
        error: Why it failed (the exception's type and message), None when it succeeded.
        exception: The exception itself, for callers that re-raise (``strict`` modes).
    """

    value: R | None
    error: str | None = None
    exception: BaseException | None = None

    @property
    def ok(self) -> bool:
        """Whether the task returned a value."""
        return self.error is None


def _reason(exc: BaseException) -> str:
    name = type(exc).__name__
    if name == "KilledWorker":
        return (
            "its worker process died every time it ran it (KilledWorker: out of memory, "
            f"killed, or a crash): {exc}"
        )
    if name == "BrokenProcessPool":
        return f"a worker process died (BrokenProcessPool): {exc}"
    msg = str(exc)
    return f"{name}: {msg}" if msg else name


def fan_out(
    executor: Executor,
    fn: Callable[[T], R],
    items: Sequence[T],
    *,
    on_done: Callable[[int, Outcome[R]], None] | None = None,
) -> list[Outcome[R]]:
    """Run ``fn(item)`` for every item on ``executor``; the outcomes in the order of ``items``.

    ``fn`` must be a module-level function (it is pickled to process and Dask workers) and
    ``items`` picklable. A task that raises (or whose worker died past Dask's retries) gives a
    failed :class:`Outcome`; the others are unaffected. ``on_done(index, outcome)`` is called in
    this process as each task finishes (completion order: use it for progress only).
    """
    client = _dask_client(executor)
    if client is not None:
        return _fan_out_dask(client, fn, items, on_done)
    outcomes: list[Outcome[R] | None] = [None] * len(items)
    if isinstance(executor, SerialExecutor):  # in order, each reported as soon as it is done
        pending: Iterable[tuple[int, Future[R]]] = (
            (i, executor.submit(fn, item)) for i, item in enumerate(items)
        )
    else:
        futures = {executor.submit(fn, item): i for i, item in enumerate(items)}
        pending = ((futures[f], f) for f in as_completed(futures))
    for i, fut in pending:
        try:
            outcome: Outcome[R] = Outcome(fut.result())
        except Exception as exc:  # noqa: BLE001 - any task failure is reported, not raised
            outcome = Outcome(None, _reason(exc), exc)
        outcomes[i] = outcome
        if on_done is not None:
            on_done(i, outcome)
    return [o for o in outcomes if o is not None]


def _fan_out_dask(
    client: Any,
    fn: Callable[[T], R],
    items: Sequence[T],
    on_done: Callable[[int, Outcome[R]], None] | None,
) -> list[Outcome[R]]:
    """:func:`fan_out` on Dask without the executor's per-task round trips: every task in one
    ``client.map`` message, and the results of the tasks that finished together fetched with one
    ``gather`` (``Executor.submit`` sends one message per task and fetches each result on its
    own, which costs milliseconds per task)."""
    import distributed

    futures = client.map(fn, list(items), pure=False)
    where = {f.key: i for i, f in enumerate(futures)}
    outcomes: list[Outcome[R] | None] = [None] * len(items)
    for batch in distributed.as_completed(futures).batches():
        done = [f for f in batch if f.status == "finished"]
        try:
            got = dict(zip([f.key for f in done], client.gather(done), strict=True))
        except Exception:  # noqa: BLE001 - lost on the way: each is asked on its own below
            got = {}
        for f in batch:
            i = where[f.key]
            if f.key in got:
                outcome: Outcome[R] = Outcome(got[f.key])
            else:
                try:
                    outcome = Outcome(f.result())
                except Exception as exc:  # noqa: BLE001 - any task failure is reported
                    outcome = Outcome(None, _reason(exc), exc)
            outcomes[i] = outcome
            f.release()
            if on_done is not None:
                on_done(i, outcome)
    return [o for o in outcomes if o is not None]


def executor_workers(executor: Executor) -> int | None:
    """How many tasks ``executor`` runs at once: 1 for :class:`SerialExecutor`, the pool size
    of a process or thread pool, the worker threads of a Dask cluster (as connected now);
    None when it cannot tell."""
    if isinstance(executor, SerialExecutor):
        return 1
    n = getattr(executor, "_max_workers", None)  # concurrent.futures pools
    if isinstance(n, int) and n > 0:
        return n
    client = _dask_client(executor)
    if client is not None:
        return max(1, sum(client.nthreads().values()))
    return None


def _dask_client(executor: Executor) -> Any:
    """The Client behind a Dask ``ClientExecutor`` (without importing Dask), else None."""
    cf = sys.modules.get("distributed.cfexecutor")
    if cf is not None and isinstance(executor, cf.ClientExecutor):
        return executor._client
    return None


def task_seed(seed: int | np.random.Generator, key: int) -> np.random.SeedSequence:
    """The random stream of one task, from one seed and the task's own key.

    ``SeedSequence(seed, spawn_key=(key,))``: independent of the other tasks, of the executor
    and of the order tasks finish. A Generator is turned into a seed by drawing one 63-bit
    integer from it (so a seeded Generator gives the same streams every time).
    """
    if isinstance(seed, np.random.Generator):
        seed = int(seed.integers(0, 2**63))
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidParameterError(f"seed must be an integer >= 0, got {seed!r}")
    return np.random.SeedSequence(int(seed), spawn_key=(int(key),))
