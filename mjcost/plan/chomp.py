r"""CHOMP trajectory optimization (Ratliff et al. 2009; Zucker et al. 2013) with costmap terms.

The trajectory ``Q`` has ``n`` waypoints × ``d`` joints on a uniform time grid of step ``dt``;
the first and last waypoints are fixed and the ``n - 2`` interior ones, ``X``, are optimized.

Objective ``U = w_s f_smooth + sum_k w_k f_obs,k``:

* ``f_smooth = sum_j w_j / 2 * dt^(1 - 2j) * |D_j Q|^2`` for finite-difference operators of
  order j (velocity j = 1, acceleration j = 2), the discretised ``∫ |q^(j)|^2 dt``; it is the
  quadratic ``1/2 X^T A X + X^T B + c``, and ``A`` is also the metric of the covariant update.
* ``f_obs = dt * sum_i sum_p c(d_ip) * s_ip`` over interior waypoints i and body points p, with
  CHOMP's smoothed potential ``c`` of the signed distance ``d`` (negative inside) and the
  arc-length weight ``s_ip = sqrt(|v_ip|^2 + v_ref^2)``, ``v_ip`` the point's central-difference
  velocity. The floor ``v_ref`` keeps a point that rests inside a *moving* costmap costly (pure
  arc-length weighting would make it free). The gradient is the exact gradient of this sum (it
  contains CHOMP's curvature term through the derivative of ``s``), so finite differences check it.

Update (covariant gradient descent): ``X ← X − α A⁻¹ ∇U``, each joint's change capped at
``max_step`` per iteration; ``α`` grows after an accepted (cost-decreasing) step and shrinks
after a rejected one, so every iteration costs exactly one kinematics evaluation. Joint limits
are enforced after each step by CHOMP's smooth projection along the columns of ``A⁻¹``.

The data it takes and returns (:class:`~mjcost.plan.chomp_types.ChompConfig`, ``Evaluation``,
``ChompResult``, ...) are defined in :mod:`mjcost.plan.chomp_types` and re-exported here.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg

from irl.status import Status
from mjcost.errors import InvalidParameterError

# Explicit re-exports (``X as X``): CHOMP's data types live in mjcost.plan.chomp_types and are
# documented there once; they stay importable from here.
# ruff: noqa: PLC0414
from mjcost.plan.chomp_types import ChompConfig as ChompConfig
from mjcost.plan.chomp_types import ChompIterLog as ChompIterLog
from mjcost.plan.chomp_types import ChompResult as ChompResult
from mjcost.plan.chomp_types import Evaluation as Evaluation
from mjcost.plan.chomp_types import Evaluator as Evaluator
from mjcost.plan.chomp_types import FieldDistances as FieldDistances
from mjcost.sim import _kernels

__all__ = [
    "smoothness_matrix",
    "smoothness_cost",
    "chomp_potential",
    "obstacle_cost",
    "obstacle_workspace_gradient",
    "project_joint_limits",
    "optimize",
]


# --------------------------------------------------------------------------- pure functions
def _difference_operator(n: int, order: int) -> np.ndarray:
    """(n - order, n) finite-difference matrix of the given order (1: velocity, 2: acc.)."""
    D = np.eye(n)
    for _ in range(order):
        D = D[1:] - D[:-1]
    return D


def smoothness_matrix(
    n: int, dt: float, *, w_velocity: float = 0.0, w_acceleration: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Quadratic form of the smoothness cost over the interior of an n-waypoint trajectory.

    Returns:
        ``(A, C)``: A (n - 2, n - 2) positive definite, and C (n - 2, 2) coupling the interior to
        the fixed endpoints, so that ``f = 1/2 X^T A X + X^T C E + const`` with E the (2, d)
        endpoints and gradient ``A X + C E``.
    """
    if n < 3:
        raise InvalidParameterError(f"a trajectory needs at least 3 waypoints, got {n}")
    if not dt > 0:
        raise InvalidParameterError(f"dt must be > 0 [s], got {dt}")
    full = np.zeros((n, n))
    for order, w in ((1, w_velocity), (2, w_acceleration)):
        if w:
            D = _difference_operator(n, order)
            full += w * dt ** (1 - 2 * order) * (D.T @ D)
    A = full[1:-1, 1:-1]
    C = full[1:-1][:, [0, n - 1]]
    return A, C


