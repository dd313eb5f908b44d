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
