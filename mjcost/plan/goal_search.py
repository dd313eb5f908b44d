"""The closest clear goal configuration: end-effector IK under clearance constraints.

A Cartesian goal is a position of the end-effector site; the arm reaches it when some
configuration q within the joint limits puts the site there. This module solves

    min_q  ½ ‖x_ee(q) − g‖²   s.t.   lower ≤ q ≤ upper,
                                   d_p(q) ≥ margin for every movable body point p

with SciPy's SLSQP (sequential quadratic programming), where d_p is the body point's signed
distance to the costmap spheres at the final waypoint and/or to the static obstacles (the
precomputed SDF), both with exact gradients ``n_pᵀ J_p``. Without constraints it is plain
position IK; with them it finds the reachable, clear configuration whose end effector is
closest to the goal (the projected goal of ``goal_policy="project"``, or another IK branch that
keeps the forearm off the pedestal). SLSQP is local, so it runs from several seeds.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from contextlib import AbstractContextManager
from typing import Protocol

import mujoco
import numpy as np
import numpy.typing as npt
import scipy.optimize
import threadpoolctl

from mjcost.plan.person import PersonProblem, person_field
from mjcost.sim.signed_distance import spheres_signed_distance

__all__ = [
    "GoalProblem",
    "GoalSearchResult",
    "closest_clear_configuration",
    "one_blas_thread",
    "REACH_TOLERANCE",
]

#: [m] end-effector error at which a goal counts as reached by the goal IK.
REACH_TOLERANCE = 1e-3
# [rad] keep the goal this far inside the joint limits (as CHOMP's limit_margin).
_LIMIT_MARGIN = 0.01
# Objective scale: SLSQP's tolerances are absolute, the error is in metres.
_SCALE = 100.0
# SLSQP's ftol: exact for reaching a target; looser for a projection, whose optimum is only
# the nearest clear configuration (1e-6 of the scaled objective is ~0.1 mm at 10 cm).
_FTOL = 1e-10
_FTOL_PROJECTION = 1e-6


class GoalProblem(PersonProblem, Protocol):
    """What the goal search reads of a planning problem
    (:class:`mjcost.plan.planner.PlanningProblem` is one): the person's field inputs, the
    costmap centres and the arm's fixed base points."""

    @property
    def centers(self) -> np.ndarray: ...  # (n, S, 3) [m] costmap sphere centres
    @property
    def sphere_radii(self) -> np.ndarray: ...  # (S,) [m]
    @property
    def _fixed_points(self) -> np.ndarray: ...  # (P,) bool, the points the base holds


@dataclasses.dataclass(frozen=True)
class GoalSearchResult:
    """Outcome of :func:`closest_clear_configuration`.

    Attributes:
        q: (n,) [rad] the best configuration found (clear when ``feasible``).
        error_m: [m] distance of its end effector from the goal.
        feasible: Every constraint holds (to 1e-6 m).
        min_clearance_m: [m] smallest constraint value plus the margin (inf without any).
    """

    q: np.ndarray
    error_m: float
    feasible: bool
    min_clearance_m: float