def smoothness_cost(Q: np.ndarray, dt: float, *, w_velocity: float, w_acceleration: float) -> float:
    """``sum_j w_j / 2 * dt^(1 - 2j) |D_j Q|^2`` of a full (n, d) trajectory."""
    total = 0.0
    for order, w in ((1, w_velocity), (2, w_acceleration)):
        if w:
            diff = np.diff(Q, n=order, axis=0)
            total += 0.5 * w * dt ** (1 - 2 * order) * float(np.sum(diff * diff))
    return total


def chomp_potential(d: npt.ArrayLike, epsilon: float) -> tuple[np.ndarray, np.ndarray]:
    """CHOMP's smoothed obstacle potential c(d) and its derivative.

    ``c = -d + ε/2`` for ``d < 0``; ``(d - ε)^2 / (2ε)`` for ``0 <= d <= ε``; 0 beyond.
    """
    d = np.asarray(d, dtype=np.float64)
    inside = d < 0
    band = (d >= 0) & (d <= epsilon)
    c = np.where(
        inside, -d + 0.5 * epsilon, np.where(band, (d - epsilon) ** 2 / (2 * epsilon), 0.0)
    )
    dc = np.where(inside, -1.0, np.where(band, (d - epsilon) / epsilon, 0.0))
    return c, dc


def obstacle_workspace_gradient(
    positions: np.ndarray,
    field: FieldDistances,
    dt: float,
    *,
    epsilon: float,
    v_ref: float,
    potential: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
) -> tuple[float, np.ndarray]:
    """Arc-length-weighted obstacle cost of one field and its gradient w.r.t. point positions.

    Args:
        positions: (n, P, 3) [m] body points along the full trajectory.
        field: Distances (n, P) and normals (n, P, 3).
        dt: [s] time step.
        epsilon: [m] clearance band of :func:`chomp_potential`.
        v_ref: [m/s] speed floor of the arc-length weight.
        potential: Penalty shape ``d -> (c, dc/dd)`` (default :func:`chomp_potential`).

    Returns:
        ``(cost, gx)`` with gx (n, P, 3) (zero on the fixed endpoints).
    """
    x = positions
    if potential is None and _kernels.AVAILABLE:  # the same arithmetic in one compiled pass
        return _kernels.epsilon_obstacle(
            np.ascontiguousarray(x, dtype=np.float64),
            np.ascontiguousarray(field.distance, dtype=np.float64),
            np.ascontiguousarray(field.normal, dtype=np.float64),
            float(dt),
            float(epsilon),
            float(v_ref),
        )
    v = (x[2:] - x[:-2]) / (2 * dt)  # (n-2, P, 3) central-difference velocity
    s = np.sqrt(np.sum(v * v, axis=-1) + v_ref * v_ref)  # (n-2, P)
    d = field.distance[1:-1]
    c, dc = chomp_potential(d, epsilon) if potential is None else potential(d)  # (n-2, P)
    cost = dt * float(np.sum(c * s))
    gx = np.zeros_like(x)
    inner = gx[1:-1]
    # d/dx_i of c(d_i) s_i, plus d/dx_i of the neighbours' weights s_{i±1}.
    inner += dt * (dc * s)[..., None] * field.normal[1:-1]
    w = (0.5 * c / s)[..., None] * v  # dt * c v / s / (2 dt), (n-2, P, 3)
    inner[1:] += w[:-1]  # s_{i-1} depends on +x_i
    inner[:-1] -= w[1:]  # s_{i+1} depends on -x_i
    return cost, gx


def obstacle_cost(
    evaluation: Evaluation,
    field: str,
    dt: float,
    *,
    epsilon: float,
    v_ref: float,
) -> tuple[float, np.ndarray]:
    """Obstacle cost of one named field and its exact gradient w.r.t. the interior waypoints.

    Returns:
        ``(cost, grad)`` with grad (n - 2, d).
    """
    cost, gx = obstacle_workspace_gradient(
        evaluation.positions, evaluation.fields[field], dt, epsilon=epsilon, v_ref=v_ref
    )
    return cost, evaluation.jacobian_transpose(gx)[1:-1]


