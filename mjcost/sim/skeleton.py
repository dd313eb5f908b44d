"""Kinect v2 skeleton topology and the capsule-bone geometry of the replayed human.

It also holds the geometry of the paper's cylinder baseline costmap (:func:`spine_cylinder`).

The human model (``models/human.xml``) has one mocap body per Kinect joint (``human_<joint>``,
e.g. ``human_hand_right``) carrying a small sphere, and one mocap body per bone
(``human_bone_<child joint>``, e.g. ``human_bone_elbow_right`` for the upper arm) carrying a
capsule along its local z axis. Mocap bodies cannot have ``fromto`` geoms that follow two other
bodies, so every frame the bone's pose (midpoint, rotation of +z onto the bone) and capsule
half-length are computed here from the two joint positions.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from irl.data.recording import JOINT_NAMES, N_JOINTS

__all__ = [
    "BONES",
    "BONE_RADII",
    "JOINT_BODY_NAMES",
    "BONE_BODY_NAMES",
    "JOINT_PARENTS",
    "BonePoses",
    "SpineCylinder",
    "bone_poses",
    "spine_cylinder",
    "quat_z_to",
    "snake_case",
]


def snake_case(name: str) -> str:
    """``"HandTipRight"`` -> ``"hand_tip_right"``."""
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


#: Kinect v2 bones as (parent joint, child joint), 0-based; the 24 edges of the joint tree.
BONES: tuple[tuple[int, int], ...] = (
    (0, 1),  # SpineBase - SpineMid
    (1, 20),  # SpineMid - SpineShoulder
    (20, 2),  # SpineShoulder - Neck
    (2, 3),  # Neck - Head
    (20, 4),  # SpineShoulder - ShoulderLeft
    (4, 5),  # ShoulderLeft - ElbowLeft
    (5, 6),  # ElbowLeft - WristLeft
    (6, 7),  # WristLeft - HandLeft
    (7, 21),  # HandLeft - HandTipLeft
    (6, 22),  # WristLeft - ThumbLeft
    (20, 8),  # SpineShoulder - ShoulderRight
    (8, 9),  # ShoulderRight - ElbowRight
    (9, 10),  # ElbowRight - WristRight
    (10, 11),  # WristRight - HandRight
    (11, 23),  # HandRight - HandTipRight
    (10, 24),  # WristRight - ThumbRight
    (0, 12),  # SpineBase - HipLeft
    (12, 13),  # HipLeft - KneeLeft
    (13, 14),  # KneeLeft - AnkleLeft
    (14, 15),  # AnkleLeft - FootLeft
    (0, 16),  # SpineBase - HipRight
    (16, 17),  # HipRight - KneeRight
    (17, 18),  # KneeRight - AnkleRight
    (18, 19),  # AnkleRight - FootRight
)

#: (25,) parent joint of every joint in the tree (-1 for the root SpineBase).
JOINT_PARENTS: tuple[int, ...] = tuple(
    next((p for p, c in BONES if c == j), -1) for j in range(N_JOINTS)
)

#: (24,) capsule radius of every bone [m]; torso bones are thick so the person reads as one.
BONE_RADII: tuple[float, ...] = (
    0.12,
    0.13,
    0.05,
    0.055,
    0.055,
    0.05,
    0.042,
    0.035,
    0.02,
    0.015,
    0.055,
    0.05,
    0.042,
    0.035,
    0.02,
    0.015,
    0.08,
    0.075,
    0.055,
    0.04,
    0.08,
    0.075,
    0.055,
    0.04,
)

#: Mocap body name of every Kinect joint, e.g. ``human_hand_right`` for joint 11.
JOINT_BODY_NAMES: tuple[str, ...] = tuple(f"human_{snake_case(n)}" for n in JOINT_NAMES)
#: Mocap body name of every bone, named after its child joint, e.g. ``human_bone_elbow_right``.
BONE_BODY_NAMES: tuple[str, ...] = tuple(
    f"human_bone_{snake_case(JOINT_NAMES[c])}" for _, c in BONES
)

_PARENT_IDX = np.array([p for p, _ in BONES])
_CHILD_IDX = np.array([c for _, c in BONES])


def quat_z_to(u: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) rotating +z onto the unit vectors ``u``.

    Args:
        u: (..., 3) unit vectors.

    Returns:
        (..., 4) quaternions; the half-way construction q = (1 + z.u, z x u) normalised, with a
        180 degree turn about x where u = -z (the construction degenerates there).
    """
    u = np.asarray(u, dtype=float)
    q = np.stack([1.0 + u[..., 2], -u[..., 1], u[..., 0], np.zeros(u.shape[:-1])], axis=-1)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    flipped = norm[..., 0] < 1e-9
    q = np.where(norm > 1e-9, q / np.maximum(norm, 1e-12), 0.0)
    q[flipped] = (0.0, 1.0, 0.0, 0.0)
    return q


