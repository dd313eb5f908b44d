"""Run a task end to end: learn (or reuse) its radius, plan around recordings, validate, render.

:func:`run_task` is what ``mjcost run TASK.toml`` and ``mjcost demo`` call. It writes::

    OUT/report.md, OUT/report.json     the summary a person reads, and the same as data
    OUT/learn/                         the learned reward figures (paper Figs. 3-4)
    OUT/plans/<recording>/             scenario.json, trajectory.npz, metrics.json,
                                       validation.json and plots, video.mp4, contact sheet,
                                       done.json (written last: the recording is complete)
    OUT/summary.png                    clearance and plan-time distributions

Each recording is its own job (:mod:`mjcost.app.batch`) on the executor of ``[run]`` / ``--jobs`` /
``--dask`` (:mod:`irl.executors`); a rerun skips the recordings that are complete.

A learned radius is cached by the content of the recordings and the learning parameters, so
running a task again with the same inputs skips learning.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from irl.cache import read_json, write_json
from irl.costmap.learn import LearnConfig
from irl.data.formats import DataFormat
from irl.data.recording import Recording
from irl.io import atomic_write_json, atomic_write_text, cache_dir
from mjcost.app.aggregate import aggregate, aggregate_markdown
from mjcost.app.learn_cache import valid_learned_summary
from mjcost.app.recording import RecordingReport, task_format
from mjcost.app.tasks import Task
from mjcost.errors import InvalidParameterError

__all__ = [
    "RecordingReport",
    "TaskReport",
    "task_format",
    "task_recordings",
    "run_task",
    "learn_cache_dir",
]

_CACHE_VERSION = 3  # 2: summaries carry the radial profile; 3: checksummed (irl.cache)


def learn_cache_dir() -> Path:
    """Directory of the learned-radius cache: :func:`irl.io.cache_dir` ``("learn")``."""
    return cache_dir("learn")


@dataclasses.dataclass(frozen=True)
class TaskReport:
    """The outcome of :func:`run_task`.

    Attributes:
        name: Task name.
        key: Task key used for the costmap (e.g. ``"A107"``).
        radius_m: The costmap radius used [m].
        ci95_m: Its bootstrap interval (None for a fixed radius).
        learned: Whether the radius was learned (False: fixed in the task file).
        cached: Whether a cached learning result was reused.
        n_demos: Demonstrations used for learning.
        learn_seconds: Learning time [s] (0 when cached or fixed).
        recordings: One report per planned recording.
        skipped: Files that could not be used, with the reason.
        report_md: The Markdown report.
        report_json: The JSON report.
        seconds: Total time [s].
        failed: Recordings whose job failed, with the reason (``recording``, ``reason``).
        reused: How many recording reports came from an earlier run (resume).
    """

    name: str
    key: str
    radius_m: float
    ci95_m: tuple[float, float] | None
    learned: bool
    cached: bool
    n_demos: int
    learn_seconds: float
    recordings: tuple[RecordingReport, ...]
    skipped: tuple[dict[str, str], ...]
    report_md: Path
    report_json: Path
    seconds: float
    failed: tuple[dict[str, Any], ...] = ()
    reused: int = 0

    @property
    def failed_plans(self) -> tuple[RecordingReport, ...]:
        """The recordings whose plan is not a success (see :mod:`mjcost.plan.verdict`)."""
        return tuple(r for r in self.recordings if not r.optimized.get("success"))


def task_recordings(task: Task) -> list[Path]:
    """The recording files of a task, sorted: ``task.recordings`` or ``data_dir`` by action
    (a BVH demonstration is named by its first file)."""
    from irl.data.corpus import collect_files, keep_actions

    t = task.task
    if t.recordings:
        return sorted(task.path(r) for r in t.recordings)
    data = task_format(task)
    root = task.path(t.data_dir) if t.data_dir is not None else None
    if data.format == "bvh":
        candidates = sorted(Path(a) for a, _ in data.pairs)
    elif root is None:
        raise InvalidParameterError(f"{task.source or 'task'}: no recordings and no data_dir")
    else:
        candidates = [f for f in collect_files(root, data) if f.suffix.lower() != ".bvh"]
    files = keep_actions(candidates, t.actions or None)
    if not files:
        raise InvalidParameterError(
            f"{task.source or 'task'}: no recording of action(s) "
            f"{', '.join(f'A{a:03d}' for a in t.actions) or '(any)'} under {root} "
            f"(task.data_dir, format {data.format})"
        )
    return files


def _task_key(task: Task) -> str:
    acts = task.task.actions
    return f"A{acts[0]:03d}" if len(acts) == 1 else task.slug


def _learn_config(task: Task) -> LearnConfig:
    return LearnConfig(
        z=task.features.z,
        threshold=task.irl.threshold,
        max_iter=task.irl.max_iter,
        n_boot=task.irl.bootstrap,
        psi=task.irl.psi,
    )


def _cache_key(files: list[Path], task: Task, config: LearnConfig) -> str:
    h = hashlib.sha256()
    h.update(f"v{_CACHE_VERSION}|{config!r}|{task.features.ee_joint}|{task.irl.seed}".encode())
    data = task_format(task)
    if data != DataFormat():
        h.update(json.dumps(data.to_dict(), sort_keys=True).encode())
    partners = {Path(a): Path(b) for a, b in data.pairs}
    for f in files:
        if f.is_dir():  # a ROS 2 bag: its files, by name
            for part in sorted(p for p in f.rglob("*") if p.is_file()):
                h.update(part.relative_to(f).as_posix().encode())
                h.update(hashlib.sha256(part.read_bytes()).digest())
            continue
        h.update(hashlib.sha256(f.read_bytes()).digest())
        if f in partners:
            h.update(hashlib.sha256(partners[f].read_bytes()).digest())
    return h.hexdigest()[:32]


def _learn(
    task: Task,
    files: list[Path],
    out: Path,
    log: Callable[[str], None],
    executor: Executor | None = None,
) -> tuple[dict[str, Any], list[Recording], list[dict[str, str]], bool]:
    """Learn (or load from the cache) the task's radius; returns its summary, the parsed
    recordings, skipped files and whether the cache was used."""
    from irl.costmap.corpus import demonstrations
    from irl.costmap.learn import learn_radius
    from irl.costmap.plots import save_task_figures
    from irl.costmap.profile import task_profile
    from irl.data.corpus import load_recordings
    from irl.data.demos import feature_trajectory
    from irl.data.resample import resample_recording

    data = task_format(task)
    loaded = load_recordings(files, data, progress=False, executor=executor)
    recordings = loaded.recordings
    skipped = [{"file": str(s.file), "reason": s.reason} for s in loaded.skipped]
    config = _learn_config(task)
    learn_dir = out / "learn"
    if task.costmap.radius is not None:
        return (
            {"radius_m": task.costmap.radius, "ci95_m": None, "n_demos": 0},
            recordings,
            skipped,
            False,
        )
    cache_key = _cache_key(files, task, config)
    cache = learn_cache_dir() / cache_key
    summary_file = cache / "summary.json"
    cached = valid_learned_summary(read_json(summary_file, bind=cache_key), summary_file)
    if cached is not None:
        try:
            learn_dir.mkdir(parents=True, exist_ok=True)
            for png in cache.glob("*.png"):
                shutil.copy2(png, learn_dir / png.name)
        except OSError as exc:  # the figures are a convenience; the radius is what counts
            log(f"radius: cannot copy the cached figures ({exc})")
        log(f"radius: reusing the cached result ({summary_file})")
        return cached, recordings, skipped, True
    at_rate = [resample_recording(r, data.feature_rate) for r in recordings]
    demos, bad = demonstrations(at_rate, ee_joint=task.features.ee_joint)
    skipped += [{"file": str(s.file), "reason": s.reason} for s in bad]
    if not demos:
        raise InvalidParameterError(
            f"{task.source or 'task'}: none of the {len(files)} recordings gave a demonstration"
        )
    feats = [feature_trajectory(d.r_hand, d.h_hand, d.goal) for d in demos]
    result = learn_radius(feats, config, np.random.default_rng(task.irl.seed), executor=executor)
    summary = result.summary()
    summary["profile"] = task_profile(result).to_dict()
    save_task_figures(learn_dir, _task_key(task), task.task.name, result)
    if write_json(summary_file, summary, bind=cache_key):  # checksummed; skipped if unwritable
        try:
            for png in learn_dir.glob(f"{_task_key(task)}_*.png"):
                shutil.copy2(png, cache / png.name)
        except OSError as exc:
            log(f"radius: cannot cache the figures ({exc})")
    return summary, recordings, skipped, False


def run_task(
    task: Task,
    out: str | os.PathLike[str],
    *,
    recordings: int | str | None = None,
    render: bool | None = None,
    log: Callable[[str], None] | None = None,
    executor: Executor | None = None,
) -> TaskReport:
    """Learn the task's radius, then plan, validate and render around its recordings.

    Args:
        task: The task (see :mod:`mjcost.app.tasks`).
        out: Output directory.
        recordings: How many recordings to plan around, or ``"all"`` (default
            ``task.planner.recordings``).
        render: Override ``task.render.enabled``.
        log: Progress messages (default: print).
        executor: Where files are parsed and recordings planned (default: the one of
            ``task.run``, opened and closed here).

    Returns:
        The :class:`TaskReport`; ``report.md`` and ``report.json`` are in ``out``.
    """
    from irl.executors import open_executor

    say = print if log is None else log
    if executor is not None:
        return _run_task(task, out, recordings, render, say, executor)
    from mjcost.app.batch import WORKER_MODULES

    with open_executor(task.run.jobs, task.run.dask, log=say, preload=WORKER_MODULES) as ex:
        return _run_task(task, out, recordings, render, say, ex)


def _run_task(
    task: Task,
    out: str | os.PathLike[str],
    recordings: int | str | None,
    render: bool | None,
    say: Callable[[str], None],
    executor: Executor,
) -> TaskReport:
    from mjcost.app.aggregate import plot_aggregate
    from mjcost.app.batch import recording_jobs, run_recordings

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = task_recordings(task)
    key = _task_key(task)
    t_learn = time.perf_counter()
    summary, parsed, skipped, cached = _learn(task, files, out, say, executor)
    learn_seconds = (
        0.0 if cached or task.costmap.radius is not None else time.perf_counter() - t_learn
    )
    radius = float(summary["radius_m"])
    ci = summary.get("ci95_m")
    ci95 = None if not ci or ci[0] is None else (float(ci[0]), float(ci[1]))
    if task.costmap.radius is None:
        shown = f" [{ci95[0]:.2f}, {ci95[1]:.2f}]" if ci95 else ""
        say(
            f"{task.task.name}: radius {radius:.2f} m{shown} from {summary.get('n_demos', 0)} demonstrations"
        )
    n_rec = task.planner.recordings if recordings is None else recordings
    if n_rec == "all":
        n_rec = len(files)
    if isinstance(n_rec, bool) or not isinstance(n_rec, int) or n_rec < 0:
        raise InvalidParameterError(f'recordings must be an integer >= 0 or "all", got {n_rec!r}')
    parsed_paths = {Path(r.path).resolve() for r in parsed if r.path is not None}
    do_render = task.render.enabled if render is None else bool(render)
    # Files that were skipped while parsing are listed in the report, not planned.
    chosen = [p for p in files[:n_rec] if p.resolve() in parsed_paths]
    profile = summary.get("profile") if task.costmap.radius is None else None
    jobs = recording_jobs(task, chosen, key, radius, out, do_render, profile=profile)
    reports, failures, reused = run_recordings(executor, jobs, log=say)
    plot_aggregate(reports, out / "summary.png")
    report = TaskReport(
        name=task.task.name,
        key=key,
        radius_m=radius,
        ci95_m=ci95,
        learned=task.costmap.radius is None,
        cached=cached,
        n_demos=int(summary.get("n_demos", 0)),
        learn_seconds=learn_seconds,
        recordings=tuple(reports),
        skipped=tuple(skipped),
        report_md=out / "report.md",
        report_json=out / "report.json",
        seconds=time.perf_counter() - t0,
        failed=tuple(f.summary() for f in failures),
        reused=reused,
    )
    atomic_write_json(report.report_json, report_json(report, task, summary))
    atomic_write_text(report.report_md, report_markdown(report, out))
    return report


def _status_cell(optimized: dict[str, Any]) -> str:
    """The report's status: plain on success, red with the reason otherwise."""
    if optimized.get("success"):
        return str(optimized["status"])
    why = str(optimized.get("status_message", "")).replace("|", "/")
    return f'<span style="color:red">**{optimized["status"]}**: {why}</span>'


