"""Implausible samples, not implausible people (issue 23): a hug whose torso samples swap."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from irl.data.demos import select_actors, two_person_demo
from irl.data.plausibility import MAX_JOINT_SPEED, clean_recording, implausible_samples
from irl.data.synth import ROLE_DEMONSTRATOR, synth_recording
from irl.errors import DemonstrationError

# The trunk and legs: what the Kinect swaps between two hugging bodies (the arms stay).
TRUNK = [0, 1, 2, 3, 4, 8, 12, 13, 14, 15, 16, 17, 18, 19, 20]


def _hug(rng: np.random.Generator, joints: list[int], share: float):
    """Two overlapping bodies (spine bases 0.35 m apart) whose ``joints`` swap in bursts of
    1-3 frames, so that about ``share`` of the frames carry the other body's samples."""
    rec = synth_recording(0.1, rng, n_frames=80, p_spurious=0.0, p_dropped=0.0, p_untracked=0.0)
    xyz = rec.xyz.copy()
    gap = np.nanmean(xyz[:, 1, 0] - xyz[:, 0, 0], axis=0)
    xyz[:, 1] -= gap * (1 - 0.35 / np.linalg.norm(gap))  # body 1 steps in: a hug
    before = xyz.copy()
    swapped = np.zeros(rec.n_frames, dtype=bool)
    for _ in range(10_000):
        if swapped.mean() >= share:
            break
        f = int(rng.integers(1, rec.n_frames - 4))
        if share < 0.5 and swapped[f - 1 : f + 5].any():  # bursts apart, as in the real hug
            continue
        swapped[f : f + int(rng.integers(1, 4))] = True
    a = xyz[swapped][:, 0][:, joints].copy()
    xyz[np.ix_(swapped, [0], joints)] = xyz[np.ix_(swapped, [1], joints)]
    xyz[np.ix_(swapped, [1], joints)] = a[:, None]
    moved = np.linalg.norm(xyz - before, axis=-1) > MAX_JOINT_SPEED / rec.fps  # (F, B, 25)
    return dataclasses.replace(rec, xyz=xyz), swapped, moved


def test_a_hug_keeps_its_people_and_drops_only_the_swapped_samples() -> None:
    rng = np.random.default_rng(4)
    hug, swapped, moved = _hug(rng, TRUNK, 0.25)
    # baseline (before issue 23): the whole body is implausible, the recording rejected
    with pytest.raises(DemonstrationError, match="implausible"):
        select_actors(hug)
    marked = implausible_samples(hug)
    # the swapped samples that jumped are found (a swap between joints closer than one frame at
    # 4 m/s is no jump), and almost nothing else
    assert moved.sum() > 100 and marked[moved].mean() > 0.9
    # a genuine sample between two bursts a frame apart can lose its median (frame 38 between
    # 37 and 39-41): a dropped good sample, never a kept bad one
    assert marked[~moved].mean() < 0.03
    assert not marked[:, :, 11].any()  # the hands were never swapped
    demo = two_person_demo(hug)
    role = hug.extra["synth_role"]
    assert role[demo.robot_body] == ROLE_DEMONSTRATOR
    assert demo.frames.size == hug.n_frames  # every frame keeps both hands
    assert "implausible samples" in demo.cleaning and "kept 80 of 80" in demo.cleaning
    cleaned, info = clean_recording(hug)
    assert info.n_samples == int(marked.sum()) and (cleaned.tracking[marked] == 0).all()


def test_a_recording_is_rejected_only_when_too_little_remains() -> None:
    """A hug (torso swaps) whose right hand is also lost in 60 % of the frames: rejected, with
    the count of frames kept and the implausible samples named."""
    rng = np.random.default_rng(5)
    hug, _, _ = _hug(rng, TRUNK, 0.25)
    tracking = hug.tracking.copy()
    tracking[rng.random(hug.n_frames) < 0.6, 0, 11] = 0
    with pytest.raises(
        DemonstrationError, match=r"too little remains: \d+ of the actors' 80 .*implausible samples"
    ):
        two_person_demo(dataclasses.replace(hug, tracking=tracking))


def test_a_fast_punch_is_not_implausible() -> None:
    """A median follows a monotone motion however fast: 6 m/s for 5 frames is kept."""
    rng = np.random.default_rng(6)
    rec = synth_recording(0.3, rng, n_frames=60, p_spurious=0.0, p_dropped=0.0, p_untracked=0.0)
    xyz = rec.xyz.copy()
    step = 6.0 / rec.fps * np.array([0.0, 0.0, 1.0])
    xyz[30:35, 0, 11] += np.arange(1, 6)[:, None] * step
    xyz[35:, 0, 11] += 5 * step
    assert 6.0 > MAX_JOINT_SPEED
    assert not implausible_samples(dataclasses.replace(rec, xyz=xyz))[:, 0, 11].any()


def test_a_punch_out_and_back_is_not_implausible() -> None:
    """The fist's tip (the closest approach of a punch) is kept: 0.5 m out in 0.15 s and back,
    peak 5.9 m/s (the median of 7 frames lies 0.10 m behind the tip, below 0.133 m)."""
    rng = np.random.default_rng(7)
    rec = synth_recording(0.3, rng, n_frames=60, p_spurious=0.0, p_dropped=0.0, p_untracked=0.0)
    t = np.arange(rec.n_frames) / rec.fps
    s_out, s_back = np.clip((t - 1.3) / 0.15, 0, 1), np.clip((t - 1.45) / 0.15, 0, 1)
    x = 0.5 * (
        (10 * s_out**3 - 15 * s_out**4 + 6 * s_out**5)
        - (10 * s_back**3 - 15 * s_back**4 + 6 * s_back**5)
    )
    xyz = rec.xyz.copy()
    xyz[:, 0, 11, 2] += x
    assert np.abs(np.diff(x)).max() * rec.fps > 5.5
    assert not implausible_samples(dataclasses.replace(rec, xyz=xyz))[:, 0, 11].any()
