"""The errors of the :mod:`mjcost` package, on the project's one hierarchy.

:class:`MjcostError` and :class:`InvalidParameterError` are :mod:`irl.errors`' classes (one of
each concept): ``except MjcostError`` catches everything either package raises on bad input,
learning errors included. Messages name the file, key or parameter, list the valid choices where
there are any and say how to fix the problem.
"""

from __future__ import annotations

from collections.abc import Iterable

from irl.errors import InvalidParameterError, MjcostError

__all__ = [
    "MjcostError",
    "InvalidParameterError",
    "ModelError",
    "NameNotFoundError",
    "RenderBackendError",
    "TaskFileError",
]


class ModelError(MjcostError):
    """An MJCF model cannot be found, parsed or compiled."""


class NameNotFoundError(ModelError, KeyError):
    """A named element (site, joint, body, camera) does not exist in a model."""

    def __init__(self, kind: str, name: str, valid: Iterable[str], *, where: str = "") -> None:
        self.kind = kind
        self.name = name
        self.valid = sorted(str(v) for v in valid)
        loc = f" in {where}" if where else ""
        choices = ", ".join(self.valid) if self.valid else "(none)"
        super().__init__(f"{kind} {name!r} does not exist{loc}. Available {kind} names: {choices}")

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class RenderBackendError(MjcostError):
    """No OpenGL backend for off-screen rendering could be initialised."""


class TaskFileError(MjcostError, ValueError):
    """A task file is malformed: unknown key, wrong type, missing file."""
