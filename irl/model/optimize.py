"""Minimisers for the IRL likelihood: L-BFGS, Adam and exponentiated gradient.

All return an :class:`OptimizeResult` with a :class:`Status` and a per-iteration log instead of
raising when they do not converge (the style of ``mujoco.minimize``).

L-BFGS is a plain numpy two-loop recursion with a backtracking Armijo line search (the objective
is convex: a linear reward's NLL plus an L2 term). Unlike scipy's, it returns its curvature
pairs (:class:`LbfgsMemory`) and accepts them back: a bootstrap refit of the same likelihood
on resampled demonstrations starts from the full fit's weights *and* its inverse-Hessian
estimate (the Hessian depends on the weights, not on the demonstrations, except through the
start distribution and horizon), so it needs a few iterations instead of tens.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np

from irl.errors import InvalidParameterError
from irl.status import IterLog, Status

__all__ = [
    "FTOL",
    "GTOL",
    "LEARNING_RATE",
    "MAX_ITER",
    "LbfgsMemory",
    "OptimizeResult",
    "minimize",
    "OPTIMIZERS",
]

#: Defaults of :func:`minimize` (and of :class:`irl.model.maxent.MaxEntIRL`, which passes them on).
MAX_ITER = 200
GTOL = 1e-5
FTOL = 1e-9
LEARNING_RATE = 0.05

#: Names accepted by :func:`minimize`.
OPTIMIZERS = ("lbfgs", "adam", "eg")

FunGrad = Callable[[np.ndarray], tuple[float, np.ndarray]]

#: L-BFGS curvature pairs kept.
LBFGS_PAIRS = 20
_ARMIJO = 1e-4  # sufficient-decrease constant of the line search
_MAX_BACKTRACK = 40


@dataclasses.dataclass(frozen=True, eq=False)
class LbfgsMemory:
    """L-BFGS curvature pairs, oldest first: steps ``s_i`` and gradient changes ``y_i``.

    Attributes:
        s: (m, d) steps ``x_{i+1} - x_i``.
        y: (m, d) gradient changes ``g_{i+1} - g_i`` (each with ``s_i . y_i > 0``).
    """

    s: np.ndarray
    y: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class OptimizeResult:
    """Outcome of :func:`minimize`.

    Attributes:
        x: (d,) final point.
        fun: Objective at ``x``.
        status: Why it stopped.
        iterations: Number of iterations run.
        log: Per-iteration records (the training curve).
        message: Human-readable detail.
        memory: L-BFGS's curvature pairs at the end (None for the other methods); pass them
            to :func:`minimize` to warm-start a related problem.
        evaluations: Objective/gradient evaluations.
    """

    x: np.ndarray
    fun: float
    status: Status
    iterations: int
    log: tuple[IterLog, ...]
    message: str = ""
    memory: LbfgsMemory | None = None
    evaluations: int = 0


def minimize(
    fun_grad: FunGrad,
    x0: np.ndarray,
    *,
    method: str = OPTIMIZERS[0],
    max_iter: int = MAX_ITER,
    gtol: float = GTOL,
    ftol: float = FTOL,
    lr: float = LEARNING_RATE,
    memory: LbfgsMemory | None = None,
    precondition: np.ndarray | None = None,
) -> OptimizeResult:
    """Minimise a smooth function given its value and gradient.

    Args:
        fun_grad: Returns ``(f(x), grad f(x))``.
        x0: (d,) starting point (positive entries for ``"eg"``).
        method: One of :data:`OPTIMIZERS`.
        max_iter: Iteration cap (>= 1).
        gtol: Stop when ``max|grad| <= gtol``.
        ftol: Stop when ``|f_k - f_{k+1}| <= ftol * max(|f_k|, |f_{k+1}|, 1)``.
        lr: Step size of Adam and exponentiated gradient.
        memory: L-BFGS only: curvature pairs to start from (e.g. a related fit's
            :attr:`OptimizeResult.memory`); default none.
        precondition: L-BFGS only: (d,) positive diagonal of the initial inverse-Hessian
            estimate (scaled each iteration as usual); default the identity.
    """
    if method not in OPTIMIZERS:
        raise InvalidParameterError(
            f"unknown optimizer {method!r}; valid choices: {', '.join(OPTIMIZERS)}"
        )
    if max_iter < 1:
        raise InvalidParameterError(f"max_iter must be >= 1, got {max_iter}")
    for name, v in (("gtol", gtol), ("ftol", ftol), ("lr", lr)):
        if not (np.isfinite(v) and v >= 0):
            raise InvalidParameterError(f"{name} must be a finite number >= 0, got {v}")
    x0 = np.asarray(x0, dtype=np.float64)
    if not np.all(np.isfinite(x0)):
        raise InvalidParameterError("x0 must be finite")
    if memory is not None and (memory.s.shape != memory.y.shape or memory.s.ndim != 2
                               or memory.s.shape[1] != x0.shape[0]):  # fmt: skip
        raise InvalidParameterError(
            f"memory must hold (m, {x0.shape[0]}) steps and gradient changes, got "
            f"{memory.s.shape} and {memory.y.shape}"
        )
    if precondition is not None:
        precondition = np.asarray(precondition, dtype=np.float64)
        if precondition.shape != x0.shape or not np.all(
            np.isfinite(precondition) & (precondition > 0)
        ):
            raise InvalidParameterError(f"precondition must be ({x0.shape[0]},) positive values")
    if method == "lbfgs":
        return _lbfgs(fun_grad, x0, max_iter, gtol, ftol, memory, precondition)
    if method == "eg" and np.any(x0 <= 0):
        raise InvalidParameterError("exponentiated gradient needs strictly positive x0")
    return _first_order(fun_grad, x0, method, max_iter, gtol, ftol, lr)


def _two_loop(
    g: np.ndarray, S: list[np.ndarray], Y: list[np.ndarray], P: np.ndarray | None
) -> np.ndarray:
    """(d,) ``H g`` for the L-BFGS inverse-Hessian estimate of pairs ``S``, ``Y`` (oldest first)
    over the initial estimate ``gamma * diag(P)`` (``P`` None: the identity)."""
    q = g.copy()
    rho = [1.0 / float(y @ s) for s, y in zip(S, Y, strict=True)]
    alpha = []
    for s, y, r in zip(reversed(S), reversed(Y), reversed(rho), strict=True):
        a = r * float(s @ q)
        alpha.append(a)
        q -= a * y
    if P is None:
        q *= float(S[-1] @ Y[-1]) / float(Y[-1] @ Y[-1])
    else:
        q *= P * (float(S[-1] @ Y[-1]) / float(Y[-1] @ (P * Y[-1])))
    for s, y, r, a in zip(S, Y, rho, reversed(alpha), strict=True):
        q += (a - r * float(y @ q)) * s
    return q


def _first_step(g: np.ndarray, P: np.ndarray | None) -> np.ndarray:
    """A descent step without curvature pairs: ``-P g`` (``-g``) scaled to length <= 1."""
    d = -g if P is None else -P * g
    return d / max(1.0, float(np.linalg.norm(d)))


def _lbfgs(
    fun_grad: FunGrad,
    x0: np.ndarray,
    max_iter: int,
    gtol: float,
    ftol: float,
    memory: LbfgsMemory | None,
    precondition: np.ndarray | None,
) -> OptimizeResult:
    t0 = time.perf_counter()
    S: list[np.ndarray] = [] if memory is None else [v.copy() for v in memory.s]
    Y: list[np.ndarray] = [] if memory is None else [v.copy() for v in memory.y]
    x = x0.copy()
    f, g = fun_grad(x)
    evals = 1
    log: list[IterLog] = []
    status, msg = Status.MAX_ITER, Status.MAX_ITER.value
    if not np.isfinite(f):
        status, msg = Status.FAILED, "objective not finite at the start"
    for k in range(1, max_iter + 1):
        if status is Status.FAILED:
            break
        if float(np.max(np.abs(g))) <= gtol:
            status, msg = Status.GRADIENT_TOL, Status.GRADIENT_TOL.value
            break
        d = -_two_loop(g, S, Y, precondition) if S else _first_step(g, precondition)
        slope = float(g @ d)
        if not slope < 0:  # not a descent direction: forget the curvature, go downhill
            S.clear()
            Y.clear()
            d = _first_step(g, precondition)
            slope = float(g @ d)
        t = 1.0
        for _ in range(_MAX_BACKTRACK):
            x_new = x + t * d
            f_new, g_new = fun_grad(x_new)
            evals += 1
            if np.isfinite(f_new) and f_new <= f + _ARMIJO * t * slope:
                break
            t *= 0.5
        else:
            status, msg = Status.FAILED, "line search found no decrease"
            break
        s_k, y_k = x_new - x, g_new - g
        if float(s_k @ y_k) > 1e-12 * float(np.linalg.norm(s_k) * np.linalg.norm(y_k)):
            S.append(s_k)
            Y.append(y_k)
            if len(S) > LBFGS_PAIRS:
                del S[0], Y[0]
        converged = abs(f - f_new) <= ftol * max(abs(f), abs(f_new), 1.0)
        x, f, g = x_new, float(f_new), g_new
        log.append(IterLog(k, f, float(np.max(np.abs(g))), time.perf_counter() - t0))
        if converged:
            status, msg = Status.NLL_TOL, Status.NLL_TOL.value
            break
    mem = LbfgsMemory(np.array(S), np.array(Y)) if S else None
    return OptimizeResult(
        x=x,
        fun=float(f),
        status=status,
        iterations=len(log),
        log=tuple(log),
        message=msg,
        memory=mem,
        evaluations=evals,
    )


def _first_order(
    fun_grad: FunGrad,
    x0: np.ndarray,
    method: str,
    max_iter: int,
    gtol: float,
    ftol: float,
    lr: float,
) -> OptimizeResult:
    t0 = time.perf_counter()
    x = x0.copy()
    f, g = fun_grad(x)
    m = np.zeros_like(x)
    v = np.zeros_like(x)
    beta1, beta2, eps = 0.9, 0.999, 1e-8
    log: list[IterLog] = []
    status = Status.MAX_ITER
    for k in range(1, max_iter + 1):
        if float(np.max(np.abs(g))) <= gtol:
            status = Status.GRADIENT_TOL
            break
        if method == "adam":
            m = beta1 * m + (1 - beta1) * g
            v = beta2 * v + (1 - beta2) * g * g
            step = lr * (m / (1 - beta1**k)) / (np.sqrt(v / (1 - beta2**k)) + eps)
            x = x - step
        else:  # exponentiated gradient keeps every weight positive
            x = x * np.exp(-lr * np.clip(g, -50.0, 50.0))
        f_new, g = fun_grad(x)
        log.append(IterLog(k, float(f_new), float(np.max(np.abs(g))), time.perf_counter() - t0))
        if not np.isfinite(f_new):
            status = Status.FAILED
            f = f_new
            break
        converged = abs(f - f_new) <= ftol * max(abs(f), abs(f_new), 1.0)
        f = f_new
        if converged:
            status = Status.NLL_TOL
            break
    return OptimizeResult(
        x=x,
        fun=float(f),
        status=status,
        iterations=len(log),
        log=tuple(log),
        message=status.value,
    )
