"""ROS 2 (and ROS 1) bags of body tracking in and out: the Azure Kinect ROS driver's convention.

Read and written with ``rosbags`` (pure Python, no ROS install; the optional extra
``mjcost[ros]``, imported only when a bag is touched). A bag is a directory (``metadata.yaml``
and one or more ``.mcap`` or ``.db3`` files); a bare ``.mcap`` file or a ROS 1 ``.bag`` file is
read the same way. One bag is one recording.

**Reading** (:func:`read_rosbag`): the topic (``DataFormat.topic``, default
``/body_tracking_data``; when that exact topic is missing, a single topic ending in
``/body_tracking_data`` such as ``/k4a/body_tracking_data`` is used) must hold
``visualization_msgs/msg/MarkerArray`` messages with one marker per joint as the driver writes
them (:mod:`irl.data.k4abt`): ``id = body_id * 100 + joint`` (joint in ``k4abt_joint_id_t``
order), ``pose.position`` in metres. Then:

* a frame's time is its markers' ``header.stamp`` (the capture time), or the bag's receive time
  when the stamp is zero; messages are sorted by it (a bag may hold them out of order), and a
  message with the same stamp as an earlier one replaces it;
* the frame rate is the median stamp step; frames sit on that grid (a dropped frame is a frame
  without bodies, never interpolated);
* ``DELETE`` / ``DELETEALL`` markers (RViz housekeeping) and markers that are not one shape
  (line lists, text, ...) are skipped; ids whose joint part is not 0..31 are skipped and
  counted; a marker with a non-finite position is an invalid sample;
* each body id (and marker namespace) is one body, in order of first appearance, so a body
  whose id changes becomes a new body, as in NTU files; the demonstration builder picks the
  two people;
* each Kinect joint is the mean of its k4abt joints (:data:`irl.data.k4abt.ROSBAG_PRESETS`,
  ``DataFormat.joints`` overrides), valid when they all are;
* all markers must share one ``frame_id`` (the driver's is ``depth_camera_link``, x right,
  y down, z forward); with ``up = "auto"`` the up axis is the coordinate axis (with sign)
  closest to the mean SpineBase -> SpineShoulder direction, so a camera frame (y down) and a
  ROS world frame (z up) both come out upright. ``up = "y"`` / ``"z"`` force +y / +z.

**Writing** (:func:`write_body_tracking_bag`, :func:`write_synthetic_rosbag`): the same
convention, MCAP storage (or sqlite3), written into a temporary directory and renamed, so a
partial bag is never left under the final name.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from irl.data.k4abt import (
    DEFAULT_TOPIC,
    DEPTH_FRAME,
    ID_STRIDE,
    K4ABT_JOINTS,
    ROSBAG_PRESETS,
    k4abt_index,
)
from irl.data.recording import JOINT_NAMES, N_JOINTS, NtuName, Recording, to_camera_frame
from irl.errors import (
    InvalidParameterError,
    MissingDependencyError,
    MjcostError,
    SkeletonFormatError,
)

__all__ = [
    "BAG_SUFFIXES",
    "DEFAULT_STORAGE",
    "MARKER_ARRAY",
    "STORAGES",
    "bag_root",
    "bag_writer",
    "is_bag",
    "make_marker",
    "read_body_markers",
    "read_rosbag",
    "ros_typestore",
    "write_body_tracking_bag",
    "write_synthetic_rosbag",
]

_log = logging.getLogger(__name__)

#: Files that are (part of) a bag: ROS 2 storage files and ROS 1 bags.
BAG_SUFFIXES = (".mcap", ".db3", ".bag")
#: Storage plugins :func:`bag_writer` writes.
STORAGES = ("mcap", "sqlite3")
#: The storage written by default (what ``ros2 bag record`` writes since Iron).
DEFAULT_STORAGE = STORAGES[0]
#: The body tracking message type.
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
_SHAPES = (0, 1, 2, 3)  # ARROW, CUBE, SPHERE, CYLINDER: one pose per marker
_DELETE, _DELETEALL = 2, 3
_MAX_GRID_PER_MESSAGE = 10  # more empty grid frames than this per message: not one recording


def _rosbags() -> Any:
    """The ``rosbags`` package, or an error naming the extra that installs it."""
    try:
        import rosbags.highlevel
        import rosbags.rosbag2
        import rosbags.typesys
    except ImportError as exc:
        raise MissingDependencyError(
            "reading or writing ROS bags needs the rosbags package: pip install 'mjcost[ros]' "
            f"(or pip install rosbags); import failed: {exc}"
        ) from None
    return rosbags


@functools.cache
def ros_typestore() -> Any:
    """The ROS 2 Humble type store (standard messages) of ``rosbags``; one per process (it
    compiles its (de)serializers on first use)."""
    rb = _rosbags()
    return rb.typesys.get_typestore(rb.typesys.Stores.ROS2_HUMBLE)


def is_bag(path: str | os.PathLike[str]) -> bool:
    """A bag directory (with ``metadata.yaml``) or a bag file (:data:`BAG_SUFFIXES`)."""
    p = Path(path)
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    return p.suffix.lower() in BAG_SUFFIXES


def bag_root(path: str | os.PathLike[str]) -> Path:
    """The bag a path belongs to: a storage file inside a bag directory is that directory."""
    p = Path(path)
    if (
        p.is_file()
        and p.suffix.lower() in (".mcap", ".db3")
        and (p.parent / "metadata.yaml").is_file()
    ):
        return p.parent
    return p


# --------------------------------------------------------------------------- reading
def _pick_topic(path: Path, connections: Sequence[Any], topic: str) -> list[Any]:
    topics: dict[str, str] = {}
    for c in connections:
        topics.setdefault(c.topic, c.msgtype)
    listing = ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "(none)"
    want = "/" + topic.strip().lstrip("/")
    names = [t for t in topics if "/" + t.lstrip("/") == want]
    if not names:
        tail = "/" + want.rsplit("/", 1)[-1]
        names = [t for t in topics if ("/" + t.lstrip("/")).endswith(tail)]
        if len(names) > 1:
            raise SkeletonFormatError(
                path,
                None,
                f"no topic {want}, and several end in {tail}: {', '.join(sorted(names))}; "
                "choose one with --topic / [data] topic",
            )
    if not names:
        raise SkeletonFormatError(
            path,
            None,
            f"no topic {want} in the bag; its topics: {listing}; choose one with --topic / "
            "[data] topic",
        )
    name = names[0]
    if topics[name] != MARKER_ARRAY:
        raise SkeletonFormatError(
            path,
            None,
            f"topic {name} holds {topics[name]}, not {MARKER_ARRAY} (body tracking markers); "
            f"its topics: {listing}",
        )
    return [c for c in connections if c.topic == name]


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def read_body_markers(
    path: str | os.PathLike[str], topic: str = DEFAULT_TOPIC
) -> tuple[str, list[tuple[int, int, dict[tuple[str, int], np.ndarray]]], set[str], int]:
    """The body markers of a bag's topic, one entry per message.

    Returns:
        The topic read; per message ``(header stamp [ns] or 0, receive time [ns],
        {(namespace, marker id): (3,) position})``; the frame ids seen; the number of markers
        skipped (deletions, non-shape markers).

    Raises:
        SkeletonFormatError: Not a bag, unreadable, or no such topic (the message lists the
            topics the bag has).
        MissingDependencyError: ``rosbags`` is not installed.
    """
    rb = _rosbags()
    p = bag_root(path)
    if not p.exists():
        raise SkeletonFormatError(p, None, "no such bag (directory with metadata.yaml, or .mcap)")
    out: list[tuple[int, int, dict[tuple[str, int], np.ndarray]]] = []
    frames: set[str] = set()
    skipped = 0
    try:
        with rb.highlevel.AnyReader([p], default_typestore=ros_typestore()) as reader:
            conns = _pick_topic(p, reader.connections, topic)
            name = conns[0].topic
            for conn, t_ns, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                stamp = 0
                markers: dict[tuple[str, int], np.ndarray] = {}
                for m in msg.markers:
                    if int(m.action) in (_DELETE, _DELETEALL) or int(m.type) not in _SHAPES:
                        skipped += 1
                        continue
                    pos = m.pose.position
                    markers[(str(m.ns), int(m.id))] = np.array([pos.x, pos.y, pos.z], dtype=float)
                    frames.add(str(m.header.frame_id))
                    stamp = stamp or _stamp_ns(m.header.stamp)
                out.append((stamp, int(t_ns), markers))
    except (MjcostError, OSError):
        raise
    except Exception as exc:  # rosbags raises its own errors, KeyError, struct.error, ...
        raise SkeletonFormatError(
            p,
            None,
            f"not a readable ROS bag ({type(exc).__name__}: {exc}); a bag is a directory with "
            "metadata.yaml and .mcap/.db3 files, a .mcap file or a ROS 1 .bag file",
        ) from None
    return name, out, frames, skipped


def _frame_times(messages: Sequence[tuple[int, int, dict[Any, Any]]]) -> np.ndarray:
    """(N,) [ns] each message's capture time: its stamp, else its receive time shifted by the
    median stamp - receive offset of the stamped messages."""
    stamps = np.array([s for s, _, _ in messages], dtype=np.int64)
    recv = np.array([t for _, t, _ in messages], dtype=np.int64)
    has = stamps != 0
    offset = int(np.median(stamps[has] - recv[has])) if has.any() else 0
    return np.where(has, stamps, recv + offset)


def _up_rotation(xyz: np.ndarray, good: np.ndarray, path: Path) -> np.ndarray:
    """(3, 3) proper rotation taking the signed axis closest to the spines' up to +Y."""
    base, top = JOINT_NAMES.index("SpineBase"), JOINT_NAMES.index("SpineShoulder")
    ok = good[:, :, base] & good[:, :, top]
    if not ok.any():
        neck = JOINT_NAMES.index("Neck")
        ok, top = good[:, :, base] & good[:, :, neck], neck
    if not ok.any():
        raise SkeletonFormatError(
            path,
            None,
            "no frame with SpineBase and SpineShoulder (or Neck) to find the up axis; "
            "set the up axis (--up / [data] up)",
        )
    spine = (xyz[:, :, top] - xyz[:, :, base])[ok].mean(axis=0)
    axis = int(np.argmax(np.abs(spine)))
    sign = 1.0 if spine[axis] > 0 else -1.0
    # Rows: the new x, y, z in old coordinates (x cross y = z). Depth (z) stays z unless it is
    # the up axis, as the Kinect v2 frame has it; a z-up frame turns as to_camera_frame does.
    up = np.zeros(3)
    up[axis] = sign
    if axis != 2:
        z = np.array([0.0, 0.0, 1.0])
        x = np.cross(up, z)
    else:
        x = np.array([1.0, 0.0, 0.0])
        z = np.cross(x, up)
    return np.stack([x, up, z])


