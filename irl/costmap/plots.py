"""Figures of the paper: reward maps on the (phi0, phi1) grid, visitation density, ∂R̂/∂phi1
with the radius marked, and training curves. Matplotlib with the Agg backend; files are written
atomically.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402

from irl.io import atomic_path  # noqa: E402
from irl.model.grid import FeatureGrid  # noqa: E402
from irl.status import IterLog  # noqa: E402

__all__ = [
    "plot_feature_map",
    "save_feature_map",
    "save_profile_figure",
    "save_training_curves",
    "save_task_figures",
]


def plot_feature_map(
    ax: plt.Axes,
    values: npt.ArrayLike,
    grid: FeatureGrid,
    *,
    title: str,
    cmap: str = "viridis",
    label: str = "",
    radius: float | None = None,
    true_radius: float | None = None,
    symmetric: bool = False,
) -> None:
    """Draw a (n0, n1) map with phi1 (distance to the human) across and phi0 (to the goal) up."""
    V = np.asarray(values, dtype=float).reshape(grid.shape)
    z0, z1 = grid.z
    extent = (
        grid.lower[1] - z1 / 2,
        grid.upper[1] + z1 / 2,
        grid.lower[0] - z0 / 2,
        grid.upper[0] + z0 / 2,
    )
    kw: dict[str, float] = {}
    if symmetric:
        lim = np.nanmax(np.abs(V)) if np.any(np.isfinite(V)) else 1.0
        kw = {"vmin": float(-lim), "vmax": float(lim)}
    im = ax.imshow(V, origin="lower", extent=extent, aspect="auto", cmap=cmap, **kw)  # type: ignore[arg-type]
    ax.figure.colorbar(im, ax=ax, label=label)
    if radius is not None:
        ax.axvline(radius, color="red", lw=1.5, ls="--", label=f"learned radius {radius:.2f} m")
    if true_radius is not None:
        ax.axvline(true_radius, color="white", lw=1.0, ls=":", label=f"true {true_radius:.2f} m")
    if radius is not None or true_radius is not None:
        ax.legend(loc="upper left", fontsize=7)
    ax.set_xlabel("φ1: distance to the human's hand [m]")
    ax.set_ylabel("φ0: distance to the goal [m]")
    ax.set_title(title, fontsize=10)


def save_feature_map(
    path: str | os.PathLike[str], values: npt.ArrayLike, grid: FeatureGrid, **kw
) -> None:
    """Write one :func:`plot_feature_map` panel to a PNG file."""
    fig, ax = plt.subplots(figsize=(5.2, 4.2), dpi=110)
    plot_feature_map(ax, values, grid, **kw)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)


def save_training_curves(
    path: str | os.PathLike[str],
    logs: Mapping[str, Sequence[IterLog]],
    *,
    title: str = "Training curve",
) -> None:
    """Write NLL per iteration for one or more runs (the paper's Fig. 3) to a PNG file."""
    fig, ax = plt.subplots(figsize=(5.2, 3.6), dpi=110)
    for name, log in logs.items():
        if len(log):
            ax.plot([e.iteration for e in log], [e.objective for e in log], label=name)
    ax.set_xlabel("iteration")
    ax.set_ylabel("negative log-likelihood per demonstration")
    ax.set_title(title, fontsize=10)
    if logs:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)


def save_task_figures(out_dir: str | os.PathLike[str], key: str, name: str, task) -> dict[str, str]:
    """The paper's Fig. 4 panels for one learned task: density, reward, ∂R̂/∂φ1, training curve.

    Args:
        out_dir: Directory for the PNGs (``<key>_density.png`` ...).
        key: Task key, e.g. ``"A107"``.
        name: Task name for the titles.
        task: An :class:`irl.costmap.learn.TaskRadius`.

    Returns:
        Figure kind -> file name.
    """
    from pathlib import Path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    g = task.grid
    emp = task.fit.problem.empirical
    r = task.radius_m
    lo, hi = task.ci_m
    ci = "" if not np.isfinite(lo) else f" [{lo:.2f}, {hi:.2f}]"
    files = {
        "density": f"{key}_density.png",
        "reward": f"{key}_reward.png",
        "gradient": f"{key}_gradient.png",
        "training": f"{key}_training.png",
        "profile": f"{key}_profile.png",
    }
    density = np.where(emp > 0, emp, np.nan)
    save_feature_map(
        out / files["density"],
        np.log10(density),
        g,
        cmap="magma",
        title=f"{key} {name}: trajectory density",
        label="log10 visits per demo",
    )
    save_feature_map(
        out / files["reward"],
        task.fit.reward,
        g,
        radius=r,
        title=f"{key}: learned reward (radius {r:.2f} m{ci})",
        label="reward",
    )
    grad = np.where(task.estimate.rows[:, None], task.estimate.gradient, np.nan)
    save_feature_map(
        out / files["gradient"],
        grad,
        g,
        cmap="coolwarm",
        symmetric=True,
        radius=r,
        title=f"{key}: ∂R̂/∂φ1 (threshold {task.config.threshold:g}/m)",
        label="reward per metre",
    )
    save_training_curves(
        out / files["training"],
        {key: task.fit.optimization.log},
        title=f"{key} {name}: training curve",
    )
    save_profile_figure(out / files["profile"], key, task)
    return files


def save_profile_figure(path: str | os.PathLike[str], key: str, task) -> None:
    """∂R̂/∂φ1 along φ1 in the visited rows beside the learned radial profile.

    Args:
        path: Output PNG.
        key: Task key for the titles.
        task: An :class:`irl.costmap.learn.TaskRadius`.
    """
    from irl.costmap.profile import task_profile

    profile = task_profile(task)
    phi1 = task.grid.centers(1)
    grad = task.estimate.gradient[task.estimate.rows, 1:]  # (rows, n1 - 1) [reward / m]
    phi1 = phi1[1:]  # column 0 has no backward difference
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4), constrained_layout=True)
    a.plot(phi1, grad.mean(axis=0), color="tab:blue", label="mean over visited rows")
    a.fill_between(phi1, grad.min(axis=0), grad.max(axis=0), alpha=0.2)
    a.axhline(task.config.threshold, color="k", ls=":", lw=1, label="threshold")
    a.axvline(task.radius_m, color="tab:red", lw=1, label=f"radius {task.radius_m:.2f} m")
    a.set(xlabel="φ1 [m]", ylabel="∂R̂/∂φ1 [reward / m]", title=f"{key}: ∂R̂/∂φ1")
    a.legend(fontsize=7)
    d = np.linspace(profile.distance_m[0] - 0.1, profile.distance_m[-1] + 0.1, 200)
    b.plot(d, profile(d)[0], color="tab:green", label="learned profile")
    b.plot(profile.distance_m, profile.cost, "o", color="tab:green", ms=4)
    b.plot(d, np.maximum(-d, 0.0), color="0.5", ls="--", label="penetration depth (slope 1)")
    b.axvline(0.0, color="tab:red", lw=1)
    b.set(xlabel="signed distance to the boundary d [m]", ylabel="cost [m-equivalent]",
          title=f"{key}: radial cost profile")  # fmt: skip
    b.legend(fontsize=7)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
