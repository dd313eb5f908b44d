"""A small task end to end, the learning cache, and the demo in its reduced mode."""

from __future__ import annotations

import json

import numpy as np
import pytest

from irl.data.synth import write_synthetic_corpus
from mjcost.app.cli import main
from mjcost.app.tasks import load_task


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MJCOST_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_small_task_runs_end_to_end_and_reuses_the_learned_radius(
    tmp_path, cache, monkeypatch
) -> None:
    write_synthetic_corpus(tmp_path / "data", {56: 0.3}, n_demos=12, rng=np.random.default_rng(2))
    task_file = tmp_path / "scissors.toml"
    task_file.write_text(
        '[task]\nname = "hand over scissors"\nactions = [56]\ndata_dir = "data"\n'
        "[irl]\nbootstrap = 3\n[planner]\nrecordings = 1\nwaypoints = 32\n"
        "[render]\nsize = [160, 120]\nfps = 10\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(task_file), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert abs(report["radius_m"] - 0.3) <= 0.05 + 1e-9
    assert report["learned"] and not report["cached"]
    (rec,) = report["recordings"]
    assert rec["optimized"]["max_penetration_m"] <= 1e-3
    assert (out / rec["video"]).stat().st_size > 1000
    assert (out / rec["contact_sheet"]).exists() and (out / rec["plots"]["clearance"]).exists()
    assert set(rec["validation"]) == {"initial", "optimized", "executed"}
    assert rec["validation"]["executed"]["within_tolerance"]
    assert rec["optimized"]["status"] == "SUCCESS" and report["failed_plans"] == []
    md = (out / "report.md").read_text()
    assert "hand over scissors" in md and "0.30 m" in md and "video" in md
    assert "SUCCESS" in md and "color:red" not in md

    # Same inputs again: the radius comes from the cache, learning is not repeated.
    import irl.costmap.learn

    monkeypatch.setattr(
        irl.costmap.learn, "learn_radius", lambda *a, **k: pytest.fail("learned again")
    )
    from mjcost.app.runner import run_task

    again = run_task(load_task(task_file), tmp_path / "run2", recordings=0, log=lambda m: None)
    assert again.cached and again.radius_m == pytest.approx(report["radius_m"])


def test_a_plan_that_falls_short_is_exit_3_and_red_in_the_report(tmp_path, cache, capsys) -> None:
    write_synthetic_corpus(tmp_path / "data", {56: 0.3}, n_demos=2, rng=np.random.default_rng(4))
    task_file = tmp_path / "far.toml"
    task_file.write_text(
        '[task]\nname = "far"\nactions = [56]\ndata_dir = "data"\n[costmap]\nradius = 0.3\n'
        "[robot]\ngoal = {xyz = [100.0, 100.0, 100.0]}\n"
        "[planner]\nrecordings = 1\nwaypoints = 24\n[render]\nenabled = false\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(task_file), "--out", str(out)]) == 3
    assert "GOAL_UNREACHABLE" in capsys.readouterr().out
    report = json.loads((out / "report.json").read_text())
    (failed,) = report["failed_plans"]
    assert failed["status"] == "GOAL_UNREACHABLE" and "cm from the goal" in failed["reason"]
    md = (out / "report.md").read_text()
    assert 'color:red">**GOAL_UNREACHABLE**' in md


def test_demo_in_reduced_mode(tmp_path, cache, capsys) -> None:
    out = tmp_path / "demo"
    assert main(["demo", "--quick", "--no-render", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key, truth in (("A107", 0.5), ("A113", 0.2)):
        t = summary["tasks"][key]
        assert abs(t["learned_radius_m"] - truth) <= 0.05 + 1e-9
        assert (out / t["report"]).exists()
    assert (out / "tasks" / "wield_knife.toml").exists()  # the tasks ran as files
    assert (out / "gridworld" / "metrics.json").exists()
    printed = capsys.readouterr().out
    assert "| A107 wield knife | 0.50 m |" in printed
