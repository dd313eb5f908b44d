"""Take a costmap out of mjcost: meshes, a MuJoCo scene with keyframes, sphere lists.

Three formats, one per consumer:

* :func:`export_mesh`: the costmap geometry as a triangle mesh (trimesh; ``.glb``/``.gltf``,
  ``.stl``, ``.obj``, ``.ply``) at one recording frame, or one mesh per frame (a glTF scene with
  one node per frame, or a folder of files);
* :func:`export_mjcf`: the whole scene (arm, person, spheres) as MJCF written by
  :class:`mujoco.MjSpec`, with one keyframe per recording frame (mocap positions of the person
  and the spheres, the arm configuration of a plan), so ``python -m mujoco.viewer --mjcf F``
  opens it and the keyframes scrub through time;
* :func:`export_spheres`: per frame, the centre and radius of every costmap sphere in the robot's
  base frame (:data:`SPHERES_SCHEMA`), for planners that take collision spheres or world
  objects (cuRobo, MoveIt).

Everything starts from :func:`costmap_frames`, which samples a built
:class:`mjcost.plan.scenario.World` at the recording's frames. Frames outside the interval where h's
joints are tracked hold the nearest valid sample (as the planner does). Meshes and sphere lists
are in the robot's base frame (origin at the base, x forward, z up, metres); the MJCF is in the
scene's world frame. Every file is written atomically.
"""

from __future__ import annotations

import dataclasses
import math
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np
import numpy.typing as npt

from irl.io import atomic_path, atomic_write_json
from mjcost.errors import InvalidParameterError

if TYPE_CHECKING:
    from mjcost.plan.scenario import World

__all__ = [
    "MESH_SUFFIXES",
    "SPHERES_SCHEMA",
    "SPHERES_SCHEMA_ID",
    "CostmapFrames",
    "check_mesh_suffix",
    "closest_frame",
    "costmap_frames",
    "export_mesh",
    "export_mjcf",
    "export_spheres",
    "plan_configurations",
    "spheres_document",
]

#: File suffixes :func:`export_mesh` writes (trimesh picks the format from the suffix).
MESH_SUFFIXES = (".glb", ".gltf", ".stl", ".obj", ".ply")
_SCENE_SUFFIXES = (".glb", ".gltf")  # one file can hold one node per frame
_ICO_SUBDIVISIONS = 4  # 5120 faces per sphere: volume 0.3 % below 4/3 pi r^3

#: The ``$id`` of the spheres.json schema (and its ``"schema"`` field).
SPHERES_SCHEMA_ID = "mjcost.spheres/1"

#: JSON Schema (draft 2020-12) of spheres.json, the file :func:`export_spheres` writes.
SPHERES_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": SPHERES_SCHEMA_ID,
    "title": "mjcost costmap spheres",
    "description": (
        "Human-centred costmap spheres per recording frame, in the robot's base frame "
        "(origin at the arm base, x forward, z up), metres and seconds. A planner can load "
        "each frame's spheres as collision spheres / world objects (cuRobo: "
        "world_model sphere with pose [x, y, z, 1, 0, 0, 0] and radius; MoveIt: a "
        "CollisionObject with a SPHERE primitive of dimensions [radius])."
    ),
    "type": "object",
    "required": ["schema", "frame_id", "units", "base", "fps", "spheres", "frames"],
    "additionalProperties": False,
    "properties": {
        "schema": {"const": SPHERES_SCHEMA_ID},
        "frame_id": {"const": "robot_base"},
        "units": {"const": "m"},
        "recording": {"type": "string"},
        "base": {
            "description": "The base frame in the scene's world frame: position [m], yaw [rad].",
            "type": "object",
            "required": ["position_m", "yaw_rad"],
            "additionalProperties": False,
            "properties": {
                "position_m": {
                    "type": "array",
                    "items": {"type": "number"},
                    "minItems": 3,
                    "maxItems": 3,
                },
                "yaw_rad": {"type": "number"},
            },
        },
        "fps": {"type": "number", "exclusiveMinimum": 0},
        "spheres": {
            "description": "The spheres, in the order of each frame's centres.",
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "required": ["name", "task", "part", "radius_m"],
                "additionalProperties": False,
                "properties": {
                    "name": {"type": "string"},
                    "task": {"type": "string"},
                    "part": {"type": "string", "description": "Kinect joint of the person"},
                    "radius_m": {"type": "number", "exclusiveMinimum": 0},
                },
            },
        },
        "frames": {
            "type": "array",
            "minItems": 1,
            "items": {
                "type": "object",
                "required": ["frame", "time_s", "centers_m"],
                "additionalProperties": False,
                "properties": {
                    "frame": {"type": "integer", "minimum": 0},
                    "time_s": {"type": "number"},
                    "centers_m": {
                        "description": "One [x, y, z] per entry of spheres.",
                        "type": "array",
                        "items": {
                            "type": "array",
                            "items": {"type": "number"},
                            "minItems": 3,
                            "maxItems": 3,
                        },
                    },
                },
            },
        },
    },
}


