"""The costmap geometry of the scene: each task's spheres on the person and the cylinder baseline.

* A task has one sphere on the human's right hand, or with ``parts`` one per body part (each on
  that joint's mocap body; the first is named ``costmap_<task>``, the others
  ``costmap_<task>_<Joint>``: :func:`sphere_name`). Each is a site (drawn translucent green, used
  for distance queries) and a soft-contact geom that touches only the arm. Exactly one task is
  active at a time (:func:`activate`); the others are hidden and collide with nothing.
* The paper's cylinder baseline (``costmap_cylinder``): a mocap cylinder around the spine
  (:func:`mjcost.sim.skeleton.spine_cylinder`), off by default (:func:`show_cylinder`).

:func:`add_costmaps` adds both to the spec before compilation; the other functions edit the
compiled model in place (and the spec with it, so ``spec.to_xml()`` writes what is shown), so
switching tasks or radii never recompiles.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

from irl.data.recording import JOINT_NAMES, joint_index
from mjcost.errors import InvalidParameterError, NameNotFoundError
from mjcost.sim.skeleton import JOINT_BODY_NAMES, SpineCylinder

__all__ = [
    "COSTMAP_COLLISION",
    "CYLINDER_NAME",
    "CostmapSphere",
    "CylinderIds",
    "activate",
    "add_costmaps",
    "cylinder_ids",
    "find_sphere",
    "place_cylinder",
    "resize_sphere",
    "show_cylinder",
    "sphere_name",
    "sphere_table",
    "spheres_of",
    "task_spheres",
]

#: (contype, conaffinity) of an enabled costmap geom: touches the arm, not the world.
COSTMAP_COLLISION = (1, 2)
#: Name of the cylinder baseline's body, geom and site.
CYLINDER_NAME = "costmap_cylinder"

_SPHERE_RGBA = (0.1, 0.8, 0.2, 0.3)  # translucent green
_CYLINDER_RGBA = (0.95, 0.55, 0.1, 0.25)  # translucent orange
_VISIBLE_GROUP = 2  # drawn by default (site/geom groups 0-2 are)
_HIDDEN_GROUP = 5  # never drawn unless enabled in MjvOption
_CONTACT_GROUP = 3  # the contact geoms: hidden, the sites show the costmap


@dataclasses.dataclass(frozen=True)
class CostmapSphere:
    """One costmap sphere of a task, on one of the human's joints.

    Attributes:
        task: The task it belongs to.
        part: Kinect joint name it is centred on (e.g. ``"HandRight"``, ``"Head"``).
        joint: 0-based Kinect joint index of ``part``.
        name: Geom/site name (``costmap_<task>`` for a task's first sphere, else
            ``costmap_<task>_<part>``).
        geom_id, site_id: Its soft-contact geom and its drawn site.
        mocap_id: Mocap index of the joint's body (where the centre comes from).
    """

    task: str
    part: str
    joint: int
    name: str
    geom_id: int
    site_id: int
    mocap_id: int


@dataclasses.dataclass(frozen=True)
class CylinderIds:
    """The cylinder baseline's geom, site and mocap index in a compiled scene."""

    geom_id: int
    site_id: int
    mocap_id: int


def sphere_name(task: str, part: str, first: bool) -> str:
    """Geom/site name of a task's sphere on ``part`` (the first keeps the one-sphere name)."""
    return f"costmap_{task}" if first else f"costmap_{task}_{part}"


def task_spheres(
    radii: Mapping[str, float], parts: Mapping[str, Mapping[str, float]] | None
) -> dict[str, dict[str, float]]:
    """Task -> {joint name: radius}: the right hand by default, ``parts[task]`` when given."""
    parts = {} if parts is None else parts
    unknown = set(parts) - set(radii)
    if unknown:
        raise NameNotFoundError("task", sorted(unknown)[0], radii, where="radii (parts)")
    out: dict[str, dict[str, float]] = {}
    for task, r in radii.items():
        given = parts.get(task)
        if not given:
            out[task] = {"HandRight": float(r)}
            continue
        named: dict[str, float] = {}
        for part, pr in given.items():
            name = JOINT_NAMES[joint_index(part)]
            if name in named:
                raise InvalidParameterError(f"task {task!r} lists part {name} twice")
            if not (np.isfinite(pr) and pr > 0):
                raise InvalidParameterError(
                    f"radius of part {name} of task {task!r} must be > 0 [m], got {pr}"
                )
            named[name] = float(pr)
        out[task] = named
    return out


