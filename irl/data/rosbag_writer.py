"""ROS 2 bags of body tracking written as the Azure Kinect ROS driver publishes them, and the
bag-writing helpers the plan export shares (:mod:`mjcost.check.rosbag_export`).

Every bag is written into a temporary directory beside its destination and renamed when complete
(:func:`bag_writer`), so a partial bag never appears under the final name. The convention is
that of :mod:`irl.data.rosbag_format` (which reads it back) and :mod:`irl.data.k4abt`.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from irl.data.k4abt import DEFAULT_TOPIC, DEPTH_FRAME, ID_STRIDE, K4ABT_JOINTS, ROSBAG_PRESETS
from irl.data.recording import JOINT_NAMES, Recording
from irl.data.rosbag_format import MARKER_ARRAY, _rosbags, ros_typestore
from irl.errors import InvalidParameterError

__all__ = [
    "DEFAULT_STORAGE",
    "STORAGES",
    "bag_writer",
    "make_marker",
    "write_body_tracking_bag",
    "write_synthetic_rosbag",
]

#: Storage plugins :func:`bag_writer` writes.
STORAGES = ("mcap", "sqlite3")
#: The storage written by default (what ``ros2 bag record`` writes since Iron).
DEFAULT_STORAGE = STORAGES[0]


@contextlib.contextmanager
def bag_writer(
    path: str | os.PathLike[str], storage: str = DEFAULT_STORAGE
) -> Iterator[tuple[Any, Any]]:
    """``(rosbags Writer, typestore)`` writing a bag directory that appears at ``path`` only
    when the block succeeds (an existing bag or empty directory there is replaced).

    Raises:
        InvalidParameterError: Unknown storage (lists :data:`STORAGES`), or ``path`` is a file or
            a directory that is neither a bag nor empty (nothing is deleted).
        MissingDependencyError: ``rosbags`` is not installed.
    """
    if storage not in STORAGES:
        raise InvalidParameterError(
            f"unknown bag storage {storage!r}; valid choices: {', '.join(STORAGES)}"
        )
    rb = _rosbags()
    out = Path(path)
    if out.is_dir() and not (out / "metadata.yaml").is_file() and any(out.iterdir()):
        raise InvalidParameterError(
            f"{out} is a directory that is not a ROS bag; refusing to replace it (give a new "
            "directory name for the bag)"
        )
    if out.exists() and not out.is_dir():
        raise InvalidParameterError(f"{out} is a file; a ROS 2 bag is a directory: give a new name")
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
        topic: The body-tracking topic.
        frame_id: The markers' frame.
        storage: The bag's storage plugin (``mcap`` or ``sqlite3``).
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
