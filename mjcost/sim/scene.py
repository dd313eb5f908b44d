"""The MuJoCo scene: arm + replayed human + room, with the human-centred costmap geometry.

:func:`build_scene` composes three MJCF files with :class:`mujoco.MjSpec` (each attached under
a frame, not pasted as text): ``models/scene.xml`` (floor, table, lights, cameras), an arm
(``models/arm7.xml`` or a user's MJCF, e.g. a MuJoCo Menagerie robot) on a pedestal, and
``models/human.xml`` (mocap capsule skeleton). It then adds the costmaps:

* one sphere per task on the human's right hand (mocap body ``human_hand_right``), each as a
  site ``costmap_<task>`` (drawn translucent green, used for distance queries) and a soft-contact
  geom ``costmap_<task>`` that touches only the arm; exactly one task is active at a time, the
  others are hidden and collide with nothing. With ``parts`` a task has one sphere per body part
  instead (each on that joint's mocap body; the first is ``costmap_<task>``, the others
  ``costmap_<task>_<Joint>``), all switched on and off together;
* the paper's cylinder baseline (``costmap_cylinder``): a cylinder around the spine from
  SpineBase to Head whose radius is the hand's horizontal reach from SpineMid; off by default.

Collision bits (``contype``/``conaffinity``): arm 2/1 (no self-collision), world 1/2 (table,
floor, pedestal: touch the arm only), costmaps 1/2 when enabled (touch the arm only), human 0/0.

The returned :class:`Scene` caches every id the planner, the validation and the renderer need and
switches tasks or radii by editing the compiled model in place (no recompilation).
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import numpy.typing as npt

from irl.data.recording import JOINT_NAMES, N_JOINTS, joint_index
from mjcost.errors import InvalidParameterError, ModelError, NameNotFoundError
from mjcost.sim.replay import FACING_HUMAN_XY
from mjcost.sim.skeleton import (
    BONE_BODY_NAMES,
    JOINT_BODY_NAMES,
    SpineCylinder,
    bone_poses,
    spine_cylinder,
)

if TYPE_CHECKING:
    from mjcost.sim.replay import HumanTrajectory, Placement

__all__ = [
    "ARM_COLLISION",
    "COSTMAP_COLLISION",
    "WORLD_COLLISION",
    "ArmConfig",
    "CostmapSphere",
    "Scene",
    "build_scene",
    "model_path",
]

_log = logging.getLogger(__name__)

#: (contype, conaffinity) of arm geoms: 2 & 1 = 0, so arm links never collide with each other.
ARM_COLLISION = (2, 1)
#: (contype, conaffinity) of static world geoms: they touch the arm, not each other.
WORLD_COLLISION = (1, 2)
#: (contype, conaffinity) of an enabled costmap geom: touches the arm, not the world.
COSTMAP_COLLISION = (1, 2)

_ARM_PREFIX = "arm/"
_HUMAN_PREFIX = "human_"
_SPHERE_RGBA = (0.1, 0.8, 0.2, 0.3)  # translucent green
_CYLINDER_RGBA = (0.95, 0.55, 0.1, 0.25)  # translucent orange
_VISIBLE_GROUP = 2  # drawn by default (site/geom groups 0-2 are)
_HIDDEN_GROUP = 5  # never drawn unless enabled in MjvOption
_CONTACT_GROUP = 3  # the contact geoms: hidden, the sites show the costmap
# Simulation options taken from the arm file (attaching would otherwise warn and keep the room's).
_ARM_OPTIONS = ("timestep", "integrator", "cone", "impratio", "solver", "iterations")
_ONE_DOF_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
_PEDESTAL_RADIUS = 0.11  # [m]
_TABLE_OFFSET = (0.35, 0.75)  # [m] table centre in the base frame (forward, left)
_DEFAULT_HUMAN_DISTANCE = FACING_HUMAN_XY[0]  # [m] where cameras look without a placement


def model_path(name: str) -> Path:
    """Path of a model shipped in ``models/`` (``"arm7.xml"``, ``"human.xml"``, ``"scene.xml"``).

    Raises:
        ModelError: No such file; the message lists the shipped models.
    """
    root = importlib.resources.files("mjcost.models")
    path = Path(str(root.joinpath(name)))
    if not path.is_file():
        shipped = sorted(p.name for p in Path(str(root)).glob("*.xml"))
        raise ModelError(f"model {name!r} is not shipped with mjcost. Shipped models: {shipped}")
    return path


@dataclasses.dataclass(frozen=True)
class ArmConfig:
    """Which arm to load and how to find its end effector and arm joints.

    Attributes:
        path: MJCF file of the arm (its world-level geoms and lights, e.g. a floor, are dropped;
            meshes resolve relative to the file as usual).
        ee_site: Name of the end-effector site in that file.
        joints: Names of the arm joints (hinge or slide) in order; they must move ``ee_site``.
        home: Home configuration [rad] (one value per joint); ``None`` takes the keyframe named
            ``home``, else ``qpos0`` clipped into the joint limits (a scenario then searches a
            safe home instead, :mod:`mjcost.sim.home`).
    """

    path: Path
    ee_site: str
    joints: tuple[str, ...]
    home: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))
        object.__setattr__(self, "joints", tuple(self.joints))
        if not self.joints:
            raise InvalidParameterError("ArmConfig.joints must name at least one joint")
        if self.home is not None:
            home = tuple(float(v) for v in self.home)
            if len(home) != len(self.joints):
                raise InvalidParameterError(
                    f"ArmConfig.home has {len(home)} values, expected one per joint "
                    f"({len(self.joints)})"
                )
            object.__setattr__(self, "home", home)

    @classmethod
    def builtin(cls) -> ArmConfig:
        """The shipped 7-DOF Panda-like arm (``models/arm7.xml``, site ``ee``, joint1..joint7)."""
        return cls(model_path("arm7.xml"), "ee", tuple(f"joint{i}" for i in range(1, 8)))


@dataclasses.dataclass(frozen=True)
class CostmapSphere:
    """One costmap sphere of a task, on one of the human's joints.

    Attributes:
        task: The task it belongs to.
        part: Kinect joint name it is centred on (e.g. ``"HandRight"``, ``"Head"``).
        joint: 0-based Kinect joint index of ``part``.
        name: Geom/site name (``costmap_<task>`` for a task's first sphere, else
            ``costmap_<task>_<part>``).
        geom_id, site_id: Its soft-contact geom and its drawn site.
        mocap_id: Mocap index of the joint's body (where the centre comes from).
    """

    task: str
    part: str
    joint: int
    name: str
    geom_id: int
    site_id: int
    mocap_id: int


def sphere_name(task: str, part: str, first: bool) -> str:
    """Geom/site name of a task's sphere on ``part`` (the first keeps the one-sphere name)."""
    return f"costmap_{task}" if first else f"costmap_{task}_{part}"


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def _look_at_quat(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Camera quaternion looking from ``eye`` at ``target`` with world +z up (camera looks -z)."""
    f = target - eye
    f = f / np.linalg.norm(f)
    x = np.cross(f, (0.0, 0.0, 1.0))
    if np.linalg.norm(x) < 1e-6:  # looking straight down: any horizontal x axis
        x = np.array([1.0, 0.0, 0.0])
    x = x / np.linalg.norm(x)
    y = np.cross(-f, x)
    mat = np.stack([x, y, -f], axis=1)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, mat.ravel())
    return quat


def _load_spec(path: Path, what: str) -> mujoco.MjSpec:
    if not path.is_file():
        siblings = sorted(p.name for p in path.parent.glob("*.xml")) if path.parent.is_dir() else []
        hint = f" MJCF files in {path.parent}: {siblings}" if siblings else ""
        raise ModelError(f"{what} model file {path} does not exist.{hint}")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the XML error text
        raise ModelError(f"cannot parse {what} model {path}: {exc}") from exc


def _compile(spec: mujoco.MjSpec, what: str) -> mujoco.MjModel:
    try:
        return spec.compile()
    except Exception as exc:
        raise ModelError(f"cannot compile {what}: {exc}") from exc


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    names = (mujoco.mj_id2name(model, obj, i) for i in range(count))
    return [n for n in names if n]


def _strip_world_statics(spec: mujoco.MjSpec) -> None:
    """Drop a child model's world-level geoms and lights (its floor, its sun): the room has its own."""
    for geom in list(spec.worldbody.geoms):
        spec.delete(geom)
    for light in list(spec.worldbody.lights):
        spec.delete(light)


def _validate_arm(arm: ArmConfig) -> tuple[mujoco.MjSpec, np.ndarray]:
    """Load the arm spec, check the names against the compiled arm; return (spec, home)."""
    spec = _load_spec(arm.path, "arm")
    if spec.site(arm.ee_site) is None and spec.body(arm.ee_site) is not None:
        # a body named as the end effector: its origin (sites and bodies are separate names)
        spec.body(arm.ee_site).add_site(name=arm.ee_site)
    model = _compile(spec, f"arm model {arm.path}")
    where = str(arm.path)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, arm.ee_site)
    if site < 0:
        raise NameNotFoundError(
            "site", arm.ee_site, _names(model, mujoco.mjtObj.mjOBJ_SITE, model.nsite), where=where
        )
    # Ancestors of the site's body: joints elsewhere cannot move the end effector.
    ancestors = set()
    b = int(model.site_bodyid[site])
    while b > 0:
        ancestors.add(b)
        b = int(model.body_parentid[b])
    all_joints = _names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
    movers = [
        n
        for n in all_joints
        if int(model.jnt_bodyid[model.joint(n).id]) in ancestors
        and int(model.jnt_type[model.joint(n).id]) in _ONE_DOF_JOINTS
    ]
    ids = []
    for name in arm.joints:
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise NameNotFoundError("joint", name, all_joints, where=where)
        if name not in movers:
            raise InvalidParameterError(
                f"joint {name!r} in {where} is not a hinge or slide joint that moves site "
                f"{arm.ee_site!r}. Joints that do: {', '.join(movers) or '(none)'}"
            )
        ids.append(j)
    if len(set(arm.joints)) != len(arm.joints):
        raise InvalidParameterError(f"ArmConfig.joints lists a joint twice: {arm.joints}")
    adr = model.jnt_qposadr[ids]
    if arm.home is not None:
        home = np.array(arm.home)
    elif mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home") >= 0:
        key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
        home = model.key_qpos[key][adr].copy()
    else:  # no keyframe "home": qpos0 here, a safe pose searched later (mjcost.sim.home)
        home = model.qpos0[adr].copy()
    limited = model.jnt_limited[ids].astype(bool)
    lo = np.where(limited, model.jnt_range[ids, 0], -np.inf)
    hi = np.where(limited, model.jnt_range[ids, 1], np.inf)
    if arm.home is not None and np.any((home < lo - 1e-9) | (home > hi + 1e-9)):
        raise InvalidParameterError(
            f"ArmConfig.home {arm.home} lies outside the joint limits {np.c_[lo, hi].tolist()}"
        )
    _fix_floating_base(spec, where)
    return spec, np.clip(home, lo, hi)


