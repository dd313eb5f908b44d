"""What the synthetic Kinect does to the bodies it sees: jitter, glitches, tilt, lost samples.

AR(1) sensor jitter, foot and ankle glitches, the camera's pitch and roll, inferred, untracked
and dropped samples, and the other fields of an NTU file (pixel coordinates, orientations, hand
states) of every body.
"""

from __future__ import annotations

import numpy as np

from irl.data.recording import N_JOINTS, ROLE_SPURIOUS

_HAND_R = 11
# Leaf joints carry a zero orientation quaternion in real files (Head, feet, hand tips, thumbs).
_LEAVES = (3, 15, 19, 21, 22, 23, 24)
_HAND_JOINTS = (6, 7, 10, 11, 21, 22, 23, 24)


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


def _jitter(shape: tuple[int, ...], sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Sensor jitter: AR(1) noise along time (the SDK smooths joints), stationary std sigma."""
    rho = 0.7
    e = rng.normal(0.0, sigma * np.sqrt(1.0 - rho**2), shape)
    e[0] *= 1.0 / np.sqrt(1.0 - rho**2)
    for i in range(1, shape[0]):
        e[i] += rho * e[i - 1]
    return e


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


def _camera_tilt(
    tilt_deg: tuple[float, float],
    camera: tuple[float, float, float] | None,
    rng: np.random.Generator,
) -> np.ndarray | None:
    """(3, 3) level -> camera rotation of one recording, or None for a level camera.

    ``camera``: the per-camera (pitch, roll, floor) of
    :meth:`~irl.data.synth_options.SynthOptions.camera_geometry`, which wins; else a pitch drawn
    from ``tilt_deg`` (low, high) [deg] with a roll of N(0, 2 deg) when high > 0.
    """
    lo_deg, hi_deg = tilt_deg
    if camera is not None:
        return tilt_rotation(camera[0], camera[1])
    if hi_deg > 0:
        pitch = np.deg2rad(rng.uniform(lo_deg, hi_deg))
        return tilt_rotation(pitch, np.deg2rad(rng.normal(0.0, 2.0)))
    return None


def _lose_samples(
    xyz: np.ndarray,
    present: np.ndarray,
    role: np.ndarray,
    t: np.ndarray,
    t_arr: int,
    p_untracked: float,
    p_dropped: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """(F, B, 25) int8 tracking states; marks lost samples in ``xyz`` and ``present`` in place.

    Hands and feet are sometimes only inferred (1); with probability ``p_untracked`` a few
    joints of an actor are untracked (0, half of them with zero coordinates), with probability
    ``p_dropped`` one or two frames lose a body or every body; never within 5 frames of the
    closest approach ``t_arr``. Absent bodies get NaN coordinates and state -1.

    Args:
        xyz: (F, B, 25, 3) [m] every body's joints (modified in place).
        present: (F, B) bool, which bodies the sensor sees (modified in place).
        role: (B,) int8 ``synth_role`` of each body (spurious ones lose nothing).
        t: (F,) frame numbers.
        t_arr: Frame of closest approach.
        p_untracked: Probability of untracked joints.
        p_dropped: Probability of dropped frames.
        rng: Random generator.
    """
    n, n_bodies = present.shape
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
    return tracking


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
