"""Writing a validation: ``validation.json`` (:func:`validation_report`, atomically) and the plots
``clearance.png``, ``contact_force.png`` and ``query_cost.png`` (:func:`write_validation`)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from irl.io import atomic_path, atomic_write_json
from mjcost.check.validation_result import QUERY_NAMES, ValidationResult
from mjcost.errors import InvalidParameterError
from mjcost.plan.planner import PlanningProblem, trajectory_metrics

__all__ = [
    "plot_clearance",
    "plot_contact_force",
    "plot_query_cost",
    "validation_report",
    "write_validation",
]

_COLOURS = {"optimized": "tab:blue", "initial": "tab:orange"}
_FALLBACK_COLOURS = ("tab:green", "tab:purple", "tab:brown", "tab:gray")


def _rounded(values: np.ndarray, digits: int = 7) -> list[float]:
    return [round(float(v), digits) for v in values]


def validation_report(
    problem: PlanningProblem, results: Mapping[str, ValidationResult]
) -> dict[str, Any]:
    """The JSON-ready content of ``validation.json``.

    For every trajectory: its summary, the planner's metrics of the same waypoints
    (:func:`mjcost.plan.planner.trajectory_metrics`) with their agreement, and per-frame series. Plus
    the costmap query cost over all frames of all trajectories [µs/frame].
    """
    trajectories: dict[str, Any] = {}
    for label, r in results.items():
        planner = trajectory_metrics(problem, r.waypoints)
        trajectories[label] = {
            "summary": r.summary,
            "planner_metrics": planner,
            "agreement": {
                "planner_min_clearance_m": planner["min_clearance_m"],
                "waypoint_min_clearance_m": r.summary["waypoint_min_clearance_m"],
                "abs_difference_m": abs(
                    planner["min_clearance_m"] - r.summary["waypoint_min_clearance_m"]
                ),
                "tracking_effect_m": r.summary["simulated_min_clearance_m"]
                - r.summary["kinematic_min_clearance_m"],
            },
            "frames": {
                "time_s": _rounded(r.times, 6),
                "clearance_kinematic_m": _rounded(r.clearance_kinematic),
                "clearance_sim_m": _rounded(r.clearance_sim),
                "cylinder_clearance_kinematic_m": _rounded(r.cylinder_clearance_kinematic),
                "contact_force_n": _rounded(r.contact_force, 5),
                "body_clearance_sim_m": None
                if r.body_clearance is None
                else _rounded(r.body_clearance.min(axis=1)),
                "tracking_error_rad": _rounded(r.tracking_error),
                "waypoint_frames": [int(i) for i in r.waypoint_frames],
            },
        }
    first = next(iter(results.values()))
    pooled = {k: np.concatenate([r.query_us[k] for r in results.values()]) for k in first.query_us}
    cost: dict[str, Any] = {
        k: {"mean": float(v.mean()), "median": float(np.median(v))} for k, v in pooled.items()
    }
    cost["cylinder_over_sphere_points"] = (
        cost["cylinder_points"]["median"] / cost["sphere_points"]["median"]
    )
    cost["cylinder_over_sphere_geoms"] = (
        cost["cylinder_geoms"]["median"] / cost["sphere_geoms"]["median"]
    )
    cost["frames"] = int(len(pooled["sphere_points"]))
    return {
        "task": problem.scene.active,
        "radius_m": float(problem.radius),
        "penetration_tolerance_m": first.penetration_tolerance,
        "mode": first.mode,
        "timestep_s": first.timestep,
        "waypoints": int(problem.n),
        "trajectories": trajectories,
        "query_cost_us_per_frame": cost,
    }


def _colour(label: str, i: int) -> str:
    return _COLOURS.get(label, _FALLBACK_COLOURS[i % len(_FALLBACK_COLOURS)])


def _save(fig: Any, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    return path


def plot_clearance(results: Mapping[str, ValidationResult], path: str | Path) -> Path:
    """Clearance over time: learned sphere (simulated and kinematic) and cylinder baseline.

    The costmap boundary is drawn at 0 and the penetration tolerance below it.
    """
    from matplotlib.figure import Figure

    first = next(iter(results.values()))
    tol = first.penetration_tolerance
    fig = Figure(figsize=(9.0, 6.4), layout="constrained")
    ax, ax_cyl = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    for i, (label, r) in enumerate(results.items()):
        c = _colour(label, i)
        ax.plot(
            r.times,
            r.clearance_sim,
            color=c,
            lw=2,
            label=f"{label}, simulated (min {r.summary['simulated_min_clearance_m']:+.3f} m)",
        )
        ax.plot(r.times, r.clearance_kinematic, color=c, lw=1, ls="--", label=f"{label}, planned")
        wp = r.waypoint_frames
        ax.plot(r.times[wp], r.clearance_kinematic[wp], "o", color=c, ms=3)
        ax_cyl.plot(
            r.times,
            r.cylinder_clearance_kinematic,
            color=c,
            lw=1.5,
            label=f"{label} (min {r.summary['cylinder_min_clearance_m']:+.3f} m)",
        )
    for a in (ax, ax_cyl):
        lo, hi = a.get_ylim()
        a.axhspan(min(lo, -2 * tol), 0.0, color="tab:red", alpha=0.08, lw=0)
        a.axhline(0.0, color="tab:red", lw=1.2)
        a.set_ylim(min(lo, -2 * tol), hi)
        a.grid(alpha=0.3)
    ax.axhline(-tol, color="tab:red", lw=1, ls=":")
    x0 = first.times[0]
    ax.annotate(
        f"costmap boundary (sphere r = {first.radius:.2f} m)",
        (x0, 0.0),
        xytext=(4, 3),
        textcoords="offset points",
        color="tab:red",
        fontsize=8,
        bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 1},
    )
    ax.annotate(
        f"penetration tolerance {tol * 1000:.0f} mm",
        (x0, -tol),
        xytext=(4, -11),
        textcoords="offset points",
        color="tab:red",
        fontsize=8,
        bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 1},
    )
    ax.set_ylabel("clearance to the learned sphere [m]")
    ax.set_title("Arm clearance to the costmap (negative = inside); dots: planner waypoints")
    ax.legend(fontsize=8, loc="upper right")
    ax_cyl.set_ylabel("cylinder baseline [m]")
    ax_cyl.set_xlabel("time [s]")
    ax_cyl.legend(fontsize=8, loc="upper right")
    return _save(fig, Path(path))


def plot_contact_force(results: Mapping[str, ValidationResult], path: str | Path) -> Path:
    """Contact force with the costmap sphere and tracking error over time."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 5.2), layout="constrained")
    ax_f, ax_e = fig.subplots(2, 1, sharex=True)
    for i, (label, r) in enumerate(results.items()):
        c = _colour(label, i)
        ax_f.plot(
            r.times,
            r.contact_force,
            color=c,
            lw=1.5,
            label=f"{label} (max {r.summary['max_contact_force_n']:.1f} N)",
        )
        ax_e.plot(
            r.times,
            r.tracking_error * 1000.0,
            color=c,
            lw=1.5,
            label=f"{label} (max {r.summary['max_tracking_error_rad'] * 1000:.1f} mrad)",
        )
    first = next(iter(results.values()))
    ax_f.set_title(f"Soft contact with the costmap sphere ({first.mode} playback)")
    ax_f.set_ylabel("normal contact force [N]")
    ax_e.set_ylabel("tracking error [mrad]")
    ax_e.set_title("Tracking error max over joints |q_sim - q_ref|", fontsize=10)
    ax_e.set_xlabel("time [s]")
    for a in (ax_f, ax_e):
        a.grid(alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    return _save(fig, Path(path))


def plot_query_cost(results: Mapping[str, ValidationResult], path: str | Path) -> Path:
    """Per-frame cost of the sphere and the cylinder queries (box plot, log scale)."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    keys = QUERY_NAMES
    pooled = [np.concatenate([r.query_us[k] for r in results.values()]) for k in keys]
    fig = Figure(figsize=(9.0, 4.0), layout="constrained")
    ax = fig.subplots()
    ax.boxplot(pooled, showfliers=False, widths=0.4)
    ticks = {
        "sphere_points": "sphere\n(body points)",
        "cylinder_points": "cylinder\n(body points)",
        "cylinder_fit": "cylinder fit\n(part of it)",
        "sphere_geoms": "sphere\n(mj_geomDistance)",
        "cylinder_geoms": "cylinder\n(mj_geomDistance)",
        "kinematics": "arm kinematics\n(shared)",
    }
    ax.set_xticks(range(1, len(keys) + 1), [ticks[k] for k in keys], fontsize=8)
    for i, v in enumerate(pooled, start=1):
        ax.annotate(
            f"{np.median(v):.1f} µs",
            (i + 0.22, np.median(v)),
            xytext=(3, 0),
            textcoords="offset points",
            fontsize=8,
            va="center",
        )
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_ylabel("µs per frame")
    ax.set_title("Costmap query cost per frame: learned sphere vs cylinder baseline")
    ax.grid(alpha=0.3, axis="y")
    return _save(fig, Path(path))


def write_validation(
    out: str | Path, problem: PlanningProblem, results: Mapping[str, ValidationResult]
) -> dict[str, Path]:
    """Write ``validation.json`` and the plots into the directory ``out``.

    Returns:
        ``{"validation": ..., "clearance": ..., "contact_force": ..., "query_cost": ...}``.
    """
    if not results:
        raise InvalidParameterError("no validation results to write")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {
        "validation": atomic_write_json(
            out / "validation.json", validation_report(problem, results)
        ),
        "clearance": plot_clearance(results, out / "clearance.png"),
        "contact_force": plot_contact_force(results, out / "contact_force.png"),
        "query_cost": plot_query_cost(results, out / "query_cost.png"),
    }
    return {k: Path(v) for k, v in files.items()}
