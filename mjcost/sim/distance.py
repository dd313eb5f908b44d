"""The arm's body points and their kinematics: positions and Jacobians for batches of q.

CHOMP (Ratliff et al. 2009, Sec. III) represents the robot by a set of body points u, each a
sphere of radius r_u, and needs for every waypoint q_t and point u its workspace position x_u(q)
and its Jacobian J_u = dx_u/dq; the signed distances to the costmaps and their gradients
``n^T J_u`` are the pure functions of :mod:`mjcost.sim.signed_distance`.

:class:`ArmPoints` derives the body points from the arm's collision geoms (capsules exactly:
a row of spheres along the axis; other shapes covered conservatively by a row of bounding
spheres), for the built-in arm and for user arms (mesh geoms included) alike. :class:`ArmDistance`
evaluates them for a batch of configurations q (T, n) with MuJoCo forward kinematics
(``mj_kinematics``, one call per waypoint, on its own ``MjData``) and either MuJoCo body Jacobians
(``mj_jacBody`` per body, shifted to each point by a cross product) or the equivalent
hinge/slide columns built from MuJoCo's joint axes and anchors (faster; the default), and hands
them to :func:`~mjcost.sim.signed_distance.sphere_distance` and
:func:`~mjcost.sim.signed_distance.cylinder_distance`.
"""

from __future__ import annotations

import dataclasses
from typing import Literal

import mujoco
import numpy as np
import numpy.typing as npt

from mjcost.errors import InvalidParameterError
from mjcost.sim import _kernels
from mjcost.sim.compiled_scene import Scene

# Explicit re-exports (``X as X``, outside ``__all__``): the distance functions lived here before
# and are documented once, in their own module.
# ruff: noqa: PLC0414
from mjcost.sim.signed_distance import PointDistances as PointDistances
from mjcost.sim.signed_distance import cylinder_distance as cylinder_distance
from mjcost.sim.signed_distance import sphere_distance as sphere_distance
from mjcost.sim.signed_distance import sphere_signed_distance as sphere_signed_distance
from mjcost.sim.signed_distance import spheres_signed_distance as spheres_signed_distance
from mjcost.sim.skeleton import SpineCylinder

__all__ = [
    "POINT_SPACING",
    "ArmDistance",
    "ArmPoints",
    "PointFrames",
    "PointKinematics",
]

#: [m] spacing of the sample points along the arm's links.
POINT_SPACING = 0.05

_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
_SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)


@dataclasses.dataclass(frozen=True, eq=False)
class ArmPoints:
    """Body points of an arm: spheres fixed to its bodies.

    Attributes:
        body_ids: (P,) int body each point is attached to.
        local_pos: (P, 3) [m] point positions in their body's frame.
        radii: (P,) [m] sphere radius of each point.
        geom_ids: (P,) int collision geom the point was derived from (-1 if given by hand).
    """

    body_ids: np.ndarray
    local_pos: np.ndarray
    radii: np.ndarray
    geom_ids: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.body_ids)
        if (
            self.local_pos.shape != (n, 3)
            or self.radii.shape != (n,)
            or self.geom_ids.shape != (n,)
        ):
            raise InvalidParameterError(
                f"ArmPoints arrays disagree: body_ids ({n},), local_pos {self.local_pos.shape}, "
                f"radii {self.radii.shape}, geom_ids {self.geom_ids.shape}"
            )
        if n == 0:
            raise InvalidParameterError("ArmPoints needs at least one point")

    def __len__(self) -> int:
        return len(self.body_ids)

    @classmethod
    def from_scene(
        cls, scene: Scene, *, spacing: float = POINT_SPACING, include_static: bool = False
    ) -> ArmPoints:
        """Points along the collision geoms of the scene's arm bodies.

        Args:
            scene: The scene (its arm bodies and model).
            spacing: Largest distance between neighbouring points on a geom [m]; it is also
                capped by the geom's radius so the spheres overlap.
            include_static: Keep bodies welded to the world (the arm base), whose points no
                joint moves.

        Raises:
            InvalidParameterError: The arm has no collision geom on a movable body.
        """
        if not spacing > 0:
            raise InvalidParameterError(f"spacing must be > 0 [m], got {spacing}")
        m = scene.model
        bodies, local, radii, geoms = [], [], [], []
        for b in scene.arm_body_ids:
            if not include_static and m.body_weldid[b] == 0:
                continue
            for g in range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]):
                if not (m.geom_contype[g] or m.geom_conaffinity[g]):
                    continue  # visual-only geom
                centers, r = _geom_points(m, g, spacing)
                rot = m.geom_quat[g]
                mat = np.empty(9)
                mujoco.mju_quat2Mat(mat, rot)
                pts = centers @ mat.reshape(3, 3).T + m.geom_pos[g]
                bodies += [b] * len(pts)
                local.append(pts)
                radii += [r] * len(pts)
                geoms += [g] * len(pts)
        if not bodies:
            raise InvalidParameterError(
                f"the arm in {scene.arm.path} has no collision geom (contype or conaffinity != 0) "
                "on a body a joint moves; cannot derive body points"
            )
        return cls(
            body_ids=np.array(bodies, dtype=int),
            local_pos=np.concatenate(local),
            radii=np.array(radii, dtype=float),
            geom_ids=np.array(geoms, dtype=int),
        )


