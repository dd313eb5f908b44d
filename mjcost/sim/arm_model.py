"""What a third-party arm file means: its joint chain, its end effector, its missing limits.

An MJCF arm written by someone else (a MuJoCo Menagerie robot, a lab's own model) names its
joints and sites its own way, may carry a gripper with joints of its own, a pedestal, sites
that are not at the flange and no velocity limits at all. This module reads such a file:

* :func:`main_chain`: the arm's kinematic chain, from the model's root body down into the child
  subtree with (by far) the most hinge/slide joints; branches of similar size (a gripper's two
  fingers) end it, a small side branch (a Sawyer's head) does not;
* :func:`infer_arm`: the end-effector site (the only site on the chain's last body or on the
  jointless bodies below it, else an error listing the candidates; a body name is accepted
  too, meaning its origin) and the arm joints (the chain's hinge/slide joints that move it);
* :func:`default_limits`: derivative limits where the model gives none (:data:`DEFAULT_LIMITS`);
* :func:`fixed_extent`: the height of the arm's own fixed base (a pedestal it brings).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from mjcost.errors import InvalidParameterError, ModelError

__all__ = [
    "ArmChain",
    "DEFAULT_LIMITS",
    "OWN_PEDESTAL_MIN_HEIGHT",
    "default_limits",
    "fixed_extent",
    "infer_arm",
    "load_arm_model",
    "main_chain",
]

_ONE_DOF = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)

#: Joint type -> (velocity, acceleration, jerk) used when the model gives none, per joint:
#: hinge [rad/s, rad/s², rad/s³], slide [m/s, m/s², m/s³]. Conservative: below the smallest
#: nominal value of common cobot datasheets (Franka Panda 2.175 rad/s, 7.5 rad/s², 3750 rad/s³;
#: UR5e 3.14 rad/s; Kinova Gen3 1.22 rad/s on its small joints); slide speed 0.25 m/s is the
#: "reduced speed" of ISO 10218-1 (5.6.2).
DEFAULT_LIMITS: dict[str, tuple[float, float, float]] = {
    "hinge": (1.0, 5.0, 1000.0),
    "slide": (0.25, 1.0, 100.0),
}
# The chain continues past a branch into a subtree with more than this many times the joints of
# every other branch (6 arm joints vs a 1-joint head); otherwise the branch ends it (fingers).
_SIDE_BRANCH = 2
#: [m] a fixed base (bodies no arm joint moves) at least this tall is the arm's own pedestal.
OWN_PEDESTAL_MIN_HEIGHT = 0.2


@dataclasses.dataclass(frozen=True)
class ArmChain:
    """An arm's end effector and joints, as given or inferred.

    Attributes:
        ee_site: The end-effector site (or body, see ``ee_is_body``).
        joints: Arm joint names in chain order.
        ee_is_body: ``ee_site`` names a body: the end effector is its origin.
        inferred: Which of ``"ee_site"``, ``"joints"`` were inferred from the model.
        gripper_joints: Hinge/slide joints below the chain's last body (not arm joints).
    """

    ee_site: str
    joints: tuple[str, ...]
    ee_is_body: bool = False
    inferred: tuple[str, ...] = ()
    gripper_joints: tuple[str, ...] = ()


def load_arm_model(path: str | Path) -> mujoco.MjModel:
    """Compile an arm file on its own (meshes and includes resolve relative to it); cached per
    file and modification time (treat the model as read-only).

    Raises:
        ModelError: Missing file or an MJCF error (the message names the file).
    """
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"arm model file {p} does not exist")
    return _load(str(p.resolve()), p.stat().st_mtime)


@functools.lru_cache(maxsize=8)
def _load(path: str, mtime: float) -> mujoco.MjModel:
    try:
        return mujoco.MjModel.from_xml_path(path)
    except Exception as exc:  # mujoco raises ValueError with the XML error text
        text = " ".join(str(exc).split())
        raise ModelError(f"cannot load arm model {path}: {text}") from exc


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(model, obj, i) or f"#{i}"


def _children(model: mujoco.MjModel) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {b: [] for b in range(model.nbody)}
    for b in range(1, model.nbody):
        out[int(model.body_parentid[b])].append(b)
    return out


def _body_joints(model: mujoco.MjModel, body: int) -> list[int]:
    adr, num = int(model.body_jntadr[body]), int(model.body_jntnum[body])
    return [j for j in range(adr, adr + num) if int(model.jnt_type[j]) in _ONE_DOF] if num else []


def main_chain(model: mujoco.MjModel) -> list[int]:
    """Bodies of the arm's main chain, root first: from the world down into the child subtree
    holding the hinge/slide joints, while there is one that holds more than
    :data:`_SIDE_BRANCH` times as many as any other (the one with the most below the world)."""
    kids = _children(model)
    count = np.zeros(model.nbody, dtype=int)  # hinge/slide joints in each subtree
    for b in range(model.nbody - 1, 0, -1):
        count[b] += len(_body_joints(model, b))
        count[int(model.body_parentid[b])] += count[b]
    chain: list[int] = []
    roots = [b for b in kids[0] if count[b] > 0]
    if not roots:
        return chain
    b = max(roots, key=lambda r: int(count[r]))
    while True:
        chain.append(b)
        moving = sorted((c for c in kids[b] if count[c] > 0), key=lambda c: -int(count[c]))
        if not moving:
            return chain
        # a side branch much smaller than the rest (a Sawyer's head pan) does not end the
        # arm; branches of similar size (a gripper's fingers, two arms) do
        if len(moving) > 1 and count[moving[0]] <= _SIDE_BRANCH * count[moving[1]]:
            return chain
        b = moving[0]


def _jointless_below(model: mujoco.MjModel, body: int) -> list[int]:
    """``body`` and the bodies below it reached without crossing a joint."""
    kids = _children(model)
    out, todo = [], [body]
    while todo:
        b = todo.pop()
        out.append(b)
        todo.extend(c for c in kids[b] if int(model.body_jntnum[c]) == 0)
    return out


def _ancestors(model: mujoco.MjModel, body: int) -> list[int]:
    out = []
    while body > 0:
        out.append(body)
        body = int(model.body_parentid[body])
    return out[::-1]


def infer_arm(
    model: mujoco.MjModel,
    ee_site: str | None = None,
    joints: Sequence[str] | None = None,
    *,
    where: str = "the arm model",
) -> ArmChain:
    """The end effector and arm joints of an arm model; given values are checked and kept.

    Args:
        model: The arm compiled on its own (:func:`load_arm_model`).
        ee_site: A site name, or a body name (its origin is the end effector); None: the only
            site on the main chain's last body (or on the jointless bodies below it).
        joints: Arm joint names; None: the main chain's hinge/slide joints that move the end
            effector (a gripper's joints below the chain's last body are not arm joints).
        where: Named in error messages (the file).

    Raises:
        InvalidParameterError: No end effector can be inferred (the message lists candidate
            sites and says to give ``--ee-site`` / ``robot.ee_site``), or the model has no
            hinge/slide joints.
    """
    chain = main_chain(model)
    if not chain:
        raise InvalidParameterError(f"{where} has no hinge or slide joints: it is not an arm")
    last = chain[-1]
    inferred: list[str] = []
    is_body = False
    if ee_site is None:
        near = set(_jointless_below(model, last))
        cands = [s for s in range(model.nsite) if int(model.site_bodyid[s]) in near]
        if len(cands) != 1:
            sites = cands or list(range(model.nsite))
            listed = ", ".join(_name(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in sites)
            what = (
                f"{len(cands)} sites on the arm's last body "
                f"{_name(model, mujoco.mjtObj.mjOBJ_BODY, last)!r}"
            )
            hint = f"candidates: {listed}" if listed else "the model has no sites"
            last_name = _name(model, mujoco.mjtObj.mjOBJ_BODY, last)
            raise InvalidParameterError(
                f"{where}: cannot infer the end-effector site ({what}); {hint}; give one with "
                f"--ee-site NAME (robot.ee_site): a site, or a body such as {last_name!r} "
                "(its origin)"
            )
        ee_site = _name(model, mujoco.mjtObj.mjOBJ_SITE, cands[0])
        inferred.append("ee_site")
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, ee_site)
    if site >= 0:
        ee_body = int(model.site_bodyid[site])
    else:
        ee_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ee_site)
        if ee_body < 0:
            names = [_name(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in range(model.nsite)]
            raise InvalidParameterError(
                f"{where} has no site or body {ee_site!r}; sites: {', '.join(names) or '(none)'}"
                f"; the arm's last body: {_name(model, mujoco.mjtObj.mjOBJ_BODY, last)}"
            )
        is_body = True
    up = _ancestors(model, ee_body)
    on_chain = [b for b in up if b in chain] if last in up else up
    movers = [j for b in on_chain for j in _body_joints(model, b)]
    below = {b for b in range(model.nbody) if last in _ancestors(model, b) and b != last}
    gripper = tuple(
        _name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        for b in sorted(below)
        for j in _body_joints(model, b)
    )
    if joints is None:
        if not movers:
            raise InvalidParameterError(f"{where}: no hinge or slide joint moves {ee_site!r}")
        chain_joints = tuple(_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in movers)
        inferred.append("joints")
    else:
        chain_joints = tuple(joints)
    return ArmChain(ee_site, chain_joints, is_body, tuple(inferred), gripper)


def _velocity_actuator_limits(model: mujoco.MjModel, ids: Sequence[int]) -> np.ndarray:
    """(n,) speed limits from velocity actuators' ctrlrange (inf where the joint has none)."""
    out = np.full(len(ids), np.inf)
    for a in range(model.nu):
        if int(model.actuator_trntype[a]) != int(mujoco.mjtTrn.mjTRN_JOINT):
            continue
        if not model.actuator_ctrllimited[a]:
            continue
        # a velocity servo: force = kv * (ctrl - qdot), i.e. bias (0, 0, -kv)
        kv = float(model.actuator_gainprm[a, 0])
        bias = model.actuator_biasprm[a, :3]
        if not (kv > 0 and bias[0] == 0 and bias[1] == 0 and np.isclose(bias[2], -kv)):
            continue
        j = int(model.actuator_trnid[a, 0])
        if j in ids:
            out[list(ids).index(j)] = float(np.max(np.abs(model.actuator_ctrlrange[a])))
    return out


