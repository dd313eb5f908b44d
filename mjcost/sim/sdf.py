"""Signed distance field of a scene's static obstacles (table, floor, ...), precomputed once.

The exact signed distance to the geoms is sampled on a regular grid once: in closed form for
MuJoCo's primitives (box, plane, sphere, capsule, cylinder), through a trimesh triangle mesh
for the others (ellipsoids, MJCF meshes). Queries interpolate the grid trilinearly,
with the gradient of the interpolant, so the planner pays a few array operations per point
instead of a mesh query. Grids are cached on disk by a hash of the geometry and grid, so a scene
is only computed once per machine.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt
import trimesh

from irl.cache import read_arrays, write_arrays
from irl.io import cache_dir as _cache_root
from mjcost.errors import InvalidParameterError, ModelError
from mjcost.sim import _kernels

__all__ = ["GridSDF", "geom_mesh", "static_geom_ids", "build_static_sdf", "default_cache_dir"]

# Planes are infinite in MJCF; as meshes they become slabs this thick and this wide [m].
_PLANE_THICKNESS = 0.2
_PLANE_HALF_WIDTH = 10.0
# No obstacle boxes: the compiled query then interpolates every point.
_NO_BOXES = np.zeros((0, 3))


def default_cache_dir() -> Path:
    """Directory of the SDF cache: :func:`irl.io.cache_dir` ``("sdf")``."""
    return _cache_root("sdf")


@dataclasses.dataclass(frozen=True, eq=False)
class GridSDF:
    """A signed distance field sampled on a regular grid (negative inside obstacles).

    Attributes:
        origin: (3,) [m] world position of grid sample (0, 0, 0).
        spacing: [m] distance between samples.
        values: (nx, ny, nz) [m] signed distance at the samples.
        boxes: (k, 2, 3) [m] lower/upper corners of each obstacle's bounding box, used by
            ``query(..., max_distance=...)`` to skip points far from every obstacle.
    """

    origin: np.ndarray
    spacing: float
    values: np.ndarray
    boxes: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.values.ndim != 3 or min(self.values.shape) < 2:
            raise InvalidParameterError("GridSDF.values must be a 3-D grid of at least 2^3 samples")
        if not self.spacing > 0:
            raise InvalidParameterError(f"GridSDF.spacing must be > 0, got {self.spacing}")

    @property
    def upper(self) -> np.ndarray:
        """(3,) [m] world position of the last sample."""
        return self.origin + self.spacing * (np.asarray(self.values.shape) - 1)

    def query(
        self, points: npt.ArrayLike, *, max_distance: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance and its gradient at world points.

        Points outside the grid are clamped onto its boundary for the value and get the
        boundary's gradient: keep the grid larger than the workspace.

        Args:
            points: (..., 3) [m] world points.
            max_distance: [m] when given (and the obstacle boxes are known), points farther
                than this from every obstacle's bounding box are not interpolated: they get
                ``max_distance`` and a zero gradient (a cost with a smaller support ignores
                them anyway).

        Returns:
            ``(d, grad)``: (...,) [m] distances and (..., 3) their gradient.
        """
        p = np.asarray(points, dtype=np.float64)
        shape = p.shape[:-1]
        p = p.reshape(-1, 3)
        if _kernels.AVAILABLE:  # the same arithmetic in one compiled pass
            lo, hi, far = _NO_BOXES, _NO_BOXES, 0.0
            if max_distance is not None and self.boxes is not None:
                lo = self.boxes[:, 0] - max_distance
                hi = self.boxes[:, 1] + max_distance
                far = float(max_distance)
            d, g = _kernels.sdf_query(
                self._flat, self._shape, self.origin, float(self.spacing), p, lo, hi, far
            )
            return d.reshape(shape), g.reshape(*shape, 3)
        d, g = self._query_numpy(p, max_distance)
        return d.reshape(shape), g.reshape(*shape, 3)

    def _query_numpy(
        self, p: np.ndarray, max_distance: float | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The numpy reference of :meth:`query` on (N, 3) points: (N,) and (N, 3)."""
        if max_distance is not None and self.boxes is not None:
            lo = self.boxes[:, 0] - max_distance  # (k, 3)
            hi = self.boxes[:, 1] + max_distance
            inside = (p[:, None, :] >= lo) & (p[:, None, :] <= hi)  # (N, k, 3)
            near = np.any(np.all(inside, axis=2), axis=1)  # (N,)
            d = np.full(len(p), float(max_distance))
            g = np.zeros((len(p), 3))
            if near.any():
                d[near], g[near] = self._interpolate(p[near])
            return d, g
        return self._interpolate(p)

    def _interpolate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Trilinear value and gradient at (N, 3) points."""
        n = self._shape
        u = (p - self.origin) * (1.0 / self.spacing)  # (N, 3) grid coordinates
        np.clip(u, 0.0, n - 1 - 1e-9, out=u)
        i = u.astype(np.int64)  # floor, since u >= 0
        f = u - i  # (N, 3) in [0, 1)
        flat = (i[:, 0] * self._stride[0] + i[:, 1] * self._stride[1] + i[:, 2])[:, None]
        c = self._flat[flat + self._corners]  # (N, 8): corners (x, y, z) in binary order
        c = c.reshape(-1, 2, 2, 2)
        fx, fy, fz = f[:, 0, None], f[:, 1, None], f[:, 2, None]
        # Interpolate along z, then y, then x; differentiate each stage for the gradient.
        cz = c[..., 0] + (c[..., 1] - c[..., 0]) * fz[:, :, None]  # (N, 2, 2)
        dz = c[..., 1] - c[..., 0]
        cy = cz[:, :, 0] + (cz[:, :, 1] - cz[:, :, 0]) * fy  # (N, 2)
        dy = cz[:, :, 1] - cz[:, :, 0]
        dzy = dz[:, :, 0] + (dz[:, :, 1] - dz[:, :, 0]) * fy
        fx1 = fx[:, 0]
        d = cy[:, 0] + (cy[:, 1] - cy[:, 0]) * fx1
        grad = np.empty((len(p), 3))
        grad[:, 0] = cy[:, 1] - cy[:, 0]
        grad[:, 1] = dy[:, 0] + (dy[:, 1] - dy[:, 0]) * fx1
        grad[:, 2] = dzy[:, 0] + (dzy[:, 1] - dzy[:, 0]) * fx1
        grad *= 1.0 / self.spacing
        return d, grad

    @functools.cached_property
    def _shape(self) -> np.ndarray:
        return np.asarray(self.values.shape)

    @functools.cached_property
    def _flat(self) -> np.ndarray:
        return np.ascontiguousarray(self.values, dtype=np.float64).ravel()

    @functools.cached_property
    def _stride(self) -> tuple[int, int]:
        nx, ny, nz = self.values.shape
        return ny * nz, nz

    @functools.cached_property
    def _corners(self) -> np.ndarray:
        sx, sy = self._stride
        return np.array([a * sx + b * sy + e for a in (0, 1) for b in (0, 1) for e in (0, 1)])


def static_geom_ids(model: mujoco.MjModel, *, exclude_bodies: Iterable[int] = ()) -> list[int]:
    """Collision geoms of bodies welded to the world (the static obstacles), minus exclusions."""
    out = []
    excluded = set(int(b) for b in exclude_bodies)
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b in excluded or model.body_weldid[b] != 0 or model.body_mocapid[b] >= 0:
            continue
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        out.append(g)
    return out


def geom_mesh(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> trimesh.Trimesh:
    """A world-frame triangle mesh of one geom (after ``mj_kinematics`` filled ``data``)."""
    kind = mujoco.mjtGeom(int(model.geom_type[geom]))
    size = model.geom_size[geom]
    G = mujoco.mjtGeom
    if kind == G.mjGEOM_BOX:
        mesh = trimesh.creation.box(extents=2 * size)
    elif kind == G.mjGEOM_PLANE:
        half = [size[0] or _PLANE_HALF_WIDTH, size[1] or _PLANE_HALF_WIDTH]
        mesh = trimesh.creation.box(extents=[2 * half[0], 2 * half[1], _PLANE_THICKNESS])
        mesh.apply_translation([0, 0, -_PLANE_THICKNESS / 2])  # the plane's top face at z = 0
    elif kind == G.mjGEOM_SPHERE:
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=size[0])
    elif kind == G.mjGEOM_CAPSULE:
        mesh = trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[24, 12])
    elif kind == G.mjGEOM_CYLINDER:
        mesh = trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=32)
    elif kind == G.mjGEOM_ELLIPSOID:
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        mesh.apply_scale(size)
    elif kind == G.mjGEOM_MESH:
        mid = int(model.geom_dataid[geom])
        v0, nv = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        f0, nf = model.mesh_faceadr[mid], model.mesh_facenum[mid]
        mesh = trimesh.Trimesh(
            vertices=model.mesh_vert[v0 : v0 + nv].copy(),
            faces=model.mesh_face[f0 : f0 + nf].copy(),
            process=True,
        )
    else:
        raise ModelError(f"geom {geom} has type {kind.name}, which the static SDF cannot mesh")
    T = np.eye(4)
    T[:3, :3] = data.geom_xmat[geom].reshape(3, 3)
    T[:3, 3] = data.geom_xpos[geom]
    mesh.apply_transform(T)
    return mesh


