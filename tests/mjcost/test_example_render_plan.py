"""examples/render_plan.py runs headless and writes the video, contact sheet and plots."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np

_EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "render_plan.py"


def test_render_plan_writes_video_sheet_and_validation(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("render_plan", _EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "rp"
    args = ["--out", str(out), "--size", "160x120", "--fps", "5", "--frames", "45",
            "--waypoints", "12"]  # fmt: skip
    assert module.main(args) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "trajectory.npz",
        "validation",
        "video.mp4",
        "video_contact_sheet.png",
    ]
    with np.load(out / "trajectory.npz") as z:
        assert z["q"].shape == z["q_init"].shape == (12, 7)
    report = json.loads((out / "validation" / "validation.json").read_text())
    assert set(report["trajectories"]) == {"initial", "optimized"}
    sheet = iio.imread(out / "video_contact_sheet.png")
    assert sheet.shape[1] > 3 * 2 * 160 and sheet.std() > 15
