"""The person's body in the planning problem: its field, its clock and its executed checks.

:class:`mjcost.plan.planner.PlanningProblem` keeps the person's joints at its waypoints
(``body_joints``, moved to the executed timing like the costmap spheres) and asks this module
for

* :func:`person_field`: the ``"person"`` field beside ``"costmap"`` and ``"static"``
  (:mod:`mjcost.sim.body`), which CHOMP, its restarts and fallbacks, the goal search and the
  re-optimisation all read;
* :func:`joints_at`: the person's joints at any recording time (held after the clip);
* :func:`body_checks`: the numbers of the verdict's ``TOUCHES_PERSON`` and INFEASIBLE checks
  on the executed timing's dense grid.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt

from mjcost.plan.chomp_types import FieldDistances
from mjcost.plan.timing import CHECK_SAMPLES_PER_INTERVAL
from mjcost.sim.body import BONE_LABELS, BodyDistances, bone_endpoints

if TYPE_CHECKING:
    from mjcost.sim.body import PersonBody
    from mjcost.sim.distance import ArmDistance
    from mjcost.sim.replay import HumanReplay
    from mjcost.sim.scene import Scene
    from mjcost.sim.sdf import GridSDF

__all__ = [
    "PersonProblem",
    "START_CLEARANCE",
    "blocked_by_body",
    "body_checks",
    "body_distances",
    "default_start",
    "joints_at",
    "person_field",
]

#: [m] clearance from the person and the costmap that a default start moved off home keeps.
START_CLEARANCE = 0.02

# [m] the executed check is exact within this clearance (bones farther away are culled) ...
_REPORT_FAR = 0.1
# ... and beyond it the reported clearance is measured on every this many dense samples.
_REPORT_STRIDE = 8
# [m] distance reported for the arm's fixed base points in the optimiser's field (no motion
# changes it; the verdict judges them separately, as "blocked by the person").
_FIXED_CLEAR = 1.0


class PersonProblem(Protocol):
    """What this module reads of a planning problem
    (:class:`mjcost.plan.planner.PlanningProblem` is one): its scene, arm points and fields."""

    @property
    def scene(self) -> Scene: ...
    @property
    def replay(self) -> HumanReplay: ...
    @property
    def times(self) -> np.ndarray: ...  # (n,) [s] the waypoint clock
    @property
    def n(self) -> int: ...
    @property
    def lower(self) -> np.ndarray: ...  # (J,) joint limits
    @property
    def upper(self) -> np.ndarray: ...
    @property
    def person(self) -> PersonBody: ...
    @property
    def body_joints(self) -> np.ndarray: ...  # (n, 25, 3) [m] the person at each waypoint
    @property
    def distance(self) -> ArmDistance: ...
    @property
    def point_radii(self) -> np.ndarray: ...  # (P,) [m]
    @property
    def immovable_points(self) -> np.ndarray: ...  # (P,) bool
    @property
    def hand(self) -> np.ndarray: ...  # (n, 3) [m] the costmap centres
    @property
    def sdf(self) -> GridSDF | None: ...

    def fields(
        self,
        positions: np.ndarray,
        *,
        exact: bool = True,
        hand: np.ndarray | None = None,
        inflation: np.ndarray | None = None,
        body: np.ndarray | None = None,
    ) -> dict[str, FieldDistances]: ...

    def _static(self, positions: np.ndarray, far: float | None) -> FieldDistances: ...


def joints_at(problem: PersonProblem, clock: npt.ArrayLike) -> np.ndarray:
    """(T, 25, 3) [m] the person's joints at recording times ``clock`` [s]: linear between the
    replay's frames and held beyond them, exactly as :meth:`HumanReplay.sample` is."""
    c = np.atleast_1d(np.asarray(clock, dtype=float))
    src_t = problem.replay.times
    src = _frame_joints(problem)  # (F, 25, 3)
    if len(src_t) == 1:
        return np.repeat(src, len(c), axis=0)
    u = np.clip(c, src_t[0], src_t[-1])
    i = np.clip(np.searchsorted(src_t, u, side="right") - 1, 0, len(src_t) - 2)
    w = ((u - src_t[i]) / (src_t[i + 1] - src_t[i]))[:, None, None]
    return (1.0 - w) * src[i] + w * src[i + 1]


def _frame_joints(problem: PersonProblem) -> np.ndarray:
    """(F, 25, 3) [m] the person's joints at the replay's frames (computed once per replay)."""
    cached = problem.__dict__.get("_person_frames")
    if cached is None:
        cached = problem.replay.sample(problem.replay.times).joints
        problem.__dict__["_person_frames"] = cached
    return cached


