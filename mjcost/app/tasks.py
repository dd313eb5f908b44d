"""Task files: a new task (learn a radius, plan, validate, render) scripted in one small file.

A task file is TOML. Every section and key is optional except ``[task] name`` and a data
source (``actions`` with ``data_dir``, or ``recordings``), or a fixed ``[costmap] radius`` with
``recordings``. Paths are relative to the task file. The defaults live in one place, the
dataclasses below, and ``mjcost run --show-defaults`` prints them::

    [task]
    name = "wield knife"          # label of the task in reports
    actions = [107]               # NTU action ids whose recordings demonstrate it
    data_dir = "data"             # where the .skeleton files are (searched recursively)
    recordings = []               # or: explicit recording files (used for learning and planning)

    [data]
    format = "auto"               # ntu, c3d, bvh or rosbag; auto: by file extension
    topic = "/body_tracking_data" # rosbag: the body tracking MarkerArray topic
    preset = "auto"               # plug-in-gait (C3D) or mixamo (BVH); auto: the format's
    end_effector = "RFIN"         # end-effector marker/joint of both people (default: the preset's)
    joints = {}                   # per Kinect joint: markers (mean) / BVH joint candidates
    units = "auto"                # m, cm, mm; auto: C3D POINT:UNITS, BVH cm
    up = "auto"                   # y or z; auto: C3D z, BVH y, rosbag from the skeletons
    subjects = []                 # C3D subjects (label prefixes) to use; default all
    pair_rule = "{demo}_{person}.bvh"  # BVH: the two files of one demonstration
    pairs = []                    # BVH: or explicit [["a.bvh", "b.bvh"], ...]
    feature_rate = 30.0           # IRL features at this rate [Hz]; faster data is decimated

    [features]
    z = 0.05                      # discretization of phi0, phi1 [m]
    ee_joint = "HandRight"        # end-effector joint of both people

    [irl]
    psi = "robust"                # radius rule: "robust" or "paper" (eq. 4)
    threshold = 20.0              # eq. 4 threshold on dR/dphi1 [reward/m] (psi = "paper")
    max_iter = 300                # ME-IRL iterations
    bootstrap = 100               # resamples for the 95 % interval (0: none)

    [costmap]
    radius = 0.5                  # optional: use this radius [m] instead of learning one

    [robot]
    model = "builtin"             # or the path of your arm's MJCF (docs/your-arm.md)
    ee_site = ""                  # your arm's end-effector site or body ("": inferred)
    joints = []                   # your arm's joint names ([]: its chain's hinge/slide joints)
    home = []                     # your arm's home [rad] ([]: keyframe "home", else searched)
    mount = "auto"                # "pedestal", "floor" (auto: floor if it brings its own)
    base_yaw_offset = 0.0         # [rad] added to the heading towards the person
    start = "home"                # or a list of joint values [rad]
    goal = "demonstrator"         # r's terminal hand; or {xyz = [x, y, z]} / {q = [...]}
    velocity_limit = 2.0          # optional: override the arm model's joint limits, one value
    acceleration_limit = [15, 7.5, 10, 12.5, 15, 20, 20]   # for all joints or one per joint
    jerk_limit = 5000.0           # [rad/s, rad/s^2, rad/s^3] (see mjcost.sim.limits)

    [human]
    placement = "demonstrator"    # the robot takes the demonstrator's place; or "facing"
    base_height_offset = -0.333   # [m] added to the pedestal (shoulder joint at r's shoulder)
    human_xy = [1.2, 0.0]         # "facing": where h stands [m], facing the arm at the origin
    base_height = 0.8             # "facing": pedestal height [m]
    body = "obstacle"             # the person's body is a hard constraint; "ignore": the paper's
    body_margin = 0.03            # [m] safety margin on the person's bone capsules

    [planner]
    waypoints = 64
    init = "retarget"             # or "line"
    goal_policy = "project"       # or "keep"
    recordings = 2                # how many recordings to plan around (sorted by name), or "all"
    smoothness_weight = 1.0
    costmap_weight = 100.0
    static_weight = 100.0
    clearance = 0.03              # CHOMP epsilon [m]
    max_iter = 200
    goal_tolerance = 0.01         # [m] end-effector error a successful plan may have
    mode = "offline"              # or "stream": also replan frame by frame (`mjcost stream`)

    [render]
    enabled = true
    camera = "front"              # front, side or top
    size = [640, 480]
    fps = 30
    side_by_side = true           # initial and optimized in one frame

    [run]
    jobs = 1                      # worker processes on this machine (1: in this process)
    dask = "local:4"              # optional: run on Dask ("local", "local:N", "tcp://host:8786")
"""

