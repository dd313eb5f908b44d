"""Arms written by others: ``mjcost plan --robot FILE`` with nothing else, on four arm files the
project wrote in the style of real ones (tests/mjcost/arms/): a UR-type arm with ±2π joints and
a continuous wrist, an iiwa-type arm with mesh geoms and a ``home`` keyframe, a Gen3-type arm
with continuous joints, a gripper and no sites, a Sawyer-type arm on its own pedestal."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from irl.data.ntu import write_skeleton
from irl.data.synth import synth_recording
from mjcost.app.cli import main
from mjcost.errors import InvalidParameterError
from mjcost.plan.scenario import Scenario
from mjcost.sim.arm_model import DEFAULT_LIMITS, infer_arm, load_arm_model, main_chain
from mjcost.sim.home import PERSON_MARGIN, home_clearances
from mjcost.sim.limits import arm_joint_limits, sampling_bounds, unwrap_towards

ARMS = Path(__file__).parent / "arms"
#: arm file -> the --ee-site the done-when command gives (a body for the arm without sites)
EE = {
    "ur_like6.xml": "attachment_site",
    "iiwa_mesh7.xml": "tcp",
    "gen3_nosite.xml": "gripper_base",
    "sawyer_pedestal7.xml": "right_hand",
}


@pytest.fixture(scope="module")
def recording_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "S001C001P001R001A107.skeleton"
    rec = synth_recording(0.45, np.random.default_rng(11), action=107, n_frames=40)
    write_skeleton(path, rec)
    return path


def _model(name: str) -> mujoco.MjModel:
    return load_arm_model(ARMS / name)


def test_the_chain_and_site_are_inferred_where_the_file_makes_them_obvious() -> None:
    ur = infer_arm(_model("ur_like6.xml"))
    assert ur.ee_site == "attachment_site" and set(ur.inferred) == {"ee_site", "joints"}
    assert ur.joints[0] == "shoulder_pan_joint" and ur.joints[-1] == "wrist_3_joint"
    assert len(ur.joints) == 6
    iiwa = infer_arm(_model("iiwa_mesh7.xml"))  # the site sits on a jointless flange body
    assert iiwa.ee_site == "tcp" and iiwa.joints == tuple(f"iiwa_joint_{i}" for i in range(1, 8))
    # the gripper's two fingers end the chain: their joints are not arm joints
    gen3 = _model("gen3_nosite.xml")
    chain = main_chain(gen3)
    assert gen3.body(chain[-1]).name == "gripper_base"
    body = infer_arm(gen3, "gripper_base")
    assert body.ee_is_body and body.joints == tuple(f"joint_{i}" for i in range(1, 8))
    assert set(body.gripper_joints) == {"left_finger_joint", "right_finger_joint"}
    # a small side branch (the Sawyer's head pan on its first link) does not end the chain
    sawyer = infer_arm(_model("sawyer_pedestal7.xml"), "right_hand")
    assert sawyer.joints == tuple(f"right_j{i}" for i in range(7))
    # given names are kept (a subset of the chain)
    assert infer_arm(gen3, "gripper_base", ["joint_1", "joint_2"]).joints == ("joint_1", "joint_2")


def test_an_ambiguous_or_missing_site_is_an_error_that_lists_the_candidates() -> None:
    with pytest.raises(InvalidParameterError, match="right_hand, right_hand_camera"):
        infer_arm(_model("sawyer_pedestal7.xml"))
    with pytest.raises(InvalidParameterError, match="no sites.*--ee-site"):
        infer_arm(_model("gen3_nosite.xml"))
    with pytest.raises(InvalidParameterError, match="no site or body 'ee'.*right_hand_camera"):
        infer_arm(_model("sawyer_pedestal7.xml"), "ee")


@pytest.mark.parametrize(
    ("arm", "match"),
    [("gen3_nosite.xml", "the model has no sites"), ("sawyer_pedestal7.xml", "right_hand_camera")],
)
def test_plan_without_a_site_exits_2_with_one_line(recording_file, tmp_path, capsys, arm, match):
    argv = ["plan", "--recording", str(recording_file), "--radius", "0.2"]
    assert main([*argv, "--robot", str(ARMS / arm), "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1 and str(ARMS / arm) in err
    assert not (tmp_path / "p").exists()


def test_limits_the_model_lacks_are_the_documented_defaults_and_say_so() -> None:
    from mjcost.sim.scene import ArmConfig

    ur = infer_arm(_model("ur_like6.xml"))
    lim = arm_joint_limits(ArmConfig(ARMS / "ur_like6.xml", ur.ee_site, ur.joints))
    np.testing.assert_allclose(lim.velocity, DEFAULT_LIMITS["hinge"][0])
    np.testing.assert_allclose(lim.jerk, DEFAULT_LIMITS["hinge"][2])
    assert {lim.source(d) for d in ("velocity", "acceleration", "jerk")} == {"default"}
    assert lim.lower[-1] == -np.inf and lim.upper[-1] == np.inf  # the continuous wrist
    assert lim.lower[0] == pytest.approx(-2 * np.pi, abs=1e-4)
    # velocity servos' ctrlrange is the model's speed limit
    sw = infer_arm(_model("sawyer_pedestal7.xml"), "right_hand")
    lim = arm_joint_limits(ArmConfig(ARMS / "sawyer_pedestal7.xml", sw.ee_site, sw.joints))
    np.testing.assert_allclose(lim.velocity, [1.74, 1.33, 1.95, 1.95, 3.48, 3.48, 4.63])
    assert lim.source("velocity") == "model" and lim.source("acceleration") == "default"
    over = lim.override(source="task file", velocity=0.5)
    assert over.source("velocity") == "task file" and over.summary()["limits_source"] == {
        "position": "model",
        "velocity": "task file",
        "acceleration": "default",
        "jerk": "default",
    }


def test_continuous_joints_sample_from_finite_bounds_and_unwrap_to_the_nearest_turn() -> None:
    lo, hi = sampling_bounds([-np.inf, -1.0, -7.0], [np.inf, 1.0, 7.0], [0.5, 0.0, 6.5])
    np.testing.assert_allclose(lo, [0.5 - np.pi, -1.0, 6.5 - np.pi])
    np.testing.assert_allclose(hi, [0.5 + np.pi, 1.0, 7.0])
    q = unwrap_towards([3 * np.pi - 0.1, 3.0], [0.0, 0.0], [True, False])
    np.testing.assert_allclose(q, [np.pi - 0.1, 3.0])


def test_mounting_and_home_are_chosen_and_stated(recording_file) -> None:
    def world(arm: str, **kw):
        site = EE[arm]
        return Scenario(
            recording=str(recording_file),
            radii=(("default", 0.2),),
            arm_path=str(ARMS / arm),
            ee_site=site,
            n_waypoints=12,
            **kw,
        ).build()

    sawyer = world("sawyer_pedestal7.xml")
    mount = sawyer.arm_info["mount"]
    assert mount["kind"] == "floor" and not mount["mjcost_pedestal"]
    assert mount["own_pedestal_m"] == pytest.approx(0.88, abs=1e-6)
    assert mujoco.mj_name2id(sawyer.scene.model, mujoco.mjtObj.mjOBJ_GEOM, "pedestal") < 0
    assert sawyer.scene.base_pos[2] == pytest.approx(0.0)
    on_ours = world("sawyer_pedestal7.xml", mount="pedestal", base_yaw_offset=0.5)
    assert on_ours.arm_info["mount"]["kind"] == "pedestal"
    assert on_ours.scene.base_yaw == pytest.approx(sawyer.scene.base_yaw + 0.5)
    assert "turned +29 deg from facing the person" in on_ours.arm_info["mount"]["reason"]
    # a base 0.12 m above the file's origin stands on mjcost's pedestal, not above it
    gen3 = world("gen3_nosite.xml")
    m, d = gen3.scene.model, gen3.scene.data
    pedestal = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "pedestal")
    top = d.geom_xpos[pedestal, 2] + m.geom_size[pedestal, 1]
    base = m.body("arm/base_link").id
    (g,) = [g for g in range(m.ngeom) if m.geom_bodyid[g] == base]
    assert d.geom_xpos[g, 2] - m.geom_size[g, 1] == pytest.approx(top, abs=1e-9)
    assert gen3.arm_info["mount"]["pedestal_height_m"] == pytest.approx(top)
    # no keyframe "home": a searched pose, clear of the person by the margin over the clip
    ur = world("ur_like6.xml")
    home = ur.arm_info["home"]
    assert home["source"] == "search"
    human = ur.replay.sample(ur.times)
    person, static, costmap, selfd = home_clearances(ur.scene, human, np.array(home["q"]))
    assert person >= PERSON_MARGIN and static >= 0 and costmap >= 0 and selfd >= 0
    # the UR's zero pose is stretched horizontally: the searched home is more retracted
    data = mujoco.MjData(ur.scene.model)
    reach = []
    for q in (np.zeros(6), np.array(home["q"])):
        data.qpos[ur.scene.arm_qpos_adr] = q
        mujoco.mj_kinematics(ur.scene.model, data)
        reach.append(np.hypot(*(data.site_xpos[ur.scene.ee_site_id, :2] - ur.scene.base_pos[:2])))
    assert reach[1] < reach[0] - 0.3
    assert world("iiwa_mesh7.xml").arm_info["home"]["source"] == "keyframe home"
    given = world("iiwa_mesh7.xml", arm_home=(0.1, -0.5, 0, 1.8, 0, -0.8, 0))
    assert given.arm_info["home"]["source"] == "task file"
    np.testing.assert_allclose(given.scene.home_q, [0.1, -0.5, 0, 1.8, 0, -0.8, 0])


def _peak_speeds(plan_dir: Path) -> np.ndarray:
    with np.load(plan_dir / "trajectory.npz") as z:
        t, q = z["t_dense"], z["q_dense"]
    return np.abs(np.gradient(q, t, axis=0)).max(axis=0)


@pytest.mark.parametrize("arm", sorted(EE))
def test_done_when_plan_validate_render_export_on_each_arm(
    recording_file, tmp_path, capsys, arm
) -> None:
    """``mjcost plan --recording F --radius 0.2 --robot ARM --ee-site NAME`` (no --joints)
    exits 0 or 3; a successful plan carries finite per-joint velocity limits that its executed
    trajectory respects; the plan directory validates, renders and exports."""
    out = tmp_path / "plan"
    argv = ["plan", "--recording", str(recording_file), "--radius", "0.2"]
    argv += ["--robot", str(ARMS / arm), "--ee-site", EE[arm], "--waypoints", "20"]
    code = main([*argv, "--out", str(out)])
    text = capsys.readouterr().out
    assert code in (0, 3), text
    assert "(joints inferred)" in text and "arm mounted" in text
    metrics = json.loads((out / "metrics.json").read_text())
    lim = metrics["limits"]
    n = len(lim["joints"])
    assert metrics["arm"]["joints"] == lim["joints"] and metrics["arm"]["inferred"] == ["joints"]
    assert set(metrics["limits_source"]) == {"position", "velocity", "acceleration", "jerk"}
    assert metrics["arm"]["home"]["source"] in ("keyframe home", "search")
    held = {"gen3_nosite.xml": ["left_finger_joint", "right_finger_joint"]}
    held["sawyer_pedestal7.xml"] = ["head_pan"]
    assert metrics["arm"]["not_planned_joints"] == held.get(arm, [])
    if code == 0:
        v = np.array(lim["velocity"], dtype=float)
        assert v.shape == (n,) and np.all(np.isfinite(v)) and np.all(v > 0)
        assert np.all(_peak_speeds(out) <= v * (1 + 1e-6))
        assert metrics["optimized"]["max_velocity_ratio"] <= 1.0
    if "default" in metrics["limits_source"]["acceleration"]:
        assert "conservative defaults" in text
    # continuous joints stay continuous: no jump of a turn between dense samples
    with np.load(out / "trajectory.npz") as z:
        assert np.abs(np.diff(z["q_dense"], axis=0)).max() < 0.5
    assert main(["validate", "--plan-dir", str(out), "--out", str(tmp_path / "val")]) == 0
    assert json.loads((tmp_path / "val" / "validation.json").read_text())
    video = tmp_path / "v.mp4"
    render = ["render", "--plan-dir", str(out), "--out", str(video), "--size", "96x64"]
    assert main([*render, "--fps", "5"]) == 0
    assert video.stat().st_size > 1000
    xml = tmp_path / "exp" / "scene.xml"
    assert main(["export", "--plan-dir", str(out), "--mjcf", str(xml)]) == 0
    exported = mujoco.MjModel.from_xml_path(str(xml))  # meshes found from anywhere
    assert exported.nkey > 0 and exported.nmesh == _model(arm).nmesh


def test_the_user_arm_example_task_runs(tmp_path, capsys) -> None:
    """examples/tasks/your_arm.toml: a task with nothing but the arm's file plans and reports
    where its joint limits came from."""
    example = Path(__file__).resolve().parents[2] / "examples" / "tasks" / "your_arm.toml"
    text = example.read_text().replace(
        '"../../tests/mjcost/arms/ur_like6.xml"', json.dumps(str(ARMS / "ur_like6.xml"))
    )
    assert str(ARMS) in text  # the example points at the shipped test arm
    task = tmp_path / "your_arm.toml"
    assert text.rstrip().endswith("recordings = 1")  # [planner] is the last section
    task.write_text(text + "waypoints = 16\n")
    (tmp_path / "data").mkdir()
    rec = synth_recording(0.45, np.random.default_rng(3), action=107, n_frames=40)
    write_skeleton(tmp_path / "data" / "S001C001P001R001A107.skeleton", rec)
    out = tmp_path / "out"
    code = main(["run", str(task), "--out", str(out), "--no-render"])
    assert code in (0, 3)
    assert (
        "limits: the arm file gives no velocity/acceleration/jerk limits" in capsys.readouterr().out
    )
    report = json.loads(next(out.rglob("report.json")).read_text())
    (entry,) = report["recordings"]
    assert entry["optimized"]["limits_source"]["velocity"] == "default"
    assert (
        "Joint limits: position model, velocity default" in next(out.rglob("report.md")).read_text()
    )
    metrics = json.loads(next(out.rglob("metrics.json")).read_text())
    assert metrics["arm"]["ee_site"] == "attachment_site" and metrics["arm"]["model"].endswith(
        "ur_like6.xml"
    )


def test_streaming_moves_an_arm_with_motors_and_continuous_joints(recording_file, tmp_path):
    """The Gen3-type arm has torque motors (no position servos) and continuous joints: the
    streamed command moves it kinematically and its position limits may be infinite."""
    out = tmp_path / "stream"
    argv = ["stream", "--recording", str(recording_file), "--radius", "0.2"]
    argv += ["--robot", str(ARMS / "gen3_nosite.xml"), "--ee-site", "gripper_base"]
    assert main([*argv, "--out", str(out)]) in (0, 3)
    summary = json.loads((out / "stream.json").read_text())["summary"]
    assert summary["path_length_m"] > 0.1 and summary["max_penetration_m"] == 0.0


def test_a_continuous_joints_goal_is_taken_within_half_a_turn_of_the_start(
    recording_file, monkeypatch
) -> None:
    """An IK goal a whole turn away on a continuous joint is the same pose: the plan goes to
    the nearest equivalent angle instead of spinning the joint once around."""
    import dataclasses

    from mjcost.plan import stages

    world = Scenario(
        recording=str(recording_file),
        radii=(("default", 0.2),),
        arm_path=str(ARMS / "gen3_nosite.xml"),
        ee_site="gripper_base",
        n_waypoints=12,
    ).build()
    problem = world.problem()
    continuous = ~np.isfinite(problem.lower)
    assert continuous.tolist() == [True, False, True, False, True, False, False]
    original = stages.goal_from_target  # the goal stage's IK

    def wound_up(*args, **kwargs):
        goal = original(*args, **kwargs)
        return dataclasses.replace(goal, q=goal.q + 4 * np.pi * continuous)

    monkeypatch.setattr(stages, "goal_from_target", wound_up)
    outcome = problem.plan(retime_rounds=0, fallback_init=False)
    moved = outcome.optimized[-1] - outcome.optimized[0]
    assert np.all(np.abs(moved[continuous]) <= np.pi + 1e-9)
    assert np.all(np.isfinite(outcome.optimized))


def test_a_floating_base_is_mounted_fixed(tmp_path) -> None:
    """An arm file whose base has a free joint (and a keyframe over it) is mounted fixed: the
    free joint would let the arm fall in simulation."""
    from mjcost.sim.scene import ArmConfig, build_scene

    text = (ARMS / "ur_like6.xml").read_text()
    text = text.replace(
        '<body name="base" childclass="ur">',
        '<body name="base" childclass="ur"><freejoint name="float"/>',
    )
    text = text.replace(
        "</actuator>",
        '</actuator><keyframe><key name="start" qpos="0 0 0 1 0 0 0 0 -1 1 0 0 0"/></keyframe>',
    )
    path = tmp_path / "floating.xml"
    path.write_text(text)
    chain = infer_arm(load_arm_model(path))
    assert "float" not in chain.joints and len(chain.joints) == 6
    scene = build_scene(0.2, arm=ArmConfig(path, chain.ee_site, chain.joints))
    assert not np.any(scene.model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)
    assert scene.n_arm == 6


def test_task_file_robot_keys_for_a_user_arm(tmp_path) -> None:
    from mjcost.app.tasks import load_task
    from mjcost.errors import TaskFileError

    (tmp_path / "data").mkdir()
    arm = json.dumps(str(ARMS / "gen3_nosite.xml"))
    base = f'[task]\nname = "t"\nactions = [107]\ndata_dir = "data"\n[robot]\nmodel = {arm}\n'
    path = tmp_path / "t.toml"
    path.write_text(base + 'ee_site = "gripper_base"\nhome = [0, 0.2, 0, 1, 0, 1, 0]\n')
    task = load_task(path)  # no joints needed: they are inferred
    assert task.robot.joints == () and task.robot.home == (0, 0.2, 0, 1, 0, 1, 0)
    assert task.robot.mount == "auto"
    path.write_text(base + 'mount = "table"\n')
    with pytest.raises(TaskFileError, match="robot.mount must be one of auto, pedestal, floor"):
        load_task(path)
