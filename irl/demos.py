"""Two-person demonstrations from a recording: actors, roles, end-effector tracks and goal.

Actor selection follows the standard NTU denoising (Microsoft SGN / CTR-GCN
``get_raw_denoised_data.py``), applied in order:

1. drop bodies present in at most 11 frames (spurious short detections);
2. a frame of a body is *noisy* when its joints' x-spread exceeds 0.8 times their y-spread
   (people are taller than wide; furniture is not); drop a body when at least 69.754 % of its
   frames are noisy;
3. rank the remaining bodies by motion energy and keep the top two.

A rule never leaves fewer than two candidates: when it would, the bodies it rejected are
ranked (longest, least noisy) and the best are kept back, with a warning. The CTR-GCN merging
of bodies that do not overlap in time (a person whose bodyID changed) is not done: a demo is
one body per role.

Roles: r, the demonstrator whose behaviour is learned, is the actor whose end effector moves
more (larger total variance of its positions over the demo frames); h is the other.

Untracked joints (state 0 or all-zero coordinates) and frames missing a body are dropped,
never interpolated: the demo keeps only frames where both end effectors are valid.
"""

from __future__ import annotations

import dataclasses
import logging
import warnings

import numpy as np
import numpy.typing as npt

from irl.errors import DemonstrationError, InvalidParameterError
from irl.recording import Recording, joint_index

__all__ = [
    "MIN_BODY_FRAMES",
    "NOISY_SPREAD_RATIO",
    "NOISY_FRAME_FRACTION",
    "ActorSelection",
    "TwoPersonDemo",
    "feature_trajectory",
    "motion_energy",
    "select_actors",
    "two_person_demo",
]

_log = logging.getLogger(__name__)

#: Bodies present in at most this many frames are spurious (CTR-GCN ``noise_len_thres``).
MIN_BODY_FRAMES = 11
#: A frame is noisy when x-spread > this times y-spread (CTR-GCN ``noise_spr_thres1``).
NOISY_SPREAD_RATIO = 0.8
#: A body is dropped when at least this fraction of its frames is noisy (``noise_spr_thres2``).
NOISY_FRAME_FRACTION = 0.69754


def _label(rec: Recording) -> str:
    if rec.path is not None:
        return str(rec.path)
    if rec.name is not None:
        return str(rec.name)
    return "<recording>"


def _valid_joints(rec: Recording) -> np.ndarray:
    """(F, B, 25) bool: joint present, finite, tracked or inferred, not all zero."""
    xyz = rec.xyz
    return (
        rec.present[:, :, None]
        & np.all(np.isfinite(xyz), axis=-1)
        & np.any(xyz != 0.0, axis=-1)
        & (rec.tracking >= 1)
    )


def _masked(rec: Recording, valid: np.ndarray) -> np.ndarray:
    return np.where(valid[..., None], rec.xyz, np.nan)  # (F, B, 25, 3)


def motion_energy(recording: Recording, frames: np.ndarray | None = None) -> np.ndarray:
    """(B,) [m^2] motion energy: summed temporal variance of every valid joint coordinate.

    Unlike CTR-GCN's pooled variance over all joints, the spread of a body's own joints does
    not count, so a large static object scores low. Joints with fewer than two valid frames
    contribute 0.

    Args:
        recording: The recording.
        frames: (F,) bool mask of the frames to use per body, shape (F, B); all when None.
    """
    valid = _valid_joints(recording)
    if frames is not None:
        valid = valid & frames[:, :, None]
    pts = _masked(recording, valid)
    counts = valid.sum(axis=0)  # (B, 25)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns
        var = np.nanvar(pts, axis=0)  # (B, 25, 3)
    var = np.where((counts >= 2)[..., None], var, 0.0)
    return var.sum(axis=(1, 2))


def _noisy_frames(recording: Recording) -> np.ndarray:
    """(F, B) bool: present frames whose x-spread exceeds 0.8 times the y-spread."""
    valid = _valid_joints(recording)
    pts = _masked(recording, valid)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        spread = np.nanmax(pts, axis=2) - np.nanmin(pts, axis=2)  # (F, B, 3)
    noisy = spread[..., 0] > NOISY_SPREAD_RATIO * spread[..., 1]
    return noisy & valid.any(axis=2)


