"""Scale: many recordings and bootstrap refits on one process, a process pool and Dask.

Run by hand: ``.venv/bin/python benchmarks/bench_scale.py`` (the issue's sizes: 40 recordings,
20 bootstrap refits, 2 workers; about 3-5 min on a quiet 2-core machine). Options:
``--recordings N --boot B --workers W --noop K``.

1. ``N`` synthetic recordings planned and validated (no video) by ``run_task`` end to end
   (executor start-up included; each executor opened as ``mjcost run`` opens it, with
   ``mjcost.app.batch.WORKER_MODULES`` preloaded): serially, with ``--jobs W`` (a process pool)
   and with ``--dask local:W``; results must be identical. Every contender starts from the same
   state: its own empty parse and SDF cache (a first run over a corpus: the contender that ran
   first would otherwise leave the others a warm cache), after one untimed recording in this
   process (imports, compiled kernels) that the forked workers inherit.
2. The bootstrap of one task (50 demonstrations): ``B`` warm-started refits, the function
   ``irl.costmap.learn.learn_radius`` runs for each resample, mapped over the serial executor and Dask.
3. Dask's overhead per task: ``K`` no-op tasks through the executor, per task.
4. From the measured per-recording cost and the Dask efficiency, the projected wall time of the
   25,000 NTU RGB+D 120 two-person clips on 1, 16 and 256 workers.

Targets on 2 cores (issue 15): Dask >= 1.7x serial and within 10 % of ``--jobs 2``; overhead
<= 5 ms per task.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from irl.costmap.learn import LearnConfig, learn_radius
from irl.costmap.learn import _refit as learn_refit
from irl.data.synth import write_synthetic_corpus
from irl.executors import fan_out, open_executor, task_seed

NTU120_TWO_PERSON_CLIPS = 25_000


def _noop(x: int) -> int:
    return x


def _refit(job: tuple) -> float:
    """One bootstrap refit: learn_radius's own (warm start from the full fit)."""
    _mdp, grid, config, theta, sample = job
    return learn_refit(grid, config, theta, sample)[0]


def _task_file(root: Path) -> Path:
    p = root / "scale.toml"
    p.write_text(
        '[task]\nname = "scale"\nactions = [56]\ndata_dir = "data"\n'
        "[costmap]\nradius = 0.3\n"
        '[planner]\nrecordings = "all"\n'
        "[render]\nenabled = false\n"
    )
    return p


def _results(report) -> list[str]:
    return [
        json.dumps(
            {
                k: v
                for k, v in r.optimized.items()
                if not (k.endswith("_time_s") or k.endswith("_seconds"))  # wall-clock only
            },
            sort_keys=True,
        )
        for r in report.recordings
    ]


def bench_recordings(root: Path, n: int, workers: int) -> dict[str, float]:
    from mjcost.app.batch import WORKER_MODULES
    from mjcost.app.runner import run_task
    from mjcost.app.tasks import load_task

    write_synthetic_corpus(root / "data", {56: 0.3}, n_demos=n, rng=np.random.default_rng(11))
    task = load_task(_task_file(root))
    # Imports and compiled kernels, for every contender (one recording, untimed, own cache).
    os.environ["MJCOST_CACHE_DIR"] = str(root / "cache-warm")
    run_task(task, root / "warm", recordings=1, log=lambda m: None)
    times, answers = {}, {}
    for label, jobs, dask in (
        ("serial", 1, None),
        (f"--jobs {workers}", workers, None),
        (f"--dask local:{workers}", 1, f"local:{workers}"),
    ):
        # the same cold caches for everyone (forked workers inherit the variable)
        os.environ["MJCOST_CACHE_DIR"] = str(root / f"cache-{label.replace(' ', '_')}")
        t0 = time.perf_counter()
        # as `mjcost run` opens it: the planner's modules preloaded on every worker
        with open_executor(jobs, dask, dashboard=False, preload=WORKER_MODULES) as ex:
            fan_out(ex, _noop, list(range(workers)))  # workers up (start-up shown separately)
            t_up = time.perf_counter() - t0
            report = run_task(task, root / label.replace(" ", "_"), executor=ex, log=lambda m: None)
        times[label] = time.perf_counter() - t0
        answers[label] = _results(report)
        assert not report.failed, report.failed
        print(
            f"  {label:16s} {times[label]:8.1f} s  ({times[label] / n * 1000:.0f} ms/recording; "
            f"start-up {t_up:.1f} s)"
        )
    same = all(a == answers["serial"] for a in answers.values())
    print(f"  same results on every executor: {same}")
    return times


