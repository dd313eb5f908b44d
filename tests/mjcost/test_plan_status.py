"""Statuses that mean success only when it is one, and bad input that fails cleanly."""

from __future__ import annotations

import json

import numpy as np
import pytest

from irl.data.ntu import write_skeleton
from irl.data.recording import Recording
from irl.data.synth import reach_recording, synth_recording
from mjcost.app.cli import main
from mjcost.plan.planner import PlanningProblem
from mjcost.plan.scenario import DEFAULT_BASE_HEIGHT_OFFSET
from mjcost.sim.body import PersonBody
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene

_SHOULDER_R, _HAND_R, _HAND_L = 8, 11, 7


def _problem(rec: Recording, radius: float, n: int = 32, body: str = "obstacle") -> PlanningProblem:
    placement = Placement.default(rec, 0, 1, base_height_offset=DEFAULT_BASE_HEIGHT_OFFSET)
    replay = HumanReplay(rec, 0, 1, placement)
    scene = build_scene(radius, placement=placement)
    return PlanningProblem(scene, replay, replay.time_grid(n), body=PersonBody(body))


def hug_recording(n_frames: int = 60) -> Recording:
    """A hug: h (body 0) steps in and closes both hands around r's right shoulder and upper
    back, where the arm stands in r's place; r (body 1) reaches past h as before."""
    rec = reach_recording(n_frames=n_frames, distance=0.55, reach=0.45, human_body=0)
    xyz = rec.xyz.copy()
    ramp = np.clip(np.linspace(-0.5, 1.5, n_frames), 0, 1)[:, None]  # hands close mid-clip
    shoulder = xyz[:, 1, _SHOULDER_R]
    down = np.array([0.0, -0.12, 0.0])  # camera y is up: on the upper arm, below the shoulder
    for j, side in ((_HAND_R, 0.05), (_HAND_L, -0.05)):
        target = shoulder + down + np.array([side, 0.0, 0.0])
        xyz[:, 0, j] = (1 - ramp) * xyz[:, 0, j] + ramp * target
    return Recording(xyz, rec.tracking, rec.present, rec.body_ids, rec.fps)


def test_a_hug_around_where_the_arm_stands_is_infeasible_with_the_reason() -> None:
    # the person's arms close around where the arm's base stands: infeasible for the body
    body = _problem(hug_recording(), radius=0.3).plan(init="line")
    assert body.verdict.status.name == "INFEASIBLE", body.verdict.reason
    assert "the person stands where the arm stands" in body.verdict.reason
    # and, with the body ignored (the paper's setting), for the costmap alone
    p = _problem(hug_recording(), radius=0.3, body="ignore")
    out = p.plan(init="line")
    assert out.verdict.status.name == "INFEASIBLE", out.verdict.reason
    assert "costmap" in out.verdict.reason and not out.success
    m = out.metrics["optimized"]
    assert m["status"] == "INFEASIBLE" and m["success"] is False
    # never worse than the start without saying so
    assert (
        m["max_penetration_m"] <= out.metrics["initial"]["max_penetration_m"] or m["kept_initial"]
    )


def test_a_short_clip_is_slowed_to_the_limits_and_still_succeeds() -> None:
    rec = reach_recording(n_frames=12, reach=0.6)  # 0.4 s of reaching
    p = _problem(rec, radius=0.2, n=64)
    goal = p.scene.home_q + np.array([1.2, 0.3, 0.0, 0.4, 0.0, 0.0, 0.0])
    out = p.plan(init="line", goal_q=goal)
    m = out.metrics["optimized"]
    naive = np.max(np.abs(np.diff(out.optimized, axis=0)) / p.dt / p.limits.velocity)
    assert naive > 1.0  # on the recording's clock the arm would be too fast
    assert m["stretch"] > 1.5
    assert m["max_velocity_ratio"] <= 1.0 and m["max_acceleration_ratio"] <= 1.0
    assert m["max_jerk_ratio"] <= 1.0
    assert out.success, out.verdict.reason


def test_an_unreachable_goal_is_a_failure_not_a_success() -> None:
    p = _problem(reach_recording(n_frames=40), radius=0.2)
    out = p.plan(goal_xyz=[100.0, 100.0, 100.0], init="line")
    assert out.verdict.status.name == "GOAL_UNREACHABLE"
    assert out.metrics["optimized"]["checks"]["goal_error_m"] > 100


