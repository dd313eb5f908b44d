"""Which arm the scene loads, the checks of its file, and where its parts are once compiled.

:class:`ArmConfig` names an MJCF file, its end-effector site and its arm joints;
:func:`load_arm` checks those names against the compiled file (a joint must be a hinge or slide
that moves the site, listing the joints that do otherwise), reads the home pose and mounts a
floating base fixed. In the composed scene every arm name carries :data:`ARM_PREFIX`;
:func:`position_servos` and :func:`arm_bodies` find the arm's actuators and bodies there.
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

import mujoco
import numpy as np

from mjcost.errors import InvalidParameterError, NameNotFoundError
from mjcost.sim.mjcf import compile_spec, load_spec, model_path, names

__all__ = ["ARM_PREFIX", "ArmConfig", "arm_bodies", "load_arm", "position_servos"]

_log = logging.getLogger(__name__)

#: Prefix of the arm's names in the composed scene (``arm/joint1``, ``arm/ee``).
ARM_PREFIX = "arm/"
_ONE_DOF_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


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


def load_arm(arm: ArmConfig) -> tuple[mujoco.MjSpec, np.ndarray]:
    """Load the arm spec, check the names against the compiled arm; return (spec, home).

    Returns:
        The arm's spec (free joints removed: :func:`_fix_floating_base`) and its (n,) home
        configuration, clipped into the joint limits.

    Raises:
        ModelError: The file is missing or does not compile.
        NameNotFoundError: The site or a joint does not exist (the message lists valid names).
        InvalidParameterError: A joint does not move the site, is listed twice, or the given
            home lies outside the limits.
    """
    spec = load_spec(arm.path, "arm")
    if spec.site(arm.ee_site) is None and spec.body(arm.ee_site) is not None:
        # a body named as the end effector: its origin (sites and bodies are separate names)
        spec.body(arm.ee_site).add_site(name=arm.ee_site)
    model = compile_spec(spec, f"arm model {arm.path}")
    where = str(arm.path)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, arm.ee_site)
    if site < 0:
        raise NameNotFoundError(
            "site", arm.ee_site, names(model, mujoco.mjtObj.mjOBJ_SITE, model.nsite), where=where
        )
    # Ancestors of the site's body: joints elsewhere cannot move the end effector.
    ancestors = set()
    b = int(model.site_bodyid[site])
    while b > 0:
        ancestors.add(b)
        b = int(model.body_parentid[b])
    all_joints = names(model, mujoco.mjtObj.mjOBJ_JOINT, model.njnt)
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


def position_servos(model: mujoco.MjModel, joint_ids: np.ndarray) -> np.ndarray:
    """(n,) int id of the position servo driving each joint of ``joint_ids`` (-1 if none).

    Only position servos count (force = kp (ctrl - q) - kv qdot): their ctrl is a joint target;
    a motor's or a velocity servo's ctrl is not, so they are not driven by q.
    """
    m = model
    act = np.full(len(joint_ids), -1)
    for a in range(m.nu):
        servo = int(m.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_AFFINE)
        servo = servo and float(m.actuator_biasprm[a, 1]) < 0
        # an <intvelocity> servo integrates ctrl (a speed) into its target: not a target
        servo = servo and int(m.actuator_dyntype[a]) != int(mujoco.mjtDyn.mjDYN_INTEGRATOR)
        if servo and int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT):
            hit = np.flatnonzero(joint_ids == m.actuator_trnid[a, 0])
            if hit.size:
                act[hit[0]] = a
    return act


def arm_bodies(model: mujoco.MjModel, ee_body: int) -> np.ndarray:
    """Bodies of the arm subtree that carries ``ee_body`` (its root, a child of the world, first)."""
    root = ee_body
    while model.body_parentid[root] != 0:
        root = int(model.body_parentid[root])
    return np.array([b for b in range(model.nbody) if _is_descendant(model, b, root)], dtype=int)


def _is_descendant(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(model.body_parentid[body])
    return False
