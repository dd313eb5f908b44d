"""From a corpus of two-person recordings to one learned costmap radius per task.

Recordings are grouped by NTU action id (file names ``SsssCcccPpppRrrrAaaa``); each recording
becomes a demonstration (actors, roles, end-effector tracks, goal: :mod:`irl.data.demos`), each
demonstration a feature trajectory, and each task's trajectories a radius with a bootstrap
interval (:func:`irl.costmap.learn.learn_radius`). Files that cannot be parsed, and recordings that do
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

from irl.costmap.identify import Identification
from irl.costmap.learn import LearnConfig, TaskRadius, learn_radius
from irl.costmap.profile import task_profile
from irl.data.actions import TWO_PERSON_ACTIONS, action_name, is_two_person
from irl.data.corpus import SkippedFile, load_recordings
from irl.data.demos import DEFAULT_EE_JOINT, TwoPersonDemo, feature_trajectory, two_person_demo
from irl.data.formats import DataFormat
from irl.data.levelling import GroupLevel, level_groups
from irl.data.recording import Recording
from irl.errors import InvalidParameterError, MjcostError
from irl.executors import open_executor, task_seed
from irl.io import atomic_write_json

__all__ = [
    "RADII_VERSION",
    "RADII_VERSION_PARTS",
    "task_key",
    "LearnedCorpus",
    "demonstrations",
    "learn_corpus",
    "camera_summary",
    "radii_document",
    "write_radii",
]

#: Version of the radii.json layout (1: one radius per task; readers accept both).
RADII_VERSION = 1
#: The layout with ``"parts"`` per task (written when body parts are learned).
RADII_VERSION_PARTS = 2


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
        parts: Task key -> body part (Kinect name) -> learned radius, when parts were asked
            for (:func:`irl.costmap.parts.learn_parts`); ``tasks`` then holds the first part's.
        identified: Task key -> part -> whether the demonstrations identify it
            (:mod:`irl.costmap.identify`).
        parts_all: Unidentified parts are costmaps too (``--parts-all``).
        cameras: Camera group -> its up direction (:mod:`irl.data.levelling`); every
            demonstration's ``level`` is its camera's.
    """

    tasks: dict[str, TaskRadius]
    demos: dict[str, list[TwoPersonDemo]]
    skipped: list[SkippedFile]
    config: LearnConfig
    parts: dict[str, dict[str, TaskRadius]] = dataclasses.field(default_factory=dict)
    identified: dict[str, dict[str, Identification]] = dataclasses.field(default_factory=dict)
    parts_all: bool = False
    cameras: dict[str, GroupLevel] = dataclasses.field(default_factory=dict)