def read_rosbag(path: str | os.PathLike[str], data: Any = None) -> Recording:
    """Read one bag of body tracking markers into a :class:`Recording` (module docstring).

    Args:
        path: The bag directory, a ``.mcap`` file, or a ROS 1 ``.bag``.
        data: :class:`irl.data.formats.DataFormat` (topic, preset ``azure-kinect``, per-joint
            overrides with k4abt joint names or indices, end effector, units, up axis).

    Raises:
        SkeletonFormatError: Not a bag, no such topic, no markers of the driver's convention,
            several frame ids, fewer than two frames, or stamps that are not one recording.
        MissingDependencyError: ``rosbags`` is not installed.
    """
    from irl.data.formats import AUTO, DataFormat

    data = DataFormat() if data is None else data
    p = bag_root(path)
    topic, messages, frames, _ = read_body_markers(p, data.topic)
    if len(frames) > 1:
        raise SkeletonFormatError(
            p,
            None,
            f"topic {topic}: markers in several frames ({', '.join(sorted(frames))}); mjcost "
            f"needs one (the driver's is {DEPTH_FRAME})",
        )
    frame = next(iter(frames), "")
    if frame and not frame.endswith(DEPTH_FRAME):
        _log.info(
            "%s: markers in frame %r, not %r; the up axis is found from the skeletons",
            p,
            frame,
            DEPTH_FRAME,
        )
    # one recording grid from the capture stamps
    times = _frame_times(messages)
    order = np.argsort(times, kind="stable")
    uniq = np.unique(times)
    if uniq.size < 2:
        raise SkeletonFormatError(
            p,
            None,
            f"topic {topic}: {uniq.size} distinct frame time(s); a recording needs 2 or more",
        )
    step = int(np.median(np.diff(uniq)))
    index = np.rint((times - uniq[0]) / step).astype(np.int64)
    n_frames = int(index.max()) + 1
    if n_frames > _MAX_GRID_PER_MESSAGE * len(messages) + 100:
        raise SkeletonFormatError(
            p,
            None,
            f"topic {topic}: {len(messages)} messages span {(uniq[-1] - uniq[0]) / 1e9:.1f} s "
            f"at a {step / 1e6:.1f} ms step: not one recording; split the bag (one bag = one "
            "recording)",
        )
    # bodies in order of first appearance; (namespace, id // 100) is one body
    bodies: dict[tuple[str, int], int] = {}
    unknown: set[int] = set()
    samples: list[tuple[int, int, int, np.ndarray]] = []  # frame, body, joint, xyz
    for k in order:
        for (ns, mid), xyz in messages[k][2].items():
            body, joint = divmod(mid, ID_STRIDE)
            if mid < 0 or joint >= len(K4ABT_JOINTS):
                unknown.add(mid)
                continue
            b = bodies.setdefault((ns, body), len(bodies))
            samples.append((int(index[k]), b, joint, xyz))
    if unknown:
        _log.warning(
            "%s: %d marker id(s) are not body*100 + joint 0..31 (e.g. %s); skipped",
            p,
            len(unknown),
            sorted(unknown)[:5],
        )
    if not bodies:
        what = f"ids such as {sorted(unknown)[:5]}" if unknown else "no joint markers"
        raise SkeletonFormatError(
            p,
            None,
            f"topic {topic}: no body tracking marker (id = body * 100 + k4abt joint 0..31); "
            f"found {what}",
        )
    raw = np.full((n_frames, len(bodies), len(K4ABT_JOINTS), 3), np.nan)
    for f, b, j, xyz in samples:  # later messages (by stamp) overwrite earlier ones
        raw[f, b, j] = xyz
    raw_ok = np.all(np.isfinite(raw), axis=-1)
    # k4abt -> Kinect joints
    table = data.joint_map("rosbag")
    xyz = np.full((n_frames, len(bodies), N_JOINTS, 3), np.nan)
    good = np.zeros((n_frames, len(bodies), N_JOINTS), dtype=bool)
    for joint, names in table.items():
        try:
            cols = [k4abt_index(n) for n in names]
        except ValueError as exc:
            raise SkeletonFormatError(p, None, f"joint {joint}: {exc}") from None
        j = JOINT_NAMES.index(joint)
        xyz[:, :, j] = raw[:, :, cols].mean(axis=2)
        good[:, :, j] = raw_ok[:, :, cols].all(axis=2)
    hand = JOINT_NAMES.index("HandRight")
    if not good[:, :, hand].any():
        raise SkeletonFormatError(
            p,
            None,
            f"topic {topic}: the end effector (HandRight <- {', '.join(table['HandRight'])}) "
            "is never tracked; map it with --end-effector / --joint",
        )
    _, units, up = data.resolved("rosbag")
    xyz = np.where(good[..., None], xyz, 0.0)
    if up == AUTO:
        xyz = to_camera_frame(xyz, units=units, up="y") @ _up_rotation(xyz, good, p).T
    else:
        xyz = to_camera_frame(xyz, units=units, up=up)
    xyz[~good] = np.nan
    present = np.asarray(good.any(axis=2))
    tracking = np.where(good, 2, 0).astype(np.int8)
    tracking[~present] = -1
    return Recording(
        xyz=xyz,
        tracking=tracking,
        present=present,
        body_ids=np.array([b for _, b in bodies], dtype=np.int64),
        fps=float(np.round(1e9 / step, 3)),  # stamps are whole ns: 33333333 ns is 30 Hz
        path=p,
        name=NtuName.parse(str(p)),
    )


