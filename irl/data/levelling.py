"""Levelling per camera: one up direction for every recording a camera made.

A Kinect does not move within an NTU setup, yet levelling each recording on its own gave three
recordings of S001C001 16.1, 24.4 and 30.1 degrees: one recording's feet span the floor in one
direction only (0.07-0.10 m across it against a plane 0.03-0.04 m thick), Kinect feet jump
(10-36 of 62-79 transitions with a foot faster than 4 m/s), and people lean in to reach, which
tilts their spines. Here the up direction is estimated once per **camera group** from every
recording that shares it:

1. **samples**: the actors' feet and ankles, without implausible samples
   (:mod:`irl.data.plausibility`) and only while the foot stands still (stance: slower than
   :data:`STANCE_SPEED` m/s), since a swinging foot is above the floor; and the actors'
   SpineBase -> SpineShoulder directions;
2. **spine prior**: the robust mean spine direction (unit directions, those more than
   :data:`SPINE_CONE_DEG` from the running mean dropped, iterated);
3. **feet plane**: one plane through all the group's stance samples (the camera and its floor
   are fixed, so every recording's people stand on it, at different places), fitted by
   iteratively reweighted least squares (Tukey's biweight on the residuals, scale from their
   MAD), starting from the spine prior; when the recordings' feet do not sit at one height
   (more than :data:`FLOOR_OFFSET_TOL_M` apart along the normal), each keeps its own floor
   height and only the normal is shared. It is used when it is **well conditioned**: the points
   spread at least :data:`MIN_FLOOR_SPREAD_M` (RMS) along the floor's second direction and the
   plane is thin against that spread (RMS thickness at most :data:`MAX_THICKNESS_RATIO` of it),
   and it agrees with the spine prior within :data:`MAX_PRIOR_DEG` (people do not lean more than
   that on average); otherwise the spine prior is the answer.

Groups (:func:`camera_key`): NTU names carry the setup and the camera (``S001C001``); for other
data a rule says which recordings share a camera: ``"ntu"`` (default; recordings without an NTU
name are their own group), ``"recording"`` (each its own), ``"all"`` (one camera), or a regular
expression whose first group (or whole match) in the file path is the camera.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence

import numpy as np

from irl.data.level import Level
from irl.data.plausibility import implausible_samples
from irl.data.recording import Recording
from irl.errors import InvalidParameterError

__all__ = [
    "CAMERA_RULES",
    "FLOOR_OFFSET_TOL_M",
    "MAX_PRIOR_DEG",
    "MAX_THICKNESS_RATIO",
    "MIN_FLOOR_SPREAD_M",
    "SPINE_CONE_DEG",
    "STANCE_SPEED",
    "GroupLevel",
    "LevelEvidence",
    "camera_key",
    "estimate_group_up",
    "level_evidence",
    "level_groups",
]

_FEET = (14, 15, 18, 19)  # AnkleLeft, FootLeft, AnkleRight, FootRight
_SPINE_BASE, _SPINE_SHOULDER = 0, 20
#: Named camera rules; anything else is a regular expression over the file path.
CAMERA_RULES = ("ntu", "recording", "all")
#: [m/s] a foot sample is on the floor while it moves slower than this.
STANCE_SPEED = 0.3
#: [m] RMS spread the stance samples need along the floor's second direction.
MIN_FLOOR_SPREAD_M = 0.15
#: Largest RMS thickness of the feet plane, as a share of that spread.
MAX_THICKNESS_RATIO = 0.2
#: [deg] largest angle between the feet plane's normal and the spine prior.
MAX_PRIOR_DEG = 12.0
#: [m] recordings whose feet sit within this of one height share one floor.
FLOOR_OFFSET_TOL_M = 0.03
#: [deg] spine directions farther than this from the running mean are left out of the prior.
SPINE_CONE_DEG = 15.0


def camera_key(recording: Recording, rule: str | None = None) -> str:
    """The camera group of a recording under ``rule`` (module docstring).

    Raises:
        InvalidParameterError: The rule is not a named rule nor a valid regular expression.
    """
    rule = "ntu" if rule is None else rule
    label = str(recording.path) if recording.path is not None else str(recording.name or "")
    if rule == "all":
        return "all"
    if rule == "ntu":
        n = recording.name
        return f"S{n.setup:03d}C{n.camera:03d}" if n is not None else label
    if rule == "recording":
        return label
    try:
        pattern = re.compile(rule)
    except re.error as exc:
        raise InvalidParameterError(
            f"camera group rule {rule!r} is not a valid regular expression ({exc}); valid "
            f"choices: {', '.join(CAMERA_RULES)} or a regular expression over the file path"
        ) from None
    m = pattern.search(label)
    if m is None:
        return label
    return m.group(1) if m.groups() and m.group(1) is not None else m.group(0)


@dataclasses.dataclass(frozen=True)
class LevelEvidence:
    """The samples one recording contributes to its camera's up direction.

    Attributes:
        feet: (N, 3) [m] stance foot and ankle samples, camera space.
        spines: (M, 3) unit SpineBase -> SpineShoulder directions.
        kinds: (N,) int, 0 for an ankle sample, 1 for a foot (they stand at different heights
            above the floor, so each kind gets its own offset along the normal).
    """

    feet: np.ndarray
    spines: np.ndarray
    kinds: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=np.int64))


def level_evidence(recording: Recording, bodies: Sequence[int] | None = None) -> LevelEvidence:
    """Stance foot samples and spine directions of ``bodies`` (default all), glitches left out."""
    rec = recording
    b = list(range(rec.n_bodies)) if bodies is None else [int(x) for x in bodies]
    ok = rec.valid_joints(min_tracking=1) & ~implausible_samples(rec)  # (F, B, 25)
    feet, kinds = [], []
    for body in b:
        for j in _FEET:
            frames = np.flatnonzero(ok[:, body, j])
            if frames.size < 3:
                continue
            p = rec.xyz[frames, body, j]  # (n, 3) [m]
            dt = np.diff(frames) / rec.fps
            v = np.linalg.norm(np.diff(p, axis=0), axis=1) / dt  # (n-1,) [m/s]
            slow = np.zeros(frames.size, dtype=bool)  # both neighbouring steps slow
            slow[1:-1] = (v[:-1] < STANCE_SPEED) & (v[1:] < STANCE_SPEED)
            feet.append(p[slow])
            kinds.append(np.full(int(slow.sum()), 0 if j in (14, 18) else 1, dtype=np.int64))
    both = ok[:, b, _SPINE_BASE] & ok[:, b, _SPINE_SHOULDER]  # (F, b)
    spine = rec.xyz[:, b, _SPINE_SHOULDER] - rec.xyz[:, b, _SPINE_BASE]
    spine = spine[both]
    norm = np.linalg.norm(spine, axis=1)
    spine = spine[norm > 1e-6] / norm[norm > 1e-6, None]
    return LevelEvidence(
        feet=np.concatenate(feet, axis=0) if feet else np.zeros((0, 3)),
        spines=spine if spine.size else np.zeros((0, 3)),
        kinds=np.concatenate(kinds) if kinds else np.zeros(0, dtype=np.int64),
    )


@dataclasses.dataclass(frozen=True)
class GroupLevel:
    """The up direction of one camera group.

    Attributes:
        key: The camera group.
        level: The group's up direction and levelling rotation (``method`` ``"feet"`` or
            ``"spine"``).
        n_recordings: Recordings in the group.
        spine_up: (3,) the spine prior.
        floor_spread_m: [m] RMS spread of the stance samples along the floor's second direction.
        thickness_m: [m] RMS thickness of the fitted feet plane (inliers).
        n_feet: Stance samples used.
        why: Why this method.
    """

    key: str
    level: Level
    n_recordings: int
    spine_up: np.ndarray
    floor_spread_m: float
    thickness_m: float
    n_feet: int
    why: str


def _spine_prior(spines: np.ndarray) -> np.ndarray:
    u = spines.mean(axis=0)
    u /= np.linalg.norm(u)
    cone = np.cos(np.deg2rad(SPINE_CONE_DEG))
    for _ in range(5):
        keep = spines @ u >= cone
        if not keep.any():
            break
        u = spines[keep].mean(axis=0)
        u /= np.linalg.norm(u)
    return u


def _plane_irls(
    points: np.ndarray, labels: np.ndarray, normal0: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(normal, RMS spreads of the weighted inliers (3,), weights (N,)) of a robust plane with
    one offset per label (a shared normal; each label's samples centred on their own mean)."""
    n = normal0 / np.linalg.norm(normal0)
    w = np.ones(points.shape[0])
    sv = np.zeros(3)
    ids = np.unique(labels)
    for _ in range(20):
        centred = points.copy()
        for k in ids:
            m = labels == k
            wk = w[m] if w[m].sum() > 0 else np.ones(int(m.sum()))
            centred[m] -= (wk[:, None] * points[m]).sum(axis=0) / wk.sum()
        e = centred @ n
        scale = max(1.4826 * float(np.median(np.abs(e - np.median(e)))), 0.005)
        u = e / (4.685 * scale)
        w = np.where(np.abs(u) < 1.0, (1.0 - u**2) ** 2, 0.0)
        if w.sum() < 8:
            break
        x = centred * np.sqrt(w)[:, None]
        _, sv, vt = np.linalg.svd(x, full_matrices=False)
        new = vt[2] * np.sign(vt[2] @ normal0)
        done = float(new @ n) > np.cos(np.deg2rad(0.01))
        n = new
        sv = sv / np.sqrt(w.sum())  # RMS spreads
        if done:
            break
    return n, sv, w


