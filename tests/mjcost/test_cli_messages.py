"""Every line ``mjcost plan`` prints about the goal, the costmap and the status agrees with
metrics.json (issue 23: a "the plan cannot be clear" line printed before SUCCESS)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from mjcost.app.cli import main
from mjcost.app.commands.plan import goal_line
from mjcost.plan.planner import GoalInfo


def _check_lines(out: str, metrics: dict) -> None:
    goal, m0, m1 = metrics["goal"], metrics["initial"], metrics["optimized"]
    lines = out.splitlines()
    assert ("the plan cannot be clear" in out) == bool(goal["goal_still_in_costmap"]), out
    assert ("moved it" in out) == bool(goal["goal_projected"]), out
    if "inside the costmap" in out or "inside the" in out.split("\n", maxsplit=1)[0]:
        assert goal["goal_in_costmap"], out
    if goal["goal_in_costmap"]:
        assert lines[0].startswith("goal: "), out
    status = [ln for ln in lines if ln.startswith("status ")]
    assert len(status) == 1 and status[0].split()[1] == m1["status"], out
    assert ("the plan falls short" in out) == (not metrics["success"]), out
    if goal["goal_still_in_costmap"]:
        assert m1["status"] != "SUCCESS" and not metrics["success"]
    for name, m in (("initial", m0), ("optimized", m1)):
        row = next(ln for ln in lines if ln.startswith(name))
        pen_mm = float(re.split(r"\s+", row)[1])
        assert pen_mm == pytest.approx(m["max_penetration_m"] * 1000, abs=0.06), row


@pytest.mark.parametrize("radius", ["0.40", "0.55"])
@pytest.mark.parametrize("policy", ["keep", "project"])
def test_plan_lines_agree_with_metrics(synth_a107_file, tmp_path, capsys, radius, policy) -> None:
    out_dir = tmp_path / "plan"
    argv = ["plan", "--recording", str(synth_a107_file), "--radius", radius]
    argv += ["--goal-policy", policy, "--waypoints", "24", "--out", str(out_dir)]
    code = main(argv)
    out = capsys.readouterr().out
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert code == (0 if metrics["success"] else 3)
    _check_lines(out, metrics)


@pytest.mark.parametrize(
    ("in_costmap", "projected", "still"),
    [(True, False, False), (True, False, True), (True, True, False), (False, False, False)],
)
def test_goal_line_says_what_the_goal_info_says(in_costmap, projected, still) -> None:
    """The case seen on a real recording: the requested goal's first IK branch was inside the
    costmap, the goal IK found a clear one (goal_still_in_costmap false), the plan succeeded."""
    goal = GoalInfo(
        q=np.zeros(7), target_m=np.zeros(3), requested_m=np.zeros(3), in_costmap=in_costmap,
        projected=projected, shift_m=0.05 if projected else 0.0, ik_error_m=0.0,
        still_in_costmap=still,
    )  # fmt: skip
    line = goal_line(goal, 0.3)
    summary = goal.summary()
    assert (line is not None) == summary["goal_in_costmap"]
    if line is not None:
        assert ("cannot be clear" in line) == summary["goal_still_in_costmap"]
        assert ("moved it 5.0 cm" in line) == summary["goal_projected"]
