"""Speed of one ME-IRL gradient (backward soft-VI + forward visitation) on a 50x50 grid.

Setup of ../shared/reference/maxent-irl.md §3: S = 2500 cells, 9 neighbour actions clipped at the
walls, horizon 100, start in one corner: S*A*H = 2.25 M (s, a, t). Compared in the same run with
a dense-transition reference of the same recursion (the approach of imitation 1.0.1, ~12 s
there) and with the time numpy needs just to evaluate S*A*H exponentials.

Run by hand: ``.venv/bin/python benchmarks/bench_irl.py [--repeat N] [--skip-dense]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from irl.dense import dense_soft_value_iteration, dense_state_visitation, dense_transitions
from irl.grid import FeatureGrid
from irl.maxent import soft_value_iteration, state_visitation
from irl.mdp import grid_mdp


def _best(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--skip-dense", action="store_true", help="skip the ~10 s dense reference")
    args = ap.parse_args()

    grid = FeatureGrid.from_bounds([0, 0], [49, 49], 1.0)
    mdp = grid_mdp(grid)
    S, A, H = grid.n_states, mdp.n_actions, 100
    rng = np.random.default_rng(0)
    reward = rng.normal(size=S)
    p0 = np.zeros(S)
    p0[0] = 1.0

    def gradient(backend):
        back = soft_value_iteration(mdp, reward, H, backend=backend)
        return state_visitation(mdp, back, p0, backend=backend).sum(axis=0)

    D = gradient("numpy")
    gradient("auto")  # compile (or load) the numba kernels outside the timing
    t_numpy = _best(lambda: gradient("numpy"), args.repeat)
    t_sparse = _best(lambda: gradient("auto"), args.repeat)
    x = rng.random(S * A * H)
    t_exp = _best(lambda: np.exp(x), args.repeat)

    print(f"grid 50x50, A={A}, H={H}: S*A*H = {S * A * H / 1e6:.2f} M (s,a,t)")
    print(
        f"  mjcost gradient, numpy path    : {t_numpy * 1e3:8.2f} ms  ({S * A * H / t_numpy / 1e6:.0f} M (s,a,t)/s)"
    )
    print(
        f"  mjcost gradient, numba kernel  : {t_sparse * 1e3:8.2f} ms  ({S * A * H / t_sparse / 1e6:.0f} M (s,a,t)/s)"
    )
    print(f"  numpy: S*A*H exponentials      : {t_exp * 1e3:8.2f} ms")
    print(f"  ratio to the exp floor (numba) : {t_sparse / t_exp:8.2f}x   (target <= 5x)")
    print(f"  ratio to the exp floor (numpy) : {t_numpy / t_exp:8.2f}x")
    if not args.skip_dense:
        T = dense_transitions(mdp)

        def dense_gradient():
            V, pi = dense_soft_value_iteration(T, mdp.terminal, reward, H)
            return dense_state_visitation(T, mdp.terminal, pi, p0).sum(axis=0)

        t0 = time.perf_counter()
        D_dense = dense_gradient()
        t_dense = time.perf_counter() - t0
        err = float(np.abs(D - D_dense).max())
        print(
            f"  dense-transition reference     : {t_dense * 1e3:8.0f} ms  (T = {T.nbytes / 1e6:.0f} MB; max |D - D_dense| = {err:.1e})"
        )
        print(f"  speed-up over dense (numba)    : {t_dense / t_sparse:8.0f}x   (target >= 300x)")
        print(f"  speed-up over dense (numpy)    : {t_dense / t_numpy:8.0f}x")


if __name__ == "__main__":
    main()
