"""Building the scene: the room, the arm on its pedestal, the person and the costmaps, compiled.

:func:`build_scene` composes three MJCF files with :class:`mujoco.MjSpec` (each attached under
a frame, not pasted as text): ``models/scene.xml`` (floor, table, lights, cameras), an arm
(``models/arm7.xml`` or a user's MJCF, e.g. a MuJoCo Menagerie robot, checked by
:func:`mjcost.sim.arm_config.load_arm`) on a pedestal, and ``models/human.xml`` (mocap capsule
skeleton). It then adds the costmaps (:func:`mjcost.sim.costmaps.add_costmaps`), re-aims the
cameras (:func:`mjcost.sim.cameras.aim_cameras`), compiles, and wraps the result in a
:class:`mjcost.sim.compiled_scene.Scene`.

Collision bits (``contype``/``conaffinity``): arm 2/1 (no self-collision), world 1/2 (table,
floor, pedestal: touch the arm only), costmaps 1/2 when enabled (touch the arm only,
:data:`mjcost.sim.costmaps.COSTMAP_COLLISION`), human 0/0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import numpy.typing as npt

from mjcost.errors import InvalidParameterError, NameNotFoundError
from mjcost.sim.arm_config import ARM_PREFIX, ArmConfig, load_arm
from mjcost.sim.cameras import aim_cameras
from mjcost.sim.compiled_scene import Scene
from mjcost.sim.costmaps import add_costmaps, task_spheres
from mjcost.sim.mjcf import compile_spec, load_spec, model_path, strip_world_statics
from mjcost.sim.posing import HUMAN_PREFIX
from mjcost.sim.replay import FACING_HUMAN_XY

if TYPE_CHECKING:
    from mjcost.sim.replay import Placement

__all__ = ["ARM_COLLISION", "WORLD_COLLISION", "build_scene"]

#: (contype, conaffinity) of arm geoms: 2 & 1 = 0, so arm links never collide with each other.
ARM_COLLISION = (2, 1)
#: (contype, conaffinity) of static world geoms: they touch the arm, not each other.
WORLD_COLLISION = (1, 2)

# Simulation options taken from the arm file (attaching would otherwise warn and keep the room's).
_ARM_OPTIONS = ("timestep", "integrator", "cone", "impratio", "solver", "iterations")
_PEDESTAL_RADIUS = 0.11  # [m]
_TABLE_OFFSET = (0.35, 0.75)  # [m] table centre in the base frame (forward, left)
_DEFAULT_HUMAN_DISTANCE = FACING_HUMAN_XY[0]  # [m] where cameras look without a placement


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def build_scene(
    radii: Mapping[str, float] | float = 0.5,
    *,
    active: str | None = None,
    arm: ArmConfig | None = None,
    placement: Placement | None = None,
    base_pos: npt.ArrayLike | None = None,
    base_yaw: float | None = None,
    human_xy: npt.ArrayLike | None = None,
    table: bool = True,
    table_xy: npt.ArrayLike | None = None,
    pedestal: bool = True,
    pedestal_height: float | None = None,
    solref: Sequence[float] = (0.1, 1.0),
    solimp: Sequence[float] = (0.0001, 0.9, 0.05, 0.5, 2.0),
    parts: Mapping[str, Mapping[str, float]] | None = None,
) -> Scene:
    """Compose the room, the arm on its pedestal, the human and the costmaps; compile.

    Args:
        radii: Task name -> costmap sphere radius [m], e.g. ``{"A107": 0.5, "A113": 0.2}``; a
            single float makes one task named ``"default"``.
        active: The task whose sphere starts active (default: the first one).
        arm: Which arm to load (default :meth:`ArmConfig.builtin`).
        placement: Take ``base_pos``, ``base_yaw`` and ``human_xy`` from a
            :class:`mjcost.sim.replay.Placement` (explicit keyword values override it).
        base_pos: (3,) [m] arm base position; z is the pedestal height (0: no pedestal).
            Default (0, 0, 0.8).
        base_yaw: Heading of the arm's base x axis [rad] (default 0: facing +x).
        human_xy: (2,) [m] roughly where the human stands; aims the cameras (default 1.2 m in
            front of the base).
        table: Include the table.
        table_xy: (2,) [m] table centre (default 0.35 m in front of and 0.75 m to the left of
            the base).
        pedestal: Stand the arm on a cylinder pedestal of height ``base_pos[2]``; False: the
            arm's frame floats at ``base_pos`` (an arm that brings its own pedestal).
        pedestal_height: [m] the pedestal's height when it is not ``base_pos[2]`` (an arm file
            whose base does not start at its origin).
        solref: Contact solref of the costmap geoms (soft: time constant 0.1 s, damping 1).
        solimp: Contact solimp of the costmap geoms (impedance rising from ~0 to 0.9 over 5 cm
            of penetration, so a penetrating arm is pushed out gently).
        parts: Task name -> {Kinect joint name: radius [m]}: the task's spheres, one per body
            part of the human (e.g. ``{"A107": {"HandRight": 0.5, "Head": 0.7}}``), in that
            order; its first radius replaces ``radii[task]``. Tasks not listed have one sphere
            on the right hand.

    Returns:
        The compiled :class:`Scene`: arm at home, the human in a standing pose at ``human_xy``
        facing the arm (until :meth:`Scene.set_human_frame` replays a recording).

    Raises:
        ModelError: A model file is missing or does not compile.
        NameNotFoundError: The arm's site or a joint name does not exist (lists valid names).
        InvalidParameterError: A radius or position is invalid.
    """
    arm = ArmConfig.builtin() if arm is None else arm
    radii = {"default": float(radii)} if isinstance(radii, (int, float)) else dict(radii)
    if not radii:
        raise InvalidParameterError("radii must name at least one task")
    for task, r in radii.items():
        if not (np.isfinite(r) and r > 0):
            raise InvalidParameterError(f"radius of task {task!r} must be > 0 [m], got {r}")
    if active is not None and active not in radii:
        raise NameNotFoundError("task", active, radii, where="radii")
    spheres = task_spheres(radii, parts)
    if placement is not None:
        base_pos = placement.base_pos if base_pos is None else base_pos
        base_yaw = placement.base_yaw if base_yaw is None else base_yaw
        human_xy = placement.human_xy if human_xy is None else human_xy
    base = np.asarray((0.0, 0.0, 0.8) if base_pos is None else base_pos, dtype=float)
    yaw = 0.0 if base_yaw is None else float(base_yaw)
    if base.shape != (3,) or not np.all(np.isfinite(base)) or base[2] < 0:
        raise InvalidParameterError(f"base_pos must be finite (x, y, z >= 0) [m], got {base}")
    heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    left = np.array([-heading[1], heading[0], 0.0])
    human_xy = base[:2] + _DEFAULT_HUMAN_DISTANCE * heading[:2] if human_xy is None else human_xy
    human = np.r_[np.asarray(human_xy, dtype=float)[:2], 0.0]  # on the floor

    arm_spec, home = load_arm(arm)
    spec = _room(arm_spec)
    top = base[2] if pedestal_height is None else float(pedestal_height)
    _mount_arm(spec, arm_spec, base, yaw, top if pedestal else 0.0)
    _add_human(spec, base, human)
    add_costmaps(spec, spheres, human + (0, 0, 1.2), solref, solimp)
    if table:
        txy = (
            base[:2] + _TABLE_OFFSET[0] * heading[:2] + _TABLE_OFFSET[1] * left[:2]
            if table_xy is None
            else np.asarray(table_xy, dtype=float)[:2]
        )
        spec.body("table").pos = [txy[0], txy[1], 0.0]
        spec.body("table").quat = _yaw_quat(yaw)
    else:
        spec.delete(spec.body("table"))
    aim_cameras(spec, base, human)

    model = compile_spec(spec, "the composed scene")
    scene = Scene(
        spec,
        model,
        arm=arm,
        home=home,
        tasks={t: tuple(p) for t, p in spheres.items()},
        base_pos=base,
        base_yaw=yaw,
    )
    scene.set_active(next(iter(radii)) if active is None else active)
    scene.set_cylinder_enabled(False)
    return scene


def _room(arm_spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """The room (``models/scene.xml``) with the arm file's simulation options (arm7: implicitfast)."""
    spec = load_spec(model_path("scene.xml"), "scene")
    for name in _ARM_OPTIONS:
        setattr(spec.option, name, getattr(arm_spec.option, name))
    return spec