def _fix_floating_base(spec: mujoco.MjSpec, where: str) -> None:
    """Remove free joints from the arm file (a floating base would fall): mjcost mounts the arm
    fixed. Its keyframes, whose qpos include the free joint, go too (home was read already)."""
    free = [j for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_FREE]
    if not free:
        return
    for joint in free:
        spec.delete(joint)
    for key in list(spec.keys):
        spec.delete(key)
    _log.info("%s: free joint(s) removed, the arm is mounted fixed", where)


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
        self.arm_joint_names = tuple(_ARM_PREFIX + n for n in arm.joints)
        self.arm_joint_ids = np.array([m.joint(n).id for n in self.arm_joint_names])
        self.arm_qpos_adr = m.jnt_qposadr[self.arm_joint_ids].copy()
        self.arm_dof_adr = m.jnt_dofadr[self.arm_joint_ids].copy()
        limited = m.jnt_limited[self.arm_joint_ids].astype(bool)
        self.joint_limits = np.where(
            limited[:, None], m.jnt_range[self.arm_joint_ids], (-np.inf, np.inf)
        )
        self.home_q = np.asarray(home, dtype=float).copy()
        act = np.full(len(self.arm_joint_ids), -1)
        for a in range(m.nu):
            # position servos only (force = kp (ctrl - q) - kv qdot): ctrl is a joint target
            # there; a motor's or a velocity servo's ctrl is not, so they are not driven by q
            servo = int(m.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
            servo = servo and float(m.actuator_biasprm[a, 1]) < 0
            # an <intvelocity> servo integrates ctrl (a speed) into its target: not a target
            servo = servo and int(m.actuator_dyntype[a]) != int(mujoco.mjtDyn.mjDYN_INTEGRATOR)
            if servo and int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT):
                hit = np.flatnonzero(self.arm_joint_ids == m.actuator_trnid[a, 0])
                if hit.size:
                    act[hit[0]] = a
        self.arm_actuator_ids = act
        self.ee_site_id = int(m.site(_ARM_PREFIX + arm.ee_site).id)
        self.ee_body_id = int(m.site_bodyid[self.ee_site_id])
        root = self.ee_body_id
        while m.body_parentid[root] != 0:
            root = int(m.body_parentid[root])
        self.arm_body_ids = np.array(
            [b for b in range(m.nbody) if _is_descendant(m, b, root)], dtype=int
        )
        self.hand_body_id = int(m.body("human_hand_right").id)
        self.hand_mocap_id = int(m.body_mocapid[self.hand_body_id])
        self.human_joint_mocap_ids = np.array(
            [m.body_mocapid[m.body(n).id] for n in JOINT_BODY_NAMES]
        )
        self.human_bone_mocap_ids = np.array(
            [m.body_mocapid[m.body(n).id] for n in BONE_BODY_NAMES]
        )
        self.human_bone_geom_ids = np.array([m.geom(n).id for n in BONE_BODY_NAMES])
        self._bone_radii = m.geom_size[self.human_bone_geom_ids, 0].copy()
        self.costmap_spheres: dict[str, tuple[CostmapSphere, ...]] = {}
        for t, parts in tasks.items():
            spheres = []
            for i, part in enumerate(parts):
                name = sphere_name(t, part, i == 0)
                geom = int(m.geom(name).id)
                j = joint_index(part)
                spheres.append(
                    CostmapSphere(
                        t,
                        JOINT_NAMES[j],
                        j,
                        name,
                        geom,
                        int(m.site(name).id),
                        int(m.body_mocapid[m.geom_bodyid[geom]]),
                    )
                )
            self.costmap_spheres[t] = tuple(spheres)
        self.costmap_geom_ids = {t: s[0].geom_id for t, s in self.costmap_spheres.items()}
        self.costmap_site_ids = {t: s[0].site_id for t, s in self.costmap_spheres.items()}
        self.cylinder_geom_id = int(m.geom("costmap_cylinder").id)
        self.cylinder_site_id = int(m.site("costmap_cylinder").id)
        self.cylinder_mocap_id = int(m.body_mocapid[m.body("costmap_cylinder").id])
        self.cameras = tuple(m.camera(i).name for i in range(m.ncam))
        self.base_pos = np.asarray(base_pos, dtype=float).copy()
        self.base_yaw = float(base_yaw)
        self._active: str | None = None
        self._cylinder_enabled = False
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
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
        if task not in self.costmap_geom_ids:
            raise NameNotFoundError("task", task, self.tasks, where="the scene's costmap spheres")
        return self.costmap_geom_ids[task]

    def _sphere(self, task: str, part: str | None) -> CostmapSphere:
        self._geom(task)
        spheres = self.costmap_spheres[task]
        if part is None:
            return spheres[0]
        for s in spheres:
            if s.part.lower() == str(part).lower():
                return s
        raise NameNotFoundError("part", part, [s.part for s in spheres], where=f"task {task!r}")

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
        m = self.model
        bodies = set()
        for t, spheres in self.costmap_spheres.items():
            on = t == task
            for sph in spheres:
                g, s = sph.geom_id, sph.site_id
                bits = COSTMAP_COLLISION if on else (0, 0)
                m.geom_contype[g], m.geom_conaffinity[g] = bits
                m.site_group[s] = _VISIBLE_GROUP if on else _HIDDEN_GROUP
                m.site_rgba[s, 3] = _SPHERE_RGBA[3] if on else 0.0
                # the spec follows, so spec.to_xml() (mjcost export) writes what is shown
                geom, site = self.spec.geom(sph.name), self.spec.site(sph.name)
                geom.contype, geom.conaffinity = bits
                site.group = int(m.site_group[s])
                site.rgba[3] = float(m.site_rgba[s, 3])
                bodies.add(int(m.geom_bodyid[g]))
        for b in bodies:
            _refresh_body_bits(m, b)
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
        sph = self._sphere(task, part)
        g = sph.geom_id
        r = float(radius)
        if not (np.isfinite(r) and r > 0):
            raise InvalidParameterError(f"radius of task {task!r} must be > 0 [m], got {radius}")
        m = self.model
        m.geom_size[g, 0] = r
        m.geom_rbound[g] = r
        m.geom_aabb[g, 3:] = r
        m.site_size[sph.site_id, 0] = r
        self.spec.geom(sph.name).size[0] = r
        self.spec.site(sph.name).size[0] = r

    @property
    def cylinder_enabled(self) -> bool:
        """Whether the cylinder baseline is drawn and collides with the arm."""
        return self._cylinder_enabled

    def set_cylinder_enabled(self, enabled: bool) -> None:
        """Switch the cylinder baseline costmap on or off (independent of the spheres)."""
        m = self.model
        g, s = self.cylinder_geom_id, self.cylinder_site_id
        m.geom_contype[g], m.geom_conaffinity[g] = COSTMAP_COLLISION if enabled else (0, 0)
        m.site_group[s] = _VISIBLE_GROUP if enabled else _HIDDEN_GROUP
        m.site_rgba[s, 3] = _CYLINDER_RGBA[3] if enabled else 0.0
        _refresh_body_bits(m, int(m.geom_bodyid[g]))
        self._cylinder_enabled = bool(enabled)

    def set_cylinder(self, cylinder: SpineCylinder, k: int | None = None) -> None:
        """Place the cylinder baseline (pose and size); ``k`` indexes a batch of cylinders."""
        c = cylinder if k is None else cylinder[k]
        m, d = self.model, self.data
        d.mocap_pos[self.cylinder_mocap_id] = c.center
        d.mocap_quat[self.cylinder_mocap_id] = c.quat
        radius, half = max(float(c.radius), 1e-3), max(float(c.half_height), 1e-3)
        g, s = self.cylinder_geom_id, self.cylinder_site_id
        m.geom_size[g, :2] = radius, half
        m.site_size[s, :2] = radius, half
        m.geom_rbound[g] = np.hypot(radius, half)
        m.geom_aabb[g, 3:] = radius, radius, half

    # ----------------------------------------------------------------------------- human
    def set_human_pose(self, joints: npt.ArrayLike) -> None:
        """Pose the human from world joint positions (bones and cylinder follow).

        Args:
            joints: (25, 3) [m] world positions of the Kinect joints (finite).
        """
        joints = np.asarray(joints, dtype=float)
        if joints.shape != (N_JOINTS, 3) or not np.all(np.isfinite(joints)):
            raise InvalidParameterError(
                f"joints must be a finite ({N_JOINTS}, 3) array [m], got shape {joints.shape}"
            )
        bones = bone_poses(joints)
        self._set_human(joints, bones.pos, bones.quat, bones.half_length)
        self.set_cylinder(spine_cylinder(joints))

    def set_human_frame(self, trajectory: HumanTrajectory, k: int) -> None:
        """Pose the human (and the cylinder baseline) at sample ``k`` of a replayed trajectory."""
        b = trajectory.bones
        self._set_human(trajectory.joints[k], b.pos[k], b.quat[k], b.half_length[k])
        self.set_cylinder(trajectory.cylinder, k)

    def _set_human(
        self, joints: np.ndarray, pos: np.ndarray, quat: np.ndarray, half: np.ndarray
    ) -> None:
        d, m = self.data, self.model
        d.mocap_pos[self.human_joint_mocap_ids] = joints
        d.mocap_pos[self.human_bone_mocap_ids] = pos
        d.mocap_quat[self.human_bone_mocap_ids] = quat
        # Bone capsules stretch to the frame's joint distance (rendering only: they never collide).
        half = np.maximum(half, 1e-4)
        m.geom_size[self.human_bone_geom_ids, 1] = half
        m.geom_rbound[self.human_bone_geom_ids] = half + self._bone_radii
        m.geom_aabb[self.human_bone_geom_ids, 5] = half + self._bone_radii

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
        if camera not in self.cameras:
            raise NameNotFoundError("camera", camera, self.cameras, where="the scene")
        key = (int(height), int(width))
        renderer = self._renderers.get(key)
        if renderer is None:
            renderer = mujoco.Renderer(self.model, height=key[0], width=key[1])
            self._renderers[key] = renderer
        renderer.update_scene(self.data, camera=camera, scene_option=scene_option)
        return renderer.render().copy()

    def close(self) -> None:
        """Release the renderers' OpenGL contexts."""
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _refresh_body_bits(model: mujoco.MjModel, body: int) -> None:
    """Recompute a body's collision bits (the OR over its geoms) after editing geom bits.

    The broadphase filters body pairs by ``body_contype``/``body_conaffinity``, which the
    compiler derives once; without this, a geom enabled after compilation never collides.
    """
    geoms = slice(model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body])
    model.body_contype[body] = np.bitwise_or.reduce(model.geom_contype[geoms])
    model.body_conaffinity[body] = np.bitwise_or.reduce(model.geom_conaffinity[geoms])


