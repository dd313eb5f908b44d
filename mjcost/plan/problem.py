"""The planning problem's geometry: the scene, the replayed person, the waypoint clock, the fields.

:class:`ProblemGeometry` ties a scene, a human replay and a time grid together: the arm's body
points (:class:`mjcost.sim.distance.ArmDistance`), the costmap spheres on h's moving joints, the
static obstacles as a precomputed signed distance field and the person's body
(:mod:`mjcost.plan.person`). Every stage of the planner (:mod:`mjcost.plan.stages`) measures
clearance through its :meth:`~ProblemGeometry.fields` / :meth:`~ProblemGeometry.evaluate`, so a
new field is added here once. :class:`mjcost.plan.planner.PlanningProblem` is this geometry
with the planner's pipeline on top (``plan()``).
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable
from typing import TypeVar

import mujoco
import numpy as np
import numpy.typing as npt

from irl.data.recording import JOINT_NAMES
from mjcost.errors import InvalidParameterError
from mjcost.plan.chomp import optimize
from mjcost.plan.chomp_types import ChompConfig, ChompResult, Evaluation, FieldDistances
from mjcost.plan.person import joints_at, person_field
from mjcost.plan.timing import Timing
from mjcost.sim import _kernels
from mjcost.sim.body import PersonBody
from mjcost.sim.body import warm_up as body_warm_up
from mjcost.sim.distance import ArmDistance
from mjcost.sim.ik import PositionIK
from mjcost.sim.limits import JointLimits, arm_joint_limits, sampling_bounds
from mjcost.sim.replay import HumanReplay, HumanTrajectory
from mjcost.sim.scene import Scene
from mjcost.sim.sdf import GridSDF, build_static_sdf, static_geom_ids
from mjcost.sim.signed_distance import sphere_signed_distance, spheres_signed_distance

__all__ = ["ProblemGeometry", "sphere_distance_only"]

# Static obstacles are those within this distance [m] of the arm's reach when the SDF is built.
_SDF_MARGIN = 0.15
# The Panda's reach from its base [m], used to bound the SDF grid for unknown arms too.
_DEFAULT_REACH = 1.2
# [m] beyond this distance from every static obstacle's box the optimizer skips SDF lookups.
_FAR_STATIC = 0.1
# [m] static distance reported for the arm's fixed base points (beyond every cost band).
_FIXED_CLEAR = 1.0

_P = TypeVar("_P", bound="ProblemGeometry")


class ProblemGeometry:
    """A scene, a replayed human and a time grid: everything CHOMP measures.

    Built as :class:`mjcost.plan.planner.PlanningProblem` (which adds the planner on top).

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
        body_warm_up()  # and the person's capsule kernel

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

    def retimed(self: _P, times: npt.ArrayLike) -> _P:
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

    def with_costmap_at(self: _P, clock: npt.ArrayLike) -> _P:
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

    @functools.cached_property
    def _noise_factor(self) -> np.ndarray:
        """(n - 2, n - 2) Cholesky factor of A⁻¹, the covariance of CHOMP's smooth noise."""
        from mjcost.plan.chomp import smoothness_matrix

        A, _ = smoothness_matrix(self.n, self.dt)
        return np.linalg.cholesky(np.linalg.inv(A))

    # ------------------------------------------------------------------ CHOMP on these fields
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

    def executed_problem(self: _P, timing: Timing) -> tuple[_P, np.ndarray]:
        """``(problem, Q)``: this problem on the executed timing's dense grid (recording clock)
        and the trajectory sampled on it, e.g. for :mod:`mjcost.check.validate`."""
        t, q, _, _ = timing.dense()
        return self.retimed(self.times[0] + t), q


def sphere_distance_only(
    positions: np.ndarray,
    point_radii: np.ndarray,
    centers: np.ndarray,
    radius: float | np.ndarray,
) -> FieldDistances:
    """Signed distance (n, P) and unit normal (n, P, 3) of point spheres to a moving sphere,
    or with centres (n, S, 3) and radii (S,) to the union of S spheres (one batched query).

    Like :func:`mjcost.sim.signed_distance.sphere_distance` without the joint-space gradient (CHOMP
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