def _mount_arm(
    spec: mujoco.MjSpec, arm_spec: mujoco.MjSpec, base: np.ndarray, yaw: float, pedestal: float
) -> None:
    """Attach the arm (its world statics dropped, collision bits :data:`ARM_COLLISION`) at
    ``base`` (3,) [m] facing ``yaw`` [rad], on a cylinder pedestal ``pedestal`` [m] tall (none
    below 1 mm)."""
    strip_world_statics(arm_spec)
    for geom in arm_spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = ARM_COLLISION
    if pedestal > 1e-3:
        spec.worldbody.add_geom(
            name="pedestal",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[_PEDESTAL_RADIUS, pedestal / 2, 0],
            pos=[base[0], base[1], pedestal / 2],
            rgba=[0.35, 0.35, 0.38, 1],
            contype=WORLD_COLLISION[0],
            conaffinity=WORLD_COLLISION[1],
        )
    frame = spec.worldbody.add_frame(pos=base, quat=_yaw_quat(yaw))
    spec.attach(arm_spec, frame=frame, prefix=ARM_PREFIX)


def _add_human(spec: mujoco.MjSpec, base: np.ndarray, human: np.ndarray) -> None:
    """Attach ``models/human.xml`` standing at ``human`` (3,) [m] facing the arm base, so the
    person is not inside the arm until a replay moves it."""
    human_spec = load_spec(model_path("human.xml"), "human")
    strip_world_statics(human_spec)
    to_base = base[:2] - human[:2]
    human_yaw = float(np.arctan2(to_base[1], to_base[0])) if np.linalg.norm(to_base) > 0 else 0.0
    frame = spec.worldbody.add_frame(pos=human, quat=_yaw_quat(human_yaw))
    spec.attach(human_spec, frame=frame, prefix=HUMAN_PREFIX)
