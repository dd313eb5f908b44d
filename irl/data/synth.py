"""Synthetic two-person NTU recordings with a known kept distance (ground truth for tests).

A demonstrator r walks towards a partner h and moves the right hand from a rest pose to the
partner's right hand, stops at a chosen distance ``radius_m`` from it and hovers there (never
closer), while the partner's hand moves a little. Everything else is randomised so a learner
cannot lean on quirks of the generator: body heights, where the pair stands and at which angle
to the camera, start distance, walking and reaching schedules (speeds, durations 40-120
frames), approach direction (azimuth and elevation around the partner's hand), hover
behaviour, which body comes first in the file, bodyIDs, sensor jitter, inferred and untracked
joints, dropped frames and, occasionally, a spurious detection of 3-30 frames.

:class:`SynthOptions` adds the properties of real Kinect capture (all off by default, so the
default corpus is the clean one of ``make demo``; :meth:`SynthOptions.messy` turns them on):
per-demonstrator spread of the kept distance (``R + |N(0, spread)|``), a share of
demonstrations that come much closer (0.5-0.8 R), jittery spurious bodies (a standing figure
1-2 m behind the pair for a contiguous 12-40 frames, jittering 1 cm per frame), teleporting
spurious bodies (jumping metres in about 8 % of their frames) and a tilted camera. Radii are
arbitrary floats (nothing snaps them to a grid). Layouts are drawn once; the only redraws are
physically impossible ones (a hand out of its arm's reach), never to satisfy a rule of the
learner (such as "r's hand moves more than h's").

Coordinates follow Kinect v2 camera space: metres, +Y up, +Z away from the sensor, 30 Hz.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from irl.data.actions import TWO_PERSON_ACTIONS, action_name
from irl.data.recording import (
    N_JOINTS,
    ROLE_DEMONSTRATOR,
    ROLE_PARTNER,
    ROLE_SPURIOUS,
    NtuName,
    Recording,
    joint_index,
)
from irl.data.synth_formats import write_synthetic
from irl.errors import InvalidParameterError

__all__ = ["synth_recording", "synth_name", "write_synthetic_corpus", "ROLE_DEMONSTRATOR",
           "ROLE_PARTNER", "ROLE_SPURIOUS", "SynthOptions", "tilt_rotation", "standing_pose",
           "reach_recording", "keep_away"]  # fmt: skip

_UP = np.array([0.0, 1.0, 0.0])
#: Body height [m] of the scripted people of :func:`reach_recording` and :func:`standing_pose`.
BODY_HEIGHT = 1.75
_HAND_R, _HAND_L = 11, 7
# Leaf joints carry a zero orientation quaternion in real files (Head, feet, hand tips, thumbs).
_LEAVES = (3, 15, 19, 21, 22, 23, 24)
_HAND_JOINTS = (6, 7, 10, 11, 21, 22, 23, 24)
_KEEP_ROUNDS = 20  # alternating projections out of the kept spheres (keep_away)
_BASE_ID = 72057594037927936  # 2**56: Kinect bodyIDs in NTU files sit just above it


@dataclasses.dataclass(frozen=True)
class SynthOptions:
    """Properties of real capture that the generator can add (all off: the clean corpus).

    Attributes:
        spread_m: [m] per-demonstrator spread: each keeps ``R + |N(0, spread_m)|``.
        p_closer: Share of demonstrations that come much closer, to U(0.5, 0.8) R.
        p_jitter_spurious: Probability per recording of a standing figure 1-2 m behind the pair,
            present for a contiguous 12-40 frames, jittering 1 cm per frame.
        p_teleport_spurious: Probability per recording of a body that jumps metres between
            frames (in about 8 % of its frames) while present in most of the clip.
        tilt_deg: (low, high) [deg] camera pitch per recording (the Kinect looks down), plus a
            roll of N(0, 2 deg) when high > 0; (0, 0) for a level camera.
        camera_pitch_deg: (mean, sd) [deg] pitch **per camera** instead: every recording of one
            setup and camera (the NTU name's S and C) gets the same pitch N(mean, sd), roll
            N(0, 2 deg) and floor height, drawn from ``camera_seed`` and the camera alone, as a
            camera that does not move within a setup; (0, 0): off. Overrides ``tilt_deg``.
        camera_seed: Seed of the per-camera geometry.
        foot_glitch: Probability per actor and frame that a foot or ankle sample jumps 0.15-0.5 m
            for 1-3 frames (real Kinect files: 10-36 of 62-79 transitions have a foot or ankle
            faster than 4 m/s), with 1 cm of extra jitter on the feet; 0: off.
        lean_deg: [deg] both people lean in towards each other by up to this much during the
            reach (0: the demonstrator alone, by up to 0.15 rad, as before).
    """

    spread_m: float = 0.0
    p_closer: float = 0.0
    p_jitter_spurious: float = 0.0
    p_teleport_spurious: float = 0.0
    tilt_deg: tuple[float, float] = (0.0, 0.0)
    camera_pitch_deg: tuple[float, float] = (0.0, 0.0)
    camera_seed: int = 0
    foot_glitch: float = 0.0
    lean_deg: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.spread_m <= 0.2:
            raise InvalidParameterError(f"spread_m must be in [0, 0.2] m, got {self.spread_m}")
        for name in ("p_closer", "p_jitter_spurious", "p_teleport_spurious"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InvalidParameterError(f"{name} must be in [0, 1], got {v}")
        lo, hi = (float(v) for v in self.tilt_deg)
        if not 0.0 <= lo <= hi <= 45.0:
            raise InvalidParameterError(
                f"tilt_deg must be (low, high) with 0 <= low <= high <= 45 deg, got {self.tilt_deg}"
            )
        object.__setattr__(self, "tilt_deg", (lo, hi))
        mean, sd = (float(v) for v in self.camera_pitch_deg)
        if not (0.0 <= mean <= 40.0 and 0.0 <= sd <= 10.0):
            raise InvalidParameterError(
                f"camera_pitch_deg must be (mean, sd) with 0 <= mean <= 40 and 0 <= sd <= 10 deg, "
                f"got {self.camera_pitch_deg}"
            )
        object.__setattr__(self, "camera_pitch_deg", (mean, sd))
        if not 0.0 <= self.foot_glitch <= 0.5:
            raise InvalidParameterError(f"foot_glitch must be in [0, 0.5], got {self.foot_glitch}")
        if not 0.0 <= self.lean_deg <= 20.0:
            raise InvalidParameterError(f"lean_deg must be in [0, 20] deg, got {self.lean_deg}")

    def camera_geometry(self, name: NtuName) -> tuple[float, float, float] | None:
        """(pitch [rad], roll [rad], floor height [m]) of a recording's camera, or None (off)."""
        mean, sd = self.camera_pitch_deg
        if mean <= 0.0:
            return None
        g = np.random.default_rng([int(self.camera_seed), 23, name.setup, name.camera])
        pitch = float(np.clip(g.normal(mean, sd), 0.0, 45.0))
        return (
            np.deg2rad(pitch),
            np.deg2rad(float(g.normal(0.0, 2.0))),
            float(g.uniform(-1.0, -0.65)),
        )

    @classmethod
    def messy(cls) -> SynthOptions:
        """Every property of real capture at the strength the issue reports seeing."""
        return cls(
            spread_m=0.025,
            p_closer=0.05,
            p_jitter_spurious=1.0,
            p_teleport_spurious=0.25,
            tilt_deg=(10.0, 25.0),
        )

    def kept_distance(self, radius_m: float, rng: np.random.Generator) -> float:
        """[m] the distance one demonstrator keeps for a task radius ``radius_m``."""
        r = float(radius_m)
        if self.p_closer and rng.random() < self.p_closer:
            return r * float(rng.uniform(0.5, 0.8))
        if self.spread_m:
            r += abs(float(rng.normal(0.0, self.spread_m)))
        return min(r, 1.0)


def tilt_rotation(pitch_rad: float, roll_rad: float = 0.0) -> np.ndarray:
    """(3, 3) rotation from level coordinates to those of a camera pitched down by ``pitch``.

    The level up direction (0, 1, 0) becomes (0, cos p, -sin p) (people lean towards -Z, as in
    real NTU files), then the roll turns it about the optical axis.
    """
    c, s = np.cos(pitch_rad), np.sin(pitch_rad)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])
    cr, sr = np.cos(roll_rad), np.sin(roll_rad)
    rz = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
    return rz @ rx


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

    Where :func:`synth_recording` draws a demonstration with a kept distance, this places
    everything by hand, for tests and examples that need a believable scene with a known layout:
    two upright people facing each other in Kinect camera space (+y up, +z away from the sensor),
    25 joints each. r's right hand moves from its side to ``reach`` in front of its right shoulder
    on a minimum-jerk path over the first 70 % of the clip, then holds; h holds its right hand in
    front of its chest and sways by a few centimetres.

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


