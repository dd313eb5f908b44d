"""``mjcost run`` over many recordings: Dask equals serial, a killed run resumes, faults listed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from irl.data.synth import write_synthetic_corpus
from mjcost.app.batch import DONE_MARKER, recording_jobs, run_recordings
from mjcost.app.runner import run_task
from mjcost.app.tasks import load_task

N_REC = 2


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("corpus")
    write_synthetic_corpus(d / "data", {56: 0.3}, n_demos=N_REC, rng=np.random.default_rng(5))
    (d / "t.toml").write_text(
        '[task]\nname = "hand over"\nactions = [56]\ndata_dir = "data"\n'
        "[costmap]\nradius = 0.3\n"
        '[planner]\nrecordings = "all"\nwaypoints = 16\nmax_iter = 60\n'
        "[render]\nenabled = false\n"
    )
    return d / "t.toml"


def _results(out: Path) -> dict[str, tuple]:
    """What a run computed, per recording (not how long it took)."""
    rep = json.loads((out / "report.json").read_text())
    res = {}
    for r in rep["recordings"]:
        # Wall-clock durations differ between runs; everything computed must not.
        m = {
            k: v
            for k, v in r["optimized"].items()
            if not (k.endswith("_time_s") or k.endswith("_seconds"))
        }
        q = np.load(out / r["plan_dir"] / "trajectory.npz")["q"]
        res[Path(r["recording"]).name] = (json.dumps(m, sort_keys=True), q.tobytes())
    return res


@pytest.fixture(scope="module")
def serial_run(corpus, tmp_path_factory, dask_cache) -> Path:
    out = tmp_path_factory.mktemp("serial") / "run"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MJCOST_CACHE_DIR", str(dask_cache))
        report = run_task(load_task(corpus), out, log=lambda m: None)
    assert len(report.recordings) == N_REC and not report.failed and report.reused == 0
    return out


def test_dask_gives_the_serial_results_and_aggregates(
    corpus, serial_run, dask_executor, dask_cache, tmp_path, monkeypatch
) -> None:
    monkeypatch.setenv("MJCOST_CACHE_DIR", str(dask_cache))
    workers = dask_executor._client.run(os.getpid)  # {address: pid}
    out = tmp_path / "dask"
    killed: list[int] = []

    def kill_one_worker() -> None:  # mid-run: as soon as the first recording is complete
        t_end = time.monotonic() + 120
        while time.monotonic() < t_end and not list(out.glob(f"plans/*/{DONE_MARKER}")):
            time.sleep(0.05)
        pid = next(iter(workers.values()))
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    killer = threading.Thread(target=kill_one_worker, daemon=True)
    killer.start()
    report = run_task(load_task(corpus), out, executor=dask_executor, log=lambda m: None)
    killer.join(timeout=5)
    assert killed, "no worker was killed"
    assert not report.failed and len(report.recordings) == N_REC
    assert _results(out) == _results(serial_run)
    agg = json.loads((out / "report.json").read_text())["aggregate"]
    assert agg["recordings"] == N_REC and agg["failed"] == 0
    assert (
        agg["plan_time_s"]["n"] == N_REC
        and agg["min_clearance_m"]["min"] <= agg["min_clearance_m"]["max"]
    )
    assert (out / "summary.png").stat().st_size > 1000
    assert "recordings succeeded" in (out / "report.md").read_text()


def test_a_killed_run_resumes_without_redoing_complete_recordings(
    corpus, serial_run, tmp_path, dask_cache
) -> None:
    out = tmp_path / "killed"
    env = {**os.environ, "MJCOST_CACHE_DIR": str(dask_cache)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "mjcost", "run", str(corpus), "--out", str(out)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        t_end = time.monotonic() + 300
        while time.monotonic() < t_end and not list(out.glob(f"plans/*/{DONE_MARKER}")):
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.02)
    finally:
        proc.kill()
        proc.wait()
    done = sorted(out.glob(f"plans/*/{DONE_MARKER}"))
    assert 1 <= len(done) < N_REC and not (out / "report.json").exists()
    stamps = {p: p.stat().st_mtime_ns for p in done}
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MJCOST_CACHE_DIR", str(dask_cache))
        report = run_task(load_task(corpus), out, log=lambda m: None)
    assert report.reused == len(done) and not report.failed
    assert {p: p.stat().st_mtime_ns for p in done} == stamps  # not redone
    assert _results(out) == _results(serial_run)


def test_a_recording_a_worker_cannot_read_is_listed_with_why(
    corpus, dask_executor, tmp_path
) -> None:
    task = load_task(corpus)
    missing = tmp_path / "elsewhere" / "S001C001P001R001A056.skeleton"
    jobs = recording_jobs(task, [missing], "A056", 0.3, tmp_path / "out", False)
    reports, failures, reused = run_recordings(dask_executor, jobs, log=lambda m: None)
    assert reports == [] and reused == 0
    (f,) = failures
    assert f.recording == missing
    assert f"cannot use recording {missing}" in f.reason
    assert "cannot read the file" in f.reason and "storage every worker" in f.reason
