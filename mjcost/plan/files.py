"""The plan directory: what ``mjcost plan`` writes and ``mjcost render`` / ``mjcost run`` read.

``DIR/scenario.json``  the :class:`mjcost.plan.scenario.Scenario` (recording, radius, arm, grid)
``DIR/trajectory.npz`` ``t`` (n,) [s], ``q`` (n, d) [rad] optimized, ``q_init`` (n, d) initial,
                       ``t_exec`` (n,) [s] when the arm passes each waypoint at the executed
                       timing, ``t_dense`` (T,) [s] and ``q_dense`` (T, d) [rad] the executed
                       trajectory sampled on its dense check grid, ``qd_dense`` and
                       ``qdd_dense`` (T, d) its velocities and accelerations
``DIR/metrics.json``   metrics of the initial and optimized trajectories (``optimized.status``
                       is the plan's :class:`mjcost.plan.verdict.PlanStatus`, ``status_message`` why),
                       goal handling, the joint limits, and the optimizer's per-iteration log

Every file is written atomically, and nothing is written before every file's content is ready
(a value that cannot be written, e.g. a non-finite number, fails before the first file).
Non-finite numbers in metrics are written as ``null``.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from irl.io import atomic_path, atomic_write_json
from mjcost.errors import InvalidParameterError
from mjcost.plan.planner import PlanOutcome
from mjcost.plan.scenario import Scenario

__all__ = ["PlanFiles", "write_plan_dir", "read_plan_dir", "finite_json"]


def finite_json(value: Any) -> Any:
    """``value`` with every non-finite float (and numpy scalar) replaced by None, for JSON."""
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


@dataclasses.dataclass(frozen=True, eq=False)
class PlanFiles:
    """Contents of a plan directory.

    Attributes:
        directory: The directory.
        scenario: What was planned.
        times: (n,) [s] time grid.
        optimized: (n, d) [rad] optimized trajectory.
        initial: (n, d) [rad] initial trajectory.
        metrics: The parsed ``metrics.json``.
    """

    directory: Path
    scenario: Scenario
    times: np.ndarray
    optimized: np.ndarray
    initial: np.ndarray
    metrics: dict[str, Any]


def write_plan_dir(
    out: str | Path,
    scenario: Scenario,
    outcome: PlanOutcome,
    *,
    arm: Mapping[str, Any] | None = None,
) -> dict[str, Path]:
    """Write scenario.json, trajectory.npz and metrics.json to ``out`` (``arm``: the arm's
    mount, home, inferred names and limit sources, as metrics.json's ``"arm"``)."""
    out = Path(out)
    files = {
        "scenario": out / "scenario.json",
        "trajectory": out / "trajectory.npz",
        "metrics": out / "metrics.json",
    }
    t_dense, q_dense, qd_dense, qdd_dense = outcome.timing.dense()
    arrays = {
        "t": outcome.times,
        "q": outcome.optimized,
        "q_init": outcome.initial,
        "t_exec": outcome.timing.waypoint_times,
        "t_dense": t_dense,
        "q_dense": q_dense,
        "qd_dense": qd_dense,
        "qdd_dense": qdd_dense,
    }
    for name, a in arrays.items():
        if not np.all(np.isfinite(a)):
            raise InvalidParameterError(f"{files['trajectory']}: {name} has non-finite values")
    metrics = {
        "initial": outcome.metrics["initial"],
        "optimized": outcome.metrics["optimized"],
        "success": outcome.verdict.success,
        "limits": outcome.limits.summary(),
        "limits_source": outcome.limits.summary()["limits_source"],
        "arm": dict(arm or {}),
        "goal": outcome.goal.summary(),
        "radius_m": scenario.radius,
        "task": scenario.active_task,
        "waypoints": int(len(outcome.times)),
        "dt_s": float(outcome.times[1] - outcome.times[0]),
        "chomp_log": [
            {
                "iteration": e.iteration,
                "cost": e.objective,
                "smoothness": e.smoothness,
                "obstacle": e.obstacle,
                "max_penetration_m": e.max_penetration,
                "accepted": e.accepted,
            }
            for e in outcome.chomp.log
        ],
    }
    metrics = finite_json(metrics)
    json.dumps(metrics, allow_nan=False)  # fails here, before anything is written
    out.mkdir(parents=True, exist_ok=True)
    scenario.save(files["scenario"])
    with atomic_path(files["trajectory"]) as tmp:
        np.savez(tmp, **arrays)  # type: ignore[arg-type]  # the stubs read **arrays as allow_pickle
    atomic_write_json(files["metrics"], metrics)
    return files


def read_plan_dir(directory: str | Path) -> PlanFiles:
    """Read a plan directory written by :func:`write_plan_dir`.

    Raises:
        InvalidParameterError: A file is missing or malformed; the message names it.
    """
    d = Path(directory)
    if not d.is_dir():
        raise InvalidParameterError(f"plan directory {d} does not exist (run `mjcost plan` first)")
    scenario = Scenario.load(d / "scenario.json")
    traj = d / "trajectory.npz"
    try:
        with np.load(traj) as z:
            times, q, q_init = z["t"], z["q"], z["q_init"]
    except FileNotFoundError as exc:
        raise InvalidParameterError(f"{traj} is missing") from exc
    except (KeyError, ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise InvalidParameterError(
            f"{traj} is not a trajectory file with t, q, q_init (damaged or truncated?): {exc}"
        ) from exc
    if not all(np.all(np.isfinite(a)) for a in (times, q, q_init)):
        raise InvalidParameterError(f"{traj}: t, q and q_init must be finite")
    if q.shape != q_init.shape or q.shape[0] != times.shape[0]:
        raise InvalidParameterError(
            f"{traj}: t {times.shape}, q {q.shape} and q_init {q_init.shape} disagree"
        )
    metrics_path = d / "metrics.json"
    try:
        metrics = json.loads(metrics_path.read_text())
    except FileNotFoundError:
        metrics = {}
    except json.JSONDecodeError as exc:
        raise InvalidParameterError(f"{metrics_path}:{exc.lineno}: not valid JSON") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidParameterError(f"{metrics_path} cannot be read: {exc}") from exc
    return PlanFiles(d, scenario, times, q, q_init, metrics)