# --------------------------------------------------------------------------- writing
@contextlib.contextmanager
def bag_writer(
    path: str | os.PathLike[str], storage: str = DEFAULT_STORAGE
) -> Iterator[tuple[Any, Any]]:
    """``(rosbags Writer, typestore)`` writing a bag directory that appears at ``path`` only
    when the block succeeds (an existing bag there is replaced).

    Raises:
        InvalidParameterError: Unknown storage (lists :data:`STORAGES`).
        MissingDependencyError: ``rosbags`` is not installed.
    """
    if storage not in STORAGES:
        raise InvalidParameterError(
            f"unknown bag storage {storage!r}; valid choices: {', '.join(STORAGES)}"
        )
    rb = _rosbags()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    tmp = staging / out.name
    plugin = (
        rb.rosbag2.StoragePlugin.MCAP if storage == "mcap" else rb.rosbag2.StoragePlugin.SQLITE3
    )
    try:
        with rb.rosbag2.Writer(tmp, version=9, storage_plugin=plugin) as writer:
            yield writer, ros_typestore()
        if out.is_dir():
            shutil.rmtree(out)
        elif out.exists():
            out.unlink()
        tmp.rename(out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _header(ts: Any, stamp_ns: int, frame_id: str) -> Any:
    t = ts.types
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return t["std_msgs/msg/Header"](
        stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame_id
    )


def make_marker(
    ts: Any,
    header: Any,
    *,
    ns: str = "",
    mid: int = 0,
    kind: int = 2,
    action: int = 0,
    position: Sequence[float] = (0.0, 0.0, 0.0),
    orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    scale: Sequence[float] = (0.05, 0.05, 0.05),
    rgba: Sequence[float] = (1.0, 1.0, 1.0, 1.0),
    lifetime_ns: int = 0,
    points: Sequence[Sequence[float]] = (),
    text: str = "",
) -> Any:
    """A Humble ``visualization_msgs/msg/Marker`` with every field set (default: a sphere)."""
    t = ts.types
    point = t["geometry_msgs/msg/Point"]
    sec, nsec = divmod(int(lifetime_ns), 1_000_000_000)
    return t["visualization_msgs/msg/Marker"](
        header=header,
        ns=ns,
        id=int(mid),
        type=int(kind),
        action=int(action),
        pose=t["geometry_msgs/msg/Pose"](
            position=point(x=float(position[0]), y=float(position[1]), z=float(position[2])),
            orientation=t["geometry_msgs/msg/Quaternion"](
                x=float(orientation[0]),
                y=float(orientation[1]),
                z=float(orientation[2]),
                w=float(orientation[3]),
            ),
        ),
        scale=t["geometry_msgs/msg/Vector3"](
            x=float(scale[0]), y=float(scale[1]), z=float(scale[2])
        ),
        color=t["std_msgs/msg/ColorRGBA"](
            r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3])
        ),
        lifetime=t["builtin_interfaces/msg/Duration"](sec=sec, nanosec=nsec),
        frame_locked=False,
        points=[point(x=float(a), y=float(b), z=float(c)) for a, b, c in points],
        colors=[],
        texture_resource="",
        texture=t["sensor_msgs/msg/CompressedImage"](
            header=header, format="", data=np.zeros(0, dtype=np.uint8)
        ),
        uv_coordinates=[],
        text=text,
        mesh_resource="",
        mesh_file=t["visualization_msgs/msg/MeshFile"](
            filename="", data=np.zeros(0, dtype=np.uint8)
        ),
        mesh_use_embedded_materials=False,
    )