def build_static_sdf(
    model: mujoco.MjModel,
    geoms: Sequence[int],
    lower: npt.ArrayLike,
    upper: npt.ArrayLike,
    *,
    spacing: float = 0.03,
    qpos: npt.ArrayLike | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
) -> GridSDF:
    """Sample the exact signed distance to ``geoms`` on a grid over the box [lower, upper].

    Args:
        model: The compiled scene.
        geoms: Static geom ids (see :func:`static_geom_ids`).
        lower: (3,) [m] lower world corner of the grid.
        upper: (3,) [m] upper world corner.
        spacing: [m] grid spacing.
        qpos: Configuration for the geom poses (static geoms do not depend on it).
        cache_dir: Where computed grids are stored (default :func:`default_cache_dir`);
            ``False``-y strings disable the cache.
    """
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if lo.shape != (3,) or hi.shape != (3,) or np.any(hi <= lo):
        raise InvalidParameterError(f"SDF bounds must be (3,) with upper > lower, got {lo}, {hi}")
    if not spacing > 0:
        raise InvalidParameterError(f"spacing must be > 0 [m], got {spacing}")
    data = mujoco.MjData(model)
    if qpos is not None:
        data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    if len(geoms) == 0:
        raise InvalidParameterError("no static geoms given: nothing to build an SDF of")
    meshes = [geom_mesh(model, data, int(g)) for g in geoms]
    mesh: trimesh.Trimesh = trimesh.util.concatenate(meshes)  # type: ignore[assignment]  # concatenate of meshes is a mesh
    n = np.ceil((hi - lo) / spacing).astype(int) + 1
    key = hashlib.sha256()
    key.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    key.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    key.update(np.array([*lo, spacing, *n, 4], dtype=np.float64).tobytes())  # 4: checksummed
    cache = None
    if cache_dir is None or cache_dir:
        cache = Path(cache_dir) if cache_dir else default_cache_dir()
        path = cache / f"{key.hexdigest()[:32]}.npz"
        z = read_arrays(path, ("origin", "spacing", "values", "boxes"), bind=key.hexdigest())
        if (
            z is not None
            and z["values"].shape == tuple(n)
            and np.all(np.isfinite(z["values"]))
            and np.allclose(z["origin"], lo)
        ):
            return GridSDF(
                origin=z["origin"],
                spacing=float(z["spacing"]),
                values=z["values"],
                boxes=z["boxes"],
            )
    axes = [lo[i] + spacing * np.arange(n[i]) for i in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    values = _signed_distance(model, data, geoms, meshes, pts).reshape(tuple(n))
    boxes = np.array([m.bounds for m in meshes])  # (k, 2, 3)
    sdf = GridSDF(origin=lo, spacing=float(spacing), values=values, boxes=boxes)
    if cache is not None:  # checksummed; an unwritable cache is skipped with a warning
        write_arrays(
            path,
            {"origin": lo, "spacing": np.float64(spacing), "values": values, "boxes": boxes},
            bind=key.hexdigest(),
        )
    return sdf


def _excess_distance(e: np.ndarray) -> np.ndarray:
    """(N,) signed distance from (N, k) per-axis excesses over a box's half sizes (exact for
    boxes in k dimensions; negative inside)."""
    return np.linalg.norm(np.maximum(e, 0.0), axis=1) + np.minimum(e.max(axis=1), 0.0)


def _box_distance(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Signed distance to an axis-aligned box (exact; negative inside)."""
    c, h = (lo + hi) / 2, (hi - lo) / 2
    return _excess_distance(np.abs(points - c) - h)


def _primitive_distance(
    model: mujoco.MjModel, data: mujoco.MjData, geom: int, points: np.ndarray
) -> np.ndarray | None:
    """(N,) [m] exact signed distance (negative inside) of world ``points`` (N, 3) to a
    primitive geom, the same solid :func:`geom_mesh` meshes (a plane is its slab); None for
    the kinds that only have a mesh (ellipsoid, mesh)."""
    G = mujoco.mjtGeom
    kind = mujoco.mjtGeom(int(model.geom_type[geom]))
    size = model.geom_size[geom]
    R = data.geom_xmat[geom].reshape(3, 3)
    p = (points - data.geom_xpos[geom]) @ R  # (N, 3) in the geom's frame
    if kind == G.mjGEOM_BOX:
        return _excess_distance(np.abs(p) - size)
    if kind == G.mjGEOM_PLANE:
        half = np.array(
            [size[0] or _PLANE_HALF_WIDTH, size[1] or _PLANE_HALF_WIDTH, _PLANE_THICKNESS / 2]
        )
        return _excess_distance(np.abs(p + [0.0, 0.0, _PLANE_THICKNESS / 2]) - half)  # top z = 0
    if kind == G.mjGEOM_SPHERE:
        return np.linalg.norm(p, axis=1) - size[0]
    if kind == G.mjGEOM_CAPSULE:
        axis = np.clip(p[:, 2], -size[1], size[1])
        return np.linalg.norm(p - np.outer(axis, [0.0, 0.0, 1.0]), axis=1) - size[0]
    if kind == G.mjGEOM_CYLINDER:
        radial = np.hypot(p[:, 0], p[:, 1]) - size[0]
        return _excess_distance(np.stack([radial, np.abs(p[:, 2]) - size[1]], axis=1))
    return None


def _signed_distance(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    geoms: Sequence[int],
    meshes: Sequence[trimesh.Trimesh],
    points: np.ndarray,
    *,
    band: float = 0.2,
    chunk: int = 20000,
) -> np.ndarray:
    """Signed distance (negative inside) to a union of geoms (``meshes``: theirs).

    Primitives in closed form (:func:`_primitive_distance`). Other geoms through their mesh
    (trimesh), exactly within ``band`` of its bounding box; beyond it the distance to the box, a
    lower bound far outside every cost's support anyway.
    """
    d = np.full(len(points), np.inf)
    for g, m in zip(geoms, meshes, strict=True):
        exact = _primitive_distance(model, data, int(g), points)
        if exact is None:
            lo, hi = m.bounds
            exact = _box_distance(points, lo, hi)
            near = np.flatnonzero(exact < band)
            for k in range(0, len(near), chunk):
                idx = near[k : k + chunk]
                # trimesh's convention is positive inside; flip it.
                exact[idx] = -trimesh.proximity.signed_distance(m, points[idx])
        d = np.minimum(d, exact)
    return d
