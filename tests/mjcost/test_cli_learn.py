"""``mjcost learn`` on a small synthetic corpus writes radii.json and the figures."""

from __future__ import annotations

import json

import numpy as np

from irl.data.synth import write_synthetic_corpus
from mjcost.app.cli import main


def test_learn_command_writes_radii_and_plots(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setenv("MJCOST_CACHE_DIR", str(tmp_path / "cache"))
    data = tmp_path / "data"
    write_synthetic_corpus(data, {107: 0.5, 113: 0.2}, n_demos=20, rng=np.random.default_rng(3))
    (data / "S001C001P001R001A107.skeleton").write_text("garbage")
    out = tmp_path / "radii.json"
    rc = main(
        [
            "learn",
            str(data),
            "--action",
            "107",
            "--action",
            "A113",
            "--out",
            str(out),
            "--plots",
            str(tmp_path / "plots"),
            "--bootstrap",
            "4",
            "--quiet",
        ]
    )
    assert rc == 0
    doc = json.loads(out.read_text())
    assert abs(doc["tasks"]["A107"]["radius_m"] - 0.5) <= 0.05 + 1e-9
    assert abs(doc["tasks"]["A113"]["radius_m"] - 0.2) <= 0.05 + 1e-9
    assert [s["file"].endswith("S001C001P001R001A107.skeleton") for s in doc["skipped"]] == [True]
    assert len(list((tmp_path / "plots").glob("A107_*.png"))) == 5  # with the radial profile
    printed = capsys.readouterr().out
    assert "A107" in printed and "skipped 1 file" in printed


def test_learn_command_names_a_bad_directory(tmp_path, capsys) -> None:
    assert main(["learn", str(tmp_path / "nope")]) == 2
    assert "is not a directory" in capsys.readouterr().err
