r"""Receding-horizon CHOMP: replan every frame around a predicted hand, within a time budget.

At each control tick ``now`` the arm is at the commanded configuration ``q`` (velocity ``v``).
:meth:`RecedingPlanner.replan`

1. lays a grid from ``now`` to the arrival time ``max(t_end, now + t_min)`` (``t_min``: 1.5 x
   the time the slowest joint needs at its velocity limit), at most ``max_waypoints`` waypoints;
2. warm-starts from the previous plan resampled on it (shifted by the elapsed time), its first
   waypoint moved onto ``q`` with a smooth blend (on the first call: the plan given to
   :meth:`RecedingPlanner.seed`, else a straight joint-space line);
3. predicts the hand (:class:`mjcost.live.prediction.HandPredictor`) at every waypoint and inflates
   the costmap radius by the prediction's uncertainty, growing with look-ahead;
4. runs covariant CHOMP iterations (:func:`mjcost.plan.chomp.optimize`), at least one, until the
   budget would be exceeded (``TIME_LIMIT``), it converges or it is clear (early stop); CHOMP
   keeps the best feasible trajectory it saw. The costmap weight carries a penalty across
   ticks (TrajOpt's penalty method, split over the receding horizon): it grows while the new
   plans fail the committed check and shrinks back while they pass, so a plan the smoothness
   term holds inside the sphere is pushed around it instead of parking the arm behind it;
5. checks the part of the plan the arm commits to (the first ``commit_s`` seconds) against the
   predicted sphere inflated by the estimate's own uncertainty (``sigma0``; the growing part of
   the inflation is CHOMP's soft margin); when it penetrates (and does not lead out of a sphere the arm is already
   in), the previous plan is used if it is clear, else a **safe fallback**: retreat along the
   gradient of the costmap potential at ``q`` when the arm is within the clearance band, or
   stop;
6. turns the plan into the next command with :func:`limit_step`: the commanded configuration
   moves by at most the velocity limit and changes its velocity by at most the acceleration
   limit per tick, so nothing ever jumps.

Joint velocity/acceleration limits are a parameter (:class:`MotionLimits`);
:func:`motion_limits` reads them from the arm (:mod:`mjcost.sim.limits`).
"""

from __future__ import annotations

import dataclasses
import enum
import time

import numpy as np
import numpy.typing as npt

from irl.status import Status
from mjcost.check.playback import interpolate_joints
from mjcost.errors import InvalidParameterError
from mjcost.live.config import StreamConfig
from mjcost.live.prediction import HandPredictor, Prediction, Track
from mjcost.plan.chomp import ChompConfig, chomp_potential, optimize
from mjcost.plan.planner import PlanningProblem, sphere_distance_only

__all__ = [
    "Fallback",
    "MotionLimits",
    "RecedingPlanner",
    "Replan",
    "StreamConfig",
    "limit_step",
]

# The Panda's joint velocity [rad/s] and acceleration [rad/s^2] limits (Franka datasheet).
# [m] the inflated sphere stays this far short of the goal configuration's body points.
_GOAL_MARGIN = 0.002


