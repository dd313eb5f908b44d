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

# Explicit re-exports (``X as X``, so no ``__all__``): each name is documented once, in its own
# module; with ``__all__`` the API reference would render every object a second time here.
# ruff: noqa: PLC0414
from mjcost.sim.arm_config import ArmConfig as ArmConfig
from mjcost.sim.build import ARM_COLLISION as ARM_COLLISION
from mjcost.sim.build import WORLD_COLLISION as WORLD_COLLISION
from mjcost.sim.build import build_scene as build_scene
from mjcost.sim.compiled_scene import Scene as Scene
from mjcost.sim.costmaps import COSTMAP_COLLISION as COSTMAP_COLLISION
from mjcost.sim.costmaps import CostmapSphere as CostmapSphere
from mjcost.sim.costmaps import sphere_name as sphere_name
from mjcost.sim.mjcf import model_path as model_path
