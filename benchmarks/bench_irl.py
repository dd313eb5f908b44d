"""Speed of one ME-IRL gradient (backward soft-VI + forward visitation) on a 50x50 grid.

Setup of ../shared/reference/maxent-irl.md §3: S = 2500 cells, 9 neighbour actions clipped at the
walls, horizon 100, start in one corner: S*A*H = 2.25 M (s, a, t). Contenders, timed in the same
run with the same repeat policy (``--repeat`` rounds; in each round every contender runs once,
in turn, so load from other processes hits them alike; best and median over the rounds):

* mjcost's scaled recursion (:mod:`irl.model.passes`), numpy path and numba kernel;
* a plain sparse numpy ME-IRL (:mod:`irl.model.plain`): the same successor table, one
  ``scipy.special.logsumexp`` per step, the policy stored, a ``np.bincount`` forward pass: the
  way a careful user would write it; and the same with a hand-written max-shifted log-sum-exp
  (scipy's has a large per-call overhead), the stronger of the two baselines;
* a dense-transition reference of the same recursion (:mod:`irl.model.dense`, the approach of
  imitation 1.0.1, ~12 s there);
* the time numpy needs just to evaluate S*A*H exponentials (a floor for any log-space method).

All gradients (expected visitation summed over time) are checked against mjcost's before timing.
Ratios use the best-of-rounds times.

Run by hand: ``.venv/bin/python benchmarks/bench_irl.py [--repeat N] [--skip-dense]``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from irl.model.dense import dense_soft_value_iteration, dense_state_visitation, dense_transitions
from irl.model.grid import FeatureGrid
from irl.model.mdp import grid_mdp
from irl.model.passes import soft_value_iteration, state_visitation
from irl.model.plain import (
    max_shifted_logsumexp,
    plain_soft_value_iteration,
    plain_state_visitation,
)


def _rounds(fns: dict[str, Callable[[], object]], repeat: int) -> dict[str, np.ndarray]:
    """(repeat,) wall times [s] of every contender, interleaved round by round."""
    times = {name: np.empty(repeat) for name in fns}
    for i in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[name][i] = time.perf_counter() - t0
    return times


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="rounds, the same for every contender")
    ap.add_argument("--skip-dense", action="store_true", help="skip the ~5 s/round dense reference")
    args = ap.parse_args()

    grid = FeatureGrid.from_bounds([0, 0], [49, 49], 1.0)
    mdp = grid_mdp(grid)
    S, A, H = grid.n_states, mdp.n_actions, 100
    rng = np.random.default_rng(0)
    reward = rng.normal(size=S)
    p0 = np.zeros(S)
    p0[0] = 1.0

    def gradient(backend: str) -> np.ndarray:
        back = soft_value_iteration(mdp, reward, H, backend=backend)
        return state_visitation(mdp, back, p0, backend=backend).sum(axis=0)

    def plain_gradient(lse=None) -> np.ndarray:
        _, pi = plain_soft_value_iteration(mdp.nxt, mdp.terminal, reward, H, lse=lse)
        return plain_state_visitation(mdp.nxt, mdp.terminal, pi, p0).sum(axis=0)

    x = rng.random(S * A * H)
    fns: dict[str, Callable[[], object]] = {
        "numba": lambda: gradient("auto"),
        "numpy": lambda: gradient("numpy"),
        "plain": plain_gradient,
        "plain_hand": lambda: plain_gradient(max_shifted_logsumexp),
        "exp": lambda: np.exp(x),
    }
    D = gradient("numpy")
    errors = {  # also compiles (or loads) the numba kernels outside the timing
        "numba": gradient("auto"),
        "plain": plain_gradient(),
        "plain_hand": plain_gradient(max_shifted_logsumexp),
    }
    T = None
    if not args.skip_dense:
        T = dense_transitions(mdp)

        def dense_gradient() -> np.ndarray:
            _, pi = dense_soft_value_iteration(T, mdp.terminal, reward, H)
            return dense_state_visitation(T, mdp.terminal, pi, p0).sum(axis=0)

        fns["dense"] = dense_gradient
        errors["dense"] = dense_gradient()
    err = {k: float(np.abs(v - D).max()) for k, v in errors.items()}
    for name, e in err.items():  # the same gradient, or the timing means nothing
        assert e <= 1e-9 * max(1.0, float(np.abs(D).max())), f"{name} gradient differs by {e:.1e}"

    t = _rounds(fns, args.repeat)
    best = {k: float(v.min()) for k, v in t.items()}
    med = {k: float(np.median(v)) for k, v in t.items()}
    labels = {
        "numba": "mjcost gradient, numba kernel",
        "numpy": "mjcost gradient, numpy path",
        "plain": "plain sparse numpy (scipy lse)",
        "plain_hand": "plain sparse numpy (hand lse)",
        "dense": "dense-transition reference",
        "exp": "numpy: S*A*H exponentials",
    }
    print(
        f"grid 50x50, A={A}, H={H}: S*A*H = {S * A * H / 1e6:.2f} M (s,a,t); {args.repeat} rounds each"
    )
    print(f"  {'contender':32s} {'best':>10s} {'median':>10s}   max |D - D_mjcost|")
    for name in ("numba", "numpy", "plain", "plain_hand", "dense", "exp"):
        if name in t:
            e = f"{err[name]:.1e}" if name in err else ("-" if name != "numpy" else "0 (reference)")
            print(
                f"  {labels[name]:32s} {best[name] * 1e3:8.2f} ms {med[name] * 1e3:8.2f} ms   {e}"
            )
    if T is not None:
        print(f"  (dense T = {T.nbytes / 1e6:.0f} MB)")
    print("ratios (best of rounds):")
    for p in ("plain", "plain_hand"):
        for ours in ("numba", "numpy"):
            print(f"  {p + ' / ' + ours:31s}: {best[p] / best[ours]:8.1f}x")
    print(
        f"  numba / exp floor              : {best['numba'] / best['exp']:8.2f}x   (target <= 5x)"
    )
    print(f"  numpy / exp floor              : {best['numpy'] / best['exp']:8.2f}x")
    print(f"  plain_hand / exp floor         : {best['plain_hand'] / best['exp']:8.2f}x")
    if "dense" in t:
        print(f"  dense / numba                  : {best['dense'] / best['numba']:8.0f}x   (target >= 300x)")  # fmt: skip
        print(f"  dense / numpy                  : {best['dense'] / best['numpy']:8.0f}x")
        print(f"  dense / plain_hand             : {best['dense'] / best['plain_hand']:8.0f}x")


if __name__ == "__main__":
    main()