def write_body_tracking_bag(
    path: str | os.PathLike[str],
    xyz: npt.ArrayLike,
    valid: npt.ArrayLike,
    stamps_ns: npt.ArrayLike,
    *,
    body_ids: Sequence[int] | None = None,
    receive_ns: npt.ArrayLike | None = None,
    topic: str = DEFAULT_TOPIC,
    frame_id: str = DEPTH_FRAME,
    storage: str = DEFAULT_STORAGE,
) -> Path:
    """Write body tracking markers as the Azure Kinect ROS driver publishes them.

    Args:
        path: Output bag directory (replaced if it exists).
        xyz: (F, B, 32, 3) [m] k4abt joint positions in ``frame_id``.
        valid: (F, B, 32) or (F, B) bool; a body with no valid joint in a frame is not in
            that frame's array (as the driver does), an invalid joint has no marker.
        stamps_ns: (F,) capture times [ns] (the markers' ``header.stamp``).
        body_ids: (B,) the tracker's body ids (default 1..B, as k4abt numbers them).
        receive_ns: (F,) bag receive times [ns] (default: the stamps).
        topic, frame_id, storage: Where and how.
    """
    pos = np.asarray(xyz, dtype=np.float64)
    n_f, n_b = pos.shape[:2]
    if pos.shape[2:] != (len(K4ABT_JOINTS), 3):
        raise InvalidParameterError(f"xyz must be (frames, bodies, 32, 3), got {pos.shape}")
    ok = np.asarray(valid, dtype=bool)
    if ok.shape == (n_f, n_b):
        ok = np.broadcast_to(ok[:, :, None], (n_f, n_b, len(K4ABT_JOINTS)))
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    recv = stamps if receive_ns is None else np.asarray(receive_ns, dtype=np.int64)
    ids = list(range(1, n_b + 1)) if body_ids is None else [int(b) for b in body_ids]
    palette = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 1.0, 0.0))
    with bag_writer(path, storage) as (writer, ts):
        array = ts.types[MARKER_ARRAY]
        conn = writer.add_connection(topic, MARKER_ARRAY, typestore=ts)
        for f in np.argsort(recv, kind="stable"):
            header = _header(ts, int(stamps[f]), frame_id)
            markers = [
                make_marker(
                    ts,
                    header,
                    mid=ids[b] * ID_STRIDE + j,
                    position=pos[f, b, j],
                    rgba=(*palette[ids[b] % len(palette)], 1.0),
                    lifetime_ns=250_000_000,
                )
                for b in range(n_b)
                for j in range(len(K4ABT_JOINTS))
                if ok[f, b, j]
            ]
            writer.write(conn, int(recv[f]), ts.serialize_cdr(array(markers=markers), MARKER_ARRAY))
    return Path(path)


