"""Bringing a fast recording (100-240 Hz optical or inertial mocap) to a slower rate.

Decimation picks, for every output time ``k / rate``, the recorded sample of each joint nearest
to it within half an output period; a joint with no valid sample in that window is invalid at
that output frame. Every output value is a recorded value: nothing is interpolated, so a marker
gap stays a gap. Recordings at or below the rate are returned as they are (never upsampled).

The planner does not need this: :class:`mjcost.sim.replay.HumanReplay` resamples any recording onto
its time grid itself (interpolating only between adjacent valid samples and flagging the rest).
"""

from __future__ import annotations

import numpy as np

from irl.data.recording import Recording
from irl.errors import InvalidParameterError

__all__ = ["resample_recording"]


def resample_recording(recording: Recording, rate: float) -> Recording:
    """The recording at ``rate`` [Hz] (see the module docstring); unchanged when not faster.

    Args:
        recording: The recording.
        rate: [Hz] output rate, > 0.

    Returns:
        A recording at ``rate`` over the same duration, frame k at time k / rate, or the
        recording itself when ``recording.fps <= rate``. Per-frame ``extra`` arrays are dropped.

    Raises:
        InvalidParameterError: ``rate`` is not a positive number.
    """
    if not (np.isfinite(rate) and rate > 0):
        raise InvalidParameterError(f"rate must be > 0 [Hz], got {rate}")
    rec = recording
    fps = float(rec.fps)
    if fps <= rate * (1 + 1e-9):
        return rec
    n_src = rec.n_frames
    duration = (n_src - 1) / fps
    n_out = int(np.floor(duration * rate + 1e-3)) + 1  # 1e-3: rates written rounded
    t_out = np.arange(n_out) / rate  # (K,) [s]
    valid = rec.valid_joints()  # (F, B, 25)
    nearest = np.clip(np.rint(t_out * fps).astype(np.int64), 0, n_src - 1)  # (K,)
    half = 0.5 / rate
    reach = int(np.ceil(half * fps)) + 1
    offsets = sorted(range(-reach, reach + 1), key=lambda d: (abs(d), d))
    pick = np.full((n_out,) + valid.shape[1:], -1, dtype=np.int64)  # (K, B, 25) source frame
    for d in offsets:
        src = nearest + d
        inside = (src >= 0) & (src < n_src)
        srcc = np.clip(src, 0, n_src - 1)
        dt = np.abs(srcc / fps - t_out)
        window = inside & (dt <= half + 1e-9) & ~((dt > half - 1e-9) & (srcc / fps > t_out))
        ok = valid[srcc] & window[:, None, None] & (pick < 0)
        pick = np.where(ok, srcc[:, None, None], pick)
    good = pick >= 0
    src = np.where(good, pick, nearest[:, None, None])  # (K, B, 25)
    b_idx = np.arange(rec.n_bodies)[None, :, None]
    j_idx = np.arange(valid.shape[2])[None, None, :]
    xyz = rec.xyz[src, b_idx, j_idx]  # (K, B, 25, 3)
    xyz = np.where(good[..., None], xyz, np.nan)
    tracking = np.where(good, rec.tracking[src, b_idx, j_idx], 0).astype(np.int8)
    present = good.any(axis=2) | rec.present[nearest]
    tracking[~present] = -1
    extra = {k: v for k, v in rec.extra.items() if v.ndim == 0 or v.shape[0] != n_src}
    return Recording(
        xyz=xyz,
        tracking=tracking,
        present=present,
        body_ids=rec.body_ids,
        fps=float(rate),
        path=rec.path,
        name=rec.name,
        extra=extra,
    )
