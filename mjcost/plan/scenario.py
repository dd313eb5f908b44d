"""A planning scenario: which recording, which costmap, which arm, where everything stands.

A :class:`Scenario` is small, frozen and JSON-serialisable, so a plan directory can record
exactly what was planned and ``mjcost render`` / ``mjcost run`` can rebuild the same world:
the recording's roles (demonstrator r, partner h), the scene with the costmap sphere(s) on h's
hand, the arm standing where r stood, and the planner's time grid over the clip.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from irl.data.demos import DEFAULT_EE_JOINT
from irl.data.recording import Recording
from mjcost.errors import InvalidParameterError
from mjcost.sim.body import BODY_MARGIN, BODY_MODES
from mjcost.sim.replay import FACING_HUMAN_XY, PEDESTAL_HEIGHT, HumanReplay, Placement

if TYPE_CHECKING:  # the scene imports MuJoCo; the CLI and task files read Scenario's defaults
    from mjcost.sim.arm_config import ArmConfig
    from mjcost.sim.compiled_scene import Scene

__all__ = [
    "Scenario",
    "World",
    "load_recording",
    "DEFAULT_BASE_HEIGHT_OFFSET",
    "MIN_FRAMES",
    "per_joint",
    "PLACEMENTS",
    "MOUNTS",
]

#: Fewest frames with both people that a recording needs to be planned around.
MIN_FRAMES = 3

#: Values of ``Scenario.placement``.
PLACEMENTS = ("demonstrator", "facing")

#: Values of ``Scenario.mount``: ``auto`` stands an arm that brings its own pedestal on the
#: floor and puts any other on mjcost's pedestal.
MOUNTS = ("auto", "pedestal", "floor")

#: Values of ``Scenario.limits_from``: who gave the joint-limit overrides.
LIMIT_GIVERS = ("command line", "task file")

#: Lowers the arm base so its shoulder joint (joint2, 0.333 m above the Panda's base) sits at
#: the demonstrator's shoulder height: r's hand path then lies inside the arm's reach.
DEFAULT_BASE_HEIGHT_OFFSET = -0.333


def per_joint(value: float | Sequence[float] | None) -> tuple[float, ...] | None:
    """A joint limit given once for every joint or once per joint, as a tuple (None: not set)."""
    return None if value is None else tuple(float(x) for x in np.atleast_1d(value))


def load_recording(
    path: str | Path,
    data: Mapping[str, Any] | None = None,
    partner: str | Path | None = None,
) -> Recording:
    """Read a motion-capture recording by file type (``.skeleton``, ``.c3d``, ``.bvh``).

    Args:
        path: The recording (a BVH demonstration: its first file).
        data: :class:`irl.data.formats.DataFormat` fields (format, mapping, units, up axis).
        partner: A BVH demonstration's second file (default: by the pair rule).
    """
    from irl.data.corpus import read_recording
    from irl.data.formats import DataFormat

    p = Path(path)
    if not p.exists():
        raise InvalidParameterError(f"recording {p} does not exist")
    return read_recording(p, DataFormat(**(data or {})), partner=partner)


@dataclasses.dataclass(frozen=True)
class Scenario:
    """What to plan around.

    Attributes:
        recording: Path of the recording file.
        radii: Task name -> costmap sphere radius [m]; ``active`` selects the planned one.
        active: The active task (default: the first of ``radii``).
        robot_body: Body index of the demonstrator r (None: chosen by motion, see
            :func:`irl.data.demos.two_person_demo`).
        human_body: Body index of the partner h (None: the other actor).
        ee_joint: r's end-effector joint name.
        arm_path: MJCF of a user arm (None: the built-in 7-DOF arm).
        ee_site: End-effector site (or body) of a user arm (None: inferred,
            :func:`mjcost.sim.arm_model.infer_arm`).
        arm_joints: Joint names of a user arm (None: its chain's hinge/slide joints).
        arm_home: Home configuration of a user arm [rad] (None: its keyframe ``home``, else a
            searched safe pose, :mod:`mjcost.sim.home`).
        mount: ``"auto"``, ``"pedestal"`` (on mjcost's pedestal, at the placement's height) or
            ``"floor"`` (the arm's lowest fixed geom on the floor: an arm with its own
            pedestal); see :data:`MOUNTS`.
        base_yaw_offset: [rad] added to the placement's heading (0: the arm's +x axis points
            at the person).
        limits_from: Who gave ``velocity_limit`` ... (:data:`LIMIT_GIVERS`; reported as
            ``limits_source``).
        n_waypoints: Waypoints of the time grid.
        base_height_offset: [m] added to the pedestal height (see
            :data:`DEFAULT_BASE_HEIGHT_OFFSET`).
        placement: ``"demonstrator"`` (the arm stands where r stood, facing h) or
            ``"facing"`` (h's mean position at ``human_xy``, facing an arm at the origin on a
            ``base_height`` pedestal).
        human_xy: (2,) [m] where h stands with ``placement="facing"``.
        base_height: [m] pedestal height with ``placement="facing"``.
        velocity_limit, acceleration_limit, jerk_limit: Overrides of the arm model's joint
            limits (:mod:`mjcost.sim.limits`): one value for every joint or one per joint; None
            keeps the model's.
        data: Recording format and mapping (:class:`irl.data.formats.DataFormat` fields) for C3D
            and BVH recordings; None: by extension, the presets.
        partner: A BVH demonstration's second file (None: by the pair rule).
        parts: The active task's costmap spheres as (Kinect joint name, radius [m]) pairs, one
            per body part of h (e.g. ``(("HandRight", 0.5), ("Head", 0.7))``); empty: one
            sphere on the right hand with the task's radius. The first pair's radius is the
            task's radius.
        body: ``"obstacle"`` (the person's bone capsules are a hard constraint) or ``"ignore"``
            (the paper's setting: only the costmap), :data:`mjcost.sim.body.BODY_MODES`.
        body_margin: [m] safety margin on the person's capsules (:data:`mjcost.sim.body.BODY_MARGIN`).
    """

    recording: str
    radii: tuple[tuple[str, float], ...] = (("default", 0.5),)
    active: str | None = None
    robot_body: int | None = None
    human_body: int | None = None
    ee_joint: str = DEFAULT_EE_JOINT
    arm_path: str | None = None
    ee_site: str | None = None
    arm_joints: tuple[str, ...] | None = None
    arm_home: tuple[float, ...] | None = None
    mount: str = MOUNTS[0]
    base_yaw_offset: float = 0.0
    limits_from: str = LIMIT_GIVERS[0]
    n_waypoints: int = 64
    base_height_offset: float = DEFAULT_BASE_HEIGHT_OFFSET
    placement: str = PLACEMENTS[0]
    human_xy: tuple[float, float] = FACING_HUMAN_XY
    base_height: float = PEDESTAL_HEIGHT
    velocity_limit: tuple[float, ...] | None = None
    acceleration_limit: tuple[float, ...] | None = None
    jerk_limit: tuple[float, ...] | None = None
    data: dict[str, Any] | None = None
    partner: str | None = None
    parts: tuple[tuple[str, float], ...] = ()
    body: str = BODY_MODES[0]
    body_margin: float = BODY_MARGIN

    def __post_init__(self) -> None:
        parts = self.parts
        if isinstance(parts, Mapping):
            parts = tuple(parts.items())
        parts = tuple((str(k), float(v)) for k, v in parts)
        object.__setattr__(self, "parts", parts)
        radii = self.radii
        if isinstance(radii, Mapping):
            radii = tuple(radii.items())
        radii = tuple((str(k), float(v)) for k, v in radii)
        if parts and radii:  # the active task's radius is its first part's
            active = self.active if self.active is not None else radii[0][0]
            radii = tuple((k, parts[0][1] if k == active else v) for k, v in radii)
        object.__setattr__(self, "radii", radii)
        if not radii:
            raise InvalidParameterError("a scenario needs at least one costmap radius")
        for task, r in radii:
            if not (np.isfinite(r) and r > 0):
                raise InvalidParameterError(f"radius of task {task!r} must be > 0 [m], got {r}")
        names = [k for k, _ in radii]
        if self.active is not None and self.active not in names:
            raise InvalidParameterError(
                f"active task {self.active!r} is not among the radii; valid choices: "
                + ", ".join(names)
            )
        if self.placement not in PLACEMENTS:
            raise InvalidParameterError(
                f"unknown placement {self.placement!r}; valid choices: {', '.join(PLACEMENTS)}"
            )
        object.__setattr__(self, "human_xy", tuple(float(v) for v in self.human_xy))
        for name in ("base_height_offset", "base_height"):
            if not np.isfinite(getattr(self, name)):
                raise InvalidParameterError(f"{name} must be finite [m], got {getattr(self, name)}")
        if not np.all(np.isfinite(self.human_xy)):
            raise InvalidParameterError(f"human_xy must be finite [m], got {self.human_xy}")
        for name in ("velocity_limit", "acceleration_limit", "jerk_limit"):
            v = per_joint(getattr(self, name))
            if v is None:
                continue
            if not v or not all(np.isfinite(x) and x > 0 for x in v):
                raise InvalidParameterError(
                    f"{name} (--{name.replace('_', '-')} / robot.{name}) must be finite values > 0, "
                    f"got {list(v)}"
                )
            object.__setattr__(self, name, v)
        if self.n_waypoints < 3:
            raise InvalidParameterError(f"n_waypoints must be >= 3, got {self.n_waypoints}")
        if self.arm_joints is not None and not self.arm_joints:
            object.__setattr__(self, "arm_joints", None)  # an empty list: infer them
        if self.arm_joints is not None:
            object.__setattr__(self, "arm_joints", tuple(self.arm_joints))
        if self.arm_home is not None:
            object.__setattr__(self, "arm_home", tuple(float(v) for v in self.arm_home))
            if not all(np.isfinite(self.arm_home)):
                raise InvalidParameterError(f"robot.home must be finite [rad], got {self.arm_home}")
        if self.mount not in MOUNTS:
            raise InvalidParameterError(
                f"unknown mount {self.mount!r} (--mount / robot.mount); valid choices: "
                f"{', '.join(MOUNTS)}"
            )
        if self.limits_from not in LIMIT_GIVERS:
            raise InvalidParameterError(
                f"unknown limits_from {self.limits_from!r}; valid choices: {', '.join(LIMIT_GIVERS)}"
            )
        if not np.isfinite(self.base_yaw_offset):
            raise InvalidParameterError(
                f"base_yaw_offset must be finite [rad], got {self.base_yaw_offset}"
            )

    @property
    def active_task(self) -> str:
        """The planned task."""
        return self.active if self.active is not None else self.radii[0][0]

    @property
    def radius(self) -> float:
        """[m] the active task's radius."""
        return dict(self.radii)[self.active_task]

    def arm_config(self) -> ArmConfig | None:
        """The user arm, or None for the built-in one (its site and joints inferred where not
        given: :func:`mjcost.sim.arm_model.infer_arm`)."""
        if self.arm_path is None:
            return None
        from mjcost.sim.arm_config import ArmConfig
        from mjcost.sim.arm_model import infer_arm, load_arm_model

        chain = infer_arm(
            load_arm_model(self.arm_path), self.ee_site, self.arm_joints, where=self.arm_path
        )
        return ArmConfig(
            path=Path(self.arm_path), ee_site=chain.ee_site, joints=chain.joints, home=self.arm_home
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (see :meth:`from_dict`)."""
        d = dataclasses.asdict(self)
        d["radii"] = dict(self.radii)
        d["arm_joints"] = None if self.arm_joints is None else list(self.arm_joints)
        d["arm_home"] = None if self.arm_home is None else list(self.arm_home)
        d["human_xy"] = list(self.human_xy)
        d["parts"] = dict(self.parts)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Scenario:
        """Inverse of :meth:`to_dict`; unknown keys are an error that lists the valid ones."""
        valid = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - valid
        if unknown:
            raise InvalidParameterError(
                f"unknown scenario keys {sorted(unknown)}; valid keys: {', '.join(sorted(valid))}"
            )
        kw = dict(d)
        if isinstance(kw.get("radii"), Mapping):
            kw["radii"] = tuple(kw["radii"].items())
        for key in ("arm_joints", "arm_home", "velocity_limit", "acceleration_limit", "jerk_limit"):
            if kw.get(key) is not None:
                kw[key] = tuple(kw[key])
        if isinstance(kw.get("parts"), Mapping):
            kw["parts"] = tuple(kw["parts"].items())
        return cls(**kw)

    def save(self, path: str | Path) -> Path:
        """Write ``scenario.json`` atomically."""
        from irl.io import atomic_write_json

        return atomic_write_json(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read a scenario file written by :meth:`save`."""
        p = Path(path)
        try:
            data = json.loads(p.read_text())
        except FileNotFoundError as exc:
            raise InvalidParameterError(f"scenario file {p} does not exist") from exc
        except json.JSONDecodeError as exc:
            raise InvalidParameterError(f"{p}:{exc.lineno}: not valid JSON ({exc.msg})") from exc
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidParameterError(f"scenario file {p} cannot be read: {exc}") from exc
        if not isinstance(data, Mapping):
            raise InvalidParameterError(f"{p}: a scenario must be a JSON object, got {data!r}")
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as exc:  # a missing key, a wrong type (damaged file)
            if isinstance(exc, InvalidParameterError):
                raise InvalidParameterError(f"{p}: {exc}") from exc
            raise InvalidParameterError(f"{p}: not a scenario written by mjcost ({exc})") from exc

    def build(self, recording: Recording | None = None) -> World:
        """Read the recording (unless given), assign roles, place it, build the scene."""
        from irl.data.demos import two_person_demo

        rec = (
            load_recording(self.recording, self.data, self.partner)
            if recording is None
            else recording
        )
        demo = two_person_demo(rec, ee_joint=self.ee_joint, robot=self.robot_body)
        human = demo.human_body if self.human_body is None else int(self.human_body)
        robot = demo.robot_body
        both = int(np.count_nonzero(rec.present[:, [human, robot]].all(axis=1)))
        if both < MIN_FRAMES:
            raise InvalidParameterError(
                f"recording {self.recording} has {both} frame(s) with both people; planning "
                f"needs at least {MIN_FRAMES} (use a longer clip)"
            )
        if self.placement == "facing":
            placement = Placement.facing_robot(
                rec, human, human_xy=self.human_xy, base_pos=(0.0, 0.0, self.base_height)
            )
        else:
            placement = Placement.default(
                rec, human, robot, base_height_offset=self.base_height_offset
            )
        from mjcost.sim.build import build_scene
        from mjcost.sim.mounting import choose_home, mount_arm

        arm = self.arm_config()
        mount = mount_arm(arm, placement, self.mount, self.base_yaw_offset)
        replay = HumanReplay(rec, human, robot, placement, ee_joint=self.ee_joint)
        scene = build_scene(
            dict(self.radii),
            active=self.active_task,
            arm=arm,
            placement=placement,
            base_pos=mount.base_pos,
            base_yaw=mount.base_yaw,
            pedestal=mount.pedestal,
            pedestal_height=mount.pedestal_height,
            parts={self.active_task: dict(self.parts)} if self.parts else None,
        )
        _check_radii_fit(scene, self.radii)
        times = replay.time_grid(self.n_waypoints)
        home = choose_home(scene, replay.sample(times), "task file")
        return World(
            scenario=self,
            recording=rec,
            replay=replay,
            scene=scene,
            times=times,
            arm_info={
                "mount": mount.summary(),
                "home": home.summary(),
                "not_planned_joints": _not_planned(arm),
            },
        )


def _not_planned(arm: ArmConfig | None) -> list[str]:
    """A user arm's hinge/slide joints that are not arm joints (a gripper's, a head's): they
    stay at ``qpos0``."""
    if arm is None:
        return []
    from mjcost.sim.arm_model import load_arm_model

    model = load_arm_model(arm.path)
    one_dof = [j for j in range(model.njnt) if int(model.jnt_type[j]) in (2, 3)]  # slide, hinge
    return [model.joint(j).name for j in one_dof if model.joint(j).name not in arm.joints]


def _check_radii_fit(scene: Scene, radii: tuple[tuple[str, float], ...]) -> None:
    """A costmap sphere larger than the room (the floor's half extent) is an input error."""
    m = scene.model
    floors = [g for g in range(m.ngeom) if m.geom(g).name == "floor"]
    if not floors:
        return
    half = float(min(m.geom_size[floors[0], :2]))
    for task, r in radii:
        if r > half:
            raise InvalidParameterError(
                f"costmap radius {r:g} m of task {task!r} (--radius / costmap.radius) is larger "
                f"than the scene (its floor is {2 * half:g} x {2 * half:g} m): give a radius in "
                f"(0, {half:g}] m"
            )


@dataclasses.dataclass(eq=False)
class World:
    """A built scenario: the recording, its replay, the compiled scene and the time grid.

    Attributes:
        scenario: What was built.
        recording: The parsed recording.
        replay: h (and r) placed in the world.
        scene: The compiled scene (the active costmap sphere on h's hand).
        times: (n,) [s] the planner's time grid.
        arm_info: How the arm was mounted and which home it starts from, and why
            (:mod:`mjcost.sim.mounting`), for metrics.json.
    """

    scenario: Scenario
    recording: Recording
    replay: HumanReplay
    scene: Scene
    times: np.ndarray
    arm_info: dict[str, Any] = dataclasses.field(default_factory=dict)

    def limits(self):
        """The arm's :class:`mjcost.sim.limits.JointLimits` with the scenario's overrides."""
        from mjcost.sim.limits import arm_joint_limits

        sc = self.scenario
        return arm_joint_limits(self.scene.arm).override(
            source=sc.limits_from,
            velocity=sc.velocity_limit,
            acceleration=sc.acceleration_limit,
            jerk=sc.jerk_limit,
        )

    def problem(self, **kwargs: Any):
        """A :class:`mjcost.plan.planner.PlanningProblem` on this world (keywords passed on; the
        joint limits are the scenario's unless ``limits`` is given)."""
        from mjcost.plan.planner import PlanningProblem
        from mjcost.sim.body import PersonBody

        kwargs.setdefault("limits", self.limits())
        kwargs.setdefault("body", PersonBody(self.scenario.body, self.scenario.body_margin))
        return PlanningProblem(self.scene, self.replay, self.times, **kwargs)