@dataclasses.dataclass(frozen=True, eq=False)
class CostmapFrames:
    """The active task's costmap spheres sampled at recording frames.

    Attributes:
        frames: (K,) int recording frame indices.
        times: (K,) [s] their times.
        names: (S,) sphere names (``costmap_<task>``, ``costmap_<task>_<part>``).
        tasks: (S,) the task of each sphere.
        parts: (S,) the Kinect joint each sphere is centred on.
        radii: (S,) [m] sphere radii.
        centers_world: (K, S, 3) [m] centres in the scene's world frame.
        base_pos: (3,) [m] robot base in the world.
        base_yaw: [rad] heading of the base's x axis.
        fps: [Hz] the recording's frame rate.
        recording: Where the recording came from ("" if unknown).
    """

    frames: np.ndarray
    times: np.ndarray
    names: tuple[str, ...]
    tasks: tuple[str, ...]
    parts: tuple[str, ...]
    radii: np.ndarray
    centers_world: np.ndarray
    base_pos: np.ndarray
    base_yaw: float
    fps: float
    recording: str = ""

    def __len__(self) -> int:
        return int(self.frames.shape[0])

    @property
    def centers_base(self) -> np.ndarray:
        """(K, S, 3) [m] centres in the robot's base frame."""
        c, s = math.cos(self.base_yaw), math.sin(self.base_yaw)
        world_to_base = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        return (self.centers_world - self.base_pos) @ world_to_base.T


def _frame_indices(n_frames: int, frames: int | Sequence[int] | None) -> np.ndarray:
    if frames is None:
        return np.arange(n_frames)
    idx = np.atleast_1d(np.asarray(frames))
    if idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
        raise InvalidParameterError(f"frames must be integer frame indices, got {frames!r}")
    bad = idx[(idx < 0) | (idx >= n_frames)]
    if bad.size:
        raise InvalidParameterError(
            f"frame {int(bad[0])} is out of range: the recording has frames 0..{n_frames - 1}"
        )
    return idx.astype(int)


def costmap_frames(world: World, frames: int | Sequence[int] | None = None) -> CostmapFrames:
    """Sample the active task's costmap spheres of a built world at recording frames.

    Args:
        world: A built scenario (:meth:`mjcost.plan.scenario.Scenario.build`).
        frames: A frame index, a sequence of them, or None for every frame of the recording.

    Raises:
        InvalidParameterError: A frame index is out of range, or no task is active.
    """
    scene = world.scene
    spheres = scene.active_spheres
    if not spheres:
        raise InvalidParameterError("the scene has no active costmap task to export")
    rec = world.recording
    idx = _frame_indices(rec.n_frames, frames)
    times = np.asarray(rec.times, dtype=float)[idx]
    human = world.replay.sample(times)
    joints = np.array([s.joint for s in spheres])
    return CostmapFrames(
        frames=idx,
        times=times,
        names=tuple(s.name for s in spheres),
        tasks=tuple(s.task for s in spheres),
        parts=tuple(s.part for s in spheres),
        radii=scene.sphere_radii(),
        centers_world=human.joints[:, joints].copy(),
        base_pos=scene.base_pos.copy(),
        base_yaw=scene.base_yaw,
        fps=float(rec.fps),
        recording=str(world.scenario.recording),
    )


def closest_frame(world: World) -> int:
    """The recording frame where r's end effector comes closest to the costmap's surface
    (frame 0 when the replay has no demonstrator)."""
    if world.replay.robot_body is None:
        return 0
    costmap = costmap_frames(world)
    ee = world.replay.robot_hand_path(costmap.times)  # (K, 3) [m]
    gap = np.linalg.norm(costmap.centers_world - ee[:, None], axis=-1) - costmap.radii
    return int(costmap.frames[int(np.argmin(gap.min(axis=1)))])