@dataclasses.dataclass(frozen=True)
class BonePoses:
    """Capsule bones for a batch of skeleton poses.

    Attributes:
        pos: (..., 24, 3) [m] bone midpoints.
        quat: (..., 24, 4) rotation of the bone body's +z axis onto the bone (w, x, y, z).
        half_length: (..., 24) [m] half the joint-to-joint distance.
    """

    pos: np.ndarray
    quat: np.ndarray
    half_length: np.ndarray


def bone_poses(joints: np.ndarray) -> BonePoses:
    """Bone bodies' poses from joint positions.

    Args:
        joints: (..., 25, 3) [m] joint positions (any frame; the result is in the same frame).

    Returns:
        The bones' midpoints, orientations and half-lengths; a zero-length bone keeps +z.
    """
    joints = np.asarray(joints, dtype=float)
    a = joints[..., _PARENT_IDX, :]
    b = joints[..., _CHILD_IDX, :]
    v = b - a  # (..., 24, 3)
    length = np.linalg.norm(v, axis=-1)
    u = np.where(length[..., None] > 1e-9, v / np.maximum(length[..., None], 1e-12), (0, 0, 1.0))
    return BonePoses(pos=0.5 * (a + b), quat=quat_z_to(u), half_length=0.5 * length)


@dataclasses.dataclass(frozen=True)
class SpineCylinder:
    """The paper's cylinder baseline costmap for a batch of poses (or one pose).

    Attributes:
        center: (..., 3) [m] midpoint between SpineBase and Head.
        quat: (..., 4) rotation of +z onto the SpineBase -> Head axis (w, x, y, z).
        half_height: (...,) [m] half the SpineBase-Head distance.
        radius: (...,) [m] horizontal (world x-y) distance of HandRight from SpineMid: the arm's
            reach, as in the original implementation's RViz marker (costmap_marker.cpp).
    """

    center: np.ndarray
    quat: np.ndarray
    half_height: np.ndarray
    radius: np.ndarray

    def __getitem__(self, k: int | slice | np.ndarray) -> SpineCylinder:
        """The cylinder(s) at batch index ``k``."""
        return SpineCylinder(self.center[k], self.quat[k], self.half_height[k], self.radius[k])


def spine_cylinder(joints: np.ndarray, *, hand: int = 11) -> SpineCylinder:
    """Cylinder baseline from world-frame (z up) joint positions.

    Args:
        joints: (..., 25, 3) [m] joint positions in a z-up frame.
        hand: Joint whose horizontal distance from SpineMid is the radius (default HandRight).

    Returns:
        The cylinder around the spine, from SpineBase (0) to Head (3).
    """
    joints = np.asarray(joints, dtype=float)
    base, head, mid = joints[..., 0, :], joints[..., 3, :], joints[..., 1, :]
    axis = head - base
    length = np.linalg.norm(axis, axis=-1)
    u = np.where(length[..., None] > 1e-9, axis / np.maximum(length[..., None], 1e-12), (0, 0, 1.0))
    reach = np.linalg.norm((joints[..., hand, :] - mid)[..., :2], axis=-1)
    return SpineCylinder(
        center=0.5 * (base + head), quat=quat_z_to(u), half_height=0.5 * length, radius=reach
    )