@dataclasses.dataclass(frozen=True)
class ActorSelection:
    """Which bodies of a recording are the two actors, and why the others were dropped.

    Attributes:
        actors: (2,) body indices ranked by motion energy (most first).
        motion: (B,) [m^2] motion energy of each body over its non-noisy frames.
        dropped: Body index -> reason, for the bodies that were not selected.
    """

    actors: tuple[int, int]
    motion: np.ndarray
    dropped: dict[int, str]


def select_actors(recording: Recording) -> ActorSelection:
    """Choose the two actors with the standard NTU denoising rules (see the module docstring).

    Raises:
        DemonstrationError: The recording has fewer than two bodies with any valid joint.
    """
    rec = recording
    valid_any = _valid_joints(rec).any(axis=2)  # (F, B)
    lengths = rec.present.sum(axis=0)
    usable = [b for b in range(rec.n_bodies) if valid_any[:, b].any()]
    if len(usable) < 2:
        raise DemonstrationError(
            f"{_label(rec)}: expected two people, found {len(usable)} body(ies) with tracked "
            f"joints (of {rec.n_bodies} in the file)"
        )
    dropped: dict[int, str] = {}

    def apply(cands: list[int], reject: dict[int, str], keep_key) -> list[int]:
        kept = [b for b in cands if b not in reject]
        if len(kept) < 2:
            back = sorted((b for b in cands if b in reject), key=keep_key)[: 2 - len(kept)]
            for b in back:
                _log.warning("%s: keeping body %d despite: %s", _label(rec), b, reject[b])
            kept = [b for b in cands if b not in reject or b in back]
        dropped.update({b: r for b, r in reject.items() if b not in kept})
        return kept

    # 1. length
    reject = {
        b: f"present in only {lengths[b]} frames (<= {MIN_BODY_FRAMES})"
        for b in usable
        if lengths[b] <= MIN_BODY_FRAMES
    }
    cands = apply(usable, reject, lambda b: -lengths[b])
    # 2. spread
    noisy = _noisy_frames(rec)
    n_valid = np.maximum(valid_any.sum(axis=0), 1)
    ratio = noisy.sum(axis=0) / n_valid
    reject = {
        b: f"{100 * ratio[b]:.1f} % of its frames are wider than tall (>= {100 * NOISY_FRAME_FRACTION:.3f} %)"
        for b in cands
        if ratio[b] >= NOISY_FRAME_FRACTION
    }
    cands = apply(cands, reject, lambda b: ratio[b])
    # 3. motion over the non-noisy frames
    motion = motion_energy(rec, valid_any & ~noisy)
    ranked = sorted(cands, key=lambda b: -motion[b])
    for b in ranked[2:]:
        dropped[b] = f"motion energy {motion[b]:.4g} m^2 below the two actors'"
    return ActorSelection(actors=(ranked[0], ranked[1]), motion=motion, dropped=dropped)


@dataclasses.dataclass(frozen=True)
class TwoPersonDemo:
    """One two-person demonstration: the demonstrator r's and partner h's end-effector tracks.

    Attributes:
        recording: The source recording.
        robot_body: Index of the demonstrator r in ``recording`` bodies.
        human_body: Index of the partner h.
        ee_joint: 0-based joint index of the end effector (11 = HandRight).
        frames: (T,) int frame indices where both end effectors are valid.
        r_hand: (T, 3) [m] r's end effector, camera frame.
        h_hand: (T, 3) [m] h's end effector.
        goal: (3,) [m] goal g (default: r's end effector in the last valid frame).
    """

    recording: Recording
    robot_body: int
    human_body: int
    ee_joint: int
    frames: np.ndarray
    r_hand: np.ndarray
    h_hand: np.ndarray
    goal: np.ndarray

    def __post_init__(self) -> None:
        t = self.frames.shape[0]
        if self.r_hand.shape != (t, 3) or self.h_hand.shape != (t, 3) or self.goal.shape != (3,):
            raise InvalidParameterError(
                f"TwoPersonDemo arrays must be r_hand/h_hand ({t}, 3) and goal (3,), got "
                f"{self.r_hand.shape}, {self.h_hand.shape}, {self.goal.shape}"
            )