from __future__ import annotations

import dataclasses
import math
import sys
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from irl.costmap.learn import LearnConfig
from irl.costmap.radius import PSI_METHODS
from irl.data.formats import FORMATS, DataFormat
from irl.errors import MjcostError
from mjcost.check.config import CAMERAS, RenderConfig
from mjcost.errors import TaskFileError
from mjcost.plan.chomp_types import ChompConfig
from mjcost.plan.options import GOAL_POLICIES, INIT_METHODS
from mjcost.plan.scenario import MOUNTS, PLACEMENTS, Scenario
from mjcost.plan.verdict import DEFAULT_GOAL_TOLERANCE
from mjcost.sim.body import BODY_MODES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "TaskSection",
    "FeaturesSection",
    "IrlSection",
    "CostmapSection",
    "RobotSection",
    "HumanSection",
    "PlannerSection",
    "RenderSection",
    "RunSection",
    "Task",
    "load_task",
    "default_task_dict",
    "toml_value",
]


@dataclasses.dataclass(frozen=True)
class TaskSection:
    """``[task]``: what the task is and where its demonstrations are."""

    name: str = ""
    actions: tuple[int, ...] = ()
    data_dir: str | None = None
    recordings: tuple[str, ...] = ()


@dataclasses.dataclass(frozen=True)
class FeaturesSection:
    """``[features]``: the feature space of the IRL problem."""

    z: float = LearnConfig.z
    ee_joint: str = Scenario.ee_joint


@dataclasses.dataclass(frozen=True)
class IrlSection:
    """``[irl]``: learning and radius extraction."""

    threshold: float = LearnConfig.threshold
    max_iter: int = LearnConfig.max_iter
    bootstrap: int = LearnConfig.n_boot
    seed: int = 0
    psi: str = LearnConfig.psi


@dataclasses.dataclass(frozen=True)
class CostmapSection:
    """``[costmap]``: a fixed radius instead of a learned one, and the penalty shape.

    ``profile``: ``"epsilon"`` (CHOMP's ε potential, band ``[planner] clearance``) or
    ``"learned"`` (the radial profile read off the learned reward, :mod:`irl.costmap.profile`).
    """

    radius: float | None = None
    profile: str = "epsilon"


@dataclasses.dataclass(frozen=True)
class RobotSection:
    """``[robot]``: the arm and its start and goal."""

    model: str = "builtin"
    ee_site: str = ""
    joints: tuple[str, ...] = ()
    home: tuple[float, ...] = ()
    mount: str = Scenario.mount
    base_yaw_offset: float = Scenario.base_yaw_offset
    start: str | tuple[float, ...] = "home"
    goal: str | dict[str, tuple[float, ...]] = "demonstrator"
    velocity_limit: float | tuple[float, ...] | None = None
    acceleration_limit: float | tuple[float, ...] | None = None
    jerk_limit: float | tuple[float, ...] | None = None


@dataclasses.dataclass(frozen=True)
class HumanSection:
    """``[human]``: where the replayed person and the arm stand."""

    placement: str = Scenario.placement
    base_height_offset: float = Scenario.base_height_offset
    human_xy: tuple[float, float] = Scenario.human_xy
    base_height: float = Scenario.base_height
    body: str = Scenario.body
    body_margin: float = Scenario.body_margin


