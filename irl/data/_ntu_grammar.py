"""The grammar of NTU RGB+D ``.skeleton`` files: the layout and the line-by-line reference parser.

Both parsers of :mod:`irl.data.ntu` produce the flat per-body-entry arrays of :class:`_Parsed`.
The reference parser here is the authoritative grammar and the single source of error messages:
a malformed file always gets the exact 1-based line and what was expected there. The vectorised
fast path (:mod:`irl.data._ntu_fast`) hands anything it does not accept (:class:`_Reject`) to it.
"""

from __future__ import annotations

import dataclasses
import os
import re

import numpy as np

from irl.data.recording import N_JOINTS
from irl.errors import SkeletonFormatError

#: Names of the 10 values of a body line, as in the official Matlab reader (misspellings kept).
BODY_FIELDS: tuple[str, ...] = (
    "bodyID",
    "clipedEdges",
    "handLeftConfidence",
    "handLeftState",
    "handRightConfidence",
    "handRightState",
    "isResticted",
    "leanX",
    "leanY",
    "trackingState",
)
#: Names of the 12 values of a joint line.
JOINT_FIELDS: tuple[str, ...] = (
    "x",
    "y",
    "z",
    "depthX",
    "depthY",
    "colorX",
    "colorY",
    "orientationW",
    "orientationX",
    "orientationY",
    "orientationZ",
    "trackingState",
)

_N_BODY = len(BODY_FIELDS)  # 10
_N_JOINT = len(JOINT_FIELDS)  # 12
_BODY_TOKENS = _N_BODY + 1 + N_JOINTS * _N_JOINT  # 311 tokens per body
_BODY_INT_COLS = (1, 2, 3, 4, 5, 6, 9)  # integer columns of the body line besides bodyID
_BODY_INT_KEYS = (
    "clipped_edges",
    "hand_left_confidence",
    "hand_left_state",
    "hand_right_confidence",
    "hand_right_state",
    "is_restricted",
    "body_tracking",
)
_INT32_MAX = 2**31 - 1
_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1
_HUGE = 2**1000  # larger integers do not convert to float

# Token offsets inside one 311-token body block.
_JOINT_LINE_STARTS = 11 + _N_JOINT * np.arange(N_JOINTS)  # first token of each joint line
_BODY_LINE_STARTS = np.concatenate([[0, 10], _JOINT_LINE_STARTS])  # first token of each line
_BODY_INT_OFFSETS = np.concatenate([[0, 1, 2, 3, 4, 5, 6, 9, 10], _JOINT_LINE_STARTS + 11])

