"""ROS bags of body tracking (the Azure Kinect ROS driver's MarkerArray): round trip to the NTU
radius, and bags built here in the ways other recorders write them (storage, topics, frames, ids,
deletions, order, broken data)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from irl.costmap.corpus import learn_corpus
from irl.costmap.learn import LearnConfig
from irl.data.corpus import collect_files, load_recordings
from irl.data.formats import DataFormat, format_of
from irl.data.k4abt import K4ABT_JOINTS, ROSBAG_PRESETS, k4abt_index
from irl.data.recording import JOINT_NAMES
from irl.data.rosbag_format import MARKER_ARRAY, read_rosbag
from irl.data.rosbag_writer import (
    _k4abt_from_kinect,
    bag_writer,
    make_marker,
    write_body_tracking_bag,
)
from irl.data.synth import synth_recording, write_synthetic_corpus
from irl.errors import MissingDependencyError, SkeletonFormatError

_CFG = LearnConfig(n_boot=0)
_HAND = JOINT_NAMES.index("HandRight")
_T0 = 1_734_000_000_000_000_000  # a wall-clock epoch, as the driver stamps


@pytest.fixture(scope="module")
def corpora(tmp_path_factory):
    """The same 10 demonstrations (radius 0.3 m) as NTU files and as ROS 2 bags."""
    out = {}
    for fmt in ("ntu", "rosbag"):
        d = tmp_path_factory.mktemp(fmt)
        write_synthetic_corpus(d, {58: 0.3}, n_demos=10, rng=np.random.default_rng(3), format=fmt)
        out[fmt] = d
    return out


def test_round_trip_recovers_the_ntu_radius(corpora) -> None:
    bags = sorted(p for p in corpora["rosbag"].iterdir())
    assert len(bags) == 10 and all((b / "metadata.yaml").is_file() for b in bags)
    assert all(format_of(b) == "rosbag" for b in bags)  # a bag directory, by its metadata
    ntu = learn_corpus(
        corpora["ntu"], config=_CFG, rng=np.random.default_rng(0), cache_dir=False, progress=False
    )
    bag = learn_corpus(corpora["rosbag"], config=_CFG, rng=np.random.default_rng(0), progress=False)
    assert bag.skipped == [] and ntu.skipped == []
    assert bag.tasks["A058"].n_demos == ntu.tasks["A058"].n_demos == 10
    assert bag.tasks["A058"].estimate.centre_m == pytest.approx(ntu.tasks["A058"].estimate.centre_m)
    assert bag.tasks["A058"].radius_m == pytest.approx(ntu.tasks["A058"].radius_m, abs=1e-3)
    assert abs(bag.tasks["A058"].radius_m - 0.3) <= _CFG.z + 1e-9


def test_a_generated_bag_is_the_generator_geometry(tmp_path) -> None:
    rec = synth_recording(0.4, np.random.default_rng(5), action=56)
    from irl.data.rosbag_writer import write_synthetic_rosbag

    bag = write_synthetic_rosbag(tmp_path / "S001C001P001R001A056", rec, np.random.default_rng(1))
    back = read_rosbag(bag)
    assert back.fps == 30.0 and back.n_frames == rec.n_frames and back.name.action == 56
    assert list(back.body_ids) == list(range(1, rec.n_bodies + 1))  # the driver counts from 1
    v = rec.valid_joints()
    assert np.array_equal(back.valid_joints(), v)  # lost joints and bodies stay lost
    assert np.allclose(back.xyz[v], rec.xyz[v], atol=1e-9)  # y-down depth frame turned back


def _truth(n: int = 40, rng_seed: int = 2):
    """A generated recording, its k4abt joints in the Kinect v2 camera frame (F, B, 32, 3)."""
    rec = synth_recording(
        0.35,
        np.random.default_rng(rng_seed),
        action=58,
        n_frames=n,
        p_untracked=0.0,
        p_dropped=0.0,
        p_spurious=0.0,
    )
    k4 = np.stack([_k4abt_from_kinect(np.nan_to_num(rec.xyz[:, b])) for b in range(2)], axis=1)
    return rec, k4


def _manual_bag(path, frames, *, topic="/body_tracking_data", storage="mcap", extra=True):
    """A bag written message by message: ``frames`` is a list of (stamp_ns, receive_ns,
    [(ns, id, frame_id, xyz, action, type)]); ``extra`` adds other topics."""
    with bag_writer(path, storage) as (w, ts):
        t = ts.types
        conn = w.add_connection(topic, MARKER_ARRAY, typestore=ts)
        if extra:
            s = t["std_msgs/msg/String"]
            other = w.add_connection("/rosout_text", s.__msgtype__, typestore=ts)
            w.write(other, frames[0][1], ts.serialize_cdr(s(data="hello"), s.__msgtype__))
        for stamp, recv, markers in frames:
            ms = []
            for ns, mid, frame, xyz, action, kind in markers:
                sec, nsec = divmod(stamp, 1_000_000_000)
                header = t["std_msgs/msg/Header"](
                    stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame
                )
                ms.append(
                    make_marker(ts, header, ns=ns, mid=mid, kind=kind, action=action, position=xyz)
                )
            arr = t[MARKER_ARRAY](markers=ms)
            w.write(conn, recv, ts.serialize_cdr(arr, MARKER_ARRAY))
    return Path(path)


def _depth(x: np.ndarray) -> np.ndarray:
    """Kinect v2 camera frame -> Azure Kinect depth camera frame (x right, y down, z forward)."""
    return x * np.array([-1.0, -1.0, 1.0])


def _mapped(k4: np.ndarray) -> np.ndarray:
    """(F, B, 25, 3) the Kinect joints the preset makes of k4abt joints."""
    out = np.zeros(k4.shape[:2] + (25, 3))
    for kinect, names in ROSBAG_PRESETS["azure-kinect"].items():
        out[:, :, JOINT_NAMES.index(kinect)] = k4[:, :, [k4abt_index(n) for n in names]].mean(2)
    return out


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_storage_namespaced_topic_and_a_z_up_frame_land_where_the_depth_frame_does(
    tmp_path, storage
) -> None:
    rec, k4 = _truth()
    n = rec.n_frames
    stamps = _T0 + np.arange(n) * 33_333_333
    ok = np.ones(k4.shape[:3], dtype=bool)
    depth = write_body_tracking_bag(tmp_path / "depth", _depth(k4), ok, stamps, storage=storage)
    # a tracker in a ROS world frame: z up (x forward, y left), under a namespace
    zup = k4[..., [2, 0, 1]] * np.array([1.0, 1.0, 1.0])  # (x, y, z)cam -> (z, x, y): z is up
    world = write_body_tracking_bag(
        tmp_path / "world",
        zup,
        ok,
        stamps,
        topic="/k4a/body_tracking_data",
        frame_id="map",
        storage=storage,
    )
    a, b = read_rosbag(depth), read_rosbag(world)  # default topic: found by its last name
    truth = _mapped(k4)
    assert a.valid_joints().all() and b.valid_joints().all()
    assert np.allclose(a.xyz, truth, atol=1e-9)  # depth frame: exactly the Kinect v2 frame
    # the z-up bag is the same people rotated about the vertical: same distances, upright
    assert np.allclose(b.xyz[..., 1], truth[..., 1], atol=1e-9)
    d_a = np.linalg.norm(a.xyz[:, 0, _HAND] - a.xyz[:, 1, _HAND], axis=-1)
    d_b = np.linalg.norm(b.xyz[:, 0, _HAND] - b.xyz[:, 1, _HAND], axis=-1)
    assert np.allclose(d_a, d_b, atol=1e-9)
    # a bare .mcap (no metadata.yaml) reads the same
    if storage == "mcap":
        lone = tmp_path / "lone.mcap"
        lone.write_bytes(next((tmp_path / "depth").glob("*.mcap")).read_bytes())
        assert np.allclose(read_rosbag(lone).xyz, a.xyz, atol=1e-12)


def test_deletions_unknown_ids_nan_out_of_order_and_changing_body_ids(tmp_path) -> None:
    rec, k4 = _truth(n=30)
    pos = _depth(k4)
    frames = []
    for f in range(30):
        stamp = _T0 + f * 33_333_333
        recv = stamp + (60_000_000 if f % 7 == 3 else 5_000_000)  # some arrive late
        ms = [("", 0, "depth_camera_link", (0.0, 0.0, 0.0), 3, 2)]  # DELETEALL first
        for b in range(2):
            body = (1 if f < 15 else 5) + b * 2  # ids 1, 3 then 5, 7: the tracker lost them
            for j in range(32):
                xyz = pos[f, b, j]
                if b == 0 and j == k4abt_index("HAND_RIGHT") and f == 4:
                    xyz = (np.nan, 0.0, 1.0)
                ms.append(("", body * 100 + j, "depth_camera_link", xyz, 0, 2))
        ms.append(("", 1 * 100 + 57, "depth_camera_link", (0.0, 0.0, 1.0), 0, 2))  # unknown
        ms.append(("", -4, "depth_camera_link", (0.0, 0.0, 1.0), 0, 2))  # unknown
        ms.append(("", 900, "depth_camera_link", (0.0, 0.0, 1.0), 0, 5))  # a line list: skipped
        frames.append((stamp, recv, ms))
    frames.insert(10, (0, _T0 + 10 * 33_333_333 + 5_000_000, []))  # no bodies, no stamp
    del frames[20]  # a dropped frame
    bag = _manual_bag(tmp_path / "messy", frames)
    r = read_rosbag(bag)
    assert r.fps == 30.0 and r.n_frames == 30
    assert list(r.body_ids) == [1, 3, 5, 7]  # a new id is a new body, as in NTU files
    assert r.present[:15, :2].all() and not r.present[15:, :2].any()
    assert r.present[15:, 2:].sum() == 2 * 14 and not r.present[:15, 2:].any()
    assert not r.present[19].any()  # the dropped frame: no bodies, nothing interpolated
    assert not r.valid_joints()[4, 0, _HAND]  # the NaN position is an invalid sample
    assert r.valid_joints()[5, 0, _HAND]
    truth = _mapped(k4)
    v = r.valid_joints()
    assert v[:15, :2].sum() == 15 * 2 * 25 - 1  # every joint but the NaN one
    assert np.allclose(r.xyz[:15, :2][v[:15, :2]], truth[:15][v[:15, :2]], atol=1e-9)
    late = np.concatenate([r.xyz[15:, 2:3], r.xyz[15:, 3:4]], axis=1)
    keep = np.arange(15, 30) != 19
    assert np.allclose(late[keep], truth[15:][keep], atol=1e-9)


def test_bad_bags_are_one_line_errors_naming_the_bag(tmp_path) -> None:
    rec, k4 = _truth(n=30)
    stamps = _T0 + np.arange(30) * 33_333_333
    ok = np.ones(k4.shape[:3], dtype=bool)
    good = write_body_tracking_bag(tmp_path / "good", _depth(k4), ok, stamps, topic="/bodies")
    with pytest.raises(SkeletonFormatError, match=r"no topic /body_tracking_data.*/bodies \("):
        read_rosbag(good)
    assert read_rosbag(good, DataFormat(topic="bodies")).n_frames == 30  # with or without /
    # the topic holds another type
    with bag_writer(tmp_path / "typed") as (w, ts):
        s = ts.types["std_msgs/msg/String"]
        c = w.add_connection("/body_tracking_data", s.__msgtype__, typestore=ts)
        w.write(c, 1, ts.serialize_cdr(s(data="x"), s.__msgtype__))
    with pytest.raises(SkeletonFormatError, match="holds std_msgs/msg/String, not"):
        read_rosbag(tmp_path / "typed")
    # not a bag at all
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "metadata.yaml").write_text("this: [is not a bag\n")
    with pytest.raises(SkeletonFormatError, match="not a readable ROS bag"):
        read_rosbag(junk)
    (tmp_path / "x.mcap").write_bytes(b"\x89MCAP0\r\n garbage")
    with pytest.raises(SkeletonFormatError, match="x.mcap: not a readable ROS bag"):
        read_rosbag(tmp_path / "x.mcap")
    # markers in two frames, ids that are not the driver's, a single frame
    two = [
        (
            _T0 + f,
            _T0 + f,
            [("", 100 + j, fr, (0.1, -0.5 + 0.03 * j, 2.0), 0, 2) for j in range(32)],
        )
        for f, fr in ((0, "depth_camera_link"), (33_333_333, "rgb_camera_link"))
    ]
    with pytest.raises(SkeletonFormatError, match="several frames .*rgb_camera_link"):
        read_rosbag(_manual_bag(tmp_path / "frames", two))
    odd = [
        (_T0 + f * 10**7, _T0 + f * 10**7, [("", 77, "d", (0.0, 0.0, 1.0), 0, 2)]) for f in range(3)
    ]
    with pytest.raises(SkeletonFormatError, match="no body tracking marker .*77"):
        read_rosbag(_manual_bag(tmp_path / "odd", odd))
    with pytest.raises(SkeletonFormatError, match="1 distinct frame time"):
        read_rosbag(_manual_bag(tmp_path / "one", two[:1]))
    # a corpus skips them with the reason, strict raises the first
    res = load_recordings(tmp_path, DataFormat(format="rosbag"), progress=False)
    reasons = {s.file.name: s.reason for s in res.skipped}
    assert "no topic /body_tracking_data" in reasons["good"] and "junk" in reasons
    with pytest.raises(SkeletonFormatError):
        load_recordings(tmp_path, DataFormat(format="rosbag"), strict=True, progress=False)


def test_a_corpus_finds_bag_directories_not_their_storage_files(corpora, tmp_path) -> None:
    files = collect_files(corpora["rosbag"])
    assert len(files) == 10 and all(f.is_dir() for f in files)
    inner = next(corpora["rosbag"].iterdir())
    assert collect_files(inner) == [inner]  # a bag given as the directory itself
    assert format_of(next(inner.glob("*.mcap"))) == "rosbag"


def test_joint_overrides_and_the_end_effector_use_k4abt_names(tmp_path) -> None:
    rec, k4 = _truth(n=30)
    stamps = _T0 + np.arange(30) * 33_333_333
    bag = write_body_tracking_bag(tmp_path / "b", _depth(k4), np.ones(k4.shape[:3], bool), stamps)
    tip = read_rosbag(bag, DataFormat(end_effector="K4ABT_JOINT_HANDTIP_RIGHT"))
    by_index = read_rosbag(bag, DataFormat(joints={"HandRight": ("16",)}))
    assert np.allclose(tip.xyz[:, :, _HAND], k4[:, :, K4ABT_JOINTS.index("HANDTIP_RIGHT")])
    assert np.allclose(by_index.xyz, tip.xyz)
    with pytest.raises(SkeletonFormatError, match="unknown k4abt joint 'PALM'.*PELVIS"):
        read_rosbag(bag, DataFormat(end_effector="PALM"))


def test_without_rosbags_the_error_names_the_extra(tmp_path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "rosbags.highlevel", None)  # import fails
    with pytest.raises(MissingDependencyError, match=r"mjcost\[ros\]"):
        read_rosbag(tmp_path / "anything")


def test_a_ros1_bag_of_the_melodic_driver_reads_the_same(tmp_path) -> None:
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    rec, k4 = _truth(n=30)
    pos = _depth(k4)
    ts = get_typestore(Stores.ROS1_NOETIC)
    t = ts.types
    bag = tmp_path / "S001C001P001R001A058.bag"
    with Writer(bag) as w:
        conn = w.add_connection("/body_tracking_data", MARKER_ARRAY, typestore=ts)
        for f in range(30):
            stamp = _T0 + f * 33_333_333
            sec, nsec = divmod(stamp, 10**9)
            header = t["std_msgs/msg/Header"](
                seq=f,
                stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec),
                frame_id="depth_camera_link",
            )
            markers = _old_markers(t, header, pos[f])
            raw = ts.serialize_ros1(t[MARKER_ARRAY](markers=markers), MARKER_ARRAY)
            w.write(conn, stamp, raw)
    assert format_of(bag) == "rosbag"
    r = read_rosbag(bag)
    assert r.fps == 30.0 and r.name.action == 58 and list(r.body_ids) == [1, 2]
    assert np.allclose(r.xyz, _mapped(k4), atol=1e-9)


def test_a_tracker_that_renumbers_often_keeps_the_busiest_bodies(tmp_path) -> None:
    from irl.data.rosbag_format import MAX_BODIES

    rec, k4 = _truth(n=30)
    n_extra = MAX_BODIES + 4
    pos = np.concatenate([_depth(k4), np.repeat(_depth(k4)[:, :1], n_extra, axis=1)], axis=1)
    ok = np.zeros(pos.shape[:3], dtype=bool)
    ok[:, :2] = True
    for i in range(n_extra):  # short-lived ids: one frame each
        ok[i % 30, 2 + i] = True
    stamps = _T0 + np.arange(30) * 33_333_333
    ids = [1, 2] + list(range(10, 10 + n_extra))
    r = read_rosbag(write_body_tracking_bag(tmp_path / "many", pos, ok, stamps, body_ids=ids))
    assert r.n_bodies == MAX_BODIES and list(r.body_ids[:2]) == [1, 2]
    assert np.allclose(r.xyz[:, :2], _mapped(k4), atol=1e-9)


@pytest.mark.parametrize(
    ("storage", "mode"), [("sqlite3", "FILE"), ("sqlite3", "MESSAGE"), ("mcap", "MESSAGE")]
)
def test_a_zstd_compressed_bag_reads_the_same(tmp_path, storage, mode) -> None:
    """`ros2 bag record --compression-mode file|message --compression-format zstd`."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
    from rosbags.typesys import Stores, get_typestore

    rec, k4 = _truth(n=30)
    stamps = _T0 + np.arange(30) * 33_333_333
    ok = np.ones(k4.shape[:3], dtype=bool)
    plain = read_rosbag(write_body_tracking_bag(tmp_path / "plain", _depth(k4), ok, stamps))
    ts = get_typestore(Stores.ROS2_HUMBLE)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    w = Writer(tmp_path / "zstd", version=8, storage_plugin=plugin)
    w.set_compression(CompressionMode[mode], CompressionFormat.ZSTD)
    with w:
        conn = w.add_connection("/body_tracking_data", MARKER_ARRAY, typestore=ts)
        for t, raw in _raw_messages(tmp_path / "plain"):
            w.write(conn, t, raw)
    assert list((tmp_path / "zstd").glob("*.zstd")) or mode != "FILE"
    zstd = read_rosbag(tmp_path / "zstd")
    assert np.array_equal(zstd.xyz, plain.xyz, equal_nan=True) and zstd.fps == plain.fps


