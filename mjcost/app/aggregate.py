"""A task's recordings in aggregate: success rate, clearance and plan-time distributions, a plot.

What ``report.md`` / ``report.json`` say about a run over many recordings (``[planner]
recordings = "all"``), beside the per-recording table. Only finite values are summarised (no
NaN reaches a report); a recording whose job failed counts against the success rate.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from irl.io import atomic_path

__all__ = ["SUCCESS_STATUSES", "distribution", "aggregate", "aggregate_markdown", "plot_aggregate"]

#: Optimized-trajectory statuses that count as a success (:class:`mjcost.plan.verdict.PlanStatus`).
SUCCESS_STATUSES: frozenset[str] = frozenset({"SUCCESS"})


def distribution(values: Sequence[float]) -> dict[str, float | int] | None:
    """n, mean, min, 5th/50th/95th percentile and max of the finite values (None if none)."""
    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return None
    p5, p50, p95 = np.percentile(x, [5, 50, 95])
    return {
        "n": int(x.size),
        "mean": float(x.mean()),
        "min": float(x.min()),
        "p5": float(p5),
        "median": float(p50),
        "p95": float(p95),
        "max": float(x.max()),
    }


def aggregate(reports: Sequence[Any], n_failed: int) -> dict[str, Any]:
    """The aggregate of the recording reports (optimized trajectories) and the failed jobs."""
    statuses = Counter(str(r.optimized["status"]) for r in reports)
    n = len(reports) + n_failed
    ok = sum(c for s, c in statuses.items() if s in SUCCESS_STATUSES)
    return {
        "recordings": n,
        "planned": len(reports),
        "failed": n_failed,
        "succeeded": ok,
        "success_rate": (ok / n) if n else None,
        "success_statuses": sorted(SUCCESS_STATUSES),
        "statuses": dict(sorted(statuses.items())),
        "min_clearance_m": distribution([r.optimized["min_clearance_m"] for r in reports]),
        "max_penetration_m": distribution([r.optimized["max_penetration_m"] for r in reports]),
        "plan_time_s": distribution([r.optimized["plan_time_s"] for r in reports]),
    }


def aggregate_markdown(agg: dict[str, Any], plot: str | None) -> list[str]:
    """Markdown lines of the aggregate (a summary line and a distribution table)."""
    rate = agg["success_rate"]
    lines = [
        f"**{agg['succeeded']} of {agg['recordings']}** recordings succeeded "
        f"({'–' if rate is None else f'{100 * rate:.1f} %'}; success = "
        f"{', '.join(agg['success_statuses'])}); {agg['failed']} failed to run. "
        "Statuses: " + (", ".join(f"{s} {c}" for s, c in agg["statuses"].items()) or "–") + ".",
        "",
    ]
    rows = [
        ("min clearance [m]", agg["min_clearance_m"], 1.0, ".3f"),
        ("max penetration [mm]", agg["max_penetration_m"], 1000.0, ".1f"),
        ("plan time [ms]", agg["plan_time_s"], 1000.0, ".0f"),
    ]
    if any(d is not None for _, d, _, _ in rows):
        lines += [
            "| optimized | mean | min | 5 % | median | 95 % | max |",
            "|---|---|---|---|---|---|---|",
        ]
        for label, d, scale, fmt in rows:
            if d is None:
                continue
            cells = " | ".join(
                format(d[k] * scale, fmt) for k in ("mean", "min", "p5", "median", "p95", "max")
            )
            lines.append(f"| {label} | {cells} |")
        lines.append("")
    if plot:
        lines += [f"![distributions]({plot})", ""]
    return lines


def plot_aggregate(reports: Sequence[Any], path: str | Path) -> Path | None:
    """Histograms of the optimized min clearance and plan time; None when nothing was planned."""
    if not reports:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    clear = np.asarray([r.optimized["min_clearance_m"] for r in reports], dtype=float)  # [m]
    ms = 1000.0 * np.asarray([r.optimized["plan_time_s"] for r in reports], dtype=float)  # [ms]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.2))
    a.hist(clear[np.isfinite(clear)], bins=20, color="tab:green")
    a.axvline(0.0, color="tab:red", lw=1)
    a.set_xlabel("min clearance of the optimized trajectory [m]")
    a.set_ylabel("recordings")
    b.hist(ms[np.isfinite(ms)], bins=20, color="tab:blue")
    b.set_xlabel("plan time [ms]")
    fig.suptitle(f"{len(reports)} recordings")
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    return Path(path)