# ----------------------------------------------------------------------------- the spec
def add_costmaps(
    spec: mujoco.MjSpec,
    spheres: Mapping[str, Mapping[str, float]],
    cylinder_pos: np.ndarray,
    solref: Sequence[float],
    solimp: Sequence[float],
) -> None:
    """Add every task's spheres (:func:`task_spheres`) and the cylinder at ``cylinder_pos`` (3,)
    [m] to a spec holding the human; all start disabled (no collision bits)."""
    for task, task_parts in spheres.items():
        for i, (part, r) in enumerate(task_parts.items()):
            _add_sphere(spec, sphere_name(task, part, i == 0), part, r, solref, solimp)
    cyl = spec.worldbody.add_body(name=CYLINDER_NAME, mocap=True, pos=cylinder_pos)
    cyl.add_geom(
        name=CYLINDER_NAME,
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.4, 0.35, 0],
        rgba=list(_CYLINDER_RGBA),
        group=_CONTACT_GROUP,
        contype=0,
        conaffinity=0,
        condim=1,
        priority=1,
        solref=list(solref),
        solimp=list(solimp),
        density=0,
    )
    cyl.add_site(
        name=CYLINDER_NAME,
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.4, 0.35, 0],
        rgba=list(_CYLINDER_RGBA),
        group=_HIDDEN_GROUP,
    )


def _add_sphere(
    spec: mujoco.MjSpec,
    name: str,
    part: str,
    radius: float,
    solref: Sequence[float],
    solimp: Sequence[float],
) -> None:
    """A costmap sphere (soft-contact geom + drawn site) on the human joint ``part``."""
    body = spec.body(JOINT_BODY_NAMES[joint_index(part)])
    shape = {
        "name": name,
        "type": mujoco.mjtGeom.mjGEOM_SPHERE,
        "size": [radius, 0, 0],
        "rgba": list(_SPHERE_RGBA),
    }
    body.add_geom(
        **shape,
        group=_CONTACT_GROUP,
        contype=0,
        conaffinity=0,
        condim=1,  # frictionless: the costmap only pushes along the normal
        priority=1,  # its solref/solimp win over the arm geom's
        solref=list(solref),
        solimp=list(solimp),
        density=0,
    )
    body.add_site(**shape, group=_HIDDEN_GROUP)


# ----------------------------------------------------------------------------- the compiled model
def sphere_table(
    model: mujoco.MjModel, tasks: Mapping[str, Sequence[str]]
) -> dict[str, tuple[CostmapSphere, ...]]:
    """Task -> its :class:`CostmapSphere` s, from task -> its parts (in the order added)."""
    m = model
    table: dict[str, tuple[CostmapSphere, ...]] = {}
    for t, parts in tasks.items():
        spheres = []
        for i, part in enumerate(parts):
            name = sphere_name(t, part, i == 0)
            geom = int(m.geom(name).id)
            j = joint_index(part)
            mocap = int(m.body_mocapid[m.geom_bodyid[geom]])
            spheres.append(
                CostmapSphere(t, JOINT_NAMES[j], j, name, geom, int(m.site(name).id), mocap)
            )
        table[t] = tuple(spheres)
    return table


def cylinder_ids(model: mujoco.MjModel) -> CylinderIds:
    """The cylinder baseline's ids in a model composed with :func:`add_costmaps`."""
    return CylinderIds(
        geom_id=int(model.geom(CYLINDER_NAME).id),
        site_id=int(model.site(CYLINDER_NAME).id),
        mocap_id=int(model.body_mocapid[model.body(CYLINDER_NAME).id]),
    )


def spheres_of(
    table: Mapping[str, tuple[CostmapSphere, ...]], task: str
) -> tuple[CostmapSphere, ...]:
    """A task's spheres.

    Raises:
        NameNotFoundError: Unknown task; the message lists the scene's tasks.
    """
    if task not in table:
        raise NameNotFoundError("task", task, tuple(table), where="the scene's costmap spheres")
    return table[task]