def _rel(path: Path | None, base: Path) -> str | None:
    if path is None:
        return None
    try:
        return str(Path(path).resolve().relative_to(base.resolve()))
    except ValueError:
        return str(path)


def report_json(report: TaskReport, task: Task, summary: dict[str, Any]) -> dict[str, Any]:
    """The JSON report: radius, per-recording metrics and file links (relative to OUT)."""
    base = report.report_json.parent
    return {
        "task": report.name,
        "key": report.key,
        "task_file": None if task.source is None else str(task.source),
        "radius_m": report.radius_m,
        "ci95_m": None if report.ci95_m is None else list(report.ci95_m),
        "learned": report.learned,
        "cached": report.cached,
        "n_demos": report.n_demos,
        "learning": summary,
        "learn_seconds": report.learn_seconds,
        "recordings": [
            {
                "recording": str(r.recording),
                "plan_dir": _rel(r.plan_dir, base),
                "initial": r.initial,
                "optimized": r.optimized,
                "goal": r.goal,
                "validation": r.validation,
                "video": _rel(r.video, base),
                "contact_sheet": _rel(r.contact_sheet, base),
                "plots": {k: _rel(v, base) for k, v in r.plots.items()},
                "stream": r.stream,
            }
            for r in report.recordings
        ],
        "skipped": list(report.skipped),
        "failed_plans": [
            {
                "recording": str(r.recording),
                "status": r.optimized["status"],
                "reason": r.optimized.get("status_message"),
            }
            for r in report.failed_plans
        ],
        "failed": list(report.failed),
        "reused": report.reused,
        "aggregate": aggregate(report.recordings, len(report.failed)),
        "seconds": report.seconds,
        "task_settings": task.to_dict(),
    }


