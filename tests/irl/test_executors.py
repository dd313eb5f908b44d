"""The executor seam: serial, process pool and Dask give the same outcomes; faults are reported."""

from __future__ import annotations

import os
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from irl.errors import InvalidParameterError, MissingDependencyError
from irl.executors import (
    DASK_INSTALL_HINT,
    SerialExecutor,
    executor_workers,
    fan_out,
    open_executor,
    parse_dask,
    task_seed,
)


def _square_or_fail(x: int) -> int:
    if x == 3:
        raise ValueError("three is not allowed")
    return x * x


def _draw(key: int) -> float:
    return float(np.random.default_rng(task_seed(7, key)).normal())


def _die_once(args: tuple[str, int]) -> int:
    """Kill this worker process the first time it runs (a marker file remembers)."""
    marker, x = args
    if x == 1 and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)
    return x + 100


def _always_die(x: int) -> int:
    os._exit(1)


def test_parse_dask_forms_and_errors() -> None:
    assert parse_dask("local").local and parse_dask("local").n_workers is None
    assert parse_dask("local:3").n_workers == 3
    assert parse_dask("tcp://10.0.0.1:8786").address == "tcp://10.0.0.1:8786"
    for bad in ("local:0", "local:x", "cluster", "tcp://"):
        with pytest.raises(InvalidParameterError, match="valid forms"):
            parse_dask(bad)


def test_serial_and_process_pool_give_the_same_ordered_outcomes() -> None:
    items = [0, 1, 2, 3, 4]
    with open_executor(jobs=1) as ex:
        assert isinstance(ex, SerialExecutor)
        serial = fan_out(ex, _square_or_fail, items)
    with open_executor(jobs=2) as ex:
        pooled = fan_out(ex, _square_or_fail, items)
    for outs in (serial, pooled):
        assert [o.value for o in outs] == [0, 1, 4, None, 16]
        assert [o.ok for o in outs] == [True, True, True, False, True]
        assert outs[3].error == "ValueError: three is not allowed"
        assert isinstance(outs[3].exception, ValueError)
    with pytest.raises(InvalidParameterError, match="jobs"):
        with open_executor(jobs=0):
            pass


def test_task_seeds_depend_on_the_key_not_on_the_order() -> None:
    a = [_draw(k) for k in (5, 9, 11)]
    b = [_draw(k) for k in (11, 9, 5)][::-1]
    assert a == b and len(set(a)) == 3
    g1, g2 = np.random.default_rng(3), np.random.default_rng(3)
    assert task_seed(g1, 1).entropy == task_seed(g2, 1).entropy
    with pytest.raises(InvalidParameterError):
        task_seed(-1, 0)


def test_dask_without_dask_installed_says_how_to_install_it(monkeypatch, tmp_path, capsys) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(MissingDependencyError, match=r"pip install 'mjcost\[dask\]'"):
        with open_executor(dask="local:2"):
            pass
    from mjcost.app.cli import main

    (tmp_path / "data").mkdir()
    assert main(["learn", str(tmp_path / "data"), "--dask", "local:2", "--quiet"]) == 2
    assert DASK_INSTALL_HINT in capsys.readouterr().err


# --------------------------------------- Dask (LocalCluster, 2 procs: tests/conftest.py)
def test_dask_gives_the_serial_outcomes(dask_executor) -> None:
    items = [0, 1, 2, 3, 4]
    with open_executor() as ex:
        serial = fan_out(ex, _square_or_fail, items)
    on_dask = fan_out(dask_executor, _square_or_fail, items)
    assert [o.value for o in on_dask] == [o.value for o in serial]
    assert [o.error for o in on_dask] == [o.error for o in serial]
    keys = list(range(10))
    assert [o.value for o in fan_out(dask_executor, _draw, keys)] == [_draw(k) for k in keys]


def test_a_killed_worker_is_retried_and_the_run_completes(dask_executor, tmp_path) -> None:
    marker = str(tmp_path / "died")
    outs = fan_out(dask_executor, _die_once, [(marker, x) for x in range(4)])
    assert os.path.exists(marker)  # a worker process did die mid-task
    assert [o.value for o in outs] == [100, 101, 102, 103]


def test_a_task_that_kills_every_worker_is_reported_not_raised(dask_executor) -> None:
    outs = fan_out(dask_executor, _always_die, [1])
    assert not outs[0].ok and "KilledWorker" in outs[0].error
    # The cluster is still usable afterwards.
    assert [o.value for o in fan_out(dask_executor, _square_or_fail, [2])] == [4]


class _CountingPool(ThreadPoolExecutor):
    """A thread pool that counts the tasks submitted to it."""

    def __init__(self, max_workers: int) -> None:
        super().__init__(max_workers=max_workers)
        self.submitted = 0

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        return super().submit(fn, *args, **kwargs)


def _in_modules(name: str) -> bool:
    return name in sys.modules


def test_executor_workers_counts_what_runs_at_once(dask_executor) -> None:
    with open_executor(jobs=1) as ex:
        assert executor_workers(ex) == 1
    with open_executor(jobs=2) as ex:
        assert executor_workers(ex) == 2
    with _CountingPool(3) as ex:
        assert executor_workers(ex) == 3
    from irl.executors import _dask_client

    _dask_client(dask_executor).wait_for_workers(2, timeout=120)  # after a killed-worker test
    assert executor_workers(dask_executor) == 2
    assert executor_workers(object()) is None  # type: ignore[arg-type]


def test_the_bootstrap_is_chunked_by_the_executors_workers_not_by_jobs() -> None:
    rng = np.random.default_rng(3)
    feats = []
    for _ in range(12):  # straight approaches that stop 0.3 m from the partner's hand
        t = np.linspace(0.0, 1.0, int(rng.integers(30, 50)))[:, None]
        r = np.array([1.2, 0.0, 0.0]) * (1 - t) + np.array([0.3, 0.0, 0.0]) * t
        r = r + rng.normal(0.0, 0.003, r.shape)
        feats.append(np.column_stack([np.linalg.norm(r - r[-1], axis=1), r[:, 0]]))
    from irl.costmap.learn import LearnConfig, learn_radius

    with _CountingPool(3) as pool:
        res = learn_radius(feats, LearnConfig(n_boot=8), rng, executor=pool)  # jobs = 1
    assert pool.submitted == 6  # two chunks per worker of the pool (2 * jobs = 2 before)
    assert res.bootstrap is not None


def test_preloaded_modules_are_imported_on_every_dask_worker(dask_executor) -> None:
    from irl._dask_preload import ImportModules
    from irl.executors import _dask_client

    assert "tabnanny" not in sys.modules  # nothing else imports it
    assert not any(o.value for o in fan_out(dask_executor, _in_modules, ["tabnanny"] * 4))
    _dask_client(dask_executor).register_plugin(ImportModules(["tabnanny"]))
    assert all(o.value for o in fan_out(dask_executor, _in_modules, ["tabnanny"] * 4))


def test_open_executor_preloads_modules_for_the_pool_it_forks() -> None:
    assert "pyclbr" not in sys.modules
    with open_executor(jobs=2, preload=["pyclbr"]) as ex:
        assert all(o.value for o in fan_out(ex, _in_modules, ["pyclbr"] * 4))
