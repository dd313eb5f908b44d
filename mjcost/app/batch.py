"""One recording of a task as its own job: plan, validate, render, mark complete; resumable.

``mjcost run`` turns each recording it plans around into a :class:`RecordingJob` and fans the
jobs out over an executor (:mod:`irl.executors`: serial, a process pool or Dask). A job reads
its recording by path (workers must see the same storage), writes every output of
``OUT/plans/<recording>/`` atomically and, last, the completion marker ``done.json`` with its
report and a fingerprint of its inputs. A rerun loads the recordings whose marker matches
instead of redoing them, so a run killed half way resumes without redoing or losing work; a
recording whose job failed (or whose worker died past Dask's retries) is listed with the reason
and tried again by the next run.

Each job's random stream is derived from ``[planner] seed`` and the recording's name
(:func:`irl.executors.task_seed`), so results do not depend on the executor or the order jobs
finish.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import socket
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from irl.executors import Outcome, fan_out, task_seed
from irl.io import atomic_write_json, remove_stale_temporaries
from mjcost.app.tasks import Task
from mjcost.errors import MjcostError

__all__ = [
    "DONE_MARKER",
    "WORKER_MODULES",
    "RecordingJob",
    "RecordingFailure",
    "UnreadableRecordingError",
    "recording_jobs",
    "completed_report",
    "run_recording",
    "run_recordings",
]

#: What :func:`run_recording` imports (MuJoCo, the planner, validation): preloaded on the
#: workers when the executor opens (``irl.executors.open_executor(preload=...)``).
WORKER_MODULES = (
    "mjcost.app.batch",
    "mjcost.app.runner",
    "mjcost.plan.files",
    "mjcost.check.validate",
)

#: The completion marker of a recording's plan directory, written after every other output.
DONE_MARKER = "done.json"
_MARKER_VERSION = 1


class UnreadableRecordingError(MjcostError):
    """A worker cannot read a recording by its path."""


@dataclasses.dataclass(frozen=True)
class RecordingJob:
    """Everything one worker needs to plan, validate and render around one recording.

    Attributes:
        task: The task.
        recording: The recording file (read by the worker, by path).
        key: Task key of the costmap (e.g. ``"A107"``).
        radius_m: Costmap radius [m].
        plan_dir: Output directory of this recording.
        render: Whether to render the video.
        seed: The job's random stream.
        fingerprint: Hash of the inputs; a marker with another fingerprint is stale.
        profile: The learned radial profile (``[costmap] profile = "learned"``), as stored
            in the learned summary; None: none learned.
    """

    task: Task
    recording: Path
    key: str
    radius_m: float
    plan_dir: Path
    render: bool
    seed: np.random.SeedSequence
    fingerprint: str
    profile: dict[str, Any] | None = None


@dataclasses.dataclass(frozen=True)
class RecordingFailure:
    """A recording whose job did not complete, and why."""

    recording: Path
    reason: str
    bad_input: bool = False  # the job raised an MjcostError (exit 2), not a crash (exit 1)

    def summary(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "recording": str(self.recording),
            "reason": self.reason,
            "bad_input": self.bad_input,
        }


def _name_key(name: str) -> int:
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")


def _fingerprint(
    task: Task,
    recording: Path,
    key: str,
    radius: float,
    render: bool,
    profile: dict[str, Any] | None = None,
) -> str:
    settings = task.to_dict()
    settings.pop("run", None)  # where a job runs does not change what it computes
    h = hashlib.sha256()
    h.update(
        json.dumps(
            {
                "v": _MARKER_VERSION,
                "key": key,
                "radius": radius,
                "render": render,
                "profile": profile,
                "settings": settings,
            },
            sort_keys=True,
            default=str,
        ).encode()
    )
    try:
        h.update(hashlib.sha256(recording.read_bytes()).digest())
    except OSError:
        h.update(str(recording).encode())  # unreadable here: the job will say why
    return h.hexdigest()[:32]


def recording_jobs(
    task: Task,
    files: Sequence[Path],
    key: str,
    radius_m: float,
    out: Path,
    render: bool,
    *,
    profile: dict[str, Any] | None = None,
) -> list[RecordingJob]:
    """One job per recording file, its outputs under ``out/plans/<file stem>`` (``profile``:
    the learned radial profile, when the task plans with it)."""
    return [
        RecordingJob(
            task=task,
            recording=Path(f),
            key=key,
            radius_m=float(radius_m),
            plan_dir=out / "plans" / Path(f).stem,
            render=render,
            seed=task_seed(task.planner.seed, _name_key(Path(f).name)),
            fingerprint=_fingerprint(task, Path(f), key, float(radius_m), render, profile),
            profile=profile,
        )
        for f in files
    ]


def _report_to_json(report: Any) -> dict[str, Any]:
    d = report.plan_dir

    def rel(p: Path | None) -> str | None:
        return None if p is None else str(Path(p).relative_to(d))

    return {
        "recording": str(report.recording),
        "initial": report.initial,
        "optimized": report.optimized,
        "goal": report.goal,
        "validation": report.validation,
        "video": rel(report.video),
        "contact_sheet": rel(report.contact_sheet),
        "plots": {k: rel(v) for k, v in report.plots.items()},
        "stream": report.stream,
    }


def _report_from_json(data: dict[str, Any], plan_dir: Path) -> Any:
    from mjcost.app.recording import RecordingReport

    def at(p: str | None) -> Path | None:
        return None if p is None else plan_dir / p

    return RecordingReport(
        recording=Path(data["recording"]),
        plan_dir=plan_dir,
        initial=data["initial"],
        optimized=data["optimized"],
        goal=data["goal"],
        validation=data["validation"],
        video=at(data["video"]),
        contact_sheet=at(data["contact_sheet"]),
        plots={k: plan_dir / v for k, v in data["plots"].items()},
        stream=data.get("stream"),
    )


def completed_report(job: RecordingJob) -> Any | None:
    """The report of a job whose outputs are complete (marker present, same inputs), else None."""
    marker = job.plan_dir / DONE_MARKER
    try:
        data = json.loads(marker.read_text())
        if data.get("fingerprint") != job.fingerprint:
            return None
        report = _report_from_json(data["report"], job.plan_dir)
    except (OSError, ValueError, KeyError, TypeError):
        return None  # missing, half-written by an older version, or stale: redo it
    outputs = [report.video, report.contact_sheet, *report.plots.values()]
    if not all(p.is_file() for p in outputs if p is not None):
        return None
    hashes = data.get("outputs")
    if not isinstance(hashes, dict) or not hashes:
        return None  # a marker without output hashes vouches for nothing
    for rel, digest in hashes.items():
        f = job.plan_dir / str(rel)
        try:
            if hashlib.sha256(f.read_bytes()).hexdigest() != digest:
                return None  # an output is damaged: redo the recording
        except OSError:
            return None  # an output is missing or unreadable: redo the recording
    return report


def _output_hashes(plan_dir: Path) -> dict[str, str]:
    """relative path -> SHA-256 of every output under ``plan_dir`` (not the marker, not
    temporary dot-files)."""
    out = {}
    for f in sorted(plan_dir.rglob("*")):
        rel = f.relative_to(plan_dir)
        if f.is_file() and rel.as_posix() != DONE_MARKER and not f.name.startswith("."):
            out[rel.as_posix()] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


def _read_recording(job: RecordingJob) -> tuple[Any, Any, str | None]:
    """The job's recording (read here, by path), the task's data format and the BVH partner."""
    from irl.data.corpus import load_recordings
    from irl.data.formats import DataFormat
    from mjcost.app.recording import task_format

    path = job.recording
    data = task_format(job.task)
    pairs = tuple(p for p in data.pairs if Path(p[0]).resolve() == path.resolve())
    partner = pairs[0][1] if pairs else None
    loaded = load_recordings([path], dataclasses.replace(data, pairs=pairs), progress=False)
    if not loaded.recordings:
        reason = loaded.skipped[0].reason if loaded.skipped else "not a recording"
        raise UnreadableRecordingError(
            f"worker {socket.gethostname()} (pid {os.getpid()}) cannot use recording {path}: "
            f"{reason}. Workers read recordings by path: put the data on storage every worker "
            "mounts at the same path (and give absolute paths in the task file)"
        )
    shown = None if data == DataFormat() else {**data.to_dict(), "pairs": []}
    return loaded.recordings[0], shown, partner


def run_recording(job: RecordingJob) -> Any:
    """Plan, validate and render one recording; write its outputs and, last, its marker.

    The worker function of :func:`run_recordings` (also usable on its own). BLAS runs on one
    thread: a recording's linear algebra is small-matrix work that a second BLAS thread only
    slows down (and oversubscribes the cores the other workers use), and the answers are the
    same bits in every process, whichever executor runs the job.

    Raises:
        UnreadableRecordingError: The worker cannot read the recording.
    """
    from mjcost.plan.goal_search import one_blas_thread

    with one_blas_thread():
        return _run_recording(job)


def _run_recording(job: RecordingJob) -> Any:
    from mjcost.app.arm_info import arm_metrics
    from mjcost.app.recording import (
        RecordingReport,
        _chomp_config,
        _plan_kwargs,
        _stream,
        _validate_and_render,
        _validate_executed,
    )
    from mjcost.plan.files import write_plan_dir
    from mjcost.plan.scenario import Scenario, per_joint

    task, path = job.task, job.recording
    marker = job.plan_dir / DONE_MARKER
    marker.unlink(missing_ok=True)  # outputs are about to change: no stale marker vouches
    remove_stale_temporaries(job.plan_dir)  # a killed job's; a concurrent run's stay
    rec, data, partner = _read_recording(job)
    arm = task.robot
    scenario = Scenario(
        recording=str(path),
        data=data,
        partner=partner,
        radii=((job.key, job.radius_m),),
        ee_joint=task.features.ee_joint,
        arm_path=None if arm.model == "builtin" else str(task.path(arm.model)),
        ee_site=None if arm.model == "builtin" else arm.ee_site or None,
        arm_joints=None if arm.model == "builtin" else arm.joints or None,
        arm_home=None if arm.model == "builtin" else arm.home or None,
        mount=arm.mount,
        base_yaw_offset=arm.base_yaw_offset,
        limits_from="task file",
        n_waypoints=task.planner.waypoints,
        base_height_offset=task.human.base_height_offset,
        placement=task.human.placement,
        human_xy=task.human.human_xy,
        base_height=task.human.base_height,
        body=task.human.body,
        body_margin=task.human.body_margin,
        velocity_limit=per_joint(task.robot.velocity_limit),
        acceleration_limit=per_joint(task.robot.acceleration_limit),
        jerk_limit=per_joint(task.robot.jerk_limit),
    )
    world = scenario.build(recording=rec)
    problem = world.problem()
    outcome = problem.plan(
        config=_chomp_config(task, None if job.profile is None else {"profile": job.profile}),
        rng=np.random.default_rng(job.seed),
        goal_tolerance=task.planner.goal_tolerance,
        **_plan_kwargs(task),
    )
    write_plan_dir(job.plan_dir, scenario, outcome, arm=arm_metrics(world, outcome))
    trajs = {"initial": outcome.initial, "optimized": outcome.optimized}
    validation, plots, video, sheet = _validate_and_render(
        task, problem, trajs, job.plan_dir, job.render
    )
    validation["executed"] = _validate_executed(problem, outcome, job.plan_dir)
    stream = (
        _stream(world, problem, outcome, job.plan_dir) if task.planner.mode == "stream" else None
    )
    report = RecordingReport(
        recording=path,
        plan_dir=job.plan_dir,
        initial=outcome.metrics["initial"],
        optimized=outcome.metrics["optimized"],
        goal=outcome.goal.summary(),
        validation=validation,
        video=video,
        contact_sheet=sheet,
        plots=plots,
        stream=stream,
    )
    atomic_write_json(
        marker,
        {
            "fingerprint": job.fingerprint,
            "report": _report_to_json(report),
            "outputs": _output_hashes(job.plan_dir),  # resume checks every file against these
        },
    )
    return report


def run_recordings(
    executor: Executor,
    jobs: Sequence[RecordingJob],
    *,
    log: Callable[[str], None] = print,
) -> tuple[list[Any], list[RecordingFailure], int]:
    """Run the jobs whose outputs are not complete yet; reuse the others.

    Returns:
        The recording reports in the order of ``jobs`` (reused and new), the failures, and how
        many reports were reused from an earlier run.
    """
    done: dict[int, Any] = {}
    todo: list[int] = []
    for i, job in enumerate(jobs):
        report = completed_report(job)
        if report is None:
            todo.append(i)
        else:
            done[i] = report
    if done:
        log(f"  resuming: {len(done)} of {len(jobs)} recording(s) already complete")

    def said(i: int, outcome: Outcome[Any]) -> None:
        name = jobs[todo[i]].recording.name
        r = outcome.value
        if not outcome.ok or r is None:
            log(f"  {name}: FAILED: {outcome.error}")
            return
        m0, m1 = r.initial, r.optimized
        why = "" if m1.get("success") else f" ({m1.get('status_message')})"
        log(
            f"  {name}: penetration {m0['max_penetration_m'] * 1000:.0f} -> "
            f"{m1['max_penetration_m'] * 1000:.1f} mm, {m1['status']}{why} in "
            f"{m1['plan_time_s'] * 1000:.0f} ms, executed in {m1['executed_duration_s']:.2f} s "
            f"(stretch {m1['stretch']:.2f})" + (f", video {r.video}" if r.video else "")
        )
        if r.stream is not None:
            st = r.stream["summary"]
            log(
                f"    streamed: {st['status']}, penetration {st['max_penetration_m'] * 1000:.1f} "
                f"mm, goal error {st['goal_error_m'] * 1000:.1f} mm, replan p95 "
                f"{st['replan_ms_p95']:.1f} ms"
            )

    failures: dict[int, RecordingFailure] = {}
    outcomes = fan_out(executor, run_recording, [jobs[i] for i in todo], on_done=said)
    for i, outcome in zip(todo, outcomes, strict=True):
        if outcome.ok and outcome.value is not None:
            done[i] = outcome.value
        else:
            reason = outcome.error or "unknown"
            bad_input = isinstance(outcome.exception, MjcostError)
            if bad_input:
                reason = str(outcome.exception)
            failures[i] = RecordingFailure(jobs[i].recording, reason, bad_input)
    reports = [done[i] for i in sorted(done)]
    return reports, [failures[i] for i in sorted(failures)], len(jobs) - len(todo)
