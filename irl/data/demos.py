"""Two-person demonstrations from a recording: actors, roles, end-effector tracks and goal.

Actor selection uses what a person looking at the clip would, in this order:

1. **plausibility**: a body whose joints (the median joint displacement between consecutive
   valid frames) move faster than :data:`MAX_BODY_SPEED` m/s in more than
   max(1, :data:`MAX_FAST_SHARE` of) its frame transitions is noise (a detection that jumps
   metres between frames), not a person;
2. **body shape**: a frame is *noisy* when its joints' x-spread exceeds 0.8 times their y-spread
   (people are taller than wide; furniture is not); a body with at least 69.754 % noisy frames
   is dropped (the CTR-GCN rule), first in camera space, then again in the frame levelled by
   the person-shaped bodies (:mod:`irl.data.level`);
3. **coverage**: of every pair of the remaining bodies, only those present together in at least
   :data:`COVERAGE_SHARE` of the best pair's common frames compete (a figure seen in a fifth
   of the clip is not the partner);
4. **proximity**: of those, the pairs whose closest approach (10th percentile over the common
   frames of the smallest joint-to-joint distance) is within :data:`PROXIMITY_TIE_M` of the
   closest pair's;
5. **motion energy** breaks the remaining ties (the most moving pair).

A recording with fewer than two bodies left after 1-2 is rejected (:class:`DemonstrationError`
naming every body and why). Each choice is recorded in :class:`ActorSelection` (``reasons``).
The CTR-GCN merging of bodies that do not overlap in time (a person whose bodyID changed) is not
done: a demo is one body per role.

Roles: r, the demonstrator whose behaviour is learned, is the actor whose end effector moves
more (larger total variance of its positions over the demo frames); h is the other.

The shape rule runs in the levelled frame (:mod:`irl.data.level`, up from the plausible bodies' feet
or spines); each demo records its actors' up direction (``level``) for the replay, while its
tracks stay in camera space (distances, and so the IRL features, do not depend on it).

Untracked joints (state 0 or all-zero coordinates) and frames missing a body are dropped,
never interpolated: the demo keeps only frames where both end effectors are valid.

Before all of this, implausible *samples* (a joint that jumps away from its own running median
faster than 4 m/s: Kinect foot glitches, torso samples swapped between hugging bodies) are
marked untracked (:mod:`irl.data.plausibility`), so a glitching joint costs its samples, not the
person. A demonstration is rejected only when fewer than :data:`MIN_KEPT_SHARE` of its actors'
common frames keep both end effectors; ``TwoPersonDemo.cleaning`` says what was dropped.
"""

from __future__ import annotations

import dataclasses
import logging
import warnings

import numpy as np
import numpy.typing as npt

from irl.data.level import Level, estimate_up, level_points
from irl.data.plausibility import MIN_KEPT_SHARE, clean_recording
from irl.data.recording import Recording, joint_index
from irl.errors import DemonstrationError, InvalidParameterError