def _is_descendant(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False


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
    spheres = _task_spheres(radii, parts)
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

    arm_spec, home = _validate_arm(arm)
    _strip_world_statics(arm_spec)
    for geom in arm_spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = ARM_COLLISION

    spec = _load_spec(model_path("scene.xml"), "scene")
    for name in _ARM_OPTIONS:  # the arm's own simulation settings (arm7: implicitfast)
        setattr(spec.option, name, getattr(arm_spec.option, name))
    world = spec.worldbody

    top = base[2] if pedestal_height is None else float(pedestal_height)
    if pedestal and top > 1e-3:
        world.add_geom(
            name="pedestal",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[_PEDESTAL_RADIUS, top / 2, 0],
            pos=[base[0], base[1], top / 2],
            rgba=[0.35, 0.35, 0.38, 1],
            contype=WORLD_COLLISION[0],
            conaffinity=WORLD_COLLISION[1],
        )
    frame = world.add_frame(pos=base, quat=_yaw_quat(yaw))
    spec.attach(arm_spec, frame=frame, prefix=_ARM_PREFIX)

    human_spec = _load_spec(model_path("human.xml"), "human")
    _strip_world_statics(human_spec)
    # until a replay moves it, the human stands at human_xy facing the arm (not inside it)
    to_base = base[:2] - human[:2]
    human_yaw = float(np.arctan2(to_base[1], to_base[0])) if np.linalg.norm(to_base) > 0 else 0.0
    human_frame = world.add_frame(pos=human, quat=_yaw_quat(human_yaw))
    spec.attach(human_spec, frame=human_frame, prefix=_HUMAN_PREFIX)

    for task, task_parts in spheres.items():
        for i, (part, r) in enumerate(task_parts.items()):
            _add_sphere(spec, sphere_name(task, part, i == 0), part, r, solref, solimp)
    cyl = world.add_body(name="costmap_cylinder", mocap=True, pos=human + (0, 0, 1.2))
    cyl.add_geom(
        name="costmap_cylinder",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.4, 0.35, 0],
        rgba=list(_CYLINDER_RGBA),
        group=_CONTACT_GROUP,
        contype=0,
        conaffinity=0,
        condim=1,
        priority=1,
        solref=list(solref),
        solimp=list(solimp),
        density=0,
    )
    cyl.add_site(
        name="costmap_cylinder",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.4, 0.35, 0],
        rgba=list(_CYLINDER_RGBA),
        group=_HIDDEN_GROUP,
    )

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

    _aim_cameras(spec, base, human)
    model = _compile(spec, "the composed scene")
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


