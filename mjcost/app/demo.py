"""The whole method on generated data: what ``make demo`` and ``mjcost demo`` run.

1. The paper's grid-world check (Fig. 1): a planted reward learned back.
2. Two synthetic tasks matching the paper: *wield knife towards other person* (A107,
   demonstrators keep 0.5 m) and *cheers and drink* (A113, 0.2 m), written as NTU files.
3. Each task is written as a task file and run end to end (:func:`mjcost.app.runner.run_task`):
   learn the radius, plan around recordings, validate in simulation, render videos.
4. A summary table: learned radius vs the truth, penetration before/after, plan time, videos.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from irl.io import atomic_write_json, atomic_write_text
from mjcost.app.runner import TaskReport, run_task
from mjcost.app.tasks import (
    IrlSection,
    PlannerSection,
    RenderSection,
    Task,
    TaskSection,
    load_task,
)

__all__ = ["DEMO_TASKS", "DemoConfig", "DemoResult", "run_demo"]

#: (name, NTU action, true radius [m]) of the demo's synthetic tasks: the paper's two.
DEMO_TASKS: tuple[tuple[str, int, float], ...] = (
    ("wield knife", 107, 0.5),
    ("cheers and drink", 113, 0.2),
)


@dataclasses.dataclass(frozen=True)
class DemoConfig:
    """Sizes of the demo (the defaults are ``make demo``; tests use a reduced one).

    Attributes:
        n_demos: Synthetic demonstrations per task.
        recordings: Recordings planned and rendered per task.
        bootstrap: Bootstrap resamples of the radius interval.
        size: Video panel size [px].
        render: Render videos.
        gridworld: Run the grid-world check first.
        gridworld_demos: Demonstrations of the grid world.
        seed: Seed of the synthetic data.
    """

    n_demos: int = 50
    recordings: int = PlannerSection.recordings  # type: ignore[assignment]  # an int default
    bootstrap: int = 20
    size: tuple[int, int] = RenderSection.size
    render: bool = True
    gridworld: bool = True
    gridworld_demos: int = 3000
    seed: int = 0


@dataclasses.dataclass(frozen=True)
class DemoResult:
    """What the demo produced.

    Attributes:
        out: Output directory.
        reports: Task key -> its report.
        truth: Task key -> the true radius [m].
        gridworld: Grid-world metrics (empty if skipped).
        summary_md: The summary table file.
        seconds: Total time [s].
    """

    out: Path
    reports: dict[str, TaskReport]
    truth: dict[str, float]
    gridworld: dict[str, object]
    summary_md: Path
    seconds: float


def run_demo(
    out: str | Path, config: DemoConfig | None = None, *, log: Callable[[str], None] | None = None
) -> DemoResult:
    """Generate the data, run both tasks end to end, write and print the summary."""
    from irl.costmap.gridworld import GridWorldConfig, run_gridworld
    from irl.data.synth_corpus import write_synthetic_corpus
    from mjcost.app.commands.gridworld import write_gridworld

    cfg = DemoConfig() if config is None else config
    say = print if log is None else log
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    grid_metrics: dict[str, object] = {}
    if cfg.gridworld:
        say("1/3 grid world (paper Fig. 1): planted reward -> ME-IRL -> radius")
        res = run_gridworld(
            GridWorldConfig(n_demos=cfg.gridworld_demos), np.random.default_rng(cfg.seed)
        )
        write_gridworld(out / "gridworld", res)
        grid_metrics = dict(res.metrics)
        say(
            f"    reward correlation {res.metrics['reward_correlation']:.3f}, radius "
            f"{res.metrics['recovered_radius_m']:.2f} m (planted {res.metrics['true_radius_m']:.2f} m)"
        )
    data = out / "data"
    say(f"2/3 synthetic NTU recordings: {cfg.n_demos} per task -> {data}")
    write_synthetic_corpus(
        data,
        {action: radius for _, action, radius in DEMO_TASKS},
        n_demos=cfg.n_demos,
        rng=np.random.default_rng(cfg.seed),
    )
    say("3/3 tasks end to end (learn, plan, validate, render)")
    reports: dict[str, TaskReport] = {}
    truth: dict[str, float] = {}
    (out / "tasks").mkdir(exist_ok=True)
    for name, action, radius in DEMO_TASKS:
        task = Task(
            task=TaskSection(name=name, actions=(action,), data_dir="../data"),
            irl=IrlSection(bootstrap=cfg.bootstrap),
            planner=PlannerSection(recordings=cfg.recordings),
            render=RenderSection(enabled=cfg.render, size=cfg.size),
            source=(out / "tasks" / "task.toml").resolve(),
        )
        # Write the task as a file, as a user would, and run that file.
        task_file = out / "tasks" / f"{task.slug}.toml"
        atomic_write_text(task_file, task.to_toml())
        task = load_task(task_file)
        key = f"A{action:03d}"
        reports[key] = run_task(task, out / task.slug, log=lambda m: say("    " + m))
        truth[key] = radius
    summary = _summary_table(reports, truth, out)
    md = out / "summary.md"
    atomic_write_text(md, summary)
    result = DemoResult(out, reports, truth, grid_metrics, md, time.perf_counter() - t0)
    atomic_write_json(
        out / "summary.json",
        {
            "gridworld": grid_metrics,
            "tasks": {
                k: {
                    "name": r.name,
                    "true_radius_m": truth[k],
                    "learned_radius_m": r.radius_m,
                    "ci95_m": None if r.ci95_m is None else list(r.ci95_m),
                    "report": str(r.report_md.relative_to(out)),
                }
                for k, r in reports.items()
            },
            "seconds": result.seconds,
        },
    )
    say("")
    say(summary)
    say(f"demo finished in {result.seconds:.0f} s; open {md} and the reports it links")
    return result


def _summary_table(reports: dict[str, TaskReport], truth: dict[str, float], out: Path) -> str:
    lines = [
        "| task | true radius | learned radius (95 % CI) | penetration before → after | plan time, status | clearance to the person | videos |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, r in reports.items():
        ci = f" [{r.ci95_m[0]:.2f}, {r.ci95_m[1]:.2f}]" if r.ci95_m else ""
        pens = ", ".join(
            f"{x.initial['max_penetration_m'] * 1000:.0f} → {x.optimized['max_penetration_m'] * 1000:.1f} mm"
            for x in r.recordings
        )
        times = ", ".join(
            f"{x.optimized['plan_time_s'] * 1000:.0f} ms {x.optimized['status']}"
            for x in r.recordings
        )
        person = ", ".join(_person_cell(x.optimized, x.validation) for x in r.recordings)
        videos = (
            ", ".join(str(x.video.relative_to(out)) for x in r.recordings if x.video is not None)
            or "–"
        )
        lines.append(
            f"| {key} {r.name} | {truth[key]:.2f} m | {r.radius_m:.2f} m{ci} | {pens or '–'} | "
            f"{times or '–'} | {person or '–'} | {videos} |"
        )
    return "\n".join(lines) + "\n"


def _person_cell(optimized: dict, validation: dict) -> str:
    """The plan's clearance to the person's capsules (planner, executed timing) and, when the
    trajectory was simulated, MuJoCo's contact count: "clear 6.5 cm (sim: 0 frames)"."""
    checks = optimized.get("checks", {})
    clear = checks.get("min_body_clearance_m")
    if clear is None:
        return "–"
    clear += checks.get("body_margin_m", 0.0)  # to the capsules themselves
    text = f"{'clear' if clear >= 0 else 'INSIDE'} {clear * 100:+.1f} cm"
    if not checks.get("body_obstacle", True):
        text += " (body ignored)"
    sim = validation.get("executed") or validation.get("optimized") or {}
    if "body_frames_in_contact" in sim:
        text += f" (sim: {sim['body_frames_in_contact']} frames in contact)"
    return text