def default_limits(
    model: mujoco.MjModel, joints: Sequence[str], given: dict[str, np.ndarray]
) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Fill the derivative limits a model does not give.

    The rule: a ``mjcost_*_limit`` numeric of the model (``given``, inf where absent) first;
    for the velocity, a velocity actuator's ``ctrlrange`` next; otherwise
    :data:`DEFAULT_LIMITS` by joint type.

    Returns:
        ``(limits, sources)``: derivative -> (n,) values, and derivative -> ``"model"``,
        ``"default"`` or ``"model+default"`` (some joints each).
    """
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joints]
    kinds = ["hinge" if int(model.jnt_type[j]) == _HINGE else "slide" for j in ids]
    out: dict[str, np.ndarray] = {}
    sources: dict[str, str] = {}
    for k, deriv in enumerate(("velocity", "acceleration", "jerk")):
        v = np.array(given[deriv], dtype=float)
        if deriv == "velocity":
            v = np.where(np.isfinite(v), v, _velocity_actuator_limits(model, ids))
        missing = ~np.isfinite(v)
        v[missing] = [DEFAULT_LIMITS[kinds[i]][k] for i in np.flatnonzero(missing)]
        out[deriv] = v
        sources[deriv] = (
            "default" if missing.all() else "model+default" if missing.any() else "model"
        )
    return out, sources


def fixed_extent(model: mujoco.MjModel, joints: Sequence[str]) -> tuple[float, float]:
    """(z_min, z_max) [m] of the geoms no arm joint moves (the arm's own fixed base), in the
    model's frame at ``qpos0``; (0, 0) when it has none."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    ids = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joints}
    moved = set()
    for b in range(1, model.nbody):
        if any(int(model.jnt_bodyid[j]) in _ancestors(model, b) for j in ids):
            moved.add(b)
    lo, hi = np.inf, -np.inf
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b == 0 or b in moved or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        # the geom's world-aligned box from its local AABB
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        R = data.geom_xmat[g].reshape(3, 3)
        z = data.geom_xpos[g, 2] + R[2] @ centre
        ext = float(np.abs(R[2]) @ half)
        lo, hi = min(lo, z - ext), max(hi, z + ext)
    return (0.0, 0.0) if not np.isfinite(lo) else (float(lo), float(hi))
