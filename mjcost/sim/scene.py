"""The MuJoCo scene: arm + replayed human + room, with the human-centred costmap geometry.

One import for the scene's names, each defined in the module of its concept:

* :mod:`mjcost.sim.build`: :func:`build_scene` composes ``models/scene.xml``, the arm on its
  pedestal and ``models/human.xml`` with :class:`mujoco.MjSpec`, adds the costmaps and
  compiles; the collision bits (:data:`ARM_COLLISION`, :data:`WORLD_COLLISION`);
* :mod:`mjcost.sim.arm_config`: :class:`ArmConfig`, which arm file, its end-effector site and
  joints, checked against the file; :mod:`mjcost.sim.mjcf`: :func:`model_path` and MJCF loading;
* :mod:`mjcost.sim.compiled_scene`: :class:`Scene`, the compiled scene with its ids cached,
  switching tasks or radii and posing the person in place (no recompilation);
* :mod:`mjcost.sim.posing`: the person's mocap bodies and a frame's pose;
* :mod:`mjcost.sim.costmaps`: :class:`CostmapSphere`, :func:`sphere_name`, one sphere per task
  (or per body part) and the cylinder baseline, :data:`COSTMAP_COLLISION`;
* :mod:`mjcost.sim.cameras`: aiming the cameras at the arm-human pair, offscreen rendering.
"""

from __future__ import annotations

from mjcost.sim.arm_config import ArmConfig
from mjcost.sim.build import ARM_COLLISION, WORLD_COLLISION, build_scene
from mjcost.sim.compiled_scene import Scene
from mjcost.sim.costmaps import COSTMAP_COLLISION, CostmapSphere, sphere_name
from mjcost.sim.mjcf import model_path

__all__ = [
    "ARM_COLLISION",
    "COSTMAP_COLLISION",
    "WORLD_COLLISION",
    "ArmConfig",
    "CostmapSphere",
    "Scene",
    "build_scene",
    "model_path",
    "sphere_name",
]