def _geom_points(m: mujoco.MjModel, g: int, spacing: float) -> tuple[np.ndarray, float]:
    """Sphere centres (k, 3) in the geom frame and their common radius covering geom ``g``.

    Spheres and capsules are represented exactly (a capsule is the union of the spheres swept
    along its axis; the centres are spaced at most ``min(spacing, radius)`` apart). Every other
    shape is covered conservatively: a row of k centres along its longest side (cylinder axis or
    the longest side of its bounding box) at most 2e apart and e from the ends, each sphere of
    radius hypot(cross-section radius, e), so no point of the solid lies outside the spheres.
    """
    kind = int(m.geom_type[g])
    size = m.geom_size[g]
    if kind == int(mujoco.mjtGeom.mjGEOM_SPHERE):
        return np.zeros((1, 3)), float(size[0])
    center = np.zeros(3)
    if kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
        radius, axis, half = float(size[0]), 2, float(size[1])
        step = min(spacing, radius)
    else:
        if kind == int(mujoco.mjtGeom.mjGEOM_CYLINDER) and size[1] >= size[0]:
            axis, long_side, cross = 2, float(size[1]), float(size[0])
        else:  # boxes, ellipsoids, meshes, flat cylinders: the geom-frame bounding box
            center, ext = m.geom_aabb[g, :3].copy(), m.geom_aabb[g, 3:].copy()
            axis = int(np.argmax(ext))
            long_side, cross = float(ext[axis]), float(np.hypot(*np.delete(ext, axis)))
        end_gap = min(0.5 * spacing, long_side)
        radius, half, step = float(np.hypot(cross, end_gap)), long_side - end_gap, 2.0 * end_gap
    k = int(np.ceil(2.0 * half / step - 1e-9)) + 1 if half > 1e-12 else 1
    pts = np.zeros((k, 3))
    pts[:, axis] = np.linspace(-half, half, k) if k > 1 else 0.0
    return pts + center, radius


@dataclasses.dataclass(frozen=True, eq=False)
class PointKinematics:
    """Body points over a batch of configurations.

    Attributes:
        positions: (T, P, 3) [m] world positions x_u(q_t).
        jacobians: (T, P, 3, n) [m/rad] dx_u/dq w.r.t. the arm joints (scene order).
    """

    positions: np.ndarray
    jacobians: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class PointFrames:
    """Body points with the joint frames that move them, without explicit Jacobians.

    For hinge joints the Jacobian column of point p and joint k is ``axis_k × (x_p − anchor_k)``
    (zero unless k moves p), so ``J^T v`` for workspace vectors v needs only these frames:
    ``(J^T v)_k = axis_k · Σ_p mask_pk (x_p − anchor_k) × v_p``, O(P + n) per waypoint instead
    of forming (P, 3, n) Jacobians (see :meth:`ArmDistance.apply_jacobian_transpose`).

    Attributes:
        positions: (T, P, 3) [m] world positions of the points.
        anchors: (T, n, 3) [m] world positions of the arm joints' anchors.
        axes: (T, n, 3) unit world axes of the arm joints.
    """

    positions: np.ndarray
    anchors: np.ndarray
    axes: np.ndarray