def _ends(problem: PersonProblem, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bones' endpoints of ``joints``, kept while the same array is asked for again (CHOMP
    evaluates every iteration against the same ``body_joints``)."""
    cached = problem.__dict__.get("_person_ends")
    if cached is None or cached[0] is not joints:
        cached = (joints, *bone_endpoints(joints))
        problem.__dict__["_person_ends"] = cached
    return cached[1], cached[2]


def _point_groups(problem: PersonProblem) -> np.ndarray:
    """(G + 1,) offsets of the body points' runs on one arm body (culled together)."""
    cached = problem.__dict__.get("_person_groups")
    if cached is None:
        ids = problem.distance.points.body_ids
        cached = np.r_[0, np.flatnonzero(np.diff(ids)) + 1, len(ids)].astype(np.int64)
        problem.__dict__["_person_groups"] = cached
    return cached


def body_distances(
    problem: PersonProblem, positions: np.ndarray, joints: np.ndarray
) -> BodyDistances:
    """Signed distances of the arm's body points (T, P, 3) to the person at (T, 25, 3)."""
    return problem.person.distances(positions, problem.point_radii, joints)


def person_field(
    problem: PersonProblem,
    positions: np.ndarray,
    k: int | None = None,
    *,
    joints: np.ndarray | None = None,
    far: float | None = None,
) -> FieldDistances:
    """The optimiser's ``"person"`` field at the problem's waypoints, at waypoint ``k`` alone
    for one configuration (1, P, 3), or against ``joints`` (T, 25, 3) [m] (a prediction); the
    fixed base points, which no trajectory moves, are reported clear."""
    if joints is None:
        joints = problem.body_joints
        if k is not None:
            joints = joints[k : k + 1 if k != -1 else None]
    # far [m]: beyond it the distances may read far (bones culled, capsules_signed_distance)
    groups = None if far is None else _point_groups(problem)
    bd = problem.person.distances(
        positions,
        problem.point_radii,
        joints,
        far=far,
        groups=groups,
        endpoints=_ends(problem, joints),
    )
    d, g = bd.distance, bd.normal
    fixed = problem.immovable_points
    if fixed.any():
        d[..., fixed] = _FIXED_CLEAR
        g[..., fixed, :] = 0.0
    return FieldDistances(distance=d, normal=g)


