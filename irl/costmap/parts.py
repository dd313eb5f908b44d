"""Body parts of the partner h: costmaps beyond the right hand.

The paper learns one sphere on h's right hand, with phi1 = ||s^r - s^h|| between the two right
hands. With several parts, phi1 of part p is the distance from r's end effector to h's joint p
(phi0, the distance to r's goal, is unchanged), and each (task, part) gets its own ME-IRL fit and
radius (:func:`learn_parts`). Parts are Kinect joints, named as in
:data:`irl.data.recording.JOINT_NAMES` in any case or in snake case (``hand_right``, ``head``,
``spine_mid``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from concurrent.futures import Executor

import numpy as np

from irl.costmap.identify import Identification, identify_part
from irl.costmap.learn import LearnConfig, TaskRadius, learn_radius
from irl.data.demos import TwoPersonDemo, feature_trajectory
from irl.data.recording import JOINT_NAMES, joint_index
from irl.errors import DemonstrationError, InvalidParameterError

__all__ = [
    "DEFAULT_PARTS",
    "identify_parts",
    "learn_parts",
    "parse_parts",
    "part_features",
]

#: The paper's costmap: h's right hand only.
DEFAULT_PARTS: tuple[str, ...] = ("HandRight",)


def parse_parts(parts: str | Iterable[str | int]) -> tuple[str, ...]:
    """Kinect names of a comma-separated (or iterable) list of parts, in order.

    Raises:
        InvalidParameterError: Empty list, unknown or repeated part.
    """
    items = parts.split(",") if isinstance(parts, str) else list(parts)
    names = [JOINT_NAMES[joint_index(p)] for p in items if str(p).strip()]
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
    j = joint_index(part)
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
        jobs: Worker processes for the bootstrap refits, as for :func:`irl.costmap.learn.learn_radius`.
        executor: Where the bootstrap refits run instead, as for :func:`irl.costmap.learn.learn_radius`.

    Returns:
        (Kinect part name -> learned radius, [(file, reason)] of demos left out of a part).

    Raises:
        DemonstrationError, NoBoundaryError: As :func:`irl.costmap.learn.learn_radius`, for any part.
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


def identify_parts(
    demos: Sequence[TwoPersonDemo], parts: Sequence[str | int], learned: dict[str, TaskRadius]
) -> dict[str, Identification]:
    """Whether each part's radius is a kept distance (:mod:`irl.costmap.identify`).

    Args:
        demos: The task's demonstrations.
        parts: The parts asked for.
        learned: The parts whose reward showed a boundary (a radius was learned).
    """
    out: dict[str, Identification] = {}
    for part in parse_parts(parts):
        j = joint_index(part)
        rows = []
        for d in demos:
            rec = d.recording
            ok = rec.valid_joint(j, min_tracking=1)[d.frames, d.human_body]
            if ok.sum() < 2:
                continue
            h = rec.xyz[d.frames[ok], d.human_body, j]
            goal_part = d.h_hand[-1]  # h's end effector: the joint the goal is placed next to
            rows.append((d.r_hand[ok], h, d.goal, goal_part))
        is_goal_part = bool(demos) and all(j == d.ee_joint for d in demos)
        t = learned.get(part)
        out[part] = identify_part(
            rows,
            goal_part=is_goal_part,
            has_boundary=t is not None,
            n_below=0 if t is None else t.estimate.n_below,
        )
    return out
