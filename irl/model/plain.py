"""Plain sparse ME-IRL passes, written the way a careful user would: the naive baseline.

The same finite-horizon recursions as :mod:`irl.model.passes` (see its module docstring), on the
successor table ``nxt`` (S, A) and never a dense tensor, but in the textbook form: one
``scipy.special.logsumexp`` over the actions per step in the backward pass (an exponential and a
logarithm per state-action), the policy stored explicitly, and a ``np.bincount`` scatter per step
in the forward pass. It is the baseline ``benchmarks/bench_irl.py`` times beside the scaled
recursion, and an independent reference for the tests; :mod:`irl.model.passes` is the implementation
to use.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt
from scipy.special import logsumexp

__all__ = ["max_shifted_logsumexp", "plain_soft_value_iteration", "plain_state_visitation"]


def max_shifted_logsumexp(Q: np.ndarray) -> np.ndarray:
    """(S,) ``log sum_a exp Q[s, a]`` over the rows of ``Q`` (S, A), shifted by each row's max.

    The hand-written alternative to ``scipy.special.logsumexp(Q, axis=1)`` (same values, less
    per-call overhead); rows that are all -inf give -inf.
    """
    m = Q.max(axis=1)  # (S,)
    shift = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        return shift + np.log(np.exp(Q - shift[:, None]).sum(axis=1))


def _scipy_logsumexp(Q: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore"):  # log(0) = -inf for dead ends
        return logsumexp(Q, axis=1)


def plain_soft_value_iteration(
    nxt: npt.ArrayLike,
    terminal: npt.ArrayLike,
    reward: npt.ArrayLike,
    horizon: int,
    *,
    lse: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Backward soft value iteration with a log-sum-exp over the actions per step.

    Args:
        nxt: (S, A) successor table.
        terminal: (S,) bool terminal states (none: episodes last exactly ``horizon`` states).
        reward: (S,) per-state reward.
        horizon: H >= 1, the maximum number of states in an episode.
        lse: Row-wise log-sum-exp, (S, A) -> (S,); ``None``: ``scipy.special.logsumexp``
            (:func:`max_shifted_logsumexp` is the hand-written alternative).

    Returns:
        ``V`` (H, S) soft values (-inf where no episode can end in time) and the policy
        ``pi`` (H - 1, S, A) (rows of terminal and dead-end states are 0).
    """
    nxt = np.asarray(nxt, dtype=np.int64)
    term = np.asarray(terminal, dtype=bool)
    r = np.asarray(reward, dtype=np.float64)
    S, A = nxt.shape
    H = int(horizon)
    V = np.empty((H, S))
    pi = np.zeros((max(H - 1, 0), S, A))
    V[H - 1] = r if not term.any() else np.where(term, r, -np.inf)
    row_lse = _scipy_logsumexp if lse is None else lse
    has_term = bool(term.any())
    for t in range(H - 2, -1, -1):
        Q = r[:, None] + V[t + 1][nxt]  # (S, A)
        V[t] = row_lse(Q)
        dead = ~np.isfinite(V[t])  # no episode can end in time from here
        if has_term or dead.any():
            pi[t] = np.exp(Q - np.where(dead, 0.0, V[t])[:, None])
            pi[t, dead | term] = 0.0
            V[t, term] = r[term]
        else:
            np.exp(Q - V[t][:, None], out=pi[t])
    return V, pi


def plain_state_visitation(
    nxt: npt.ArrayLike, terminal: npt.ArrayLike, pi: np.ndarray, p0: npt.ArrayLike
) -> np.ndarray:
    """Forward pass: (H, S) expected visitation, ``D[t+1] = bincount(nxt, D[t] * pi[t])``.

    Args:
        nxt: (S, A) successor table.
        terminal: (S,) bool terminal states (their mass is counted once and absorbed).
        pi: (H - 1, S, A) policy of :func:`plain_soft_value_iteration`.
        p0: (S,) initial state distribution.
    """
    flat = np.asarray(nxt, dtype=np.int64).ravel()  # (S*A,)
    moving = ~np.asarray(terminal, dtype=bool)
    H, S = pi.shape[0] + 1, pi.shape[1]
    D = np.empty((H, S))
    D[0] = np.asarray(p0, dtype=np.float64)
    for t in range(H - 1):
        flow = (D[t] * moving)[:, None] * pi[t]  # (S, A) mass moved along each action
        D[t + 1] = np.bincount(flat, weights=flow.ravel(), minlength=S)
    return D
