"""ROS 2 bags out (``mjcost export --rosbag``) and in (``--format rosbag`` for learn, plan, task
files): every bag read back with ``rosbags`` itself."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from irl.data.rosbag_writer import write_synthetic_rosbag
from irl.data.synth import synth_recording
from mjcost.app.cli import main
from mjcost.check import rosbag_export as rx
from mjcost.plan.files import read_plan_dir
from mjcost.sim.distance import ArmDistance


@pytest.fixture(scope="module")
def bag_recording(tmp_path_factory):
    """The A107 demonstration (demonstrator keeps 0.45 m) as the Azure Kinect driver's bag."""
    rec = synth_recording(0.45, np.random.default_rng(11), action=107)
    out = tmp_path_factory.mktemp("bagrec") / "S001C001P001R001A107"
    return write_synthetic_rosbag(out, rec, np.random.default_rng(0))


@pytest.fixture(scope="module")
def plan_dir(bag_recording, tmp_path_factory):
    """A plan around the bag's person: `mjcost plan --recording BAG` (format by its metadata)."""
    out = tmp_path_factory.mktemp("plan") / "plan"
    args = ["plan", "--recording", str(bag_recording), "--radius", "0.4", "--waypoints", "24"]
    assert main([*args, "--out", str(out)]) == 0
    return out


def _messages(bag: Path) -> dict[str, list[tuple[int, object]]]:
    out: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([bag]) as r:  # the definitions stored in the MCAP file, no type store given
        types = {c.topic: c.msgtype for c in r.connections}
        assert types == rx.TOPICS
        for c, t, raw in r.messages():
            out.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype)))
    return out


def _ns(stamp) -> int:
    return int(stamp.sec) * 10**9 + int(stamp.nanosec)


def _pose(tf) -> tuple[np.ndarray, np.ndarray]:
    tr, q = tf.transform.translation, tf.transform.rotation
    return np.array([tr.x, tr.y, tr.z]), np.array([q.w, q.x, q.y, q.z])


