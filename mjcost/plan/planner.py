"""Plan arm trajectories around a replayed human with the learned costmap: the paper's scenario.

A :class:`PlanningProblem` ties a scene, a human replay and a time grid together: the arm's body
points (:class:`mjcost.sim.distance.ArmDistance`), the active costmap sphere on h's moving hand, and
the static obstacles as a precomputed signed distance field. It provides

* initial trajectories: a straight line in joint space, or the demonstrator's (r's) recorded
  hand path retargeted by IK (:class:`mjcost.sim.ik.PositionIK`), blended from the arm's start;
* goal handling: a Cartesian goal by IK clear of the static obstacles
  (:mod:`mjcost.plan.goal_search`), detection of a goal inside the costmap, and
  ``goal_policy="project"`` which moves it to the nearest configuration clear of the costmap;
* :meth:`PlanningProblem.optimize`: CHOMP (:mod:`mjcost.plan.chomp`) from an initial trajectory;
* :func:`trajectory_metrics`: clearance, penetration, static collisions, joint-limit violation,
  jerk and path length of any trajectory on the problem's grid.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import time
from collections.abc import Callable

import mujoco
import numpy as np
import numpy.typing as npt
import scipy.ndimage

from irl.data.recording import JOINT_NAMES
from irl.status import Status
from mjcost.errors import InvalidParameterError
from mjcost.plan.chomp import ChompConfig, ChompResult, Evaluation, FieldDistances, optimize
from mjcost.plan.goal_search import (
    REACH_TOLERANCE,
    GoalSearchResult,
    closest_clear_configuration,
)
from mjcost.plan.options import GOAL_POLICIES, INIT_METHODS
from mjcost.plan.person import body_checks, default_start, joints_at, person_field
from mjcost.plan.timing import Timing, time_parameterize
from mjcost.plan.verdict import DEFAULT_GOAL_TOLERANCE, PlanChecks, PlanStatus, Verdict, judge
from mjcost.sim import _kernels
from mjcost.sim.body import PersonBody
from mjcost.sim.distance import ArmDistance, sphere_signed_distance, spheres_signed_distance
from mjcost.sim.ik import PositionIK
from mjcost.sim.limits import JointLimits, arm_joint_limits, sampling_bounds, unwrap_towards
from mjcost.sim.replay import HumanReplay, HumanTrajectory
from mjcost.sim.scene import Scene
from mjcost.sim.sdf import GridSDF, build_static_sdf, static_geom_ids

__all__ = [
    "DEFAULT_RETIME_ROUNDS",
    "GoalInfo",
    "PlanningProblem",
    "PlanOutcome",
    "trajectory_metrics",
]

# Static obstacles are those within this distance [m] of the arm's reach when the SDF is built.
_SDF_MARGIN = 0.15
# The Panda's reach from its base [m], used to bound the SDF grid for unknown arms too.
_DEFAULT_REACH = 1.2
# [m] beyond this distance from every static obstacle's box the optimizer skips SDF lookups.
_FAR_STATIC = 0.1
# [m] a projected goal counts as the goal while it moved at most radius + this (out of the
# sphere and past the hand's own extent); farther, the arm reached some other point.
_PROJECTION_SLACK = 0.15
# The retargeted initialisation: the fraction of waypoints blended from the start and into the
# goal, and the Gaussian smoothing [s] of r's recorded hand path.
_BLEND = 0.25
_SMOOTH_S = 0.1
# [m] clearance every body point of a constrained (projected or re-branched) goal keeps.
_GOAL_MARGIN = 0.005
# [m] the projected goal's first seed: IK of the target moved this far beyond the sphere radius.
_RADIAL_SEED_M = 0.1
# [m] static distance reported for the arm's fixed base points (beyond every cost band).
_FIXED_CLEAR = 1.0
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


@dataclasses.dataclass(frozen=True)
class GoalInfo:
    """What happened to the goal.

    Attributes:
        q: (n,) [rad] goal configuration used.
        target_m: (3,) [m] Cartesian end-effector target used (None for a joint goal).
        requested_m: (3,) [m] the target asked for (None for a joint goal).
        in_costmap: The requested goal put an arm point inside the costmap at the final time.
        projected: The goal was moved out to the costmap boundary.
        shift_m: [m] how far the target moved.
        ik_error_m: [m] end-effector error of the goal IK.
        still_in_costmap: The goal used still penetrates (then the plan cannot be clear).
    """

    q: np.ndarray
    target_m: np.ndarray | None
    requested_m: np.ndarray | None
    in_costmap: bool
    projected: bool
    shift_m: float
    ik_error_m: float
    still_in_costmap: bool

    def summary(self) -> dict[str, object]:
        """JSON-ready fields."""
        return {
            "goal_in_costmap": self.in_costmap,
            "goal_projected": self.projected,
            "goal_shift_m": self.shift_m,
            "goal_ik_error_m": self.ik_error_m if np.isfinite(self.ik_error_m) else None,
            "goal_still_in_costmap": self.still_in_costmap,
            "goal_target_m": None if self.target_m is None else self.target_m.tolist(),
            "goal_requested_m": None if self.requested_m is None else self.requested_m.tolist(),
        }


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
        metrics: ``{"initial": {...}, "optimized": {...}}`` from :func:`trajectory_metrics`,
            plus status, timing and iteration fields.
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


class PlanningProblem:
    """A scene, a replayed human and a time grid: everything CHOMP needs.

    Args:
        scene: The scene (its active costmap sphere and radius are used).
        replay: The replayed recording (h's hand carries the costmap; r's hand is retargeted).
        times: (n,) [s] the planner's time grid (e.g. ``replay.time_grid(64)``).
        point_spacing: [m] spacing of the arm's body points.
        sdf_spacing: [m] grid spacing of the static signed distance field.
        sdf_cache_dir: Where SDF grids are cached (None: the default cache).
        limits: Joint limits (None: the arm model's, :func:`mjcost.sim.limits.arm_joint_limits`);
            their position limits must be the scene's.
        body: The person's body as an obstacle (``"person"`` field, :mod:`mjcost.plan.person`)
            or ignored (None: an obstacle with the default margin).
    """

    def __init__(
        self,
        scene: Scene,
        replay: HumanReplay,
        times: npt.ArrayLike,
        *,
        point_spacing: float = 0.06,
        sdf_spacing: float = 0.03,
        sdf_cache_dir: str | None = None,
        limits: JointLimits | None = None,
        body: PersonBody | None = None,
    ) -> None:
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or len(t) < 3 or np.any(np.diff(t) <= 0):
            raise InvalidParameterError("times must be increasing with at least 3 entries [s]")
        dt = np.diff(t)
        if np.ptp(dt) > 1e-9 * max(1.0, dt.mean()):
            raise InvalidParameterError("times must be evenly spaced")
        self.scene = scene
        self.replay = replay
        self.times = t
        self.dt = float(dt.mean())
        self.human: HumanTrajectory = replay.sample(t)
        self.centers = self.sphere_centers(self.human)  # (n, S, 3) [m] costmap centres
        self.person = PersonBody() if body is None else body
        self.body_joints = self.human.joints  # (n, 25, 3) [m] the person at each waypoint
        self._pinned = False  # centres set by hand (hand setter) instead of from the replay
        self._path_ik_memo: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        # (n,) [m] added to every costmap radius per waypoint while optimizing (None: none)
        self.costmap_margin: np.ndarray | None = None
        self.distance = ArmDistance(scene, spacing=point_spacing)
        self.point_radii = self.distance.points.radii
        self.ik = PositionIK(scene)  # path tracking (goals: mjcost.plan.goal_search)
        self.lower = scene.joint_limits[:, 0]
        self.upper = scene.joint_limits[:, 1]
        self.limits = arm_joint_limits(scene.arm) if limits is None else limits
        # (n,) bool: hinge joints without position limits (their angles are never wrapped)
        self._continuous = ~np.isfinite(self.lower) & ~np.isfinite(self.upper)
        self._continuous &= scene.model.jnt_type[scene.arm_joint_ids] == mujoco.mjtJoint.mjJNT_HINGE
        if self.limits.n != scene.n_arm:
            raise InvalidParameterError(
                f"limits are for {self.limits.n} joints, the arm has {scene.n_arm}"
            )
        # Body points no arm joint moves (the base, and points on the first joint's axis):
        # the costmap there cannot be fixed by any motion.
        self._fixed_points = self._immovable_points()
        self.sdf = self._static_sdf(sdf_spacing, sdf_cache_dir)
        _kernels.warm_up()  # once per process: the compiled geometry kernels

    def _immovable_points(self) -> np.ndarray:
        """(P,) bool: body points whose Jacobian vanishes (< 1e-9 m/rad for every joint) at the
        home pose and three seeded random configurations: on a body no arm joint moves, or on
        the axis of the only joint that moves them."""
        rng = np.random.default_rng(0)  # fixed: a property of the arm, not of a plan
        lo, hi = sampling_bounds(self.lower, self.upper, self.scene.home_q)  # continuous joints
        qs = np.vstack([self.scene.home_q, rng.uniform(lo, hi, (3, self.scene.n_arm))])
        jac = self.distance.kinematics(qs).jacobians  # (4, P, 3, n)
        return np.asarray(np.abs(jac).max(axis=(0, 2, 3)) < 1e-9, dtype=bool)

    @property
    def immovable_points(self) -> np.ndarray:
        """(P,) bool: the body points no arm joint moves (see :meth:`_immovable_points`)."""
        return self._fixed_points

    def blocked_by_costmap(self, samples_per_interval: int = 4) -> float:
        """[m] deepest penetration of the costmap into the arm's immovable points over the
        recording's clock (0 when clear): above 0, no plan on this problem can succeed."""
        fixed = self._fixed_points
        if not fixed.any():
            return 0.0
        if samples_per_interval == 1:
            centres = self.centers
        else:
            n = samples_per_interval * (self.n - 1) + 1
            centres = self.costmap_centres(np.linspace(self.times[0], self.times[-1], n))
        pos = self.distance.frames(self.scene.home_q).positions[:, fixed]  # (1, F, 3) [m]
        pos = np.repeat(pos, len(centres), axis=0)
        d = sphere_distance_only(pos, self.point_radii[fixed], centres, self.sphere_radii)
        return float(max(0.0, -d.distance.min()))

    def retimed(self, times: npt.ArrayLike) -> PlanningProblem:
        """The same scene and geometry on another evenly spaced time grid (recording clock;
        beyond the clip the person holds the last pose), e.g. an executed timing's."""
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or len(t) < 3 or np.any(np.diff(t) <= 0):
            raise InvalidParameterError("times must be increasing with at least 3 entries [s]")
        other = copy.copy(self)
        other.__dict__.pop("_noise_factor", None)
        other.times = t
        other.dt = float(np.diff(t).mean())
        other.human = self.replay.sample(t)
        other.centers = other.sphere_centers(other.human)
        other.body_joints = other.human.joints
        other._pinned = False
        other.costmap_margin = None
        return other

    def costmap_centres(self, clock: npt.ArrayLike) -> np.ndarray:
        """(T, S, 3) [m] the costmap spheres' centres at recording times ``clock`` [s]: h's
        joints from the replay (held after the clip), or, when :attr:`hand` was set by hand
        (a test pinning the costmap), the centres interpolated over :attr:`times`."""
        c = np.atleast_1d(np.asarray(clock, dtype=float))
        if not self._pinned:  # the replay's, from its frames (see _frame_centres)
            src_t, src = self.replay.times, self._frame_centres
        else:
            src_t, src = self.times, self.centers
        out = np.empty((len(c), *src.shape[1:]))
        for s in range(src.shape[1]):
            for k in range(3):
                out[:, s, k] = np.interp(c, src_t, src[:, s, k])
        return out

    @functools.cached_property
    def _frame_centres(self) -> np.ndarray:
        """(F, S, 3) [m] the spheres' centres at the recording's frames. The replay is linear
        between valid samples (across gaps too) and held beyond them, so linear interpolation
        of these values gives exactly ``sphere_centers(replay.sample(t))`` at any t, without
        resampling all of h's joints and bones every time."""
        return self.sphere_centers(self.replay.sample(self.replay.times))

    def with_costmap_at(self, clock: npt.ArrayLike) -> PlanningProblem:
        """The same problem whose costmap at waypoint k is where h's parts are at ``clock[k]``
        [s] (the recording time at which the arm actually passes waypoint k)."""
        c = np.asarray(clock, dtype=float)
        if c.shape != self.times.shape:
            raise InvalidParameterError(f"clock must have shape {self.times.shape}")
        other = copy.copy(self)
        other.centers = self.costmap_centres(c)
        other.body_joints = joints_at(self, c)
        return other

    # ------------------------------------------------------------------ geometry
    @property
    def radius(self) -> float:
        """[m] the active costmap sphere's radius."""
        return self.scene.active_radius

    @property
    def hand(self) -> np.ndarray:
        """(n, 3) [m] centre of the first costmap sphere over time (h's right hand unless the
        task's first part is another joint); assigning it moves that sphere."""
        return self.centers[:, 0]

    @hand.setter
    def hand(self, value: npt.ArrayLike) -> None:
        centers = self.centers.copy()
        centers[:, 0] = np.asarray(value, dtype=float)
        self.centers = centers
        self._pinned = True  # no longer the replay's: retimings interpolate these centres

    @property
    def sphere_radii(self) -> np.ndarray:
        """(S,) [m] radii of the active task's spheres (one per body part; the first is
        :attr:`radius`)."""
        radii = self.scene.sphere_radii()
        return radii if radii.size else np.array([self.radius])  # no task: the error of radius

    def sphere_centers(self, human: HumanTrajectory) -> np.ndarray:
        """(T, S, 3) [m] the active spheres' centres: h's joint of each part over ``human``."""
        joints = [s.joint for s in self.scene.active_spheres] or [JOINT_NAMES.index("HandRight")]
        return human.joints[:, joints]

    @property
    def n(self) -> int:
        """Number of waypoints."""
        return len(self.times)

    def _static_sdf(self, spacing: float, cache_dir: str | None) -> GridSDF | None:
        m = self.scene.model
        arm = self.scene.arm_body_ids  # the arm's own welded base is not an obstacle
        # The pedestal is: the arm can swing its hand into it. The base's own points, which
        # rest on it and cannot move, are left out of the static field (see ``fields``).
        geoms = list(static_geom_ids(m, exclude_bodies=arm))
        if not geoms:
            return None
        base = self.scene.base_pos
        reach = _DEFAULT_REACH + _SDF_MARGIN
        lower = np.array([base[0] - reach, base[1] - reach, max(0.0, base[2] - reach) - 0.05])
        upper = np.array([base[0] + reach, base[1] + reach, base[2] + reach])
        return build_static_sdf(m, geoms, lower, upper, spacing=spacing, cache_dir=cache_dir)

    def _static(self, positions: np.ndarray, far: float | None) -> FieldDistances:
        """Static signed distances of the movable body points; the fixed base points (resting
        on the pedestal, which no trajectory can change) get a constant clear distance."""
        assert self.sdf is not None  # only called where the scene has static obstacles
        d, g = self.sdf.query(positions, max_distance=far)
        d = d - self.point_radii
        if self._fixed_points.any():
            d[..., self._fixed_points] = _FIXED_CLEAR
            g[..., self._fixed_points, :] = 0.0
        return FieldDistances(distance=d, normal=g)

    def fields(
        self,
        positions: np.ndarray,
        *,
        exact: bool = True,
        hand: np.ndarray | None = None,
        inflation: np.ndarray | None = None,
        body: np.ndarray | None = None,
    ) -> dict[str, FieldDistances]:
        """Signed distances of body points (n, P, 3) to the costmap and the static obstacles.

        With ``exact=False`` static distances beyond the optimizer's reach (points far from
        every obstacle box) are reported as a constant instead of interpolated. ``hand``
        (n, 3) [m] replaces the costmap centres of the problem's grid (e.g. a prediction) and
        ``inflation`` (n,) [m] is added to the radius per waypoint. ``body`` (n, 25, 3) [m]
        replaces the person's joints (with ``hand`` and no ``body``: the grid's first pose).
        """
        if hand is None and inflation is None:  # every sphere of the task, one batched query
            radii = self.sphere_radii
            if self.costmap_margin is not None:
                radii = radii[None, :] + self.costmap_margin[:, None]  # (n, S)
            sph = sphere_distance_only(positions, self.point_radii, self.centers, radii)
        else:  # a prediction of the first sphere (the streamed hand) replaces the recording
            centres = self.hand if hand is None else hand
            radius = self.radius if inflation is None else self.radius + inflation
            sph = sphere_distance_only(positions, self.point_radii, centres, radius)
        out = {"costmap": sph}
        if self.sdf is not None:
            far = None if exact else _FAR_STATIC + float(self.point_radii.max())
            out["static"] = self._static(positions, far)
        if self.person.active:
            if body is None and hand is not None:
                body = np.broadcast_to(
                    self.body_joints[0], (len(positions), *self.body_joints[0].shape)
                )
            far = None if exact else _FAR_STATIC  # beyond every cost band
            out["person"] = person_field(self, positions, joints=body, far=far)
        return out

    def evaluate(
        self,
        Q: np.ndarray,
        *,
        exact: bool = True,
        hand: np.ndarray | None = None,
        inflation: np.ndarray | None = None,
        body: np.ndarray | None = None,
    ) -> Evaluation:
        """Body-point kinematics and field distances of a full (n, d) trajectory
        (``hand`` and ``inflation`` as for :meth:`fields`)."""
        frames = self.distance.frames(Q)
        return Evaluation(
            positions=frames.positions,
            fields=self.fields(
                frames.positions, exact=exact, hand=hand, inflation=inflation, body=body
            ),
            jacobian_transpose=lambda v: self.distance.apply_jacobian_transpose(frames, v),
        )

    def ee_positions(self, Q: npt.ArrayLike) -> np.ndarray:
        """(n, 3) [m] end-effector site positions along a trajectory."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        m, d = self.scene.model, self.distance.data
        out = np.empty((len(Q), 3))
        for t, q in enumerate(Q):
            d.qpos[self.scene.arm_qpos_adr] = q
            mujoco.mj_kinematics(m, d)
            out[t] = d.site_xpos[self.scene.ee_site_id]
        return out

    def costmap_clearance(self, q: npt.ArrayLike, k: int) -> float:
        """[m] smallest signed distance of the arm at ``q`` to the costmap at waypoint ``k``."""
        pos = self.distance.frames(np.atleast_2d(q)).positions
        d = sphere_distance_only(pos, self.point_radii, self.centers[k : k + 1], self.sphere_radii)
        return float(d.distance.min())

    # ------------------------------------------------------------------ goals and inits
    def goal_from_target(
        self,
        target: npt.ArrayLike,
        q_seed: npt.ArrayLike,
        *,
        policy: str = GOAL_POLICIES[0],
        margin: float = _GOAL_MARGIN,
        extra_seeds: tuple[np.ndarray, ...] = (),
    ) -> GoalInfo:
        """Solve the goal IK for a Cartesian target, clear of the static obstacles, moving it
        out of the costmap if asked.

        The IK (:func:`mjcost.plan.goal_search.closest_clear_configuration`) runs from ``q_seed``,
        then ``extra_seeds``, then the home pose. When its solution puts the arm into the
        costmap at the final time or into a static obstacle, the search runs again under
        clearance constraints for every body point: another IK branch may reach the target
        clear (the goal is kept); otherwise, for a goal in the costmap under ``"project"``, the
        clear configuration whose end effector is closest to the target becomes the projected
        goal. A target the arm cannot reach at all is never projected: it stays the goal and
        the plan ends GOAL_UNREACHABLE.

        Args:
            target: (3,) [m] requested end-effector position at the final time.
            q_seed: (n,) [rad] IK warm start.
            policy: ``"project"`` or ``"keep"`` (a goal in the costmap stays, the plan is then
                infeasible).
            margin: [m] clearance every body point of a constrained goal keeps.
            extra_seeds: Further configurations to start the search from (e.g. the start).
        """
        if policy not in GOAL_POLICIES:
            raise InvalidParameterError(
                f"unknown goal_policy {policy!r}; valid choices: {', '.join(GOAL_POLICIES)}"
            )
        req = np.asarray(target, dtype=float)
        k = self.n - 1
        seeds = [np.asarray(q_seed, dtype=float), *extra_seeds, self.scene.home_q]
        # Plain IK first: damped least squares from the seed (a millisecond when the seed is
        # near, as the end of the retargeted path is), SLSQP from every seed when it stalls.
        q_dls, e_dls = self.ik.track(req[None], seeds[0], tol=0.5 * REACH_TOLERANCE, posture=False)
        if e_dls[0] <= REACH_TOLERANCE:
            reach = GoalSearchResult(q_dls[0], float(e_dls[0]), True, np.inf)
        else:
            reach = closest_clear_configuration(self, req, seeds, costmap=False, static=False)
        reached = reach.error_m <= REACH_TOLERANCE
        inside = self.costmap_clearance(reach.q, k) < 0
        if inside and policy == "keep":
            return GoalInfo(reach.q, req, req, True, False, 0.0, reach.error_m, True)
        if not inside and self._static_clear(reach.q):
            return GoalInfo(reach.q, req, req, False, False, 0.0, reach.error_m, False)
        starts = [reach.q, *seeds]
        if inside:  # a near-clear start: IK of the target moved radially out of the spheres
            centre = self.hand[k]
            u = req - centre
            u = u / max(float(np.linalg.norm(u)), 1e-9)
            out_of = centre + u * (self.radius + _RADIAL_SEED_M)
            starts.insert(0, self.ik.track(out_of[None], reach.q)[0][0])
        clear = closest_clear_configuration(
            self,
            req,
            _distinct(starts),
            costmap=True,
            static=True,
            margin=margin,
            first_feasible=inside and reached,  # a projection: the nearest clear one will do
        )
        if not clear.feasible:  # nothing clear near: keep the IK solution (the plan fails)
            return GoalInfo(reach.q, req, req, inside, False, 0.0, reach.error_m, inside)
        if not inside or not reached or clear.error_m <= REACH_TOLERANCE:
            # another branch reaches the target clear, or it is out of reach, or only a static
            # obstacle is in the way: the plan is judged against the requested target
            return GoalInfo(clear.q, req, req, inside, False, 0.0, clear.error_m, False)
        ee = self.ee_positions(clear.q)[0]
        shift = float(np.linalg.norm(ee - req))
        return GoalInfo(clear.q, ee, req, True, True, shift, shift, False)

    def _static_clear(self, q: np.ndarray) -> bool:
        """The arm at ``q`` keeps every movable body point out of the static obstacles and
        (when it is an obstacle) out of the person at the final waypoint."""
        pos = self.distance.frames(np.atleast_2d(q)).positions
        if self.person.active:
            if float(person_field(self, pos, -1).distance.min()) < 0:
                return False
        if self.sdf is None:
            return True
        return bool(self._static(pos, None).distance.min() >= 0.0)

    def demonstrator_hand_path(self) -> np.ndarray:
        """(n, 3) [m] r's hand path relative to r's right shoulder, anchored where the shoulder
        is at the end of the clip (where the arm base stands).

        A demonstrator who steps towards h moves its hand by walking as well as by its arm; the
        arm cannot walk, so the path keeps the arm's part of the motion and ends at r's
        terminal hand position (the goal) exactly.
        """
        hand = self.replay.robot_hand_path(self.times)
        robot = self.replay.robot_body
        if robot is None:
            raise InvalidParameterError(
                "retargeting follows the demonstrator's hand: give the replay a robot_body"
            )
        shoulder = self.replay.track(robot, "ShoulderRight", self.times).pos
        return hand - shoulder + shoulder[-1]

    def line(self, q_start: npt.ArrayLike, q_goal: npt.ArrayLike) -> np.ndarray:
        """(n, d) straight line in joint space."""
        s = np.linspace(0.0, 1.0, self.n)[:, None]
        return (1 - s) * np.asarray(q_start, float) + s * np.asarray(q_goal, float)

    def retarget(
        self,
        q_start: npt.ArrayLike,
        q_goal: npt.ArrayLike,
        *,
        goal_target: npt.ArrayLike | None = None,
        blend: float = _BLEND,
        smooth_s: float = _SMOOTH_S,
    ) -> np.ndarray:
        """(n, d) IK of r's recorded hand path, blended from the start and into the goal.

        The path starts where the arm's end effector is at ``q_start`` (the demonstrator's hand
        hung somewhere else) and merges into r's path over the first ``blend`` fraction of the
        waypoints; over the last ``blend`` it merges into ``goal_target`` (the possibly
        projected goal). The endpoints are exactly ``q_start`` and ``q_goal``. The recorded
        path is low-pass filtered first (Gaussian, ``smooth_s`` [s] standard deviation).
        """
        targets, Q = self._path_ik(q_start, blend, smooth_s)
        if goal_target is not None:
            s = np.linspace(0.0, 1.0, self.n)
            end = _smoothstep(np.clip((s - (1 - blend)) / blend, 0, 1))[:, None]
            targets = targets + end * (np.asarray(goal_target, float) - targets[-1])
            # The IK is sequential: up to the blend into the goal it is the path's own.
            i0 = max(int(np.argmax(end[:, 0] > 0)), 1)
            Q = Q.copy()
            Q[i0:] = self.ik.track(targets[i0:], Q[i0 - 1])[0]
        else:
            Q = Q.copy()
        Q[0] = np.asarray(q_start, float)
        Q[-1] = np.asarray(q_goal, float)
        return np.clip(_low_pass(Q, self.dt), self.lower, self.upper)

    def _path_ik(
        self, q_start: npt.ArrayLike, blend: float, smooth_s: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(targets (n, 3) [m], Q (n, d) [rad])``: r's smoothed hand path blended from the
        arm's end effector at ``q_start``, and its IK warm-started from ``q_start`` (memoized:
        the goal seed and the retargeted initialisation share it)."""
        qs = np.asarray(q_start, dtype=float)
        key = (qs.tobytes(), blend, smooth_s, self.n, float(self.times[0]), self.dt)
        if key not in self._path_ik_memo:
            path = self.demonstrator_hand_path()  # (n, 3)
            if smooth_s > 0:  # Kinect jitter would otherwise become joint jerk through the IK
                sigma = smooth_s / self.dt
                path = scipy.ndimage.gaussian_filter1d(path, sigma, axis=0, mode="nearest")
            ee0 = self.ee_positions(qs)[0]
            s = np.linspace(0.0, 1.0, self.n)
            ramp = _smoothstep(np.clip(s / blend, 0, 1))[:, None]  # 0 -> 1 over the first part
            targets = path + (1 - ramp) * (ee0 - path[0])
            Q, _ = self.ik.track(targets, qs)
            self._path_ik_memo.clear()  # one start at a time
            self._path_ik_memo[key] = (targets, Q)
        return self._path_ik_memo[key]

    @functools.cached_property
    def _noise_factor(self) -> np.ndarray:
        """(n - 2, n - 2) Cholesky factor of A⁻¹, the covariance of CHOMP's smooth noise."""
        from mjcost.plan.chomp import smoothness_matrix

        A, _ = smoothness_matrix(self.n, self.dt)
        return np.linalg.cholesky(np.linalg.inv(A))

    def _smooth_noise(self, rng: np.random.Generator, sigma: float) -> np.ndarray:
        """(n, d) smooth random perturbation, zero at the endpoints: N(0, A⁻¹) scaled to sigma."""
        z = self._noise_factor @ rng.standard_normal((self.n - 2, len(self.lower)))
        z *= sigma / max(float(np.abs(z).max()), 1e-12)
        out = np.zeros((self.n, len(self.lower)))
        out[1:-1] = z
        return out

    # ------------------------------------------------------------------ planning
    def optimize(self, Q0: npt.ArrayLike, config: ChompConfig | None = None) -> ChompResult:
        """Run CHOMP from ``Q0`` (its endpoints stay fixed)."""
        config = ChompConfig() if config is None else config
        return optimize(Q0, self.evaluator(config), self.dt, self.lower, self.upper, config)

    def evaluator(
        self,
        config: ChompConfig,
        *,
        hand: np.ndarray | None = None,
        inflation: np.ndarray | None = None,
        body: np.ndarray | None = None,
    ) -> Callable[[np.ndarray], Evaluation]:
        """The trajectory evaluation CHOMP runs under ``config``: static-SDF lookups are skipped
        far from every obstacle when the clearance band cannot reach them (``hand`` and
        ``inflation`` as for :meth:`fields`)."""
        return functools.partial(
            self.evaluate,
            exact=config.epsilon >= _FAR_STATIC,
            hand=hand,
            inflation=inflation,
            body=body,
        )

    def plan(
        self,
        *,
        q_start: npt.ArrayLike | None = None,
        goal_q: npt.ArrayLike | None = None,
        goal_xyz: npt.ArrayLike | None = None,
        init: str = INIT_METHODS[0],
        goal_policy: str = GOAL_POLICIES[0],
        config: ChompConfig | None = None,
        rng: np.random.Generator | None = None,
        n_restarts: int = 3,
        restart_sigma: float = 0.3,
        fallback_init: bool = True,
        goal_tolerance: float = DEFAULT_GOAL_TOLERANCE,
        retime_rounds: int = DEFAULT_RETIME_ROUNDS,
    ) -> PlanOutcome:
        """The whole pipeline: start, goal, initial trajectory, CHOMP, executed timing, verdict.

        Defaults follow the paper's scenario: start at the arm's home pose, goal = IK of r's
        terminal hand position, initial trajectory retargeted from r's hand path.

        Args:
            q_start: (n,) [rad] start configuration (default home, moved clear of the person
                when it covers home at t = 0: :func:`mjcost.plan.person.default_start`).
            goal_q: (n,) [rad] goal configuration (exclusive with ``goal_xyz``).
            goal_xyz: (3,) [m] Cartesian end-effector goal (default: r's terminal hand).
            init: ``"retarget"`` or ``"line"``.
            goal_policy: ``"project"`` or ``"keep"`` for a goal inside the costmap.
            config: CHOMP parameters.
            rng: Enables up to ``n_restarts`` perturbed restarts when CHOMP ends inside the
                costmap; the same generator state gives the same trajectory.
            n_restarts: Restart budget.
            restart_sigma: [rad] scale of the restart perturbation.
            fallback_init: When CHOMP ends inside the costmap, also optimize from the other
                initialisation (line <-> retarget) and keep the better result.
            goal_tolerance: [m] end-effector goal tolerance of the verdict.
            retime_rounds: When the plan enters the costmap or an obstacle at its executed
                timing (slower than the recording, so the person is elsewhere when the arm
                passes; or between waypoints), CHOMP runs again with the costmap where the
                person is when the arm passes each waypoint and a wider clearance band, at most
                this many times; the clearest plan is kept.

        Returns:
            The outcome; ``outcome.verdict`` says whether it succeeded and why not.
        """
        if init not in INIT_METHODS:
            raise InvalidParameterError(
                f"unknown init {init!r}; valid choices: {', '.join(INIT_METHODS)}"
            )
        if goal_q is not None and goal_xyz is not None:
            raise InvalidParameterError("give goal_q or goal_xyz, not both")
        if not (np.isfinite(goal_tolerance) and goal_tolerance > 0):
            raise InvalidParameterError(f"goal_tolerance must be > 0 [m], got {goal_tolerance}")
        if retime_rounds < 0:
            raise InvalidParameterError(f"retime_rounds must be >= 0, got {retime_rounds}")
        t0 = time.perf_counter()
        qs = default_start(self) if q_start is None else _check_q(q_start, self, "q_start")
        if goal_q is not None:
            qg = _check_q(goal_q, self, "goal_q")
            inside = self.costmap_clearance(qg, self.n - 1) < 0
            goal = GoalInfo(qg, None, None, inside, False, 0.0, 0.0, inside)
        else:
            if goal_xyz is None:
                goal_xyz = self.replay.robot_hand_path(self.times[-1:])[0]
            goal_xyz = np.asarray(goal_xyz, dtype=float)
            if goal_xyz.shape != (3,) or not np.all(np.isfinite(goal_xyz)):
                raise InvalidParameterError(
                    f"goal_xyz must be 3 finite numbers [m], got {goal_xyz}"
                )
            seed = qs
            if init == "retarget":  # seed the goal IK at the end of r's retargeted path
                seed = self._path_ik(qs, _BLEND, _SMOOTH_S)[1][-1]
            goal = self.goal_from_target(goal_xyz, seed, policy=goal_policy, extra_seeds=(qs,))
            # a continuous joint's goal angle within half a turn of the start (same pose)
            goal = dataclasses.replace(goal, q=unwrap_towards(goal.q, qs, self._continuous))
        if init == "retarget":
            Q0 = self.retarget(qs, goal.q, goal_target=goal.target_m)
        else:
            Q0 = self.line(qs, goal.q)
        init_seconds = time.perf_counter() - t0
        config = ChompConfig() if config is None else config
        result = self.optimize(Q0, config)
        init_used, base = init, Q0
        restarts = 0
        # No restart or other initialisation can clear a fixed end or the immovable points.
        fixed_end = result.status in (Status.START_IN_COSTMAP, Status.GOAL_IN_COSTMAP)
        fixed_end = fixed_end or self.blocked_by_costmap(1) > 0

        def keep_better(trial: ChompResult) -> bool:
            """Keep the less penetrating result; the time and work spent count either way."""
            nonlocal result
            better = trial.max_penetration < result.max_penetration
            result = dataclasses.replace(
                trial if better else result,
                seconds=result.seconds + trial.seconds,
                evaluations=result.evaluations + trial.evaluations,
            )
            return better

        if not result.collision_free and not fixed_end and fallback_init:
            # CHOMP is local: a retargeted motion deep inside the costmap can sit in a basin
            # the straight line avoids, and vice versa. Try the other initialisation.
            other = "line" if init == "retarget" else "retarget"
            if other == "line":
                Q1 = self.line(qs, goal.q)
            else:
                Q1 = self.retarget(qs, goal.q, goal_target=goal.target_m)
            if keep_better(self.optimize(Q1, config)):
                init_used, base = other, Q1
        if rng is not None:
            # Then retry from smooth random perturbations of the better start (noise ~
            # N(0, sigma^2 A^-1), as CHOMP's HMC variant).
            while not fixed_end and not result.collision_free and restarts < n_restarts:
                restarts += 1
                keep_better(self.optimize(base + self._smooth_noise(rng, restart_sigma), config))
        # Never hand back something worse than the start without saying so.
        initial_metrics = trajectory_metrics(self, Q0)
        initial_pen = max(
            float(initial_metrics["max_penetration_m"]),  # type: ignore[arg-type]
            float(initial_metrics.get("max_body_penetration_m", 0.0)),  # type: ignore[arg-type]
        )
        kept_initial = bool(result.max_penetration > initial_pen)
        if kept_initial:
            result = dataclasses.replace(result, trajectory=Q0.copy(), max_penetration=initial_pen)
        # The executed timing, the dense check and, when the arm now meets the person somewhere
        # else, bounded re-optimization against the costmap where it will be.
        Q = result.trajectory
        timing, checks = self._execute(Q, goal, goal_tolerance)
        verdict = judge(checks)
        reopt = 0
        cfg = config
        while (
            verdict.status in (PlanStatus.IN_COSTMAP, PlanStatus.TOUCHES_PERSON)
            and reopt < retime_rounds
            and not kept_initial
        ):
            reopt += 1
            cfg = dataclasses.replace(cfg, epsilon=cfg.epsilon * _RETIME_EPSILON_GROWTH)
            moved = self.with_costmap_at(self.times[0] + timing.waypoint_times)
            # and a thicker costmap inside the trajectory (not at its fixed ends): dips between
            # waypoints and timing shifts of a few mm then stay clear
            depth = max(2.0 * checks.max_penetration_m, _RETIME_MARGIN)
            moved.costmap_margin = min(reopt * depth, _RETIME_MARGIN_MAX) * self._end_taper()
            trial = moved.optimize(Q, cfg)
            result = dataclasses.replace(
                result,
                seconds=result.seconds + trial.seconds,
                evaluations=result.evaluations + trial.evaluations,
                iterations=result.iterations + trial.iterations,
            )
            t2, c2 = self._execute(trial.trajectory, goal, goal_tolerance)
            v2 = judge(c2)
            if v2.success or _worst_overlap(c2) < _worst_overlap(checks):
                Q, timing, checks, verdict = trial.trajectory, t2, c2, v2
                result = dataclasses.replace(result, trajectory=Q, log=result.log + trial.log)
        total_seconds = time.perf_counter() - t0
        metrics = {
            "initial": initial_metrics,
            "optimized": trajectory_metrics(self, Q),
        }
        metrics["initial"].update(
            status="INITIAL", plan_time_s=init_seconds, iterations=0, init=init
        )
        chomp_status = result.status
        if chomp_status is not Status.START_IN_COSTMAP and goal.still_in_costmap:
            chomp_status = Status.GOAL_IN_COSTMAP
        metrics["optimized"].update(
            status=verdict.status.name,
            status_message=verdict.reason,
            success=verdict.success,
            chomp_status=chomp_status.name,
            plan_time_s=total_seconds,
            chomp_time_s=result.seconds,
            iterations=result.iterations,
            evaluations=result.evaluations,
            restarts=restarts,
            reoptimizations=reopt,
            init_used=init_used,
            kept_initial=kept_initial,
            **timing.summary(self.limits),
            limits_source=self.limits.summary()["limits_source"],
            checks=checks.summary(),
        )
        return PlanOutcome(
            times=self.times,
            initial=Q0,
            optimized=Q,
            chomp=dataclasses.replace(result, status=chomp_status),
            goal=goal,
            init_method=init,
            init_seconds=init_seconds,
            metrics=metrics,
            verdict=verdict,
            timing=timing,
            limits=self.limits,
        )

    def _end_taper(self) -> np.ndarray:
        """(n,) 0 at the fixed endpoints rising to 1 over ``_TAPER_WAYPOINTS`` waypoints."""
        k = np.arange(self.n)
        return np.clip(np.minimum(k, self.n - 1 - k) / _TAPER_WAYPOINTS, 0.0, 1.0)

    def _execute(
        self, Q: np.ndarray, goal: GoalInfo, goal_tolerance: float
    ) -> tuple[Timing, PlanChecks]:
        """Time-parameterize ``Q`` and measure it at the executed timing (dense grid)."""
        if not np.all(np.isfinite(Q)):
            nan = float("nan")
            timing = time_parameterize(self.times, self.line(Q[0], Q[0]), self.limits)
            return timing, PlanChecks(False, 0, 0, 0, nan, goal_tolerance, nan, None, 0, 0, 0, 0)
        timing = time_parameterize(self.times, Q, self.limits)
        return timing, self.executed_checks(timing, goal, goal_tolerance)

    def executed_checks(
        self, timing: Timing, goal: GoalInfo, goal_tolerance: float = DEFAULT_GOAL_TOLERANCE
    ) -> PlanChecks:
        """The verdict's numbers of an executed timing, on its dense grid: the person moves on
        the recording's clock (starting with the plan, holding the last pose after the clip)."""
        # the person moves until the recording's last frame (a pinned costmap: the grid's end)
        last = self.times[-1] if self._pinned else max(self.times[-1], self.replay.times[-1])
        t = timing.check_times(last - self.times[0])  # (T,) [s]
        q = timing.spline(t)  # (T, d) [rad]
        clock = self.times[0] + t
        pos = self.distance.frames(q).positions  # (T, P, 3) [m]
        centres = self.costmap_centres(clock)  # (T, S, 3) [m]
        d = sphere_distance_only(pos, self.point_radii, centres, self.sphere_radii).distance
        min_static = None
        if self.sdf is not None:
            min_static = float(self._static(pos, None).distance.min())
        fixed = d[:, self._fixed_points]
        viol = np.maximum(q - self.upper, 0) + np.maximum(self.lower - q, 0)
        ee = self.ee_positions(q[-1])[0]
        target = goal.target_m if goal.target_m is not None else self.ee_positions(goal.q)[0]
        if goal.projected and goal.shift_m > self.radius + _PROJECTION_SLACK:
            target = goal.requested_m  # not moved out of the costmap: replaced by another goal
        ratios = timing.ratios(self.limits)
        return PlanChecks(
            **body_checks(self, pos, clock, goal.requested_m),  # type: ignore[arg-type]
            finite=bool(np.all(np.isfinite(q))),
            start_penetration_m=float(max(0.0, -d[0].min())),
            goal_penetration_m=float(max(0.0, -d[-1].min())),
            base_penetration_m=float(max(0.0, -fixed.min())) if fixed.size else 0.0,
            goal_error_m=float(np.linalg.norm(ee - target)),
            goal_tolerance_m=float(goal_tolerance),
            max_penetration_m=float(max(0.0, -d.min())),
            min_static_clearance_m=min_static,
            position_violation_rad=float(viol.max()),
            velocity_ratio=ratios["velocity"],
            acceleration_ratio=ratios["acceleration"],
            jerk_ratio=ratios["jerk"],
        )

    def executed_problem(self, timing: Timing) -> tuple[PlanningProblem, np.ndarray]:
        """``(problem, Q)``: this problem on the executed timing's dense grid (recording clock)
        and the trajectory sampled on it, e.g. for :mod:`mjcost.check.validate`."""
        t, q, _, _ = timing.dense()
        return self.retimed(self.times[0] + t), q


