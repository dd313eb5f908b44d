"""Which row of :data:`irl.ranges.RANGES` each command-line option and task-file key obeys.

Written once and used in two places: :func:`apply_option_ranges` wraps the ``type`` of every
listed option when the CLI builds its parser (a value out of range is an argparse error: one
line naming the option, exit code 2, before any work), and :func:`check_task_ranges` runs
inside the task loader (so ``mjcost run --check`` runs exactly the checks the run does).
No MuJoCo import: the CLI reads this before it has chosen an OpenGL backend.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from irl.ranges import violation

__all__ = ["OPTION_RANGES", "TASK_RANGES", "apply_option_ranges", "check_task_ranges"]

#: Option -> row of :data:`irl.ranges.RANGES` (the same option means the same in every command).
OPTION_RANGES: dict[str, str] = {
    "--recordings": "recordings",
    "--jobs": "jobs",
    "--radius": "radius_m",
    "--z": "grid_step_m",
    "--demos": "demos",
    "--threshold": "threshold",
    "--seed": "seed",
    "--bootstrap": "bootstrap",
    "--feature-rate": "rate_hz",
    "--robot-body": "body_index",
    "--velocity-limit": "velocity_limit",
    "--acceleration-limit": "acceleration_limit",
    "--jerk-limit": "jerk_limit",
    "--start": "joint_rad",
    "--goal-q": "joint_rad",
    "--goal-xyz": "goal_m",
    "--human-xy": "offset_m",
    "--waypoints": "waypoints",
    "--goal-tolerance": "tolerance_m",
    "--tolerance": "penetration_tolerance_m",
    "--fps": "video_fps",
    "--sheet-frames": "sheet_frames",
    "--rate": "replan_rate_hz",
    "--budget-ms": "budget_ms",
    "--horizon-s": "horizon_s",
    "--frame": "frame_index",
    "--spread": "spread_m",
    "--closer": "probability",
    "--jitter-spurious": "probability",
    "--teleport-spurious": "probability",
    "--tilt": "angle_deg",
    "--camera-pitch": "angle_deg",
    "--cameras": "cameras",
    "--foot-glitch": "probability",
    "--lean": "lean_deg",
    "--base-yaw-offset": "yaw_rad",
    "--body-margin": "body_margin_m",
}

#: (section, key) -> row of :data:`irl.ranges.RANGES`. A list value is checked element-wise.
TASK_RANGES: dict[tuple[str, str], str] = {
    ("data", "feature_rate"): "rate_hz",
    ("features", "z"): "grid_step_m",
    ("irl", "threshold"): "threshold",
    ("irl", "max_iter"): "irl_iterations",
    ("irl", "bootstrap"): "bootstrap",
    ("irl", "seed"): "seed",
    ("costmap", "radius"): "radius_m",
    ("robot", "start"): "joint_rad",
    ("robot", "velocity_limit"): "velocity_limit",
    ("robot", "acceleration_limit"): "acceleration_limit",
    ("robot", "jerk_limit"): "jerk_limit",
    ("robot", "base_yaw_offset"): "yaw_rad",
    ("human", "body_margin"): "body_margin_m",
    ("human", "base_height_offset"): "offset_m",
    ("human", "human_xy"): "offset_m",
    ("human", "base_height"): "length_m",
    ("planner", "waypoints"): "waypoints",
    ("planner", "recordings"): "recordings",
    ("planner", "smoothness_weight"): "weight",
    ("planner", "costmap_weight"): "weight",
    ("planner", "static_weight"): "weight",
    ("planner", "clearance"): "clearance_m",
    ("planner", "max_iter"): "chomp_iterations",
    ("planner", "seed"): "seed",
    ("planner", "goal_tolerance"): "tolerance_m",
    ("render", "size"): "pixels",
    ("render", "fps"): "video_fps",
    ("run", "jobs"): "jobs",
}

#: Joints of the built-in arm (a per-joint limit list must have this many values).
_BUILTIN_JOINTS = 7


def _ranged(kind: str, inner: Callable[[str], Any]) -> Callable[[str], Any]:
    def parse(text: str) -> Any:
        value = inner(text)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            problem = violation(kind, value)
            if problem is not None:
                raise argparse.ArgumentTypeError(problem)
        return value

    parse.__name__ = getattr(inner, "__name__", "value")  # argparse names the type on errors
    return parse


def apply_option_ranges(parser: argparse.ArgumentParser) -> None:
    """Wrap the ``type`` of every option of every subcommand listed in :data:`OPTION_RANGES`."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                apply_option_ranges(sub)
            continue
        kind = next((OPTION_RANGES[o] for o in action.option_strings if o in OPTION_RANGES), None)
        if kind is not None and callable(action.type):
            action.type = _ranged(kind, action.type)


def check_task_ranges(task: Any, where: str) -> str | None:
    """The first out-of-range key of a task as a one-line message (None: all valid)."""
    for (section, key), kind in TASK_RANGES.items():
        value = getattr(getattr(task, section), key)
        if value is None or isinstance(value, str):
            continue  # unset, or a word ("all", "home") the loader checks itself
        values = value if isinstance(value, (tuple, list)) else (value,)
        for v in values:
            problem = violation(kind, v)
            if problem is not None:
                return f"{where}: {section}.{key}: {problem}"
    robot = task.robot
    n_joints = _BUILTIN_JOINTS if robot.model == "builtin" else len(robot.joints)
    for key in ("velocity_limit", "acceleration_limit", "jerk_limit"):
        value = getattr(robot, key)
        if isinstance(value, tuple) and len(value) not in (1, n_joints):
            return (
                f"{where}: robot.{key} has {len(value)} values; valid: 1 (all joints) or "
                f"{n_joints} (one per joint)"
            )
    if isinstance(robot.start, tuple) and len(robot.start) != n_joints:
        return f"{where}: robot.start has {len(robot.start)} values; valid: {n_joints} [rad]"
    if any(v % 2 for v in task.render.size):
        return (
            f"{where}: render.size: {list(task.render.size)}; valid: even numbers (H.264 yuv420p)"
        )
    if isinstance(robot.goal, dict) and "q" in robot.goal and len(robot.goal["q"]) != n_joints:
        return f"{where}: robot.goal.q has {len(robot.goal['q'])} values; valid: {n_joints}"
    return None