def test_exported_bag_holds_the_executed_plan_person_and_costmap(plan_dir, tmp_path) -> None:
    bag = tmp_path / "plan_bag"
    assert main(["export", "--plan-dir", str(plan_dir), "--rosbag", str(bag)]) == 0
    assert (bag / "metadata.yaml").is_file() and list(bag.glob("*.mcap"))
    files = read_plan_dir(plan_dir)
    assert files.scenario.data is None  # the bag was recognised without --format
    with np.load(plan_dir / "trajectory.npz") as z:
        t, q, qd, qdd = z["t_dense"], z["q_dense"], z["qd_dense"], z["qdd_dense"]
    world = files.scenario.build()
    scene = world.scene
    stamps = rx.DEFAULT_START_NS + np.rint(t * 1e9).astype(np.int64)
    msgs = _messages(bag)
    # /joint_states: every executed sample, the arm's own joint names, one clock
    js = msgs["/joint_states"]
    assert [ts for ts, _ in js] == list(stamps) == [_ns(m.header.stamp) for _, m in js]
    assert all(list(m.name) == [f"joint{i}" for i in range(1, 8)] for _, m in js)
    assert np.array_equal(np.stack([m.position for _, m in js]), q)
    assert np.array_equal(np.stack([m.velocity for _, m in js]), qd)
    # /mjcost/trajectory: the points are the plan's executed samples
    ((_, traj),) = msgs["/mjcost/trajectory"]
    assert list(traj.joint_names) == list(js[0][1].name) and _ns(traj.header.stamp) == stamps[0]
    assert np.array_equal(np.stack([p.positions for p in traj.points]), q)
    assert np.array_equal(np.stack([p.velocities for p in traj.points]), qd)
    assert np.array_equal(np.stack([p.accelerations for p in traj.points]), qdd)
    assert [_ns(p.time_from_start) for p in traj.points] == list(stamps - stamps[0])
    # /tf_static: the base; /tf: arm links whose chain reproduces MuJoCo's end-effector body
    ((_, static),) = msgs["/tf_static"]
    (base,) = static.transforms
    assert (base.header.frame_id, base.child_frame_id) == (rx.WORLD_FRAME, rx.BASE_FRAME)
    assert np.allclose(_pose(base)[0], scene.base_pos)
    tf = msgs["/tf"]
    assert [ts for ts, _ in tf] == list(stamps)
    k = len(t) // 2
    by_child = {x.child_frame_id: x for x in tf[k][1].transforms}
    assert all(_ns(x.header.stamp) == stamps[k] for x in by_child.values())
    data = mujoco.MjData(scene.model)
    data.qpos[scene.arm_qpos_adr] = q[k]
    mujoco.mj_kinematics(scene.model, data)
    ee = scene.model.body(scene.ee_body_id).name
    frame, pos, quat = rx.arm_frame(ee), np.zeros(3), np.array([1.0, 0, 0, 0])
    while frame != rx.WORLD_FRAME:  # compose child -> ... -> world
        x = by_child.get(frame, base if frame == rx.BASE_FRAME else None)
        p_rel, q_rel = _pose(x)
        rotated = np.zeros(3)
        mujoco.mju_rotVecQuat(rotated, pos, q_rel)
        pos = p_rel + rotated
        new = np.zeros(4)
        mujoco.mju_mulQuat(new, q_rel, quat)
        quat, frame = new, x.header.frame_id
    assert np.allclose(pos, data.xpos[scene.ee_body_id], atol=1e-9)
    human = world.replay.sample(t)
    hand = by_child["mjcost/person/HandRight"]
    assert hand.header.frame_id == rx.WORLD_FRAME
    assert np.allclose(_pose(hand)[0], human.hand[k])
    # /mjcost/person: bones as a line list through h's joints
    person = {m.ns: m for m in msgs["/mjcost/person"][k][1].markers}
    assert person["person_bones"].type == 5 and len(person["person_bones"].points) == 2 * 24
    (arm,) = msgs["/mjcost/arm"][k][1].markers
    end = arm.points[-1]
    assert arm.type == 4 and np.allclose([end.x, end.y, end.z], data.xpos[scene.arm_body_ids[-1]])
    # /mjcost/costmap: the sphere on h's hand with diameter 2 r, green: the plan is clear
    for _, arr in msgs["/mjcost/costmap"]:
        (sphere,) = arr.markers
        assert sphere.header.frame_id == rx.WORLD_FRAME and sphere.scale.x == pytest.approx(0.8)
        assert sphere.color.g > sphere.color.r
    p = msgs["/mjcost/costmap"][k][1].markers[0].pose.position
    assert np.allclose([p.x, p.y, p.z], human.hand[k])


def test_costmap_colour_is_red_where_the_arm_is_inside(plan_dir, tmp_path) -> None:
    files = read_plan_dir(plan_dir)
    world = files.scenario.build()
    # the initial (retargeted) trajectory enters the sphere (metrics: initial penetration)
    assert files.metrics["initial"]["max_penetration_m"] > 0.01
    n = len(files.times)
    executed = rx.ExecutedTrajectory(
        files.times, files.initial, np.zeros_like(files.initial), np.zeros_like(files.initial)
    )
    bag = rx.export_rosbag(world, executed, tmp_path / "initial", storage="sqlite3")
    assert (bag / "metadata.yaml").is_file() and list(bag.glob("*.db3"))
    red = np.array(
        [
            arr.markers[0].color.r > arr.markers[0].color.g
            for _, arr in _messages(bag)["/mjcost/costmap"]
        ]
    )
    centres = world.replay.sample(files.times).hand
    inside = (
        ArmDistance(world.scene).to_sphere(files.initial, centres, 0.4).distance.min(axis=1) < 0
    )
    assert red.shape == (n,) and red.any() and not red.all()
    assert np.array_equal(red, inside)


def test_a_stream_directory_exports_its_simulated_arm(plan_dir, tmp_path) -> None:
    files = read_plan_dir(plan_dir)
    stream = tmp_path / "stream"
    stream.mkdir()
    scenario = files.scenario.to_dict()
    (stream / "stream.json").write_text(json.dumps({"scenario": scenario, "frames": []}))
    t = np.arange(len(files.times) + 1) / 30.0
    q_sim = np.vstack([files.optimized, files.optimized[-1:]])
    np.savez(stream / "trajectory.npz", t=t, q=q_sim, q_sim=q_sim)
    bag = tmp_path / "stream_bag"
    assert main(["export", "--stream-dir", str(stream), "--rosbag", str(bag)]) == 0
    js = _messages(bag)["/joint_states"]
    assert np.allclose(np.stack([m.position for _, m in js]), q_sim)
    assert [ts for ts, _ in js] == list(rx.DEFAULT_START_NS + np.rint(t * 1e9).astype(np.int64))