def _start_clearances(problem: PersonProblem, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m,) [m] clearances of the movable body points at ``q`` at t = 0 (the person, the
    costmap, the static obstacles) and their (m, n) joint-space gradients."""
    frames = problem.distance.frames(q[None])
    pos = frames.positions
    jac = problem.distance.jacobians(frames)[0]  # (P, 3, n)
    mv = ~problem.immovable_points
    # the first pose's person, costmap and (with an SDF) static fields, each computed once
    at0 = problem.fields(pos, exact=True, hand=problem.hand[:1])
    fields = [at0[k] for k in ("person", "costmap", "static") if k in at0]
    vals = [f.distance[0, mv] for f in fields]
    grads = [np.einsum("pk,pkn->pn", f.normal[0, mv], jac[mv]) for f in fields]
    return np.concatenate(vals), np.concatenate(grads)


def default_start(problem: PersonProblem) -> np.ndarray:
    """(n,) [rad] the start used when none is given: the arm's home pose, or, when the person
    (capsules + margin) covers home at t = 0 (in close tasks the person stands within the
    sweep of an arm placed where r stood), the configuration nearest to home (joint space)
    that keeps :data:`START_CLEARANCE` from the person and the costmap and is clear of the
    static obstacles at t = 0 (MoveIt's ``FixStartStateCollision``). Home itself when no such
    configuration is found (the plan is then INFEASIBLE and says why)."""
    import scipy.optimize

    home = np.asarray(problem.scene.home_q, dtype=float)
    if not problem.person.active:
        return home.copy()
    pos = problem.distance.frames(home[None]).positions
    if person_field(problem, pos, 0).distance.min() >= 0.0:  # home in the costmap stays home
        return home.copy()
    lo, hi = problem.lower + 0.02, problem.upper - 0.02
    sol = scipy.optimize.minimize(
        lambda q: (0.5 * float((q - home) @ (q - home)), q - home),
        np.clip(home, lo, hi),
        jac=True,
        method="SLSQP",
        bounds=scipy.optimize.Bounds(lo, hi),
        constraints=[
            {
                "type": "ineq",
                "fun": lambda q: _start_clearances(problem, q)[0] - START_CLEARANCE,
                "jac": lambda q: _start_clearances(problem, q)[1],
            }
        ],
        options={"maxiter": 100, "ftol": 1e-8},
    )
    q = np.clip(np.asarray(sol.x, dtype=float), problem.lower, problem.upper)
    return q if _start_clearances(problem, q)[0].min() >= 0.0 else home.copy()


def blocked_by_body(
    problem: PersonProblem,
    target: npt.ArrayLike | None = None,
    samples_per_interval: int = CHECK_SAMPLES_PER_INTERVAL,
) -> tuple[float, str]:
    """``(depth [m], what)``: how deep the person (capsules + margin) comes, from the geometry
    alone, into what no plan can move: the arm's immovable points over the recording's clock
    (``what`` = the bone), or the end-effector ``target`` (3,) [m] at the final time; (0, "")
    when neither. Above 0 no plan on this problem can succeed clear of the body."""
    n = samples_per_interval * (problem.n - 1) + 1
    clock = np.linspace(problem.times[0], max(problem.times[-1], problem.replay.times[-1]), n)
    joints = joints_at(problem, clock)
    worst, what = 0.0, ""
    fixed = problem.immovable_points
    if fixed.any():
        pos = problem.distance.frames(problem.scene.home_q).positions[:, fixed]  # (1, F, 3)
        bd = problem.person.distances(np.repeat(pos, n, axis=0), problem.point_radii[fixed], joints)
        t, p = np.unravel_index(int(np.argmin(bd.distance)), bd.distance.shape)
        if bd.distance[t, p] < 0:
            worst, what = float(-bd.distance[t, p]), BONE_LABELS[int(bd.bone[t, p])]
    if target is not None:
        depth, bone = _target_depth(problem, target, joints[-1:])
        if depth > worst:
            worst, what = depth, bone
    return worst, what


def _target_depth(
    problem: PersonProblem, target: npt.ArrayLike, joints: np.ndarray
) -> tuple[float, str]:
    """``(depth [m], bone)``: how deep the point ``target`` (3,) [m] is in the person at
    ``joints`` (1, 25, 3) [m] (negative: its clearance) and the nearest bone."""
    tb = problem.person.distances(np.asarray(target, dtype=float)[None, None], np.zeros(1), joints)
    return float(-tb.distance[0, 0]), BONE_LABELS[int(tb.bone[0, 0])]


def body_checks(
    problem: PersonProblem,
    positions: np.ndarray,
    clock: np.ndarray,
    target: np.ndarray | None = None,
) -> dict[str, object]:
    """:class:`mjcost.plan.verdict.PlanChecks` fields of the person on a dense grid.

    Args:
        problem: The planning problem.
        positions: (T, P, 3) [m] the arm's body points at the dense samples.
        clock: (T,) [s] recording time of every sample.
        target: (3,) [m] the requested end-effector goal (checked against the final pose).
    """
    joints = joints_at(problem, clock)
    # Bones beyond _REPORT_FAR of an arm link are culled (exact within it: every contact and
    # every clearance below it); when the whole motion stays beyond it, the reported clearance
    # is the exact one on every _REPORT_STRIDE-th sample.
    bd = problem.person.distances(
        positions, problem.point_radii, joints, far=_REPORT_FAR, groups=_point_groups(problem)
    )
    if bd.distance.min() >= _REPORT_FAR:  # nothing near: the clearance on a coarser grid
        sub = slice(None, None, _REPORT_STRIDE)
        coarse = body_distances(problem, positions[sub], joints[sub])
        far = np.full_like(bd.distance, np.inf)
        far[sub] = coarse.distance
        bone = np.zeros_like(bd.bone)
        bone[sub] = coarse.bone
        bd = BodyDistances(far, bd.normal, bone)
    goal_in = ""
    goal_depth = 0.0
    if target is not None:
        depth, part = _target_depth(problem, target, joints[-1:])
        if depth > 0:
            goal_in, goal_depth = part, depth
    d = bd.distance
    fixed = problem.immovable_points
    movable = d[:, ~fixed] if fixed.any() else d
    t, p = np.unravel_index(int(np.argmin(movable)), movable.shape)
    bones = bd.bone[:, ~fixed] if fixed.any() else bd.bone
    inside = (d < 0).any(axis=1)
    touched = sorted({BONE_LABELS[int(b)] for b in np.unique(bd.bone[d < 0])})
    return {
        "body_obstacle": problem.person.active,
        "body_margin_m": problem.person.margin,
        "body_penetration_m": float(max(0.0, -movable[t, p])),
        "min_body_clearance_m": float(movable[t, p]),
        "body_time_s": float(clock[t] - clock[0]),
        "body_part": BONE_LABELS[int(bones[t, p])],
        "body_samples_inside": int(inside.sum()),
        "body_parts_touched": tuple(touched),
        "start_body_penetration_m": float(max(0.0, -movable[0].min())),
        "goal_body_penetration_m": float(max(0.0, -movable[-1].min())),
        "base_body_penetration_m": float(max(0.0, -d[:, fixed].min())) if fixed.any() else 0.0,
        "goal_target_in_body": goal_in,
        "goal_target_body_depth_m": goal_depth,
    }
