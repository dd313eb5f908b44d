"""Fixtures for the MuJoCo-side tests: small hand-built two-person recordings and scenes.

Toy recordings have the partner h as body 0 and the demonstrator r as body 1.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from irl.data.recording import Recording
from irl.data.synth import reach_recording
from mjcost.sim.scene import Scene, build_scene


def _make_recording(**kwargs) -> Recording:
    kwargs.setdefault("n_frames", 60)
    kwargs.setdefault("human_body", 0)
    return reach_recording(**kwargs)


@pytest.fixture
def make_recording() -> Callable[..., Recording]:
    """Factory of two-person recordings: 25 joints per body, camera frame (y up, z away from the
    camera), 30 Hz, h = body 0, r = body 1, r's right hand (joint 11) moving towards h.
    Keywords go to :func:`irl.data.synth.reach_recording`."""
    return _make_recording


@pytest.fixture
def recording() -> Recording:
    """The default reach recording (60 frames)."""
    return _make_recording()


@pytest.fixture(scope="session")
def synth_a107_file(tmp_path_factory):
    """A synthetic NTU file (A107, demonstrator keeps 0.45 m) shared by the session's tests."""
    from irl.data.ntu import write_skeleton
    from irl.data.synth import synth_recording

    path = tmp_path_factory.mktemp("rec") / "S001C001P001R001A107.skeleton"
    write_skeleton(path, synth_recording(0.45, np.random.default_rng(11), action=107))
    return path


@pytest.fixture(scope="module")
def scene() -> Scene:
    """A two-task scene shared by a module's read-only tests (compiling costs ~0.1 s)."""
    return build_scene({"A107": 0.5, "A113": 0.2})


@pytest.fixture
def fresh_scene() -> Scene:
    """A scene of its own for tests that edit or simulate it."""
    return build_scene({"A107": 0.5, "A113": 0.2})


@pytest.fixture
def random_q() -> Callable[[Scene, np.random.Generator, int], np.ndarray]:
    """Draw (n, n_arm) configurations uniformly inside a scene's joint limits."""

    def draw(scene: Scene, rng: np.random.Generator, n: int) -> np.ndarray:
        lo, hi = scene.joint_limits.T
        return rng.uniform(lo, hi, size=(n, scene.n_arm))

    return draw
