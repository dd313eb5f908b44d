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
  message with the same stamp as an earlier one overwrites the markers they share;
* the frame rate is the median stamp step; frames sit on that grid (a dropped frame is a frame
  without bodies, never interpolated);
* ``DELETE`` / ``DELETEALL`` markers (RViz housekeeping) and markers that are not one shape
  (line lists, text, ...) are skipped; ids whose joint part is not 0..31 are skipped and
  counted; a marker with a non-finite position is an invalid sample;
* each body id (and marker namespace) is one body, in order of first appearance, so a body
  whose id changes becomes a new body, as in NTU files; the demonstration builder picks the
  two people (of at most :data:`MAX_BODIES`, those with the most samples);
* each Kinect joint is the mean of its k4abt joints (:data:`irl.data.k4abt.ROSBAG_PRESETS`,
  ``DataFormat.joints`` overrides), valid when they all are;
* all markers must share one ``frame_id`` (the driver's is ``depth_camera_link``, x right,
  y down, z forward); with ``up = "auto"`` the up axis is the coordinate axis (with sign)
  closest to the mean SpineBase -> SpineShoulder direction, so a camera frame (y down) and a
  ROS world frame (z up) both come out upright. ``up = "y"`` / ``"z"`` force +y / +z.

**Writing**: :mod:`irl.data.rosbag_writer` writes the same convention (MCAP or sqlite3).
"""

from __future__ import annotations

import functools
import logging
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from irl.data.k4abt import (
    DEFAULT_TOPIC,
    DEPTH_FRAME,
    ID_STRIDE,
    K4ABT_JOINTS,
    k4abt_index,
)
from irl.data.recording import JOINT_NAMES, N_JOINTS, Recording, to_camera_frame
from irl.errors import (
    MissingDependencyError,
    MjcostError,
    SkeletonFormatError,
)

__all__ = [
    "MARKER_ARRAY",
    "MAX_BODIES",
    "bag_root",
    "read_body_markers",
    "read_rosbag",
    "ros_typestore",
]

_log = logging.getLogger(__name__)

#: The body tracking message type.
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
_SHAPES = (0, 1, 2, 3)  # ARROW, CUBE, SPHERE, CYLINDER: one pose per marker
_DELETE, _DELETEALL = 2, 3
#: Bodies kept per bag (the ones with the most samples); the two people are picked among them.
MAX_BODIES = 16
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
def ros_typestore(store: str = "ROS2_HUMBLE") -> Any:
    """A ``rosbags`` type store of the standard messages (default ROS 2 Humble); one per
    process (it compiles its (de)serializers on first use)."""
    rb = _rosbags()
    return rb.typesys.get_typestore(rb.typesys.Stores[store])


#: Type stores tried, in order, for bags that do not carry their message definitions (sqlite3
#: bags before Iron): Humble's Marker (Humble..Jazzy), then Foxy's (Foxy, Galactic: no texture
#: or mesh_file fields; the Azure Kinect driver's ROS 2 port started on Foxy).
_FALLBACK_STORES = ("ROS2_HUMBLE", "ROS2_FOXY")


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
    _rosbags()  # the missing extra first: it is the fix whatever the path
    p = bag_root(path)
    if not p.exists():
        raise SkeletonFormatError(p, None, "no such bag (directory with metadata.yaml, or .mcap)")
    first: SkeletonFormatError | None = None
    for store in _FALLBACK_STORES:
        try:
            return _read_markers(p, topic, store)
        except SkeletonFormatError as exc:
            if not exc.expected.startswith("not a readable ROS bag"):
                raise
            first = first or exc  # another store's Marker layout may fit (an older distro)
    assert first is not None
    raise first


def _read_markers(
    p: Path, topic: str, store: str
) -> tuple[str, list[tuple[int, int, dict[tuple[str, int], np.ndarray]]], set[str], int]:
    """:func:`read_body_markers` with ``store`` for messages without stored definitions."""
    rb = _rosbags()
    out: list[tuple[int, int, dict[tuple[str, int], np.ndarray]]] = []
    frames: set[str] = set()
    skipped = 0
    try:
        with rb.highlevel.AnyReader([p], default_typestore=ros_typestore(store)) as reader:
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


def _busiest_bodies(samples: Sequence[tuple[int, int, int, Any]], n: int, path: Path) -> list[int]:
    """The bodies to keep, in order of appearance: all, or the :data:`MAX_BODIES` with the most
    samples (a tracker that renumbers people often would otherwise make the arrays huge)."""
    if n <= MAX_BODIES:
        return list(range(n))
    counts = np.bincount([b for _, b, _, _ in samples], minlength=n)
    keep = sorted(int(b) for b in np.argsort(-counts, kind="stable")[:MAX_BODIES])
    _log.warning(
        "%s: %d body ids; kept the %d with the most samples (%d of %d samples)",
        path,
        n,
        MAX_BODIES,
        int(counts[keep].sum()),
        int(counts.sum()),
    )
    return keep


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
    topic, messages, frames, skipped = read_body_markers(p, data.topic)
    if len(frames) > 1:  # an empty frame_id (invalid in ROS) does not count as another frame
        frames.discard("")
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
            f"found {what} ({skipped} deletion, list or text markers skipped)",
        )
    keep = _busiest_bodies(samples, len(bodies), p)
    body_ids = [b for _, b in bodies]
    raw = np.full((n_frames, len(keep), len(K4ABT_JOINTS), 3), np.nan)
    col = {b: i for i, b in enumerate(keep)}
    for f, b, j, xyz in samples:  # later messages (by stamp) overwrite earlier ones
        if b in col:
            raw[f, col[b], j] = xyz
    raw_ok = np.all(np.isfinite(raw), axis=-1)
    # k4abt -> Kinect joints
    table = data.joint_map("rosbag")
    xyz = np.full((n_frames, len(keep), N_JOINTS, 3), np.nan)
    good = np.zeros((n_frames, len(keep), N_JOINTS), dtype=bool)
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
    return Recording.from_tracked(
        xyz,
        good,
        fps=float(np.round(1e9 / step, 3)),  # stamps are whole ns: 33333333 ns is 30 Hz
        path=p,
        body_ids=np.array([body_ids[b] for b in keep], dtype=np.int64),
    )