def estimate_group_up(key: str, evidence: Sequence[LevelEvidence]) -> GroupLevel:
    """The up direction of one camera group from its recordings' evidence (module docstring).

    Raises:
        InvalidParameterError: No spine direction in any recording of the group.
    """
    spines = np.concatenate([e.spines for e in evidence], axis=0)
    if spines.shape[0] == 0:
        raise InvalidParameterError(
            f"camera group {key}: no frame with a valid SpineBase and SpineShoulder to level by"
        )
    prior = _spine_prior(spines)
    used = [e for e in evidence if e.feet.shape[0]]
    feet = np.concatenate([e.feet for e in used], axis=0) if used else np.zeros((0, 3))
    kinds = np.concatenate([e.kinds for e in used]) if used else np.zeros(0, dtype=np.int64)
    rec_of = (
        np.concatenate([np.full(e.feet.shape[0], i) for i, e in enumerate(used)]) if used else kinds
    )
    up, method = prior, "spine"
    spread = thick = float("nan")
    why = "fewer than 8 stance foot samples"
    if feet.shape[0] >= 8:
        normal, sv, w = _plane_irls(feet, kinds, prior)
        # One camera, one floor: every recording's ankles (and feet) should sit at one height
        # along the normal. When they do not (a rule that groups recordings of different
        # cameras, or data whose origin moves), each recording keeps its own floor height and
        # only the normal is shared (which loses the spread between the recordings).
        per_kind = {
            k: [
                float(np.median(feet[(rec_of == i) & (kinds == k)] @ normal))
                for i in range(len(used))
                if np.any((rec_of == i) & (kinds == k))
            ]
            for k in (0, 1)
        }
        shared = all(max(v) - min(v) <= FLOOR_OFFSET_TOL_M for v in per_kind.values() if v)
        if not shared:
            normal, sv, w = _plane_irls(feet, 2 * rec_of + kinds, prior)
        spread, thick = float(sv[1]), float(sv[2])
        angle = float(np.degrees(np.arccos(np.clip(normal @ prior, -1.0, 1.0))))
        floor = "one floor" if shared else "a floor height per recording"
        if spread < MIN_FLOOR_SPREAD_M:
            why = (
                f"feet span the floor by {spread:.3f} m (< {MIN_FLOOR_SPREAD_M} m) across ({floor})"
            )
        elif thick > MAX_THICKNESS_RATIO * spread:
            why = f"feet plane {thick:.3f} m thick for a {spread:.3f} m spread ({floor})"
        elif angle > MAX_PRIOR_DEG:
            why = f"feet plane {angle:.1f} deg from the mean spine (> {MAX_PRIOR_DEG:g})"
        else:
            up, method = normal, "feet"
            why = (
                f"feet plane of {int((w > 0).sum())} stance samples ({floor}), spread "
                f"{spread:.3f} m, thickness {thick:.3f} m, {angle:.1f} deg from the mean spine"
            )
    level = Level.of(up, method)
    return GroupLevel(
        key=key,
        level=level,
        n_recordings=len(evidence),
        spine_up=prior,
        floor_spread_m=spread,
        thickness_m=thick,
        n_feet=int(feet.shape[0]),
        why=why,
    )


def level_groups(
    recordings: Sequence[tuple[Recording, Sequence[int] | None]], rule: str | None = None
) -> tuple[list[str], dict[str, GroupLevel], list[Level | None]]:
    """Level every recording by its camera group.

    Args:
        recordings: (recording, actor bodies or None for all) pairs.
        rule: Camera group rule (:func:`camera_key`).

    Returns:
        (camera key of each recording, key -> the group's level, each recording's own estimate
        by the same method on its samples alone, None where it has no spine).
    """
    keys = [camera_key(r, rule) for r, _ in recordings]
    evidence = [level_evidence(r, b) for r, b in recordings]
    groups: dict[str, GroupLevel] = {}
    for key in dict.fromkeys(keys):
        members = [e for k, e in zip(keys, evidence, strict=True) if k == key]
        try:
            groups[key] = estimate_group_up(key, members)
        except InvalidParameterError:
            continue
    alone: list[Level | None] = []
    for k, e in zip(keys, evidence, strict=True):
        try:
            alone.append(estimate_group_up(k, [e]).level)
        except InvalidParameterError:
            alone.append(None)
    return keys, groups, alone
