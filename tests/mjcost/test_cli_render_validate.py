"""``mjcost validate`` and ``mjcost render`` from a plan directory and from a trajectory file."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

from irl.data.ntu import write_skeleton
from irl.data.synth import reach_recording
from mjcost.app.cli import main


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("cli")
    recording = root / "S001C001P001R001A058.skeleton"
    write_skeleton(recording, reach_recording(n_frames=45))
    out = root / "plan"
    assert main(["plan", "--recording", str(recording), "--radius", "0.6",
                 "--waypoints", "12", "--out", str(out)]) == 0  # fmt: skip
    return out


def test_validate_a_plan_directory(plan_dir: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "val"
    assert main(["validate", "--plan-dir", str(plan_dir), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "initial" in printed and "optimized" in printed and "cylinder" in printed
    report = json.loads((out / "validation.json").read_text())
    planned = json.loads((plan_dir / "metrics.json").read_text())
    for label in ("initial", "optimized"):
        entry = report["trajectories"][label]
        # the validation agrees with what `mjcost plan` reported for the same trajectory
        assert entry["summary"]["waypoint_min_clearance_m"] == pytest.approx(
            planned[label]["min_clearance_m"], abs=1e-9
        )
        assert entry["agreement"]["abs_difference_m"] <= 1e-12
    assert sorted(p.name for p in out.iterdir()) == [
        "clearance.png",
        "contact_force.png",
        "query_cost.png",
        "validation.json",
    ]


def test_render_side_by_side_from_a_plan_directory(plan_dir: Path, tmp_path: Path) -> None:
    video = tmp_path / "clip.mp4"
    args = ["render", "--plan-dir", str(plan_dir), "--out", str(video), "--side-by-side",
            "--size", "160x120", "--fps", "8", "--camera", "side"]  # fmt: skip
    assert main(args) == 0
    gen = imageio_ffmpeg.read_frames(str(video))
    meta = next(gen)
    n = sum(1 for _ in gen)
    with np.load(plan_dir / "trajectory.npz") as z:
        duration = float(z["t"][-1] - z["t"][0])
    assert meta["size"] == (320, 120) and meta["fps"] == pytest.approx(8)
    assert n == round(duration * 8)
    sheet = iio.imread(tmp_path / "clip_contact_sheet.png")
    assert sheet.shape[1] > 3 * 320 and sheet.std() > 15


def test_render_a_trajectory_file(plan_dir: Path, tmp_path: Path, capsys) -> None:
    with np.load(plan_dir / "trajectory.npz") as z:
        t, q = z["t"], z["q"]
    traj = tmp_path / "traj.npz"
    np.savez(traj, t=t, q=q)
    recording = plan_dir.parent / "S001C001P001R001A058.skeleton"
    base = ["render", "--trajectory", str(traj), "--recording", str(recording), "--radius", "0.6",
            "--size", "160x120", "--fps", "5", "--sheet-frames", "0"]  # fmt: skip
    assert main([*base, "--out", str(tmp_path / "one.mp4")]) == 0
    assert "trajectory: 0 of" in capsys.readouterr().out
    assert (tmp_path / "one.mp4").stat().st_size > 1000
    assert not (tmp_path / "one_contact_sheet.png").exists()
    # errors name what is missing
    assert main([*base, "--out", str(tmp_path / "two.mp4"), "--side-by-side"]) == 2
    assert "--side-by-side needs the initial trajectory" in capsys.readouterr().err
    assert main(["render", "--trajectory", str(traj), "--out", str(tmp_path / "x.mp4")]) == 2
    assert "--trajectory needs --recording FILE and --radius R" in capsys.readouterr().err
    wrong = ["render", "--plan-dir", str(plan_dir), "--radius", "0.3"]
    assert main([*wrong, "--out", str(tmp_path / "y.mp4")]) == 2
    assert "--radius belong to --trajectory" in capsys.readouterr().err