# --------------------------------------------------------------------------- mesh
def _frame_mesh(costmap: CostmapFrames, k: int):
    """The spheres of frame ``k`` (base frame) as one trimesh (one body per sphere)."""
    import trimesh

    centers = costmap.centers_base[k]
    parts = []
    for c, r in zip(centers, costmap.radii, strict=True):
        sphere = trimesh.creation.icosphere(subdivisions=_ICO_SUBDIVISIONS, radius=float(r))
        sphere.apply_translation(c)
        parts.append(sphere)
    return trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]


def check_mesh_suffix(path: str | Path) -> str:
    """The lower-case suffix of a mesh path; an error listing :data:`MESH_SUFFIXES` if unknown."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise InvalidParameterError(
            f"cannot write a mesh to {path}: unknown suffix {path.suffix!r}; valid choices: "
            + ", ".join(MESH_SUFFIXES)
        )
    return suffix


def export_mesh(
    costmap: CostmapFrames, path: str | Path, *, frame: int = 0, per_frame: bool = False
) -> Path:
    """Write the costmap geometry as a mesh (robot base frame, metres).

    Args:
        costmap: Sampled spheres (:func:`costmap_frames`).
        path: Output file; the suffix picks the format (:data:`MESH_SUFFIXES`).
        frame: Position in ``costmap`` (not the recording frame index) of the one frame to
            write when ``per_frame`` is False.
        per_frame: One mesh per frame: for ``.glb``/``.gltf`` a scene with one node per frame
            (named ``frame_<index>``), otherwise a folder ``path`` without its suffix holding
            ``frame_<index><suffix>`` files.

    Returns:
        The file (or folder) written.

    Raises:
        InvalidParameterError: Unknown suffix or frame.
    """
    import trimesh

    path = Path(path)
    suffix = check_mesh_suffix(path)
    if not per_frame:
        if not 0 <= frame < len(costmap):
            raise InvalidParameterError(
                f"frame {frame} is out of range: {len(costmap)} frame(s) were sampled"
            )
        with atomic_path(path) as tmp:
            _frame_mesh(costmap, frame).export(tmp, file_type=suffix[1:])
        return path
    names = [f"frame_{int(i):05d}" for i in costmap.frames]
    if suffix in _SCENE_SUFFIXES:
        scene = trimesh.Scene()
        for k, name in enumerate(names):
            scene.add_geometry(_frame_mesh(costmap, k), node_name=name, geom_name=name)
        with atomic_path(path) as tmp:
            scene.export(tmp, file_type=suffix[1:])
        return path
    folder = path.with_suffix("")
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        for k, name in enumerate(names):
            _frame_mesh(costmap, k).export(staging / f"{name}{suffix}", file_type=suffix[1:])
        if folder.exists():
            shutil.rmtree(folder)
        staging.rename(folder)
    finally:
        if staging.exists():
            shutil.rmtree(staging)
    return folder


# --------------------------------------------------------------------------- spheres.json
def spheres_document(costmap: CostmapFrames) -> dict[str, Any]:
    """The spheres.json document (:data:`SPHERES_SCHEMA`) of sampled spheres."""
    centers = costmap.centers_base
    if not np.all(np.isfinite(centers)):
        raise InvalidParameterError("the costmap centres are not finite; nothing was written")
    return {
        "schema": SPHERES_SCHEMA_ID,
        "frame_id": "robot_base",
        "units": "m",
        "recording": costmap.recording,
        "base": {"position_m": costmap.base_pos.tolist(), "yaw_rad": float(costmap.base_yaw)},
        "fps": costmap.fps,
        "spheres": [
            {"name": n, "task": t, "part": p, "radius_m": float(r)}
            for n, t, p, r in zip(
                costmap.names, costmap.tasks, costmap.parts, costmap.radii, strict=True
            )
        ],
        "frames": [
            {"frame": int(f), "time_s": float(t), "centers_m": np.round(c, 6).tolist()}
            for f, t, c in zip(costmap.frames, costmap.times, centers, strict=True)
        ],
    }


def export_spheres(costmap: CostmapFrames, path: str | Path) -> Path:
    """Write spheres.json (:data:`SPHERES_SCHEMA`) atomically."""
    return atomic_write_json(path, spheres_document(costmap))


# --------------------------------------------------------------------------- MJCF
def plan_configurations(
    plan_times: npt.ArrayLike, plan_q: npt.ArrayLike, times: npt.ArrayLike
) -> np.ndarray:
    """(K, d) [rad] a planned trajectory (n, d) on ``plan_times`` (n,) at ``times`` (K,),
    linearly interpolated and held at the plan's first/last waypoint outside it."""
    t = np.asarray(plan_times, dtype=float)
    q = np.asarray(plan_q, dtype=float)
    query = np.asarray(times, dtype=float)
    return np.stack([np.interp(query, t, q[:, j]) for j in range(q.shape[1])], axis=1)