def two_person_demo(
    recording: Recording,
    *,
    ee_joint: str | int = "HandRight",
    robot: int | None = None,
    goal: npt.ArrayLike | None = None,
) -> TwoPersonDemo:
    """Build the demonstration of a two-person recording.

    Args:
        recording: The recording (any number of bodies; the actors are chosen by
            :func:`select_actors`).
        ee_joint: End-effector joint, by Kinect name (case-insensitive) or 0-based index.
        robot: Body index of the demonstrator r, overriding the motion-based choice; h is then
            the highest-ranked other actor.
        goal: (3,) [m] goal position; r's end effector in the last valid frame when None.

    Returns:
        The demo, with only the frames where both end effectors are valid.

    Raises:
        InvalidParameterError: Unknown joint, ``robot`` out of range or a malformed goal.
        DemonstrationError: Fewer than two usable bodies or fewer than two frames where both
            end effectors are valid; the message names the file.
    """
    rec = recording
    joint = joint_index(ee_joint)
    if robot is not None and not 0 <= int(robot) < rec.n_bodies:
        raise InvalidParameterError(
            f"robot body {robot} is out of range for {_label(rec)}, which has bodies "
            f"0..{rec.n_bodies - 1}"
        )
    sel = select_actors(rec)
    if robot is None:
        a, b = sel.actors
    else:
        a = int(robot)
        others = [x for x in sel.actors if x != a]
        if not others:  # pragma: no cover - actors are distinct
            raise DemonstrationError(f"{_label(rec)}: no partner for robot body {a}")
        b = others[0]
    valid = rec.valid_joint(joint, min_tracking=1)
    frames = np.flatnonzero(valid[:, a] & valid[:, b])
    if frames.size < 2:
        raise DemonstrationError(
            f"{_label(rec)}: expected at least 2 frames where both bodies' end effector "
            f"{joint} is tracked, found {frames.size}"
        )
    hand_a = rec.xyz[frames, a, joint]  # (T, 3) [m]
    hand_b = rec.xyz[frames, b, joint]
    if robot is None:
        var_a = np.var(hand_a, axis=0).sum()
        var_b = np.var(hand_b, axis=0).sum()
        if var_b > var_a:  # the demonstrator is the one whose end effector moves more
            a, b, hand_a, hand_b = b, a, hand_b, hand_a
    if goal is None:
        g = hand_a[-1].copy()
    else:
        g = np.asarray(goal, dtype=np.float64)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise InvalidParameterError(f"goal must be a finite (3,) position [m], got {goal!r}")
    return TwoPersonDemo(
        recording=rec,
        robot_body=int(a),
        human_body=int(b),
        ee_joint=joint,
        frames=frames,
        r_hand=hand_a,
        h_hand=hand_b,
        goal=g,
    )


def feature_trajectory(
    r_hand: npt.ArrayLike, h_hand: npt.ArrayLike, goal: npt.ArrayLike
) -> np.ndarray:
    """(T, 2) [m] continuous features of a demo: phi0 = ||r - g||, phi1 = ||r - h||.

    Args:
        r_hand: (T, 3) [m] demonstrator end effector.
        h_hand: (T, 3) [m] partner end effector.
        goal: (3,) [m] goal.

    Raises:
        InvalidParameterError: Shapes do not match or values are not finite.
    """
    r = np.asarray(r_hand, dtype=np.float64)
    h = np.asarray(h_hand, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != 3 or h.shape != r.shape or g.shape != (3,):
        raise InvalidParameterError(
            f"expected r_hand (T, 3), h_hand (T, 3), goal (3,); got {r.shape}, {h.shape}, {g.shape}"
        )
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(h)) and np.all(np.isfinite(g))):
        raise InvalidParameterError("r_hand, h_hand and goal must be finite")
    return np.stack([np.linalg.norm(r - g, axis=1), np.linalg.norm(r - h, axis=1)], axis=1)
