"""Initial trajectories: the straight line, the demonstrator's retargeted hand path, smooth noise.

CHOMP (:mod:`mjcost.plan.chomp`) is local, so where it starts matters:

* :func:`line`: a straight line in joint space;
* :func:`retarget`: the demonstrator's (r's) recorded hand path, smoothed and followed by IK
  (:class:`mjcost.sim.ik.PositionIK`), blended from the arm's start and into the goal;
* :func:`smooth_noise`: the smooth random perturbation of a perturbed restart.

Every function reads the problem's geometry (:class:`mjcost.plan.problem.ProblemGeometry`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import scipy.ndimage

from mjcost.errors import InvalidParameterError
from mjcost.plan.options import INIT_METHODS
from mjcost.plan.problem import ProblemGeometry

__all__ = [
    "RETARGET_BLEND",
    "RETARGET_SMOOTH_S",
    "check_init",
    "demonstrator_hand_path",
    "initial_trajectory",
    "line",
    "path_ik",
    "retarget",
    "smooth_noise",
]

#: The retargeted initialisation: the fraction of waypoints blended from the start and into the
#: goal.
RETARGET_BLEND = 0.25
#: [s] the Gaussian smoothing (standard deviation) of r's recorded hand path.
RETARGET_SMOOTH_S = 0.1


def initial_trajectory(
    problem: ProblemGeometry,
    method: str,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    goal_target: np.ndarray | None,
) -> np.ndarray:
    """(n, d) [rad] the initial trajectory of ``method`` (one of
    :data:`mjcost.plan.options.INIT_METHODS`) from ``q_start`` to ``q_goal``; the retargeted
    one blends into the end-effector ``goal_target`` (3,) [m] (None for a joint goal)."""
    check_init(method)
    if method == "retarget":
        return retarget(problem, q_start, q_goal, goal_target=goal_target)
    return line(problem, q_start, q_goal)


def check_init(method: str) -> None:
    """Raise :class:`InvalidParameterError` naming the choices unless ``method`` is one."""
    if method not in INIT_METHODS:
        raise InvalidParameterError(
            f"unknown init {method!r}; valid choices: {', '.join(INIT_METHODS)}"
        )


def line(problem: ProblemGeometry, q_start: npt.ArrayLike, q_goal: npt.ArrayLike) -> np.ndarray:
    """(n, d) straight line in joint space."""
    s = np.linspace(0.0, 1.0, problem.n)[:, None]
    return (1 - s) * np.asarray(q_start, float) + s * np.asarray(q_goal, float)


def demonstrator_hand_path(problem: ProblemGeometry) -> np.ndarray:
    """(n, 3) [m] r's hand path relative to r's right shoulder, anchored where the shoulder
    is at the end of the clip (where the arm base stands).

    A demonstrator who steps towards h moves its hand by walking as well as by its arm; the
    arm cannot walk, so the path keeps the arm's part of the motion and ends at r's
    terminal hand position (the goal) exactly.
    """
    replay, times = problem.replay, problem.times
    hand = replay.robot_hand_path(times)
    robot = replay.robot_body
    if robot is None:
        raise InvalidParameterError(
            "retargeting follows the demonstrator's hand: give the replay a robot_body"
        )
    shoulder = replay.track(robot, "ShoulderRight", times).pos
    return hand - shoulder + shoulder[-1]


def retarget(
    problem: ProblemGeometry,
    q_start: npt.ArrayLike,
    q_goal: npt.ArrayLike,
    *,
    goal_target: npt.ArrayLike | None = None,
    blend: float = RETARGET_BLEND,
    smooth_s: float = RETARGET_SMOOTH_S,
) -> np.ndarray:
    """(n, d) IK of r's recorded hand path, blended from the start and into the goal.

    The path starts where the arm's end effector is at ``q_start`` (the demonstrator's hand
    hung somewhere else) and merges into r's path over the first ``blend`` fraction of the
    waypoints; over the last ``blend`` it merges into ``goal_target`` (the possibly
    projected goal). The endpoints are exactly ``q_start`` and ``q_goal``. The recorded
    path is low-pass filtered first (Gaussian, ``smooth_s`` [s] standard deviation).
    """
    targets, Q = path_ik(problem, q_start, blend, smooth_s)
    if goal_target is not None:
        s = np.linspace(0.0, 1.0, problem.n)
        end = _smoothstep(np.clip((s - (1 - blend)) / blend, 0, 1))[:, None]
        targets = targets + end * (np.asarray(goal_target, float) - targets[-1])
        # The IK is sequential: up to the blend into the goal it is the path's own.
        i0 = max(int(np.argmax(end[:, 0] > 0)), 1)
        Q = Q.copy()
        Q[i0:] = problem.ik.track(targets[i0:], Q[i0 - 1])[0]
    else:
        Q = Q.copy()
    Q[0] = np.asarray(q_start, float)
    Q[-1] = np.asarray(q_goal, float)
    return np.clip(_low_pass(Q, problem.dt), problem.lower, problem.upper)


def path_ik(
    problem: ProblemGeometry,
    q_start: npt.ArrayLike,
    blend: float = RETARGET_BLEND,
    smooth_s: float = RETARGET_SMOOTH_S,
) -> tuple[np.ndarray, np.ndarray]:
    """``(targets (n, 3) [m], Q (n, d) [rad])``: r's smoothed hand path blended from the
    arm's end effector at ``q_start``, and its IK warm-started from ``q_start`` (memoized on
    the problem: the goal's IK seed and the retargeted initialisation share it)."""
    qs = np.asarray(q_start, dtype=float)
    key = (qs.tobytes(), blend, smooth_s, problem.n, float(problem.times[0]), problem.dt)
    memo = problem._path_ik_memo
    if key not in memo:
        path = demonstrator_hand_path(problem)  # (n, 3)
        if smooth_s > 0:  # Kinect jitter would otherwise become joint jerk through the IK
            sigma = smooth_s / problem.dt
            path = scipy.ndimage.gaussian_filter1d(path, sigma, axis=0, mode="nearest")
        ee0 = problem.ee_positions(qs)[0]
        s = np.linspace(0.0, 1.0, problem.n)
        ramp = _smoothstep(np.clip(s / blend, 0, 1))[:, None]  # 0 -> 1 over the first part
        targets = path + (1 - ramp) * (ee0 - path[0])
        Q, _ = problem.ik.track(targets, qs)
        memo.clear()  # one start at a time
        memo[key] = (targets, Q)
    return memo[key]


