"""Posing the replayed person in a compiled scene: the human's mocap bodies and a frame's pose.

``models/human.xml`` is attached with the prefix :data:`HUMAN_PREFIX`: one mocap body per
Kinect joint (:data:`mjcost.sim.skeleton.JOINT_BODY_NAMES`) and one per bone carrying a capsule
(:data:`mjcost.sim.skeleton.BONE_BODY_NAMES`). :func:`human_bodies` finds their ids once;
:func:`pose_human` writes a frame (joint positions, bone poses) into the model and data.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import numpy.typing as npt

from irl.data.recording import N_JOINTS
from mjcost.errors import InvalidParameterError
from mjcost.sim.skeleton import BONE_BODY_NAMES, JOINT_BODY_NAMES

__all__ = ["HAND_BODY", "HUMAN_PREFIX", "HumanBodies", "check_joints", "human_bodies", "pose_human"]

#: Prefix of the human's names in the composed scene (``human_hand_right``).
HUMAN_PREFIX = "human_"
#: The right hand's mocap body: the centre of a task's default costmap sphere.
HAND_BODY = "human_hand_right"


@dataclasses.dataclass(frozen=True)
class HumanBodies:
    """Where the human is in a compiled scene.

    Attributes:
        hand_body_id, hand_mocap_id: The right-hand mocap body and its mocap index.
        joint_mocap_ids: (25,) mocap index of every Kinect joint's body.
        bone_mocap_ids, bone_geom_ids: (24,) mocap index and capsule geom of the bones.
        bone_radii: (24,) [m] the capsules' radii as compiled.
    """

    hand_body_id: int
    hand_mocap_id: int
    joint_mocap_ids: np.ndarray
    bone_mocap_ids: np.ndarray
    bone_geom_ids: np.ndarray
    bone_radii: np.ndarray


def human_bodies(model: mujoco.MjModel) -> HumanBodies:
    """The human's ids in a model composed by :func:`mjcost.sim.build.build_scene`."""
    m = model
    hand = int(m.body(HAND_BODY).id)
    bone_geoms = np.array([m.geom(n).id for n in BONE_BODY_NAMES])
    return HumanBodies(
        hand_body_id=hand,
        hand_mocap_id=int(m.body_mocapid[hand]),
        joint_mocap_ids=np.array([m.body_mocapid[m.body(n).id] for n in JOINT_BODY_NAMES]),
        bone_mocap_ids=np.array([m.body_mocapid[m.body(n).id] for n in BONE_BODY_NAMES]),
        bone_geom_ids=bone_geoms,
        bone_radii=m.geom_size[bone_geoms, 0].copy(),
    )


def check_joints(joints: npt.ArrayLike) -> np.ndarray:
    """(25, 3) [m] float joint positions, or an error naming the expected shape.

    Raises:
        InvalidParameterError: Not a finite (25, 3) array.
    """
    joints = np.asarray(joints, dtype=float)
    if joints.shape != (N_JOINTS, 3) or not np.all(np.isfinite(joints)):
        raise InvalidParameterError(
            f"joints must be a finite ({N_JOINTS}, 3) array [m], got shape {joints.shape}"
        )
    return joints


def pose_human(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    bodies: HumanBodies,
    joints: np.ndarray,
    pos: np.ndarray,
    quat: np.ndarray,
    half: np.ndarray,
) -> None:
    """Write one frame of the human: joints (25, 3) [m], bone centres (24, 3) [m], bone
    orientations (24, 4) and capsule half-lengths (24,) [m] (:func:`mjcost.sim.skeleton.bone_poses`).
    """
    data.mocap_pos[bodies.joint_mocap_ids] = joints
    data.mocap_pos[bodies.bone_mocap_ids] = pos
    data.mocap_quat[bodies.bone_mocap_ids] = quat
    # Bone capsules stretch to the frame's joint distance (rendering only: they never collide).
    half = np.maximum(half, 1e-4)
    g = bodies.bone_geom_ids
    model.geom_size[g, 1] = half
    model.geom_rbound[g] = half + bodies.bone_radii
    model.geom_aabb[g, 5] = half + bodies.bone_radii