def find_sphere(
    table: Mapping[str, tuple[CostmapSphere, ...]], task: str, part: str | None
) -> CostmapSphere:
    """A task's sphere on ``part`` (case-insensitive; ``None``: its first).

    Raises:
        NameNotFoundError: Unknown task or part (the message lists the valid ones).
    """
    spheres = spheres_of(table, task)
    if part is None:
        return spheres[0]
    for s in spheres:
        if s.part.lower() == str(part).lower():
            return s
    raise NameNotFoundError("part", part, [s.part for s in spheres], where=f"task {task!r}")


def activate(
    model: mujoco.MjModel,
    spec: mujoco.MjSpec,
    table: Mapping[str, tuple[CostmapSphere, ...]],
    task: str | None,
) -> None:
    """Make one task's spheres collide and show (``None``: none), hiding all the others.

    Only model fields are edited (collision bits, site group and colour), and the spec with them.
    """
    m = model
    bodies = set()
    for t, spheres in table.items():
        on = t == task
        for sph in spheres:
            g, s = sph.geom_id, sph.site_id
            bits = COSTMAP_COLLISION if on else (0, 0)
            m.geom_contype[g], m.geom_conaffinity[g] = bits
            m.site_group[s] = _VISIBLE_GROUP if on else _HIDDEN_GROUP
            m.site_rgba[s, 3] = _SPHERE_RGBA[3] if on else 0.0
            # the spec follows, so spec.to_xml() (mjcost export) writes what is shown
            geom, site = spec.geom(sph.name), spec.site(sph.name)
            geom.contype, geom.conaffinity = bits
            site.group = int(m.site_group[s])
            site.rgba[3] = float(m.site_rgba[s, 3])
            bodies.add(int(m.geom_bodyid[g]))
    for b in bodies:
        _refresh_body_bits(m, b)


def resize_sphere(
    model: mujoco.MjModel, spec: mujoco.MjSpec, sphere: CostmapSphere, radius: float
) -> None:
    """Set a sphere's radius [m] in place: geom size, bounding radius and box, site, spec.

    Raises:
        InvalidParameterError: The radius is not a positive finite number.
    """
    r = float(radius)
    if not (np.isfinite(r) and r > 0):
        raise InvalidParameterError(f"radius of task {sphere.task!r} must be > 0 [m], got {radius}")
    g, m = sphere.geom_id, model
    m.geom_size[g, 0] = r
    m.geom_rbound[g] = r
    m.geom_aabb[g, 3:] = r
    m.site_size[sphere.site_id, 0] = r
    spec.geom(sphere.name).size[0] = r
    spec.site(sphere.name).size[0] = r


def show_cylinder(model: mujoco.MjModel, ids: CylinderIds, enabled: bool) -> None:
    """Switch the cylinder baseline's collision and drawing on or off."""
    m = model
    g, s = ids.geom_id, ids.site_id
    m.geom_contype[g], m.geom_conaffinity[g] = COSTMAP_COLLISION if enabled else (0, 0)
    m.site_group[s] = _VISIBLE_GROUP if enabled else _HIDDEN_GROUP
    m.site_rgba[s, 3] = _CYLINDER_RGBA[3] if enabled else 0.0
    _refresh_body_bits(m, int(m.geom_bodyid[g]))


def place_cylinder(
    model: mujoco.MjModel, data: mujoco.MjData, ids: CylinderIds, cylinder: SpineCylinder
) -> None:
    """Pose and size the cylinder baseline (one cylinder, not a batch)."""
    m, d = model, data
    d.mocap_pos[ids.mocap_id] = cylinder.center
    d.mocap_quat[ids.mocap_id] = cylinder.quat
    radius, half = max(float(cylinder.radius), 1e-3), max(float(cylinder.half_height), 1e-3)
    g, s = ids.geom_id, ids.site_id
    m.geom_size[g, :2] = radius, half
    m.site_size[s, :2] = radius, half
    m.geom_rbound[g] = np.hypot(radius, half)
    m.geom_aabb[g, 3:] = radius, radius, half


def _refresh_body_bits(model: mujoco.MjModel, body: int) -> None:
    """Recompute a body's collision bits (the OR over its geoms) after editing geom bits.

    The broadphase filters body pairs by ``body_contype``/``body_conaffinity``, which the
    compiler derives once; without this, a geom enabled after compilation never collides.
    """
    geoms = slice(model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body])
    model.body_contype[body] = np.bitwise_or.reduce(model.geom_contype[geoms])
    model.body_conaffinity[body] = np.bitwise_or.reduce(model.geom_conaffinity[geoms])
