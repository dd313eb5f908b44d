"""mjcost: MuJoCo scenes, costmaps, CHOMP planning, validation and rendering around learned radii.

The names below are the public API (stable; see the API reference, docs/api/); everything else
may change between releases. They load on first use, so ``import mjcost`` does not import MuJoCo.
"""

from __future__ import annotations

from irl._exports import lazy_exports
from mjcost.check.glbackend import configure_gl_backend as _configure_gl_backend

# MuJoCo picks its OpenGL backend when first imported: default to headless EGL (or OSMesa)
# before any mjcost module imports mujoco, unless the user set MUJOCO_GL.
_configure_gl_backend()

#: Public name -> the module that defines it.
_PUBLIC = {
    "MjcostError": "mjcost.errors",
    # a task, end to end
    "Task": "mjcost.app.tasks",
    "TaskSection": "mjcost.app.tasks",
    "IrlSection": "mjcost.app.tasks",
    "CostmapSection": "mjcost.app.tasks",
    "RobotSection": "mjcost.app.tasks",
    "HumanSection": "mjcost.app.tasks",
    "PlannerSection": "mjcost.app.tasks",
    "RenderSection": "mjcost.app.tasks",
    "RunSection": "mjcost.app.tasks",
    "load_task": "mjcost.app.tasks",
    "run_task": "mjcost.app.runner",
    "TaskReport": "mjcost.app.runner",
    # the world and a plan
    "Scenario": "mjcost.plan.scenario",
    "build_scene": "mjcost.sim.build",
    "PlanningProblem": "mjcost.plan.planner",
    "ChompConfig": "mjcost.plan.chomp_types",
    "PlanStatus": "mjcost.plan.verdict",
    "JointLimits": "mjcost.sim.limits",
    # checking and showing it
    "ValidationConfig": "mjcost.check.config",
    "validate_trajectory": "mjcost.check.validate",
    "validate_trajectories": "mjcost.check.validate",
    "RenderConfig": "mjcost.check.config",
    "render_video": "mjcost.check.render",
    "run_stream": "mjcost.live.streaming",
}

__all__ = list(_PUBLIC)

__getattr__, __dir__ = lazy_exports(__name__, _PUBLIC, globals())
