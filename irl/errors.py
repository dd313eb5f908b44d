"""The project's one exception hierarchy, rooted at :class:`MjcostError`.

Every error that :mod:`irl` or :mod:`mjcost` raises on bad input derives from
:class:`MjcostError`, so a caller catches one type. The root lives here, in the lower layer,
because :mod:`irl` never imports :mod:`mjcost`; :mod:`mjcost.errors` re-exports it and adds the
scene, model and task-file errors. Messages name the offending file, line or parameter and say
how to fix it.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "MjcostError",
    "IrlError",
    "InvalidParameterError",
    "DemonstrationError",
    "SkeletonFormatError",
    "NoBoundaryError",
    "MissingDependencyError",
]


class MjcostError(Exception):
    """Base class of every error raised by :mod:`irl` and :mod:`mjcost` on bad input."""


class InvalidParameterError(MjcostError, ValueError):
    """A parameter is out of range, of the wrong shape or not finite (both packages raise it)."""


class IrlError(MjcostError):
    """Base class of the errors of the learning stages (mocap data, demonstrations, the fit)."""


class DemonstrationError(IrlError, ValueError):
    """Demonstrations are empty, non-finite, outside the grid or otherwise unusable."""


class SkeletonFormatError(IrlError, ValueError):
    """A motion-capture file does not follow its format.

    Attributes:
        path: The file that failed to parse (``None`` for in-memory text).
        line: 1-based line number of the offending line (``None`` when not line-specific).
        expected: What the parser expected to find there.
    """

    def __init__(
        self, path: str | os.PathLike[str] | None, line: int | None, expected: str
    ) -> None:
        self.path = None if path is None else Path(path)
        self.line = line
        self.expected = expected
        where = str(self.path) if self.path is not None else "<text>"
        if line is not None:
            where = f"{where}:{line}"
        super().__init__(f"{where}: {expected}")


class NoBoundaryError(IrlError):
    """The learned reward has no boundary along phi1 that exceeds the threshold.

    Raised instead of returning a meaningless radius. The message gives the largest gradient
    found so the caller can choose a lower threshold.
    """


class MissingDependencyError(IrlError, ImportError):
    """An optional dependency a feature needs is not installed; the message says how to install it."""
