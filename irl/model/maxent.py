r"""Finite-horizon maximum-entropy IRL (Ziebart et al. 2008; Ziebart 2010, ch. 9): the fit.

The demonstrations' statistics (:class:`IrlProblem`), the mean negative log-likelihood and its
gradient (:func:`nll_and_gradient`), and the learner (:class:`MaxEntIRL`) that minimises it. The
backward and forward passes they run, in log space, are in :mod:`irl.model.passes`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from irl.errors import DemonstrationError, InvalidParameterError
from irl.model.grid import StateActionSequence
from irl.model.mdp import DeterministicMDP
from irl.model.optimize import (
    FTOL,
    GTOL,
    LEARNING_RATE,
    MAX_ITER,
    OPTIMIZERS,
    LbfgsMemory,
    OptimizeResult,
    minimize,
)

# Explicit re-exports (``X as X``, outside ``__all__``): the passes lived here before and are
# documented once, in their own module.
# ruff: noqa: PLC0414
from irl.model.passes import BACKENDS as BACKENDS
from irl.model.passes import SoftBackward as SoftBackward
from irl.model.passes import policy as policy
from irl.model.passes import sample_trajectories as sample_trajectories
from irl.model.passes import soft_value_iteration as soft_value_iteration
from irl.model.passes import state_visitation as state_visitation
from irl.status import Status

__all__ = [
    "IrlProblem",
    "build_problem",
    "nll_and_gradient",
    "IrlResult",
    "MaxEntIRL",
]


@dataclasses.dataclass(frozen=True, eq=False)
class IrlProblem:
    """Everything the likelihood needs, precomputed from the demonstrations.

    Attributes:
        mdp: The MDP.
        horizon: H, the longest demonstration (in states).
        p0: (S,) empirical start distribution.
        empirical: (S,) mean state visitation of the demonstrations.
        features: (S, d) state features, or None for the identity (one-hot) map, d = S.
        l2: L2 penalty ``l2 / 2 * |theta|^2`` added to the mean NLL.
        n_demos: Number of demonstrations.
    """

    mdp: DeterministicMDP
    horizon: int
    p0: np.ndarray
    empirical: np.ndarray
    features: np.ndarray | None
    l2: float
    n_demos: int

    @property
    def n_params(self) -> int:
        """Length of the reward weight vector theta."""
        return self.mdp.n_states if self.features is None else int(self.features.shape[1])

    def reward(self, theta: npt.ArrayLike) -> np.ndarray:
        """(S,) reward ``F theta`` of weights ``theta``."""
        th = np.asarray(theta, dtype=np.float64)
        return th if self.features is None else self.features @ th


def build_problem(
    mdp: DeterministicMDP,
    demonstrations: Sequence[StateActionSequence],
    *,
    features: npt.ArrayLike | None = None,
    l2: float = 0.0,
    horizon: int | None = None,
) -> IrlProblem:
    """Validate demonstrations and precompute their statistics.

    In an MDP with terminal states each demonstration is cut at its first terminal state (the
    episode ends there) and must reach one. Without terminals every demonstration must last
    exactly ``horizon`` states.

    Args:
        mdp: The MDP.
        demonstrations: Legal state/action sequences (see :meth:`FeatureGrid.sequence`).
        features: (S, d) state features; None for the identity map of the paper.
        l2: Non-negative L2 regularisation weight.
        horizon: H; default the longest demonstration.

    Raises:
        DemonstrationError: Empty demonstrations, illegal steps, no terminal reached, or a
            demonstration longer than the horizon.
    """
    if len(demonstrations) == 0:
        raise DemonstrationError("no demonstrations given: need at least one trajectory")
    if not (np.isfinite(l2) and l2 >= 0):
        raise InvalidParameterError(f"l2 must be a finite number >= 0, got {l2}")
    S = mdp.n_states
    term = mdp.terminal
    cut: list[np.ndarray] = []
    for i, seq in enumerate(demonstrations):
        mdp.check_sequence(seq, index=i)
        s = np.asarray(seq.states)
        if term.any():
            hits = np.flatnonzero(term[s])
            if len(hits) == 0:
                raise DemonstrationError(
                    f"demonstration {i} never enters a terminal (goal) state; every "
                    "demonstration must end at the goal"
                )
            s = s[: hits[0] + 1]
        cut.append(s)
    longest = max(len(s) for s in cut)
    H = longest if horizon is None else int(horizon)
    if H < longest:
        raise DemonstrationError(
            f"a demonstration has {longest} states but the horizon is {H}; raise the horizon"
        )
    if not term.any() and any(len(s) != H for s in cut):
        raise DemonstrationError(
            "without terminal states every demonstration must have exactly `horizon` states"
        )
    n = len(cut)
    p0 = np.bincount([s[0] for s in cut], minlength=S).astype(np.float64) / n
    emp = np.bincount(np.concatenate(cut), minlength=S).astype(np.float64) / n
    F = None
    if features is not None:
        F = np.asarray(features, dtype=np.float64)
        if F.ndim != 2 or F.shape[0] != S or not np.all(np.isfinite(F)):
            raise InvalidParameterError(f"features must be a finite ({S}, d) array, got {F.shape}")
    return IrlProblem(mdp=mdp, horizon=H, p0=p0, empirical=emp, features=F, l2=float(l2), n_demos=n)


def nll_and_gradient(problem: IrlProblem, theta: npt.ArrayLike) -> tuple[float, np.ndarray]:
    r"""Mean negative log-likelihood of the demonstrations and its gradient.

    .. math:: \mathrm{NLL}(\theta) = \sum_s p_0(s) V_0(s) - \theta^\top F^\top \bar D
              + \tfrac{\lambda}{2}\lVert\theta\rVert^2, \qquad
              \nabla = F^\top (D - \bar D) + \lambda \theta

    with ``D`` the model's and ``D̄`` the demonstrations' mean visitation (Ziebart 2008, eq. 6).
    """
    th = np.asarray(theta, dtype=np.float64)
    if th.shape != (problem.n_params,):
        raise InvalidParameterError(f"theta must have shape ({problem.n_params},), got {th.shape}")
    r = problem.reward(th)
    back = soft_value_iteration(problem.mdp, r, problem.horizon)
    start = np.flatnonzero(problem.p0 > 0)
    v0 = back.values_at(0, start)
    if not np.all(np.isfinite(v0)):
        raise DemonstrationError("a demonstration starts where no terminal is reachable in time")
    nll = float(problem.p0[start] @ v0 - r @ problem.empirical)
    D = state_visitation(problem.mdp, back, problem.p0).sum(axis=0)
    g = D - problem.empirical
    if problem.features is not None:
        g = problem.features.T @ g
    if problem.l2:
        nll += 0.5 * problem.l2 * float(th @ th)
        g = g + problem.l2 * th
    return nll, g


@dataclasses.dataclass(frozen=True, eq=False)
class IrlResult:
    """Outcome of :meth:`MaxEntIRL.fit`.

    Attributes:
        theta: (d,) learned reward weights.
        reward: (S,) learned per-state reward.
        problem: The problem that was solved.
        optimization: Status, iteration count and the per-iteration log (the training curve).
        seconds: Wall-clock time of the fit [s].
    """

    theta: np.ndarray
    reward: np.ndarray
    problem: IrlProblem
    optimization: OptimizeResult
    seconds: float

    @property
    def status(self) -> Status:
        """Why the optimizer stopped."""
        return self.optimization.status

    @property
    def iterations(self) -> int:
        """Number of optimizer iterations."""
        return self.optimization.iterations

    @property
    def nll(self) -> float:
        """Final mean negative log-likelihood (with the L2 term)."""
        return self.optimization.fun


def _precondition(problem: IrlProblem) -> np.ndarray | None:
    """(S,) diagonal inverse-Hessian guess for one-hot weights: ``1 / (1 + D̄)``.

    The NLL's Hessian is the covariance of the visitation counts (plus the L2 weight), whose
    diagonal is about the mean count (Poisson); the demonstrations' mean visitation ``D̄``
    stands in for the model's, and the 1 keeps never-visited cells at a once-visited cell's
    scale. It cuts the L-BFGS iterations by about a third on the feature grids of
    :mod:`irl.costmap.learn`. None (the identity) for other features.
    """
    return None if problem.features is not None else 1.0 / (1.0 + problem.empirical)


class MaxEntIRL:
    """Learner: fits linear reward weights to demonstrations by minimising the NLL.

    Args:
        mdp: The MDP (successor table; see :func:`irl.model.mdp.grid_mdp`).
        features: (S, d) state features; None (default) for the paper's identity map.
        l2: L2 regularisation weight; some is needed with one-hot features because cells that
            no demonstration visits are otherwise pushed towards -inf.
        optimizer: ``"lbfgs"`` (default), ``"adam"`` or ``"eg"`` (exponentiated gradient).
        max_iter: Iteration cap.
        gtol: Stop when the gradient's max-norm falls below this.
        ftol: Stop when the relative NLL change falls below this.
        lr: Step size of Adam / exponentiated gradient.
    """

    def __init__(
        self,
        mdp: DeterministicMDP,
        *,
        features: npt.ArrayLike | None = None,
        l2: float = 1e-2,
        optimizer: str = OPTIMIZERS[0],
        max_iter: int = MAX_ITER,
        gtol: float = GTOL,
        ftol: float = FTOL,
        lr: float = LEARNING_RATE,
    ) -> None:
        self.mdp = mdp
        self.features = None if features is None else np.asarray(features, dtype=np.float64)
        self.l2 = float(l2)
        self.optimizer = optimizer
        self.max_iter = int(max_iter)
        self.gtol = float(gtol)
        self.ftol = float(ftol)
        self.lr = float(lr)

    def problem(
        self, demonstrations: Sequence[StateActionSequence], *, horizon: int | None = None
    ) -> IrlProblem:
        """Build the :class:`IrlProblem` for these demonstrations."""
        return build_problem(
            self.mdp, demonstrations, features=self.features, l2=self.l2, horizon=horizon
        )

    def fit(
        self,
        demonstrations: Sequence[StateActionSequence],
        *,
        theta0: npt.ArrayLike | None = None,
        horizon: int | None = None,
        rng: np.random.Generator | None = None,
        init_scale: float = 0.0,
        memory: LbfgsMemory | None = None,
    ) -> IrlResult:
        """Learn reward weights from demonstrations.

        Args:
            demonstrations: Legal state/action sequences.
            theta0: Initial weights (warm start); default zeros (or ones for ``"eg"``, which
                needs positive weights).
            horizon: Episode horizon; default the longest demonstration.
            rng: Generator for the random initial perturbation; required when ``init_scale > 0``.
            init_scale: Standard deviation of a random perturbation of the initial weights.
            memory: L-BFGS curvature pairs to start from (a related fit's
                ``optimization.memory``, e.g. the full fit's for a bootstrap refit).
        """
        t0 = time.perf_counter()
        problem = self.problem(demonstrations, horizon=horizon)
        d = problem.n_params
        if theta0 is None:
            x0 = np.ones(d) if self.optimizer == "eg" else np.zeros(d)
        else:
            x0 = np.array(theta0, dtype=np.float64)
            if x0.shape != (d,):
                raise InvalidParameterError(f"theta0 must have shape ({d},), got {x0.shape}")
        if init_scale > 0:
            if rng is None:
                raise InvalidParameterError("init_scale > 0 needs an explicit rng")
            x0 = x0 + rng.normal(scale=init_scale, size=d)
        opt = minimize(
            lambda th: nll_and_gradient(problem, th),
            x0,
            method=self.optimizer,
            max_iter=self.max_iter,
            gtol=self.gtol,
            ftol=self.ftol,
            lr=self.lr,
            memory=memory,
            precondition=_precondition(problem) if self.optimizer == "lbfgs" else None,
        )
        return IrlResult(
            theta=opt.x,
            reward=problem.reward(opt.x),
            problem=problem,
            optimization=opt,
            seconds=time.perf_counter() - t0,
        )
