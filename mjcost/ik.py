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
from mjcost.scene import Scene

__all__ = ["IkResult", "PositionIK"]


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
    """

    def __init__(
        self,
        scene: Scene,
        *,
        posture: npt.ArrayLike | None = None,
        posture_cost: float = 1e-2,
        solver: str = "daqp",
        damping: float = 1e-3,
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
        self._posture = mink.PostureTask(model, cost=posture_cost)
        self._posture.set_target(q_ref)
        self._limits = [mink.ConfigurationLimit(model, gain=0.95)]
        arm_dofs = set(int(a) for a in scene.arm_dof_adr)
        frozen = [i for i in range(model.nv) if i not in arm_dofs]
        self._constraints = [mink.DofFreezingTask(model, dof_indices=frozen)] if frozen else []
        self._solver = solver
        self._damping = float(damping)

    def solve(
        self,
        target: npt.ArrayLike,
        q0: npt.ArrayLike,
        *,
        tol: float = 1e-3,
        max_iter: int = 100,
    ) -> IkResult:
        """Move the end-effector site to ``target`` starting from ``q0``.

        Args:
            target: (3,) [m] world position.
            q0: (n,) [rad] initial arm configuration (warm start).
            tol: [m] position tolerance.
            max_iter: Iteration cap.

        Returns:
            The configuration reached; ``converged`` is False when the target is out of reach
            (the site then ends as close as the joint limits allow).
        """
        p = np.asarray(target, dtype=np.float64)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidParameterError(f"IK target must be 3 finite numbers [m], got {target}")
        q = np.array(self.model.qpos0)
        q[self._qadr] = np.asarray(q0, dtype=np.float64)
        self._conf.update(q)
        self._ee.set_target(mink.SE3.from_translation(p))
        err = np.inf
        it = 0
        for it in range(1, max_iter + 1):
            err = float(
                np.linalg.norm(
                    self._conf.get_transform_frame_to_world(
                        self._ee.frame_name, "site"
                    ).translation()
                    - p
                )
            )
            if err <= tol:
                it -= 1
                break
            vel = mink.solve_ik(
                self._conf,
                [self._ee, self._posture],
                1.0,
                self._solver,
                damping=self._damping,
                limits=self._limits,
                constraints=self._constraints or None,
            )
            self._conf.integrate_inplace(vel, 1.0)
        else:
            err = float(
                np.linalg.norm(
                    self._conf.get_transform_frame_to_world(
                        self._ee.frame_name, "site"
                    ).translation()
                    - p
                )
            )
        return IkResult(
            q=self._conf.q[self._qadr].copy(), error_m=err, iterations=it, converged=err <= tol
        )

    def track(
        self, targets: npt.ArrayLike, q0: npt.ArrayLike, *, tol: float = 2e-3, max_iter: int = 30
    ) -> tuple[np.ndarray, np.ndarray]:
        """Solve a sequence of targets, each warm-started from the previous solution.

        Args:
            targets: (T, 3) [m] world positions.
            q0: (n,) [rad] configuration to start the first solve from.

        Returns:
            ``(q, error)``: (T, n) [rad] configurations and (T,) [m] remaining errors.
        """
        P = np.asarray(targets, dtype=np.float64)
        if P.ndim != 2 or P.shape[1] != 3:
            raise InvalidParameterError(f"targets must be (T, 3) [m], got shape {P.shape}")
        out = np.empty((len(P), len(self._qadr)))
        err = np.empty(len(P))
        q = np.asarray(q0, dtype=np.float64)
        for t, p in enumerate(P):
            res = self.solve(p, q, tol=tol, max_iter=max_iter)
            q = res.q
            out[t] = q
            err[t] = res.error_m
        return out, err
