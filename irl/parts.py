"""Body parts of the partner h: costmaps beyond the right hand.

The paper learns one sphere on h's right hand, with phi1 = ||s^r - s^h|| between the two right
hands. With several parts, phi1 of part p is the distance from r's end effector to h's joint p
(phi0, the distance to r's goal, is unchanged), and each (task, part) gets its own ME-IRL fit and
radius (:func:`learn_parts`). Parts are Kinect joints, named as in
:data:`irl.recording.JOINT_NAMES` in any case or in snake case (``hand_right``, ``head``,
``spine_mid``).

:func:`keep_away` is the synthetic demonstrator's rule for several parts (used by
:func:`irl.synth.synth_recording` with ``keep_m``): its hand never comes closer to a kept part
than that part's distance.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import Executor

import numpy as np

from irl.demos import TwoPersonDemo, feature_trajectory
from irl.errors import DemonstrationError, InvalidParameterError, MjcostError
from irl.learn import LearnConfig, TaskRadius, learn_radius
from irl.recording import JOINT_NAMES, joint_index

__all__ = [
    "DEFAULT_PARTS",
    "keep_away",
    "learn_parts",
    "parse_parts",
    "part_features",
    "part_index",
]

#: The paper's costmap: h's right hand only.
DEFAULT_PARTS: tuple[str, ...] = ("HandRight",)

_KEEP_ROUNDS = 20  # alternating projections out of the kept spheres


def part_index(part: str | int) -> int:
    """0-based Kinect joint index of a body part: ``"HandRight"``, ``"hand_right"``, ``11``.

    Raises:
        InvalidParameterError: Unknown part; the message lists the valid names.
    """
    if isinstance(part, str):
        part = part.strip().replace("_", "").replace("-", "")
    try:
        return joint_index(part)
    except MjcostError as exc:
        snake = ", ".join(
            "".join("_" + c.lower() if c.isupper() else c for c in n).lstrip("_")
            for n in JOINT_NAMES
        )
        raise InvalidParameterError(f"unknown body part {part!r}; valid choices: {snake}") from exc


def parse_parts(parts: str | Iterable[str | int]) -> tuple[str, ...]:
    """Kinect names of a comma-separated (or iterable) list of parts, in order.

    Raises:
        InvalidParameterError: Empty list, unknown or repeated part.
    """
    items = parts.split(",") if isinstance(parts, str) else list(parts)
    names = [JOINT_NAMES[part_index(p)] for p in items if str(p).strip()]
    if not names:
        raise InvalidParameterError("--parts needs at least one body part, e.g. hand_right,head")
    seen = set()
    for n in names:
        if n in seen:
            raise InvalidParameterError(f"body part {n} is listed twice in {parts!r}")
        seen.add(n)
    return tuple(names)


def part_features(demo: TwoPersonDemo, part: str | int) -> np.ndarray:
    """(T', 2) [m] features of a demo for one part of h: phi0 = ||r - g||, phi1 = ||r - h_part||.

    The frames are the demo's frames where h's joint is tracked too (never interpolated); when
    h's joint is not tracked on the demo's last frame, the goal is r's end effector on the last
    frame where it is, so every demonstration still ends at its goal.

    Raises:
        DemonstrationError: Fewer than two frames with the joint tracked.
    """
    j = part_index(part)
    rec = demo.recording
    ok = rec.valid_joint(j, min_tracking=1)[demo.frames, demo.human_body]  # (T,)
    if ok.sum() < 2:
        raise DemonstrationError(
            f"{rec.path or '<memory>'}: h's {JOINT_NAMES[j]} is tracked on {int(ok.sum())} of "
            f"the demonstration's frames; at least 2 are needed"
        )
    r = demo.r_hand[ok]
    h = rec.xyz[demo.frames[ok], demo.human_body, j]
    goal = demo.goal if ok[-1] else r[-1]
    return feature_trajectory(r, h, goal)


def learn_parts(
    demos: Sequence[TwoPersonDemo],
    parts: Sequence[str | int],
    config: LearnConfig,
    rng: np.random.Generator,
    *,
    jobs: int = 1,
    executor: Executor | None = None,
) -> tuple[dict[str, TaskRadius], list[tuple[str, str]]]:
    """One radius per body part of one task's demonstrations.

    Args:
        demos: The task's demonstrations.
        parts: Body parts of h (:func:`part_index` names), in order.
        config: Learning parameters (shared by every part).
        rng: Source of the bootstrap resampling (parts use it in order).
        jobs, executor: Where the bootstrap refits run, as for :func:`irl.learn.learn_radius`.

    Returns:
        (Kinect part name -> learned radius, [(file, reason)] of demos left out of a part).

    Raises:
        DemonstrationError, NoBoundaryError: As :func:`irl.learn.learn_radius`, for any part.
    """
    out: dict[str, TaskRadius] = {}
    skipped: list[tuple[str, str]] = []
    for part in parse_parts(parts):
        feats = []
        for d in demos:
            try:
                feats.append(part_features(d, part))
            except DemonstrationError as exc:
                skipped.append((str(d.recording.path or "<memory>"), f"part {part}: {exc}"))
        out[part] = learn_radius(feats, config, rng, jobs=jobs, executor=executor)
    return out, skipped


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
        spheres.append((np.asarray(h_joints[:, part_index(part)], dtype=float), float(r)))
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
