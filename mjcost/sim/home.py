"""A safe home pose for an arm that does not name one.

A third-party arm's ``qpos0`` is often its zero pose, e.g. a UR arm stretched out horizontally,
straight into the person standing in front of it. When the arm file has no keyframe named
``home`` (and the user gave none), :func:`find_safe_home` searches a retracted configuration:

1. seeded random configurations inside the joint limits (continuous joints: ``qpos0`` ± π);
2. ranked by how retracted they are: the largest horizontal distance of any arm body from the
   base axis, plus how far the end effector hangs below the base;
3. the first, in that order, whose collision geoms keep :data:`PERSON_MARGIN` from the person's
   bone capsules at every sampled frame of the clip, :data:`SCENE_MARGIN` from the static scene
   and the active costmap spheres, and do not touch each other
   (``mujoco.mj_geomDistance`` between the geoms themselves: meshes and primitives alike).

When none is clear the clearest one is taken and the reason says so.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Iterator
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from mjcost.sim.limits import sampling_bounds

if TYPE_CHECKING:
    from mjcost.sim.compiled_scene import Scene
    from mjcost.sim.replay import HumanTrajectory

__all__ = ["HomeChoice", "PERSON_MARGIN", "SCENE_MARGIN", "find_safe_home", "home_clearances"]

#: [m] clearance a searched home keeps from the person's body over the whole clip.
PERSON_MARGIN = 0.15
#: [m] clearance from the static scene and the costmap spheres.
SCENE_MARGIN = 0.03
_CANDIDATES = 400
_FRAMES = 8
_BELOW_WEIGHT = 0.5  # [m/m] a hanging end effector counts half as much as reach
_FAR = 1.0  # [m] distances beyond this are reported as this


@dataclasses.dataclass(frozen=True)
class HomeChoice:
    """The home pose a plan starts from and why.

    Attributes:
        q: (n,) [rad] the home configuration.
        source: ``"keyframe home"``, ``"task file"``, ``"command line"``, ``"search"``.
        reason: One sentence for the report.
        person_m, scene_m, costmap_m: [m] its smallest clearance to the person (over the
            clip), the static scene and the costmap (None: not measured).
    """

    q: np.ndarray
    source: str
    reason: str
    person_m: float | None = None
    scene_m: float | None = None
    costmap_m: float | None = None

    def summary(self) -> dict[str, object]:
        """JSON-ready fields."""
        return {
            "q": [float(v) for v in self.q],
            "source": self.source,
            "reason": self.reason,
            "clearance_person_m": self.person_m,
            "clearance_scene_m": self.scene_m,
            "clearance_costmap_m": self.costmap_m,
        }


def _moving_arm_geoms(scene: Scene) -> np.ndarray:
    m = scene.model
    movers = {int(m.jnt_bodyid[j]) for j in scene.arm_joint_ids}
    moving = []
    for b in scene.arm_body_ids:
        a = int(b)
        while a > 0 and a not in movers:
            a = int(m.body_parentid[a])
        if a > 0:
            moving.append(int(b))
    geoms = [
        g
        for g in range(m.ngeom)
        if int(m.geom_bodyid[g]) in moving and (m.geom_contype[g] or m.geom_conaffinity[g])
    ]
    return np.array(geoms, dtype=int)


class _Clearance:
    """Geom-to-geom distances of the arm at a configuration (its own MjData)."""

    def __init__(self, scene: Scene, human: HumanTrajectory) -> None:
        from mjcost.sim.sdf import static_geom_ids

        self.scene = scene
        self.human = human
        m = scene.model
        self.data = mujoco.MjData(m)
        self.arm = _moving_arm_geoms(scene)
        self.static = np.array(
            list(static_geom_ids(m, exclude_bodies=scene.arm_body_ids)), dtype=int
        )
        self.person = np.asarray(scene.human_bone_geom_ids, dtype=int)
        self.costmap = np.array([s.geom_id for s in scene.active_spheres], dtype=int)
        self.self_pairs = self._self_pairs()

    def _self_pairs(self) -> list[tuple[int, int]]:
        """Arm geom pairs on different, non-adjacent bodies that are apart at qpos0 (pairs
        that overlap there overlap by design)."""
        m, d = self.scene.model, self.data
        mujoco.mj_resetData(m, d)
        mujoco.mj_kinematics(m, d)
        pairs = []
        for i, a in enumerate(self.arm):
            for b in self.arm[i + 1 :]:
                ba, bb = int(m.geom_bodyid[a]), int(m.geom_bodyid[b])
                if ba == bb or int(m.body_parentid[ba]) == bb or int(m.body_parentid[bb]) == ba:
                    continue
                if mujoco.mj_geomDistance(m, d, int(a), int(b), 0.01, None) >= 0.005:
                    pairs.append((int(a), int(b)))
        return pairs

    def _min(self, geoms_a: np.ndarray, geoms_b: np.ndarray, cap: float) -> float:
        m, d = self.scene.model, self.data
        best = cap
        for a in geoms_a:
            pa, ra = d.geom_xpos[a], m.geom_rbound[a]
            for b in geoms_b:
                rb = m.geom_rbound[b]
                if rb > 0 and np.linalg.norm(d.geom_xpos[b] - pa) - ra - rb > best:
                    continue  # bounding spheres already farther than the best so far
                best = min(best, mujoco.mj_geomDistance(m, d, int(a), int(b), best, None))
        return float(best)

    def set_q(self, q: np.ndarray) -> None:
        d = self.data
        d.qpos[self.scene.arm_qpos_adr] = q
        mujoco.mj_kinematics(self.scene.model, d)

    def measure(self, q: np.ndarray, *, stop_below: float = -np.inf) -> tuple[float, ...]:
        """(person, scene, costmap, self) [m] smallest clearances at ``q`` over the clip."""
        self.set_q(q)
        m, d = self.scene.model, self.data
        selfd = _FAR
        for a, b in self.self_pairs:
            selfd = min(selfd, mujoco.mj_geomDistance(m, d, a, b, 0.05, None))
        static = self._min(self.arm, self.static, _FAR)
        person, costmap = _FAR, _FAR
        frames = np.unique(np.linspace(0, len(self.human.times) - 1, _FRAMES).astype(int))
        for k in frames:
            self.scene.set_human_frame(self.human, int(k))
            d.mocap_pos[:] = self.scene.data.mocap_pos
            d.mocap_quat[:] = self.scene.data.mocap_quat
            mujoco.mj_kinematics(m, d)
            person = min(person, self._min(self.arm, self.person, person))
            costmap = min(costmap, self._min(self.arm, self.costmap, costmap))
            if person < stop_below:
                break
        return person, static, costmap, selfd


@contextlib.contextmanager
def _person_restored(scene: Scene) -> Iterator[None]:
    """Posing the person frame by frame edits the scene's mocap and its bones' sizes: put them
    back afterwards (the scene looks as it did before the search)."""
    m, d, bones = scene.model, scene.data, scene.human_bone_geom_ids
    saved = (d.mocap_pos.copy(), d.mocap_quat.copy())
    sizes = (m.geom_size[bones].copy(), m.geom_rbound[bones].copy(), m.geom_aabb[bones].copy())
    try:
        yield
    finally:
        d.mocap_pos[:], d.mocap_quat[:] = saved
        m.geom_size[bones], m.geom_rbound[bones], m.geom_aabb[bones] = sizes
        mujoco.mj_forward(m, d)


def home_clearances(scene: Scene, human: HumanTrajectory, q: np.ndarray) -> tuple[float, ...]:
    """(person, scene, costmap, self) [m] clearances of the arm at ``q`` over ``human``."""
    with _person_restored(scene):
        return _Clearance(scene, human).measure(np.asarray(q, dtype=float))


def _retraction(scene: Scene, data: mujoco.MjData) -> float:
    arm = scene.arm_body_ids
    xy = data.xpos[arm, :2] - scene.base_pos[:2]
    reach = float(np.max(np.hypot(xy[:, 0], xy[:, 1])))
    below = max(0.0, float(scene.base_pos[2] - data.site_xpos[scene.ee_site_id, 2]))
    return reach + _BELOW_WEIGHT * below


def find_safe_home(
    scene: Scene, human: HumanTrajectory, rng: np.random.Generator | None = None
) -> HomeChoice:
    """A retracted configuration clear of the person, the scene and the costmap (see module).

    Args:
        scene: The composed scene (its active costmap, its static geoms).
        human: The person over the clip (e.g. ``replay.sample(times)``).
        rng: Candidate sampling (default: seeded, so the same arm gets the same home).
    """
    with _person_restored(scene):
        return _search(scene, human, np.random.default_rng(0) if rng is None else rng)


def _search(scene: Scene, human: HumanTrajectory, rng: np.random.Generator) -> HomeChoice:
    check = _Clearance(scene, human)
    lo, hi = sampling_bounds(scene.joint_limits[:, 0], scene.joint_limits[:, 1], scene.home_q)
    qs = np.vstack([scene.home_q, rng.uniform(lo, hi, (_CANDIDATES, scene.n_arm))])
    score = np.empty(len(qs))
    for i, q in enumerate(qs):
        check.set_q(q)
        score[i] = _retraction(scene, check.data)
    best, best_worst = None, -np.inf
    for i in np.argsort(score, kind="stable"):
        person, static, costmap, selfd = check.measure(qs[i], stop_below=PERSON_MARGIN)
        worst = min(person - PERSON_MARGIN, static - SCENE_MARGIN, costmap - SCENE_MARGIN, selfd)
        if worst >= 0:
            return HomeChoice(
                qs[i].copy(),
                "search",
                f"no keyframe 'home' in the arm file: the most retracted of {len(qs)} seeded "
                f"configurations clear of the person ({PERSON_MARGIN:g} m), the scene and the "
                f"costmap ({SCENE_MARGIN:g} m) over the clip",
                person,
                static,
                costmap,
            )
        if worst > best_worst:
            best, best_worst = (i, person, static, costmap), worst
    assert best is not None
    i, person, static, costmap = best
    return HomeChoice(
        qs[i].copy(),
        "search",
        f"no keyframe 'home' and no configuration of {len(qs)} clear of everything: the "
        f"clearest one ({best_worst:+.3f} m against the margins)",
        person,
        static,
        costmap,
    )
