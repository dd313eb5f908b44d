"""Learned radial profile vs CHOMP's ε potential: the same scenarios planned with each.

A synthetic corpus (``--demos`` recordings, kept distance ``--radius``) is learned once; its
radius sizes the costmap and its radial profile (:mod:`irl.costmap.profile`) is one contender, the
default ε potential (``[planner] clearance``) the other. Then ``--scenarios`` fresh synthetic
recordings of the same task are planned with both (the paper's scenario: home start, goal =
r's terminal hand, retargeted initial trajectory, same seeds). Reported per contender: success
(status SUCCESS: goal, costmap, obstacles and limits at the executed timing), max penetration, min clearance, plan time, mean squared jerk and
end-effector path length, medians over the scenarios, and the learned / ε ratios.

Run by hand: ``.venv/bin/python benchmarks/bench_profile.py [--scenarios 20] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from irl.costmap.corpus import learn_corpus
from irl.costmap.learn import LearnConfig
from irl.costmap.profile import task_profile
from irl.data.synth import synth_recording, write_synthetic_corpus
from mjcost.plan.chomp import ChompConfig
from mjcost.plan.scenario import Scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", type=int, default=20)
    ap.add_argument("--demos", type=int, default=30)
    ap.add_argument("--radius", type=float, default=0.35)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        write_synthetic_corpus(tmp, {107: args.radius}, n_demos=args.demos, rng=rng)
        t0 = time.perf_counter()
        learned = learn_corpus(
            tmp, config=LearnConfig(n_boot=0), rng=rng, cache_dir=False, progress=False
        ).tasks["A107"]
    profile = task_profile(learned)
    print(
        f"learned radius {learned.radius_m:.2f} m (true {args.radius:.2f} m) in "
        f"{time.perf_counter() - t0:.1f} s; profile knots d = {profile.distance_m.round(3).tolist()} "
        f"m, cost = {profile.cost.round(4).tolist()}, inner slope {profile.inner_slope:.2f}"
    )
    contenders = {
        "epsilon": ChompConfig(),
        "learned": ChompConfig(profiles=(("costmap", profile),)),
    }
    rows: dict[str, list[dict[str, float]]] = {k: [] for k in contenders}
    for i in range(args.scenarios):
        rec = synth_recording(args.radius, rng, action=107)
        scenario = Scenario(recording=f"<synthetic {i}>", radii=(("A107", learned.radius_m),))
        world = scenario.build(recording=rec)
        problem = world.problem()
        for name, config in contenders.items():
            t = time.perf_counter()
            out = problem.plan(config=config, rng=np.random.default_rng(i))
            wall = time.perf_counter() - t
            m = out.metrics["optimized"]
            rows[name].append(
                {
                    "success": float(bool(m.get("success"))),
                    "penetration_mm": 1000 * m["max_penetration_m"],
                    "clearance_m": m["min_clearance_m"],
                    "time_s": wall,
                    "jerk": m["mean_sq_jerk"],
                    "path_m": m["path_length_m"],
                }
            )
    keys = ("success", "penetration_mm", "clearance_m", "time_s", "jerk", "path_m")
    print(
        f"\n{args.scenarios} scenarios (same recordings and seeds for both): success rate, "
        "medians of the rest"
    )
    print(f"{'':16s} " + " ".join(f"{k:>14s}" for k in keys))
    stats = {}
    for name, rs in rows.items():
        stats[name] = {
            k: (np.mean([r[k] for r in rs]) if k == "success" else np.median([r[k] for r in rs]))
            for k in keys
        }
        print(f"{name:16s} " + " ".join(f"{stats[name][k]:14.4g}" for k in keys))
    ratio = {k: stats["learned"][k] / stats["epsilon"][k] if stats["epsilon"][k] else np.nan
             for k in keys}  # fmt: skip
    print(f"{'learned/epsilon':16s} " + " ".join(f"{ratio[k]:14.3g}" for k in keys))
    worse = stats["learned"]["success"] < stats["epsilon"]["success"] or (
        stats["learned"]["penetration_mm"] > stats["epsilon"]["penetration_mm"] + 1e-9
    )
    print(
        "verdict: learned is "
        + ("WORSE than epsilon (keep the default)" if worse else "no worse than epsilon")
    )


if __name__ == "__main__":
    main()