def bench_bootstrap(root: Path, n_boot: int, workers: int) -> dict[str, float]:
    from irl.costmap.corpus import demonstrations
    from irl.data.corpus import load_corpus
    from irl.data.demos import feature_trajectory

    files = write_synthetic_corpus(
        root / "boot", {107: 0.5}, n_demos=50, rng=np.random.default_rng(12)
    )
    demos, _ = demonstrations(load_corpus(files, progress=False).recordings)
    feats = [feature_trajectory(d.r_hand, d.h_hand, d.goal) for d in demos]
    config = LearnConfig()
    full = learn_radius(feats, LearnConfig(n_boot=0), np.random.default_rng(0))
    seqs = [full.grid.sequence(np.asarray(f)) for f in feats]
    picks = [
        np.random.default_rng(task_seed(0, b)).integers(0, len(seqs), len(seqs))
        for b in range(n_boot)
    ]
    jobs = [(full.mdp, full.grid, config, full.fit.theta, [seqs[i] for i in p]) for p in picks]
    times, radii = {}, {}
    for label, dask in (("serial", None), (f"--dask local:{workers}", f"local:{workers}")):
        t0 = time.perf_counter()
        with open_executor(1, dask, dashboard=False) as ex:
            fan_out(ex, _noop, list(range(workers)))  # workers up (start-up shown separately)
            t_up = time.perf_counter() - t0
            radii[label] = [o.value for o in fan_out(ex, _refit, jobs)]
            t_run = time.perf_counter() - t0 - t_up
        times[label] = time.perf_counter() - t0
        print(
            f"  {label:16s} {times[label]:8.2f} s for {n_boot} refits (start-up {t_up:.1f} s, "
            f"refits {t_run:.2f} s)"
        )
    print(f"  same radii: {radii['serial'] == radii[f'--dask local:{workers}']}")
    return times


def bench_overhead(k: int, workers: int) -> float:
    with open_executor(1, f"local:{workers}", dashboard=False) as ex:
        fan_out(ex, _noop, list(range(workers * 4)))  # connections and imports warm
        t0 = time.perf_counter()
        outs = fan_out(ex, _noop, list(range(k)))
        dt = time.perf_counter() - t0
    assert [o.value for o in outs] == list(range(k))
    with open_executor() as ex:
        t0 = time.perf_counter()
        fan_out(ex, _noop, list(range(k)))
        serial = time.perf_counter() - t0
    per = (dt - serial) / k
    print(f"  {k} no-op tasks: Dask {dt * 1000:.0f} ms, serial {serial * 1000:.1f} ms")
    return per


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, default=40)
    ap.add_argument("--boot", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--noop", type=int, default=500)
    args = ap.parse_args(argv)
    print(f"bench_scale on {os.cpu_count()} cores; load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        os.environ.setdefault("MJCOST_CACHE_DIR", str(root / "cache"))
        w = args.workers
        print(f"1. {args.recordings} recordings planned and validated (no video), end to end")
        rec = bench_recordings(root, args.recordings, w)
        print(f"2. bootstrap of one task: {args.boot} refits")
        boot = bench_bootstrap(root, args.boot, w)
        print("3. Dask overhead per task")
        over = bench_overhead(args.noop, w)
    s, j, d = rec["serial"], rec[f"--jobs {w}"], rec[f"--dask local:{w}"]
    per_rec = s / args.recordings  # [s] one recording on one worker
    eff = s / (w * d)  # parallel efficiency of Dask on this machine
    print()
    print("| what | measured | target |")
    print("|---|---|---|")
    print(
        f"| Dask local:{w} vs serial ({args.recordings} recordings) | **{s / d:.2f}×** | ≥ 1.7× |"
    )
    print(f"| Dask local:{w} vs --jobs {w} | **{d / j:.2f}×** the time | ≤ 1.10× |")
    bs, bd = boot["serial"], boot[f"--dask local:{w}"]
    print(f"| bootstrap ({args.boot} refits) Dask vs serial | **{bs / bd:.2f}×** | – |")
    print(f"| Dask overhead per task | **{over * 1000:.2f} ms** | ≤ 5 ms |")
    print()
    print(
        f"Projected wall time for {NTU120_TWO_PERSON_CLIPS:,} clips at {per_rec:.2f} s/recording "
        f"and the measured efficiency {eff:.2f} (plus {over * 1000:.2f} ms/task scheduling):"
    )
    for workers in (1, 16, 256):
        e = 1.0 if workers == 1 else eff
        wall = NTU120_TWO_PERSON_CLIPS * (per_rec / (workers * e) + over)
        print(f"  {workers:4d} workers: {wall / 3600:8.2f} h")
    return 0


if __name__ == "__main__":
    sys.exit(main())
