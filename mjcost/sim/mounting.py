"""Where the arm stands, which way it faces, and which home pose it starts from.

* :func:`mount_arm`: the placement (:class:`mjcost.sim.replay.Placement`) gives the base
  position and a heading towards the person; the arm's +x axis is turned that way (plus
  ``yaw_offset``). An arm whose fixed base is at least
  :data:`mjcost.sim.arm_model.OWN_PEDESTAL_MIN_HEIGHT` tall brings its own pedestal: with
  ``mount="auto"`` it stands on the floor (its lowest fixed geom at z = 0); any other arm stands
  on mjcost's cylinder pedestal at the placement's height.
* :func:`choose_home`: the given home, else the arm file's keyframe ``home``, else a searched safe
  pose (:func:`mjcost.sim.home.find_safe_home`), written into the scene.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from mjcost.sim.arm_config import ArmConfig
from mjcost.sim.arm_model import OWN_PEDESTAL_MIN_HEIGHT, fixed_extent, load_arm_model
from mjcost.sim.home import PERSON_MARGIN, HomeChoice, find_safe_home, home_clearances

if TYPE_CHECKING:
    from mjcost.sim.compiled_scene import Scene
    from mjcost.sim.replay import HumanTrajectory, Placement

__all__ = ["Mount", "choose_home", "mount_arm"]

# [m] a base starting farther than this from the arm file's origin is moved onto the pedestal
_BASE_OFFSET_TOLERANCE = 0.005


@dataclasses.dataclass(frozen=True)
class Mount:
    """How the arm is mounted.

    Attributes:
        base_pos: (3,) [m] the arm file's origin in the world.
        base_yaw: [rad] heading of the arm's +x axis.
        pedestal: mjcost adds its cylinder pedestal under the arm.
        kind: ``"pedestal"`` or ``"floor"``.
        own_pedestal_m: [m] height of the arm's own fixed base (0: none).
        reason: One sentence for the report.
        pedestal_height: [m] height of mjcost's pedestal (0 without one).
    """

    base_pos: tuple[float, float, float]
    base_yaw: float
    pedestal: bool
    kind: str
    own_pedestal_m: float
    reason: str
    pedestal_height: float = 0.0

    def summary(self) -> dict[str, object]:
        """JSON-ready fields."""
        return {
            "base_pos_m": list(self.base_pos),
            "base_yaw_rad": self.base_yaw,
            "kind": self.kind,
            "mjcost_pedestal": self.pedestal,
            "pedestal_height_m": self.pedestal_height,
            "own_pedestal_m": self.own_pedestal_m,
            "reason": self.reason,
        }


def mount_arm(
    arm: ArmConfig | None, placement: Placement, mount: str = "auto", yaw_offset: float = 0.0
) -> Mount:
    """The arm's mount for a placement (see the module docstring)."""
    arm = ArmConfig.builtin() if arm is None else arm
    z0, z1 = fixed_extent(load_arm_model(arm.path), arm.joints)
    height = z1 - z0 if z1 - z0 >= OWN_PEDESTAL_MIN_HEIGHT else 0.0
    kind = mount if mount != "auto" else ("floor" if height > 0 else "pedestal")
    x, y, z = (float(v) for v in placement.base_pos)
    yaw = float(placement.base_yaw) + float(yaw_offset)
    facing = f"+x facing the person (yaw {np.degrees(yaw):.0f} deg)"
    if yaw_offset:
        facing = (
            f"+x turned {np.degrees(yaw_offset):+.0f} deg from facing the person "
            f"(base_yaw_offset; yaw {np.degrees(yaw):.0f} deg)"
        )
    if kind == "floor":
        why = (
            f"on the floor on its own {height:.2f} m pedestal"
            if height > 0
            else "on the floor (mount=floor)"
        )
        return Mount((x, y, max(0.0, -z0)), yaw, False, kind, height, f"{why}, {facing}", 0.0)
    # an arm file whose base does not start at its origin (xArm: 0.12 m up) stands with its
    # lowest fixed geom on the pedestal, not floating above it or sunk into it
    shift = -z0 if abs(z0) > _BASE_OFFSET_TOLERANCE else 0.0
    why = f"on a {z:.2f} m pedestal (the placement's), {facing}"
    if shift:
        why += f"; its base starts {z0:+.3f} m from the file's origin, so the origin is moved"
    return Mount((x, y, z + shift), yaw, True, kind, height, why, z)


def _has_home_key(scene: Scene) -> bool:
    model = load_arm_model(scene.arm.path)
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home") >= 0


def choose_home(scene: Scene, human: HumanTrajectory, given_by: str = "task file") -> HomeChoice:
    """The scene's home pose and why: given (``given_by`` names who), the arm file's keyframe
    ``home``, or a safe pose searched over ``human``; the scene is reset to it."""
    if scene.arm.home is not None:
        source, reason = given_by, f"given ({given_by})"
    elif _has_home_key(scene):
        source, reason = "keyframe home", "the arm file's keyframe 'home'"
    else:
        choice = find_safe_home(scene, human)
        scene.home_q = choice.q.copy()
        scene.reset()
        return choice
    person, static, costmap, _ = home_clearances(scene, human, scene.home_q)
    reason += f", {person:.2f} m from the person over the clip"
    if person < PERSON_MARGIN:
        reason += f" (closer than {PERSON_MARGIN:g} m: give [robot] home or --start)"
    return HomeChoice(scene.home_q.copy(), source, reason, person, static, costmap)
