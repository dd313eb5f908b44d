"""``mjcost gridworld`` writes its metrics and the Fig. 1 panels."""

from __future__ import annotations

import json

import matplotlib.image as mpimg
import numpy as np
import pytest

from mjcost.app.cli import main


def test_gridworld_command_writes_metrics_and_figures(tmp_path, capsys) -> None:
    out = tmp_path / "gw"
    assert main(["gridworld", "--out", str(out), "--demos", "800", "--seed", "1"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    for key in (
        "reward_correlation",
        "true_radius_m",
        "recovered_radius_m",
        "iterations",
        "seconds",
    ):
        assert key in metrics
    assert abs(metrics["recovered_radius_m"] - 0.5) <= 0.05 + 1e-9
    for name in metrics["files"].values():
        img = mpimg.imread(out / name)
        assert img.shape[0] > 200 and img.shape[1] > 200
        assert np.std(img[..., :3]) > 0.05  # a picture, not a blank canvas
    assert "radius 0.500 m" in capsys.readouterr().out


def test_bad_argument_is_reported_with_exit_code_2(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as exc:  # the option's range (mjcost.app.ranges)
        main(["gridworld", "--out", str(tmp_path), "--z", "-1"])
    assert exc.value.code == 2
    assert "argument --z: -1.0 is out of range" in capsys.readouterr().err
