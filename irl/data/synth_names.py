"""Names and ids of synthetic recordings: NTU file names and Kinect bodyIDs."""

from __future__ import annotations

import numpy as np

from irl.data.recording import NtuName

_BASE_ID = 72057594037927936  # 2**56: Kinect bodyIDs in NTU files sit just above it


def synth_name(action: int, rng: np.random.Generator, cameras: int | None = None) -> NtuName:
    """A random NTU name for an action: NTU120 classes (A061+) use setups S018-S032.

    ``cameras``: draw the setup and camera from the first N (setup, camera) pairs only (three
    cameras per setup), so that N cameras record the whole corpus.
    """
    if cameras is not None:
        c = int(rng.integers(0, cameras))
        return NtuName(
            setup=(18 if action > 60 else 1) + c // 3,
            camera=1 + c % 3,
            performer=int(rng.integers(1, 107)),
            replication=int(rng.integers(1, 3)),
            action=int(action),
        )
    setup = int(rng.integers(18, 33)) if action > 60 else int(rng.integers(1, 18))
    return NtuName(
        setup=setup,
        camera=int(rng.integers(1, 4)),
        performer=int(rng.integers(1, 107)),
        replication=int(rng.integers(1, 3)),
        action=int(action),
    )
