"""The learned radial profile reaches CHOMP: task files, radii.json and `mjcost plan --profile`."""

from __future__ import annotations

import json

import pytest

from irl.costmap.profile import RadialProfile
from mjcost.app.cli import main
from mjcost.app.recording import _chomp_config
from mjcost.app.tasks import CostmapSection, Task, TaskSection
from mjcost.errors import InvalidParameterError
from mjcost.plan.files import read_plan_dir

_KNOTS = {"distance_m": [-0.1, -0.05, 0.0, 0.02], "cost": [0.12, 0.05, 0.01, 0.0]}


def test_task_profile_learned_puts_the_knots_into_chomp(tmp_path) -> None:
    task = Task(
        task=TaskSection(name="t", actions=(107,), data_dir=str(tmp_path)),
        costmap=CostmapSection(profile="learned"),
    )
    config = _chomp_config(task, {"radius_m": 0.4, "profile": _KNOTS})
    ((name, profile),) = config.profiles
    assert name == "costmap" and isinstance(profile, RadialProfile) and profile.band == 0.02
    assert (
        _chomp_config(
            Task(task=TaskSection(name="t", actions=(107,), data_dir=str(tmp_path))), {}
        ).profiles
        == ()
    )
    with pytest.raises(InvalidParameterError, match="needs a learned radius"):
        _chomp_config(task, None)


def test_plan_profile_learned_reads_radii_json(synth_a107_file, tmp_path, capsys) -> None:
    radii = tmp_path / "radii.json"
    entry = {"radius_m": 0.45, "profile": _KNOTS}
    radii.write_text(json.dumps({"version": 1, "tasks": {"A107": entry}}))
    out = tmp_path / "plan"
    argv = ["plan", "--recording", str(synth_a107_file), "--radii", str(radii), "--waypoints", "32"]
    assert main([*argv, "--profile", "learned", "--out", str(out)]) == 0
    assert read_plan_dir(out).metrics["optimized"]["max_penetration_m"] <= 1e-3
    assert main([*argv, "--profile", "cubic", "--out", str(out)]) == 2
    assert "valid choices: epsilon, learned" in capsys.readouterr().err
    radii.write_text(json.dumps({"version": 1, "tasks": {"A107": {"radius_m": 0.45}}}))
    assert main([*argv, "--profile", "learned", "--out", str(out)]) == 2
    assert "no learned profile" in capsys.readouterr().err