def report_markdown(report: TaskReport, out: Path) -> str:
    """The human-readable report."""
    lines = [f"# Task: {report.name}", ""]
    if report.learned:
        ci = (
            f" (95 % bootstrap interval {report.ci95_m[0]:.2f}–{report.ci95_m[1]:.2f} m)"
            if report.ci95_m
            else ""
        )
        how = (
            "reused from the cache" if report.cached else f"learned in {report.learn_seconds:.1f} s"
        )
        lines += [
            f"Costmap radius **{report.radius_m:.2f} m**{ci}, {how} from {report.n_demos} "
            "demonstrations by maximum-entropy IRL.",
            "",
        ]
        figs = sorted((out / "learn").glob(f"{report.key}_*.png"))
        if figs:
            lines += [
                "Learned reward: " + ", ".join(f"[{f.stem}](learn/{f.name})" for f in figs),
                "",
            ]
    else:
        lines += [f"Costmap radius **{report.radius_m:.2f} m** (fixed in the task file).", ""]
    if report.recordings:
        lines += [
            "| recording | penetration initial → optimized [mm] | min clearance [m] | mean sq. jerk | plan time [ms] | time stretch | status | video |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in report.recordings:
            i, o = r.initial, r.optimized
            video = f"[video]({_rel(r.video, out)})" if r.video else "–"
            lines.append(
                f"| {r.recording.name} | {i['max_penetration_m'] * 1000:.1f} → "
                f"{o['max_penetration_m'] * 1000:.1f} | {i['min_clearance_m']:.3f} → "
                f"{o['min_clearance_m']:.3f} | {i['mean_sq_jerk']:.3g} → {o['mean_sq_jerk']:.3g} | "
                f"{o['plan_time_s'] * 1000:.0f} | {o.get('stretch', 1.0):.2f} | "
                f"{_status_cell(o)} | {video} |"
            )
        lines.append("")
        for r in report.recordings:
            links = [f"[{k}]({_rel(v, out)})" for k, v in r.plots.items()]
            if r.contact_sheet:
                links.append(f"[contact sheet]({_rel(r.contact_sheet, out)})")
            sim = r.validation.get("optimized", {})
            extra = ""
            if sim:
                extra = (
                    f" Simulated: min clearance {sim.get('simulated_min_clearance_m', float('nan')):.3f} m, "
                    f"max contact force {sim.get('max_contact_force_n', float('nan')):.2f} N."
                )
            if r.stream is not None:
                st, ratio = r.stream["summary"], r.stream["oracle"]["ratios"]["path_length_m"]
                extra += (
                    f" Streamed (`stream/`): {st['status']}, max penetration "
                    f"{st['max_penetration_m'] * 1000:.1f} mm, goal error "
                    f"{st['goal_error_m'] * 1000:.1f} mm, replan p95 {st['replan_ms_p95']:.1f} ms"
                    + ("." if ratio is None else f", path {ratio:.2f}x the offline plan.")
                )
            src = r.optimized.get("limits_source")
            if src:  # where the joint limits it was judged against came from
                extra += " Joint limits: " + ", ".join(f"{k} {v}" for k, v in src.items()) + "."
            lines.append(f"- {r.recording.name}: " + ", ".join(links) + "." + extra)
        lines.append("")
    if report.recordings or report.failed:
        plot = "summary.png" if (out / "summary.png").exists() else None
        lines += aggregate_markdown(aggregate(report.recordings, len(report.failed)), plot)
    if report.failed:
        lines += (
            ["Failed recordings (rerun the task to retry them):", ""]
            + [f"- {f['recording']}: {f['reason']}" for f in report.failed]
            + [""]
        )
    if report.skipped:
        lines += (
            ["Skipped files:", ""]
            + [f"- {s['file']}: {s['reason']}" for s in report.skipped]
            + [""]
        )
    lines.append(f"Total time {report.seconds:.1f} s.")
    return "\n".join(lines) + "\n"
