"""Replay levels a tilted recording: people stand upright in the z-up world."""

from __future__ import annotations

import numpy as np

from irl.data.synth import ROLE_DEMONSTRATOR, ROLE_PARTNER, SynthOptions, synth_recording
from mjcost.sim.replay import HumanReplay


def _spine_tilt_deg(replay: HumanReplay, body: int) -> float:
    w = replay.world_joints(body)
    spine = w[:, 20] - w[:, 0]
    up = np.nansum(spine, axis=0)
    up /= np.linalg.norm(up)
    return float(np.degrees(np.arccos(up[2])))


def test_a_recording_tilted_by_20_degrees_is_replayed_upright():
    for tilt in (0.0, 20.0):
        opts = SynthOptions(tilt_deg=(tilt, tilt))
        rec = synth_recording(0.3, np.random.default_rng(2), p_spurious=0.0, options=opts)
        role = rec.extra["synth_role"]
        r = int(np.flatnonzero(role == ROLE_DEMONSTRATOR)[0])
        h = int(np.flatnonzero(role == ROLE_PARTNER)[0])
        replay = HumanReplay(rec, h, r)
        assert _spine_tilt_deg(replay, h) < 3.0  # the partner stands upright
        feet = replay.world_joints(h)[:, [15, 19], 2]
        assert abs(np.nanmin(feet)) < 0.03  # on the floor
        level = np.asarray(replay.placement.level).reshape(3, 3)
        angle = np.degrees(np.arccos(np.clip((np.trace(level) - 1) / 2, -1, 1)))
        assert abs(angle - tilt) < 3.0