def _distinct(qs: list[np.ndarray], tol: float = 1e-3) -> list[np.ndarray]:
    """``qs`` without the configurations within ``tol`` [rad] of an earlier one."""
    out: list[np.ndarray] = []
    for q in qs:
        if all(float(np.max(np.abs(q - o))) > tol for o in out):
            out.append(q)
    return out


def _worst_overlap(c: PlanChecks) -> float:
    """[m] the deeper of the costmap and the static penetration of an executed check."""
    static = 0.0 if c.min_static_clearance_m is None else max(0.0, -c.min_static_clearance_m)
    body = c.body_penetration_m if c.body_obstacle else 0.0
    return max(c.max_penetration_m, static, body)


def sphere_distance_only(
    positions: np.ndarray,
    point_radii: np.ndarray,
    centers: np.ndarray,
    radius: float | np.ndarray,
) -> FieldDistances:
    """Signed distance (n, P) and unit normal (n, P, 3) of point spheres to a moving sphere,
    or with centres (n, S, 3) and radii (S,) to the union of S spheres (one batched query).

    Like :func:`mjcost.sim.distance.sphere_distance` without the joint-space gradient (CHOMP
    forms it from the normals). A point exactly at the centre gets the normal +z.
    """
    # +z rather than a zero normal: CHOMP must still push a point out of the centre.
    if np.ndim(centers) == 3:
        d, normal = spheres_signed_distance(
            positions, point_radii, centers, radius, at_centre=(0.0, 0.0, 1.0)
        )
        return FieldDistances(distance=d, normal=normal)
    d, normal = sphere_signed_distance(
        positions, point_radii, centers, radius, at_centre=(0.0, 0.0, 1.0)
    )
    return FieldDistances(distance=d, normal=normal)


