"""One synthetic demonstration recording (:func:`synth_recording`), assembled from its parts.

The layout and motion (:mod:`irl.data.synth_layout`), the sensor's effects
(:mod:`irl.data.synth_sensor`), spurious detections (:mod:`irl.data.synth_spurious`), body order
and bodyIDs as the NTU reader produces them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from irl.data.actions import TWO_PERSON_ACTIONS, action_name
from irl.data.recording import (
    ROLE_DEMONSTRATOR,
    ROLE_PARTNER,
    NtuName,
    Recording,
)
from irl.data.synth_layout import _draw_layout
from irl.data.synth_names import _BASE_ID, synth_name
from irl.data.synth_options import SynthOptions
from irl.data.synth_sensor import (
    _camera_tilt,
    _foot_glitches,
    _jitter,
    _lose_samples,
    _sensor_fields,
)
from irl.data.synth_spurious import _jittery_body, _spurious_body, _teleporting_body
from irl.errors import InvalidParameterError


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
        (:data:`ROLE_DEMONSTRATOR`, :data:`ROLE_PARTNER`,
        :data:`~irl.data.recording.ROLE_SPURIOUS`) and ``synth_closest_frame`` (1,) int64, the
        frame of closest approach, and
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
    tilt = _camera_tilt(opts.tilt_deg, camera, rng)
    if tilt is not None:
        bodies = [(b[0] @ tilt.T, b[1], b[2]) for b in bodies]
    else:  # a level camera: the bodies stay as they are, not multiplied by the identity
        tilt = np.eye(3)
    n_bodies = len(bodies)
    xyz = np.stack([b[0] for b in bodies], axis=1)  # (F, B, 25, 3)
    role = np.array([b[2] for b in bodies], dtype=np.int8)
    present = np.ones((n, n_bodies), dtype=bool)
    for k, (_, ex, _) in enumerate(bodies):
        if "present" in ex:
            present[:, k] = ex["present"]

    # Inferred, untracked and dropped samples, away from the closest approach.
    tracking = _lose_samples(xyz, present, role, t, t_arr, p_untracked, p_dropped, rng)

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
