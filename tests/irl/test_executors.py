"""The executor seam: serial, process pool and Dask give the same outcomes; faults are reported."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from irl.errors import InvalidParameterError, MissingDependencyError
from irl.executors import (
    DASK_INSTALL_HINT,
    SerialExecutor,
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
    from mjcost.cli import main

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