def smooth_noise(problem: ProblemGeometry, rng: np.random.Generator, sigma: float) -> np.ndarray:
    """(n, d) smooth random perturbation, zero at the endpoints: N(0, A⁻¹) scaled to sigma
    [rad] (A: CHOMP's smoothness matrix, as in CHOMP's HMC variant)."""
    n, d = problem.n, len(problem.lower)
    z = problem._noise_factor @ rng.standard_normal((n - 2, d))
    z *= sigma / max(float(np.abs(z).max()), 1e-12)
    out = np.zeros((n, d))
    out[1:-1] = z
    return out


def _low_pass(Q: np.ndarray, dt: float, strength: float = 5.0) -> np.ndarray:
    """Smooth a joint trajectory with fixed endpoints: ``argmin |X - X0|^2 + λ X^T A X``.

    IK of a moving target can switch between nearby solutions from one waypoint to the next;
    this removes such waypoint-scale wiggles (λ = strength · dt³ damps them ~100×) and keeps
    the slower motion. ``A`` is CHOMP's acceleration smoothness matrix.
    """
    from mjcost.plan.chomp import smoothness_matrix

    n = len(Q)
    A, C = smoothness_matrix(n, dt)
    lam = strength * dt**3
    X = np.linalg.solve(np.eye(n - 2) + lam * A, Q[1:-1] - lam * (C @ Q[[0, -1]]))
    out = Q.copy()
    out[1:-1] = X
    return out


def _smoothstep(x: np.ndarray) -> np.ndarray:
    return x * x * (3 - 2 * x)
