"""MJCF files as :class:`mujoco.MjSpec`: the shipped models, loading, compiling, names.

Every failure is a :class:`mjcost.errors.ModelError` naming the file (and the MJCF files beside
it when it does not exist), so a user's typo in an arm path is one line, not a traceback.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

import mujoco

from mjcost.errors import ModelError

__all__ = ["compile_spec", "load_spec", "model_path", "names", "strip_world_statics"]


def model_path(name: str) -> Path:
    """Path of a model shipped in ``models/`` (``"arm7.xml"``, ``"human.xml"``, ``"scene.xml"``).

    Raises:
        ModelError: No such file; the message lists the shipped models.
    """
    root = importlib.resources.files("mjcost.models")
    path = Path(str(root.joinpath(name)))
    if not path.is_file():
        shipped = sorted(p.name for p in Path(str(root)).glob("*.xml"))
        raise ModelError(f"model {name!r} is not shipped with mjcost. Shipped models: {shipped}")
    return path


def load_spec(path: Path, what: str) -> mujoco.MjSpec:
    """Parse an MJCF file; ``what`` (``"arm"``, ``"scene"``, ...) names it in errors.

    Raises:
        ModelError: The file does not exist (the message lists the MJCF files beside it) or
            does not parse (with MuJoCo's XML error).
    """
    if not path.is_file():
        siblings = sorted(p.name for p in path.parent.glob("*.xml")) if path.parent.is_dir() else []
        hint = f" MJCF files in {path.parent}: {siblings}" if siblings else ""
        raise ModelError(f"{what} model file {path} does not exist.{hint}")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with the XML error text
        raise ModelError(f"cannot parse {what} model {path}: {exc}") from exc


def compile_spec(spec: mujoco.MjSpec, what: str) -> mujoco.MjModel:
    """Compile a spec; ``what`` names it in the error.

    Raises:
        ModelError: MuJoCo's compiler rejects it (with its message).
    """
    try:
        return spec.compile()
    except Exception as exc:
        raise ModelError(f"cannot compile {what}: {exc}") from exc


def names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    """The non-empty names of the first ``count`` objects of type ``obj`` (for error messages)."""
    found = (mujoco.mj_id2name(model, obj, i) for i in range(count))
    return [n for n in found if n]


def strip_world_statics(spec: mujoco.MjSpec) -> None:
    """Drop a child model's world-level geoms and lights (its floor, its sun): the room has its own."""
    for geom in list(spec.worldbody.geoms):
        spec.delete(geom)
    for light in list(spec.worldbody.lights):
        spec.delete(light)
