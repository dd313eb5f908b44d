"""The generator's properties of real capture (SynthOptions): spread, closer demonstrators,
jittery and teleporting spurious bodies, camera tilt."""

from __future__ import annotations

import numpy as np
import pytest

from irl.data.synth import ROLE_SPURIOUS, SynthOptions, synth_recording, tilt_rotation
from irl.errors import InvalidParameterError


def test_default_options_are_clean_and_draw_nothing():
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    assert SynthOptions().kept_distance(0.31, rng) == 0.31
    assert rng.bit_generator.state == state  # the clean corpus' random stream is untouched


def test_kept_distance_spread_and_closer_share():
    rng = np.random.default_rng(1)
    opts = SynthOptions(spread_m=0.025, p_closer=0.05)
    kept = np.array([opts.kept_distance(0.3, rng) for _ in range(4000)])
    closer = kept < 0.3
    assert 0.035 < closer.mean() < 0.065
    assert kept[closer].min() >= 0.15 - 1e-12 and kept[closer].max() <= 0.24 + 1e-12
    spread = kept[~closer] - 0.3
    assert spread.min() >= 0.0
    assert np.mean(spread) == pytest.approx(0.025 * np.sqrt(2 / np.pi), rel=0.1)


def test_options_are_validated():
    with pytest.raises(InvalidParameterError, match="p_closer"):
        SynthOptions(p_closer=1.5)
    with pytest.raises(InvalidParameterError, match="tilt_deg"):
        SynthOptions(tilt_deg=(30.0, 10.0))


def _spurious(rec):
    return np.flatnonzero(rec.extra["synth_role"] == ROLE_SPURIOUS)


def test_jittery_spurious_body_stands_behind_for_12_to_40_frames():
    opts = SynthOptions(p_jitter_spurious=1.0)
    for seed in range(6):
        rec = synth_recording(0.3, np.random.default_rng(seed), p_spurious=0.0, options=opts)
        (s,) = _spurious(rec)
        frames = np.flatnonzero(rec.present[:, s])
        assert 12 <= frames.size <= 40 and np.all(np.diff(frames) == 1)  # contiguous
        actors = [b for b in range(rec.n_bodies) if b != s]
        z_pair = np.nanmean(rec.xyz[:, actors, 0, 2])
        z_fig = np.nanmean(rec.xyz[frames, s, 0, 2])
        assert 0.6 < z_fig - z_pair < 2.4  # behind the pair, seen from the camera
        step = np.linalg.norm(np.diff(rec.xyz[frames, s, 0], axis=0), axis=-1)
        assert 0.005 < np.median(step) < 0.04  # jitters about a centimetre per frame


def test_teleporting_spurious_body_jumps_metres():
    opts = SynthOptions(p_teleport_spurious=1.0)
    jumps = []
    for seed in range(6):
        rec = synth_recording(
            0.3, np.random.default_rng(seed), n_frames=120, p_spurious=0.0, options=opts
        )
        (s,) = _spurious(rec)
        frames = np.flatnonzero(rec.present[:, s])
        step = np.linalg.norm(np.diff(rec.xyz[frames, s, 0], axis=0), axis=-1)
        jumps.append(np.mean(step > 0.5))
        assert frames.size >= 0.6 * 120 - 1
    assert 0.03 < np.mean(jumps) < 0.13  # about 8 % of the frames


def test_tilted_camera_tilts_the_people():
    opts = SynthOptions(tilt_deg=(20.0, 20.0))
    rec = synth_recording(0.3, np.random.default_rng(3), p_spurious=0.0, options=opts)
    spine = rec.xyz[:, :, 20] - rec.xyz[:, :, 0]
    up = np.nansum(spine.reshape(-1, 3), axis=0)
    up /= np.linalg.norm(up)
    tilt = np.degrees(np.arccos(up[1]))
    assert 15.0 < tilt < 25.0 and up[2] < 0  # leaning towards -Z: the Kinect looks down
    np.testing.assert_allclose(rec.extra["synth_tilt"], rec.extra["synth_tilt"])
    R = tilt_rotation(np.deg2rad(20.0))
    np.testing.assert_allclose(R @ [0, 1, 0], [0, np.cos(np.deg2rad(20)), -np.sin(np.deg2rad(20))])
