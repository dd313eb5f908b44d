"""Spurious detections of the synthetic sensor: bodies that are not one of the pair.

Each returns (xyz (T, 25, 3) [m], extra with ``present`` (T,) bool, ``lean``, ``axes``, role
:data:`~irl.data.recording.ROLE_SPURIOUS`): a short false detection (always possible), a
jittering figure behind the pair and a teleporting body (the last two per
:class:`~irl.data.synth_options.SynthOptions`).
"""

from __future__ import annotations

import numpy as np

from irl.data.recording import ROLE_SPURIOUS
from irl.data.synth_body import _axes, _pose, _rot_y


def _standing(n: int, root: np.ndarray, rng: np.random.Generator):
    """(n, 25, 3) [m] a standing person with hanging arms at ``root`` (n, 3), and its axes."""
    axes = _axes(_rot_y(np.array([0.0, 0.0, -1.0]), rng.uniform(-np.pi / 3, np.pi / 3)))
    height = rng.uniform(1.5, 1.9)
    xyz = _pose(root, axes, height, None, np.zeros((n, 3)), np.zeros(n), np.zeros(n))
    return xyz, axes


def _jittery_body(n: int, mid: np.ndarray, rng: np.random.Generator):
    """A standing figure 1-2 m behind the pair, present for a contiguous 12-40 frames, jittering
    1 cm per frame (a random walk of the whole body plus 1 cm per-joint noise)."""
    length = min(int(rng.integers(12, 41)), n)
    f0 = int(rng.integers(0, n - length + 1))
    present = np.zeros(n, dtype=bool)
    present[f0 : f0 + length] = True
    base = mid + np.array([rng.uniform(-0.6, 0.6), 0.0, rng.uniform(1.0, 2.0)])
    walk = np.cumsum(rng.normal(0.0, 0.01 / np.sqrt(3.0), (n, 3)), axis=0)
    walk[:, 1] = 0.0
    xyz, axes = _standing(n, base + walk, rng)
    xyz = xyz + rng.normal(0.0, 0.01, xyz.shape)
    return xyz, {"present": present, "lean": np.zeros(n), "axes": axes}, ROLE_SPURIOUS


def _teleporting_body(n: int, mid: np.ndarray, rng: np.random.Generator):
    """A person-shaped detection present in 60-100 % of the clip that jumps to a new place
    metres away in about 8 % of its frames."""
    length = max(2, int(round(rng.uniform(0.6, 1.0) * n)))
    f0 = int(rng.integers(0, n - length + 1))
    present = np.zeros(n, dtype=bool)
    present[f0 : f0 + length] = True

    def place() -> np.ndarray:
        return np.array([rng.uniform(-2.0, 2.0), mid[1], rng.uniform(1.5, 5.0)])

    root = np.empty((n, 3))
    root[0] = place()
    jumps = rng.random(n) < 0.08
    for f in range(1, n):
        root[f] = place() if jumps[f] else root[f - 1]
    xyz, axes = _standing(n, root, rng)
    xyz = xyz + rng.normal(0.0, 0.015, xyz.shape)
    return xyz, {"present": present, "lean": np.zeros(n), "axes": axes}, ROLE_SPURIOUS


def _spurious_body(n: int, rng: np.random.Generator):
    """A short false detection (3-30 frames), e.g. a chair seen as a person."""
    length = min(int(rng.integers(3, 31)), n - 1)
    f0 = int(rng.integers(0, n - length))
    present = np.zeros(n, dtype=bool)
    present[f0 : f0 + length] = True
    height = rng.uniform(0.8, 1.6)
    root = np.array([rng.uniform(-1.5, 1.5), rng.uniform(-1.0, -0.65), rng.uniform(2.0, 4.5)])
    axes = _axes(_rot_y(np.array([0.0, 0.0, -1.0]), rng.uniform(-np.pi, np.pi)))
    xyz = _pose(np.broadcast_to(root, (n, 3)), axes, height, None, np.zeros((n, 3)),
                np.zeros(n), np.zeros(n))  # fmt: skip
    xyz = xyz + rng.normal(0.0, 0.03, xyz.shape)  # spurious detections are very noisy
    return xyz, {"present": present, "lean": np.zeros(n), "axes": axes}, ROLE_SPURIOUS
