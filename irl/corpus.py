"""From a corpus of two-person recordings to one learned costmap radius per task.

Recordings are grouped by NTU action id (file names ``SsssCcccPpppRrrrAaaa``); each recording
becomes a demonstration (actors, roles, end-effector tracks, goal: :mod:`irl.demos`), each
demonstration a feature trajectory, and each task's trajectories a radius with a bootstrap
interval (:func:`irl.learn.learn_radius`). Files that cannot be parsed, and recordings that do
not make a demonstration, are skipped and reported (or, with ``strict``, raise).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from collections.abc import Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path

import numpy as np

from irl.actions import TWO_PERSON_ACTIONS, action_name, is_two_person
from irl.demos import TwoPersonDemo, feature_trajectory, two_person_demo
from irl.errors import InvalidParameterError, IrlError
from irl.formats import DataFormat, load_recordings
from irl.io import atomic_write_json
from irl.learn import LearnConfig, TaskRadius, learn_radius
from irl.ntu import SkippedFile
from irl.recording import Recording

__all__ = [
    "RADII_VERSION",
    "task_key",
    "LearnedCorpus",
    "demonstrations",
    "learn_corpus",
    "radii_document",
    "write_radii",
]

#: Version of the radii.json layout.
RADII_VERSION = 1


def task_key(action: int) -> str:
    """``107 -> "A107"``, the key of a task in radii.json."""
    return f"A{int(action):03d}"


@dataclasses.dataclass(frozen=True, eq=False)
class LearnedCorpus:
    """Radii learned from a corpus.

    Attributes:
        tasks: Task key (e.g. ``"A107"``) -> learned radius.
        demos: Task key -> the demonstrations used.
        skipped: Files or recordings left out, with the reason.
        config: Learning parameters.
    """

    tasks: dict[str, TaskRadius]
    demos: dict[str, list[TwoPersonDemo]]
    skipped: list[SkippedFile]
    config: LearnConfig


def demonstrations(
    recordings: Sequence[Recording],
    *,
    ee_joint: str | int = "HandRight",
    strict: bool = False,
) -> tuple[list[TwoPersonDemo], list[SkippedFile]]:
    """Turn recordings into demonstrations, skipping (or raising on) unusable ones."""
    demos: list[TwoPersonDemo] = []
    skipped: list[SkippedFile] = []
    for rec in recordings:
        try:
            demos.append(two_person_demo(rec, ee_joint=ee_joint))
        except IrlError as exc:
            if strict:
                raise
            skipped.append(SkippedFile(rec.path if rec.path else Path("<memory>"), str(exc)))
    return demos, skipped


def learn_corpus(
    data: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    *,
    actions: Iterable[int] | None = None,
    config: LearnConfig | None = None,
    rng: np.random.Generator,
    ee_joint: str | int = "HandRight",
    jobs: int = 1,
    strict: bool = False,
    cache_dir: str | os.PathLike[str] | None | bool = None,
    progress: bool = True,
    executor: Executor | None = None,
    data_format: DataFormat | None = None,
) -> LearnedCorpus:
    """Learn one radius per task from a directory (or list) of NTU recordings.

    ``data_format`` reads C3D or BVH recordings instead (:mod:`irl.formats`); every recording
    is brought to its ``feature_rate`` (30 Hz by default) before its features are taken.

    Args:
        data: Directory searched recursively for ``*.skeleton``, or files.
        actions: NTU action ids to learn; default every two-person action found.
        config: Learning parameters (default :class:`LearnConfig`).
        rng: Source of the bootstrap resampling (tasks use it in sorted order).
        ee_joint: End-effector joint.
        jobs: Parser processes, and bootstrap processes when no ``executor`` is given (one
            :class:`~concurrent.futures.ProcessPoolExecutor` shared by all tasks).
        strict: Fail on the first bad file or recording instead of skipping it.
        cache_dir: Parsed-recording cache (None: default, False: off).
        progress: Show progress bars.
        executor: Runs the bootstrap refits of every task (any
            :class:`concurrent.futures.Executor`).

    Raises:
        InvalidParameterError: No recording of the requested actions was found.
    """
    config = LearnConfig() if config is None else config
    wanted = None if actions is None else sorted({int(a) for a in actions})
    if wanted is not None:
        for a in wanted:
            if not 1 <= a <= 120:
                raise InvalidParameterError(f"NTU action ids run from 1 to 120, got {a}")
    fmt = DataFormat() if data_format is None else data_format
    loaded = load_recordings(
        data,
        fmt,
        actions=wanted,
        strict=strict,
        jobs=jobs,
        cache_dir=cache_dir,
        progress=progress,
        rate=fmt.feature_rate,
    )
    by_action: dict[int, list[Recording]] = {}
    skipped = list(loaded.skipped)
    for rec in loaded.recordings:
        if rec.name is None:
            skipped.append(
                SkippedFile(rec.path or Path("<memory>"), "file name is not SsssCcccPpppRrrrAaaa")
            )
            continue
        if wanted is None and not is_two_person(rec.name.action):
            continue
        by_action.setdefault(rec.name.action, []).append(rec)
    if not by_action:
        what = (
            "two-person actions ("
            + ", ".join(task_key(a) for a in sorted(TWO_PERSON_ACTIONS))
            + ")"
            if wanted is None
            else ", ".join(task_key(a) for a in wanted)
        )
        raise InvalidParameterError(f"no usable recording of {what} found in {data}")
    tasks: dict[str, TaskRadius] = {}
    demos_by_task: dict[str, list[TwoPersonDemo]] = {}
    with contextlib.ExitStack() as stack:
        if executor is None and jobs > 1:
            executor = stack.enter_context(ProcessPoolExecutor(max_workers=jobs))
        for action in sorted(by_action):
            key = task_key(action)
            demos, bad = demonstrations(by_action[action], ee_joint=ee_joint, strict=strict)
            skipped.extend(bad)
            if not demos:
                reasons = "; ".join(f"{s.file.name}: {s.reason}" for s in bad[:3])
                more = f" (and {len(bad) - 3} more)" if len(bad) > 3 else ""
                skipped.append(
                    SkippedFile(
                        Path(key),
                        f"task {key} not learned: all {len(bad)} recordings were rejected: "
                        f"{reasons}{more}",
                    )
                )
                continue
            feats = [feature_trajectory(d.r_hand, d.h_hand, d.goal) for d in demos]
            try:
                tasks[key] = learn_radius(feats, config, rng, jobs=jobs, executor=executor)
            except IrlError as exc:
                if strict:
                    raise
                skipped.append(SkippedFile(Path(key), f"task {key} not learned: {exc}"))
                continue
            demos_by_task[key] = demos
    return LearnedCorpus(tasks=tasks, demos=demos_by_task, skipped=skipped, config=config)


def radii_document(result: LearnedCorpus) -> dict[str, object]:
    """The radii.json document: version, one entry per task, the skipped files."""
    tasks = {}
    for key, t in result.tasks.items():
        action = int(key[1:])
        entry = {"name": action_name(action), "action": action}
        entry.update(t.summary())
        entry["actors"] = [_actors(d) for d in result.demos.get(key, [])]
        tasks[key] = entry
    return {
        "version": RADII_VERSION,
        "tasks": tasks,
        "skipped": [{"file": str(s.file), "reason": s.reason} for s in result.skipped],
    }


def _actors(demo: TwoPersonDemo) -> dict[str, object]:
    """Which bodies a demonstration uses and why (for radii.json)."""
    rec = demo.recording
    sel = demo.selection
    out: dict[str, object] = {
        "file": str(rec.path) if rec.path is not None else str(rec.name),
        "robot_body": demo.robot_body,
        "human_body": demo.human_body,
    }
    if sel is not None:
        out["why"] = sel.reasons.get(demo.robot_body, "")
        out["dropped"] = {str(b): r for b, r in sorted(sel.dropped.items())}
    if demo.level is not None:
        out["tilt_deg"] = round(demo.level.tilt_deg, 2)
    return out


def write_radii(path: str | os.PathLike[str], result: LearnedCorpus) -> Path:
    """Write radii.json atomically."""
    return atomic_write_json(path, radii_document(result))