__all__ = [
    "COVERAGE_SHARE",
    "DEFAULT_EE_JOINT",
    "MAX_BODY_SPEED",
    "MAX_FAST_SHARE",
    "PROXIMITY_TIE_M",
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

#: The end effector of both people: the right hand, as in the paper.
DEFAULT_EE_JOINT = "HandRight"

_log = logging.getLogger(__name__)

#: CTR-GCN's length rule (bodies in at most this many frames are spurious); kept for reference,
#: selection uses coverage (:data:`COVERAGE_SHARE`) instead of a fixed length.
MIN_BODY_FRAMES = 11
#: [m/s] fastest plausible motion of a whole body (median joint) between frames.
MAX_BODY_SPEED = 4.0
#: Share of a body's frame transitions allowed above :data:`MAX_BODY_SPEED` (at least one).
MAX_FAST_SHARE = 0.01
#: Pairs present together in fewer than this share of the best pair's common frames lose.
COVERAGE_SHARE = 0.8
#: [m] pairs whose closest approach is within this of the closest pair's tie on proximity.
PROXIMITY_TIE_M = 0.05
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


def _noisy_frames(recording: Recording, rotation: np.ndarray | None = None) -> np.ndarray:
    """(F, B) bool: present frames whose x-spread exceeds 0.8 times the y-spread (levelled)."""
    valid = _valid_joints(recording)
    pts = _masked(recording, valid)
    if rotation is not None:
        pts = level_points(pts, rotation)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        spread = np.nanmax(pts, axis=2) - np.nanmin(pts, axis=2)  # (F, B, 3)
    noisy = spread[..., 0] > NOISY_SPREAD_RATIO * spread[..., 1]
    return noisy & valid.any(axis=2)


def _fast_transitions(recording: Recording, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(B,) number of frame transitions faster than MAX_BODY_SPEED, (B,) transitions."""
    rec = recording
    fast = np.zeros(rec.n_bodies, dtype=np.int64)
    total = np.zeros(rec.n_bodies, dtype=np.int64)
    for b in range(rec.n_bodies):
        frames = np.flatnonzero(valid[:, b].any(axis=1))
        if frames.size < 2:
            continue
        pts = np.where(valid[frames, b][..., None], rec.xyz[frames, b], np.nan)  # (n, 25, 3)
        step = np.linalg.norm(np.diff(pts, axis=0), axis=-1)  # (n-1, 25) [m]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            med = np.nanmedian(step, axis=1)
        dt = np.diff(frames) / rec.fps
        ok = np.isfinite(med)
        speed = med[ok] / dt[ok]
        fast[b] = int(np.sum(speed > MAX_BODY_SPEED))
        total[b] = int(ok.sum())
    return fast, total


def _closest_approach(rec: Recording, valid: np.ndarray, a: int, b: int, common) -> float:
    """[m] 10th percentile over common frames of the smallest joint-joint distance of a, b."""
    pa = np.where(valid[common, a][..., None], rec.xyz[common, a], np.nan)  # (n, 25, 3)
    pb = np.where(valid[common, b][..., None], rec.xyz[common, b], np.nan)
    d = np.linalg.norm(pa[:, :, None] - pb[:, None], axis=-1)  # (n, 25, 25)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        per_frame = np.nanmin(d.reshape(d.shape[0], -1), axis=1)
    per_frame = per_frame[np.isfinite(per_frame)]
    return float(np.quantile(per_frame, 0.1)) if per_frame.size else float("inf")


@dataclasses.dataclass(frozen=True)
class ActorSelection:
    """Which bodies of a recording are the two actors, and why.

    Attributes:
        actors: (2,) body indices of the chosen pair (the more moving first).
        motion: (B,) [m^2] motion energy of each body over its non-noisy frames.
        dropped: Body index -> reason, for the bodies that were not selected.
        reasons: Body index -> why it was chosen, for the two actors.
        level: The up direction used for the shape rule (from all plausible bodies).
    """

    actors: tuple[int, int]
    motion: np.ndarray
    dropped: dict[int, str]
    reasons: dict[int, str] = dataclasses.field(default_factory=dict)
    level: Level | None = None


def select_actors(recording: Recording) -> ActorSelection:
    """Choose the two actors by plausibility, shape, coverage and proximity (module docstring).

    Raises:
        DemonstrationError: Fewer than two plausible person-shaped bodies; the message names
            the file and every body's reason.
    """
    rec = recording
    valid = _valid_joints(rec)  # (F, B, 25)
    valid_any = np.asarray(valid.any(axis=2))  # (F, B)
    usable = [b for b in range(rec.n_bodies) if valid_any[:, b].sum() >= 2]
    if len(usable) < 2:
        raise DemonstrationError(
            f"{_label(rec)}: expected two people, found {len(usable)} body(ies) with tracked "
            f"joints in two or more frames (of {rec.n_bodies} in the file)"
        )
    dropped: dict[int, str] = {}
    # 1. plausibility
    fast, total = _fast_transitions(rec, valid)
    cands = []
    for b in usable:
        allowed = max(1, int(MAX_FAST_SHARE * total[b]))
        if fast[b] > allowed:
            dropped[b] = (
                f"implausible: moves faster than {MAX_BODY_SPEED:g} m/s in {fast[b]} of "
                f"{total[b]} frame transitions (allowed {allowed})"
            )
        else:
            cands.append(b)
    # 2. shape: first in camera space, then again levelled by the person-shaped bodies
    noisy = _noisy_frames(rec)
    shaped = cands
    level = None
    for _pass in range(2):
        ratio = noisy.sum(axis=0) / np.maximum(valid_any.sum(axis=0), 1)
        for b in shaped:
            if ratio[b] >= NOISY_FRAME_FRACTION:
                dropped[b] = (
                    f"{100 * ratio[b]:.1f} % of its frames are wider than tall "
                    f"(>= {100 * NOISY_FRAME_FRACTION:.3f} %)"
                )
        shaped = [b for b in shaped if b not in dropped]
        if not shaped or _pass == 1:
            break
        try:
            level = estimate_up(rec, shaped)
        except DemonstrationError:
            break
        noisy = _noisy_frames(rec, level.rotation)
    motion = motion_energy(rec, valid_any & ~noisy)
    if len(shaped) < 2:
        why = "; ".join(f"body {b}: {dropped[b]}" for b in usable if b in dropped)
        raise DemonstrationError(
            f"{_label(rec)}: expected two people, found {len(shaped)} plausible person-shaped "
            f"body(ies) of {rec.n_bodies}: {why}"
        )
    # 3.-5. pairs: coverage, proximity, motion energy
    n_frames = max(int(rec.present.any(axis=1).sum()), 1)
    pairs = []
    for i, a in enumerate(shaped):
        for b in shaped[i + 1 :]:
            common = np.flatnonzero(valid_any[:, a] & valid_any[:, b])
            cov = common.size / n_frames
            near = _closest_approach(rec, valid, a, b, common) if common.size else float("inf")
            pairs.append((a, b, cov, near, float(motion[a] + motion[b])))
    best_cov = max(p[2] for p in pairs)
    covered = [p for p in pairs if p[2] >= COVERAGE_SHARE * best_cov and p[2] > 0]
    nearest = min(p[3] for p in covered)
    close = [p for p in covered if p[3] <= nearest + PROXIMITY_TIE_M]
    a, b, cov, near, _ = max(close, key=lambda p: p[4])
    if motion[b] > motion[a]:
        a, b = b, a
    for x, y, c, d, _ in pairs:
        for body in (x, y):
            if body in (a, b) or body in dropped:
                continue
            other = y if body == x else x
            if c < COVERAGE_SHARE * best_cov:
                dropped[body] = (
                    f"present with body {other} in only {100 * c:.0f} % of the frames "
                    f"(the actors: {100 * cov:.0f} %)"
                )
            elif d > nearest + PROXIMITY_TIE_M:
                dropped[body] = (
                    f"farther from the others (closest approach {d:.2f} m vs {near:.2f} m)"
                )
    for body in shaped:
        if body not in (a, b) and body not in dropped:
            dropped[body] = f"motion energy {motion[body]:.4g} m^2 below the two actors'"
    reason = (
        f"together in {100 * cov:.0f} % of the frames, closest approach {near:.2f} m, "
        f"{fast[a]}/{fast[b]} implausibly fast transitions"
    )
    reasons = {
        int(a): f"{reason}; motion energy {motion[a]:.4g} m^2",
        int(b): f"{reason}; motion energy {motion[b]:.4g} m^2",
    }
    return ActorSelection(
        actors=(int(a), int(b)), motion=motion, dropped=dropped, reasons=reasons, level=level
    )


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
        selection: Why these two bodies were chosen (and the others dropped).
        level: The up direction of the two actors (``level.rotation @ camera`` is upright);
            the tracks stay in camera space (distances do not change), consumers that place
            people in a world (replay, rendering) apply it.
        cleaning: What was dropped: implausible samples of the two actors and frames without
            both end effectors (:mod:`irl.data.plausibility`).
        level_report: When levelled by camera (:mod:`irl.data.levelling`): the camera group,
            its tilt, this recording's own and naive estimates and the spread between them.
    """

    recording: Recording
    robot_body: int
    human_body: int
    ee_joint: int
    frames: np.ndarray
    r_hand: np.ndarray
    h_hand: np.ndarray
    goal: np.ndarray
    selection: ActorSelection | None = None
    level: Level | None = None
    cleaning: str = ""
    level_report: dict[str, object] | None = None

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
    ee_joint: str | int = DEFAULT_EE_JOINT,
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
    raw = rec
    rec, cleaned = clean_recording(rec)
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
    common = int(np.sum(raw.present[:, a] & raw.present[:, b]))
    dropped = common - frames.size
    what = cleaned.describe([a, b])
    note = f"{what}; kept {frames.size} of {common} common frames ({dropped} without both end effectors)"
    if frames.size < 2:
        raise DemonstrationError(
            f"{_label(rec)}: expected at least 2 frames where both bodies' end effector "
            f"{joint} is tracked, found {frames.size}; {what}"
        )
    if frames.size < MIN_KEPT_SHARE * common:
        raise DemonstrationError(
            f"{_label(rec)}: too little remains: {frames.size} of the actors' {common} common "
            f"frames keep both end effectors (joint {joint}) plausible and tracked, need "
            f"{max(2, int(np.ceil(MIN_KEPT_SHARE * common)))}; {what}"
        )
    try:
        level: Level | None = estimate_up(rec, [a, b])
    except DemonstrationError:
        level = None
    hand_a = rec.xyz[frames, a, joint]  # (T, 3) [m], camera space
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
        selection=sel,
        level=level,
        cleaning=note,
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
