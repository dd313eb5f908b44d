"""The valid range of every numeric input, written once.

A number enters mjcost in one of three places: a command-line option, a task-file key or a
file's header field (a C3D's POINT:RATE, a BVH's ``Frame Time``). Each is checked where it
enters against one row of :data:`RANGES`, with one message style::

    <where>: <value> is out of range; valid: a number <low> to <high> <unit> (<why>)

``mjcost.app.ranges`` maps the options and task keys onto these rows; the readers use
:data:`RATE_HZ` and :data:`COORDINATE_LIMIT_M` directly. ``docs/inputs-and-exit-codes.md``
lists the table.
"""

from __future__ import annotations

import dataclasses
import math

from irl.errors import InvalidParameterError

__all__ = [
    "Range",
    "RANGES",
    "RATE_HZ",
    "COORDINATE_LIMIT_M",
    "MAX_GRID_STATES",
    "check",
    "in_range",
    "violation",
]


@dataclasses.dataclass(frozen=True)
class Range:
    """A closed (or, with ``open_low``, half-open) interval of valid values.

    Attributes:
        low, high: The bounds.
        unit: Shown in messages (``""`` for counts).
        integer: Only whole numbers are valid.
        open_low: ``low`` itself is not valid (``> low``).
        why: What the bound protects (memory, time, physical sense), shown in messages.
    """

    low: float
    high: float
    unit: str = ""
    integer: bool = False
    open_low: bool = False
    why: str = ""

    def describe(self) -> str:
        """``"1 to 10000 Hz"`` (``"> 0 to 5 m"`` for an open lower bound)."""
        low = f"> {_num(self.low)}" if self.open_low else _num(self.low)
        unit = f" {self.unit}" if self.unit else ""
        return f"{low} to {_num(self.high)}{unit}"

    def contains(self, value: object) -> bool:
        """Whether ``value`` is a number (an integer when required) inside the interval."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if self.integer and not (isinstance(value, int) or float(value).is_integer()):
            return False
        v = float(value)
        if not math.isfinite(v):
            return False
        above = v > self.low if self.open_low else v >= self.low
        return above and v <= self.high


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:g}"


# Largest sizes (measured with `mjcost plan`, 2 loaded cores): 1000 waypoints plan in 10 s at
# 345 MB peak (the process's baseline), 10,000 take 284 s and 3.5 GB (CHOMP's matrices grow
# ~n^2), so the bound is 1000; bootstrap and iteration counts bound the run time (each
# bootstrap resample is one ME-IRL fit).
RANGES: dict[str, Range] = {
    "rate_hz": Range(1.0, 10_000.0, "Hz", why="mocap runs at 30-1000 Hz"),
    "replan_rate_hz": Range(1.0, 1000.0, "Hz", why="one CHOMP replan per tick"),
    "video_fps": Range(1.0, 240.0, "fps"),
    "seed": Range(0, 2**32 - 1, integer=True, why="numpy seeds are >= 0"),
    "jobs": Range(1, 1024, integer=True, why="worker processes"),
    "bootstrap": Range(0, 10_000, integer=True, why="each resample is one ME-IRL fit"),
    "irl_iterations": Range(1, 100_000, integer=True),
    "chomp_iterations": Range(1, 100_000, integer=True),
    "waypoints": Range(3, 1000, integer=True, why="CHOMP's cost grows ~n^2; 1000 take ~10 s"),
    "recordings": Range(1, 1_000_000, integer=True),
    "demos": Range(1, 100_000, integer=True),
    "body_index": Range(0, 64, integer=True),
    "frame_index": Range(0, 10_000_000, integer=True),
    "sheet_frames": Range(0, 1000, integer=True),
    "penetration_tolerance_m": Range(0.0, 1.0, "m"),
    "joint_rad": Range(-100.0, 100.0, "rad"),
    "radius_m": Range(0.0, 5.0, "m", open_low=True, why="a person's comfort radius"),
    "grid_step_m": Range(0.01, 0.5, "m", why="Kinect noise is 1-2 cm; 1 mm took > 24 GB"),
    "clearance_m": Range(0.0, 1.0, "m", open_low=True),
    "tolerance_m": Range(0.0, 1.0, "m", open_low=True),
    "length_m": Range(0.0, 10.0, "m", why="inside a lab"),
    "offset_m": Range(-10.0, 10.0, "m", why="inside a lab"),
    "goal_m": Range(-1000.0, 1000.0, "m", why="an unreachable goal is exit 3, not bad input"),
    "weight": Range(0.0, 1e9, open_low=True),
    "threshold": Range(0.0, 1e9, "reward/m", open_low=True),
    "velocity_limit": Range(0.01, 100.0, "rad/s"),
    "acceleration_limit": Range(0.01, 10_000.0, "rad/s^2"),
    "jerk_limit": Range(0.1, 1e6, "rad/s^3"),
    "budget_ms": Range(1.0, 60_000.0, "ms"),
    "horizon_s": Range(0.0, 10.0, "s", open_low=True, why="a hand is not predictable further"),
    "pixels": Range(16, 8192, integer=True),
    "probability": Range(0.0, 1.0),
    "spread_m": Range(0.0, 2.0, "m"),
    "angle_deg": Range(-90.0, 90.0, "deg"),
    "lean_deg": Range(0.0, 45.0, "deg", why="people lean in, they do not lie down"),
    "cameras": Range(1, 100, integer=True),
    "yaw_rad": Range(-6.3, 6.3, "rad", why="one turn either way"),
    "body_margin_m": Range(0.0, 0.5, "m", why="beyond it the person fills the arm's reach"),
}

#: Recording and feature rates [Hz]: below 1 Hz nothing of a reach is left; above 10 kHz no
#: mocap system records (and the resampled arrays would not fit in memory).
RATE_HZ = RANGES["rate_hz"]

#: Largest feature grid of the IRL problem [states]: ME-IRL needs ~8 KB per state (measured:
#: z = 1 cm on the synthetic corpus, 21,000 states, 366 MB peak), so 100,000 stay under ~1 GB.
MAX_GRID_STATES = 100_000

#: [m] Largest coordinate a recording may hold after unit conversion: a capture volume is a room,
#: and a value beyond this is a damaged file or a wrong unit, not a person.
COORDINATE_LIMIT_M = 1000.0


def in_range(kind: str, value: object) -> bool:
    """Whether ``value`` is valid for the row ``kind`` of :data:`RANGES`."""
    return RANGES[kind].contains(value)


def violation(kind: str, value: object) -> str | None:
    """``"<value> is out of range; valid: ..."`` when ``value`` is invalid for ``kind``, else None."""
    r = RANGES[kind]
    if r.contains(value):
        return None
    why = f" ({r.why})" if r.why else ""
    kind_word = "an integer" if r.integer else "a number"
    return f"{value!r} is out of range; valid: {kind_word} {r.describe()}{why}"


def check(kind: str, value: object, where: str) -> float | int:
    """``value`` if it is valid for the row ``kind``, else an :class:`InvalidParameterError`.

    ``where`` names the input (``"--rate"``, ``"task.toml: planner.waypoints"``, ``"a.c3d:
    POINT:RATE"``); the message is ``"<where>: <value> is out of range; valid: ..."``. Returns
    an ``int`` for integer rows, a ``float`` otherwise.
    """
    problem = violation(kind, value)
    if problem is not None:
        raise InvalidParameterError(f"{where}: {problem}")
    assert isinstance(value, (int, float))
    return int(value) if RANGES[kind].integer else float(value)
