"""``mjcost gridworld --out DIR``: the paper's grid-world check (Fig. 1) with metrics."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

__all__ = ["register", "run", "write_gridworld"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``gridworld`` subcommand."""
    from irl.costmap.gridworld import GridWorldConfig

    d = GridWorldConfig()
    p = sub.add_parser(
        "gridworld",
        help="plant a reward on the (phi0, phi1) grid, learn it back with ME-IRL, write figures",
        description=(
            "Sample demonstrations from a planted reward that rewards reaching the goal and "
            "penalises coming closer than RADIUS to the human, learn the reward back with "
            "maximum-entropy IRL, extract the radius, and write metrics.json plus the paper's "
            "Fig. 1 panels."
        ),
    )
    p.add_argument("--out", type=Path, default=Path("gridworld_out"), help="output directory")
    p.add_argument("--radius", type=float, default=d.radius, help="planted radius [m]")
    p.add_argument("--z", type=float, default=d.z, help="discretization [m]")
    p.add_argument("--demos", type=int, default=d.n_demos, help="number of demonstrations")
    p.add_argument(
        "--threshold", type=float, default=d.threshold, help="radius threshold [reward/m]"
    )
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.set_defaults(run=run)


def write_gridworld(out: Path, result) -> dict[str, Path]:
    """Write metrics.json and the four panels of Fig. 1 (plus the training curve) to ``out``."""
    import numpy as np

    from irl.costmap.plots import save_feature_map, save_training_curves
    from irl.io import atomic_write_json

    out.mkdir(parents=True, exist_ok=True)
    g = result.grid
    files = {
        "metrics": out / "metrics.json",
        "ground_truth": out / "ground_truth_reward.png",
        "density": out / "trajectory_density.png",
        "learned": out / "learned_reward.png",
        "gradient": out / "reward_gradient_phi1.png",
        "training": out / "training_curve.png",
    }
    save_feature_map(
        files["ground_truth"],
        result.reward_true,
        g,
        title="(a) ground-truth reward",
        label="reward",
        true_radius=result.config.radius,
    )
    density = np.where(result.fit.problem.empirical > 0, result.fit.problem.empirical, np.nan)
    save_feature_map(
        files["density"],
        np.log10(density),
        g,
        title="(c) trajectory density",
        label="log10 visits per demonstration",
        cmap="magma",
    )
    save_feature_map(
        files["learned"],
        result.fit.reward,
        g,
        title="(d) learned reward",
        label="reward",
        radius=result.radius.radius_m,
        true_radius=result.config.radius,
    )
    grad = np.where(result.radius.rows[:, None], result.radius.gradient, np.nan)
    save_feature_map(
        files["gradient"],
        grad,
        g,
        title="∂R̂/∂φ1 (visited rows)",
        label="reward per metre",
        cmap="coolwarm",
        symmetric=True,
        radius=result.radius.radius_m,
    )
    save_training_curves(files["training"], {"grid world": result.fit.optimization.log})
    metrics = dict(result.metrics)
    metrics["config"] = dataclasses.asdict(result.config)
    metrics["files"] = {k: v.name for k, v in files.items() if k != "metrics"}
    atomic_write_json(files["metrics"], metrics)
    return files


def run(args: argparse.Namespace) -> int:
    """Run the experiment and print its headline numbers."""
    import numpy as np

    from irl.costmap.gridworld import GridWorldConfig, run_gridworld

    config = GridWorldConfig(
        radius=args.radius, z=args.z, n_demos=args.demos, threshold=args.threshold
    )
    result = run_gridworld(config, np.random.default_rng(args.seed))
    files = write_gridworld(args.out, result)
    m = result.metrics
    print(
        f"grid world: reward correlation {m['reward_correlation']:.3f}, radius "
        f"{m['recovered_radius_m']:.3f} m (planted {m['true_radius_m']:.3f} m, z = {m['z_m']:.3f} m), "
        f"{m['iterations']} iterations in {m['seconds']:.2f} s ({m['status']})"
    )
    print(f"wrote {files['metrics']} and {len(files) - 1} figures to {args.out}/")
    return 0
