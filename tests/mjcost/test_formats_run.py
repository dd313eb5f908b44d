"""Task files with [data] format = "c3d" / "bvh" learn, plan and render like the NTU one."""

from __future__ import annotations

import json

import numpy as np
import pytest

from irl.data.synth import write_synthetic_corpus
from mjcost.app.cli import main
from mjcost.plan.scenario import Scenario


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MJCOST_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.mark.parametrize("fmt", ["c3d", "bvh"])
def test_task_file_in_each_format_learns_plans_and_renders(tmp_path, cache, fmt) -> None:
    write_synthetic_corpus(
        tmp_path / "data", {56: 0.3}, n_demos=8, rng=np.random.default_rng(2), format=fmt
    )
    task_file = tmp_path / "t.toml"
    task_file.write_text(
        f'[task]\nname = "hand over"\ndata_dir = "data"\n[data]\nformat = "{fmt}"\n'
        "[irl]\nbootstrap = 0\n[planner]\nrecordings = 1\nwaypoints = 32\n"
        "[render]\nsize = [160, 120]\nfps = 10\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(task_file), "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    assert report["n_demos"] == 8 and report["skipped"] == []
    assert abs(report["radius_m"] - 0.3) <= 0.05 + 1e-9
    (rec,) = report["recordings"]
    assert rec["recording"].endswith(".c3d" if fmt == "c3d" else "_p1.bvh")
    assert rec["optimized"]["max_penetration_m"] <= 1e-3
    assert (out / rec["video"]).stat().st_size > 1000
    # The plan directory rebuilds the same world (format, mapping, BVH partner) on its own.
    scenario = Scenario.load(out / rec["plan_dir"] / "scenario.json")
    assert scenario.data["format"] == fmt
    assert (scenario.partner is not None) == (fmt == "bvh")
    world = scenario.build()
    assert world.recording.fps == 120.0 and world.recording.n_bodies == 2


@pytest.mark.parametrize("fmt", ["c3d", "bvh"])
def test_synth_then_learn_without_a_task_file(tmp_path, cache, fmt, capsys) -> None:
    data = tmp_path / "data"
    assert main(["synth", str(data), "--action", "113=0.2", "--demos", "6", "--format", fmt]) == 0
    assert len(list(data.glob(f"*.{fmt}"))) == (6 if fmt == "c3d" else 12)
    radii = tmp_path / "radii.json"
    assert main(["learn", str(data), "--bootstrap", "0", "--out", str(radii), "--quiet"]) == 0
    doc = json.loads(radii.read_text())
    assert doc["skipped"] == [] and doc["tasks"]["A113"]["n_demos"] == 6
    assert abs(doc["tasks"]["A113"]["radius_m"] - 0.2) <= 0.05 + 1e-9
    # A wrong end-effector name is a one-line error listing the markers/joints that exist.
    code = main(["learn", str(data), "--strict", "--end-effector", "NOSE", "--out", str(radii)])
    assert code == 2
    err = capsys.readouterr().err
    assert "NOSE" in err and ("RFIN" in err if fmt == "c3d" else "RightHandMiddle1" in err)


def test_a_240_hz_recording_goes_onto_the_planner_grid_without_invented_samples() -> None:
    from irl.data.demos import two_person_demo
    from irl.data.recording import Recording
    from irl.data.synth import synth_recording
    from irl.data.synth_formats import upsample_joints
    from mjcost.sim.replay import HumanReplay, Placement, Sample

    src = synth_recording(0.3, np.random.default_rng(4), p_untracked=0, p_dropped=0, p_spurious=0)
    xyz, ok = upsample_joints(src, 240.0)
    gap = slice(100, 160)  # 0.25 s without h's right hand
    demo = two_person_demo(src)
    ok[gap, demo.human_body, 11] = False
    rec = Recording.from_arrays(xyz, 240.0, valid=ok)
    placement = Placement.default(rec, demo.human_body, demo.robot_body)
    replay = HumanReplay(rec, demo.human_body, demo.robot_body, placement)
    times = replay.time_grid(64)
    track = replay.track(demo.human_body, "HandRight", times)
    inside = (times > 99 / 240) & (times < 160 / 240)  # between the valid neighbours
    assert inside.any() and np.all(track.status[inside] == Sample.GAP)
    assert np.all(track.status[~inside & (times > 0)] == Sample.OBSERVED)