def _old_markers(t, header, pos: np.ndarray) -> list:
    """The Markers of one frame (2 bodies x 32 joints, ``pos``: (2, 32, 3) [m]) in the field set
    ROS 1 and Foxy share (:func:`make_marker` builds Humble's, which has more fields)."""
    point, q = t["geometry_msgs/msg/Point"], t["geometry_msgs/msg/Quaternion"]
    return [
        t["visualization_msgs/msg/Marker"](
            header=header,
            ns="",
            id=(b + 1) * 100 + j,
            type=2,
            action=0,
            pose=t["geometry_msgs/msg/Pose"](
                position=point(x=pos[b, j, 0], y=pos[b, j, 1], z=pos[b, j, 2]),
                orientation=q(x=0.0, y=0.0, z=0.0, w=1.0),
            ),
            scale=t["geometry_msgs/msg/Vector3"](x=0.05, y=0.05, z=0.05),
            color=t["std_msgs/msg/ColorRGBA"](r=1.0, g=0.0, b=0.0, a=1.0),
            lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=250_000_000),
            frame_locked=False,
            points=[],
            colors=[],
            text="",
            mesh_resource="",
            mesh_use_embedded_materials=False,
        )
        for b in range(2)
        for j in range(32)
    ]


def _raw_messages(path: Path) -> list[tuple[int, bytes]]:
    """(receive time, raw CDR) of every message of a bag."""
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as r:
        return [(t, bytes(raw)) for _, t, raw in r.messages()]