@dataclasses.dataclass(frozen=True)
class PlannerSection:
    """``[planner]``: trajectory optimization."""

    waypoints: int = Scenario.n_waypoints
    init: str = INIT_METHODS[0]
    goal_policy: str = GOAL_POLICIES[0]
    recordings: int | str = 2
    smoothness_weight: float = ChompConfig.w_smooth
    costmap_weight: float = ChompConfig.default_obstacle_weight
    static_weight: float = ChompConfig.default_obstacle_weight
    clearance: float = ChompConfig.epsilon
    max_iter: int = ChompConfig.max_iter
    seed: int = 0
    goal_tolerance: float = DEFAULT_GOAL_TOLERANCE
    mode: str = "offline"


@dataclasses.dataclass(frozen=True)
class RenderSection:
    """``[render]``: validation videos."""

    enabled: bool = True
    camera: str = RenderConfig.camera
    size: tuple[int, int] = (RenderConfig.width, RenderConfig.height)
    fps: float = RenderConfig.fps
    side_by_side: bool = True


@dataclasses.dataclass(frozen=True)
class RunSection:
    """``[run]``: where the per-recording jobs run (:func:`irl.executors.open_executor`)."""

    jobs: int = 1
    dask: str | None = None


_SECTIONS: dict[str, type] = {
    "task": TaskSection,
    "data": DataFormat,
    "features": FeaturesSection,
    "irl": IrlSection,
    "costmap": CostmapSection,
    "robot": RobotSection,
    "human": HumanSection,
    "planner": PlannerSection,
    "render": RenderSection,
    "run": RunSection,
}

_CHOICES: dict[tuple[str, str], tuple[str, ...]] = {
    ("planner", "init"): INIT_METHODS,
    ("planner", "goal_policy"): GOAL_POLICIES,
    ("planner", "mode"): ("offline", "stream"),
    ("render", "camera"): CAMERAS,
    ("human", "placement"): PLACEMENTS,
    ("human", "body"): BODY_MODES,
    ("irl", "psi"): PSI_METHODS,
    ("costmap", "profile"): ("epsilon", "learned"),
}


@dataclasses.dataclass(frozen=True)
class Task:
    """A whole task: every section, plus where it was read from.

    Build one from a file with :func:`load_task` or in Python with keyword sections, e.g.
    ``Task(task=TaskSection(name="handover", actions=(56,), data_dir="data"))``.

    Attributes:
        task, data, features, irl, costmap, robot, human, planner, render, run: The sections
            (``data`` is :class:`irl.data.formats.DataFormat`: the recording format and mapping).
        source: The task file (relative paths resolve against its folder), if any.
    """

    task: TaskSection = TaskSection()
    data: DataFormat = DataFormat()
    features: FeaturesSection = FeaturesSection()
    irl: IrlSection = IrlSection()
    costmap: CostmapSection = CostmapSection()
    robot: RobotSection = RobotSection()
    human: HumanSection = HumanSection()
    planner: PlannerSection = PlannerSection()
    render: RenderSection = RenderSection()
    run: RunSection = RunSection()
    source: Path | None = None

    def __post_init__(self) -> None:
        where = str(self.source) if self.source else "<task>"
        _validate(self, where)

    @property
    def base_dir(self) -> Path:
        """Folder that relative paths in the task refer to."""
        return self.source.parent if self.source is not None else Path.cwd()

    def path(self, value: str) -> Path:
        """Resolve a path written in the task."""
        p = Path(value).expanduser()
        return p if p.is_absolute() else (self.base_dir / p)

    @property
    def slug(self) -> str:
        """File-system friendly task name."""
        keep = "".join(c if c.isalnum() else "_" for c in self.task.name.lower())
        return "_".join(filter(None, keep.split("_"))) or "task"

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The task as nested plain values (what a TOML file holds)."""
        out: dict[str, dict[str, Any]] = {}
        for name in _SECTIONS:
            sec = dataclasses.asdict(getattr(self, name))
            out[name] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in sec.items()}
        return out

    def to_toml(self) -> str:
        """The task as a TOML file (unset keys are left out; load_task reads it back)."""
        lines = []
        for name, keys in self.to_dict().items():
            body = [f"{k} = {toml_value(v)}" for k, v in keys.items() if v is not None]
            if body:
                lines += [f"[{name}]", *body, ""]
        return "\n".join(lines)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: Path | None = None) -> Task:
        """Build from nested plain values, checking every section, key and type.

        Raises:
            TaskFileError: Unknown section or key (the message lists the valid ones), a wrong
                type or value, or a missing file; it names the file and the key.
        """
        where = str(source) if source else "<task>"
        if not isinstance(data, Mapping):
            raise TaskFileError(f"{where}: a task must be a table of sections")
        unknown = set(data) - set(_SECTIONS)
        if unknown:
            raise TaskFileError(
                f"{where}: unknown section [{sorted(unknown)[0]}]; valid sections: "
                + ", ".join(f"[{s}]" for s in _SECTIONS)
            )
        sections: dict[str, Any] = {}
        for name, klass in _SECTIONS.items():
            raw = data.get(name, {})
            if not isinstance(raw, Mapping):
                raise TaskFileError(f"{where}: [{name}] must be a table of keys, got {raw!r}")
            sections[name] = _build_section(klass, name, raw, where)
        return cls(**sections, source=source)


def load_task(path: str | Path) -> Task:
    """Read and validate a task file.

    Raises:
        TaskFileError: The file is missing, not valid TOML, or fails validation; the message
            names the file (and line for TOML syntax errors) and the key.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise TaskFileError(f"task file {p} does not exist") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise TaskFileError(f"task file {p} cannot be read: {exc}") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise TaskFileError(f"{p}: not valid TOML: {exc}") from exc
    return Task.from_dict(data, source=p.resolve())


