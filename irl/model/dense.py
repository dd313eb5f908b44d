"""Dense-transition reference of the same finite-horizon MaxEnt recursions.

This is the approach of ``imitation`` 1.0.1 (``mce_partition_fh`` / ``mce_occupancy_measures``):
a dense ``T[s, a, s']`` tensor, ``Q = r + T V`` by matrix products and a per-action forward
scatter. It needs O(S² A) memory and time, so it is only for tests (small random MDPs) and for
the speed benchmark; :mod:`irl.model.passes` is the implementation to use.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from irl.model.mdp import DeterministicMDP

__all__ = ["dense_transitions", "dense_soft_value_iteration", "dense_state_visitation"]

# A finite stand-in for -inf: 0 * -inf is NaN in a matrix product, 0 * -1e300 is 0.
_NEG = -1e300


def dense_transitions(mdp: DeterministicMDP) -> np.ndarray:
    """(S, A, S) one-hot transition tensor of a deterministic MDP."""
    S, A = mdp.nxt.shape
    T = np.zeros((S, A, S))
    T[np.arange(S)[:, None], np.arange(A)[None, :], mdp.nxt] = 1.0
    return T


def dense_soft_value_iteration(
    T: np.ndarray, terminal: npt.ArrayLike, reward: npt.ArrayLike, horizon: int
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``V`` (H, S) and the policy ``pi`` (H - 1, S, A), dense and direct."""
    term = np.asarray(terminal, bool)
    r = np.asarray(reward, float)
    S, A, _ = T.shape
    H = int(horizon)
    free = not term.any()
    V = np.empty((H, S))
    pi = np.zeros((max(H - 1, 0), S, A))
    V[H - 1] = r if free else np.where(term, r, _NEG)
    for t in range(H - 2, -1, -1):
        Q = r[:, None] + np.einsum("sak,k->sa", T, V[t + 1])  # (S, A)
        m = Q.max(axis=1, keepdims=True)
        V[t] = (m + np.log(np.exp(Q - m).sum(axis=1, keepdims=True)))[:, 0]
        pi[t] = np.exp(Q - V[t][:, None])
        if not free:
            V[t, term] = r[term]
            pi[t, term] = 0.0
    V[V < _NEG / 2] = -np.inf
    return V, pi


def dense_state_visitation(
    T: np.ndarray, terminal: npt.ArrayLike, pi: np.ndarray, p0: npt.ArrayLike
) -> np.ndarray:
    """(H, S) visitation: ``D[t+1] = sum_a (D[t] * pi[t, :, a] * moving) @ T[:, a, :]``."""
    moving = ~np.asarray(terminal, bool)
    H = pi.shape[0] + 1
    S, A, _ = T.shape
    D = np.zeros((H, S))
    D[0] = np.asarray(p0, float)
    for t in range(H - 1):
        mass = D[t] * moving
        for a in range(A):
            D[t + 1] += (mass * pi[t, :, a]) @ T[:, a, :]
    return D
