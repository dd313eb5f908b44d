"""Resume never trusts a damaged output (issue 24): a completed recording whose trajectory.npz
is deleted or truncated, or whose metrics.json is deleted, is redone; a killed job's temporary
files are removed."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from irl.data.synth import write_synthetic_corpus
from irl.io import _owner
from mjcost.app.batch import DONE_MARKER
from mjcost.app.runner import run_task
from mjcost.app.tasks import load_task


@pytest.fixture(scope="module")
def task_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("resume")
    write_synthetic_corpus(d / "data", {56: 0.3}, n_demos=1, rng=np.random.default_rng(7))
    f = d / "t.toml"
    f.write_text(
        '[task]\nname = "r"\nactions = [56]\ndata_dir = "data"\n[costmap]\nradius = 0.3\n'
        "[planner]\nrecordings = 1\nwaypoints = 12\nmax_iter = 30\n[render]\nenabled = false\n"
    )
    return f


def test_resume_redoes_a_recording_whose_outputs_are_damaged(
    task_file, tmp_path, monkeypatch
) -> None:
    monkeypatch.setenv("MJCOST_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "run"
    task = load_task(task_file)
    first = run_task(task, out, log=lambda m: None)
    (rec,) = first.recordings
    plan = rec.plan_dir
    marker = json.loads((plan / DONE_MARKER).read_text())
    assert {"trajectory.npz", "metrics.json"} <= set(marker["outputs"])
    q = np.load(plan / "trajectory.npz")["q"]
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    host = _owner().rsplit("-", 1)[0]

    assert run_task(task, out, log=lambda m: None).reused == 1  # intact: reused

    damages = {  # a deleted file takes the same path as a truncated one (unreadable)
        "npz truncated": lambda: (plan / "trajectory.npz").write_bytes(
            (plan / "trajectory.npz").read_bytes()[:300]
        ),
        "metrics deleted": (plan / "metrics.json").unlink,
    }
    for what, damage in damages.items():
        damage()
        stale = plan / f".clearance.~{host}-{dead.pid}~.abc123.png"  # a killed writer's
        stale.write_bytes(b"")
        live = plan / f".clearance.~{host}-{os.getpid()}~.def456.png"  # a concurrent run's
        live.write_bytes(b"")
        again = run_task(task, out, log=lambda m: None)
        assert again.reused == 0 and not again.failed, what
        assert np.array_equal(np.load(plan / "trajectory.npz")["q"], q), what
        assert json.loads((plan / "metrics.json").read_text()), what
        assert not stale.exists() and live.exists(), what
        live.unlink()