_INT_RE = re.compile(rb"[+-]?[0-9]+")
_FLOAT_RE = re.compile(rb"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


class _Reject(Exception):
    """The fast path found something it does not accept; the reference parser takes over."""


@dataclasses.dataclass
class _Parsed:
    """Flat per-body-entry arrays of one file (E = number of body entries over all frames)."""

    n_frames: int
    frame: np.ndarray  # (E,) int64 frame index of each entry
    slot: np.ndarray  # (E,) int64 position of the entry in its frame's body list
    ids: np.ndarray  # (E,) int64 bodyID
    body: np.ndarray  # (E, 10) float64 body-line values (column 0 unused: see ids)
    joints: np.ndarray  # (E, 25, 12) float64 joint-line values


class _Lines:
    """Cursor over the lines of a file that reports errors with 1-based line numbers."""

    def __init__(self, data: bytes, path: str | os.PathLike[str] | None) -> None:
        self.lines = data.split(b"\n")
        self.path = path
        self.i = 0  # 0-based index of the next line
        # End of file is reported on the line after the last non-blank line.
        last = len(self.lines)
        while last > 0 and not self.lines[last - 1].split():
            last -= 1
        self.eof_line = last + 1

    def fail(self, line: int, expected: str) -> SkeletonFormatError:
        return SkeletonFormatError(self.path, line, expected)

    def next(self, what: str, n_values: int) -> tuple[int, list[bytes]]:
        """Return (line number, tokens) of the next line, which must hold ``n_values`` values."""
        if self.i >= len(self.lines) or self.i + 1 >= self.eof_line:
            raise self.fail(self.eof_line, f"expected {what}, found end of file")
        lineno = self.i + 1
        raw = self.lines[self.i]
        self.i += 1
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise self.fail(
                lineno, f"expected {what} as ASCII text, found byte 0x{raw[exc.start]:02x}"
            ) from None
        tokens = raw.split()
        if not tokens:
            raise self.fail(lineno, f"expected {what}, found a blank line")
        if len(tokens) != n_values:
            plural = "value" if n_values == 1 else "values"
            raise self.fail(
                lineno, f"expected {what} ({n_values} {plural}), found {len(tokens)} values"
            )
        return lineno, tokens

    def expect_end(self, n_frames: int) -> None:
        while self.i < len(self.lines):
            raw = self.lines[self.i]
            self.i += 1
            if raw.split():
                raise self.fail(
                    self.i,
                    f"expected end of file after the {n_frames} frames announced on line 1, "
                    f"found {_show(raw.strip())}",
                )


def _show(token: bytes) -> str:
    text = token.decode("utf-8", errors="backslashreplace")
    return repr(text if len(text) <= 40 else text[:37] + "...")


def _int(cur: _Lines, lineno: int, tok: bytes, what: str, lo: int, hi: int) -> int:
    if _INT_RE.fullmatch(tok) is None:
        raise cur.fail(lineno, f"expected {what} (an integer), found {_show(tok)}")
    value = int(tok)
    if not lo <= value <= hi:
        rng = "a non-negative integer" if (lo, hi) == (0, _INT64_MAX) else f"in {lo}..{hi}"
        raise cur.fail(lineno, f"expected {what} ({rng}), found {value}")
    return value


def _float(cur: _Lines, lineno: int, tok: bytes, what: str) -> float:
    if _FLOAT_RE.fullmatch(tok) is None:
        raise cur.fail(lineno, f"expected {what} (a number), found {_show(tok)}")
    value = float(tok)
    if not np.isfinite(value):
        raise cur.fail(lineno, f"expected {what} (a finite number), found {_show(tok)}")
    return value


def _parse_reference(data: bytes, path: str | os.PathLike[str] | None) -> _Parsed:
    """Parse line by line; raise :class:`SkeletonFormatError` at the first problem."""
    cur = _Lines(data, path)
    lineno, (tok,) = cur.next("the frame count", 1)
    n_frames = _int(cur, lineno, tok, "the frame count", 0, _INT64_MAX)
    frame: list[int] = []
    slot: list[int] = []
    ids: list[int] = []
    body_rows: list[list[float]] = []
    joint_rows: list[list[float]] = []
    for fi in range(n_frames):
        what = f"the body count of frame {fi + 1}"
        lineno, (tok,) = cur.next(what, 1)
        n_bodies = _int(cur, lineno, tok, what, 0, _INT64_MAX)
        seen: set[int] = set()
        for bi in range(n_bodies):
            where = f"frame {fi + 1}, body {bi + 1}"
            what = f"the body line of {where}: {' '.join(BODY_FIELDS)}"
            lineno, toks = cur.next(what, _N_BODY)
            body_id = _int(cur, lineno, toks[0], f"bodyID of {where}", _INT64_MIN, _INT64_MAX)
            row = [float(body_id)] + [0.0] * (_N_BODY - 1)  # column 0 as the fast path has it
            if body_id in seen:
                raise cur.fail(
                    lineno, f"expected a bodyID not yet used in frame {fi + 1}, found {body_id}"
                )
            seen.add(body_id)
            for c in range(1, _N_BODY):
                name = f"{BODY_FIELDS[c]} of {where}"
                if c in _BODY_INT_COLS:
                    row[c] = float(_int(cur, lineno, toks[c], name, -_INT32_MAX, _INT32_MAX))
                else:
                    row[c] = _float(cur, lineno, toks[c], name)
            what = f"the joint count of {where}"
            lineno, (tok,) = cur.next(what, 1)
            if _int(cur, lineno, tok, what, 0, _INT64_MAX) != N_JOINTS:
                raise cur.fail(
                    lineno, f"expected the joint count {N_JOINTS} of {where}, found {tok.decode()}"
                )
            for ji in range(N_JOINTS):
                jwhere = f"joint {ji + 1} of {where}"
                lineno, toks = cur.next(
                    f"the joint line of {jwhere}: {' '.join(JOINT_FIELDS)}", _N_JOINT
                )
                vals = [
                    _float(cur, lineno, t, f"{JOINT_FIELDS[c]} of {jwhere}")
                    for c, t in enumerate(toks[:-1])
                ]
                vals.append(float(_int(cur, lineno, toks[-1], f"trackingState of {jwhere}", 0, 2)))
                joint_rows.append(vals)
            frame.append(fi)
            slot.append(bi)
            ids.append(body_id)
            body_rows.append(row)
    cur.expect_end(n_frames)
    n = len(ids)
    return _Parsed(
        n_frames=n_frames,
        frame=np.asarray(frame, dtype=np.int64),
        slot=np.asarray(slot, dtype=np.int64),
        ids=np.asarray(ids, dtype=np.int64),
        body=np.asarray(body_rows, dtype=np.float64).reshape(n, _N_BODY),
        joints=np.asarray(joint_rows, dtype=np.float64).reshape(n, N_JOINTS, _N_JOINT),
    )