def _task_spheres(
    radii: Mapping[str, float], parts: Mapping[str, Mapping[str, float]] | None
) -> dict[str, dict[str, float]]:
    """Task -> {joint name: radius}: the right hand by default, ``parts[task]`` when given."""
    parts = {} if parts is None else parts
    unknown = set(parts) - set(radii)
    if unknown:
        raise NameNotFoundError("task", sorted(unknown)[0], radii, where="radii (parts)")
    out: dict[str, dict[str, float]] = {}
    for task, r in radii.items():
        given = parts.get(task)
        if not given:
            out[task] = {"HandRight": float(r)}
            continue
        named: dict[str, float] = {}
        for part, pr in given.items():
            name = JOINT_NAMES[joint_index(part)]
            if name in named:
                raise InvalidParameterError(f"task {task!r} lists part {name} twice")
            if not (np.isfinite(pr) and pr > 0):
                raise InvalidParameterError(
                    f"radius of part {name} of task {task!r} must be > 0 [m], got {pr}"
                )
            named[name] = float(pr)
        out[task] = named
    return out


def _add_sphere(
    spec: mujoco.MjSpec,
    name: str,
    part: str,
    radius: float,
    solref: Sequence[float],
    solimp: Sequence[float],
) -> None:
    """A costmap sphere (soft-contact geom + drawn site) on the human joint ``part``."""
    body = spec.body(JOINT_BODY_NAMES[joint_index(part)])
    shape = {
        "name": name,
        "type": mujoco.mjtGeom.mjGEOM_SPHERE,
        "size": [radius, 0, 0],
        "rgba": list(_SPHERE_RGBA),
    }
    body.add_geom(
        **shape,
        group=_CONTACT_GROUP,
        contype=0,
        conaffinity=0,
        condim=1,  # frictionless: the costmap only pushes along the normal
        priority=1,  # its solref/solimp win over the arm geom's
        solref=list(solref),
        solimp=list(solimp),
        density=0,
    )
    body.add_site(**shape, group=_HIDDEN_GROUP)


