"""Actor selection, roles, end-effector tracks and goals (irl.data.demos)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from irl.data.demos import (
    MIN_BODY_FRAMES,
    TwoPersonDemo,
    feature_trajectory,
    motion_energy,
    select_actors,
    two_person_demo,
)
from irl.data.recording import Recording
from irl.data.synth import ROLE_DEMONSTRATOR, ROLE_PARTNER, ROLE_SPURIOUS, synth_recording
from irl.errors import DemonstrationError, InvalidParameterError

HAND = 11


def _permuted(rec: Recording, order: list[int]) -> Recording:
    """The same recording with its bodies listed in another order."""
    extra = {
        k: (v[:, order] if v.ndim >= 2 and v.shape[:2] == rec.present.shape else v)
        for k, v in rec.extra.items()
    }
    extra["synth_role"] = rec.extra["synth_role"][order]
    return Recording(
        xyz=rec.xyz[:, order],
        tracking=rec.tracking[:, order],
        present=rec.present[:, order],
        body_ids=rec.body_ids[order],
        extra=extra,
    )


def _roles(rec: Recording) -> tuple[int, int]:
    role = rec.extra["synth_role"]
    return int(np.flatnonzero(role == ROLE_DEMONSTRATOR)[0]), int(
        np.flatnonzero(role == ROLE_PARTNER)[0]
    )


@pytest.mark.parametrize("seed", range(6))
def test_demonstrator_is_the_body_whose_hand_moves_more(seed):
    """r is the synthetic demonstrator, whichever body the file lists first."""
    rec = synth_recording(0.3 + 0.1 * seed, np.random.default_rng(seed), p_spurious=0.5)
    demo = two_person_demo(rec)
    r, h = _roles(rec)
    assert (demo.robot_body, demo.human_body) == (r, h)
    assert demo.ee_joint == HAND


def test_roles_follow_identity_when_body_order_is_swapped(rng):
    """Swapping the body order swaps the indices, not the roles (same bodyIDs)."""
    rec = synth_recording(0.4, rng, p_spurious=0.0)
    demo = two_person_demo(rec)
    swapped = two_person_demo(_permuted(rec, [1, 0]))
    assert swapped.recording.body_ids[swapped.robot_body] == rec.body_ids[demo.robot_body]
    assert swapped.recording.body_ids[swapped.human_body] == rec.body_ids[demo.human_body]
    assert swapped.robot_body == 1 - demo.robot_body
    np.testing.assert_array_equal(swapped.r_hand, demo.r_hand)
    np.testing.assert_array_equal(swapped.h_hand, demo.h_hand)
    np.testing.assert_array_equal(swapped.goal, demo.goal)


def test_robot_override_and_its_validation(rng):
    """robot= picks r by body index; h is the other actor; out of range is an error."""
    rec = synth_recording(0.4, rng, p_spurious=0.0)
    r, h = _roles(rec)
    demo = two_person_demo(rec, robot=h)
    assert (demo.robot_body, demo.human_body) == (h, r)
    np.testing.assert_array_equal(demo.r_hand, rec.xyz[demo.frames, h, HAND])
    with pytest.raises(InvalidParameterError, match="out of range"):
        two_person_demo(rec, robot=5)


def test_untracked_and_missing_frames_are_dropped_not_invented(rng):
    """Frames with an untracked (state 0 or all-zero) or absent end effector are excluded;
    the kept positions are the recorded ones, untouched."""
    rec = synth_recording(0.4, rng, n_frames=60, p_untracked=0.0, p_dropped=0.0, p_spurious=0.0)
    r, h = _roles(rec)
    xyz, tracking, present = rec.xyz.copy(), rec.tracking.copy(), rec.present.copy()
    tracking[[5, 6], r, HAND] = 0  # untracked, coordinates kept
    xyz[10, h, HAND] = 0.0  # lost joint reported as zeros (tracking still 2)
    present[20, :] = False  # a frame with no body
    xyz[20], tracking[20] = np.nan, -1
    present[30, h] = False  # one body missing
    xyz[30, h], tracking[30, h] = np.nan, -1
    tracking[40, h, HAND] = 1  # inferred: kept
    damaged = dataclasses.replace(rec, xyz=xyz, tracking=tracking, present=present)
    demo = two_person_demo(damaged)
    dropped = {5, 6, 10, 20, 30}
    np.testing.assert_array_equal(demo.frames, [f for f in range(60) if f not in dropped])
    np.testing.assert_array_equal(demo.r_hand, xyz[demo.frames, demo.robot_body, HAND])
    np.testing.assert_array_equal(demo.h_hand, xyz[demo.frames, demo.human_body, HAND])
    assert np.isfinite(demo.r_hand).all() and np.isfinite(demo.h_hand).all()
    assert 40 in demo.frames


def test_goal_defaults_to_terminal_hand_and_can_be_given(rng):
    """g is r's last valid hand position unless a goal is passed."""
    rec = synth_recording(0.4, rng)
    demo = two_person_demo(rec)
    np.testing.assert_array_equal(demo.goal, demo.r_hand[-1])
    np.testing.assert_array_equal(demo.goal, rec.xyz[demo.frames[-1], demo.robot_body, HAND])
    custom = two_person_demo(rec, goal=[0.1, 0.2, 3.0])
    np.testing.assert_array_equal(custom.goal, [0.1, 0.2, 3.0])
    with pytest.raises(InvalidParameterError, match="goal"):
        two_person_demo(rec, goal=[0.0, np.nan, 1.0])


