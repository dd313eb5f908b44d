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
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from irl.actions import TWO_PERSON_ACTIONS, action_name, is_two_person
from irl.demos import TwoPersonDemo, feature_trajectory, two_person_demo
from irl.errors import InvalidParameterError, IrlError
from irl.executors import fan_out, open_executor, task_seed
from irl.io import atomic_write_json
from irl.learn import LearnConfig, TaskRadius, learn_radius
from irl.ntu import SkippedFile, load_corpus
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
) -> LearnedCorpus:
    """Learn one radius per task from a directory (or list) of NTU recordings.

    Args:
        data: Directory searched recursively for ``*.skeleton``, or files.
        actions: NTU action ids to learn; default every two-person action found.
        config: Learning parameters (default :class:`LearnConfig`).
        rng: Source of the bootstrap resampling: one seed is drawn from it and each task's
            stream derived from that seed and its action id (:func:`irl.executors.task_seed`),
            so the result does not depend on the executor or the order tasks finish.
        ee_joint: End-effector joint.
        jobs: Worker processes for parsing and learning (ignored when ``executor`` is given).
        strict: Fail on the first bad file or recording instead of skipping it.
        cache_dir: Parsed-recording cache (None: default, False: off).
        progress: Show progress bars.
        executor: Where files are parsed and tasks learned (:mod:`irl.executors`); default:
            one made from ``jobs``.

    Raises:
        InvalidParameterError: No recording of the requested actions was found.
    """
    config = LearnConfig() if config is None else config
    wanted = None if actions is None else sorted({int(a) for a in actions})
    if wanted is not None:
        for a in wanted:
            if not 1 <= a <= 120:
                raise InvalidParameterError(f"NTU action ids run from 1 to 120, got {a}")
    with contextlib.ExitStack() as stack:
        if executor is None:
            executor = stack.enter_context(open_executor(jobs=jobs))
        return _learn_corpus(
            data, wanted, config, rng, ee_joint, strict, cache_dir, progress, executor
        )


def _learn_task(job: tuple[list[np.ndarray], LearnConfig, np.random.SeedSequence]) -> TaskRadius:
    """Learn one task (the worker function of :func:`learn_corpus`)."""
    feats, config, seed = job
    return learn_radius(feats, config, np.random.default_rng(seed))


def _learn_corpus(
    data: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    wanted: list[int] | None,
    config: LearnConfig,
    rng: np.random.Generator,
    ee_joint: str | int,
    strict: bool,
    cache_dir: str | os.PathLike[str] | None | bool,
    progress: bool,
    executor: Executor,
) -> LearnedCorpus:
    loaded = load_corpus(
        data,
        actions=wanted,
        strict=strict,
        cache_dir=cache_dir,
        progress=progress,
        executor=executor,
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
    root = int(rng.integers(0, 2**63))
    keys: list[str] = []
    jobs_: list[tuple[list[np.ndarray], LearnConfig, np.random.SeedSequence]] = []
    demos_of: dict[str, list[TwoPersonDemo]] = {}
    for action in sorted(by_action):
        key = task_key(action)
        demos, bad = demonstrations(by_action[action], ee_joint=ee_joint, strict=strict)
        skipped.extend(bad)
        if not demos:
            continue
        feats = [feature_trajectory(d.r_hand, d.h_hand, d.goal) for d in demos]
        keys.append(key)
        demos_of[key] = demos
        jobs_.append((feats, config, task_seed(root, action)))
    tasks: dict[str, TaskRadius] = {}
    demos_by_task: dict[str, list[TwoPersonDemo]] = {}
    for key, outcome in zip(keys, fan_out(executor, _learn_task, jobs_), strict=True):
        if not outcome.ok or outcome.value is None:
            if strict and outcome.exception is not None:
                raise outcome.exception
            reason = outcome.error
            if isinstance(outcome.exception, IrlError):
                reason = str(outcome.exception)
            skipped.append(SkippedFile(Path(key), f"task {key} not learned: {reason}"))
            continue
        tasks[key] = outcome.value
        demos_by_task[key] = demos_of[key]
    return LearnedCorpus(tasks=tasks, demos=demos_by_task, skipped=skipped, config=config)


def radii_document(result: LearnedCorpus) -> dict[str, object]:
    """The radii.json document: version, one entry per task, the skipped files."""
    tasks = {}
    for key, t in result.tasks.items():
        action = int(key[1:])
        entry = {"name": action_name(action), "action": action}
        entry.update(t.summary())
        tasks[key] = entry
    return {
        "version": RADII_VERSION,
        "tasks": tasks,
        "skipped": [{"file": str(s.file), "reason": s.reason} for s in result.skipped],
    }


def write_radii(path: str | os.PathLike[str], result: LearnedCorpus) -> Path:
    """Write radii.json atomically."""
    return atomic_write_json(path, radii_document(result))
