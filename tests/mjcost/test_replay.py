"""Human replay: the camera -> world placement, time resampling and the mocap poses."""

from __future__ import annotations

import numpy as np
import pytest

from irl.data.recording import Recording
from mjcost.errors import InvalidParameterError
from mjcost.sim.replay import HumanReplay, Placement, Sample, facing_direction, interpolate_valid
from mjcost.sim.scene import Scene, build_scene
from mjcost.sim.skeleton import JOINT_BODY_NAMES

H, R = 0, 1  # reach recordings: partner h = body 0, demonstrator r = body 1
_PANDA_REACH = 0.855  # [m] from the shoulder joint (joint2)


def _world(recording: Recording, placement: Placement, body: int) -> np.ndarray:
    """The transform written out independently: levelling, camera (x, y, z) -> z-up (x, -z, y),
    yaw, shift."""
    p = recording.xyz[:, body] @ np.asarray(placement.level).reshape(3, 3).T
    zup = np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)
    c, s = np.cos(placement.yaw), np.sin(placement.yaw)
    rotated = np.stack(
        [c * zup[..., 0] - s * zup[..., 1], s * zup[..., 0] + c * zup[..., 1], zup[..., 2]], axis=-1
    )
    return rotated + np.array(placement.translation)


def test_replayed_mocap_positions_match_the_recording(
    recording: Recording, fresh_scene: Scene
) -> None:
    replay = HumanReplay(recording, H, R)
    expected = _world(recording, replay.placement, H)  # (F, 25, 3)
    traj = replay.sample(recording.times)
    np.testing.assert_allclose(traj.joints, expected, atol=1e-12)
    assert np.all(traj.status == Sample.OBSERVED)
    s, m = fresh_scene, fresh_scene.model
    for k in (0, 17, recording.n_frames - 1):
        s.set_human_frame(traj, k)
        s.forward()
        for j, name in enumerate(JOINT_BODY_NAMES):
            np.testing.assert_allclose(s.data.xpos[m.body(name).id], expected[k, j], atol=1e-12)
        np.testing.assert_allclose(s.data.site_xpos[s.costmap_site_ids["A107"]], expected[k, 11])
    # between frames: linear interpolation of the two neighbours
    mid = replay.sample([(17 + 0.25) / recording.fps])
    np.testing.assert_allclose(mid.joints[0], 0.75 * expected[17] + 0.25 * expected[18], atol=1e-12)
    np.testing.assert_allclose(mid.hand[0], mid.joints[0, 11])


def test_the_transform_is_rigid_and_keeps_people_upright(make_recording, rng) -> None:
    rec = make_recording(noise=0.005, rng=rng, pair_yaw=1.1)
    replay = HumanReplay(rec, H, R)
    traj = replay.sample(rec.times)
    r_hand = replay.robot_hand_path(rec.times)
    recorded = np.linalg.norm(rec.xyz[:, R, 11] - rec.xyz[:, H, 11], axis=-1)
    np.testing.assert_allclose(np.linalg.norm(r_hand - traj.hand, axis=-1), recorded, atol=1e-12)
    rot = replay.placement.rotation
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)  # no mirroring
    head, feet = traj.joints[:, 3, 2], traj.joints[:, [15, 19], 2]
    assert np.all(head > 1.4) and feet.min() == pytest.approx(0.0, abs=0.02)  # floor at z = 0


@pytest.mark.parametrize(("human_body", "pair_yaw"), [(0, 0.35), (1, -2.0), (0, 2.8)])
def test_default_placement_puts_the_base_at_r_right_shoulder(
    make_recording, human_body, pair_yaw
) -> None:
    rec = make_recording(human_body=human_body, pair_yaw=pair_yaw)
    robot_body = 1 - human_body
    placement = Placement.default(rec, human_body, robot_body, base_xy=(0.3, -0.2))
    shoulder = _world(rec, placement, robot_body)[0, 8]
    np.testing.assert_allclose(shoulder, placement.base_pos, atol=1e-12)
    lev = rec.xyz @ np.asarray(placement.level).reshape(3, 3).T  # the levelled recording
    floor_y = min(np.nanmin(lev[:, b, j, 1]) for b in (0, 1) for j in (15, 19))
    assert placement.base_pos[2] == pytest.approx(lev[0, robot_body, 8, 1] - floor_y)
    lower = Placement.default(rec, human_body, robot_body, base_height_offset=-0.333)
    assert lower.base_pos[2] == pytest.approx(placement.base_pos[2] - 0.333)


@pytest.mark.parametrize(("human_body", "pair_yaw", "base_yaw"), [(0, 0.35, 0.0), (1, -2.0, 1.0)])
def test_default_placement_faces_the_human_towards_the_robot(
    make_recording, human_body, pair_yaw, base_yaw
) -> None:
    rec = make_recording(human_body=human_body, pair_yaw=pair_yaw)
    replay = HumanReplay(
        rec,
        human_body,
        1 - human_body,
        Placement.default(rec, human_body, 1 - human_body, base_yaw=base_yaw),
    )
    traj = replay.sample(rec.times)
    base = np.array(replay.placement.base_pos)
    to_base = base[:2] - traj.joints[:, 0, :2]
    to_base /= np.linalg.norm(to_base, axis=-1, keepdims=True)
    facing = facing_direction(traj.joints)[:, :2]
    assert np.all(np.sum(facing * to_base, axis=-1) > 0.97)  # h looks at the arm
    heading = np.array([np.cos(base_yaw), np.sin(base_yaw)])
    assert np.all(-to_base @ heading > 0.97)  # and the arm base faces h