def keep_away(
    r_hand: np.ndarray,
    h_hand: np.ndarray,
    radius: float,
    h_joints: np.ndarray,
    keep_m: Mapping[str | int, float],
) -> np.ndarray:
    """r's hand path pushed radially out of every kept sphere of h (the hand's and the others').

    Args:
        r_hand: (T, 3) [m] r's hand path.
        h_hand: (T, 3) [m] h's right hand.
        radius: [m] kept distance from h's right hand.
        h_joints: (T, 25, 3) [m] h's joints.
        keep_m: Joint (name or index) -> kept distance [m], in (0, 1].

    Returns:
        (T, 3) [m] the path, outside every sphere (alternating radial projections).

    Raises:
        InvalidParameterError: Unknown joint or a distance outside (0, 1].
    """
    spheres = [(np.asarray(h_hand, dtype=float), float(radius))]
    for part, r in keep_m.items():
        if not 0.0 < float(r) <= 1.0:
            raise InvalidParameterError(f"kept distance of {part!r} must be in (0, 1] m, got {r}")
        spheres.append((np.asarray(h_joints[:, joint_index(part)], dtype=float), float(r)))
    x = np.array(r_hand, dtype=float)
    for _ in range(_KEEP_ROUNDS):
        moved = False
        for c, r in spheres:
            v = x - c  # (T, 3)
            dist = np.linalg.norm(v, axis=1)
            inside = dist < r - 1e-9
            if inside.any():
                x[inside] = c[inside] + r * v[inside] / np.maximum(dist[inside], 1e-12)[:, None]
                moved = True
        if not moved:
            break
    return x


