"""Implausible joint samples: marked per joint and frame, instead of rejecting whole people.

Kinect joints glitch: in every real NTU file 3-53 of 62-79 frame transitions have some joint
faster than 4 m/s (feet, ankles, thumbs, hand tips, wrists), and in a hug the sensor swaps
samples between the two overlapping bodies (one torso jumps in 25 of 79 transitions). Those are
implausible *samples*; the person is still there, and the hands the costmap needs are plausible
in most frames.

A sample of joint j of body b at frame f is **implausible** (:func:`implausible_samples`) when
it lies more than :data:`MAX_JOINT_SPEED` / fps (the distance a plausible joint covers in one
frame) from the running median of that joint's valid samples over :data:`MEDIAN_WINDOW`
samples around it. A median follows any monotone motion exactly, however fast (a punch), and
ignores spikes and swaps of up to half the window; a sustained jump of the whole body (a
teleporting detection) is a step, not a spike, and is left to the body-level rule of
:func:`irl.data.demos.select_actors`.

:func:`clean_recording` marks those samples untracked (tracking state 0, so every consumer drops
them; the replay interpolates short gaps) and says how many there were.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irl.data.recording import JOINT_NAMES, Recording

__all__ = [
    "MAX_JOINT_SPEED",
    "MEDIAN_WINDOW",
    "MIN_KEPT_SHARE",
    "Cleaning",
    "clean_recording",
    "implausible_samples",
]

#: [m/s] fastest plausible joint motion between frames (the body-level rule's speed).
MAX_JOINT_SPEED = 4.0
#: Valid samples in the running median a sample is compared with (odd).
MEDIAN_WINDOW = 7
#: A demonstration needs at least this share of its two actors' common frames plausible.
MIN_KEPT_SHARE = 0.5


def _running_median(p: np.ndarray, window: int) -> np.ndarray:
    """(n, ...) running median along axis 0 over ``window`` samples (ends repeated)."""
    n = p.shape[0]
    half = window // 2
    if n <= 2:
        return p.copy()
    pad = np.concatenate([np.repeat(p[:1], half, 0), p, np.repeat(p[-1:], half, 0)])
    idx = np.arange(n)[:, None] + np.arange(window)[None, :]  # (n, window)
    return np.median(pad[idx], axis=1)


def implausible_samples(
    recording: Recording, *, max_speed: float = MAX_JOINT_SPEED, window: int = MEDIAN_WINDOW
) -> np.ndarray:
    """(F, B, 25) bool: valid samples that jump away from their joint's running median."""
    rec = recording
    valid = rec.valid_joints(min_tracking=1)  # (F, B, 25)
    out = np.zeros_like(valid)
    tol = max_speed / rec.fps  # [m] one frame at the fastest plausible speed
    for b in range(rec.n_bodies):
        # Joints valid in the same frames share one batched median (most joints of a body).
        masks: dict[bytes, list[int]] = {}
        for j in range(valid.shape[2]):
            masks.setdefault(valid[:, b, j].tobytes(), []).append(j)
        for joints in masks.values():
            frames = np.flatnonzero(valid[:, b, joints[0]])
            if frames.size < 3:
                continue
            p = rec.xyz[frames][:, b][:, joints]  # (n, k, 3) [m]
            dev = np.linalg.norm(p - _running_median(p, window), axis=-1)  # (n, k)
            rows, cols = np.nonzero(dev > tol)
            out[frames[rows], b, np.asarray(joints)[cols]] = True
    return out


@dataclasses.dataclass(frozen=True)
class Cleaning:
    """What :func:`clean_recording` marked.

    Attributes:
        mask: (F, B, 25) bool, the implausible samples.
        n_samples: How many samples were marked.
        per_joint: Joint name -> samples marked (joints with any).
    """

    mask: np.ndarray
    n_samples: int
    per_joint: dict[str, int]

    def describe(self, bodies: list[int] | None = None) -> str:
        """One phrase: how many samples of which joints were implausible (of ``bodies``)."""
        m = self.mask if bodies is None else self.mask[:, bodies]
        n = int(m.sum())
        if not n:
            return "no implausible samples"
        per = m.sum(axis=(0, 1))
        top = sorted(((int(c), JOINT_NAMES[j]) for j, c in enumerate(per) if c), reverse=True)
        names = ", ".join(f"{name} {c}" for c, name in top[:4])
        more = f" and {len(top) - 4} more joints" if len(top) > 4 else ""
        return (
            f"{n} implausible samples (farther than {MAX_JOINT_SPEED:g} m/s from their joint's "
            f"running median: {names}{more}) marked untracked"
        )


def clean_recording(recording: Recording) -> tuple[Recording, Cleaning]:
    """The recording with its implausible samples marked untracked (tracking 0)."""
    mask = implausible_samples(recording)
    n = int(mask.sum())
    per = mask.sum(axis=(0, 1))
    cleaning = Cleaning(mask, n, {JOINT_NAMES[j]: int(c) for j, c in enumerate(per) if c})
    if not n:
        return recording, cleaning
    tracking = recording.tracking.copy()
    tracking[mask] = 0
    return dataclasses.replace(recording, tracking=tracking), cleaning
