"""mjcost: MuJoCo scenes, costmaps, CHOMP planning, validation and rendering around learned radii.

The names below are the public API (stable; see the README); everything else may change between
releases. They load on first use, so ``import mjcost`` does not import MuJoCo.
"""

from __future__ import annotations

from irl._exports import lazy_exports
from mjcost.glbackend import configure_gl_backend as _configure_gl_backend

# MuJoCo picks its OpenGL backend when first imported: default to headless EGL (or OSMesa)
# before any mjcost module imports mujoco, unless the user set MUJOCO_GL.
_configure_gl_backend()

#: Public name -> the module that defines it.
_PUBLIC = {
    "MjcostError": "mjcost.errors",
    # a task, end to end
    "Task": "mjcost.tasks",
    "TaskSection": "mjcost.tasks",
    "IrlSection": "mjcost.tasks",
    "CostmapSection": "mjcost.tasks",
    "RobotSection": "mjcost.tasks",
    "HumanSection": "mjcost.tasks",
    "PlannerSection": "mjcost.tasks",
    "RenderSection": "mjcost.tasks",
    "RunSection": "mjcost.tasks",
    "load_task": "mjcost.tasks",
    "run_task": "mjcost.runner",
    "TaskReport": "mjcost.runner",
    # the world and a plan
    "Scenario": "mjcost.scenario",
    "build_scene": "mjcost.scene",
    "PlanningProblem": "mjcost.planner",
    "ChompConfig": "mjcost.chomp",
    "PlanStatus": "mjcost.verdict",
    "JointLimits": "mjcost.limits",
    # checking and showing it
    "ValidationConfig": "mjcost.check_config",
    "validate_trajectory": "mjcost.validate",
    "validate_trajectories": "mjcost.validate",
    "RenderConfig": "mjcost.check_config",
    "render_video": "mjcost.render",
    "run_stream": "mjcost.streaming",
}

__all__ = list(_PUBLIC)

__getattr__, __dir__ = lazy_exports(__name__, _PUBLIC, globals())