@pytest.mark.parametrize("distro", ["ROS2_FOXY", "ROS2_HUMBLE"])
def test_a_sqlite3_bag_without_message_definitions_of_an_older_distro(tmp_path, distro) -> None:
    """sqlite3 bags recorded before Iron carry no message definitions; Foxy/Galactic Markers
    lack Humble's texture and mesh_file fields (the driver's ROS 2 port started on Foxy)."""
    import sqlite3

    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    rec, k4 = _truth(n=30)
    pos = _depth(k4)
    ts = get_typestore(Stores[distro])
    t = ts.types
    bag = tmp_path / "old"
    with Writer(bag, version=8, storage_plugin=StoragePlugin.SQLITE3) as w:
        conn = w.add_connection("/body_tracking_data", MARKER_ARRAY, typestore=ts)
        for f in range(30):
            stamp = _T0 + f * 33_333_333
            sec, nsec = divmod(stamp, 10**9)
            header = t["std_msgs/msg/Header"](
                stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec),
                frame_id="depth_camera_link",
            )
            if distro == "ROS2_HUMBLE":
                markers = [
                    make_marker(ts, header, mid=(b + 1) * 100 + j, position=pos[f, b, j])
                    for b in range(2)
                    for j in range(32)
                ]
            else:
                markers = _old_markers(t, header, pos[f])
            raw = ts.serialize_cdr(t[MARKER_ARRAY](markers=markers), MARKER_ARRAY)
            w.write(conn, stamp + 3_000_000, raw)
    db = next(bag.glob("*.db3"))
    with sqlite3.connect(db) as con:  # as a Foxy / Humble recorder leaves it: no definitions
        con.execute("DELETE FROM message_definitions")
    if distro == "ROS2_FOXY":  # Humble's layout does not fit: the reader falls back to Foxy's
        from irl.data.rosbag_format import _read_markers

        with pytest.raises(SkeletonFormatError, match="not a readable ROS bag"):
            _read_markers(bag, "/body_tracking_data", "ROS2_HUMBLE")
    r = read_rosbag(bag)
    assert r.fps == 30.0 and list(r.body_ids) == [1, 2]
    assert np.allclose(r.xyz, _mapped(k4), atol=1e-9)
