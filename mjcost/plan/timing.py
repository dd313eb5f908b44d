"""Executed timing of a planned path under the arm's velocity, acceleration and jerk limits.

CHOMP optimizes waypoints on the recording's time grid; a real arm must start and stop at rest
and may not move faster than its limits (:mod:`mjcost.sim.limits`). :func:`time_parameterize` keeps
the recording's pace wherever the arm can follow it and slows down where it cannot:

1. the waypoints become a geometric path ``p(s)`` (toppra's cubic ``SplineInterpolator``) whose
   parameter ``s`` is the recording's time since the first waypoint, so ``ṡ = 1`` is the
   recording's pace;
2. toppra (time-optimal path parameterization by reachability analysis) gives the fastest
   rest-to-rest profile ``ṡ(s)`` under the joint velocity and acceleration limits (times
   ``margin``);
3. the executed profile is ``min(ṡ_toppra, 1)``: never faster than the recording (the person moves
   on the recording's clock), slower where the limits ask for it;
4. the executed trajectory is the cubic spline through ``p(s)`` at the profile's grid times with
   zero velocity at both ends; its peak velocity, acceleration and jerk are computed exactly
   from the spline's pieces (:meth:`Timing.peaks`), and if any exceeds a limit the whole timing
   is stretched
   uniformly by the factor that brings it within (velocity scales as 1/k, acceleration 1/k²,
   jerk 1/k³), so the result respects every limit by construction and by check.

The stretch factor is the executed duration over the recording's duration (≥ 1).
"""

from __future__ import annotations

import dataclasses
import functools
import logging

import numpy as np
import numpy.typing as npt
import scipy.interpolate
import toppra
import toppra.algorithm
import toppra.constraint

from mjcost.errors import InvalidParameterError
from mjcost.sim.limits import JointLimits

__all__ = ["Timing", "time_parameterize", "DEFAULT_MARGIN", "CHECK_SAMPLES_PER_INTERVAL"]

_log = logging.getLogger(__name__)
# toppra logs every solve at INFO ("Select solver seidel"); the CLI runs at INFO.
logging.getLogger("toppra").setLevel(logging.WARNING)

#: toppra plans with the limits times this factor; the check uses the limits themselves.
DEFAULT_MARGIN = 0.95
#: Dense samples per waypoint interval of the recording grid for the executed-timing checks.
CHECK_SAMPLES_PER_INTERVAL = 4
# toppra gridpoints per waypoint interval (its FAQ suggests 2 for quality; 1 halves the time
# and the check-and-stretch step below keeps every limit either way).
_GRID_PER_INTERVAL = 1
# Relative slack added to the uniform stretch so the rescaled timing is strictly within limits.
_STRETCH_SLACK = 1e-3


