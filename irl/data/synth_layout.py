"""The motion of one synthetic demonstration: who stands where, the walk, the reach, the hover.

:func:`_draw_layout` draws one scene: body heights, where the pair stands and at which angle to
the camera, start distance, walking and reaching schedules, the approach direction around the
partner's hand and the hover; r's hand stops at the kept distance and never comes closer
(:func:`keep_away` for further kept parts). Only physically impossible draws (a hand out of its
arm's reach) return None, never ones that break a rule of the learner.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from irl.data.recording import joint_index
from irl.data.synth_body import (
    _L_FORE,
    _L_HAND,
    _L_UPPER,
    _UP,
    _axes,
    _minjerk,
    _pose,
    _rest_right_hand,
    _rot_y,
    _shoulder_offset,
    _unit,
)
from irl.errors import InvalidParameterError

_KEEP_ROUNDS = 20  # alternating projections out of the kept spheres (keep_away)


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
