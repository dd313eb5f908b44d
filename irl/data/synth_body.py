"""The synthetic people's bodies: a 25-joint Kinect skeleton posed from a few parameters.

A person is a template of joint positions in units of body height, placed on a floor point and
turned to body axes (right, up, forward), with an upper-body lean, a walking step and arms posed
by two-bone IK to a hand target (or hanging). :mod:`irl.data.synth_layout` moves two of them,
:mod:`irl.data.synth_reach` scripts one fixed scene, :mod:`irl.data.synth_spurious` makes false
detections from them.
"""

from __future__ import annotations

import numpy as np

from irl.data.recording import N_JOINTS

_UP = np.array([0.0, 1.0, 0.0])
#: Body height [m] of the scripted people of :func:`~irl.data.synth_reach.reach_recording` and
#: :func:`standing_pose`.
BODY_HEIGHT = 1.75

# Joint positions of a standing person, in units of body height H, in the body frame
# (right, up, forward) relative to the floor point below the pelvis. Arms are posed by IK.
_TEMPLATE = {
    0: (0.0, 0.530, 0.0),  # SpineBase
    1: (0.0, 0.665, -0.005),  # SpineMid
    2: (0.0, 0.860, 0.005),  # Neck
    3: (0.0, 0.935, 0.015),  # Head
    4: (-0.105, 0.805, -0.005),  # ShoulderLeft
    8: (0.105, 0.805, -0.005),  # ShoulderRight
    12: (-0.050, 0.505, 0.0),  # HipLeft
    13: (-0.055, 0.285, 0.010),  # KneeLeft
    14: (-0.055, 0.040, -0.010),  # AnkleLeft
    15: (-0.060, 0.012, 0.050),  # FootLeft
    16: (0.050, 0.505, 0.0),  # HipRight
    17: (0.055, 0.285, 0.010),  # KneeRight
    18: (0.055, 0.040, -0.010),  # AnkleRight
    19: (0.060, 0.012, 0.050),  # FootRight
    20: (0.0, 0.820, 0.0),  # SpineShoulder
}
_PELVIS_H = 0.530
_L_UPPER, _L_FORE, _L_HAND = 0.170, 0.155, 0.045  # shoulder-elbow, elbow-wrist, wrist-hand [H]
_REST_HAND = np.array([0.030, -0.345, 0.050])  # hanging hand relative to the shoulder [H]