def demonstrations(
    recordings: Sequence[Recording],
    *,
    ee_joint: str | int = DEFAULT_EE_JOINT,
    strict: bool = False,
) -> tuple[list[TwoPersonDemo], list[SkippedFile]]:
    """Turn recordings into demonstrations, skipping (or raising on) unusable ones."""
    demos: list[TwoPersonDemo] = []
    skipped: list[SkippedFile] = []
    for rec in recordings:
        try:
            demos.append(two_person_demo(rec, ee_joint=ee_joint))
        except MjcostError as exc:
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
    ee_joint: str | int = DEFAULT_EE_JOINT,
    jobs: int = 1,
    strict: bool = False,
    cache_dir: str | os.PathLike[str] | None | bool = None,
    progress: bool = True,
    executor: Executor | None = None,
    data_format: DataFormat | None = None,
    parts: Sequence[str | int] | None = None,
    parts_all: bool = False,
    camera_group: str | None = None,
) -> LearnedCorpus:
    """Learn one radius per task from a directory (or list) of NTU recordings.

    ``data_format`` reads C3D or BVH recordings instead (:mod:`irl.data.formats`); every recording
    is brought to its ``feature_rate`` (30 Hz by default) before its features are taken.

    Args:
        data: Directory searched recursively for ``*.skeleton``, or files.
        actions: NTU action ids to learn; default every two-person action found.
        config: Learning parameters (default :class:`LearnConfig`).
        rng: Source of the bootstrap resampling: one seed is drawn from it and each task's
            stream derived from that seed and its action id (:func:`irl.executors.task_seed`),
            so the result does not depend on the executor or the order tasks finish.
        ee_joint: End-effector joint.
        jobs: Worker processes for parsing and the bootstrap refits (ignored when
            ``executor`` is given).
        strict: Fail on the first bad file or recording instead of skipping it.
        cache_dir: Parsed-recording cache (None: default, False: off).
        progress: Show progress bars.
        executor: Where files are parsed and the bootstrap refits of every task run
            (:mod:`irl.executors`; any :class:`concurrent.futures.Executor`); default: one
            made from ``jobs``.
        data_format: Recording format and mapping (default NTU ``.skeleton``).
        parts: Body parts of h to learn one radius each for, with phi1 the distance from r's
            end effector to that joint (:mod:`irl.costmap.parts`); None: the right hand, as in the
            paper (radii.json version 1).
        parts_all: Make every learned part a costmap, also those the demonstrations do not
            identify (:mod:`irl.costmap.identify`; by default those are written with
            ``"costmap": false`` and the planner leaves them out).
        camera_group: Which recordings share a camera, levelled together
            (:func:`irl.data.levelling.camera_key`: ``"ntu"`` by default, ``"recording"``,
            ``"all"`` or a regular expression over the file path).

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
    with contextlib.ExitStack() as stack:
        if executor is None:
            executor = stack.enter_context(open_executor(jobs=jobs))
        return _learn_corpus(
            data,
            wanted,
            config,
            rng,
            ee_joint,
            strict,
            cache_dir,
            progress,
            executor,
            fmt,
            jobs,
            parts,
            parts_all,
            camera_group,
        )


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
    fmt: DataFormat,
    jobs: int,
    parts: Sequence[str | int] | None,
    parts_all: bool = False,
    camera_group: str | None = None,
) -> LearnedCorpus:
    loaded = load_recordings(
        data,
        fmt,
        actions=wanted,
        strict=strict,
        cache_dir=cache_dir,
        progress=progress,
        rate=fmt.feature_rate,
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
    # Tasks run one after the other here; the executor runs each task's bootstrap refits (many
    # more pieces than there are tasks). Each task's stream comes from one seed and its action
    # id, so results do not depend on the executor or on which tasks are in the corpus.
    root = int(rng.integers(0, 2**63))
    tasks: dict[str, TaskRadius] = {}
    by_part: dict[str, dict[str, TaskRadius]] = {}
    identified: dict[str, dict[str, Identification]] = {}
    demos_by_task: dict[str, list[TwoPersonDemo]] = {}
    built = {a: demonstrations(by_action[a], ee_joint=ee_joint, strict=strict) for a in by_action}
    cameras = _level_by_camera(built, camera_group)
    for action in sorted(by_action):
        key = task_key(action)
        demos, bad = built[action]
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
        task_rng = np.random.default_rng(task_seed(root, action))
        try:
            if parts is None:
                tasks[key] = learn_radius(feats, config, task_rng, jobs=jobs, executor=executor)
            else:
                from irl.costmap.parts import identify_parts, learn_parts

                by_part[key], left_out = learn_parts(
                    demos, parts, config, task_rng, jobs=jobs, executor=executor
                )
                identified[key] = identify_parts(demos, parts, by_part[key])
                skipped.extend(SkippedFile(Path(f), why) for f, why in left_out)
                tasks[key] = next(iter(by_part[key].values()))
        except MjcostError as exc:
            if strict:
                raise
            skipped.append(SkippedFile(Path(key), f"task {key} not learned: {exc}"))
            continue
        demos_by_task[key] = demos
    return LearnedCorpus(
        tasks=tasks,
        demos=demos_by_task,
        skipped=skipped,
        config=config,
        parts=by_part,
        identified=identified,
        parts_all=parts_all,
        cameras=cameras,
    )


def _level_by_camera(
    built: dict[int, tuple[list[TwoPersonDemo], list[SkippedFile]]], rule: str | None
) -> dict[str, GroupLevel]:
    """Level every demonstration by its camera group, in place of its own estimate; each demo's
    ``level_report`` keeps its own estimate, the group's and the angle between them."""
    flat = [(a, i, d) for a, (demos, _) in built.items() for i, d in enumerate(demos)]
    if not flat:
        return {}
    keys, groups, alone = level_groups(
        [(d.recording, [d.robot_body, d.human_body]) for _, _, d in flat], rule
    )
    for (action, i, d), key, own in zip(flat, keys, alone, strict=True):
        group = groups.get(key)
        if group is None:
            continue
        angle = float("nan")
        if own is not None:
            angle = float(np.degrees(np.arccos(np.clip(own.up @ group.level.up, -1.0, 1.0))))
        report = {
            "camera": key,
            "tilt_deg": round(group.level.tilt_deg, 2),
            "method": group.level.method,
            "own_tilt_deg": None if own is None else round(own.tilt_deg, 2),
            "own_method": None if own is None else own.method,
            "naive_tilt_deg": None if d.level is None else round(d.level.tilt_deg, 2),
            "spread_deg": round(angle, 2) if np.isfinite(angle) else None,
        }
        built[action][0][i] = dataclasses.replace(d, level=group.level, level_report=report)
    return groups


