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