def _minjerk(x: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile 10x^3 - 15x^4 + 6x^5 on [0, 1], clamped outside."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x**2)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _rot_y(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]])


def _axes(forward: np.ndarray) -> np.ndarray:
    """(3, 3) rows right, up, forward of a body facing the horizontal direction ``forward``."""
    fwd = _unit(np.array([forward[0], 0.0, forward[2]]))
    return np.stack([np.cross(fwd, _UP), _UP, fwd])


def _arm(shoulder: np.ndarray, hand: np.ndarray, pole: np.ndarray, height: float) -> dict:
    """Two-bone IK: elbow, wrist, hand tip and thumb for a hand target (all (T, 3) [m])."""
    l1, l2 = _L_UPPER * height, (_L_FORE + _L_HAND) * height
    d_vec = hand - shoulder
    d = np.linalg.norm(d_vec, axis=-1, keepdims=True)
    u = d_vec / np.maximum(d, 1e-9)
    dc = np.clip(d, abs(l1 - l2) + 1e-6, l1 + l2 - 1e-6)  # out of reach: straight arm
    a = (l1**2 + dc**2 - l2**2) / (2.0 * dc)
    h = np.sqrt(np.maximum(l1**2 - a**2, 0.0))
    perp = pole - np.sum(pole * u, axis=-1, keepdims=True) * u
    perp = perp / np.maximum(np.linalg.norm(perp, axis=-1, keepdims=True), 1e-9)
    scale = np.maximum(d / (l1 + l2), 1.0)  # a stretched arm keeps the hand where it must be
    elbow = shoulder + scale * (a * u + h * perp)
    fore = _unit(hand - elbow)
    wrist = hand - _L_HAND * height * fore
    return {
        "elbow": elbow,
        "wrist": wrist,
        "tip": hand + 0.055 * height * fore,
        "thumb": hand + 0.025 * height * fore + 0.03 * height * perp,
    }


def _pose(
    root: np.ndarray,
    axes: np.ndarray,
    height: float,
    right_hand: np.ndarray | None,
    left_sway: np.ndarray,
    lean: np.ndarray,
    step: np.ndarray,
) -> np.ndarray:
    """(T, 25, 3) [m] joints of one person.

    Args:
        root: (T, 3) [m] floor point below the pelvis.
        axes: (3, 3) body axes (right, up, forward).
        height: Body height [m].
        right_hand: (T, 3) [m] right-hand target, or None for a hanging arm.
        left_sway: (T, 3) [m] offset of the hanging left hand.
        lean: (T,) [rad] forward lean of the upper body.
        step: (T,) [m] forward offset of the right foot (the left foot gets the opposite).
    """
    n = root.shape[0]
    local = np.zeros((n, N_JOINTS, 3))
    for j, off in _TEMPLATE.items():
        local[:, j] = np.asarray(off) * height
    # Upper body leans forward about the pelvis (a shear is enough at these angles).
    above = np.maximum(local[:, :, 1] - _PELVIS_H * height, 0.0)
    local[:, :, 2] += np.tan(lean)[:, None] * above * (local[:, :, 1] > _PELVIS_H * height)
    for j_knee, j_ankle, j_foot, sign in ((17, 18, 19, 1.0), (13, 14, 15, -1.0)):
        local[:, j_ankle, 2] += sign * step
        local[:, j_foot, 2] += sign * step
        local[:, j_knee, 2] += 0.5 * sign * step
        local[:, j_ankle, 1] += 0.25 * np.abs(step) * (sign * step > 0)  # lifted swing foot
    world = root[:, None, :] + local @ axes
    pole_r = np.array([0.35, -1.0, -0.25]) @ axes
    pole_l = np.array([-0.35, -1.0, -0.25]) @ axes
    for shoulder_j, target, pole, js in (
        (8, right_hand, pole_r, (9, 10, 11, 23, 24)),
        (4, None, pole_l, (5, 6, 7, 21, 22)),
    ):
        shoulder = world[:, shoulder_j]
        if target is None:
            rest = _REST_HAND * height
            if shoulder_j == 4:
                rest = rest * np.array([-1.0, 1.0, 1.0])
            target = shoulder + rest @ axes + (left_sway if shoulder_j == 4 else 0.0)
        arm = _arm(shoulder, target, np.broadcast_to(pole, shoulder.shape), height)
        for j, key in zip(js, ("elbow", "wrist", None, "tip", "thumb"), strict=True):
            world[:, j] = target if key is None else arm[key]
    return world


def _rest_right_hand(root, axes, height, lean) -> np.ndarray:
    """(T, 3) [m] where the hanging right hand is (shoulder follows the lean)."""
    sh = np.asarray(_TEMPLATE[8]) * height
    local = np.broadcast_to(sh, (root.shape[0], 3)).copy()
    local[:, 2] += np.tan(lean) * (sh[1] - _PELVIS_H * height)
    return root + (local + _REST_HAND * height) @ axes


def _shoulder_offset(axes, height, lean: float) -> np.ndarray:
    sh = np.asarray(_TEMPLATE[8]) * height
    sh = sh + np.array([0.0, 0.0, np.tan(lean) * (sh[1] - _PELVIS_H * height)])
    return sh @ axes


def standing_pose(height: float = BODY_HEIGHT) -> np.ndarray:
    """(25, 3) [m] a person standing with hanging arms, in the z-up body frame (forward, left, up).

    The floor point below the pelvis is the origin; scenes place it with ``pose + offset``.
    """
    axes = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])  # right, up, forward
    zero = np.zeros((1, 3))
    return _pose(zero, axes, height, None, zero, np.zeros(1), np.zeros(1))[0]
