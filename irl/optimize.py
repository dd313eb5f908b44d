"""Minimisers for the IRL likelihood: L-BFGS (scipy), Adam and exponentiated gradient.

All return an :class:`OptimizeResult` with a :class:`Status` and a per-iteration log instead of
raising when they do not converge (the style of ``mujoco.minimize``).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.optimize

from irl.errors import InvalidParameterError
from irl.status import IterLog, Status

__all__ = ["OptimizeResult", "minimize", "OPTIMIZERS"]

#: Names accepted by :func:`minimize`.
OPTIMIZERS = ("lbfgs", "adam", "eg")

FunGrad = Callable[[np.ndarray], tuple[float, np.ndarray]]


@dataclasses.dataclass(frozen=True, eq=False)
class OptimizeResult:
    """Outcome of :func:`minimize`.

    Attributes:
        x: (d,) final point.
        fun: Objective at ``x``.
        status: Why it stopped.
        iterations: Number of iterations run.
        log: Per-iteration records (the training curve).
        message: Human-readable detail (e.g. scipy's message).
    """

    x: np.ndarray
    fun: float
    status: Status
    iterations: int
    log: tuple[IterLog, ...]
    message: str = ""


def minimize(
    fun_grad: FunGrad,
    x0: np.ndarray,
    *,
    method: str = "lbfgs",
    max_iter: int = 200,
    gtol: float = 1e-5,
    ftol: float = 1e-9,
    lr: float = 0.05,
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
    if method == "lbfgs":
        return _lbfgs(fun_grad, x0, max_iter, gtol, ftol)
    if method == "eg" and np.any(x0 <= 0):
        raise InvalidParameterError("exponentiated gradient needs strictly positive x0")
    return _first_order(fun_grad, x0, method, max_iter, gtol, ftol, lr)


def _lbfgs(fun_grad: FunGrad, x0: np.ndarray, max_iter: int, gtol: float, ftol: float):
    t0 = time.perf_counter()
    last: dict[str, Any] = {}  # the latest evaluation: x, f, g

    def wrapped(x: np.ndarray) -> tuple[float, np.ndarray]:
        f, g = fun_grad(x)
        last.update(x=x.copy(), f=f, g=g)
        return f, g

    log: list[IterLog] = []

    def callback(intermediate_result: scipy.optimize.OptimizeResult) -> None:
        x = intermediate_result.x
        if "x" in last and np.array_equal(last["x"], x):
            f, g = last["f"], last["g"]
        else:
            f, g = fun_grad(x)
        log.append(
            IterLog(len(log) + 1, float(f), float(np.max(np.abs(g))), time.perf_counter() - t0)
        )

    res = scipy.optimize.minimize(
        wrapped,
        x0,
        jac=True,
        method="L-BFGS-B",
        callback=callback,
        options={"maxiter": max_iter, "gtol": gtol, "ftol": ftol, "maxcor": 20},
    )
    msg = str(res.message)
    upper = msg.upper()
    if res.status == 0 and "GRADIENT" in upper:
        status = Status.GRADIENT_TOL
    elif res.status == 0:
        status = Status.NLL_TOL
    elif res.status == 1:
        status = Status.MAX_ITER
    else:
        status = Status.FAILED
    return OptimizeResult(
        x=np.asarray(res.x),
        fun=float(res.fun),
        status=status,
        iterations=int(res.nit),
        log=tuple(log),
        message=msg,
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