@dataclasses.dataclass(frozen=True, eq=False)
class Timing:
    """An executed timing of a path.

    Attributes:
        spline: ``q(t)`` [rad], t [s] from 0 to ``duration_s`` (scipy ``CubicSpline``).
        waypoint_times: (n,) [s] when the arm passes each planned waypoint.
        duration_s: [s] executed duration.
        recording_duration_s: [s] the waypoints' duration on the recording's clock.
        method: ``"toppra"``, ``"recording"`` (no velocity/acceleration limits) or
            ``"uniform"`` (toppra found no profile; the recording's pace stretched).
        check_step_s: [s] spacing of the dense check grid (:meth:`dense`).
    """

    spline: scipy.interpolate.CubicSpline
    waypoint_times: np.ndarray
    duration_s: float
    recording_duration_s: float
    method: str
    check_step_s: float

    @property
    def stretch(self) -> float:
        """Executed duration / recording duration (≥ 1: the plan takes longer)."""
        return self.duration_s / max(self.recording_duration_s, 1e-12)

    def dense(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(t (T,), q (T, d), qd (T, d), qdd (T, d))`` on the dense check grid [s, rad, ...]."""
        count = max(int(np.ceil(self.duration_s / self.check_step_s)), 1) + 1
        t = np.linspace(0.0, self.duration_s, count)
        return t, self.spline(t), self.spline(t, 1), self.spline(t, 2)

    def check_times(self, person_moves_s: float) -> np.ndarray:
        """(T,) [s] the executed-timing check grid: every ``check_step_s`` while the person
        moves (the first ``person_moves_s`` seconds), and ``CHECK_SAMPLES_PER_INTERVAL``
        samples per waypoint interval of the path as the arm executes it; so between two
        samples neither the person nor the arm moves more than a quarter of a waypoint
        interval's worth, and a timing stretched k times costs no k times more samples."""
        clip = float(np.clip(person_moves_s, self.recording_duration_s, self.duration_s))
        count = max(int(np.ceil(clip / self.check_step_s)), 1) + 1
        person = np.linspace(0.0, clip, count)
        w = self.waypoint_times  # (n,)
        u = np.linspace(0.0, len(w) - 1, CHECK_SAMPLES_PER_INTERVAL * (len(w) - 1) + 1)
        arm = np.interp(u, np.arange(len(w)), w)
        t = np.union1d(person, arm)
        return np.union1d(t[t <= self.duration_s], [0.0, self.duration_s])

    def peaks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(d,) largest |velocity|, |acceleration|, |jerk| of each joint, exactly: on each cubic
        piece the acceleration is linear (extremes at the knots), the velocity quadratic
        (extremes at the knots or where the acceleration crosses zero), the jerk constant."""
        sp = self.spline
        c = sp.c  # (4, pieces, d): c0 x^3 + c1 x^2 + c2 x + c3 on each piece
        h = np.diff(sp.x)[:, None]  # (pieces, 1)
        acc = np.abs(sp(sp.x, 2)).max(axis=0)
        vel = np.abs(sp(sp.x, 1)).max(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            x = -c[1] / (3.0 * c[0])  # where the acceleration crosses zero
        inside = np.isfinite(x) & (x > 0) & (x < h)
        x = np.where(inside, x, 0.0)
        v_mid = np.where(inside, 3 * c[0] * x**2 + 2 * c[1] * x + c[2], 0.0)
        vel = np.maximum(vel, np.abs(v_mid).max(axis=0))
        jerk = np.abs(6.0 * c[0]).max(axis=0)
        return vel, acc, jerk

    def ratios(self, limits: JointLimits) -> dict[str, float]:
        """Largest |derivative| / limit over the whole timing and all joints (exact)."""
        vel, acc, jerk = self.peaks()
        return {
            "velocity": float(np.max(vel / limits.velocity)),
            "acceleration": float(np.max(acc / limits.acceleration)),
            "jerk": float(np.max(jerk / limits.jerk)),
        }

    def summary(self, limits: JointLimits) -> dict[str, object]:
        """JSON-ready fields: duration, stretch, method and the limit ratios."""
        r = self.ratios(limits)
        vel, acc, _ = self.peaks()

        def ratio(name: str) -> float | None:  # None: no limit to compare with, not 0x
            return r[name] if np.any(np.isfinite(getattr(limits, name))) else None

        return {
            "executed_duration_s": self.duration_s,
            "recording_duration_s": self.recording_duration_s,
            "stretch": self.stretch,
            "timing_method": self.method,
            "max_velocity_ratio": ratio("velocity"),
            "max_acceleration_ratio": ratio("acceleration"),
            "max_jerk_ratio": ratio("jerk"),
            "max_joint_velocity_rad_s": float(np.max(vel)),
            "max_joint_acceleration_rad_s2": float(np.max(acc)),
        }


@functools.lru_cache(maxsize=8)
def _constraints(
    velocity: tuple[float, ...], acceleration: tuple[float, ...], margin: float
) -> tuple[object, ...]:
    """toppra's joint velocity and acceleration constraints (they do not depend on the path;
    building them formats debug strings, so they are made once per limits)."""
    constraint = toppra.constraint
    cons: list[object] = []
    v, a = np.asarray(velocity), np.asarray(acceleration)
    if np.all(np.isfinite(v)):
        cons.append(constraint.JointVelocityConstraint(np.c_[-v, v] * margin))
    if np.all(np.isfinite(a)):
        cons.append(
            constraint.JointAccelerationConstraint(
                np.c_[-a, a] * margin,
                discretization_scheme=constraint.DiscretizationType.Interpolation,
            )
        )
    return tuple(cons)


def _toppra_profile(
    path: object, grid: np.ndarray, limits: JointLimits, margin: float
) -> np.ndarray | None:
    """(G,) squared path speed of toppra's rest-to-rest profile, or None when it finds none."""
    algo = toppra.algorithm
    cons = _constraints(tuple(limits.velocity), tuple(limits.acceleration), margin)
    try:
        instance = algo.TOPPRA(
            list(cons), path, gridpoints=grid, parametrizer="ParametrizeConstAccel"
        )
        _, sd, _ = instance.compute_parameterization(0.0, 0.0)
    except Exception as exc:  # toppra raises its own errors on degenerate paths
        _log.debug("toppra failed: %s", exc)
        return None
    if sd is None or not np.all(np.isfinite(sd)):
        return None
    return np.maximum(np.asarray(sd, dtype=float), 0.0) ** 2


