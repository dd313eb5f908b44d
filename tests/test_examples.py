"""Every example script that is not covered by its own test runs headless (imitation-style)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_new_task_script_learns_and_plans(tmp_path) -> None:
    out = tmp_path / "scissors"
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "new_task.py"), "--out", str(out), "--quick"],
        capture_output=True,
        check=False,
        text=True,
        timeout=300,
        env={**os.environ, "MJCOST_CACHE_DIR": str(tmp_path / "cache")},
    )
    assert proc.returncode == 0, proc.stderr
    assert "learned radius 0.30 m" in proc.stdout
    assert (out / "report.md").exists() and (out / "hand_over_scissors.toml").exists()


def test_multi_part_example_plans_around_hand_and_head(tmp_path) -> None:
    out = tmp_path / "mp.png"
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / "multi_part.py"), "--out", str(out)]
        + ["--width", "160", "--height", "120"],
        capture_output=True,
        check=False,
        text=True,
        timeout=300,
        env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")},
    )
    assert proc.returncode == 0, proc.stderr
    lines = dict(line.split(": ", 1) for line in proc.stdout.splitlines() if ": min" in line)
    assert set(lines) == {"HandRight", "Head"}
    assert all(float(v.split()[2]) >= 0 for v in lines.values())
    assert "status SUCCESS" in proc.stdout and out.stat().st_size > 1000