def export_mjcf(
    world: World,
    costmap: CostmapFrames,
    path: str | Path,
    *,
    arm_q: npt.ArrayLike | None = None,
) -> Path:
    """Write the scene as MJCF with one keyframe per sampled frame.

    Each keyframe ``frame_<index>`` holds the recording time, the mocap positions and
    orientations of the person (joints, bones, and so the spheres on them) and the arm's
    configuration (``arm_q``, else the home pose) in ``qpos`` and ``ctrl``. The bones' capsule
    lengths are those of the model file (keyframes cannot stretch geoms).

    Args:
        world: The built scenario the spheres were sampled from.
        costmap: The frames to write (:func:`costmap_frames`).
        path: Output ``.xml``.
        arm_q: (K, d) [rad] arm configuration per frame, e.g. :func:`plan_configurations`.

    Raises:
        InvalidParameterError: ``arm_q`` has the wrong shape or is not finite.
    """
    scene = world.scene
    k = len(costmap)
    q = np.tile(scene.home_q, (k, 1)) if arm_q is None else np.asarray(arm_q, dtype=float)
    if q.shape != (k, scene.n_arm) or not np.all(np.isfinite(q)):
        raise InvalidParameterError(
            f"arm_q must be a finite ({k}, {scene.n_arm}) array [rad], got shape {q.shape}"
        )
    human = world.replay.sample(costmap.times)
    spec = scene.spec.copy()
    for key in list(spec.keys):
        spec.delete(key)
    _absolute_arm_assets(spec, Path(scene.arm.path))
    data = mujoco.MjData(scene.model)
    model = scene.model
    has = scene.arm_actuator_ids >= 0
    for i in range(k):
        scene.set_human_frame(human, i)
        qpos = model.qpos0.copy()
        qpos[scene.arm_qpos_adr] = q[i]
        ctrl = np.zeros(model.nu)
        ctrl[scene.arm_actuator_ids[has]] = q[i][has]
        data.mocap_pos[:] = scene.data.mocap_pos
        data.mocap_quat[:] = scene.data.mocap_quat
        spec.add_key(
            name=f"frame_{int(costmap.frames[i]):05d}",
            time=float(costmap.times[i]),
            qpos=qpos.tolist(),
            ctrl=ctrl.tolist(),
            mpos=data.mocap_pos.ravel().tolist(),
            mquat=data.mocap_quat.ravel().tolist(),
        )
    scene.reset()
    try:
        xml = spec.to_xml()
    except Exception as exc:  # mujoco raises ValueError for specs it cannot write
        raise InvalidParameterError(f"MuJoCo cannot write the scene as MJCF: {exc}") from exc
    with atomic_path(path) as tmp:
        tmp.write_text(xml)
    return Path(path)


def _absolute_arm_assets(spec: mujoco.MjSpec, arm_path: Path) -> None:
    """Point the arm's mesh and texture files at absolute paths: they were resolved relative to
    the arm file (its meshdir/texturedir), which the written scene no longer sits beside."""
    arm = mujoco.MjSpec.from_file(str(arm_path))
    dirs = {
        "meshes": arm_path.parent / (arm.meshdir or ""),
        "textures": arm_path.parent / (arm.texturedir or ""),
    }
    for kind, folder in dirs.items():
        for asset in getattr(spec, kind):
            f = asset.file
            if f and not Path(f).is_absolute() and (folder / f).is_file():
                asset.file = str((folder / f).resolve())