def time_parameterize(
    times: npt.ArrayLike,
    Q: npt.ArrayLike,
    limits: JointLimits,
    *,
    margin: float = DEFAULT_MARGIN,
) -> Timing:
    """Executed timing of waypoints ``Q`` (n, d) [rad] planned on ``times`` (n,) [s].

    Args:
        times: (n,) [s] the recording's time grid of the waypoints (evenly spaced).
        Q: (n, d) [rad] the path.
        limits: The arm's limits (``inf`` derivatives are unlimited).
        margin: toppra's limits are ``margin`` × the limits (the spline's check uses 1 ×).

    Raises:
        InvalidParameterError: Shapes disagree or values are not finite.
    """
    t = np.asarray(times, dtype=float)
    Q = np.asarray(Q, dtype=float)
    if Q.ndim != 2 or t.shape != (len(Q),) or len(t) < 3 or Q.shape[1] != limits.n:
        raise InvalidParameterError(
            f"time_parameterize needs times (n >= 3,) and Q (n, {limits.n}); got {t.shape}, "
            f"{Q.shape}"
        )
    if not (np.all(np.isfinite(Q)) and np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise InvalidParameterError("time_parameterize needs finite waypoints and increasing times")
    if not 0 < margin <= 1:
        raise InvalidParameterError(f"margin must be in (0, 1], got {margin}")
    s = t - t[0]
    T = float(s[-1])
    dt = T / (len(s) - 1)
    path = toppra.SplineInterpolator(s, Q)
    grid = np.linspace(0.0, T, _GRID_PER_INTERVAL * (len(s) - 1) + 1)
    limited = np.all(np.isfinite(limits.velocity)) or np.all(np.isfinite(limits.acceleration))
    method = "recording"
    x = np.ones_like(grid)  # squared path speed: 1 is the recording's pace
    if limited:
        prof = _toppra_profile(path, grid, limits, margin)
        if prof is None:
            method = "uniform"
        else:
            method = "toppra"
            x = np.minimum(prof, 1.0)
    sd = np.sqrt(x)
    if method != "toppra":
        sd[0] = sd[-1] = 0.0  # rest to rest; the clamped spline below does the rest
    # Constant path acceleration between gridpoints: dt_i = 2 ds / (sd_i + sd_i+1).
    seg = 2.0 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-9)
    knots = np.concatenate([[0.0], np.cumsum(seg)])
    pts = path(grid)  # (G, d)
    zero = np.zeros(Q.shape[1])

    def spline(k: float) -> scipy.interpolate.CubicSpline:
        return scipy.interpolate.CubicSpline(knots * k, pts, bc_type=((1, zero), (1, zero)))

    sp = spline(1.0)
    timing = Timing(
        sp, np.interp(s, grid, knots), float(knots[-1]), T, method, dt / CHECK_SAMPLES_PER_INTERVAL
    )
    r = timing.ratios(limits)
    k = max(r["velocity"], np.sqrt(r["acceleration"]), np.cbrt(r["jerk"]))
    if k > 1.0:  # stretch uniformly until every limit holds
        k *= 1.0 + _STRETCH_SLACK
        timing = dataclasses.replace(
            timing,
            spline=spline(k),
            waypoint_times=timing.waypoint_times * k,
            duration_s=timing.duration_s * k,
        )
    return timing
