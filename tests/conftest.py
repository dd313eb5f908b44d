"""Shared pytest fixtures."""

from __future__ import annotations

import os

import numpy as np
import pytest

# Off-screen rendering in tests uses EGL unless the caller chose a backend.
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator: every test that draws random numbers gets the same stream."""
    return np.random.default_rng(seed=0)


@pytest.fixture(scope="session")
def dask_cache(tmp_path_factory):
    """The cache folder of the Dask tests: workers inherit the environment they start with, so
    the tests that use the cluster set this same $MJCOST_CACHE_DIR (never the user's cache)."""
    return tmp_path_factory.mktemp("dask_cache")


@pytest.fixture(scope="session")
def dask_executor(dask_cache):
    """A Dask executor on a LocalCluster of 2 worker processes (dashboard off), shared by the
    Dask tests and closed at the end; a dead worker's task is retried once (Dask's default is 3,
    which only makes the exhaustion test slower)."""
    # `make test` installs the dask extra (dev includes it): a missing Dask is a broken
    # environment, so the import fails loudly instead of skipping the Dask tests.
    import dask

    from irl.executors import open_executor

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MJCOST_CACHE_DIR", str(dask_cache))
        with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
            with open_executor(dask="local:2", dashboard=False) as ex:
                yield ex
