"""``mjcost learn`` on messy recordings (issue 23): the table agrees with radii.json about
intervals, identified parts and cameras."""

from __future__ import annotations

import json

import numpy as np

from irl.data.synth import write_synthetic_corpus
from mjcost.app.cli import main


def test_learn_table_marks_missing_intervals_unidentified_parts_and_cameras(
    tmp_path, capsys
) -> None:
    data = tmp_path / "data"
    write_synthetic_corpus(data, {58: 0.15}, n_demos=8, rng=np.random.default_rng(7))
    write_synthetic_corpus(data, {50: 0.3}, n_demos=1, rng=np.random.default_rng(8))
    radii = tmp_path / "radii.json"
    argv = ["learn", str(data), "--parts", "hand_right,head", "--bootstrap", "8", "--quiet"]
    assert main([*argv, "--no-cache", "--out", str(radii)]) == 0
    out = capsys.readouterr().out
    doc = json.loads(radii.read_text())
    one = doc["tasks"]["A050"]
    assert one["ci95_m"] is None and "1 demonstration" in one["ci95_reason"]
    a050 = next(ln for ln in out.splitlines() if ln.startswith("A050"))
    assert "n/a (1 demonstration)" in a050
    eight = doc["tasks"]["A058"]
    lo, hi = eight["ci95_m"]
    blo, bhi = eight["ci95_bootstrap_m"]
    assert lo <= blo and hi >= bhi and eight["ci95_widened_by_m"] == 0.025
    assert f"[{lo:.2f}, {hi:.2f}]" in next(ln for ln in out.splitlines() if ln.startswith("A058"))
    for key in ("A050", "A058"):
        head = doc["tasks"][key]["parts"]["Head"]
        assert head["identified"] is False and head["costmap"] is False
        assert doc["tasks"][key]["parts"]["HandRight"]["costmap"] is True
    assert out.count("not identified: no costmap") == 2
    # one line per camera, as in radii.json
    for cam, c in doc["cameras"].items():
        line = next(ln for ln in out.splitlines() if ln.startswith(cam))
        assert f"{c['tilt_deg']}°" in line and c["method"] in line
    # --parts-all: every part is a costmap, still marked
    assert main([*argv, "--parts-all", "--out", str(radii)]) == 0
    out = capsys.readouterr().out
    doc = json.loads(radii.read_text())
    assert doc["tasks"]["A058"]["parts"]["Head"]["costmap"] is True
    assert "not identified" in out and "no costmap" not in out


def test_handshakes_with_a_head_part_plan_without_a_blocking_head_sphere(tmp_path, capsys) -> None:
    """Issue 23: ``--parts hand_right,head`` on handshakes learned a head sphere that covered
    the arm's start (3 of 3 plans INFEASIBLE). The head is not identified, so it is no costmap;
    ``--parts-all`` (the old behaviour) is the baseline that shows the failure."""
    from mjcost.plan.files import read_plan_dir

    data = tmp_path / "data"
    files = sorted(
        write_synthetic_corpus(data, {58: 0.15}, n_demos=12, rng=np.random.default_rng(7))
    )
    learn = ["learn", str(data), "--parts", "hand_right,head", "--bootstrap", "0", "--quiet"]
    statuses = {}
    for name, extra in (("identified", []), ("all", ["--parts-all"])):
        radii = tmp_path / f"radii_{name}.json"
        assert main([*learn, *extra, "--no-cache", "--out", str(radii)]) == 0
        statuses[name] = []
        for i, rec in enumerate(files[:2]):
            out = tmp_path / f"plan_{name}{i}"
            main(["plan", "--recording", str(rec), "--radii", str(radii), "--out", str(out)])
            m = read_plan_dir(out).metrics["optimized"]
            statuses[name].append((m["status"], m["status_message"]))
    capsys.readouterr()
    assert all(s == "SUCCESS" for s, _ in statuses["identified"]), statuses
    assert any("start configuration" in why for _, why in statuses["all"]), statuses


def test_plan_with_radii_levels_the_recording_by_its_cameras_up_direction(tmp_path, capsys) -> None:
    """Issue 23: one tilt per camera reaches the plan. ``mjcost learn`` levels every recording
    of a camera together and writes the camera's up direction to radii.json; ``mjcost plan
    --radii`` replays a recording of that camera with that direction (printed, kept in
    scenario.json), not with its own per-recording estimate; without --radii it levels itself."""
    from irl.data.level import level_rotation
    from irl.data.synth import SynthOptions
    from mjcost.plan.scenario import Scenario

    data = tmp_path / "data"
    opts = SynthOptions(camera_pitch_deg=(17.0, 3.0), foot_glitch=0.05, lean_deg=8.0)
    files = sorted(
        write_synthetic_corpus(
            data, {58: 0.15}, n_demos=6, rng=np.random.default_rng(3), options=opts, cameras=1
        )
    )
    radii = tmp_path / "radii.json"
    learn = ["learn", str(data), "--bootstrap", "0", "--quiet", "--no-cache"]
    assert main([*learn, "--out", str(radii)]) == 0
    doc = json.loads(radii.read_text())
    assert doc["camera_rule"] == "ntu" and len(doc["cameras"]) == 1
    ((key, cam),) = doc["cameras"].items()
    capsys.readouterr()
    plan = ["plan", "--recording", str(files[0]), "--waypoints", "16"]
    assert main([*plan, "--radii", str(radii), "--out", str(tmp_path / "p1")]) in (0, 3)
    assert f"level: camera {key}'s up direction from {radii}" in capsys.readouterr().out
    s1 = Scenario.load(tmp_path / "p1" / "scenario.json")
    assert s1.camera_up is not None and np.allclose(s1.camera_up, cam["up"], atol=1e-6)
    level = np.asarray(s1.build().replay.placement.level).reshape(3, 3)
    assert np.allclose(level, level_rotation(cam["up"]), atol=1e-9)
    # without radii.json: the recording's own estimate, which differs from its camera's
    assert main([*plan, "--radius", "0.15", "--out", str(tmp_path / "p2")]) in (0, 3)
    s2 = Scenario.load(tmp_path / "p2" / "scenario.json")
    assert s2.camera_up is None
    own = np.asarray(s2.build().replay.placement.level).reshape(3, 3)
    assert not np.allclose(own, level, atol=1e-6)