class ArmDistance:
    """Batch forward kinematics of arm body points and their distances to the costmaps.

    Runs on its own ``MjData`` (the scene's state is never touched), sharing the scene's model.

    Args:
        scene: The scene.
        points: Body points (default :meth:`ArmPoints.from_scene` with ``spacing``).
        spacing: Point spacing [m] for the default points.
        method: ``"axes"`` builds each Jacobian column from MuJoCo's joint axis and anchor
            (hinge: axis x (x - anchor); slide: axis), ``"mujoco"`` calls ``mj_jacBody`` for
            every point-carrying body and shifts it to the points; they agree to rounding.
    """

    def __init__(
        self,
        scene: Scene,
        points: ArmPoints | None = None,
        *,
        spacing: float = POINT_SPACING,
        method: Literal["axes", "mujoco"] = "axes",
    ) -> None:
        if method not in ("axes", "mujoco"):
            raise InvalidParameterError(f"method must be 'axes' or 'mujoco', got {method!r}")
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        self.points = ArmPoints.from_scene(scene, spacing=spacing) if points is None else points
        self.method = method
        m = self.model
        self._qadr = scene.arm_qpos_adr
        self._dadr = scene.arm_dof_adr
        self._jnt = scene.arm_joint_ids
        self._bodies, self._pt_body = np.unique(self.points.body_ids, return_inverse=True)
        self._is_hinge = m.jnt_type[self._jnt] == _HINGE
        if not np.all(self._is_hinge | (m.jnt_type[self._jnt] == _SLIDE)):
            raise InvalidParameterError("ArmDistance supports hinge and slide arm joints only")
        # mask[p, k]: joint k moves point p (its body is the point's body or an ancestor)
        jbody = m.jnt_bodyid[self._jnt]
        self._jbody, self._jpos, self._jaxis = jbody, m.jnt_pos[self._jnt], m.jnt_axis[self._jnt]
        self._mask = np.array(
            [[_ancestor_or_self(m, jb, b) for jb in jbody] for b in self.points.body_ids],
            dtype=float,
        )  # (P, n)
        qadr = np.asarray(self._qadr)
        contiguous = np.array_equal(qadr, np.arange(qadr[0], qadr[0] + len(qadr)))
        self._qslice = slice(int(qadr[0]), int(qadr[0]) + len(qadr)) if contiguous else qadr
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))
        # frames(): copy only the contiguous block of bodies that carry points or joints
        used = np.union1d(self.points.body_ids, jbody)
        self._frame_slice = (int(used.min()), int(used.max()) + 1)
        self._frame_bodies = np.arange(*self._frame_slice)
        self._frame_point_body = self.points.body_ids - self._frame_slice[0]
        self._frame_joint_body = jbody - self._frame_slice[0]

    @property
    def n_points(self) -> int:
        """Number of body points P."""
        return len(self.points)

    def _check_q(self, q: npt.ArrayLike) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        q = q[None] if q.ndim == 1 else q
        n = self.scene.n_arm
        if q.ndim != 2 or q.shape[1] != n or not np.all(np.isfinite(q)):
            raise InvalidParameterError(f"q must be a finite (T, {n}) array, got shape {q.shape}")
        return q

    def kinematics(self, q: npt.ArrayLike) -> PointKinematics:
        """Positions and Jacobians of the body points for configurations q.

        Args:
            q: (T, n) or (n,) arm joint positions.

        Returns:
            positions (T, P, 3) and Jacobians (T, P, 3, n) w.r.t. the arm joints.
        """
        q = self._check_q(q)
        m, d = self.model, self.data
        n_t = q.shape[0]
        # Whole-array copies per waypoint (one memcpy each) are cheaper than fancy indexing.
        xpos = np.empty((n_t, m.nbody, 3))
        xmat = np.empty((n_t, m.nbody, 9))
        qslice = self._qslice
        # Views into MjData are created once; the loop body is a memcpy per array.
        qpos_v, xpos_v, xmat_v = d.qpos, d.xpos, d.xmat
        kinematics = mujoco.mj_kinematics
        if self.method == "axes":
            for t in range(n_t):
                qpos_v[qslice] = q[t]
                kinematics(m, d)
                xpos[t] = xpos_v
                xmat[t] = xmat_v
        else:
            bodies, dadr, n = self._bodies, self._dadr, self.scene.n_arm
            jp = np.empty((n_t, len(bodies), 3, n))
            jr = np.empty((n_t, len(bodies), 3, n))
            jacp, jacr = self._jacp, self._jacr
            for t in range(n_t):
                qpos_v[qslice] = q[t]
                kinematics(m, d)
                mujoco.mj_comPos(m, d)  # Jacobians read cdof and subtree_com
                xpos[t] = xpos_v
                xmat[t] = xmat_v
                for i, b in enumerate(bodies):
                    mujoco.mj_jacBody(m, d, jacp, jacr, b)
                    jp[t, i] = jacp[:, dadr]
                    jr[t, i] = jacr[:, dadr]
        pb = self.points.body_ids
        rot = xmat[:, pb].reshape(n_t, -1, 3, 3)  # (T, P, 3, 3)
        pos = xpos[:, pb] + np.einsum("tpij,pj->tpi", rot, self.points.local_pos)
        if self.method == "axes":
            # joint anchors and axes exactly as mj_kinematics computes xanchor and xaxis
            jrot = xmat[:, self._jbody].reshape(n_t, -1, 3, 3)  # (T, n, 3, 3)
            anchor = xpos[:, self._jbody] + np.einsum("tkij,kj->tki", jrot, self._jpos)
            axis = np.einsum("tkij,kj->tki", jrot, self._jaxis)
            jac = _axis_columns(pos, anchor, axis, self._is_hinge)
            jac *= self._mask[None, :, None, :]
        else:
            r = pos - xpos[:, pb]  # (T, P, 3) from the body origin to the point
            jac = jp[:, self._pt_body] + _cross_cols(jr[:, self._pt_body], r)
        return PointKinematics(positions=pos, jacobians=jac)

    def frames(self, q: npt.ArrayLike) -> PointFrames:
        """Point positions and joint frames for configurations q (no Jacobians; fast).

        Args:
            q: (T, n) or (n,) arm joint positions.
        """
        q = self._check_q(q)
        m, d = self.model, self.data
        n_t = q.shape[0]
        bodies = self._frame_bodies
        xpos = np.empty((n_t, len(bodies), 3))
        xmat = np.empty((n_t, len(bodies), 9))
        qslice = self._qslice
        qpos_v, xpos_v, xmat_v = d.qpos, d.xpos, d.xmat
        kinematics = mujoco.mj_kinematics
        lo, hi = self._frame_slice
        xpos_v, xmat_v = xpos_v[lo:hi], xmat_v[lo:hi]  # views into MjData, made once
        for t in range(n_t):
            qpos_v[qslice] = q[t]
            kinematics(m, d)
            xpos[t] = xpos_v
            xmat[t] = xmat_v
        if _kernels.AVAILABLE:  # the same arithmetic in one compiled pass
            pos, anchor, axis = _kernels.point_frames(
                xpos,
                xmat,
                self._frame_point_body,
                self.points.local_pos,
                self._frame_joint_body,
                self._jpos,
                self._jaxis,
            )
            return PointFrames(positions=pos, anchors=anchor, axes=axis)
        pb = self._frame_point_body
        rot = xmat[:, pb].reshape(n_t, -1, 3, 3)  # (T, P, 3, 3)
        pos = xpos[:, pb] + np.einsum("tpij,pj->tpi", rot, self.points.local_pos)
        jb = self._frame_joint_body
        jrot = xmat[:, jb].reshape(n_t, -1, 3, 3)  # (T, n, 3, 3)
        anchor = xpos[:, jb] + np.einsum("tkij,kj->tki", jrot, self._jpos)
        axis = np.einsum("tkij,kj->tki", jrot, self._jaxis)
        return PointFrames(positions=pos, anchors=anchor, axes=axis)

    def jacobians(self, frames: PointFrames) -> np.ndarray:
        """(T, P, 3, n) point Jacobians from :meth:`frames` (the ``"axes"`` construction of
        :meth:`kinematics`, without a second kinematics pass)."""
        jac = _axis_columns(frames.positions, frames.anchors, frames.axes, self._is_hinge)
        jac *= self._mask[None, :, None, :]
        return jac

    def apply_jacobian_transpose(self, frames: PointFrames, v: npt.ArrayLike) -> np.ndarray:
        """``sum_p J_tp^T v_tp``: map workspace vectors on the points to joint space.

        Args:
            frames: From :meth:`frames` for the same configurations.
            v: (T, P, 3) workspace vectors (e.g. cost gradients w.r.t. point positions).

        Returns:
            (T, n) joint-space vectors, equal to ``einsum("tpi,tpin->tn", v, J)`` with the
            Jacobians of :meth:`kinematics`.
        """
        v = np.asarray(v, dtype=float)
        x = frames.positions
        if _kernels.AVAILABLE:  # the same sums in one compiled pass
            return _kernels.jacobian_transpose(
                x, np.ascontiguousarray(v), self._mask, frames.anchors, frames.axes, self._is_hinge
            )
        torque = _cross(x, v)  # (T, P, 3) x_p × v_p
        # (T, 3, P) @ (P, n): per-joint sums over the points each joint moves
        s1 = np.swapaxes(torque, 1, 2) @ self._mask  # (T, 3, n)
        s2 = np.swapaxes(v, 1, 2) @ self._mask  # (T, 3, n)
        a = np.swapaxes(frames.axes, 1, 2)  # (T, 3, n)
        o = np.swapaxes(frames.anchors, 1, 2)
        # hinge: a_k · (S1 - o_k × S2);  slide: a_k · S2
        hinge = np.sum(a * (s1 - _cross(o, s2, axis=1)), axis=1)
        if self._is_hinge.all():
            return hinge
        slide = np.sum(a * s2, axis=1)
        return np.where(self._is_hinge[None, :], hinge, slide)

    def to_sphere(
        self,
        q: npt.ArrayLike,
        centers: npt.ArrayLike,
        radius: float | npt.ArrayLike | None = None,
    ) -> PointDistances:
        """Signed distances of the body points to the costmap sphere, with gradients.

        Args:
            q: (T, n) arm configurations.
            centers: (T, 3) [m] sphere centres (the human's hand h(t), e.g.
                ``HumanTrajectory.hand``).
            radius: Sphere radius [m], scalar or (T,); default the scene's active radius.
        """
        kin = self.kinematics(q)
        radius = self.scene.active_radius if radius is None else radius
        return sphere_distance(
            kin.positions, kin.jacobians, self.points.radii, np.asarray(centers), radius
        )

    def to_cylinder(self, q: npt.ArrayLike, cylinder: SpineCylinder) -> PointDistances:
        """Signed distances of the body points to the cylinder baseline (one per waypoint)."""
        kin = self.kinematics(q)
        return cylinder_distance(kin.positions, kin.jacobians, self.points.radii, cylinder)


