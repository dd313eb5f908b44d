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
