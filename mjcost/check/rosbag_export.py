"""A plan (or a stream run) as a ROS 2 bag: what RViz, Foxglove and a controller understand.

:func:`export_rosbag` writes one MCAP bag (``rosbags``, the optional extra ``mjcost[ros]``) of the
executed trajectory on its dense grid, the replayed person and the costmap spheres around them,
all stamped on one clock: plan time ``t`` [s] (seconds since the recording's first frame) is
stamped ``start_ns + t``. Topics (:data:`TOPICS`):

==========================  ==================================  =============================
topic                       type                                content
==========================  ==================================  =============================
``/joint_states``           ``sensor_msgs/msg/JointState``      the arm's joints (its own
                                                                names), position and velocity
                                                                at every executed sample
``/mjcost/trajectory``      ``trajectory_msgs/msg/JointTrajectory``  one message: every sample
                                                                with positions, velocities,
                                                                accelerations, time_from_start
``/mjcost/person``          ``visualization_msgs/msg/MarkerArray``   h's skeleton: bones
                                                                (``LINE_LIST``), joints
                                                                (``SPHERE_LIST``)
``/mjcost/costmap``         ``visualization_msgs/msg/MarkerArray``   every costmap sphere
                                                                (diameter 2 r), green while the
                                                                arm is clear of it, red inside
``/mjcost/arm``             ``visualization_msgs/msg/MarkerArray``   the arm as a line through
                                                                its bodies' origins (no URDF
                                                                needed to see it)
``/tf``                     ``tf2_msgs/msg/TFMessage``          arm links (MuJoCo kinematics),
                                                                person joints
``/tf_static``              ``tf2_msgs/msg/TFMessage``          the arm base in the world
                                                                (transient local)
==========================  ==================================  =============================

Frames (:data:`WORLD_FRAME` and the helpers below): ``world`` is the MuJoCo scene's world (z up,
metres); ``mjcost/base`` the arm's base (pedestal top, x forward); ``mjcost/arm/<body>`` each body
of the arm, child of its parent body (the root's parent is ``mjcost/base``);
``mjcost/person/<Joint>`` each Kinect joint of h, child of ``world``. Markers are in ``world``.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from irl.data.recording import JOINT_NAMES
from irl.data.rosbag_writer import DEFAULT_STORAGE, bag_writer, make_marker
from mjcost.errors import InvalidParameterError

if TYPE_CHECKING:
    from mjcost.plan.scenario import World

__all__ = [
    "BASE_FRAME",
    "DEFAULT_START_NS",
    "TOPICS",
    "WORLD_FRAME",
    "ExecutedTrajectory",
    "arm_frame",
    "export_rosbag",
    "person_frame",
    "plan_trajectory",
    "stream_scenario",
    "stream_trajectory",
]

WORLD_FRAME = "world"
BASE_FRAME = "mjcost/base"
#: [ns] stamp of plan time 0: 1 s, not 0, because tf2 reads a zero stamp as "the latest".
DEFAULT_START_NS = 1_000_000_000
#: Topic -> message type of the bag.
TOPICS: dict[str, str] = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/mjcost/trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/mjcost/person": "visualization_msgs/msg/MarkerArray",
    "/mjcost/costmap": "visualization_msgs/msg/MarkerArray",
    "/mjcost/arm": "visualization_msgs/msg/MarkerArray",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
}
_CLEAR_RGBA = (0.1, 0.8, 0.2, 0.35)
_INSIDE_RGBA = (0.9, 0.1, 0.1, 0.5)
_PERSON_RGBA = (0.2, 0.4, 0.9, 1.0)
_ARM_RGBA = (0.95, 0.6, 0.1, 1.0)


def arm_frame(body: str) -> str:
    """The TF frame of an arm body (its name without the scene's ``arm/`` prefix)."""
    return f"mjcost/arm/{body.removeprefix('arm/')}"


def person_frame(joint: str) -> str:
    """The TF frame of a Kinect joint of the person."""
    return f"mjcost/person/{joint}"


@dataclasses.dataclass(frozen=True, eq=False)
class ExecutedTrajectory:
    """The arm's executed motion on its dense grid.

    Attributes:
        times: (T,) [s] plan time (seconds since the recording's first frame).
        q, qd, qdd: (T, n) [rad, rad/s, rad/s^2] positions, velocities, accelerations.
        source: Where it came from (labels messages).
    """

    times: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        n = t.shape[0]
        arrays = (self.q, self.qd, self.qdd)
        if n < 1 or t.ndim != 1 or any(np.shape(a)[:1] != (n,) or np.ndim(a) != 2 for a in arrays):
            raise InvalidParameterError(
                f"{self.source}: times (T,) and q, qd, qdd (T, n) disagree: "
                f"{t.shape}, {[np.shape(a) for a in arrays]}"
            )
        if not all(np.all(np.isfinite(a)) for a in (t, *arrays)) or np.any(np.diff(t) <= 0):
            raise InvalidParameterError(
                f"{self.source}: the executed trajectory is not finite or its times do not increase"
            )


def _derivatives(t: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and accelerations of samples without them (older plan directories, stream
    runs): the cubic spline through the samples."""
    from scipy.interpolate import CubicSpline

    if len(t) < 2:
        return np.zeros_like(q), np.zeros_like(q)
    spline = CubicSpline(t, q, axis=0)
    return spline(t, 1), spline(t, 2)


def plan_trajectory(plan_dir: str | Path) -> ExecutedTrajectory:
    """The executed trajectory of a plan directory (``t_dense``, ``q_dense`` and, when written,
    ``qd_dense`` and ``qdd_dense`` of trajectory.npz).

    Raises:
        InvalidParameterError: The file is missing or has no executed trajectory.
    """
    path = Path(plan_dir) / "trajectory.npz"
    try:
        with np.load(path) as z:
            arrays = {k: np.asarray(z[k], dtype=float) for k in z.files}
    except (OSError, ValueError) as exc:
        raise InvalidParameterError(f"{path}: cannot read the plan's trajectory: {exc}") from None
    if "t_dense" not in arrays or "q_dense" not in arrays:
        raise InvalidParameterError(
            f"{path} has no executed trajectory (t_dense, q_dense); arrays found: "
            f"{', '.join(arrays)}; re-run `mjcost plan`"
        )
    t, q = arrays["t_dense"], arrays["q_dense"]
    if "qd_dense" in arrays and "qdd_dense" in arrays:
        qd, qdd = arrays["qd_dense"], arrays["qdd_dense"]
    else:
        qd, qdd = _derivatives(t, q)
    return ExecutedTrajectory(t, q, qd, qdd, source=str(path))


def stream_trajectory(stream_dir: str | Path) -> ExecutedTrajectory:
    """The simulated arm of a ``mjcost stream`` directory (``t`` and ``q_sim`` of
    trajectory.npz; velocities and accelerations from the spline through them)."""
    path = Path(stream_dir) / "trajectory.npz"
    try:
        with np.load(path) as z:
            t, q = np.asarray(z["t"], dtype=float), np.asarray(z["q_sim"], dtype=float)
    except (OSError, KeyError, ValueError) as exc:
        raise InvalidParameterError(f"{path}: not a stream trajectory (t, q_sim): {exc}") from None
    n = min(len(t), len(q))
    t, q = t[:n], q[:n]
    qd, qdd = _derivatives(t, q)
    return ExecutedTrajectory(t, q, qd, qdd, source=str(path))


def stream_scenario(stream_dir: str | Path) -> Any:
    """The :class:`mjcost.plan.scenario.Scenario` a stream directory was run on."""
    from mjcost.plan.scenario import Scenario

    path = Path(stream_dir) / "stream.json"
    try:
        doc = json.loads(path.read_text())
        return Scenario.from_dict(doc["scenario"])
    except FileNotFoundError:
        raise InvalidParameterError(
            f"{path} is missing (is {stream_dir} a `mjcost stream` output?)"
        ) from None
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise InvalidParameterError(f"{path}: no scenario in it ({exc})") from None


# --------------------------------------------------------------------------- messages
def _time(ts: Any, ns: int) -> Any:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)


def _header(ts: Any, ns: int, frame: str) -> Any:
    return ts.types["std_msgs/msg/Header"](stamp=_time(ts, ns), frame_id=frame)


def _transform(ts: Any, ns: int, parent: str, child: str, pos: Any, quat_wxyz: Any) -> Any:
    t = ts.types
    return t["geometry_msgs/msg/TransformStamped"](
        header=_header(ts, ns, parent),
        child_frame_id=child,
        transform=t["geometry_msgs/msg/Transform"](
            translation=t["geometry_msgs/msg/Vector3"](
                x=float(pos[0]), y=float(pos[1]), z=float(pos[2])
            ),
            rotation=t["geometry_msgs/msg/Quaternion"](
                x=float(quat_wxyz[1]),
                y=float(quat_wxyz[2]),
                z=float(quat_wxyz[3]),
                w=float(quat_wxyz[0]),
            ),
        ),
    )


def _relative(pos_p: np.ndarray, quat_p: np.ndarray, pos_c: np.ndarray, quat_c: np.ndarray):
    """Pose of child c in parent p (positions (3,), quaternions (4,) w x y z)."""
    inv = np.zeros(4)
    mujoco.mju_negQuat(inv, quat_p)
    rel_pos = np.zeros(3)
    mujoco.mju_rotVecQuat(rel_pos, pos_c - pos_p, inv)
    rel_quat = np.zeros(4)
    mujoco.mju_mulQuat(rel_quat, inv, quat_c)
    return rel_pos, rel_quat


def _arm_poses(world: World, q: np.ndarray) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Arm body frames and their world poses at each sample: names, (T, B, 3), (T, B, 4)."""
    scene = world.scene
    model = scene.model
    data = mujoco.MjData(model)
    bodies = [int(b) for b in scene.arm_body_ids]
    pos = np.zeros((len(q), len(bodies), 3))
    quat = np.zeros((len(q), len(bodies), 4))
    for k in range(len(q)):
        data.qpos[scene.arm_qpos_adr] = q[k]
        mujoco.mj_kinematics(model, data)
        pos[k] = data.xpos[bodies]
        quat[k] = data.xquat[bodies]
    return [model.body(b).name for b in bodies], pos, quat


def _clearance(world: World, q: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """(T, S) [m] smallest signed distance of the arm's body points to each sphere."""
    from mjcost.sim.distance import ArmDistance

    dist = ArmDistance(world.scene)
    pts = dist.kinematics(q).positions  # (T, P, 3) [m]
    gap = np.linalg.norm(pts[:, :, None] - centers[:, None], axis=-1)  # (T, P, S)
    gap -= dist.points.radii[None, :, None] + radii[None, None, :]
    return np.asarray(gap.min(axis=1))


def export_rosbag(
    world: World,
    trajectory: ExecutedTrajectory,
    path: str | Path,
    *,
    start_ns: int = DEFAULT_START_NS,
    storage: str = DEFAULT_STORAGE,
) -> Path:
    """Write the executed trajectory, the person and the costmap as a ROS 2 bag (module
    docstring: topics, frames).

    Args:
        world: The built scenario the trajectory was planned (or streamed) in.
        trajectory: The executed motion (:func:`plan_trajectory`, :func:`stream_trajectory`).
        path: Output bag directory (replaced if it exists; written atomically).
        start_ns: [ns] the stamp of plan time 0.
        storage: ``"mcap"`` or ``"sqlite3"``.

    Raises:
        InvalidParameterError: The trajectory does not fit the arm, or values are not finite.
        MissingDependencyError: ``rosbags`` is not installed.
    """
    from mjcost.sim.skeleton import BONES

    scene = world.scene
    tr = trajectory
    if tr.q.shape[1] != scene.n_arm:
        raise InvalidParameterError(
            f"{tr.source}: the trajectory has {tr.q.shape[1]} joints, the arm {scene.n_arm}"
        )
    stamps = start_ns + np.rint(tr.times * 1e9).astype(np.int64)
    human = world.replay.sample(tr.times)
    joints = human.joints  # (T, 25, 3) [m] world
    spheres = scene.active_spheres
    radii = np.asarray(scene.sphere_radii(), dtype=float)
    centers = joints[:, [s.joint for s in spheres]]  # (T, S, 3)
    if not (np.all(np.isfinite(joints)) and np.all(np.isfinite(centers))):
        raise InvalidParameterError("the replayed person is not finite; nothing was written")
    clear = _clearance(world, tr.q, centers, radii) >= 0.0  # (T, S)
    names, arm_pos, arm_quat = _arm_poses(world, tr.q)
    model = scene.model
    index = {int(b): i for i, b in enumerate(scene.arm_body_ids)}
    parent = [index.get(int(model.body_parentid[int(b)]), -1) for b in scene.arm_body_ids]
    yaw = scene.base_yaw
    base_quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    joint_names = list(scene.arm.joints)

    with bag_writer(path, storage) as (writer, ts):
        t = ts.types
        qos = _qos()
        conns = {
            topic: writer.add_connection(
                topic,
                msgtype,
                typestore=ts,
                offered_qos_profiles=[qos.latched] if topic == "/tf_static" else [qos.default],
            )
            for topic, msgtype in TOPICS.items()
        }

        def write(topic: str, ns: int, msg: Any) -> None:
            writer.write(conns[topic], int(ns), ts.serialize_cdr(msg, TOPICS[topic]))

        tf_msg = t["tf2_msgs/msg/TFMessage"]
        write(
            "/tf_static",
            stamps[0],
            tf_msg(
                transforms=[
                    _transform(ts, stamps[0], WORLD_FRAME, BASE_FRAME, scene.base_pos, base_quat)
                ]
            ),
        )
        point = t["trajectory_msgs/msg/JointTrajectoryPoint"]
        duration = t["builtin_interfaces/msg/Duration"]
        points = []
        for k in range(len(tr.times)):
            sec, nsec = divmod(int(stamps[k] - stamps[0]), 1_000_000_000)
            points.append(
                point(
                    positions=tr.q[k].astype(np.float64),
                    velocities=tr.qd[k].astype(np.float64),
                    accelerations=tr.qdd[k].astype(np.float64),
                    effort=np.zeros(0),
                    time_from_start=duration(sec=sec, nanosec=nsec),
                )
            )
        write(
            "/mjcost/trajectory",
            stamps[0],
            t["trajectory_msgs/msg/JointTrajectory"](
                header=_header(ts, stamps[0], BASE_FRAME), joint_names=joint_names, points=points
            ),
        )
        state = t["sensor_msgs/msg/JointState"]
        array = t["visualization_msgs/msg/MarkerArray"]
        for k, ns in enumerate(stamps):
            write(
                "/joint_states",
                ns,
                state(
                    header=_header(ts, ns, ""),
                    name=joint_names,
                    position=tr.q[k].astype(np.float64),
                    velocity=tr.qd[k].astype(np.float64),
                    effort=np.zeros(0),
                ),
            )
            transforms = []
            for i, name in enumerate(names):
                if parent[i] >= 0:
                    p = parent[i]
                    rel = _relative(arm_pos[k, p], arm_quat[k, p], arm_pos[k, i], arm_quat[k, i])
                    frame = arm_frame(names[p])
                else:
                    rel = _relative(scene.base_pos, base_quat, arm_pos[k, i], arm_quat[k, i])
                    frame = BASE_FRAME
                transforms.append(_transform(ts, ns, frame, arm_frame(name), *rel))
            transforms += [
                _transform(ts, ns, WORLD_FRAME, person_frame(j), joints[k, i], (1.0, 0, 0, 0))
                for i, j in enumerate(JOINT_NAMES)
            ]
            write("/tf", ns, tf_msg(transforms=transforms))
            header = _header(ts, ns, WORLD_FRAME)
            bones = [joints[k, j] for a, b in BONES for j in (a, b)]
            write(
                "/mjcost/person",
                ns,
                array(
                    markers=[
                        make_marker(
                            ts,
                            header,
                            ns="person_bones",
                            kind=5,  # LINE_LIST
                            scale=(0.04, 0.0, 0.0),
                            rgba=_PERSON_RGBA,
                            points=bones,
                        ),
                        make_marker(
                            ts,
                            header,
                            ns="person_joints",
                            kind=7,  # SPHERE_LIST
                            scale=(0.06, 0.06, 0.06),
                            rgba=_PERSON_RGBA,
                            points=list(joints[k]),
                        ),
                    ]
                ),
            )
            write(
                "/mjcost/arm",
                ns,
                array(
                    markers=[
                        make_marker(
                            ts,
                            header,
                            ns="arm_links",
                            kind=4,  # LINE_STRIP
                            scale=(0.05, 0.0, 0.0),
                            rgba=_ARM_RGBA,
                            points=list(arm_pos[k]),
                        )
                    ]
                ),
            )
            write(
                "/mjcost/costmap",
                ns,
                array(
                    markers=[
                        make_marker(
                            ts,
                            header,
                            ns=f"costmap/{s.task}",
                            mid=i,
                            position=centers[k, i],
                            scale=(2 * radii[i],) * 3,
                            rgba=_CLEAR_RGBA if clear[k, i] else _INSIDE_RGBA,
                            text=f"{s.part} r={radii[i]:.3f} m",
                        )
                        for i, s in enumerate(spheres)
                    ]
                ),
            )
    return Path(path)


@dataclasses.dataclass(frozen=True)
class _QosProfiles:
    default: Any
    latched: Any


def _qos() -> _QosProfiles:
    """The QoS a recorder writes for a normal topic and for a latched one (/tf_static)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    def make(durability: Any) -> Any:
        zero = QosTime(sec=0, nsec=0)
        return Qos(
            history=QosHistory.KEEP_LAST,
            depth=1 if durability is QosDurability.TRANSIENT_LOCAL else 10,
            reliability=QosReliability.RELIABLE,
            durability=durability,
            deadline=zero,
            lifespan=zero,
            liveliness=QosLiveliness.AUTOMATIC,
            liveliness_lease_duration=zero,
            avoid_ros_namespace_conventions=False,
        )

    return _QosProfiles(make(QosDurability.VOLATILE), make(QosDurability.TRANSIENT_LOCAL))