def _axis_columns(
    pos: np.ndarray, anchor: np.ndarray, axis: np.ndarray, is_hinge: np.ndarray
) -> np.ndarray:
    """Jacobian columns (T, P, 3, n): hinge axis x (x - anchor), slide axis (MuJoCo's mj_jac)."""
    lx = pos[:, :, None, 0] - anchor[:, None, :, 0]  # (T, P, n) lever components
    ly = pos[:, :, None, 1] - anchor[:, None, :, 1]
    lz = pos[:, :, None, 2] - anchor[:, None, :, 2]
    ax, ay, az = (axis[:, None, :, i] for i in range(3))  # (T, 1, n)
    jac = np.empty(pos.shape[:2] + (3, anchor.shape[1]))
    jac[:, :, 0] = ay * lz - az * ly
    jac[:, :, 1] = az * lx - ax * lz
    jac[:, :, 2] = ax * ly - ay * lx
    if not is_hinge.all():
        slide = ~is_hinge
        jac[:, :, :, slide] = np.swapaxes(axis[:, None, slide, :], -1, -2)
    return jac


def _cross(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    """Cross product along ``axis`` by components (np.cross is slower on small batches)."""
    ax, ay, az = (np.take(a, i, axis=axis) for i in range(3))
    bx, by, bz = (np.take(b, i, axis=axis) for i in range(3))
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=axis)


def _cross_cols(w: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(T, P, 3, n) columns w[..., :, k] x r for angular Jacobians w (T, P, 3, n), r (T, P, 3)."""
    rx, ry, rz = (r[:, :, i, None] for i in range(3))
    out = np.empty_like(w)
    out[:, :, 0] = w[:, :, 1] * rz - w[:, :, 2] * ry
    out[:, :, 1] = w[:, :, 2] * rx - w[:, :, 0] * rz
    out[:, :, 2] = w[:, :, 0] * ry - w[:, :, 1] * rx
    return out


def _ancestor_or_self(model: mujoco.MjModel, ancestor: int, body: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return ancestor == 0