@dataclasses.dataclass(frozen=True, eq=False)
class MotionLimits:
    """Per-joint limits of the commanded motion.

    Attributes:
        lower: (d,) [rad] position lower limits.
        upper: (d,) [rad] position upper limits.
        velocity: (d,) [rad/s] speed limits.
        acceleration: (d,) [rad/s^2] acceleration limits.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def __post_init__(self) -> None:
        arrs = [np.asarray(getattr(self, k), dtype=float) for k in ("lower", "upper")]
        arrs += [np.asarray(getattr(self, k), dtype=float) for k in ("velocity", "acceleration")]
        d = arrs[0].shape
        if any(a.shape != d or a.ndim != 1 for a in arrs) or not all(
            np.all(np.isfinite(a)) for a in arrs
        ):
            raise InvalidParameterError(
                "MotionLimits arrays must be finite and of one shape (d,), got "
                + ", ".join(str(a.shape) for a in arrs)
            )
        if np.any(arrs[2] <= 0) or np.any(arrs[3] <= 0) or np.any(arrs[0] >= arrs[1]):
            raise InvalidParameterError(
                "MotionLimits need velocity > 0, acceleration > 0 and lower < upper"
            )
        for k, a in zip(("lower", "upper", "velocity", "acceleration"), arrs, strict=True):
            object.__setattr__(self, k, a)


def motion_limits(problem: PlanningProblem) -> MotionLimits:
    """The command limits of the problem's arm: position from the joint ranges, velocity and
    acceleration from :mod:`mjcost.sim.limits` (the arm model's ``mjcost_*_limit`` fields, with any
    task or command-line overrides the problem was built with).

    Raises:
        InvalidParameterError: A joint without a finite velocity or acceleration limit (a
            streamed command needs both; give them in the arm MJCF or ``[robot]``).
    """
    lim = problem.limits
    lo, hi = problem.scene.joint_limits[:, 0], problem.scene.joint_limits[:, 1]
    for name in ("velocity", "acceleration"):
        a = getattr(lim, name)
        if not np.all(np.isfinite(a)):
            bad = [n for n, v in zip(lim.names, a, strict=True) if not np.isfinite(v)]
            raise InvalidParameterError(
                f"streaming needs a finite {name} limit for every joint; none for "
                f"{', '.join(bad)} (set mjcost_{name}_limit in the arm MJCF or "
                f"robot.{name}_limit in the task file)"
            )
    return MotionLimits(lower=lo, upper=hi, velocity=lim.velocity, acceleration=lim.acceleration)


def limit_step(
    q: np.ndarray, v: np.ndarray, target: np.ndarray, dt: float, limits: MotionLimits
) -> tuple[np.ndarray, np.ndarray]:
    """The next command towards ``target`` within the velocity and acceleration limits.

    Args:
        q: (d,) [rad] current command.
        v: (d,) [rad/s] its velocity (last step's).
        target: (d,) [rad] where the plan wants the arm after ``dt``.
        dt: [s] control period.
        limits: The limits.

    Returns:
        ``(q_next, v_next)``: ``v_next`` is the wanted velocity clipped to ``± v_max``, to the
        speed from which the joint can still brake before its position limit, and to
        ``v ± a dt``; ``q_next = q + v_next dt``.
    """
    want = (target - q) / dt
    a = limits.acceleration * dt  # (d,) [rad/s] velocity change per tick
    acc = limits.acceleration

    def brake(room: np.ndarray) -> np.ndarray:
        # largest speed u with u^2 / (2 acc) + u dt <= room, which bounds the distance that
        # braking by a per tick covers: the joint can still stop before its limit
        return -a + np.sqrt(a * a + 2.0 * acc * np.maximum(room, 0.0))

    hi = np.minimum(limits.velocity, brake(limits.upper - q))
    lo = np.maximum(-limits.velocity, -brake(q - limits.lower))
    v_next = np.clip(np.clip(want, lo, hi), v - a, v + a)
    q_next = np.clip(q + v_next * dt, limits.lower, limits.upper)
    return q_next, (q_next - q) / dt


class Fallback(enum.Enum):
    """What was commanded when the new plan was not used."""

    NONE = "the new plan"
    PREVIOUS = "the new plan penetrated the predicted sphere: the previous plan, still clear"
    RETREAT = "no clear plan: retreat along the costmap gradient"
    STOP = "no clear plan: decelerate to a stop"


@dataclasses.dataclass(frozen=True, eq=False)
class Replan:
    """One replanning step.

    Attributes:
        time: [s] ``now``.
        times: (n,) [s] the plan's grid.
        plan: (n, d) [rad] the plan (the one used next time as warm start).
        target: (d,) [rad] where the plan wants the arm one tick later (before limiting).
        status: CHOMP's status.
        iterations: CHOMP iterations run.
        seconds: Wall time of the replan [s].
        fallback: What was commanded instead of the new plan, if anything.
        commit_penetration_m: [m] deepest penetration of the predicted sphere over the committed
            part of the new plan.
        track: The hand estimate this rests on.
        prediction_centre: (3,) [m] predicted centre at the look-ahead ``commit_s``.
        prediction_radius: [m] inflated radius there.
    """

    time: float
    times: np.ndarray
    plan: np.ndarray
    target: np.ndarray
    status: Status
    iterations: int
    seconds: float
    fallback: Fallback
    commit_penetration_m: float
    track: Track
    prediction_centre: np.ndarray
    prediction_radius: float


class RecedingPlanner:
    """Replans a trajectory to a fixed goal every tick (see the module docstring).

    Args:
        problem: The scene, body points, static SDF and costmap radius (its own time grid and
            hand track, which know the future, are not used).
        goal_q: (d,) [rad] goal configuration.
        t_end: [s] the arrival time the plan aims for (the clip's end).
        predictor: The hand predictor the caller feeds with frames.
        config: Planner parameters.
        limits: Joint limits (default: :func:`motion_limits`).
    """

    def __init__(
        self,
        problem: PlanningProblem,
        goal_q: npt.ArrayLike,
        t_end: float,
        predictor: HandPredictor,
        config: StreamConfig | None = None,
        limits: MotionLimits | None = None,
    ) -> None:
        self.problem = problem
        self.config = StreamConfig() if config is None else config
        self.limits = motion_limits(problem) if limits is None else limits
        self.goal_q = np.asarray(goal_q, dtype=float)
        if self.goal_q.shape != self.limits.velocity.shape:
            raise InvalidParameterError(
                f"goal_q must have shape {self.limits.velocity.shape}, got {self.goal_q.shape}"
            )
        self.t_end = float(t_end)
        self.predictor = predictor
        self._prev: tuple[np.ndarray, np.ndarray] | None = None  # (times, plan)
        self._penalty = 1.0  # costmap weight factor carried across ticks (see _costmap_config)
        self._goal_points: np.ndarray | None = None  # (P, 3) body points at the goal

    def seed(self, times: npt.ArrayLike, plan: npt.ArrayLike) -> None:
        """Use ``plan`` (n, d) [rad] on ``times`` (n,) [s] as the first warm start."""
        self._prev = (np.asarray(times, dtype=float), np.asarray(plan, dtype=float))

    # ------------------------------------------------------------------ budget
    def iteration_seconds(self, q: npt.ArrayLike, repeats: int = 3) -> float:
        """[s] measured cost of one CHOMP iteration on a plan of ``max_waypoints``."""
        n = self.config.max_waypoints
        s = np.linspace(0.0, 1.0, n)[:, None]
        Q = (1 - s) * np.asarray(q, dtype=float) + s * self.goal_q
        hand = np.tile(self.problem.hand[0], (n, 1))  # where the sphere is does not matter
        evaluate = self.problem.evaluator(self.config.chomp, hand=hand)
        best = np.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            ev = evaluate(Q)
            ev.jacobian_transpose(ev.positions)
            best = min(best, time.perf_counter() - t0)
        return float(best)

    def check_budget(self, q: npt.ArrayLike) -> float:
        """Raise when the budget cannot fit one iteration; returns the iteration cost [s].

        Raises:
            InvalidParameterError: ``budget_ms`` (``--budget-ms``) is below one iteration.
        """
        it = self.iteration_seconds(q)
        if self.config.budget_ms * 1e-3 < it:
            raise InvalidParameterError(
                f"budget_ms (--budget-ms) = {self.config.budget_ms:g} ms is less than one CHOMP "
                f"iteration on {self.config.max_waypoints} waypoints takes here "
                f"({it * 1e3:.2f} ms); give --budget-ms {np.ceil(it * 2e3):g} or more"
            )
        return it

    # ------------------------------------------------------------------ planning
    def _min_time(self, q: np.ndarray) -> float:
        need = float(np.max(np.abs(self.goal_q - q) / self.limits.velocity))
        return max(2.0 * self.config.dt, 1.5 * need)

    def _warm_start(self, times: np.ndarray, q: np.ndarray) -> np.ndarray:
        if self._prev is None:
            s = ((times - times[0]) / (times[-1] - times[0]))[:, None]
            Q = (1 - s) * q + s * self.goal_q
        else:
            pt, pq = self._prev
            Q = interpolate_joints(pt, pq, times, "linear")
            w = np.clip(1.0 - (times - times[0]) / self.config.blend_s, 0.0, 1.0)
            w = w * w * (3 - 2 * w)
            Q = Q + w[:, None] * (q - Q[0])
        Q[0], Q[-1] = q, self.goal_q
        return np.clip(Q, self.limits.lower, self.limits.upper)

    def _goal_capped(self, pred: Prediction) -> np.ndarray:
        """(n,) inflation capped so the inflated sphere never swallows the goal itself: the
        goal is the task's (already clear) request; the inflation guards the way there."""
        if self._goal_points is None:
            self._goal_points = self.problem.distance.frames(self.goal_q[None]).positions[0]
        gap = self._goal_points[None] - pred.centres[:, None]  # (n, P, 3)
        d = np.linalg.norm(gap, axis=-1) - self.problem.point_radii - self.problem.radius
        room = np.maximum(d.min(axis=1) - _GOAL_MARGIN, 0.0)  # (n,) [m]
        return np.minimum(pred.inflation, room)

    def _costmap_config(self) -> ChompConfig:
        """CHOMP's parameters with the costmap weight times the carried penalty.

        Within one run CHOMP raises its obstacle weights when it converges inside a field (the
        penalty method of TrajOpt), but a tick runs a few iterations only and starts again at
        penalty 1: a plan held inside the predicted sphere by the smoothness term stays there
        tick after tick and the arm parks behind it. The receding optimization is one
        optimization split into ticks, so its penalty is too: every tick whose new plan fails
        the committed check multiplies it by ``penalty_growth`` (at most
        ``penalty_growth ** max_penalty_increases``), every clear one divides it back.
        """
        c = self.config.chomp
        if self._penalty == 1.0:
            return c
        weights = dict(c.obstacle_weights)
        weights["costmap"] = c.weight("costmap") * self._penalty
        return dataclasses.replace(c, obstacle_weights=tuple(weights.items()))

    def _update_penalty(self, clear: bool) -> None:
        c = self.config.chomp
        top = c.penalty_growth**c.max_penalty_increases
        grown = self._penalty / c.penalty_growth if clear else self._penalty * c.penalty_growth
        self._penalty = float(np.clip(grown, 1.0, top))

    def _penetration(self, Q: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(k,) [m] deepest penetration of the (inflated) predicted sphere per configuration."""
        pos = self.problem.distance.frames(Q).positions
        d = sphere_distance_only(pos, self.problem.point_radii, centres, radii).distance
        return np.maximum(-d.min(axis=1), 0.0)

    def _retreat(self, q: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray | None:
        """A target one tick away along the costmap potential's descent, or None when clear
        of the clearance band (then stopping is safe)."""
        eps = self.config.chomp.epsilon
        frames = self.problem.distance.frames(q[None])
        field = sphere_distance_only(
            frames.positions, self.problem.point_radii, centre[None], radius
        )
        if float(field.distance.min()) > eps:
            return None
        _, dc = chomp_potential(field.distance, eps)  # (1, P)
        g = self.problem.distance.apply_jacobian_transpose(frames, dc[..., None] * field.normal)
        g = g[0]
        scale = float(np.max(np.abs(g) / self.limits.velocity))
        if scale < 1e-12:
            return None
        return q - g / scale * self.config.dt  # the fastest joint at its velocity limit

    def replan(self, now: float, q: npt.ArrayLike) -> Replan:
        """Plan from the command ``q`` at ``now`` and return the step (see the module)."""
        t0 = time.perf_counter()
        cfg = self.config
        q = np.asarray(q, dtype=float)
        t_arr = max(self.t_end, now + self._min_time(q))
        span = t_arr - now
        n = int(np.clip(round(span / cfg.dt) + 1, 3, cfg.max_waypoints))
        times = now + np.linspace(0.0, span, n)
        Q0 = self._warm_start(times, q)
        pred = self.predictor.predict(now, times, cfg.horizon_s)
        pred = dataclasses.replace(pred, inflation=self._goal_capped(pred))
        radius = self.problem.radius
        chomp = self._costmap_config()
        evaluate = self.problem.evaluator(chomp, hand=pred.centres, inflation=pred.inflation)
        left = cfg.budget_ms * 1e-3 - (time.perf_counter() - t0)
        result = optimize(
            Q0,
            evaluate,
            span / (n - 1),
            self.limits.lower,
            self.limits.upper,
            chomp,
            time_limit=max(0.75 * left - 1e-3, 0.0),  # headroom for the checks, preemption
        )
        optimized = result.trajectory
        plan: np.ndarray | None = optimized
        ahead = times - now
        rows = slice(0, max(2, int(np.searchsorted(ahead, cfg.commit_s, side="right"))))
        # The hard check uses the estimate's own uncertainty (sigma0) only: the growing part of
        # the inflation is CHOMP's soft margin. Demanding it as a hard limit could park the arm
        # for good wherever every way on touches the inflated sphere.
        radii = radius + np.minimum(pred.inflation[rows], self.predictor.config.sigma0_m)
        pen = self._penetration(optimized[rows], pred.centres[rows], radii)
        start_pen, commit_pen = float(pen[0]), float(pen[1:].max())
        feasible = commit_pen <= 0.0 or commit_pen < start_pen  # clear, or leading out
        self._update_penalty(commit_pen <= 0.0)
        fallback = Fallback.NONE
        ok = result.status is not Status.FAILED
        if ok:  # the next warm start, used or not: the optimization carries on across ticks
            self._prev = (times, optimized)
        if not (feasible and ok):
            prev_pen = self._penetration(Q0[rows], pred.centres[rows], radii)
            if self._prev is not None and float(prev_pen[1:].max()) <= 0.0:
                fallback, plan = Fallback.PREVIOUS, Q0
            else:
                step = self._retreat(q, pred.centres[1], radius + float(pred.inflation[1]))
                fallback = Fallback.STOP if step is None else Fallback.RETREAT
                plan = None if step is None else step
        if plan is None:
            target = q.copy()
        elif plan.ndim == 1:
            target = plan
            plan = Q0
        else:
            target = interpolate_joints(times, plan, [now + cfg.dt], "linear")[0]
        k = int(np.argmin(np.abs(ahead - cfg.commit_s)))
        return Replan(
            time=float(now),
            times=times,
            plan=Q0 if plan is None else plan,
            target=target,
            status=result.status,
            iterations=result.iterations,
            seconds=time.perf_counter() - t0,
            fallback=fallback,
            commit_penetration_m=commit_pen,
            track=pred.track,
            prediction_centre=pred.centres[k],
            prediction_radius=float(radius + pred.inflation[k]),
        )
