"""``mjcost plan`` on a synthetic recording: the paper's scenario end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest

from irl.data.ntu import write_skeleton
from irl.data.synth import synth_recording
from mjcost.app.cli import main
from mjcost.plan.files import read_plan_dir


@pytest.fixture(scope="module")
def recording_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "S001C001P001R001A107.skeleton"
    write_skeleton(path, synth_recording(0.45, np.random.default_rng(11), action=107))
    return path


def test_plan_clears_the_costmap_and_smooths_the_retargeted_motion(
    recording_file, tmp_path, capsys
):
    out = tmp_path / "plan"
    assert (
        main(["plan", "--recording", str(recording_file), "--radius", "0.5", "--out", str(out)])
        == 0
    )
    files = read_plan_dir(out)
    m0, m1 = files.metrics["initial"], files.metrics["optimized"]
    assert m0["max_penetration_m"] > 0.01  # the demonstrator came closer than 0.5 m
    assert m1["max_penetration_m"] <= 1e-3
    assert m1["mean_sq_jerk"] <= m0["mean_sq_jerk"]
    assert m1["static_collision_free"] and m1["joint_limit_violation_rad"] == 0.0
    assert files.optimized.shape == (64, 7) and files.times.shape == (64,)
    assert np.array_equal(files.optimized[[0, -1]], files.initial[[0, -1]])
    for key in ("status", "plan_time_s", "iterations", "min_clearance_m", "path_length_m"):
        assert key in m0 and key in m1
    assert files.scenario.radius == 0.5
    assert "status" in capsys.readouterr().out


def test_plan_reads_a_radius_from_radii_json(recording_file, tmp_path) -> None:
    radii = tmp_path / "radii.json"
    radii.write_text(json.dumps({"version": 1, "tasks": {"A107": {"radius_m": 0.3}}}))
    out = tmp_path / "plan"
    assert (
        main(
            [
                "plan",
                "--recording",
                str(recording_file),
                "--radii",
                str(radii),
                "--action",
                "107",
                "--init",
                "line",
                "--waypoints",
                "24",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    files = read_plan_dir(out)
    assert files.scenario.radius == 0.3 and files.scenario.active_task == "A107"
    assert files.metrics["optimized"]["max_penetration_m"] <= 1e-3


def test_plan_errors_name_the_problem(recording_file, tmp_path, capsys) -> None:
    radii = tmp_path / "radii.json"
    radii.write_text(json.dumps({"version": 1, "tasks": {"A107": {"radius_m": 0.3}}}))
    assert (
        main(["plan", "--recording", str(recording_file), "--radii", str(radii), "--action", "113"])
        == 2
    )
    assert "valid choices: A107" in capsys.readouterr().err
    assert main(["plan", "--recording", str(tmp_path / "missing.skeleton"), "--radius", "0.5"]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert (
        main(["plan", "--recording", str(recording_file), "--radius", "0.5", "--start", "0", "0"])
        == 2
    )
    assert "--start must be 7 finite joint values" in capsys.readouterr().err