def test_end_effector_by_name(rng):
    """ee_joint accepts Kinect names; unknown names list the valid ones."""
    rec = synth_recording(0.4, rng)
    left = two_person_demo(rec, ee_joint="HandLeft")
    assert left.ee_joint == 7
    np.testing.assert_array_equal(left.r_hand, rec.xyz[left.frames, left.robot_body, 7])
    with pytest.raises(InvalidParameterError, match="HandRight"):
        two_person_demo(rec, ee_joint="Paw")


def _static_body(n: int, *, wide: bool, frames: slice = slice(None)) -> np.ndarray:
    """(n, 25, 3) a still object: tall and narrow (person-like) or wide and flat."""
    j = np.arange(25, dtype=float)
    shape = np.stack([0.05 * (j % 5), 1.6 * j / 24, np.zeros(25)], axis=1)
    if wide:
        shape = np.stack([2.0 * j / 24, 0.1 * (j % 3), np.zeros(25)], axis=1)
    xyz = np.full((n, 25, 3), np.nan)
    xyz[frames] = shape + np.array([1.5, -0.8, 3.0])
    return xyz


def _with_body(rec: Recording, body_xyz: np.ndarray) -> Recording:
    present = np.isfinite(body_xyz[:, 0, 0])
    tracking = np.repeat(np.where(present, 2, -1).astype(np.int8)[:, None], 25, axis=1)
    return Recording(
        xyz=np.concatenate([rec.xyz, body_xyz[:, None]], axis=1),
        tracking=np.concatenate([rec.tracking, tracking[:, None]], axis=1),
        present=np.concatenate([rec.present, present[:, None]], axis=1),
        body_ids=np.append(rec.body_ids, 99),
        path=rec.path,
        extra={"synth_role": np.append(rec.extra["synth_role"], ROLE_SPURIOUS)},
    )


def test_spurious_bodies_are_rejected(rng):
    """Short-lived and wide-and-flat detections are dropped with a reason; a still person-
    shaped third body farther away loses on proximity."""
    rec = synth_recording(0.4, rng, n_frames=50, p_spurious=0.0)
    r, h = _roles(rec)
    short = _with_body(rec, _static_body(50, wide=False, frames=slice(3, 3 + MIN_BODY_FRAMES)))
    sel = select_actors(short)
    assert set(sel.actors) == {r, h} and "frames" in sel.dropped[2]
    wide = _with_body(rec, _static_body(50, wide=True))
    sel = select_actors(wide)
    assert set(sel.actors) == {r, h} and "wider than tall" in sel.dropped[2]
    still = _with_body(rec, _static_body(50, wide=False))
    sel = select_actors(still)
    assert set(sel.actors) == {r, h} and "farther" in sel.dropped[2]
    assert sel.motion[2] == pytest.approx(0.0, abs=1e-12)
    assert "closest approach" in sel.reasons[r] and "together in" in sel.reasons[h]
    assert two_person_demo(still).robot_body == r


