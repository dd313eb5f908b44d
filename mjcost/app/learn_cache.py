"""The schema of a learned-radius cache entry (``summary.json`` under the ``learn`` cache).

:mod:`irl.cache` already refuses an entry whose checksum does not match (truncated, random
bytes, hand-edited); this checks what a checksummed entry of an older or foreign writer must
still hold before ``mjcost run`` plans with it: a finite radius inside
:data:`irl.ranges.RANGES` ``["radius_m"]``, a two-number (or unknown) interval around it, a
positive demonstration count and, when present, a profile table.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

from irl.ranges import in_range

__all__ = ["valid_learned_summary"]

_log = logging.getLogger(__name__)


def _problem(obj: Any) -> str | None:
    if not isinstance(obj, dict):
        return f"not a table but {type(obj).__name__}"
    radius = obj.get("radius_m")
    if not in_range("radius_m", radius):
        return f"radius_m = {radius!r} is not a radius in (0, 5] m"
    ci = obj.get("ci95_m")
    if ci is not None:
        if not isinstance(ci, list) or len(ci) != 2:
            return f"ci95_m = {ci!r} is not [low, high]"
        for x in ci:
            if x is not None and not (
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
            ):
                return f"ci95_m = {ci!r} holds a non-number"
    n = obj.get("n_demos")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        return f"n_demos = {n!r} is not a count >= 1"
    if "profile" in obj and not isinstance(obj["profile"], dict):
        return "profile is not a table"
    return None


def valid_learned_summary(obj: Any, path: Path) -> dict[str, Any] | None:
    """``obj`` when it is a usable learned summary; None (with a warning) otherwise."""
    if obj is None:
        return None
    problem = _problem(obj)
    if problem is not None:
        _log.warning("ignoring cache entry %s (%s); learning again", path, problem)
        return None
    assert isinstance(obj, dict)
    return obj
