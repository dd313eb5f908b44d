"""Position inverse kinematics of the arm's end-effector site, with mink.

mink (the maintained MuJoCo differential-IK library) solves one small QP per iteration: a frame
task pulls the end-effector site to the target, a light posture task keeps the redundant joints
near a reference pose, and configuration limits keep every iterate inside the joint limits.
Joints of the scene that are not arm joints (e.g. gripper fingers) are frozen.
"""

from __future__ import annotations

import dataclasses

import mink
import mujoco
import numpy as np
import numpy.typing as npt

from mjcost.errors import InvalidParameterError
from mjcost.sim.compiled_scene import Scene

__all__ = ["IkResult", "PositionIK"]

# track(): a step that leaves the error above this fraction of the previous one has stalled.
_STALL = 0.999


@dataclasses.dataclass(frozen=True)
class IkResult:
    """Outcome of one IK solve.

    Attributes:
        q: (n,) [rad] arm configuration.
        error_m: [m] remaining distance from the end-effector site to the target.
        iterations: QP iterations used.
        converged: ``error_m <= tol``.
    """

    q: np.ndarray
    error_m: float
    iterations: int
    converged: bool


class PositionIK:
    """Reach Cartesian targets with the scene arm's end-effector site.

    Args:
        scene: The scene (its arm joints, limits and end-effector site).
        posture: (n,) [rad] reference configuration of the posture task (default home).
        posture_cost: Weight of the posture task relative to the position task.
        solver: QP solver name for qpsolvers (daqp is installed with mjcost).
        damping: Levenberg-Marquardt damping of the QP.
        avoid: Geom-id groups ``(arm geoms, obstacle geoms)`` to keep apart with mink's
            collision-avoidance limit when ``solve(..., avoid=True)`` (works for non-colliding
            costmap geoms too: it uses MuJoCo's signed geom distance).
        avoid_margin: [m] default minimum distance those pairs keep.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        posture: npt.ArrayLike | None = None,
        posture_cost: float = 1e-2,
        solver: str = "daqp",
        damping: float = 1e-3,
        avoid: tuple[list[int], list[int]] | None = None,
        avoid_margin: float = 0.01,
    ) -> None:
        self.scene = scene
        model = scene.model
        self.model = model
        self._qadr = np.asarray(scene.arm_qpos_adr)
        self._conf = mink.Configuration(model)
        site = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, scene.ee_site_id)
        self._ee = mink.FrameTask(site, "site", position_cost=1.0, orientation_cost=0.0)
        q_ref = np.array(model.qpos0)
        q_ref[self._qadr] = scene.home_q if posture is None else np.asarray(posture, float)
        self._q_ref = q_ref[self._qadr].copy()  # (n,) [rad] posture of track()
        self._posture_weight = float(posture_cost) ** 2
        self._track_data = mujoco.MjData(model)  # track()'s own state
        self._posture = mink.PostureTask(model, cost=posture_cost)
        self._posture.set_target(q_ref)
        self._limits = [mink.ConfigurationLimit(model, gain=0.95)]
        arm_dofs = set(int(a) for a in scene.arm_dof_adr)
        frozen = [i for i in range(model.nv) if i not in arm_dofs]
        self._constraints = [mink.DofFreezingTask(model, dof_indices=frozen)] if frozen else []
        self._solver = solver
        self._damping = float(damping)
        self._avoid_pairs = None if avoid is None else [(list(avoid[0]), list(avoid[1]))]
        self._avoid_margin = float(avoid_margin)
        self._avoid_limits: dict[float, mink.CollisionAvoidanceLimit] = {}

    def _avoid_limit(self, margin: float | None) -> mink.CollisionAvoidanceLimit:
        if self._avoid_pairs is None:
            raise InvalidParameterError("solve(avoid=True) needs PositionIK(avoid=...)")
        margin = self._avoid_margin if margin is None else float(margin)
        if margin not in self._avoid_limits:
            self._avoid_limits[margin] = mink.CollisionAvoidanceLimit(
                self.model,
                self._avoid_pairs,
                minimum_distance_from_collisions=margin,
                collision_detection_distance=margin + 0.25,
            )
        return self._avoid_limits[margin]

    @property
    def data(self) -> mujoco.MjData:
        """The IK's own MjData (set mocap poses here before an avoiding solve)."""
        return self._conf.data

    def solve(
        self,
        target: npt.ArrayLike,
        q0: npt.ArrayLike,
        *,
        tol: float = 1e-3,
        max_iter: int = 100,
        avoid: bool = False,
        avoid_margin: float | None = None,
    ) -> IkResult:
        """Move the end-effector site to ``target`` starting from ``q0``.

        Args:
            target: (3,) [m] world position.
            q0: (n,) [rad] initial arm configuration (warm start).
            tol: [m] position tolerance.
            max_iter: Iteration cap.
            avoid: Apply the collision-avoidance limit given at construction: the site then
                stops as close to the target as it can while the pairs keep their margin.
            avoid_margin: [m] that margin (default: the constructor's).

        Returns:
            The configuration reached; ``converged`` is False when the target is out of reach
            (the site then ends as close as the joint limits allow).
        """
        p = np.asarray(target, dtype=np.float64)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidParameterError(f"IK target must be 3 finite numbers [m], got {target!r}")
        q = np.array(self.model.qpos0)
        q[self._qadr] = np.asarray(q0, dtype=np.float64)
        self._conf.update(q)
        self._ee.set_target(mink.SE3.from_translation(p))
        limits = self._limits + [self._avoid_limit(avoid_margin)] if avoid else self._limits
        site = self._ee.frame_name

        def error() -> float:
            pos = self._conf.get_transform_frame_to_world(site, "site").translation()
            return float(np.linalg.norm(pos - p))

        err = error()
        it = 0
        while err > tol and it < max_iter:
            it += 1
            vel = mink.solve_ik(
                self._conf,
                [self._ee, self._posture],
                1.0,
                self._solver,
                damping=self._damping,
                limits=limits,
                constraints=self._constraints or None,
            )
            self._conf.integrate_inplace(vel, 1.0)
            err = error()
            if avoid and float(np.max(np.abs(vel))) < 1e-6:
                break  # stopped against the obstacle: as close as it gets
        return IkResult(
            q=self._conf.q[self._qadr].copy(), error_m=err, iterations=it, converged=err <= tol
        )

    def track(
        self,
        targets: npt.ArrayLike,
        q0: npt.ArrayLike,
        *,
        tol: float = 2e-3,
        max_iter: int = 30,
        posture: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Solve a sequence of targets, each warm-started from the previous solution.

        Consecutive targets of a path are close, so each needs one or two steps; instead of a
        mink QP per step (about a millisecond of Python), each step is the same objective's
        unconstrained solution in closed form: the damped least-squares step

            dq = (JᵀJ + (w_p + λ) I)⁻¹ (Jᵀ e + w_p (q_ref − q)),

        with the posture weight ``w_p = posture_cost²`` and the damping ``λ`` of the QP, then
        clipped into the joint limits (the QP's configuration limit as a projection).

        Args:
            targets: (T, 3) [m] world positions.
            q0: (n,) [rad] configuration to start the first solve from.
            tol: [m] position tolerance of each target.
            max_iter: Steps per target.
            posture: Pull the redundant joints towards the posture (``w_p``); without it the
                steps converge to the target exactly (no posture residual).

        Returns:
            ``(q, error)``: (T, n) [rad] configurations and (T,) [m] remaining errors.
        """
        P = np.asarray(targets, dtype=np.float64)
        if P.ndim != 2 or P.shape[1] != 3 or not np.all(np.isfinite(P)):
            raise InvalidParameterError(f"targets must be finite (T, 3) [m], got shape {P.shape}")
        m = self.model
        d = self._track_data
        n = len(self._qadr)
        lo, hi = self.scene.joint_limits[:, 0], self.scene.joint_limits[:, 1]
        q_ref = self._q_ref
        w_p = self._posture_weight if posture else 0.0
        reg = (w_p + self._damping) * np.eye(n)
        jacp = np.zeros((3, m.nv))
        site, dadr, qadr = self.scene.ee_site_id, self.scene.arm_dof_adr, self._qadr
        out = np.empty((len(P), n))
        err = np.empty(len(P))
        q = np.clip(np.asarray(q0, dtype=np.float64), lo, hi)
        xpos = d.site_xpos[site]  # a view: updated by every mj_kinematics
        for t, p in enumerate(P):
            e_prev = np.inf
            for it in range(max_iter + 1):
                d.qpos[qadr] = q
                mujoco.mj_kinematics(m, d)
                e = p - xpos
                e_norm = float(np.sqrt(e @ e))
                if e_norm <= tol or it == max_iter or e_norm > _STALL * e_prev:
                    break  # reached, out of steps, or stalled (out of reach, at a limit)
                e_prev = e_norm
                mujoco.mj_comPos(m, d)
                mujoco.mj_jacSite(m, d, jacp, None, site)
                J = jacp[:, dadr]  # (3, n)
                dq = np.linalg.solve(J.T @ J + reg, J.T @ e + w_p * (q_ref - q))
                q = np.clip(q + dq, lo, hi)
            out[t] = q
            err[t] = e_norm
        return out, err
