"""Accuracy, interval coverage and speed of radius learning on corpora with the properties of
real Kinect capture, beside two naive estimators on the same demonstrations.

For every variant (clean, spread, closer-few, jitter spurious, teleport spurious, tilt, all
combined) and seed, a task radius R is drawn uniformly from [0.15, 0.5] m (off the grid), a
corpus of ``--demos`` synthetic recordings is generated in memory (``irl.data.synth``), each becomes
a demonstration (``irl.data.demos``: actor selection, roles) and the radius is learned with the
default configuration (robust psi, bootstrap interval over ``--boot`` resamples on ``--jobs``
processes). Contenders on the same demonstrations:

* ``me-irl``: ``irl.costmap.learn.learn_radius`` (the reported radius: boundary cell from the reward,
  placed inside it by the inliers' closest approaches, see ``irl.costmap.radius``);
* ``me-irl centre``: the same fit's boundary cell centre (the answer before issue 10's fix);
* ``me-irl edge``: the same fit's boundary between the cells (lower edge of the first high cell);
* ``naive min``: the smallest per-demonstration closest approach, rounded to the grid;
* ``naive p10``: the 10th percentile of the per-demonstration closest approaches.

Per variant (and per corpus size of ``--sizes``) it prints bias, RMSE and worst error [m],
coverage of the reported 95 % interval (``cover``, ``me-irl`` only: the bootstrap interval
widened by z/2, as ``learn_radius`` reports it since issue 23; ``raw``: the bootstrap interval
before widening; below ``MIN_CI_DEMOS`` demonstrations there is no interval), seconds
per task (end to end: learning with the interval) and of the point estimate (the full fit). Targets (issue 10): worst <= 0.05 m, |bias| <= 0.0125 m,
coverage >= 90 %, <= 10 s per task, point estimate <= 2 s.

Run by hand::

    .venv/bin/python benchmarks/bench_learn_accuracy.py              # 20 seeds x 7 variants
    .venv/bin/python benchmarks/bench_learn_accuracy.py --quick      # 4 seeds, 30 resamples
    .venv/bin/python benchmarks/bench_learn_accuracy.py --sizes 5 10 40 --variants all  # issue 23
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from irl.costmap.learn import LearnConfig, learn_radius
from irl.data.demos import feature_trajectory, two_person_demo
from irl.data.synth import SynthOptions, synth_recording
from irl.errors import MjcostError

_M = SynthOptions.messy()
VARIANTS: dict[str, SynthOptions] = {
    "clean": SynthOptions(),
    "spread": SynthOptions(spread_m=_M.spread_m),
    "closer-few": SynthOptions(p_closer=_M.p_closer),
    "jitter spurious": SynthOptions(p_jitter_spurious=_M.p_jitter_spurious),
    "teleport spurious": SynthOptions(p_teleport_spurious=_M.p_teleport_spurious),
    "tilt": SynthOptions(tilt_deg=_M.tilt_deg),
    "all": _M,
}


def corpus_features(radius: float, opts: SynthOptions, n: int, rng: np.random.Generator):
    """Feature trajectories of ``n`` recordings (rejected ones left out) and the rejections."""
    feats, rejected = [], 0
    for _ in range(n):
        rec = synth_recording(opts.kept_distance(radius, rng), rng, action=58, options=opts)
        try:
            d = two_person_demo(rec)
        except MjcostError:
            rejected += 1
            continue
        feats.append(feature_trajectory(d.r_hand, d.h_hand, d.goal))
    return feats, rejected


def run(args: argparse.Namespace) -> None:
    config = LearnConfig(n_boot=args.boot)
    z = config.z
    names = list(VARIANTS) if not args.variants else args.variants
    pool = ProcessPoolExecutor(max_workers=args.jobs) if args.jobs > 1 else None
    header = (
        f"{'variant':18s} {'estimator':13s} {'bias':>8s} {'RMSE':>7s} {'worst':>7s} "
        f"{'cover':>6s} {'raw':>6s} {'s/task':>7s} {'s/point':>7s}"
    )
    sizes = args.sizes or [args.demos]
    print(
        f"{args.seeds} seeds x {len(names)} variants, {sizes} demos, {args.boot} resamples, "
        f"{args.jobs} jobs, z = {z} m; radii U(0.15, 0.5) m"
    )
    print(header)
    print("-" * len(header))
    try:
        for name, n_demos in [(v, k) for v in names for k in sizes]:
            opts = VARIANTS[name]
            label = name if len(sizes) == 1 else f"{name} n={n_demos}"
            err: dict[str, list[float]] = {"me-irl": [], "me-irl centre": [], "me-irl edge": [],
                                           "naive min": [], "naive p10": []}  # fmt: skip
            covered, raw, secs, point, failed, rejected = [], [], [], [], 0, 0
            for seed in range(args.seeds):
                rng = np.random.default_rng([seed, 10])
                radius = float(rng.uniform(0.15, 0.5))
                feats, rej = corpus_features(radius, opts, n_demos, rng)
                rejected += rej
                closest = np.array([f[:, 1].min() for f in feats])
                err["naive min"].append(float(np.round(closest.min() / z) * z) - radius)
                err["naive p10"].append(float(np.quantile(closest, 0.1)) - radius)
                t0 = time.perf_counter()
                try:
                    res = learn_radius(
                        feats, config, np.random.default_rng(seed), jobs=args.jobs, executor=pool
                    )
                except MjcostError as exc:
                    failed += 1
                    print(f"  {name} seed {seed}: no radius ({exc})")
                    continue
                secs.append(time.perf_counter() - t0)
                point.append(res.fit.seconds)
                err["me-irl"].append(res.radius_m - radius)
                err["me-irl centre"].append(res.estimate.centre_m - radius)
                err["me-irl edge"].append(res.estimate.boundary_m - radius)
                lo, hi = res.ci_m  # reported: the bootstrap interval widened by z/2
                if np.isfinite(lo):
                    covered.append(bool(lo <= radius <= hi))
                    blo, bhi = res.ci_bootstrap_m
                    raw.append(bool(blo <= radius <= bhi))
            for est, e in err.items():
                a = np.asarray(e)
                cover = (
                    f"{100 * np.mean(covered):5.0f}% {100 * np.mean(raw):5.0f}%"
                    if est == "me-irl" and covered
                    else ("no interval" if est == "me-irl" else "")
                )
                timing = (
                    f"{np.mean(secs):7.2f} {np.mean(point):7.2f}"
                    if est == "me-irl" and secs
                    else ""
                )
                print(
                    f"{label:18s} {est:13s} {a.mean():+8.4f} {np.sqrt(np.mean(a**2)):7.4f} "
                    f"{np.abs(a).max():7.4f} {cover:>13s} {timing}"
                )
            if failed or rejected:
                print(
                    f"{label:18s} ({failed} tasks without a radius, {rejected} recordings rejected)"
                )
    finally:
        if pool is not None:
            pool.shutdown()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=20, help="corpora per variant (default 20)")
    p.add_argument("--demos", type=int, default=40, help="recordings per corpus (default 40)")
    p.add_argument(
        "--boot", type=int, default=LearnConfig.n_boot, help="bootstrap resamples per task"
    )
    p.add_argument(
        "--sizes", type=int, nargs="*", help="corpus sizes to run each variant at (e.g. 5 10 40)"
    )
    p.add_argument("--jobs", type=int, default=2, help="bootstrap processes (default 2)")
    p.add_argument("--variants", nargs="*", choices=list(VARIANTS), help="default: all")
    p.add_argument("--quick", action="store_true", help="4 seeds and 30 resamples")
    args = p.parse_args()
    if args.quick:
        args.seeds, args.boot = 4, 30
    run(args)


if __name__ == "__main__":
    main()