def project_joint_limits(
    X: np.ndarray, A_inv: np.ndarray, lower: np.ndarray, upper: np.ndarray, *, repeats: int = 10
) -> np.ndarray:
    """CHOMP's smooth projection onto joint limits along the columns of ``A⁻¹``.

    For each joint, the worst violation at waypoint i is removed exactly by adding
    ``(violation / A⁻¹[i, i]) * A⁻¹[:, i]``, a smooth bump that keeps the endpoints fixed;
    repeated while violations remain (at most ``repeats`` times per joint), then clipped.
    """
    if np.all(X >= lower) and np.all(X <= upper):
        return X
    X = X.copy()
    for k in range(X.shape[1]):
        for _ in range(repeats):
            over = X[:, k] - upper[k]
            under = lower[k] - X[:, k]
            viol = np.where(over > 0, -over, np.where(under > 0, under, 0.0))
            i = int(np.argmax(np.abs(viol)))
            if viol[i] == 0:
                break
            X[:, k] += viol[i] / A_inv[i, i] * A_inv[:, i]
        np.clip(X[:, k], lower[k], upper[k], out=X[:, k])
    return X


# --------------------------------------------------------------------------- optimizer
# A covariant direction below this [rad per unit step] means the trajectory is stationary.
_STATIONARY = 1e-9


