"""The planner as a pipeline of stages, each a function with explicit inputs and outputs.

:meth:`mjcost.plan.planner.PlanningProblem.plan` runs one :class:`PlanRequest` through them in
order (MoveIt 2's request adapters, planner and response adapters, as small functions):

1. :func:`resolve_start`: check the options (bad ones raise before any work) and resolve the start;
2. :func:`resolve_goal`: the joint goal as given, or the goal IK of a Cartesian one
   (:mod:`mjcost.plan.goals`);
3. :func:`mjcost.plan.initial.initial_trajectory`: retargeted or straight line;
4. :func:`optimize_with_restarts`: CHOMP, the other initialisation, perturbed restarts, the keep-the-initial
   rule: the best result and the work of every trial (:class:`Optimized`);
5. :func:`mjcost.plan.executed.time_and_check`: executed timing, dense check, verdict;
6. :func:`reoptimize`: bounded CHOMP rounds against the costmap and the person where they are
   when the arm passes (:class:`Reoptimized`);
7. :func:`make_outcome`: the metrics and the verdict as a :class:`PlanOutcome`.

Every stage reads the fields of the problem's geometry
(:class:`mjcost.plan.problem.ProblemGeometry`); none keeps state between calls.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from irl.status import Status
from mjcost.errors import InvalidParameterError
from mjcost.plan.chomp_types import ChompConfig, ChompResult
from mjcost.plan.executed import Executed, time_and_check, worst_overlap
from mjcost.plan.goals import GoalInfo, goal_from_target
from mjcost.plan.initial import check_init, initial_trajectory, path_ik, smooth_noise
from mjcost.plan.metrics import trajectory_metrics
from mjcost.plan.person import default_start
from mjcost.plan.problem import ProblemGeometry
from mjcost.plan.timing import Timing
from mjcost.plan.verdict import PlanStatus, Verdict
from mjcost.sim.limits import JointLimits, unwrap_towards

__all__ = [
    "DEFAULT_RETIME_ROUNDS",
    "Optimized",
    "PlanOutcome",
    "PlanRequest",
    "Reoptimized",
    "keep_less_penetrating",
    "make_outcome",
    "optimize_with_restarts",
    "reoptimize",
    "resolve_goal",
    "resolve_start",
]

#: Re-optimizations against the costmap at the executed timing when the first plan enters it.
DEFAULT_RETIME_ROUNDS = 2
# CHOMP's clearance band grows by this factor per re-optimization round (the dense check sees
# dips between waypoints that a band of the same width let through).
_RETIME_EPSILON_GROWTH = 1.5
# [m] smallest and largest costmap thickening of a re-optimization round (times the round).
_RETIME_MARGIN = 0.005
_RETIME_MARGIN_MAX = 0.03
# Waypoints over which that thickening fades out towards the fixed start and goal.
_TAPER_WAYPOINTS = 4
# The verdicts a re-optimization round can fix: the arm meets the person or the costmap.
_REOPTIMIZED = (PlanStatus.IN_COSTMAP, PlanStatus.TOUCHES_PERSON)


@dataclasses.dataclass(frozen=True)
class PlanRequest:
    """One planning request: the options of one plan, apart from the problem's geometry.

    Attributes:
        q_start: (n,) [rad] start configuration (None: home, moved clear of the person when it
            covers home at t = 0: :func:`mjcost.plan.person.default_start`).
        goal_q: (n,) [rad] goal configuration (exclusive with ``goal_xyz``).
        goal_xyz: (3,) [m] Cartesian end-effector goal (None, without ``goal_q``: r's terminal
            hand).
        init: ``"retarget"`` or ``"line"`` (:data:`mjcost.plan.options.INIT_METHODS`).
        goal_policy: ``"project"`` or ``"keep"`` for a goal inside the costmap.
        config: CHOMP parameters.
        rng: Enables up to ``n_restarts`` perturbed restarts when CHOMP ends inside the
            costmap; the same generator state gives the same trajectory.
        n_restarts: Restart budget.
        restart_sigma: [rad] scale of the restart perturbation.
        fallback_init: When CHOMP ends inside the costmap, also optimize from the other
            initialisation (line <-> retarget) and keep the better result.
        goal_tolerance: [m] end-effector goal tolerance of the verdict.
        retime_rounds: When the plan enters the costmap or the person at its executed timing
            (slower than the recording, so the person is elsewhere when the arm passes; or
            between waypoints), CHOMP runs again with the costmap where the person is when the
            arm passes each waypoint and a wider clearance band, at most this many times; the
            clearest plan is kept.
    """

    q_start: npt.ArrayLike | None
    goal_q: npt.ArrayLike | None
    goal_xyz: npt.ArrayLike | None
    init: str
    goal_policy: str
    config: ChompConfig
    rng: np.random.Generator | None
    n_restarts: int
    restart_sigma: float
    fallback_init: bool
    goal_tolerance: float
    retime_rounds: int


@dataclasses.dataclass(frozen=True, eq=False)
class Optimized:
    """What :func:`optimize_with_restarts` hands on.

    Attributes:
        result: The least penetrating CHOMP result (or the initial trajectory, see
            ``kept_initial``); ``seconds`` and ``evaluations`` count every trial.
        init_used: The initialisation ``result`` started from (``"retarget"`` or ``"line"``).
        restarts: Perturbed restarts run.
        kept_initial: CHOMP penetrated deeper than the initial trajectory, which was kept.
        initial_metrics: :func:`mjcost.plan.metrics.trajectory_metrics` of the initial
            trajectory (the keep-the-initial rule's reference).
    """

    result: ChompResult
    init_used: str
    restarts: int
    kept_initial: bool
    initial_metrics: dict[str, object]


@dataclasses.dataclass(frozen=True, eq=False)
class Reoptimized:
    """What :func:`reoptimize` hands on.

    Attributes:
        result: The CHOMP result of the kept trajectory; ``seconds``, ``evaluations`` and
            ``iterations`` count every round.
        executed: The kept trajectory's timing, checks and verdict.
        rounds: Re-optimization rounds run.
    """

    result: ChompResult
    executed: Executed
    rounds: int


@dataclasses.dataclass(frozen=True, eq=False)
class PlanOutcome:
    """Initial and optimized trajectories with their metrics.

    Attributes:
        times: (n,) [s] the time grid (recording time).
        initial: (n, d) [rad] initial trajectory.
        optimized: (n, d) [rad] CHOMP's result.
        chomp: The optimizer's result (status, log).
        goal: Goal handling details.
        init_method: ``"retarget"`` or ``"line"``.
        init_seconds: Time spent building the initial trajectory (IK) [s].
        metrics: ``{"initial": {...}, "optimized": {...}}`` from
            :func:`mjcost.plan.metrics.trajectory_metrics`, plus status, timing and iteration
            fields.
        verdict: The plan's :class:`mjcost.plan.verdict.PlanStatus` with the reason and numbers.
        timing: The executed timing of ``optimized`` (:mod:`mjcost.plan.timing`).
        limits: The joint limits the plan was judged against.
    """

    times: np.ndarray
    initial: np.ndarray
    optimized: np.ndarray
    chomp: ChompResult
    goal: GoalInfo
    init_method: str
    init_seconds: float
    metrics: dict[str, dict[str, object]]
    verdict: Verdict
    timing: Timing
    limits: JointLimits

    @property
    def success(self) -> bool:
        """The plan succeeded (see :mod:`mjcost.plan.verdict`)."""
        return self.verdict.success


# ---------------------------------------------------------------------- 1. start
def resolve_start(problem: ProblemGeometry, request: PlanRequest) -> np.ndarray:
    """(n,) [rad] the start, after checking the request's options (each bad one raises
    :class:`InvalidParameterError` naming it). A start inside the costmap or the person is
    kept: the verdict then says INFEASIBLE and why."""
    check_init(request.init)
    if request.goal_q is not None and request.goal_xyz is not None:
        raise InvalidParameterError("give goal_q or goal_xyz, not both")
    tol = request.goal_tolerance
    if not (np.isfinite(tol) and tol > 0):
        raise InvalidParameterError(f"goal_tolerance must be > 0 [m], got {tol}")
    if request.retime_rounds < 0:
        raise InvalidParameterError(f"retime_rounds must be >= 0, got {request.retime_rounds}")
    if request.q_start is None:
        return default_start(problem)
    return _check_q(request.q_start, problem, "q_start")


# ---------------------------------------------------------------------- 2. goal
def resolve_goal(problem: ProblemGeometry, request: PlanRequest, q_start: np.ndarray) -> GoalInfo:
    """The goal: ``goal_q`` as given, or the goal IK of ``goal_xyz`` (default r's terminal
    hand) by :func:`mjcost.plan.goals.goal_from_target`, seeded at the end of r's retargeted
    path (``init="retarget"``) or at the start; a continuous joint's goal angle is taken
    within half a turn of the start (the same pose, no full turn)."""
    if request.goal_q is not None:
        qg = _check_q(request.goal_q, problem, "goal_q")
        inside = problem.costmap_clearance(qg, problem.n - 1) < 0
        return GoalInfo(qg, None, None, inside, False, 0.0, 0.0, inside)
    xyz = request.goal_xyz
    if xyz is None:
        xyz = problem.replay.robot_hand_path(problem.times[-1:])[0]
    xyz = np.asarray(xyz, dtype=float)
    if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
        raise InvalidParameterError(f"goal_xyz must be 3 finite numbers [m], got {xyz}")
    seed = q_start
    if request.init == "retarget":  # seed the goal IK at the end of r's retargeted path
        seed = path_ik(problem, q_start)[1][-1]
    info = goal_from_target(problem, xyz, seed, policy=request.goal_policy, extra_seeds=(q_start,))
    return dataclasses.replace(info, q=unwrap_towards(info.q, q_start, problem._continuous))


# ---------------------------------------------------------------------- 4. optimize
def optimize_with_restarts(
    problem: ProblemGeometry,
    request: PlanRequest,
    q_start: np.ndarray,
    goal: GoalInfo,
    Q0: np.ndarray,
) -> Optimized:
    """CHOMP from ``Q0`` (n, d) [rad]; while the result penetrates (and neither end nor the
    arm's immovable points sit in the costmap, which no other start can fix): the other
    initialisation (``fallback_init``), then up to ``n_restarts`` smooth perturbations of the
    better start (with ``rng``; noise ~ N(0, sigma² A⁻¹), as CHOMP's HMC variant). The less
    penetrating result is kept, the time and work of every trial counted; a result that
    penetrates deeper than ``Q0`` is replaced by ``Q0`` (never worse than the start without
    saying so)."""
    config = request.config
    result = problem.optimize(Q0, config)
    init_used, base = request.init, Q0
    restarts = 0
    # No restart or other initialisation can clear a fixed end or the immovable points.
    fixed_end = result.status in (Status.START_IN_COSTMAP, Status.GOAL_IN_COSTMAP)
    fixed_end = fixed_end or problem.blocked_by_costmap(1) > 0
    if not result.collision_free and not fixed_end and request.fallback_init:
        # CHOMP is local: a retargeted motion deep inside the costmap can sit in a basin
        # the straight line avoids, and vice versa. Try the other initialisation.
        other = "line" if request.init == "retarget" else "retarget"
        Q1 = initial_trajectory(problem, other, q_start, goal.q, goal.target_m)
        trial = problem.optimize(Q1, config)
        if trial.max_penetration < result.max_penetration:
            init_used, base = other, Q1
        result = keep_less_penetrating(result, trial)
    if request.rng is not None:
        while not fixed_end and not result.collision_free and restarts < request.n_restarts:
            restarts += 1
            noise = smooth_noise(problem, request.rng, request.restart_sigma)
            result = keep_less_penetrating(result, problem.optimize(base + noise, config))
    initial_metrics = trajectory_metrics(problem, Q0)
    initial_pen = max(
        float(initial_metrics["max_penetration_m"]),  # type: ignore[arg-type]
        float(initial_metrics.get("max_body_penetration_m", 0.0)),  # type: ignore[arg-type]
    )
    kept_initial = bool(result.max_penetration > initial_pen)
    if kept_initial:
        result = dataclasses.replace(result, trajectory=Q0.copy(), max_penetration=initial_pen)
    return Optimized(result, init_used, restarts, kept_initial, initial_metrics)


def keep_less_penetrating(best: ChompResult, trial: ChompResult) -> ChompResult:
    """The less penetrating of two CHOMP results (``best`` on a tie), with the time and the
    evaluations of both: the work spent counts either way."""
    kept = trial if trial.max_penetration < best.max_penetration else best
    return dataclasses.replace(
        kept,
        seconds=best.seconds + trial.seconds,
        evaluations=best.evaluations + trial.evaluations,
    )


# ---------------------------------------------------------------------- 6. re-optimize
def reoptimize(
    problem: ProblemGeometry,
    request: PlanRequest,
    goal: GoalInfo,
    optimized: Optimized,
    executed: Executed,
) -> Reoptimized:
    """While the executed trajectory enters the costmap or the person (at most
    ``retime_rounds`` times; never for a kept initial trajectory): CHOMP again from it with
    the costmap and the person where they are when the arm passes each waypoint at the
    executed timing, a clearance band wider by ``_RETIME_EPSILON_GROWTH`` per round and a
    costmap thickened inside the trajectory (dips between waypoints and timing shifts of a
    few mm then stay clear). A round's trajectory is kept when it succeeds or overlaps less
    (:func:`mjcost.plan.executed.worst_overlap`); the work of every round counts."""
    result, cfg, rounds = optimized.result, request.config, 0
    while (
        executed.verdict.status in _REOPTIMIZED
        and rounds < request.retime_rounds
        and not optimized.kept_initial
    ):
        rounds += 1
        cfg = dataclasses.replace(cfg, epsilon=cfg.epsilon * _RETIME_EPSILON_GROWTH)
        moved = problem.with_costmap_at(problem.times[0] + executed.timing.waypoint_times)
        depth = max(2.0 * executed.checks.max_penetration_m, _RETIME_MARGIN)
        moved.costmap_margin = min(rounds * depth, _RETIME_MARGIN_MAX) * _end_taper(problem.n)
        trial = moved.optimize(result.trajectory, cfg)
        result = dataclasses.replace(
            result,
            seconds=result.seconds + trial.seconds,
            evaluations=result.evaluations + trial.evaluations,
            iterations=result.iterations + trial.iterations,
        )
        candidate = time_and_check(problem, trial.trajectory, goal, request.goal_tolerance)
        if candidate.verdict.success or worst_overlap(candidate.checks) < worst_overlap(
            executed.checks
        ):
            executed = candidate
            result = dataclasses.replace(
                result, trajectory=trial.trajectory, log=result.log + trial.log
            )
    return Reoptimized(result, executed, rounds)


def _end_taper(n: int) -> np.ndarray:
    """(n,) 0 at the fixed endpoints rising to 1 over ``_TAPER_WAYPOINTS`` waypoints."""
    k = np.arange(n)
    return np.clip(np.minimum(k, n - 1 - k) / _TAPER_WAYPOINTS, 0.0, 1.0)


# ---------------------------------------------------------------------- 7. verdict
def make_outcome(
    problem: ProblemGeometry,
    request: PlanRequest,
    goal: GoalInfo,
    Q0: np.ndarray,
    optimized: Optimized,
    final: Reoptimized,
    init_seconds: float,
    plan_seconds: float,
) -> PlanOutcome:
    """The :class:`PlanOutcome`: the metrics of the initial and the final trajectory
    (:func:`mjcost.plan.metrics.trajectory_metrics`), the verdict's status and reason, the
    work spent and the timing summary. CHOMP's status says GOAL_IN_COSTMAP when the goal used
    still penetrates (unless the start already does)."""
    result, executed = final.result, final.executed
    Q = result.trajectory
    chomp_status = result.status
    if chomp_status is not Status.START_IN_COSTMAP and goal.still_in_costmap:
        chomp_status = Status.GOAL_IN_COSTMAP
    verdict = executed.verdict
    initial_metrics = {
        **optimized.initial_metrics,
        "status": "INITIAL",
        "plan_time_s": init_seconds,
        "iterations": 0,
        "init": request.init,
    }
    final_metrics = trajectory_metrics(problem, Q)
    final_metrics.update(
        status=verdict.status.name,
        status_message=verdict.reason,
        success=verdict.success,
        chomp_status=chomp_status.name,
        plan_time_s=plan_seconds,
        chomp_time_s=result.seconds,
        iterations=result.iterations,
        evaluations=result.evaluations,
        restarts=optimized.restarts,
        reoptimizations=final.rounds,
        init_used=optimized.init_used,
        kept_initial=optimized.kept_initial,
        **executed.timing.summary(problem.limits),
        limits_source=problem.limits.summary()["limits_source"],
        checks=executed.checks.summary(),
    )
    return PlanOutcome(
        times=problem.times,
        initial=Q0,
        optimized=Q,
        chomp=dataclasses.replace(result, status=chomp_status),
        goal=goal,
        init_method=request.init,
        init_seconds=init_seconds,
        metrics={"initial": initial_metrics, "optimized": final_metrics},
        verdict=verdict,
        timing=executed.timing,
        limits=problem.limits,
    )


def _check_q(q: npt.ArrayLike, problem: ProblemGeometry, name: str) -> np.ndarray:
    """(n,) [rad] ``q`` as finite joint values within the limits (else an error naming
    ``name``, the joint and its limits)."""
    arr = np.asarray(q, dtype=float)
    n = problem.scene.n_arm
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidParameterError(
            f"{name} must be {n} finite joint values [rad], got {arr.tolist()}"
        )
    bad = (arr < problem.lower) | (arr > problem.upper)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        raise InvalidParameterError(
            f"{name}[{k}] = {arr[k]:.4f} rad is outside the joint limits "
            f"[{problem.lower[k]:.4f}, {problem.upper[k]:.4f}]"
        )
    return arr
