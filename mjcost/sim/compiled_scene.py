"""The compiled scene as one object: its ids cached once, the arm's state, in-place switches.

:class:`Scene` (made by :func:`mjcost.sim.build.build_scene`) holds the spec, the model and its
own ``MjData``, caches every id the planner, the validation and the renderer need, and
delegates: posing the person to :mod:`mjcost.sim.posing`, the costmap spheres and the cylinder
to :mod:`mjcost.sim.costmaps`, rendering to :mod:`mjcost.sim.cameras`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import numpy.typing as npt

from mjcost.errors import InvalidParameterError
from mjcost.sim import costmaps, posing
from mjcost.sim.arm_config import ARM_PREFIX, ArmConfig, arm_bodies, position_servos
from mjcost.sim.cameras import Renderers
from mjcost.sim.costmaps import CostmapSphere
from mjcost.sim.skeleton import SpineCylinder, bone_poses, spine_cylinder

if TYPE_CHECKING:
    from mjcost.sim.replay import HumanTrajectory

__all__ = ["Scene"]


class Scene:
    """A compiled arm + human + costmap scene with cached ids (built by :func:`build_scene`).

    Arrays over arm joints follow ``arm_joint_names`` order; ``n`` = number of arm joints.

    Attributes:
        spec: The :class:`mujoco.MjSpec` the model was compiled from (kept in sync with radius
            edits; ``spec.to_xml()`` writes the scene).
        model: The compiled model. Shared by every user of the scene; do not recompile it.
        data: The scene's own state (what :meth:`forward` and :meth:`render` use). Distance
            queries (:class:`mjcost.sim.distance.ArmDistance`) use a separate ``MjData``.
        arm: The :class:`ArmConfig` the arm came from.
        arm_joint_names: (n,) full joint names in the scene (prefixed ``arm/``).
        arm_joint_ids, arm_qpos_adr, arm_dof_adr: (n,) int joint ids, qpos and dof addresses.
        arm_actuator_ids: (n,) int id of the position servo driving each joint (-1 if none:
            no actuator, or a motor or velocity actuator).
        joint_limits: (n, 2) [rad or m] lower/upper limits (+-inf where unlimited).
        home_q: (n,) home configuration.
        ee_site_id, ee_body_id: End-effector site and the body carrying it.
        arm_body_ids: Bodies of the arm subtree (root first).
        hand_body_id, hand_mocap_id: The human's right-hand mocap body and its mocap index.
        human_joint_mocap_ids: (25,) mocap index of every Kinect joint's body.
        human_bone_mocap_ids, human_bone_geom_ids: (24,) mocap index and capsule geom of bones.
        costmap_geom_ids, costmap_site_ids: Task name -> id of its (first) sphere geom / site.
        costmap_spheres: Task name -> its :class:`CostmapSphere` s (one per body part).
        cylinder_geom_id, cylinder_site_id, cylinder_mocap_id: The cylinder baseline.
        cameras: Camera names.
        base_pos: (3,) [m] arm base (pedestal top) in world; ``base_yaw`` [rad] its heading.
    """

    def __init__(
        self,
        spec: mujoco.MjSpec,
        model: mujoco.MjModel,
        *,
        arm: ArmConfig,
        home: np.ndarray,
        tasks: Mapping[str, Sequence[str]],
        base_pos: np.ndarray,
        base_yaw: float,
    ) -> None:
        self.spec = spec
        self.model = model
        self.data = mujoco.MjData(model)
        self.arm = arm
        m = model
        self.arm_joint_names = tuple(ARM_PREFIX + n for n in arm.joints)
        self.arm_joint_ids = np.array([m.joint(n).id for n in self.arm_joint_names])
        self.arm_qpos_adr = m.jnt_qposadr[self.arm_joint_ids].copy()
        self.arm_dof_adr = m.jnt_dofadr[self.arm_joint_ids].copy()
        limited = m.jnt_limited[self.arm_joint_ids].astype(bool)
        self.joint_limits = np.where(
            limited[:, None], m.jnt_range[self.arm_joint_ids], (-np.inf, np.inf)
        )
        self.home_q = np.asarray(home, dtype=float).copy()
        self.arm_actuator_ids = position_servos(m, self.arm_joint_ids)
        self.ee_site_id = int(m.site(ARM_PREFIX + arm.ee_site).id)
        self.ee_body_id = int(m.site_bodyid[self.ee_site_id])
        self.arm_body_ids = arm_bodies(m, self.ee_body_id)
        self._human = posing.human_bodies(m)
        self.hand_body_id = self._human.hand_body_id
        self.hand_mocap_id = self._human.hand_mocap_id
        self.human_joint_mocap_ids = self._human.joint_mocap_ids
        self.human_bone_mocap_ids = self._human.bone_mocap_ids
        self.human_bone_geom_ids = self._human.bone_geom_ids
        self.costmap_spheres = costmaps.sphere_table(m, tasks)
        self.costmap_geom_ids = {t: s[0].geom_id for t, s in self.costmap_spheres.items()}
        self.costmap_site_ids = {t: s[0].site_id for t, s in self.costmap_spheres.items()}
        self._cylinder = costmaps.cylinder_ids(m)
        self.cylinder_geom_id = self._cylinder.geom_id
        self.cylinder_site_id = self._cylinder.site_id
        self.cylinder_mocap_id = self._cylinder.mocap_id
        self.cameras = tuple(m.camera(i).name for i in range(m.ncam))
        self.base_pos = np.asarray(base_pos, dtype=float).copy()
        self.base_yaw = float(base_yaw)
        self._active: str | None = None
        self._cylinder_enabled = False
        self._renderers = Renderers(m, self.cameras)
        self.reset()

    # ----------------------------------------------------------------------------- arm state
    @property
    def n_arm(self) -> int:
        """Number of arm joints n."""
        return len(self.arm_joint_ids)

    def arm_q(self) -> np.ndarray:
        """(n,) current arm joint positions of :attr:`data`."""
        return self.data.qpos[self.arm_qpos_adr].copy()

    def set_arm_q(self, q: npt.ArrayLike, *, ctrl: bool = True) -> None:
        """Set the arm joint positions (and, by default, the servo targets) of :attr:`data`.

        Args:
            q: (n,) joint positions.
            ctrl: Also set the position actuators' targets to ``q`` so a simulation holds it.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_arm,):
            raise InvalidParameterError(f"q must have shape ({self.n_arm},), got {q.shape}")
        self.data.qpos[self.arm_qpos_adr] = q
        if ctrl:
            has = self.arm_actuator_ids >= 0
            self.data.ctrl[self.arm_actuator_ids[has]] = q[has]

    def ee_pos(self) -> np.ndarray:
        """(3,) [m] end-effector site position in :attr:`data` (after :meth:`forward`)."""
        return self.data.site_xpos[self.ee_site_id].copy()

    def reset(self) -> None:
        """Reset :attr:`data`: arm at home, zero velocities, then :meth:`forward`."""
        mujoco.mj_resetData(self.model, self.data)
        self.set_arm_q(self.home_q)
        self.forward()

    def forward(self) -> None:
        """``mj_forward`` on :attr:`data` (kinematics, cameras, lights: needed before rendering)."""
        mujoco.mj_forward(self.model, self.data)

    # ----------------------------------------------------------------------------- costmaps
    @property
    def tasks(self) -> tuple[str, ...]:
        """Names of the tasks whose spheres the scene holds."""
        return tuple(self.costmap_geom_ids)

    @property
    def active(self) -> str | None:
        """The active task (its sphere is drawn and collides with the arm), or ``None``."""
        return self._active

    @property
    def active_radius(self) -> float:
        """Radius [m] of the active task's sphere.

        Raises:
            InvalidParameterError: No task is active.
        """
        if self._active is None:
            raise InvalidParameterError(
                f"no costmap sphere is active; call set_active with one of {list(self.tasks)}"
            )
        return self.radius(self._active)

    def radius(self, task: str) -> float:
        """Radius [m] of a task's sphere (active or not)."""
        return float(self.model.geom_size[self._geom(task), 0])

    @property
    def radii(self) -> dict[str, float]:
        """Task name -> sphere radius [m]."""
        return {t: self.radius(t) for t in self.tasks}

    def _geom(self, task: str) -> int:
        return costmaps.spheres_of(self.costmap_spheres, task)[0].geom_id

    @property
    def active_spheres(self) -> tuple[CostmapSphere, ...]:
        """The active task's spheres (empty when no task is active)."""
        return () if self._active is None else self.costmap_spheres[self._active]

    def sphere_radii(self, task: str | None = None) -> np.ndarray:
        """(S,) [m] radii of a task's spheres (default: the active task's), in sphere order."""
        spheres = self.active_spheres if task is None else self.costmap_spheres[task]
        return np.array([self.model.geom_size[s.geom_id, 0] for s in spheres], dtype=float)

    def set_active(self, task: str | None) -> None:
        """Make one task's sphere the active costmap (``None``: no sphere), hiding the others.

        Only model fields are edited (collision bits, site group and colour): no recompilation.
        """
        if task is not None:
            self._geom(task)
        costmaps.activate(self.model, self.spec, self.costmap_spheres, task)
        self._active = task

    def set_radius(self, task: str, radius: float, *, part: str | None = None) -> None:
        """Change a task's sphere radius [m] in place (geom size, bounding radius/box, site).

        Args:
            task: The task.
            radius: New radius [m].
            part: Which of the task's spheres (default: its first, the right hand's).

        Raises:
            InvalidParameterError: The radius is not a positive finite number.
            NameNotFoundError: Unknown task or part.
        """
        sphere = costmaps.find_sphere(self.costmap_spheres, task, part)
        costmaps.resize_sphere(self.model, self.spec, sphere, radius)

    @property
    def cylinder_enabled(self) -> bool:
        """Whether the cylinder baseline is drawn and collides with the arm."""
        return self._cylinder_enabled

    def set_cylinder_enabled(self, enabled: bool) -> None:
        """Switch the cylinder baseline costmap on or off (independent of the spheres)."""
        costmaps.show_cylinder(self.model, self._cylinder, enabled)
        self._cylinder_enabled = bool(enabled)

    def set_cylinder(self, cylinder: SpineCylinder, k: int | None = None) -> None:
        """Place the cylinder baseline (pose and size); ``k`` indexes a batch of cylinders."""
        c = cylinder if k is None else cylinder[k]
        costmaps.place_cylinder(self.model, self.data, self._cylinder, c)

    # ----------------------------------------------------------------------------- human
    def set_human_pose(self, joints: npt.ArrayLike) -> None:
        """Pose the human from world joint positions (bones and cylinder follow).

        Args:
            joints: (25, 3) [m] world positions of the Kinect joints (finite).
        """
        joints = posing.check_joints(joints)
        b = bone_poses(joints)
        posing.pose_human(self.model, self.data, self._human, joints, b.pos, b.quat, b.half_length)
        self.set_cylinder(spine_cylinder(joints))

    def set_human_frame(self, trajectory: HumanTrajectory, k: int) -> None:
        """Pose the human (and the cylinder baseline) at sample ``k`` of a replayed trajectory."""
        b = trajectory.bones
        posing.pose_human(
            self.model,
            self.data,
            self._human,
            trajectory.joints[k],
            b.pos[k],
            b.quat[k],
            b.half_length[k],
        )
        self.set_cylinder(trajectory.cylinder, k)

    def hand_pos(self) -> np.ndarray:
        """(3,) [m] the human's right hand (costmap sphere centre) in :attr:`data`."""
        return self.data.mocap_pos[self.hand_mocap_id].copy()

    # ----------------------------------------------------------------------------- rendering
    def render(
        self,
        camera: str,
        *,
        width: int,
        height: int,
        scene_option: mujoco.MjvOption | None = None,
    ) -> np.ndarray:
        """Render :attr:`data` from a named camera (call :meth:`forward` first).

        Returns:
            (height, width, 3) uint8 RGB image.

        Raises:
            NameNotFoundError: Unknown camera; the message lists the scene's cameras.
        """
        return self._renderers.render(
            self.data, camera, width=width, height=height, scene_option=scene_option
        )

    def close(self) -> None:
        """Release the renderers' OpenGL contexts."""
        self._renderers.close()

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