def test_export_rosbag_errors_are_one_line(plan_dir, bag_recording, tmp_path, capsys) -> None:
    code = main(["export", "--recording", str(bag_recording), "--radius", "0.4", "--rosbag", "x"])
    assert code == 2 and "--rosbag needs --plan-dir or --stream-dir" in capsys.readouterr().err
    assert main(["export", "--stream-dir", str(tmp_path), "--rosbag", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "stream.json is missing" in err and len(err.strip().splitlines()) == 1
    # a directory of other files is never replaced by a bag
    keep = tmp_path / "mine"
    keep.mkdir()
    (keep / "notes.txt").write_text("mine")
    assert main(["export", "--plan-dir", str(plan_dir), "--rosbag", str(keep)]) == 2
    assert "not a ROS bag; refusing" in capsys.readouterr().err
    assert (keep / "notes.txt").read_text() == "mine"
    # ... but an earlier bag is
    bag = tmp_path / "again"
    for _ in range(2):
        assert main(["export", "--plan-dir", str(plan_dir), "--rosbag", str(bag)]) == 0
    assert sorted(p.name for p in bag.iterdir()) == ["again.mcap", "metadata.yaml"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".again")]  # no staging left


def test_synth_bags_then_learn_and_a_wrong_topic(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setenv("MJCOST_CACHE_DIR", str(tmp_path / "cache"))
    data = tmp_path / "data"
    argv = ["synth", str(data), "--action", "113=0.2", "--demos", "6", "--format", "rosbag"]
    assert main(argv) == 0
    assert len([p for p in data.iterdir() if (p / "metadata.yaml").is_file()]) == 6
    radii = tmp_path / "radii.json"
    assert main(["learn", str(data), "--bootstrap", "0", "--out", str(radii), "--quiet"]) == 0
    doc = json.loads(radii.read_text())
    assert doc["skipped"] == [] and doc["tasks"]["A113"]["n_demos"] == 6
    assert abs(doc["tasks"]["A113"]["radius_m"] - 0.2) <= 0.05 + 1e-9
    capsys.readouterr()
    code = main(["learn", str(data), "--strict", "--topic", "/skeleton", "--out", str(radii)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "no topic /skeleton" in err and "/body_tracking_data (visualization_msgs" in err


def test_a_task_file_learns_and_plans_from_bags(tmp_path, monkeypatch) -> None:
    from irl.data.synth import write_synthetic_corpus

    monkeypatch.setenv("MJCOST_CACHE_DIR", str(tmp_path / "cache"))
    write_synthetic_corpus(
        tmp_path / "data", {56: 0.3}, n_demos=6, rng=np.random.default_rng(2), format="rosbag"
    )
    for i, bag in enumerate(sorted((tmp_path / "data").iterdir())):  # no NTU names: the
        bag.rename(bag.with_name(f"take_{i:02d}"))  # task says what they demonstrate
    task = tmp_path / "t.toml"
    task.write_text(
        '[task]\nname = "hand over"\ndata_dir = "data"\n[data]\nformat = "rosbag"\n'
        'topic = "body_tracking_data"\n[irl]\nbootstrap = 0\n[planner]\nrecordings = 1\n'
        "waypoints = 24\n[render]\nenabled = false\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(task), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["n_demos"] == 6 and report["skipped"] == []
    assert abs(report["radius_m"] - 0.3) <= 0.05 + 1e-9
    (rec,) = report["recordings"]
    assert (Path(rec["recording"]) / "metadata.yaml").is_file()
    assert rec["optimized"]["max_penetration_m"] <= 1e-3


def test_the_core_imports_and_runs_without_rosbags(tmp_path) -> None:
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['rosbags'] = None\n"  # as if the extra were not installed
        "from mjcost.app.cli import main\n"
        "import mjcost.check.rosbag_export, irl.data.formats\n"
        f"sys.exit(main(['synth', {str(tmp_path / 'd')!r}, '--action', '58=0.3', '--demos', '1',"
        " '--format', 'rosbag']))\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 2, run.stderr
    assert "pip install 'mjcost[ros]'" in run.stderr and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