def test_tight_limits_from_the_caller_are_the_ones_judged() -> None:
    rec = reach_recording(n_frames=40)
    p = _problem(rec, radius=0.2)
    slow = PlanningProblem(p.scene, p.replay, p.times, limits=p.limits.override(velocity=0.2))
    fast_out, slow_out = p.plan(init="line"), slow.plan(init="line")
    assert slow_out.metrics["optimized"]["stretch"] > fast_out.metrics["optimized"]["stretch"]
    assert slow_out.metrics["optimized"]["max_joint_velocity_rad_s"] <= 0.2 + 1e-9


@pytest.fixture(scope="module")
def rec_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "S001C001P001R001A107.skeleton"
    write_skeleton(path, synth_recording(0.45, np.random.default_rng(3), action=107))
    return path


def _no_nonfinite(path) -> None:
    json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in {path}"))


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--radius", "50"], "argument --radius: 50.0 is out of range"),
        (["--radius", "nan"], "argument --radius: must be a finite number"),
        (["--radius", "0.5", "--goal-xyz", "1", "inf", "0"], "--goal-xyz: must be a finite"),
        (["--radius", "0.5", "--start", "9", "0", "0", "-1.5", "0", "1.5", "0"], "--start[0]"),
        (["--radius", "0.5", "--velocity-limit", "0"], "--velocity-limit"),
        (["--radius", "0.5", "--goal-tolerance", "0"], "--goal-tolerance"),
    ],
)
def test_bad_command_line_input_is_one_line_exit_2_and_writes_nothing(
    rec_file, tmp_path, capsys, extra, message
) -> None:
    out = tmp_path / "plan"
    try:
        code = main(["plan", "--recording", str(rec_file), "--out", str(out), *extra])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert message in err[-1] and "Traceback" not in "\n".join(err)
    assert not out.exists()


def test_a_recording_shorter_than_3_frames_is_exit_2(tmp_path, capsys) -> None:
    rec = reach_recording(n_frames=2)
    path = tmp_path / "S001C001P001R001A107.skeleton"
    write_skeleton(path, rec)
    assert (
        main(["plan", "--recording", str(path), "--radius", "0.3", "--out", str(tmp_path / "o")])
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "needs at least 3" in err


def test_an_unreachable_goal_writes_its_outputs_and_exits_3(rec_file, tmp_path, capsys) -> None:
    out = tmp_path / "plan"
    code = main(
        [
            "plan",
            "--recording",
            str(rec_file),
            "--radius",
            "0.3",
            "--goal-xyz",
            "100",
            "100",
            "100",
            "--out",
            str(out),
        ]
    )
    assert code == 3
    assert "GOAL_UNREACHABLE" in capsys.readouterr().out
    metrics = out / "metrics.json"
    _no_nonfinite(metrics)
    m = json.loads(metrics.read_text())
    assert m["success"] is False and m["optimized"]["status"] == "GOAL_UNREACHABLE"
    with np.load(out / "trajectory.npz") as z:
        assert z["q_dense"].shape[0] == z["t_dense"].shape[0] and np.all(np.isfinite(z["q_dense"]))


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("smoothness_weight = 0", "planner.smoothness_weight: 0.0 is out of range"),
        ("costmap_weight = -1.0", "planner.costmap_weight: -1.0 is out of range"),
        ("clearance = nan", "planner.clearance must be a finite number"),
        ("goal_tolerance = inf", "planner.goal_tolerance must be a finite number"),
    ],
)
def test_bad_task_file_values_name_the_key(tmp_path, capsys, line, message) -> None:
    task = tmp_path / "t.toml"
    rec = tmp_path / "r.skeleton"
    write_skeleton(rec, reach_recording(n_frames=10))
    task.write_text(f'[task]\nname = "x"\nrecordings = ["r.skeleton"]\n[planner]\n{line}\n')
    assert main(["run", str(task), "--check"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_non_finite_robot_values_in_a_task_file_are_refused(tmp_path, capsys) -> None:
    task = tmp_path / "t.toml"
    rec = tmp_path / "r.skeleton"
    write_skeleton(rec, reach_recording(n_frames=10))
    for body in ("start = [0, 0, 0, -1.5, 0, inf, 0]", "velocity_limit = -2.0"):
        task.write_text(f'[task]\nname = "x"\nrecordings = ["r.skeleton"]\n[robot]\n{body}\n')
        assert main(["run", str(task), "--check"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "robot." in err