@functools.lru_cache(maxsize=16)
def _metric(
    n: int, dt: float, w_velocity: float, w_acceleration: float, w_smooth: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, C, A⁻¹)`` of :func:`smoothness_matrix` times ``w_smooth`` (read-only: every
    optimization on the same grid shares them)."""
    A, C = smoothness_matrix(n, dt, w_velocity=w_velocity, w_acceleration=w_acceleration)
    A, C = w_smooth * A, w_smooth * C
    scipy.linalg.cho_factor(A)  # raises when A is not positive definite
    A_inv = np.linalg.inv(A)  # (cho_solve on the identity is ~20x slower here)
    A_inv = 0.5 * (A_inv + A_inv.T)
    for a in (A, C, A_inv):
        a.setflags(write=False)
    return A, C, A_inv


def _max_penetration(ev: Evaluation, rows: slice = slice(None)) -> float:
    worst = 0.0
    for f in ev.fields.values():
        worst = max(worst, float(-np.min(f.distance[rows], initial=0.0)))
    return worst


@dataclasses.dataclass(frozen=True, eq=False)
class _Objective:
    """CHOMP's objective for :func:`optimize`: a pure function of the trajectory and the penalty
    multiplier in force (no state of the loop is read from outside).

    Attributes:
        evaluate: Body-point kinematics and field distances of a full trajectory.
        config: Optimizer parameters.
        dt: [s] time between waypoints.
        A, C: The smoothness metric over the interior and its coupling to the endpoints.
        E: (2, d) [rad] the fixed endpoints.
        profiles: Penalty shape by field name (absent: CHOMP's epsilon potential).
    """

    evaluate: Evaluator
    config: ChompConfig
    dt: float
    A: np.ndarray
    C: np.ndarray
    E: np.ndarray
    profiles: dict[str, Any]

    def __call__(
        self, Qf: np.ndarray, penalty: float
    ) -> tuple[float, np.ndarray, float, dict[str, float], Evaluation]:
        """Cost, (n - 2, d) interior gradient, smoothness term, each field's term, evaluation."""
        config, dt = self.config, self.dt
        ev = self.evaluate(Qf)
        smooth = config.w_smooth * smoothness_cost(
            Qf, dt, w_velocity=config.w_velocity, w_acceleration=config.w_acceleration
        )
        grad = self.A @ Qf[1:-1] + self.C @ self.E
        parts: dict[str, float] = {}
        cost = smooth
        gx_total = None
        for name, field in ev.fields.items():
            w = config.weight(name) * penalty
            potential = self.profiles.get(name)
            band = config.epsilon if potential is None else potential.band
            if w == 0 or float(field.distance[1:-1].min()) > band:
                parts[name] = 0.0  # nothing within the band: zero cost and gradient
                continue
            c, gx = obstacle_workspace_gradient(
                ev.positions,
                field,
                dt,
                epsilon=config.epsilon,
                v_ref=config.v_ref,
                potential=potential,
            )
            parts[name] = w * c
            cost += w * c
            gx_total = w * gx if gx_total is None else gx_total + w * gx
        if gx_total is not None:
            grad = grad + ev.jacobian_transpose(gx_total)[1:-1]
        return cost, grad, smooth, parts, ev


def optimize(
    Q0: npt.ArrayLike,
    evaluate: Evaluator,
    dt: float,
    lower: npt.ArrayLike,
    upper: npt.ArrayLike,
    config: ChompConfig = ChompConfig(),  # noqa: B008 (a frozen dataclass: immutable)
    *,
    iter_callback: Callable[[ChompIterLog], None] | None = None,
    time_limit: float | None = None,
) -> ChompResult:
    """Optimize the interior of a trajectory with covariant gradient descent.

    Args:
        Q0: (n, d) [rad] initial trajectory; its first and last rows are kept fixed.
        evaluate: Body-point kinematics and field distances of a full trajectory.
        dt: [s] time between waypoints.
        lower: (d,) [rad] joint lower limits.
        upper: (d,) [rad] joint upper limits.
        config: Optimizer parameters.
        iter_callback: Called with each iteration's log.
        time_limit: [s] wall-clock budget from the call: after the first iteration, none starts
            that the longest so far says would end after it (status ``TIME_LIMIT``); None: no
            limit.

    Returns:
        The best trajectory seen, with a :class:`Status`; never raises on non-convergence.
    """
    t0 = time.perf_counter()
    Q = np.array(Q0, dtype=np.float64)
    if Q.ndim != 2 or Q.shape[0] < 3:
        raise InvalidParameterError(f"Q0 must be (n >= 3, d), got shape {Q.shape}")
    if not np.all(np.isfinite(Q)):
        raise InvalidParameterError("Q0 must be finite")
    n, dof = Q.shape
    lo = np.asarray(lower, dtype=np.float64) + config.limit_margin
    hi = np.asarray(upper, dtype=np.float64) - config.limit_margin
    if lo.shape != (dof,) or hi.shape != (dof,):
        raise InvalidParameterError(f"joint limits must have shape ({dof},)")
    A, C, A_inv = _metric(n, float(dt), config.w_velocity, config.w_acceleration, config.w_smooth)
    E = Q[[0, -1]]  # (2, d) fixed endpoints
    Q[1:-1] = project_joint_limits(Q[1:-1], A_inv, lo, hi)

    total = _Objective(evaluate, config, float(dt), A, C, E, dict(config.profiles))

    penalty = 1.0
    increases = 0
    last_increase = 0
    t_iter, longest = time.perf_counter(), 0.0  # the first evaluation is about one iteration
    cost, grad, smooth, parts, ev = total(Q, penalty)
    evaluations = 1
    start_bad = _max_penetration(ev, slice(0, 1)) > 0
    goal_bad = _max_penetration(ev, slice(n - 1, n)) > 0
    inner = slice(1, n - 1)  # the endpoints are fixed: only the interior can be cleared
    pen = _max_penetration(ev, inner)
    pen_all = _max_penetration(ev)  # endpoints included: reported when they are in a field
    best = (cost, Q.copy(), pen, pen_all)
    best_free = (cost, Q.copy(), pen_all) if pen <= 0 else None
    log: list[ChompIterLog] = []
    direction = A_inv @ grad
    alpha = config.max_step / max(float(np.max(np.abs(direction))), 1e-12)
    status = Status.MAX_ITER
    free_since: int | None = 0 if pen <= 0 else None
    small_steps = 0
    if not np.isfinite(cost):
        status = Status.FAILED
    elif float(np.max(np.abs(direction), initial=0.0)) < _STATIONARY:
        status = Status.CONVERGED  # already optimal (e.g. a straight line with nothing near)
    for it in range(1, config.max_iter + 1 if status is Status.MAX_ITER else 1):
        if time_limit is not None and it > 1:  # one iteration always runs
            now = time.perf_counter()
            longest = max(longest, now - t_iter)
            if now + longest - t0 > time_limit:  # the next iteration would end late
                status = Status.TIME_LIMIT
                break
            t_iter = now
        step = alpha * direction
        cap = np.max(np.abs(step), axis=0)  # per joint
        scale = np.where(cap > config.max_step, config.max_step / np.maximum(cap, 1e-300), 1.0)
        X_new = project_joint_limits(Q[1:-1] - step * scale, A_inv, lo, hi)
        Q_new = Q.copy()
        Q_new[1:-1] = X_new
        c_new, g_new, s_new, p_new, ev_new = total(Q_new, penalty)
        evaluations += 1
        accepted = bool(np.isfinite(c_new) and c_new < cost)
        if accepted:
            rel = (cost - c_new) / max(abs(cost), 1e-12)
            Q, cost, grad, smooth, parts, ev = Q_new, c_new, g_new, s_new, p_new, ev_new
            direction = A_inv @ grad
            # Grow the step, but not far beyond the joint cap: an unbounded scale would take
            # many rejected steps to come back down when the landscape changes.
            alpha = min(
                alpha * config.grow,
                10.0 * config.max_step / max(float(np.max(np.abs(direction))), 1e-12),
            )
            pen = _max_penetration(ev, inner)
            pen_all = _max_penetration(ev)
            if cost < best[0]:
                best = (cost, Q.copy(), pen, pen_all)
            if pen <= 0 and (best_free is None or cost < best_free[0]):
                best_free = (cost, Q.copy(), pen_all)
            small_steps = small_steps + 1 if rel < config.rel_tol else 0
        else:
            alpha *= config.shrink
            small_steps += 1 if np.max(np.abs(alpha * direction)) < 1e-7 else 0
        entry = ChompIterLog(
            iteration=it,
            objective=cost,
            grad_norm=float(np.max(np.abs(grad), initial=0.0)),
            smoothness=smooth,
            obstacle=dict(parts),
            max_penetration=pen,
            step_scale=alpha,
            accepted=accepted,
            seconds=time.perf_counter() - t0,
            penalty=penalty,
        )
        log.append(entry)
        if iter_callback is not None:
            iter_callback(entry)
        if not np.isfinite(cost):
            status = Status.FAILED
            break
        if pen <= 0:
            free_since = it if free_since is None else free_since
            if it - free_since >= config.extra_iter_after_free:
                status = Status.COLLISION_FREE
                break
        else:
            free_since = None
        stalled = pen > 0 and it - last_increase >= config.penalty_patience
        if small_steps >= 3 or stalled:
            if pen > 0 and increases < config.max_penalty_increases:
                # converged inside an obstacle: raise the penalty and keep descending
                increases += 1
                penalty *= config.penalty_growth
                cost, grad, smooth, parts, ev = total(Q, penalty)
                evaluations += 1
                direction = A_inv @ grad
                alpha = config.max_step / max(float(np.max(np.abs(direction))), 1e-12)
                best = (cost, Q.copy(), pen, pen_all)
                small_steps = 0
                last_increase = it
                continue
            if not small_steps >= 3:
                continue
            status = Status.CONVERGED
            break
    if best_free is not None:
        cost_out, Q_out, pen_all_out = best_free
    else:
        cost_out, Q_out, _, pen_all_out = best
    if start_bad:
        status = Status.START_IN_COSTMAP
    elif goal_bad:
        status = Status.GOAL_IN_COSTMAP
    pen_out = (
        pen_all_out if (start_bad or goal_bad) else (0.0 if best_free is not None else best[2])
    )
    return ChompResult(
        trajectory=Q_out,
        status=status,
        iterations=len(log),
        cost=float(cost_out),
        max_penetration=float(pen_out),
        log=tuple(log),
        seconds=time.perf_counter() - t0,
        evaluations=evaluations,
    )
