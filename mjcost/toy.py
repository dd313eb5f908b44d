"""A small generator of plausible two-person Kinect recordings, for tests and examples.

It stands in for :mod:`irl.synth` (the full synthetic-data generator) where only a believable
scene is needed: two upright people facing each other in Kinect camera space (metres, +y up,
+z away from the sensor, +x to the sensor's left), 30 Hz, 25 joints each. The demonstrator r
moves its right hand (joint 11) from its side towards the partner h along a minimum-jerk path and
holds it there; h stands with its right hand raised in front of its chest and sways slightly.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from irl.recording import N_JOINTS, Recording
from mjcost.errors import InvalidParameterError

__all__ = ["STANDING_POSE", "standing_pose_camera", "toy_two_person_recording"]

# Standing pose in a body frame (forward, left, up) [m], feet on the floor (up = 0), arms hanging.
# Proportions of a ~1.75 m adult as Kinect v2 reports them.
STANDING_POSE: np.ndarray = np.array(
    [
        (0.00, 0.00, 0.95),  # 0 SpineBase
        (0.00, 0.00, 1.20),  # 1 SpineMid
        (0.00, 0.00, 1.50),  # 2 Neck
        (0.01, 0.00, 1.63),  # 3 Head
        (0.00, 0.19, 1.41),  # 4 ShoulderLeft
        (0.00, 0.22, 1.13),  # 5 ElbowLeft
        (0.02, 0.23, 0.88),  # 6 WristLeft
        (0.02, 0.23, 0.81),  # 7 HandLeft
        (0.00, 0.19, 1.41),  # 8 ShoulderRight (sign fixed below)
        (0.00, 0.22, 1.13),  # 9 ElbowRight
        (0.02, 0.23, 0.88),  # 10 WristRight
        (0.02, 0.23, 0.81),  # 11 HandRight
        (0.00, 0.09, 0.90),  # 12 HipLeft
        (0.02, 0.10, 0.50),  # 13 KneeLeft
        (0.00, 0.10, 0.08),  # 14 AnkleLeft
        (0.10, 0.10, 0.03),  # 15 FootLeft
        (0.00, 0.09, 0.90),  # 16 HipRight
        (0.02, 0.10, 0.50),  # 17 KneeRight
        (0.00, 0.10, 0.08),  # 18 AnkleRight
        (0.10, 0.10, 0.03),  # 19 FootRight
        (0.00, 0.00, 1.43),  # 20 SpineShoulder
        (0.03, 0.23, 0.74),  # 21 HandTipLeft
        (0.05, 0.21, 0.83),  # 22 ThumbLeft
        (0.03, 0.23, 0.74),  # 23 HandTipRight
        (0.05, 0.21, 0.83),  # 24 ThumbRight
    ]
)
for _j in (8, 9, 10, 11, 16, 17, 18, 19, 23, 24):  # the right side mirrors the left
    STANDING_POSE[_j, 1] *= -1.0
del _j

_UPPER_ARM = float(np.linalg.norm(STANDING_POSE[9] - STANDING_POSE[8]))  # [m]
_FOREARM = float(np.linalg.norm(STANDING_POSE[10] - STANDING_POSE[9]))  # [m]


def _min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def _elbow(shoulder: np.ndarray, wrist: np.ndarray, pole: np.ndarray) -> np.ndarray:
    """Two-link IK: elbow (..., 3) for upper arm/forearm lengths, bending towards ``pole``."""
    v = wrist - shoulder
    dist = np.linalg.norm(v, axis=-1, keepdims=True)
    n = v / np.maximum(dist, 1e-9)
    dist = np.clip(dist, abs(_UPPER_ARM - _FOREARM) + 1e-3, _UPPER_ARM + _FOREARM - 1e-3)
    a = (_UPPER_ARM**2 - _FOREARM**2 + dist**2) / (2.0 * dist)
    h = np.sqrt(np.maximum(_UPPER_ARM**2 - a**2, 0.0))
    p = pole - np.sum(pole * n, axis=-1, keepdims=True) * n
    p = p / np.maximum(np.linalg.norm(p, axis=-1, keepdims=True), 1e-9)
    return shoulder + a * n + h * p


def _pose_right_arm(pose: np.ndarray, hand: np.ndarray) -> None:
    """Move the right arm of body-frame poses (T, 25, 3) so its hand is at ``hand`` (T, 3)."""
    shoulder = pose[:, 8]
    reach = hand - shoulder
    u = reach / np.maximum(np.linalg.norm(reach, axis=-1, keepdims=True), 1e-9)
    wrist = hand - 0.07 * u
    pose[:, 10] = wrist
    pose[:, 9] = _elbow(shoulder, wrist, np.array([0.0, -0.4, -1.0]))  # elbow down and out
    pose[:, 11] = hand
    pose[:, 23] = hand + 0.07 * u
    pose[:, 24] = hand + 0.03 * u + np.array([0.0, 0.03, 0.0])


def standing_pose_camera(
    root: np.ndarray, facing: np.ndarray, pose: np.ndarray = STANDING_POSE
) -> np.ndarray:
    """Map body-frame poses to Kinect camera space.

    Args:
        root: (3,) [m] camera-space floor point below the person's SpineBase.
        facing: (3,) horizontal direction the person faces, in camera space (y ignored).
        pose: (..., 25, 3) [m] body-frame (forward, left, up) joint positions.

    Returns:
        (..., 25, 3) [m] camera-space positions.
    """
    up = np.array([0.0, 1.0, 0.0])
    f = np.array([facing[0], 0.0, facing[2]], dtype=float)
    f /= np.linalg.norm(f)
    left = np.cross(up, f)  # forward x left = up in a right-handed body frame
    basis = np.stack([f, left, up])  # rows: body axes in camera space
    return np.asarray(root, dtype=float) + pose @ basis


def toy_two_person_recording(
    *,
    n_frames: int = 90,
    fps: float = 30.0,
    distance: float = 1.3,
    reach: float = 0.5,
    human_body: int = 0,
    pair_yaw: float = 0.35,
    floor_y: float = -0.9,
    depth: float = 3.2,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    dropouts: Sequence[tuple[int, int, int, int]] = (),
) -> Recording:
    """Generate a two-person recording: r reaches its right hand towards h.

    Args:
        n_frames: Number of frames F.
        fps: Sampling rate [Hz].
        distance: Horizontal distance between the two SpineBase joints [m].
        reach: How far r's right hand ends up in front of r's right shoulder [m].
        human_body: Body index (0 or 1) of the partner h; r is the other one.
        pair_yaw: Angle of the r-h line against the camera x axis, in the x-z plane [rad].
        floor_y: Camera-space y of the floor [m] (the sensor stands above the floor).
        depth: Camera-space z of the midpoint between the two people [m].
        noise: Standard deviation of Gaussian jitter added to every coordinate [m].
        rng: Generator for the jitter; required when ``noise > 0``.
        dropouts: (body, joint, first frame, end frame) ranges where a joint is not tracked:
            tracking state 0 and coordinates (0, 0, 0), as the Kinect SDK reports them.

    Returns:
        A :class:`irl.recording.Recording` with two bodies (tracking 2 everywhere else).

    Raises:
        InvalidParameterError: A parameter is out of range.
    """
    if n_frames < 2:
        raise InvalidParameterError(f"n_frames must be >= 2, got {n_frames}")
    if human_body not in (0, 1):
        raise InvalidParameterError(f"human_body must be 0 or 1, got {human_body}")
    if noise > 0 and rng is None:
        raise InvalidParameterError("noise > 0 needs an explicit rng (numpy.random.Generator)")
    t = np.arange(n_frames) / fps
    robot_body = 1 - human_body
    e = np.array([np.cos(pair_yaw), 0.0, np.sin(pair_yaw)])  # unit vector from h to r
    mid = np.array([0.0, floor_y, depth])
    roots = {human_body: mid - 0.5 * distance * e, robot_body: mid + 0.5 * distance * e}
    facing = {human_body: e, robot_body: -e}

    # r: hand from its side to `reach` in front of the shoulder, over the first 70 % of the clip.
    s = _min_jerk(t / max(0.7 * t[-1], 1e-9))[:, None]
    r_pose = np.repeat(STANDING_POSE[None], n_frames, axis=0)
    rest = STANDING_POSE[11]
    target = STANDING_POSE[8] + np.array([reach, 0.05, -0.05])
    _pose_right_arm(r_pose, rest + s * (target - rest))

    # h: right hand raised in front of the chest, a slow sway of a few centimetres.
    h_pose = np.repeat(STANDING_POSE[None], n_frames, axis=0)
    sway = 0.03 * np.sin(2.0 * np.pi * 0.4 * t)[:, None] * np.array([1.0, 0.5, 0.3])
    h_pose += sway[:, None, :]  # the whole body sways
    h_hand = h_pose[:, 8] + np.array([0.30, 0.05, -0.22])
    _pose_right_arm(h_pose, h_hand)

    xyz = np.empty((n_frames, 2, N_JOINTS, 3))
    xyz[:, robot_body] = standing_pose_camera(roots[robot_body], facing[robot_body], r_pose)
    xyz[:, human_body] = standing_pose_camera(roots[human_body], facing[human_body], h_pose)
    if noise > 0:
        assert rng is not None  # checked above
        xyz += rng.normal(0.0, noise, size=xyz.shape)
    tracking = np.full((n_frames, 2, N_JOINTS), 2, dtype=np.int8)
    for body, joint, start, end in dropouts:
        tracking[start:end, body, joint] = 0
        xyz[start:end, body, joint] = 0.0
    return Recording(
        xyz=xyz,
        tracking=tracking,
        present=np.ones((n_frames, 2), dtype=bool),
        body_ids=np.array([72057594037934592 + i for i in range(2)], dtype=np.int64),
        fps=fps,
    )
