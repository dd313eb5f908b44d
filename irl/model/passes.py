r"""The passes of finite-horizon maximum-entropy IRL (Ziebart et al. 2008; Ziebart 2010, ch. 9).

The model: an episode starts in ``s_0 ~ p0`` and ends when it enters a terminal state (or, in an
MDP without terminals, after exactly ``horizon`` states); a path ``zeta`` has probability
``P(zeta) ∝ exp(sum_t r(s_t))`` among all paths that end within ``horizon`` states. The fit that
uses these passes is :mod:`irl.model.maxent`.

Backward pass (soft value iteration, time-dependent, Ziebart 2010 eq. 9.1-9.2)::

    V[H-1, s] = r(s)                          if s is terminal (or the MDP has no terminals)
                -inf                           otherwise
    V[t, s]   = r(s)                          if s is terminal (the episode ends here)
                r(s) + logsumexp_a V[t+1, nxt(s, a)]   otherwise
    pi[t, a | s] = exp(V[t+1, nxt(s, a)] - V[t, s] + r(s))

Forward pass: ``D[0] = p0``; mass in non-terminal states moves by ``pi``, mass that enters a
terminal state is counted once and absorbed. The expected visitation ``sum_t D[t]`` is compared
with the empirical visitation of the demonstrations, which counts the same states (first state
through goal arrival), so both sides count the same time steps.

Speed without overflow: each step shifts ``V[t+1]`` by its maximum ``c_t`` and works with
``W = exp(V[t+1] - c_t)`` in [0, 1]; then ``V[t] = r + c_t + log(M W)`` with ``M`` the sparse
successor-count matrix, one exponential per *state* instead of per state-action, and the policy
is ``pi[t, a | s] = W[nxt(s, a)] / (M W)[s]``, so the forward pass needs no exponentials at all.
States whose sum ``(M W)[s]`` underflows (their best successor lies more than ~660 nats below
the step's maximum, e.g. for ``|r| >= 50`` over long horizons) fall back to an exact max-shifted
log-sum-exp over their own successors, so results are exact to rounding for any finite reward.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import numpy.typing as npt

from irl.errors import DemonstrationError, InvalidParameterError
from irl.model import _kernels
from irl.model.grid import StateActionSequence
from irl.model.mdp import DeterministicMDP

__all__ = [
    "BACKENDS",
    "SoftBackward",
    "soft_value_iteration",
    "policy",
    "state_visitation",
    "sample_trajectories",
]

# Below this, a successor sum has lost precision (its largest term is near the float64 underflow
# threshold); such states take the exact log-sum-exp path.
_TINY = 1e-280
_LOG_TINY = float(np.log(_TINY))


@dataclasses.dataclass(frozen=True, eq=False)
class SoftBackward:
    """Result of the backward pass.

    Values are stored scaled: ``V[t] = shift[t] + log W[t]`` with ``max_s W[t, s] = 1``.

    Attributes:
        reward: (S,) per-state reward used.
        shift: (H,) ``c_t = max_s V[t, s]``, the per-step shift.
        W: (H, S) ``exp(V[t] - shift[t])``; 0 where no terminal is reachable in time.
        Z: (H - 1, S) ``sum_a W[t + 1, nxt(s, a)]``, the policy normaliser of step t.
        fallback: H - 1 arrays of the non-terminal states whose step-t backup used the exact
            log-sum-exp (usually empty).
        exact_V: (H, S) values of the log-space recursion when it ran (more precise than
            ``shift + log W`` where ``W`` is tiny); None otherwise.
    """

    reward: np.ndarray
    shift: np.ndarray
    W: np.ndarray
    Z: np.ndarray
    fallback: tuple[np.ndarray, ...]
    exact_V: np.ndarray | None = None

    @property
    def horizon(self) -> int:
        """Number of time steps H (maximum number of states in an episode)."""
        return int(self.W.shape[0])

    @functools.cached_property
    def V(self) -> np.ndarray:
        """(H, S) soft values (log partition functions); -inf where no terminal is reachable."""
        if self.exact_V is not None:
            return self.exact_V
        with np.errstate(divide="ignore"):
            return self.shift[:, None] + np.log(self.W)

    def values_at(self, t: int, states: npt.ArrayLike) -> np.ndarray:
        """``V[t, states]`` without forming the whole (H, S) array."""
        idx = np.asarray(states)
        if self.exact_V is not None:
            return self.exact_V[t, idx]
        with np.errstate(divide="ignore"):
            return self.shift[t] + np.log(self.W[t, idx])


def _logsumexp_rows(x: np.ndarray) -> np.ndarray:
    """Max-shifted log-sum-exp over the last axis; rows of -inf give -inf without warnings."""
    m = np.max(x, axis=-1)
    safe = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        return np.log(np.exp(x - safe[..., None]).sum(axis=-1)) + np.where(
            np.isfinite(m), safe, -np.inf
        )


#: Kernel backends of the passes: "numba" (compiled, used by "auto" when available) or "numpy".
BACKENDS = ("auto", "numba", "numpy")


def _use_numba(backend: str) -> bool:
    if backend not in BACKENDS:
        raise InvalidParameterError(
            f"unknown backend {backend!r}; valid choices: {', '.join(BACKENDS)}"
        )
    if backend == "numba" and not _kernels.AVAILABLE:
        raise InvalidParameterError("backend 'numba' requested but numba is not installed")
    return backend != "numpy" and _kernels.AVAILABLE


def soft_value_iteration(
    mdp: DeterministicMDP,
    reward: npt.ArrayLike,
    horizon: int,
    *,
    exact: bool = False,
    backend: str = BACKENDS[0],
) -> SoftBackward:
    """Backward soft value iteration over a finite horizon (see the module docstring).

    The default first runs a scaled exp-space recursion (no exponential or logarithm per state
    and step: ``W[t] ∝ exp(r) * (M W[t+1])``), which is exact whenever no value underflows
    relative to its step's maximum; it checks that invariant every step and, if it breaks,
    reruns the log-space recursion with per-state exact fallbacks (also forced by ``exact``).

    Args:
        mdp: Deterministic MDP; with no terminal state, episodes last exactly ``horizon`` states.
        reward: (S,) finite per-state reward.
        horizon: H >= 1, the maximum number of states in an episode.
        exact: Skip the scaled recursion and use the log-space one directly.
        backend: ``"auto"`` (numba kernel when installed), ``"numba"`` or ``"numpy"``; the
            log-space recursion is numpy only.

    Returns:
        The values, shifts and policy normalisers of every step.
    """
    r, H = _check_backward_args(mdp, reward, horizon)
    if not exact:
        if _use_numba(backend):
            W, Z, L, ok = _kernels.scaled_backward(mdp.nxt, mdp.terminal, r, H)
            fast = _from_scaled(r, W, Z, L) if ok else None
        else:
            fast = _scaled_backward(mdp, r, H)
        if fast is not None:
            return fast
    return _log_backward(mdp, r, H)


def _from_scaled(r: np.ndarray, W: np.ndarray, Z: np.ndarray, L: np.ndarray) -> SoftBackward:
    empty = np.empty(0, np.int64)
    return SoftBackward(reward=r, shift=L, W=W, Z=Z, fallback=(empty,) * Z.shape[0])


def _check_backward_args(
    mdp: DeterministicMDP, reward: npt.ArrayLike, horizon: int
) -> tuple[np.ndarray, int]:
    r = np.asarray(reward, dtype=np.float64)
    S = mdp.n_states
    if r.shape != (S,):
        raise InvalidParameterError(f"reward must have shape ({S},), got {r.shape}")
    if not np.all(np.isfinite(r)):
        raise InvalidParameterError("reward must be finite (got NaN or inf)")
    H = int(horizon)
    if H < 1:
        raise InvalidParameterError(f"horizon must be >= 1, got {horizon}")
    return r, H


def _no_terminal_error(steps: int) -> DemonstrationError:
    return DemonstrationError(
        f"no terminal state is reachable within {steps} steps from any state; "
        "increase the horizon or check the terminal set"
    )


def _scaled_backward(mdp: DeterministicMDP, r: np.ndarray, H: int) -> SoftBackward | None:
    """Exp-space recursion with per-step rescaling; None if a value would underflow.

    Invariant: ``V[t] = L[t] + log W[t]`` with ``max W[t] = 1``. A non-terminal backup is
    ``W[t] ∝ exp(r - rmax) * (M W[t+1])``; terminal values ``r`` are re-expressed on the step's
    scale. Zeros are exact (states that cannot reach a terminal in time); any other entry below
    ``_TINY`` would have lost precision, so the caller then uses the log-space recursion.
    """
    S = mdp.n_states
    term = mdp.terminal
    free = not term.any()
    rmax = float(r.max())
    if float(r.min()) - rmax < _LOG_TINY:  # exp(r - rmax) itself would lose precision
        return None
    er = np.exp(r - rmax)  # (S,) in (0, 1]
    r_term = r[term]
    M = mdp.successor_matrix
    W = np.empty((H, S))
    Z = np.empty((max(H - 1, 0), S))
    L = np.empty(H)
    if free:
        W[H - 1] = er
        L[H - 1] = rmax
    else:
        top = float(r_term.max())
        W[H - 1] = 0.0
        W[H - 1, term] = np.exp(r_term - top)
        L[H - 1] = top
        if np.any(W[H - 1, term] < _TINY):
            return None
    for t in range(H - 2, -1, -1):
        z = M @ W[t + 1]
        Z[t] = z
        w = er * z  # values relative to exp(base)
        base = rmax + L[t + 1]
        if free:
            lm = float(np.log(w.max()))
        else:
            w[term] = 0.0
            mx = float(w.max())
            lt = r_term - base  # terminal values on the same scale, in logs
            lm = max(float(np.log(mx)) if mx > 0 else -np.inf, float(lt.max()))
            w *= np.exp(-lm)
            w[term] = np.exp(lt - lm)
        if free:
            w *= np.exp(-lm)
        W[t] = w
        L[t] = base + lm
    # One vectorised check instead of one per step: a positive entry below _TINY, or a zero
    # whose successors were reachable, means a value underflowed and precision was lost.
    if H > 1:
        lost = (W[:-1] < _TINY) & ((Z > 0) | term)
        if np.any(lost) or np.any((W[-1] > 0) & (W[-1] < _TINY)):
            return None
    return _from_scaled(r, W, Z, L)


def _log_backward(mdp: DeterministicMDP, r: np.ndarray, H: int) -> SoftBackward:
    """Log-space recursion with exact per-state log-sum-exp where sums underflow."""
    S = mdp.n_states
    term = mdp.terminal
    free = not term.any()
    M = mdp.successor_matrix
    V = np.empty((H, S))
    W = np.empty((H, S))
    shift = np.empty(H)
    Z = np.empty((max(H - 1, 0), S))
    fallback: list[np.ndarray] = [np.empty(0, np.int64)] * max(H - 1, 0)

    V[H - 1] = r if free else np.where(term, r, -np.inf)
    nonterm = ~term
    for t in range(H - 1, -1, -1):
        v = V[t]
        c = np.max(v)
        if not np.isfinite(c):
            raise _no_terminal_error(H - t)
        shift[t] = c
        np.exp(v - c, out=W[t])
        if t == 0:
            break
        z = M @ W[t]  # (S,) sum over actions of exp(V[t, nxt] - c)
        Z[t - 1] = z
        with np.errstate(divide="ignore"):
            prev = r + c + np.log(z)
        low = np.flatnonzero(nonterm & (z < _TINY))
        if len(low):
            prev[low] = r[low] + _logsumexp_rows(v[mdp.nxt[low]])
            fallback[t - 1] = low
        if not free:
            prev[term] = r[term]
        V[t - 1] = prev
    return SoftBackward(reward=r, shift=shift, W=W, Z=Z, fallback=tuple(fallback), exact_V=V)


def policy(mdp: DeterministicMDP, backward: SoftBackward, t: int) -> np.ndarray:
    """(S, A) action probabilities at step ``t`` (rows of terminal/unreachable states are 0).

    Computed explicitly (one exponential per state-action); the passes themselves never build it.
    """
    H = backward.horizon
    if not 0 <= t < H - 1:
        raise InvalidParameterError(f"the policy exists for steps 0..{H - 2}, got t={t}")
    V = backward.V
    base = V[t] - backward.reward  # (S,) log-normaliser of step t
    pi = np.zeros((mdp.n_states, mdp.n_actions))
    ok = np.flatnonzero(np.isfinite(base) & ~mdp.terminal)
    pi[ok] = np.exp(V[t + 1][mdp.nxt[ok]] - base[ok, None])
    return pi


def state_visitation(
    mdp: DeterministicMDP, backward: SoftBackward, p0: npt.ArrayLike, *, backend: str = BACKENDS[0]
) -> np.ndarray:
    """Forward pass: (H, S) expected visitation ``D[t, s]`` of the soft-optimal policy.

    Args:
        mdp: The MDP of ``backward``.
        backward: Result of :func:`soft_value_iteration`.
        p0: (S,) initial state distribution (non-negative, sums to 1).
        backend: ``"auto"``, ``"numba"`` or ``"numpy"`` (see :func:`soft_value_iteration`).
    """
    p = np.asarray(p0, dtype=np.float64)
    S = mdp.n_states
    if p.shape != (S,):
        raise InvalidParameterError(f"p0 must have shape ({S},), got {p.shape}")
    if np.any(p < 0) or not np.isclose(p.sum(), 1.0):
        raise InvalidParameterError("p0 must be a probability distribution (>= 0, sums to 1)")
    H = backward.horizon
    if _use_numba(backend) and backward.exact_V is None:
        return _kernels.scaled_forward(mdp.nxt, mdp.terminal, backward.W, backward.Z, p)
    MT = mdp.predecessor_matrix
    moving = (~mdp.terminal).astype(np.float64)
    D = np.empty((H, S))
    D[0] = p
    r, W, Z = backward.reward, backward.W, backward.Z
    u = np.zeros(S)
    for t in range(H - 1):
        mass = D[t] * moving
        z = Z[t]
        u[:] = 0.0
        np.divide(mass, z, out=u, where=z >= _TINY)
        nxt_mass = W[t + 1] * (MT @ u)
        low = backward.fallback[t]
        if len(low):
            low = low[mass[low] > 0]
        if len(low):
            V = backward.V
            base = V[t, low] - r[low]  # (L,) exact log-normaliser
            ok = np.isfinite(base)
            low, base = low[ok], base[ok]
            probs = np.exp(V[t + 1][mdp.nxt[low]] - base[:, None])  # (L, A)
            np.add.at(nxt_mass, mdp.nxt[low].ravel(), (probs * mass[low, None]).ravel())
        D[t + 1] = nxt_mass
    return D


def sample_trajectories(
    mdp: DeterministicMDP,
    backward: SoftBackward,
    p0: npt.ArrayLike,
    n: int,
    rng: np.random.Generator,
) -> list[StateActionSequence]:
    """Sample ``n`` episodes from the soft-optimal (maximum-entropy) policy of ``backward``.

    Episodes start from ``p0`` and stop when they enter a terminal state or after ``horizon``
    states. This is the generative model the learner assumes, so demonstrations drawn here are
    the well-specified test of :class:`irl.model.maxent.MaxEntIRL`.
    """
    p = np.asarray(p0, dtype=np.float64)
    if n < 1:
        raise InvalidParameterError(f"n must be >= 1, got {n}")
    H = backward.horizon
    V, r = backward.V, backward.reward
    state = rng.choice(mdp.n_states, size=n, p=p / p.sum())
    states = np.full((H, n), -1, dtype=np.int64)
    actions = np.full((H - 1, n), -1, dtype=np.int64) if H > 1 else np.empty((0, n), np.int64)
    states[0] = state
    alive = ~mdp.terminal[state] & np.isfinite(V[0, state])
    for t in range(H - 1):
        idx = np.flatnonzero(alive)
        if len(idx) == 0:
            break
        s = states[t, idx]
        logits = V[t + 1][mdp.nxt[s]] - (V[t, s] - r[s])[:, None]  # (m, A)
        probs = np.exp(logits)
        cdf = np.cumsum(probs, axis=1)
        u = rng.random(len(idx)) * cdf[:, -1]
        a = np.minimum((cdf < u[:, None]).sum(axis=1), mdp.n_actions - 1)
        actions[t, idx] = a
        states[t + 1, idx] = mdp.nxt[s, a]
        alive[idx] = ~mdp.terminal[states[t + 1, idx]]
    out = []
    for i in range(n):
        length = int(np.sum(states[:, i] >= 0))
        out.append(
            StateActionSequence(
                states=states[:length, i].copy(), actions=actions[: length - 1, i].copy()
            )
        )
    return out
