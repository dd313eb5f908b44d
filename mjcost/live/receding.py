r"""Receding-horizon CHOMP: replan every frame around a predicted hand, within a time budget.

At each control tick ``now`` the arm is at the commanded configuration ``q`` (velocity ``v``).
:meth:`RecedingPlanner.replan`

1. lays a grid from ``now`` to the arrival time ``max(t_end, now + t_min)`` (``t_min``: 1.5 x
   the time the slowest joint needs at its velocity limit), at most ``max_waypoints`` waypoints;
2. warm-starts from the previous plan resampled on it (shifted by the elapsed time), its first
   waypoint moved onto ``q`` with a smooth blend (on the first call: the plan given to
   :meth:`RecedingPlanner.seed`, else a straight joint-space line);
3. predicts the hand (:class:`mjcost.live.prediction.HandPredictor`) at every waypoint and inflates
   the costmap radius by the prediction's uncertainty, growing with look-ahead, plus a speed
   term: ``reaction_s`` x the hand's speed towards the arm (speed-and-separation monitoring).
   The goal stays reachable: beyond the committed part the prediction is kept off the goal
   (a guess about the future must not close the task's goal and bend the plan into a detour;
   the arm approaches and waits where the committed check stops it), and a hand at rest by
   the goal cannot close it by uncertainty alone;
4. runs covariant CHOMP iterations (:func:`mjcost.plan.chomp.optimize`), at least one, until the
   budget would be exceeded (``TIME_LIMIT``), it converges or it is clear (early stop); CHOMP
   keeps the best feasible trajectory it saw. The obstacle weights carry a penalty across
   ticks (TrajOpt's penalty method, split over the receding horizon): it grows while the new
   plans fail the committed check and shrinks back while they pass, so a plan the smoothness
   term holds inside the sphere is pushed around it instead of parking the arm behind it;
5. checks the part of the plan the arm commits to (the first ``commit_s`` seconds, at every
   control tick) against the static obstacles and the predicted sphere inflated by the
   estimate's own uncertainty (``sigma0``) and the speed term (the growing part of the
   inflation is CHOMP's soft margin); when it penetrates (and does not lead out of a sphere the arm is already in), the
   previous plan is used if it is clear, else a **safe fallback**: retreat along the gradient
   of CHOMP's obstacle potential at ``q`` (the sphere and the static obstacles) when the arm is
   within the clearance band of the sphere, or stop;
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
from mjcost.plan.chomp import chomp_potential, optimize
from mjcost.plan.chomp_types import ChompConfig, FieldDistances
from mjcost.plan.planner import PlanningProblem
from mjcost.sim.distance import PointFrames

__all__ = [
    "Fallback",
    "MotionLimits",
    "RecedingPlanner",
    "Replan",
    "StreamConfig",
    "limit_step",
]

# [m] the inflated sphere stays this far short of the goal configuration's body points.
_GOAL_MARGIN = 0.002
# [m] smallest radius of the sphere beyond the committed part when it is shrunk off the goal.
_MIN_RADIUS = 0.01


@dataclasses.dataclass(frozen=True, eq=False)
class MotionLimits:
    """Per-joint limits of the commanded motion.

    Attributes:
        lower: (d,) [rad] position lower limits (``-inf``: a continuous joint).
        upper: (d,) [rad] position upper limits (``inf``).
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
        # positions may be +-inf (continuous joints); the derivative limits must be finite
        if (
            any(a.shape != d or a.ndim != 1 for a in arrs)
            or not all(np.all(np.isfinite(a)) for a in arrs[2:])
            or any(np.any(np.isnan(a)) for a in arrs[:2])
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
        prediction_radius: [m] inflated radius there (speed term included).
        speed_margin_m: [m] the speed term: ``reaction_s`` x the hand's speed towards the arm.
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
    speed_margin_m: float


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
        self._body: np.ndarray | None = None  # (25, 3) [m] the person's latest tracked pose
        self._penalty = 1.0  # costmap weight factor carried across ticks (see _costmap_config)
        self._goal_points: np.ndarray | None = None  # (P, 3) body points at the goal

    def observe_body(self, joints: npt.ArrayLike, valid: npt.ArrayLike) -> None:
        """Keep the person's latest tracked pose (25, 3) [m] (untracked joints keep their last
        position): the body the plans and the committed check keep out of, held over the
        horizon (its motion is covered by ``[human] body_margin``)."""
        j = np.asarray(joints, dtype=float)
        ok = np.asarray(valid, dtype=bool) & np.all(np.isfinite(j), axis=-1)
        if self._body is None:
            if not ok.any():
                return
            self._body = np.where(ok[:, None], j, j[ok].mean(axis=0))
        else:
            self._body = np.where(ok[:, None], j, self._body)

    def _body_at(self, n: int) -> np.ndarray | None:
        """(n, 25, 3) [m] the held pose (None before any frame: the problem's first pose)."""
        return None if self._body is None else np.broadcast_to(self._body, (n, *self._body.shape))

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

    def _goal_body_points(self) -> np.ndarray:
        """(P, 3) [m] the body points at the goal configuration (computed once)."""
        if self._goal_points is None:
            self._goal_points = self.problem.distance.frames(self.goal_q[None]).positions[0]
        return self._goal_points

    def _goal_room(self, centres: np.ndarray) -> np.ndarray:
        """(n,) [m] how far spheres of the costmap radius at ``centres`` (n, 3) stay off the goal
        configuration's body points, less ``_GOAL_MARGIN`` (< 0: the sphere covers the goal)."""
        gap = self._goal_body_points()[None] - centres[:, None]  # (n, P, 3)
        d = np.linalg.norm(gap, axis=-1) - self.problem.point_radii - self.problem.radius
        return d.min(axis=1) - _GOAL_MARGIN

    def _off_goal(self, centres: np.ndarray) -> np.ndarray:
        """(n, 3) [m] each displacement from ``centres[0]`` (the hand as estimated now)
        shortened so the sphere stops ``_GOAL_MARGIN`` short of the goal's body points, unless
        the sphere covers them already now."""
        reach = self.problem.point_radii + self.problem.radius + _GOAL_MARGIN  # (P,) [m]
        c0 = centres[0]
        u = centres - c0  # (n, 3) [m] predicted displacements
        a = c0 - self._goal_body_points()  # (P, 3)
        uu = np.einsum("ij,ij->i", u, u)[:, None]  # (n, 1)
        b = u @ a.T  # (n, P)
        c = np.einsum("ij,ij->i", a, a) - reach**2  # (P,) > 0 where the goal is clear now
        disc = b * b - uu * c[None]
        with np.errstate(invalid="ignore", divide="ignore"):
            # first crossing of the sphere surface along the displacement, as a fraction of it
            hit = (-b - np.sqrt(np.maximum(disc, 0.0))) / uu
        closes = (c[None] > 0) & (b < 0) & (disc > 0) & (uu > 1e-18)
        f = np.minimum(1.0, np.where(closes, hit, np.inf).min(axis=1))  # (n,)
        return c0 + np.maximum(f, 0.0)[:, None] * u

    def _speed_term(self, q: np.ndarray, pred: Prediction) -> float:
        """[m] ``reaction_s`` x the hand's speed towards the arm: its velocity along the way
        from the hand to the arm's nearest body point at ``q`` (a hand moving away or past
        threatens nothing)."""
        pos = self.problem.distance.frames(q[None]).positions[0]  # (P, 3) [m]
        gap = pos - pred.centres[0]
        dist = np.linalg.norm(gap, axis=1)
        j = int(np.argmin(dist - self.problem.point_radii))
        towards = float(pred.velocity @ gap[j]) / max(float(dist[j]), 1e-9)  # [m/s]
        return self.predictor.config.reaction_s * max(towards, 0.0)

    def _sphere(self, pred: Prediction, keep: int, speed_m: float) -> Prediction:
        """The predicted sphere CHOMP plans against, with the goal kept reachable: the goal
        is the task's (already clear) request, and a guess about the future must not close it.

        * The first ``keep`` waypoints (the committed part) get the prediction as it is, with
          the uncertainty part of the inflation capped by the goal's room, plus the speed term
          ``speed_m`` (:meth:`_speed_term`): a hand at rest next to the goal must not close it
          by uncertainty alone; a hand moving at the arm may.
        * Beyond them, each predicted displacement is shortened so the sphere stops short of
          the goal (:meth:`_off_goal`; a hand that does go over the goal is seen doing so), and
          where the sphere still covers the goal its radius is shrunk off it. A plan whose far
          end is held inside a sphere that covers the goal is bent into a detour by CHOMP,
          while the arm only needs to approach and wait where the committed check stops it.
        """
        centres = pred.centres.copy()
        if keep < len(centres):  # the committed check's ticks are all kept
            centres[keep:] = self._off_goal(pred.centres)[keep:]
        room = self._goal_room(centres)
        inflation = np.minimum(pred.inflation + speed_m, room)
        inflation[:keep] = np.minimum(pred.inflation, np.maximum(room, 0.0))[:keep] + speed_m
        inflation = np.maximum(inflation, _MIN_RADIUS - self.problem.radius)
        return dataclasses.replace(pred, centres=centres, inflation=inflation)

    def _costmap_config(self) -> ChompConfig:
        """CHOMP's parameters with the obstacle weights (the costmap's and the static
        obstacles', which the committed check also guards) times the carried penalty.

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
        weights = {name: c.weight(name) * self._penalty for name in ("costmap", "static")}
        return dataclasses.replace(c, obstacle_weights=tuple(weights.items()))

    def _update_penalty(self, clear: bool) -> None:
        c = self.config.chomp
        top = c.penalty_growth**c.max_penalty_increases
        grown = self._penalty / c.penalty_growth if clear else self._penalty * c.penalty_growth
        self._penalty = float(np.clip(grown, 1.0, top))

    def _fields(
        self, Q: np.ndarray, centres: np.ndarray, radii: npt.ArrayLike
    ) -> tuple[PointFrames, dict[str, FieldDistances]]:
        """Body-point frames of ``Q`` (k, d) and their distances to the predicted sphere
        (``centres`` (k, 3), ``radii`` [m]) and to the static obstacles."""
        frames = self.problem.distance.frames(Q)
        grow = np.asarray(radii, dtype=float) - self.problem.radius
        body = self._body_at(len(Q))
        fields = self.problem.fields(frames.positions, hand=centres, inflation=grow, body=body)
        return frames, fields

    def _penetration(self, Q: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(k,) [m] deepest penetration per configuration of the (inflated) predicted sphere or
        a static obstacle (the pedestal, a table: CHOMP avoids them, and so must a plan that is
        used or a fallback that is taken)."""
        _, fields = self._fields(Q, centres, radii)
        d = np.min([f.distance.min(axis=1) for f in fields.values()], axis=0)
        return np.maximum(-d, 0.0)

    def _retreat(self, q: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray | None:
        """A target one tick away along the descent of CHOMP's obstacle potential (the
        predicted sphere and the static obstacles, weighted as in CHOMP), or None when clear
        of the clearance band (then stopping is safe)."""
        chomp = self.config.chomp
        eps = chomp.epsilon
        frames, fields = self._fields(q[None], centre[None], [radius])
        near = min(float(fields[k].distance.min()) for k in ("costmap", "person") if k in fields)
        if near > eps:
            return None
        g = np.zeros_like(q)
        for name, field in fields.items():
            _, dc = chomp_potential(field.distance, eps)  # (1, P)
            push = chomp.weight(name) * dc[..., None] * field.normal
            g += self.problem.distance.apply_jacobian_transpose(frames, push)[0]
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
        ahead = times - now
        # the waypoints up to the first one at or past commit_s keep the full sphere
        keep = min(n, int(np.searchsorted(ahead, cfg.commit_s - 1e-9)) + 1)
        raw = self.predictor.predict(now, times, cfg.horizon_s)
        speed_m = self._speed_term(q, raw)
        pred = self._sphere(raw, keep, speed_m)
        radius = self.problem.radius
        chomp = self._costmap_config()
        evaluate = self.problem.evaluator(
            chomp, hand=pred.centres, inflation=pred.inflation, body=self._body_at(n)
        )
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
        # The committed check, at every tick of the first commit_s (the waypoints can be further
        # apart than the hand moves in between), against the predicted sphere inflated by its
        # guard: sigma0 (capped by the goal's room) and the speed term. The growing part of the
        # inflation is CHOMP's soft margin; demanding it as a hard limit could park the arm for
        # good wherever every way on touches it.
        ticks = now + cfg.dt * np.arange(max(2, int(np.ceil(cfg.commit_s / cfg.dt - 1e-9)) + 1))
        ticks = np.minimum(ticks, times[-1])
        watch = self._sphere(self.predictor.predict(now, ticks, cfg.horizon_s), len(ticks), 0.0)
        radii = radius + np.minimum(watch.inflation, self.predictor.config.sigma0_m) + speed_m

        def committed(Q: np.ndarray) -> np.ndarray:
            path = interpolate_joints(times, Q, ticks, "linear")
            return self._penetration(path, watch.centres, radii)

        pen = committed(optimized)
        start_pen, commit_pen = float(pen[0]), float(pen[1:].max())
        feasible = commit_pen <= 0.0 or commit_pen < start_pen  # clear, or leading out
        self._update_penalty(commit_pen <= 0.0)
        fallback = Fallback.NONE
        ok = result.status is not Status.FAILED
        if ok:  # the next warm start, used or not: the optimization carries on across ticks
            self._prev = (times, optimized)
        if not (feasible and ok):
            if self._prev is not None and float(committed(Q0)[1:].max()) <= 0.0:
                fallback, plan = Fallback.PREVIOUS, Q0
            else:
                step = self._retreat(q, watch.centres[1], radius + float(watch.inflation[1]))
                fallback = Fallback.STOP if step is None else Fallback.RETREAT
                plan = None if step is None else step
        if plan is None:
            target = q.copy()
        elif plan.ndim == 1:
            target = plan
            plan = Q0
        else:
            target = interpolate_joints(times, plan, [now + cfg.dt], "linear")[0]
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
            prediction_centre=watch.centres[-1],
            prediction_radius=float(radius + watch.inflation[-1] + speed_m),
            speed_margin_m=speed_m,
        )