def _aim_cameras(spec: mujoco.MjSpec, base: np.ndarray, human: np.ndarray) -> None:
    """Re-aim ``front``, ``side`` and ``top`` at the arm-human pair wherever it stands."""
    u = human[:2] - base[:2]
    dist = float(np.linalg.norm(u))
    u = u / dist if dist > 1e-6 else np.array([1.0, 0.0])
    v = np.array([-u[1], u[0]])  # to the arm's left
    mid = 0.5 * (base[:2] + human[:2])
    look_z = 1.1
    poses = {
        # behind and to the right of the arm, above it, looking at the human's front
        "front": (np.r_[base[:2] - 1.3 * u - 1.1 * v, 2.0], np.r_[human[:2] - 0.2 * u, look_z]),
        # profile of the arm-human line from the arm's right
        "side": (np.r_[mid - (2.6 + 0.5 * dist) * v, 1.5], np.r_[mid, look_z]),
        "top": (np.r_[mid - 0.01 * v, 4.2], np.r_[mid, 0.8]),
    }
    for name, (eye, target) in poses.items():
        cam = spec.camera(name)
        if cam is None:
            continue
        cam.pos = eye
        cam.quat = _look_at_quat(eye, target)
        # the XML orientation is an xyaxes; the quaternion must take over
        cam.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