def camera_summary(result: LearnedCorpus) -> dict[str, dict[str, object]]:
    """Camera group -> its tilt, up direction, method, recordings and the largest angle between
    a recording's own estimate and the group's (``spread_deg``), for radii.json."""
    cameras: dict[str, dict[str, object]] = {}
    for key, g in result.cameras.items():
        spreads: list[float] = []
        for demos in result.demos.values():
            for d in demos:
                rep = d.level_report or {}
                x = rep.get("spread_deg")
                if rep.get("camera") == key and isinstance(x, float):
                    spreads.append(x)
        cameras[key] = {
            "tilt_deg": round(g.level.tilt_deg, 2),
            "up": [round(float(x), 6) for x in g.level.up],
            "method": g.level.method,
            "why": g.why,
            "recordings": g.n_recordings,
            "spread_deg": round(max(spreads), 2) if spreads else None,
        }
    return cameras


def radii_document(result: LearnedCorpus) -> dict[str, object]:
    """The radii.json document: version, one entry per task, the skipped files."""
    tasks = {}
    for key, t in result.tasks.items():
        action = int(key[1:])
        entry = {"name": action_name(action), "action": action}
        entry.update(t.summary())
        entry["actors"] = [_actors(d) for d in result.demos.get(key, [])]
        entry["profile"] = task_profile(t).to_dict()
        if key in result.parts:
            ids = result.identified.get(key, {})
            entry["parts"] = {
                p: {
                    **r.summary(),
                    "profile": task_profile(r).to_dict(),
                    **_identified(ids.get(p), result.parts_all),
                }
                for p, r in result.parts[key].items()
            }
        tasks[key] = entry
    cameras = camera_summary(result)
    return {
        "version": RADII_VERSION_PARTS if result.parts else RADII_VERSION,
        "tasks": tasks,
        "cameras": cameras,
        "skipped": [{"file": str(s.file), "reason": s.reason} for s in result.skipped],
    }


def _identified(ident: Identification | None, parts_all: bool) -> dict[str, object]:
    """``identified`` with its evidence, and ``costmap``: whether the planner makes it one."""
    if ident is None:
        return {"identified": None, "costmap": True}
    return {
        "identified": ident.identified,
        "identification": ident.to_dict(),
        "costmap": bool(ident.identified or parts_all),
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
    if demo.cleaning:
        out["samples"] = demo.cleaning
    if demo.level is not None:
        out["tilt_deg"] = round(demo.level.tilt_deg, 2)
    if demo.level_report:
        out["level"] = demo.level_report
    return out


def write_radii(path: str | os.PathLike[str], result: LearnedCorpus) -> Path:
    """Write radii.json atomically."""
    return atomic_write_json(path, radii_document(result))