def default_task_dict() -> dict[str, dict[str, Any]]:
    """Every key with its default value (the single place defaults are defined)."""
    out: dict[str, dict[str, Any]] = {}
    for name, klass in _SECTIONS.items():
        sec = dataclasses.asdict(klass())
        out[name] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in sec.items()}
    return out


def toml_value(value: Any) -> str:
    """A TOML literal for the plain values task files hold."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    raise TypeError(f"cannot write {value!r} to TOML")


# --------------------------------------------------------------------------- validation
def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is tuple:
        args = typing.get_args(tp)
        inner = _type_name(args[0])
        return f"a list of {inner}s"
    if origin is dict:
        return "a table"
    return {
        str: "a string",
        int: "an integer",
        float: "a finite number",
        bool: "true or false",
    }.get(tp, "None" if tp is type(None) else str(tp))


def _coerce(value: Any, tp: Any) -> Any:
    """Convert a TOML value to the field type, or raise TypeError."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(tp):
            if arg is type(None):
                if value is None:
                    return None
                continue
            try:
                return _coerce(value, arg)
            except TypeError:
                continue
        raise TypeError
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise TypeError
        args = typing.get_args(tp)
        elem = args[0]
        if len(args) == 2 and args[1] is not Ellipsis and len(value) != 2:
            raise TypeError
        return tuple(_coerce(v, elem) for v in value)
    if origin is dict:
        if not isinstance(value, Mapping):
            raise TypeError
        _, vt = typing.get_args(tp)
        return {str(k): _coerce(v, vt) for k, v in value.items()}
    if tp is bool:
        if not isinstance(value, bool):
            raise TypeError
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError
        if not math.isfinite(value):  # TOML allows inf and nan; no parameter does
            raise TypeError
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise TypeError
        return value
    raise TypeError


def _build_section(klass: type, name: str, raw: Mapping[str, Any], where: str) -> Any:
    fields = {f.name: f for f in dataclasses.fields(klass)}
    hints = typing.get_type_hints(klass)
    unknown = set(raw) - set(fields)
    if unknown:
        key = sorted(unknown)[0]
        raise TaskFileError(
            f"{where}: unknown key {name}.{key}; valid keys of [{name}]: {', '.join(fields)}"
        )
    kw = {}
    for key, value in raw.items():
        try:
            kw[key] = _coerce(value, hints[key])
        except TypeError:
            raise TaskFileError(
                f"{where}: {name}.{key} must be {_type_name(hints[key])}, got {value!r}"
            ) from None
    try:
        return klass(**kw)
    except MjcostError as exc:
        raise TaskFileError(f"{where}: [{name}] {exc}") from None


