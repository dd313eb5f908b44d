"""The arm against the person, measured by MuJoCo alone: ``mj_geomDistance`` of every geom pair.

Independent of the planner's body points and capsule distances (:mod:`mjcost.sim.body`): the scene
is posed (arm at q, the person at the same time), then every collision geom of the arm's movable
bodies is measured against every bone capsule the scene draws (meshes through their convex hull).
A negative distance is a contact; this is what the videos, ``metrics.json`` and the benchmarks
report per bone.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from mjcost.sim.body import BONE_LABELS, bone_clearances
from mjcost.sim.compiled_scene import Scene
from mjcost.sim.distance import ArmDistance
from mjcost.sim.posing import human_bodies, pose_human
from mjcost.sim.skeleton import bone_poses

__all__ = ["SCREEN_M", "BodyContact", "arm_collision_geoms", "body_contact", "measure_body"]

#: [m] a screened pair farther than this is not measured (see :func:`body_contact`).
SCREEN_M = 0.05
# [m] pairs farther than this are not resolved exactly (only their sign matters below it).
_DISTMAX = 0.5


@dataclasses.dataclass(frozen=True, eq=False)
class BodyContact:
    """The arm's geoms against the person's bone capsules over a trajectory.

    Attributes:
        clearance: (T, 24) [m] smallest signed distance of any arm geom to each bone.
    """

    clearance: np.ndarray

    @property
    def min_clearance(self) -> np.ndarray:
        """(T,) [m] the arm's clearance to the whole body per sample."""
        return self.clearance.min(axis=1)

    @property
    def max_depth_m(self) -> float:
        """[m] deepest contact (0: none)."""
        return float(max(0.0, -self.clearance.min())) if self.clearance.size else 0.0

    @property
    def frames_in_contact(self) -> int:
        """Samples in which some arm geom is inside some bone."""
        return int((self.clearance < 0).any(axis=1).sum())

    def touched(self) -> np.ndarray:
        """(T, 24) bool: bone b is entered at sample t."""
        return self.clearance < 0

    def summary(self) -> dict[str, object]:
        """JSON-ready: totals and, per touched bone, frames in contact and max depth."""
        per = {}
        for b, label in enumerate(BONE_LABELS):
            inside = self.clearance[:, b] < 0
            if inside.any():
                per[label] = {
                    "frames_in_contact": int(inside.sum()),
                    "max_depth_m": float(-self.clearance[:, b].min()),
                }
        worst = int(np.argmin(self.clearance.min(axis=0))) if self.clearance.size else 0
        return {
            "body_frames_in_contact": self.frames_in_contact,
            "body_max_depth_m": self.max_depth_m,
            "body_min_clearance_m": float(self.clearance.min()) if self.clearance.size else None,
            "body_deepest_bone": BONE_LABELS[worst] if self.max_depth_m > 0 else None,
            "body_parts": per,
        }


def arm_collision_geoms(scene: Scene) -> np.ndarray:
    """Collision geoms (contype or conaffinity set) of the arm's bodies a joint moves."""
    m = scene.model
    out = []
    for b in scene.arm_body_ids:
        if m.body_weldid[b] == 0:
            continue
        for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]):
            if m.geom_contype[g] or m.geom_conaffinity[g]:
                out.append(g)
    return np.array(out, dtype=int)


def body_contact(
    scene: Scene, q: np.ndarray, joints: np.ndarray, *, screen: np.ndarray | None = None
) -> BodyContact:
    """Measure the arm at ``q`` (T, n) [rad] against the person at ``joints`` (T, 25, 3) [m].

    Uses its own ``MjData`` (the scene's is left alone) and restores the bone capsules' sizes
    it stretches to each sample (the model's, shared with rendering). ``screen`` (T, 24) [m],
    e.g. :func:`mjcost.sim.body.bone_clearances` of the planner's body points, skips the pairs
    it puts farther than :data:`SCREEN_M` (their clearance is then the screen's): the points
    agree with the geoms to within a centimetre outside, so no contact is skipped.
    """
    m = scene.model
    d = mujoco.MjData(m)
    arm = arm_collision_geoms(scene)
    human = human_bodies(m)
    bones = human.bone_geom_ids
    saved = (m.geom_size[bones].copy(), m.geom_rbound[bones].copy(), m.geom_aabb[bones].copy())
    poses = bone_poses(joints)
    out = np.full((len(q), len(bones)), _DISTMAX)
    fromto = np.zeros(6)
    try:
        for t in range(len(q)):
            d.qpos[scene.arm_qpos_adr] = q[t]
            pose_human(m, d, human, joints[t], poses.pos[t], poses.quat[t], poses.half_length[t])
            mujoco.mj_kinematics(m, d)
            for j, bg in enumerate(bones):
                if screen is not None and screen[t, j] > SCREEN_M:
                    out[t, j] = screen[t, j]
                    continue
                best = _DISTMAX
                for g in arm:
                    best = min(
                        best, mujoco.mj_geomDistance(m, d, int(g), int(bg), _DISTMAX, fromto)
                    )
                out[t, j] = best
    finally:
        m.geom_size[bones], m.geom_rbound[bones], m.geom_aabb[bones] = saved
    return BodyContact(clearance=out)


def measure_body(
    scene: Scene, distance: ArmDistance, q: np.ndarray, joints: np.ndarray
) -> BodyContact:
    """:func:`body_contact` of the arm at ``q`` (T, n) [rad], screened by the body points of
    ``distance`` (the scene's arm) against the person at ``joints`` (T, 25, 3) [m]."""
    pos = distance.frames(q).positions
    screen = bone_clearances(pos, distance.points.radii, joints)
    return body_contact(scene, q, joints, screen=screen)