def _jitter(shape: tuple[int, ...], sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Sensor jitter: AR(1) noise along time (the SDK smooths joints), stationary std sigma."""
    rho = 0.7
    e = rng.normal(0.0, sigma * np.sqrt(1.0 - rho**2), shape)
    e[0] *= 1.0 / np.sqrt(1.0 - rho**2)
    for i in range(1, shape[0]):
        e[i] += rho * e[i - 1]
    return e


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


def synth_recording(
    radius_m: float,
    rng: np.random.Generator,
    *,
    action: int = 107,
    n_frames: int | None = None,
    noise_m: float = 0.0015,
    p_untracked: float = 0.3,
    p_dropped: float = 0.3,
    p_spurious: float = 0.1,
    name: NtuName | None = None,
    options: SynthOptions | None = None,
    keep_m: Mapping[str | int, float] | None = None,
) -> Recording:
    """A realistic two-person recording whose demonstrator keeps ``radius_m`` from the partner.

    The minimum over the clip of ``||r_hand - h_hand||`` (right hands, joint 11) is
    ``radius_m`` before sensor noise; the demonstrator reaches it once, at the end of the
    approach, and then hovers at or slightly above it. The partner's hand moves by a few
    centimetres, much less than the demonstrator's, so role assignment by end-effector motion
    is well posed.

    Args:
        radius_m: Kept distance [m], in (0, 1].
        rng: Random generator (all randomness comes from it).
        action: Two-person NTU action id, used for the name only.
        n_frames: Clip length; random in 40..120 when None (at least 30).
        noise_m: Standard deviation of the per-joint sensor jitter [m].
        p_untracked: Probability that some joints (including the right hands, away from the
            closest approach) are reported untracked (state 0, zero or stale coordinates).
        p_dropped: Probability of one or two frames with a missing body or no body at all
            (away from the closest approach).
        p_spurious: Probability of an extra spurious detection of 3-30 frames.
        name: NTU name fields; a random one for ``action`` when None.
        options: Jittery/teleporting spurious bodies and camera tilt (the kept distance is
            ``radius_m`` itself; :meth:`SynthOptions.kept_distance` draws it per demonstrator).
        keep_m: Further kept distances [m] from other joints of the partner (Kinect name or
            index -> distance, e.g. ``{"Head": 0.5}``): r's hand never comes closer to them
            either, and touches each such boundary where its approach would cross it
            (:func:`irl.costmap.parts.keep_away`). None: the right hand only, as before.

    Returns:
        A :class:`Recording` with all NTU fields in ``extra`` plus ``synth_role`` (B,) int8
        (:data:`ROLE_DEMONSTRATOR`, :data:`ROLE_PARTNER`, :data:`ROLE_SPURIOUS`) and
        ``synth_closest_frame`` (1,) int64, the frame of closest approach, and
        ``synth_tilt`` (3, 3), the level -> camera rotation applied to every body.

    Raises:
        InvalidParameterError: Out-of-range radius, frame count, probability or action.
    """
    if not 0.0 < float(radius_m) <= 1.0:
        raise InvalidParameterError(f"radius_m must be in (0, 1] m, got {radius_m}")
    if action not in TWO_PERSON_ACTIONS:
        action_name(action)  # raises with the list of valid ids
    if n_frames is not None and n_frames < 30:
        raise InvalidParameterError(f"n_frames must be >= 30, got {n_frames}")
    for pname, p in (
        ("p_untracked", p_untracked),
        ("p_dropped", p_dropped),
        ("p_spurious", p_spurious),
    ):
        if not 0.0 <= p <= 1.0:
            raise InvalidParameterError(f"{pname} must be in [0, 1], got {p}")
    if not 0.0 <= noise_m <= 0.02:
        raise InvalidParameterError(f"noise_m must be in [0, 0.02] m, got {noise_m}")
    opts = SynthOptions() if options is None else options
    radius = float(radius_m)
    n = int(n_frames) if n_frames is not None else int(rng.integers(40, 121))
    t = np.arange(n, dtype=np.float64)
    camera = None
    if opts.camera_pitch_deg[0] > 0:  # the camera's geometry follows from its name
        name = name if name is not None else synth_name(action, rng)
        camera = opts.camera_geometry(name)

    for _attempt in range(100):  # redraw only physically impossible (out of reach) layouts
        layout = _draw_layout(
            radius, n, t, rng, keep_m, None if camera is None else camera[2], opts.lean_deg
        )
        if layout is not None:
            break
    else:  # pragma: no cover - the ranges above make this practically unreachable
        raise InvalidParameterError(f"could not lay out a scene for radius {radius} m")
    r_xyz, h_xyz, r_hand, h_hand, t_arr, extra_r, extra_h, mid = layout

    # Sensor jitter on every joint (the geometry above is exact before it).
    r_xyz = r_xyz + _jitter(r_xyz.shape, noise_m, rng)
    h_xyz = h_xyz + _jitter(h_xyz.shape, noise_m, rng)
    if opts.foot_glitch:
        r_xyz = _foot_glitches(r_xyz, opts.foot_glitch, rng)
        h_xyz = _foot_glitches(h_xyz, opts.foot_glitch, rng)
    bodies = [(r_xyz, extra_r, ROLE_DEMONSTRATOR), (h_xyz, extra_h, ROLE_PARTNER)]
    if rng.random() < 0.5:
        bodies.reverse()  # which actor the sensor lists first is arbitrary
    if rng.random() < p_spurious:
        bodies.insert(int(rng.integers(0, len(bodies) + 1)), _spurious_body(n, rng))
    if opts.p_jitter_spurious and rng.random() < opts.p_jitter_spurious:
        bodies.insert(int(rng.integers(0, len(bodies) + 1)), _jittery_body(n, mid, rng))
    if opts.p_teleport_spurious and rng.random() < opts.p_teleport_spurious:
        bodies.insert(int(rng.integers(0, len(bodies) + 1)), _teleporting_body(n, mid, rng))
    lo_deg, hi_deg = opts.tilt_deg
    if camera is not None:
        tilt = tilt_rotation(camera[0], camera[1])
        bodies = [(b[0] @ tilt.T, b[1], b[2]) for b in bodies]
    elif hi_deg > 0:
        pitch = np.deg2rad(rng.uniform(lo_deg, hi_deg))
        tilt = tilt_rotation(pitch, np.deg2rad(rng.normal(0.0, 2.0)))
        bodies = [(b[0] @ tilt.T, b[1], b[2]) for b in bodies]
    else:
        tilt = np.eye(3)
    n_bodies = len(bodies)
    xyz = np.stack([b[0] for b in bodies], axis=1)  # (F, B, 25, 3)
    role = np.array([b[2] for b in bodies], dtype=np.int8)
    present = np.ones((n, n_bodies), dtype=bool)
    for k, (_, ex, _) in enumerate(bodies):
        if "present" in ex:
            present[:, k] = ex["present"]

    tracking = np.full((n, n_bodies, N_JOINTS), 2, dtype=np.int8)
    # Hands (and feet) are often only inferred by the sensor.
    hands = np.array(_HAND_JOINTS)
    tracking[:, :, hands] = np.where(rng.random((n, n_bodies, hands.size)) < 0.08, 1, 2)
    feet = np.array([14, 15, 18, 19])
    tracking[:, :, feet] = np.where(rng.random((n, n_bodies, feet.size)) < 0.05, 1, 2)
    far = np.flatnonzero(np.abs(t - t_arr) > 5)  # frames that may lose data
    actors = np.flatnonzero(role != ROLE_SPURIOUS)
    if rng.random() < p_untracked and far.size:
        for _ in range(int(rng.integers(1, 5))):
            f = int(rng.choice(far))
            b = int(rng.choice(actors))
            joints = rng.choice(N_JOINTS, size=int(rng.integers(1, 4)), replace=False)
            joints = np.union1d(joints, [_HAND_R]) if rng.random() < 0.7 else joints
            tracking[f, b, joints] = 0
            if rng.random() < 0.5:
                xyz[f, b, joints] = 0.0  # the SDK reports zeros for some lost joints
    if rng.random() < p_dropped and far.size:
        for _ in range(int(rng.integers(1, 3))):
            f = int(rng.choice(far))
            if rng.random() < 0.5:
                present[f, :] = False  # a frame with no body at all
            else:
                present[f, int(rng.choice(actors))] = False
    xyz[~present] = np.nan
    tracking[~present] = -1

    extra = _sensor_fields(xyz, present, bodies, rng)
    extra["synth_role"] = role
    extra["synth_closest_frame"] = np.array([t_arr], dtype=np.int64)
    extra["synth_tilt"] = tilt
    ids = _BASE_ID + rng.choice(20000, size=n_bodies, replace=False).astype(np.int64)
    # Body index order = order of first appearance, as the reader produces it.
    first = np.array([np.flatnonzero(present[:, k])[0] if present[:, k].any() else n
                      for k in range(n_bodies)])  # fmt: skip
    order = np.argsort(first, kind="stable")
    keep = order[first[order] < n]
    extra = {k: (v[:, keep] if v.ndim >= 2 and v.shape[:2] == (n, n_bodies) and k != "synth_tilt" else v)
             for k, v in extra.items()}  # fmt: skip
    extra["synth_role"] = role[keep]
    return Recording(
        xyz=xyz[:, keep],
        tracking=tracking[:, keep],
        present=present[:, keep],
        body_ids=ids[keep],
        name=name if name is not None else synth_name(action, rng),
        extra=extra,
    )


def _draw_layout(
    radius: float,
    n: int,
    t: np.ndarray,
    rng: np.random.Generator,
    keep_m: Mapping[str | int, float] | None = None,
    floor_m: float | None = None,
    lean_deg: float = 0.0,
):
    """Draw one scene; None when the random choices give an unreachable configuration."""
    h_r, h_h = rng.uniform(1.55, 1.90, size=2)  # body heights [m]
    floor = rng.uniform(-1.0, -0.65)
    if floor_m is not None:  # the camera's floor (SynthOptions.camera_geometry)
        floor = floor_m
    mid = np.array([rng.uniform(-0.4, 0.4), floor, rng.uniform(2.9, 3.4)])
    alpha = rng.uniform(-np.deg2rad(35), np.deg2rad(35)) + (np.pi if rng.random() < 0.5 else 0.0)
    a = np.array([np.cos(alpha), 0.0, np.sin(alpha)])  # horizontal direction from h to r
    h_axes = _axes(_rot_y(a, rng.normal(0.0, np.deg2rad(5))))
    r_axes = _axes(_rot_y(-a, rng.normal(0.0, np.deg2rad(5))))

    # Schedule (frames): the walk starts, the arm starts, the body arrives, the hand arrives.
    t_arr = int(round(rng.uniform(0.55, 0.85) * n))
    t_start = rng.uniform(0.0, min(0.2 * n, t_arr - 15.0))  # at least 15 frames to get there
    t_body = t_start + rng.uniform(0.45, 0.85) * (t_arr - t_start)
    t_arm = t_start + rng.uniform(0.3, 0.8) * (t_body - t_start)  # reach while walking in

    # Partner: stands, right hand held somewhere in front, moving a little.
    d_pair0 = rng.uniform(1.0, 2.0)
    h_root0 = mid - 0.5 * d_pair0 * a
    sway = rng.normal(0.0, 1.0, 3) * np.array([1.0, 0.0, 1.0])
    sway = (
        0.008
        * _unit(sway)
        * np.sin(2 * np.pi * rng.uniform(0.1, 0.4) * t / 30.0 + rng.uniform(0, 6.3))[:, None]
    )
    h_root = h_root0 + sway
    h_hand_local = np.array([rng.uniform(-0.03, 0.10), rng.uniform(-0.30, -0.08) * h_h,
                             rng.uniform(0.05, 0.35)])  # fmt: skip
    h_shoulder = h_root + _shoulder_offset(h_axes, h_h, 0.0)
    drift = rng.normal(0.0, 1.0, 3)
    drift = rng.uniform(0.0, 0.04) * drift / np.linalg.norm(drift)
    wob_dir = _unit(rng.normal(0.0, 1.0, 3))
    wobble = rng.uniform(0.005, 0.02) * np.sin(
        2 * np.pi * rng.uniform(0.2, 0.8) * t / 30.0 + rng.uniform(0, 6.3)
    )
    h_hand = (
        h_shoulder
        + h_hand_local @ h_axes
        + _minjerk(t / n)[:, None] * drift
        + wobble[:, None] * wob_dir
    )

    # Approach direction around the partner's hand: from h's side towards r, varied.
    az = rng.uniform(-np.deg2rad(50), np.deg2rad(50))
    el = rng.uniform(-np.deg2rad(35), np.deg2rad(35))
    u = _rot_y(a, az) * np.cos(el) + _UP * np.sin(el)
    p_star = h_hand[t_arr] + radius * u  # where r's hand stops

    # Place r's final stance so the right shoulder is comfortably within reach of p_star.
    lean_end = rng.uniform(0.0, np.deg2rad(lean_deg) if lean_deg else 0.15)
    reach = rng.uniform(0.55, 0.85) * (_L_UPPER + _L_FORE + _L_HAND) * h_r
    c = h_root0 + _shoulder_offset(r_axes, h_r, lean_end) - p_star
    ac = float(a @ c)
    disc = ac**2 - float(c @ c) + reach**2
    if disc < 0:
        return None
    d_end = -ac + np.sqrt(disc)  # spine-base distance at the end
    if d_end < 0.5:
        return None
    d_start = min(max(d_pair0, d_end + rng.uniform(0.0, 0.9)), 2.3)
    # People walk at most ~2 m/s: the min-jerk walk peaks at 1.875 x its mean speed.
    walk_max = 2.0 * max(t_body - t_start, 1.0) / 30.0 / 1.875
    d_start = max(min(d_start, d_end + walk_max), d_end)
    w = _minjerk((t - t_start) / max(t_body - t_start, 1.0))
    r_root = h_root0 + (d_start + (d_end - d_start) * w)[:, None] * a
    lean = lean_end * _minjerk((t - t_arm) / max(t_arr - t_arm, 1.0))
    travelled = (d_start - d_end) * w
    step = (
        0.12 * np.sin(np.pi * travelled / 0.35) * np.minimum(1.0, 4.0 * w * (1 - w))
        if d_start > d_end
        else 0.0 * t
    )

    left_h = 0.01 * np.sin(2 * np.pi * 0.3 * t / 30.0)[:, None] * h_axes[2]
    h_lean = np.zeros(n)
    if lean_deg:  # the partner leans in too
        h_lean = rng.uniform(0.0, np.deg2rad(lean_deg)) * _minjerk(
            (t - t_arm) / max(t_arr - t_arm, 1.0)
        )
    h_xyz = _pose(h_root, h_axes, h_h, h_hand, left_h, h_lean, np.zeros(n))

    # r's right hand: blend from the hanging rest pose to the hover point next to h's hand.
    rest = _rest_right_hand(r_root, r_axes, h_r, lean)
    hover = np.zeros(n)
    after = t > t_arr
    bump, tau = rng.uniform(0.01, 0.05), rng.uniform(8.0, 25.0)
    hover[after] = bump * 0.5 * (1 - np.cos(np.pi * np.minimum(1.0, (t[after] - t_arr) / tau)))
    osc = rng.uniform(0.0, 0.01)
    hover[after] += (
        osc * 0.5 * (1 - np.cos(2 * np.pi * rng.uniform(0.2, 0.6) * (t[after] - t_arr) / 30.0))
    )
    target = h_hand + (radius + hover)[:, None] * u
    s = _minjerk((t - t_arm) / max(t_arr - t_arm, 1.0))[:, None]
    r_hand = (1.0 - s) * rest + s * target
    # Never closer than the radius: project radially where the blend cuts the corner.
    d_vec = r_hand - h_hand
    dist = np.linalg.norm(d_vec, axis=-1, keepdims=True)
    r_hand = np.where(dist < radius, h_hand + radius * d_vec / np.maximum(dist, 1e-12), r_hand)
    r_hand[t_arr] = h_hand[t_arr] + radius * u
    if keep_m:  # and never closer to h's other kept parts either
        r_hand = keep_away(r_hand, h_hand, radius, h_xyz, keep_m)

    # Both hands must stay within arm's reach of their shoulders (the body leads the hand).
    r_shoulder = r_root + np.stack([_shoulder_offset(r_axes, h_r, a_) for a_ in lean])
    reach_max = 0.97 * (_L_UPPER + _L_FORE + _L_HAND)
    if np.linalg.norm(r_hand - r_shoulder, axis=-1).max() > reach_max * h_r:
        return None
    if (
        np.linalg.norm(h_hand - (h_root + _shoulder_offset(h_axes, h_h, 0.0)), axis=-1).max()
        > reach_max * h_h
    ):
        return None

    left_r = (
        0.015 * np.sin(np.pi * travelled / 0.35)[:, None] * r_axes[2]
        if d_start > d_end
        else np.zeros((n, 3))
    )
    r_xyz = _pose(r_root, r_axes, h_r, r_hand, left_r, lean, step)
    extra_r = {"lean": lean, "axes": r_axes}
    extra_h = {"lean": h_lean, "axes": h_axes}
    return r_xyz, h_xyz, r_hand, h_hand, t_arr, extra_r, extra_h, mid


_FEET = np.array([14, 15, 18, 19])  # AnkleLeft, FootLeft, AnkleRight, FootRight


def _foot_glitches(xyz: np.ndarray, p: float, rng: np.random.Generator) -> np.ndarray:
    """(T, 25, 3) [m] a body with Kinect foot glitches: 1 cm of extra AR jitter on the feet and
    ankles, and with probability ``p`` per frame one of them jumps 0.15-0.5 m for 1-3 frames."""
    out = xyz.copy()
    n = out.shape[0]
    out[:, _FEET] += _jitter((n, _FEET.size, 3), 0.01, rng)
    for f in np.flatnonzero(rng.random(n) < p):
        j = int(rng.choice(_FEET))
        d = rng.normal(0.0, 1.0, 3)
        out[f : f + int(rng.integers(1, 4)), j] += rng.uniform(0.15, 0.5) * d / np.linalg.norm(d)
    return out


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


def _sensor_fields(xyz, present, bodies, rng) -> dict[str, np.ndarray]:
    """Depth/colour pixel coordinates, orientations and body-line fields of every body."""
    n, n_bodies = present.shape
    x, y, z = xyz[..., 0], xyz[..., 1], np.maximum(xyz[..., 2], 0.1)
    # Approximate Kinect v2 projections (the images are mirrored: +X maps to +u).
    depth = np.stack([256.0 + 366.0 * x / z, 212.0 - 366.0 * y / z], axis=-1)
    color = np.stack([960.0 + 1060.0 * (x + 0.05) / z, 540.0 - 1060.0 * y / z], axis=-1)
    orient = np.zeros((n, n_bodies, N_JOINTS, 4))
    lean = np.zeros((n, n_bodies, 2))
    for k, (_, ex, _) in enumerate(bodies):
        fwd = ex["axes"][2]
        yaw = np.arctan2(fwd[0], fwd[2])
        q = np.array([np.cos(yaw / 2), 0.0, np.sin(yaw / 2), 0.0])
        qk = q + rng.normal(0.0, 0.05, (n, N_JOINTS, 4))
        orient[:, k] = qk / np.linalg.norm(qk, axis=-1, keepdims=True)
        lean[:, k, 0] = rng.normal(0.0, 0.03) + rng.normal(0.0, 0.01, n)
        lean[:, k, 1] = 2.0 * ex["lean"] + rng.normal(0.0, 0.01, n)
    orient[:, :, list(_LEAVES)] = 0.0

    def ints(p_one: float, values: tuple[int, ...]) -> np.ndarray:
        base = rng.choice(values, size=(1, n_bodies))
        flip = rng.random((n, n_bodies)) < p_one
        return np.where(flip, rng.choice(values, size=(n, n_bodies)), base).astype(np.int32)

    extra: dict[str, np.ndarray] = {
        "depth_xy": depth,
        "color_xy": color,
        "orientation": orient,
        "lean": lean,
        "clipped_edges": np.zeros((n, n_bodies), dtype=np.int32),
        "hand_left_confidence": ints(0.1, (0, 1)),
        "hand_left_state": ints(0.1, (1, 2, 3)),
        "hand_right_confidence": ints(0.1, (0, 1)),
        "hand_right_state": ints(0.1, (1, 2, 3)),
        "is_restricted": np.zeros((n, n_bodies), dtype=np.int32),
        "body_tracking": np.full((n, n_bodies), 2, dtype=np.int32),
    }
    for key in ("depth_xy", "color_xy", "orientation", "lean"):
        extra[key][~present] = np.nan
    for key in ("clipped_edges", "hand_left_confidence", "hand_left_state",
                "hand_right_confidence", "hand_right_state", "is_restricted", "body_tracking"):  # fmt: skip
        extra[key][~present] = -1
    slot = np.cumsum(present, axis=1) - 1
    extra["body_slot"] = np.where(present, slot, -1).astype(np.int16)
    return extra


def write_synthetic_corpus(
    out_dir: str | Path,
    radii: Mapping[int, float],
    *,
    n_demos: int = 50,
    rng: np.random.Generator,
    options: SynthOptions | None = None,
    format: str = "ntu",
    keep_m: Mapping[int, Mapping[str | int, float]] | None = None,
    cameras: int | None = None,
) -> list[Path]:
    """Write ``n_demos`` synthetic recordings per action as NTU ``.skeleton`` files.

    ``format="c3d"``, ``"bvh"`` or ``"rosbag"`` records the same demonstrations as C3D files,
    BVH pairs or ROS 2 bags instead (:func:`irl.data.synth_formats.write_synthetic`).

    Args:
        out_dir: Output directory (created if missing).
        radii: Action id -> kept distance [m] of that action's demonstrations.
        n_demos: Files per action.
        rng: Random generator.
        options: Properties of real capture to add (default: none, the clean corpus); each
            demonstrator keeps :meth:`SynthOptions.kept_distance` of its action's radius.
        keep_m: Action id -> further kept distances from other joints of the partner (see
            :func:`synth_recording`).
        cameras: Record the corpus with this many cameras (:func:`synth_name`); None: any of
            the dataset's.

    Returns:
        The written files, named ``SsssCcccPpppRrrrAaaa.skeleton`` (unique names).

    Raises:
        InvalidParameterError: ``n_demos`` < 1, an unknown action or a bad radius.
    """
    if n_demos < 1:
        raise InvalidParameterError(f"n_demos must be >= 1, got {n_demos}")
    for aid, radius in radii.items():
        action_name(aid)  # validates the id
        if not 0.0 < float(radius) <= 1.0:
            raise InvalidParameterError(f"radius of action {aid} must be in (0, 1] m, got {radius}")
    opts = SynthOptions() if options is None else options
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    used = {
        p.stem.split("_")[0]
        for p in out.glob("*")
        if p.suffix in (".skeleton", ".c3d", ".bvh") or (p / "metadata.yaml").is_file()
    }
    written: list[Path] = []
    for aid, radius in radii.items():
        for _ in range(n_demos):
            for _tries in range(1000):
                name = synth_name(aid, rng, cameras)
                if str(name) not in used:
                    break
            else:  # pragma: no cover - 32*3*106*2 names per action
                raise InvalidParameterError(f"ran out of unique file names for action {aid}")
            used.add(str(name))
            kept = opts.kept_distance(radius, rng)
            keep = None if keep_m is None else keep_m.get(aid)
            rec = synth_recording(kept, rng, action=aid, name=name, options=opts, keep_m=keep)
            written += write_synthetic(out, str(name), rec, format, rng)
    return written