def _validate(task: Task, where: str) -> None:
    t = task.task
    if not t.name:
        raise TaskFileError(f"{where}: task.name is required (a label for the task)")
    for (sec, key), choices in _CHOICES.items():
        value = getattr(getattr(task, sec), key)
        if value not in choices:
            raise TaskFileError(
                f"{where}: {sec}.{key} = {value!r} is not allowed; valid choices: "
                + ", ".join(choices)
            )
    for a in t.actions:
        if not 1 <= a <= 120:
            raise TaskFileError(f"{where}: task.actions has {a}; NTU action ids are 1..120")
    own_data = task.data.format in FORMATS[1:] and (t.data_dir is not None or task.data.pairs)
    if not t.recordings and not t.actions and not own_data:
        raise TaskFileError(
            f"{where}: the task needs demonstrations: task.actions with task.data_dir, or "
            'task.recordings (or, with [data] format = "c3d", "bvh" or "rosbag", task.data_dir '
            "alone: every recording in it, or data.pairs)"
        )
    for pair in task.data.pairs:
        for f in pair:
            if not task.path(f).is_file():
                raise TaskFileError(
                    f"{where}: data.pairs lists {task.path(f)}, which does not exist"
                )
    if t.actions and not t.recordings and t.data_dir is None:
        raise TaskFileError(f"{where}: task.actions needs task.data_dir (where the files are)")
    if t.data_dir is not None and not task.path(t.data_dir).is_dir():
        raise TaskFileError(f"{where}: task.data_dir {task.path(t.data_dir)} is not a directory")
    for r in t.recordings:
        if not task.path(r).exists():  # a file, or a ROS 2 bag directory
            raise TaskFileError(
                f"{where}: task.recordings lists {task.path(r)}, which does not exist"
            )
    # Numeric keys: their valid ranges are checked last, in one place (mjcost.app.ranges).
    for key in ("velocity_limit", "acceleration_limit", "jerk_limit"):
        v = getattr(task.robot, key)
        values = (v,) if isinstance(v, float) else (() if v is None else v)
        if v is not None and (not values or min(values) <= 0):
            raise TaskFileError(
                f"{where}: robot.{key} must be a number > 0 or a list of them (one per joint), "
                f"got {v!r}"
            )
    n_rec = task.planner.recordings
    if (isinstance(n_rec, str) and n_rec != "all") or (isinstance(n_rec, int) and n_rec < 0):
        raise TaskFileError(
            f'{where}: planner.recordings must be an integer >= 0 or "all", got {n_rec!r}'
        )
    if task.run.dask is not None:
        from irl.errors import InvalidParameterError
        from irl.executors import parse_dask

        try:
            parse_dask(task.run.dask)
        except InvalidParameterError as exc:
            raise TaskFileError(f"{where}: run.dask: {exc}") from None
    robot = task.robot
    if robot.model != "builtin":
        if not task.path(robot.model).is_file():
            raise TaskFileError(f"{where}: robot.model {task.path(robot.model)} does not exist")
    if robot.mount not in MOUNTS:
        raise TaskFileError(
            f"{where}: robot.mount must be one of {', '.join(MOUNTS)}, got {robot.mount!r}"
        )
    if isinstance(robot.start, str) and robot.start != "home":
        raise TaskFileError(f'{where}: robot.start must be "home" or a list of joint values [rad]')
    if isinstance(robot.goal, str):
        if robot.goal != "demonstrator":
            raise TaskFileError(
                f'{where}: robot.goal must be "demonstrator", {{xyz = [x, y, z]}} or {{q = [...]}}'
            )
    else:
        if set(robot.goal) not in ({"xyz"}, {"q"}):
            raise TaskFileError(
                f"{where}: robot.goal must be a table with exactly one of xyz, q; got "
                f"{sorted(robot.goal)}"
            )
        if "xyz" in robot.goal and len(robot.goal["xyz"]) != 3:
            raise TaskFileError(f"{where}: robot.goal.xyz must have 3 numbers [m]")
    from mjcost.app.ranges import check_task_ranges  # every numeric key's valid range

    problem = check_task_ranges(task, where)
    if problem is not None:
        raise TaskFileError(problem)
