"""The planner's named choices (no MuJoCo import: the CLI and the task files read them).

The first entry of each tuple is the default.
"""

from __future__ import annotations

__all__ = ["INIT_METHODS", "GOAL_POLICIES"]

#: How the initial trajectory is made: follow the demonstrator's hand by IK ("retarget") or a
#: straight line in joint space ("line").
INIT_METHODS = ("retarget", "line")
#: What happens to a goal inside the costmap: move it to the sphere's surface ("project") or
#: keep it and report the plan as failing ("keep").
GOAL_POLICIES = ("project", "keep")
