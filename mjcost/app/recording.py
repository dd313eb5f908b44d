"""One recording of a task: how it is read and planned, validated, rendered and streamed.

The steps a recording's job (:func:`mjcost.app.batch.run_recording`) takes, from the task file's
sections, and what it reports (:class:`RecordingReport`, gathered by
:func:`mjcost.app.runner.run_task` into its :class:`mjcost.app.runner.TaskReport`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from irl.data.formats import DataFormat
from irl.io import atomic_write_json
from mjcost.app.tasks import Task
from mjcost.errors import InvalidParameterError
from mjcost.plan.chomp_types import ChompConfig

__all__ = ["RecordingReport", "task_format"]


@dataclasses.dataclass(frozen=True)
class RecordingReport:
    """What happened with one recording.

    Attributes:
        recording: The recording file.
        plan_dir: Its plan directory.
        initial: Planner metrics of the initial trajectory.
        optimized: Planner metrics of the optimized trajectory.
        goal: Goal handling (projected or not, shift).
        validation: Simulated validation summaries by trajectory label (empty if skipped).
        video: The rendered video, if any.
        contact_sheet: Its contact sheet, if any.
        plots: Validation plots by kind.
        stream: With ``[planner] mode = "stream"``: the streamed run's summary and the oracle
            comparison (``{"summary": ..., "oracle": ...}``), else None.
    """

    recording: Path
    plan_dir: Path
    initial: dict[str, Any]
    optimized: dict[str, Any]
    goal: dict[str, Any]
    validation: dict[str, dict[str, Any]]
    video: Path | None
    contact_sheet: Path | None
    plots: dict[str, Path]
    stream: dict[str, Any] | None = None


def task_format(task: Task) -> DataFormat:
    """The task's ``[data]`` with its paths absolute and, for BVH, the pairs found."""
    from irl.data.corpus import collect_files, pair_files

    data = task.data
    pairs = tuple((str(task.path(a)), str(task.path(b))) for a, b in data.pairs)
    if data.format == "bvh" and not pairs and task.task.data_dir is not None:
        found, _ = pair_files(collect_files(task.path(task.task.data_dir), data), data)
        pairs = tuple((str(a), str(b)) for a, b in found)
    return dataclasses.replace(data, pairs=pairs)


def _plan_kwargs(task: Task) -> dict[str, Any]:
    r = task.robot
    kw: dict[str, Any] = {"init": task.planner.init, "goal_policy": task.planner.goal_policy}
    if not isinstance(r.start, str):
        kw["q_start"] = np.asarray(r.start, dtype=float)
    if isinstance(r.goal, dict):
        if "xyz" in r.goal:
            kw["goal_xyz"] = np.asarray(r.goal["xyz"], dtype=float)
        else:
            kw["goal_q"] = np.asarray(r.goal["q"], dtype=float)
    return kw


def _chomp_config(task: Task, summary: dict[str, Any] | None = None) -> ChompConfig:
    p = task.planner
    profiles: tuple[tuple[str, Any], ...] = ()
    if task.costmap.profile == "learned":
        from irl.costmap.profile import RadialProfile

        if not summary or "profile" not in summary:
            raise InvalidParameterError(
                f'{task.source or "task"}: [costmap] profile = "learned" needs a learned '
                'radius; remove [costmap] radius or use profile = "epsilon"'
            )
        profiles = (("costmap", RadialProfile.from_dict(summary["profile"])),)
    return ChompConfig(
        w_smooth=p.smoothness_weight,
        obstacle_weights=(("costmap", p.costmap_weight), ("static", p.static_weight)),
        epsilon=p.clearance,
        max_iter=p.max_iter,
        profiles=profiles,
    )


def _stream(world: Any, problem: Any, outcome: Any, plan_dir: Path) -> dict[str, Any]:
    """Stream the recording (``[planner] mode = "stream"``) into ``plan_dir/stream``."""
    from mjcost.live.source import RecordingStream
    from mjcost.live.streaming import oracle_comparison, run_stream, write_stream_dir

    result = run_stream(
        problem, RecordingStream(world.replay), outcome.goal.q, q_start=outcome.optimized[0]
    )
    tol = result.summary["goal_tolerance_m"]
    oracle = oracle_comparison(problem, outcome, result, tol)
    write_stream_dir(plan_dir / "stream", result, oracle=oracle)
    return {"summary": result.summary, "oracle": oracle}


def _validate_and_render(
    task: Task, problem: Any, trajs: dict[str, np.ndarray], plan_dir: Path, do_render: bool
) -> tuple[dict[str, dict[str, Any]], dict[str, Path], Path | None, Path | None]:
    from mjcost.check.config import RenderConfig
    from mjcost.check.render import render_video
    from mjcost.check.validate import validate_trajectories
    from mjcost.check.validation_report import write_validation

    results = validate_trajectories(problem, trajs)
    files = write_validation(plan_dir, problem, results)
    validation = {k: dict(v.summary) for k, v in results.items()}
    plots = {k: v for k, v in files.items() if k != "validation"}
    video = sheet = None
    if do_render:
        r = task.render
        cfg = RenderConfig(camera=r.camera, width=r.size[0], height=r.size[1], fps=float(r.fps))
        shown = trajs if r.side_by_side else {"optimized": trajs["optimized"]}
        res = render_video(problem, shown, plan_dir / "video.mp4", config=cfg, progress=False)
        video, sheet = res.video, res.contact_sheet
    return validation, plots, video, sheet


def _validate_executed(problem: Any, outcome: Any, plan_dir: Path) -> dict[str, Any]:
    """Simulate the executed timing (the person on the recording's clock); writes
    ``validation_executed.json`` and returns its summary."""
    from mjcost.check.validate import validate_trajectory
    from mjcost.check.validation_report import validation_report

    executed, q = problem.executed_problem(outcome.timing)
    result = validate_trajectory(executed, q, label="executed")
    atomic_write_json(
        plan_dir / "validation_executed.json", validation_report(executed, {"executed": result})
    )
    return dict(result.summary)