def _k4abt_from_kinect(joints: np.ndarray) -> np.ndarray:
    """(F, 32, 3) k4abt joints from (F, 25, 3) Kinect v2 joints (same frame): the preset's
    inverse (clavicles placed so their mean is SpineShoulder; face points on the head)."""
    out = np.full(joints.shape[:1] + (len(K4ABT_JOINTS), 3), np.nan)
    for kinect, names in ROSBAG_PRESETS["azure-kinect"].items():
        if len(names) == 1:
            out[:, K4ABT_JOINTS.index(names[0])] = joints[:, JOINT_NAMES.index(kinect)]
    j = {n: joints[:, JOINT_NAMES.index(n)] for n in JOINT_NAMES}
    across = 0.15 * (j["ShoulderLeft"] - j["ShoulderRight"])
    out[:, K4ABT_JOINTS.index("CLAVICLE_LEFT")] = j["SpineShoulder"] + across
    out[:, K4ABT_JOINTS.index("CLAVICLE_RIGHT")] = j["SpineShoulder"] - across
    out[:, K4ABT_JOINTS.index("SPINE_CHEST")] = 0.4 * j["SpineMid"] + 0.6 * j["SpineShoulder"]
    up = j["Head"] - j["Neck"]
    side = 0.25 * (j["ShoulderLeft"] - j["ShoulderRight"])
    fwd = np.cross(side, up)
    fwd *= 0.09 / np.maximum(np.linalg.norm(fwd, axis=-1, keepdims=True), 1e-9)
    face = {
        "NOSE": fwd,
        "EYE_LEFT": 0.8 * fwd + 0.25 * side + 0.2 * up,
        "EYE_RIGHT": 0.8 * fwd - 0.25 * side + 0.2 * up,
        "EAR_LEFT": 0.6 * side,
        "EAR_RIGHT": -0.6 * side,
    }
    for name, off in face.items():
        out[:, K4ABT_JOINTS.index(name)] = j["Head"] + off
    return out