def test_two_short_bodies_are_still_the_pair_and_one_body_is_an_error(rng):
    """Coverage is relative to the best pair: two people seen in 8 of 30 frames are the pair;
    a single body is a DemonstrationError."""
    rec = synth_recording(0.4, rng, n_frames=30, p_spurious=0.0)
    short = dataclasses.replace(
        rec,
        present=rec.present & (np.arange(30) < 8)[:, None],
        xyz=np.where((np.arange(30) < 8)[:, None, None, None], rec.xyz, np.nan),
        tracking=np.where((np.arange(30) < 8)[:, None, None], rec.tracking, -1).astype(np.int8),
    )
    sel = select_actors(short)
    assert sorted(sel.actors) == [0, 1]
    one = Recording(
        xyz=rec.xyz[:, :1], tracking=rec.tracking[:, :1], present=rec.present[:, :1],
        body_ids=rec.body_ids[:1], path="S001C001P001R001A107.skeleton",
    )  # fmt: skip
    with pytest.raises(DemonstrationError, match="S001C001P001R001A107.skeleton"):
        two_person_demo(one)


def test_too_few_valid_frames_is_an_error(rng):
    """Without two frames where both hands are tracked there is no demonstration."""
    rec = synth_recording(0.4, rng, n_frames=30, p_spurious=0.0)
    tracking = rec.tracking.copy()
    tracking[1:, 0, HAND] = 0
    with pytest.raises(DemonstrationError, match="found 1"):
        two_person_demo(dataclasses.replace(rec, tracking=tracking))


def test_motion_energy_ignores_invalid_joints(rng):
    """Untracked zeros do not count as motion (they would dominate the variance)."""
    rec = synth_recording(0.4, rng, n_frames=40, p_untracked=0.0, p_dropped=0.0, p_spurious=0.0)
    xyz, tracking = rec.xyz.copy(), rec.tracking.copy()
    xyz[::4, :, 3] = 0.0
    tracking[::4, :, 3] = 0
    damaged = dataclasses.replace(rec, xyz=xyz, tracking=tracking)
    clean = motion_energy(rec, rec.present & (np.arange(40) % 4 != 0)[:, None])
    np.testing.assert_allclose(motion_energy(damaged)[:2], clean[:2], rtol=0.2)
    assert motion_energy(damaged)[0] < 1.0


def test_feature_trajectory_values_and_checks():
    """phi0 = ||r - g||, phi1 = ||r - h|| in metres, row by row."""
    r = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    h = np.array([[0.0, 3.0, 4.0], [1.0, 0.0, 0.5], [1.0, 1.0, 0.0]])
    g = np.array([1.0, 1.0, 0.0])
    np.testing.assert_allclose(
        feature_trajectory(r, h, g), [[np.sqrt(2), 5.0], [1.0, 0.5], [0.0, 0.0]]
    )
    with pytest.raises(InvalidParameterError):
        feature_trajectory(r, h[:2], g)
    with pytest.raises(InvalidParameterError):
        feature_trajectory(r, h, [1.0, 2.0])
    with pytest.raises(InvalidParameterError):
        feature_trajectory(r * np.nan, h, g)


def test_demo_features_reach_the_synthetic_radius(rng):
    """On a synthetic demo the smallest phi1 is the generator's kept distance."""
    rec = synth_recording(0.35, rng)
    demo = two_person_demo(rec)
    phi = feature_trajectory(demo.r_hand, demo.h_hand, demo.goal)
    assert phi.shape == (demo.frames.size, 2)
    assert abs(phi[:, 1].min() - 0.35) < 0.01
    assert phi[-1, 0] == 0.0 and phi[0, 0] > 0.15  # r starts away from its goal


def test_two_person_demo_validates_shapes():
    with pytest.raises(InvalidParameterError):
        TwoPersonDemo(
            recording=None, robot_body=0, human_body=1, ee_joint=11,
            frames=np.arange(3), r_hand=np.zeros((3, 3)), h_hand=np.zeros((2, 3)),
            goal=np.zeros(3),
        )  # fmt: skip