class _Model:
    """Kinematics, objective and constraints of one search, cached per configuration."""

    def __init__(
        self,
        problem: GoalProblem,
        target: np.ndarray,
        k: int,
        costmap: bool,
        static: bool,
        margin: float,
    ) -> None:
        self.p = problem
        self.target = target
        self.centres = problem.centers[k][None]  # (1, S, 3) [m]
        self.costmap = costmap
        self.static = static and problem.sdf is not None
        self.person = static and problem.person.active  # the body is an obstacle like those
        self.k = k
        self.margin = margin
        self.movable = ~problem._fixed_points  # (P,) the base's points cannot move
        self._jacp = np.zeros((3, problem.scene.model.nv))
        self._key: bytes | None = None

    def _update(self, q: np.ndarray) -> None:
        key = q.tobytes()
        if key == self._key:
            return
        p = self.p
        m, d = p.scene.model, p.distance.data
        if self.costmap or self.static or self.person:
            frames = p.distance.frames(q[None])  # leaves distance.data at q (mj_kinematics)
        else:  # the end effector alone
            d.qpos[p.scene.arm_qpos_adr] = q
            mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)  # the site Jacobian reads cdof and subtree_com
        site = p.scene.ee_site_id
        mujoco.mj_jacSite(m, d, self._jacp, None, site)
        self.ee = d.site_xpos[site].copy()  # (3,) [m]
        self.jee = self._jacp[:, p.scene.arm_dof_adr]  # (3, n)
        vals, grads = [], []
        if not (self.costmap or self.static or self.person):
            self.cons, self.cons_jac = np.zeros(0), np.zeros((0, len(q)))
            self._key = key
            return
        pos = frames.positions  # (1, P, 3)
        jac = p.distance.jacobians(frames)[0]  # (P, 3, n)
        mv = self.movable
        if self.costmap:
            dist, normal = spheres_signed_distance(
                pos, p.point_radii, self.centres, p.sphere_radii, at_centre=(0.0, 0.0, 1.0)
            )
            vals.append(dist[0, mv])
            grads.append(np.einsum("pk,pkn->pn", normal[0, mv], jac[mv]))
        if self.static:
            field = p._static(pos, None)
            vals.append(field.distance[0, mv])
            grads.append(np.einsum("pk,pkn->pn", field.normal[0, mv], jac[mv]))
        if self.person:
            field = person_field(p, pos, self.k)
            vals.append(field.distance[0, mv])
            grads.append(np.einsum("pk,pkn->pn", field.normal[0, mv], jac[mv]))
        self.cons = np.concatenate(vals) - self.margin if vals else np.zeros(0)
        self.cons_jac = np.concatenate(grads) if grads else np.zeros((0, len(q)))
        self._key = key

    def objective(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        self._update(q)
        e = self.ee - self.target
        return 0.5 * _SCALE * float(e @ e), _SCALE * (self.jee.T @ e)

    def constraints(self, q: np.ndarray) -> np.ndarray:
        self._update(q)
        return self.cons

    def constraints_jac(self, q: np.ndarray) -> np.ndarray:
        self._update(q)
        return self.cons_jac


def closest_clear_configuration(
    problem: GoalProblem,
    target: npt.ArrayLike,
    seeds: Sequence[npt.ArrayLike],
    *,
    k: int | None = None,
    costmap: bool = True,
    static: bool = True,
    margin: float = 0.005,
    max_iter: int = 60,
    tol: float = REACH_TOLERANCE,
    first_feasible: bool = False,
) -> GoalSearchResult:
    """The configuration whose end effector is closest to ``target`` under the constraints.

    Args:
        problem: The planning problem (arm, body points, costmap spheres, static SDF).
        target: (3,) [m] end-effector goal.
        seeds: (n,) [rad] start configurations, tried in order; the search stops at the first
            feasible result within ``tol`` of the target.
        k: Waypoint whose costmap the goal must clear (default the last).
        costmap: Constrain the clearance to the costmap spheres.
        static: Constrain the clearance to the static obstacles.
        margin: [m] clearance every movable body point keeps.
        max_iter: SLSQP iterations per seed.
        tol: [m] end-effector error that counts as reaching the target.
        first_feasible: Stop at the first feasible result even when it misses the target
            (a projection: no clear configuration reaches it).

    Returns:
        The best feasible result (the lowest error), or the least infeasible one when no seed
        gave a feasible result.
    """
    k = problem.n - 1 if k is None else k
    goal = np.asarray(target, dtype=float)
    model = _Model(problem, goal, k, costmap, static, margin)
    lo = problem.lower + _LIMIT_MARGIN
    hi = problem.upper - _LIMIT_MARGIN
    bounds = scipy.optimize.Bounds(lo, hi)
    constraints = []
    if model.costmap or model.static or model.person:
        constraints = [
            {"type": "ineq", "fun": model.constraints, "jac": model.constraints_jac},
        ]
    best: GoalSearchResult | None = None
    ftol = _FTOL_PROJECTION if first_feasible else _FTOL
    for seed in seeds:
        q0 = np.clip(np.asarray(seed, dtype=float), lo, hi)
        with one_blas_thread():  # the same result in every process
            sol = scipy.optimize.minimize(
                model.objective,
                q0,
                jac=True,
                method="SLSQP",
                bounds=bounds,
                constraints=constraints,
                options={"maxiter": max_iter, "ftol": ftol},
            )
        q = np.clip(np.asarray(sol.x, dtype=float), lo, hi)
        model.objective(q)
        worst = float(model.cons.min()) if model.cons.size else np.inf
        res = GoalSearchResult(
            q=q,
            error_m=float(np.linalg.norm(model.ee - goal)),
            feasible=worst >= -1e-6,
            min_clearance_m=worst + margin,
        )
        if best is None or _better(res, best):
            best = res
        if best.feasible and (best.error_m <= tol or first_feasible):
            break
    assert best is not None, "closest_clear_configuration needs at least one seed"
    return best


@functools.cache
def _blas() -> threadpoolctl.ThreadpoolController:
    """The process's BLAS thread pools (found once: scanning the loaded libraries is slow)."""
    return threadpoolctl.ThreadpoolController()


def one_blas_thread() -> AbstractContextManager[object]:
    """A context in which BLAS runs on one thread. SLSQP's linear algebra rounds differently
    with 1 and with 2 OpenBLAS threads, so a plan would differ in its last digits between a
    serial run and a Dask worker (which runs single-threaded) unless it always runs with one;
    the planner's small matrices gain nothing from a second thread either."""
    limiter: AbstractContextManager[object] = _blas().limit(limits=1, user_api="blas")
    return limiter


def _better(a: GoalSearchResult, b: GoalSearchResult) -> bool:
    """Feasible beats infeasible; then the lower error (feasible) or the larger clearance."""
    if a.feasible != b.feasible:
        return a.feasible
    if a.feasible:
        return a.error_m < b.error_m
    return a.min_clearance_m > b.min_clearance_m