def write_synthetic_rosbag(
    path: str | os.PathLike[str], rec: Recording, rng: np.random.Generator
) -> Path:
    """Record a generated recording (camera space, +Y up, 30 Hz) as the Azure Kinect ROS driver
    would: k4abt joints in ``depth_camera_link`` (x right, y down, z forward: the Kinect v2
    camera frame turned 180 degrees about z), driver body ids from 1, capture stamps on a
    wall-clock epoch, receive times 2-40 ms later (so a few messages arrive out of order), a
    frame whose bodies are all lost as an empty array, lost joints without markers."""
    valid = rec.valid_joints()  # (F, B, 25)
    k4 = np.stack([_k4abt_from_kinect(rec.xyz[:, b]) for b in range(rec.n_bodies)], axis=1)
    ok = np.zeros(k4.shape[:3], dtype=bool)
    for kinect, names in ROSBAG_PRESETS["azure-kinect"].items():
        for n in names:
            ok[:, :, K4ABT_JOINTS.index(n)] = valid[:, :, JOINT_NAMES.index(kinect)]
    head = valid[:, :, JOINT_NAMES.index("Head")]
    shoulders = (
        valid[:, :, JOINT_NAMES.index("ShoulderLeft")]
        & valid[:, :, JOINT_NAMES.index("ShoulderRight")]
    )
    neck = valid[:, :, JOINT_NAMES.index("Neck")]
    for name in ("NOSE", "EYE_LEFT", "EYE_RIGHT", "EAR_LEFT", "EAR_RIGHT"):
        ok[:, :, K4ABT_JOINTS.index(name)] = head & shoulders & neck
    mid, ss = JOINT_NAMES.index("SpineMid"), JOINT_NAMES.index("SpineShoulder")
    ok[:, :, K4ABT_JOINTS.index("SPINE_CHEST")] = valid[:, :, mid] & valid[:, :, ss]
    ok &= np.all(np.isfinite(k4), axis=-1)
    depth = k4 * np.array([-1.0, -1.0, 1.0])  # Kinect v2 camera -> Azure depth camera
    start = 1_700_000_000_000_000_000 + int(rng.integers(0, 10**15))
    stamps = start + np.rint(np.arange(rec.n_frames) / rec.fps * 1e9).astype(np.int64)
    recv = stamps + rng.integers(2_000_000, 40_000_000, size=rec.n_frames)
    ids = [int(b) + 1 for b in range(rec.n_bodies)]
    return write_body_tracking_bag(
        path, np.nan_to_num(depth), ok, stamps, body_ids=ids, receive_ns=recv
    )
