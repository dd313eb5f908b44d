"""A scripted two-person recording with a layout placed by hand (:func:`reach_recording`).

For tests and examples that need a believable scene whose geometry they know; the drawn
demonstrations with a kept distance are :func:`irl.data.synth_demo.synth_recording`'s.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from irl.data.recording import N_JOINTS, Recording
from irl.data.synth_body import (
    BODY_HEIGHT,
    _axes,
    _minjerk,
    _pose,
    _rest_right_hand,
    _shoulder_offset,
)
from irl.data.synth_names import _BASE_ID
from irl.errors import InvalidParameterError


def reach_recording(
    *,
    n_frames: int = 90,
    fps: float = 30.0,
    distance: float = 1.3,
    reach: float = 0.5,
    human_body: int = 0,
    pair_yaw: float = 0.35,
    floor_y: float = -0.9,
    depth: float = 3.2,
    height: float = BODY_HEIGHT,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    dropouts: Sequence[tuple[int, int, int, int]] = (),
) -> Recording:
    """A scripted two-person recording: r reaches its right hand towards h, who stands still.

    Where :func:`~irl.data.synth_demo.synth_recording` draws a demonstration with a kept
    distance, this places everything by hand, for tests and examples that need a believable scene
    with a known layout: two upright people facing each other in Kinect camera space (+y up, +z
    away from the sensor), 25 joints each. r's right hand moves from its side to ``reach`` in
    front of its right shoulder on a minimum-jerk path over the first 70 % of the clip, then
    holds; h holds its right hand in front of its chest and sways by a few centimetres.

    Args:
        n_frames: Number of frames F.
        fps: Sampling rate [Hz].
        distance: Horizontal distance between the two pelvis floor points [m].
        reach: How far r's right hand ends up in front of r's right shoulder [m].
        human_body: Body index (0 or 1) of the partner h; r is the other one.
        pair_yaw: Angle of the r-h line against the camera x axis, in the x-z plane [rad].
        floor_y: Camera-space y of the floor [m] (the sensor stands above the floor).
        depth: Camera-space z of the midpoint between the two people [m].
        height: Body height of both people [m].
        noise: Standard deviation of Gaussian jitter added to every coordinate [m].
        rng: Generator for the jitter; required when ``noise > 0``.
        dropouts: (body, joint, first frame, end frame) ranges where a joint is not tracked:
            tracking state 0 and coordinates (0, 0, 0), as the Kinect SDK reports them.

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
    still, flat = np.zeros((n_frames, 3)), np.zeros(n_frames)
    xyz = np.empty((n_frames, 2, N_JOINTS, 3))

    # r: the hand from its side to `reach` in front of the shoulder (a little left and down).
    axes = _axes(-e)
    root = np.broadcast_to(mid + 0.5 * distance * e, (n_frames, 3))
    rest = _rest_right_hand(root, axes, height, flat)
    target = root + _shoulder_offset(axes, height, 0.0) + np.array([-0.05, -0.05, reach]) @ axes
    s = _minjerk(t / max(0.7 * t[-1], 1e-9))[:, None]
    xyz[:, robot_body] = _pose(root, axes, height, rest + s * (target - rest), still, flat, flat)

    # h: the right hand raised in front of the chest; the whole body sways slowly, feet on the floor.
    axes = _axes(e)
    sway = 0.03 * np.sin(2.0 * np.pi * 0.4 * t)[:, None] * (np.array([-0.5, 0.0, 1.0]) @ axes)
    root = mid - 0.5 * distance * e + sway
    hand = root + _shoulder_offset(axes, height, 0.0) + np.array([-0.05, -0.22, 0.30]) @ axes
    xyz[:, human_body] = _pose(root, axes, height, hand, still, flat, flat)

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
        body_ids=np.array([_BASE_ID + 6656 + i for i in range(2)], dtype=np.int64),
        fps=fps,
    )
