"""Numba kernels of the scaled ME-IRL passes (optional; :mod:`irl.model.passes` has the numpy reference).

The numpy passes spend most of their time in per-step call overhead on grids of a few thousand
cells; these fused loops do the same arithmetic in one compiled call per pass. They compute the
exact same recursion as ``irl.model.passes._scaled_backward`` / ``state_visitation`` (tests compare
them) and report failure, rather than lose precision, when a value would underflow.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numba is a declared dependency, but the numpy path must keep working without it.
    import numba

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba cannot be installed
    numba = None  # type: ignore[assignment]
    AVAILABLE = False

__all__ = ["AVAILABLE", "scaled_backward", "scaled_forward"]

_TINY = 1e-280
_LOG_TINY = math.log(_TINY)


def _scaled_backward(nxt, term, r, H):  # pragma: no cover - compiled
    S, A = nxt.shape
    free = True
    for s in range(S):
        if term[s]:
            free = False
            break
    W = np.zeros((H, S))
    Z = np.zeros((max(H - 1, 0), S))
    L = np.empty(H)
    rmax = r.max()
    if r.min() - rmax < _LOG_TINY:
        return W, Z, L, False
    er = np.exp(r - rmax)
    if free:
        W[H - 1, :] = er
        L[H - 1] = rmax
    else:
        top = -np.inf
        for s in range(S):
            if term[s] and r[s] > top:
                top = r[s]
        for s in range(S):
            if term[s]:
                w = math.exp(r[s] - top)
                if w < _TINY:
                    return W, Z, L, False
                W[H - 1, s] = w
        L[H - 1] = top
    for t in range(H - 2, -1, -1):
        base = rmax + L[t + 1]
        mx = 0.0
        lt_max = -np.inf
        for s in range(S):
            z = 0.0
            for a in range(A):
                z += W[t + 1, nxt[s, a]]
            Z[t, s] = z
            if term[s]:
                lt = r[s] - base
                W[t, s] = lt  # a log value until rescaled below
                if lt > lt_max:
                    lt_max = lt
            else:
                w = er[s] * z
                W[t, s] = w
                if w > mx:
                    mx = w
        lm = lt_max
        if mx > 0.0 and math.log(mx) > lm:
            lm = math.log(mx)
        scale = math.exp(-lm)
        for s in range(S):
            if term[s]:
                w = math.exp(W[t, s] - lm)
            else:
                w = W[t, s] * scale
            if w < _TINY and (term[s] or Z[t, s] > 0.0):
                return W, Z, L, False
            W[t, s] = w
        L[t] = base + lm
    return W, Z, L, True


def _scaled_forward(nxt, term, W, Z, p0):  # pragma: no cover - compiled
    H, S = W.shape
    A = nxt.shape[1]
    D = np.zeros((H, S))
    D[0, :] = p0
    acc = np.zeros(S)
    for t in range(H - 1):
        acc[:] = 0.0
        for s in range(S):
            m = D[t, s]
            if m > 0.0 and not term[s]:
                z = Z[t, s]
                if z >= _TINY:
                    u = m / z
                    for a in range(A):
                        acc[nxt[s, a]] += u
        for s in range(S):
            D[t + 1, s] = W[t + 1, s] * acc[s]
    return D


if AVAILABLE:
    scaled_backward = numba.njit(cache=True, nogil=True)(_scaled_backward)
    scaled_forward = numba.njit(cache=True, nogil=True)(_scaled_forward)
else:  # pragma: no cover
    scaled_backward = None  # type: ignore[assignment]
    scaled_forward = None  # type: ignore[assignment]