def trajectory_metrics(problem: PlanningProblem, Q: npt.ArrayLike) -> dict[str, object]:
    """Safety and quality numbers of a trajectory on the problem's time grid.

    Returns:
        ``min_clearance_m`` (smallest signed distance of any body point to the costmap over
        time, negative inside), ``max_penetration_m``, ``static_collision_free`` and
        ``min_static_clearance_m``, ``joint_limit_violation_rad``, ``mean_sq_jerk``
        [rad²/s⁶, mean over joints and waypoints of the squared third derivative],
        ``path_length_m`` (end-effector), ``duration_s``.
    """
    Q = np.asarray(Q, dtype=float)
    ev = problem.evaluate(Q)
    d = ev.fields["costmap"].distance
    static = ev.fields.get("static")
    min_static = float(static.distance.min()) if static is not None else float("inf")
    viol = np.maximum(Q - problem.upper, 0) + np.maximum(problem.lower - Q, 0)
    jerk = np.diff(Q, n=3, axis=0) / problem.dt**3
    ee = problem.ee_positions(Q)
    person = ev.fields.get("person")
    body = (
        {}
        if person is None
        else {"max_body_penetration_m": float(max(0.0, -person.distance.min()))}
    )
    return {
        **body,
        "min_clearance_m": float(d.min()),
        "max_penetration_m": float(max(0.0, -d.min())),
        "static_collision_free": bool(min_static >= 0.0),
        "min_static_clearance_m": min_static if np.isfinite(min_static) else None,
        "joint_limit_violation_rad": float(viol.max()),
        "mean_sq_jerk": float(np.mean(jerk**2)) if len(jerk) else 0.0,
        "path_length_m": float(np.sum(np.linalg.norm(np.diff(ee, axis=0), axis=1))),
        "duration_s": float(problem.times[-1] - problem.times[0]),
    }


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


def _check_q(q: npt.ArrayLike, problem: PlanningProblem, name: str) -> np.ndarray:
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