def test_facing_robot_placement_puts_h_where_asked(recording: Recording) -> None:
    placement = Placement.facing_robot(recording, H, human_xy=(1.5, 0.5), base_pos=(0, 0, 0.7))
    replay = HumanReplay(recording, H, placement=placement)
    traj = replay.sample(recording.times)
    np.testing.assert_allclose(traj.joints[:, 0, :2].mean(axis=0), (1.5, 0.5), atol=1e-9)
    to_base = -np.array([1.5, 0.5]) / np.linalg.norm([1.5, 0.5])
    assert facing_direction(traj.joints)[:, :2].mean(axis=0) @ to_base > 0.99
    heading = np.array([np.cos(placement.base_yaw), np.sin(placement.base_yaw)])
    assert heading @ -to_base == pytest.approx(1.0)
    with pytest.raises(InvalidParameterError, match="robot_body"):
        replay.robot_hand_path(recording.times)


def test_resampling_never_invents_invalid_samples(make_recording) -> None:
    # h's right hand is lost for frames 10..19 and before frame 3; h's right thumb is never tracked
    rec = make_recording(dropouts=[(H, 11, 10, 20), (H, 11, 0, 3), (H, 24, 0, 60)])
    replay = HumanReplay(rec, H, R)
    world = _world(rec, replay.placement, H)
    fps = rec.fps
    times = np.array([0.0, 2.0, 5.0, 9.0, 12.5, 19.0, 20.0, 40.0]) / fps
    traj = replay.sample(times)
    status = traj.status[:, 11]
    assert list(status) == [
        Sample.HELD,
        Sample.HELD,
        Sample.OBSERVED,
        Sample.OBSERVED,  # frame 9 is valid
        Sample.GAP,
        Sample.GAP,
        Sample.OBSERVED,
        Sample.OBSERVED,
    ]
    np.testing.assert_allclose(traj.hand[0], world[3, 11])  # held at the first valid sample
    w = (12.5 - 9.0) / (20.0 - 9.0)  # across the gap: only frames 9 and 20 are used
    np.testing.assert_allclose(traj.hand[4], (1 - w) * world[9, 11] + w * world[20, 11], atol=1e-12)
    assert np.all(traj.status[:, 24] == Sample.SUBSTITUTED)  # never valid: follows WristRight
    np.testing.assert_allclose(traj.joints[:, 24], traj.joints[:, 10])
    assert np.all(np.isfinite(traj.joints))
    assert replay.valid_interval() == (3 / fps, (rec.n_frames - 1) / fps)
    grid = replay.time_grid(25)
    assert grid[0] == 3 / fps and grid[-1] == replay.duration and len(grid) == 25


def test_interpolate_valid_marks_tracks_without_samples() -> None:
    values = np.arange(12.0).reshape(4, 1, 3).repeat(2, axis=1)
    valid = np.array([[True, False]] * 4)
    out, status = interpolate_valid(np.arange(4.0), values, valid, [0.5, 5.0])
    np.testing.assert_allclose(out[:, 0], [[1.5, 2.5, 3.5], [9.0, 10.0, 11.0]])
    assert np.isnan(out[:, 1]).all()
    assert list(status[:, 0]) == [Sample.OBSERVED, Sample.HELD]


def test_robot_hand_path_is_mostly_within_the_arm_reach(recording: Recording) -> None:
    replay = HumanReplay(recording, H, R)
    scene = build_scene(0.3, placement=replay.placement)
    shoulder = scene.data.xanchor[scene.model.joint("arm/joint2").id]  # the arm's reach centre
    path = replay.robot_hand_path(replay.time_grid(60))
    reach = np.linalg.norm(path - shoulder, axis=-1)
    assert np.mean(reach < _PANDA_REACH) >= 0.75  # the start (hand hanging at the side) is low
    assert reach[-1] < _PANDA_REACH  # the goal is reachable
    # shoulder-relative the path is a human arm's length: within 0.65 m of the base (= r's shoulder)
    assert np.linalg.norm(path - np.array(replay.placement.base_pos), axis=-1).max() < 0.65
    lowered = Placement.default(recording, H, R, base_height_offset=-0.333)
    path = HumanReplay(recording, H, R, lowered).robot_hand_path(replay.time_grid(60))
    shoulder_low = np.array(lowered.base_pos) + (0, 0, 0.333)
    assert np.all(np.linalg.norm(path - shoulder_low, axis=-1) < _PANDA_REACH)


def test_bad_bodies_are_refused(make_recording) -> None:
    rec = make_recording()
    with pytest.raises(InvalidParameterError, match="valid: 0..1"):
        HumanReplay(rec, 2, R)
    with pytest.raises(InvalidParameterError, match="must differ"):
        HumanReplay(rec, H, H)
    lost = make_recording(dropouts=[(H, 11, 0, 60)])
    with pytest.raises(InvalidParameterError, match="HandRight"):
        HumanReplay(lost, H, R)


def test_from_demo_uses_the_demo_roles_and_end_effector(make_recording) -> None:
    from types import SimpleNamespace

    rec = make_recording(human_body=1)
    demo = SimpleNamespace(recording=rec, human_body=1, robot_body=0, ee_joint=10)  # WristRight
    replay = HumanReplay.from_demo(demo)
    assert (replay.human_body, replay.robot_body, replay.ee_joint) == (1, 0, 10)
    times = rec.times[[0, 30]]
    np.testing.assert_allclose(
        replay.robot_hand_path(times), _world(rec, replay.placement, 0)[[0, 30], 10]
    )
