"""Reader and writer for NTU RGB+D ``.skeleton`` files (NTU60 and NTU120 share the format).

Layout (whitespace separated, LF or CRLF line endings)::

    <framecount>
    per frame:   <bodycount>                      (may be 0)
      per body:  bodyID clipedEdges handLeftConfidence handLeftState handRightConfidence
                 handRightState isResticted leanX leanY trackingState        (10 values)
                 <jointCount>                     (always 25)
                 25 x: x y z depthX depthY colorX colorY orientationW orientationX
                       orientationY orientationZ trackingState               (12 values)

Two parsers implement the same grammar:

* a vectorised fast path. Token boundaries come from one pass over the bytes; every token is
  then converted at once with SWAR bit tricks on the 16 bytes that end it (sign, dot and
  digit checks, Lemire's 8-digit multiplication), which gives exactly the double float()
  gives; the known structure (``1 + 311 * bodycount`` tokens per frame) turns into index
  arrays that gather every field; the layout (values per line, no blank lines, integer
  fields, ranges) is verified, not assumed. 17-19 digit integers (bodyIDs) get their leading
  digits added in bulk; the rare rest (exponents, garbage) is converted one token at a time
  with the reference rules. The token scan runs as one numba pass over the bytes when numba is
  installed (:mod:`irl.data._ntu_kernel`, the same tokens and doubles), which keeps files of real
  NTU size (~300 KB) fast; see benchmarks/bench_ingest.py for the speed against a
  line-by-line Python reader;
* a line-by-line reference parser, run only when the fast path finds anything it does not
  accept. It is the single source of error messages, so a malformed file always gets the
  exact 1-based line and what was expected there (and a valid file the fast path declines,
  e.g. with blanks at line starts, is still read correctly).

bodyID is parsed as a 64-bit integer (float64 merges IDs above 2**53; the Kinect IDs are
around 2**56). Bodies are indexed by bodyID in order of first appearance.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import logging
import os
import re
from collections.abc import Iterable
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from irl.cache import read_arrays, write_arrays
from irl.data import _ntu_kernel
from irl.data.recording import N_JOINTS, NtuName, Recording
from irl.errors import InvalidParameterError, SkeletonFormatError
from irl.executors import fan_out, open_executor
from irl.io import atomic_write_text
from irl.io import cache_dir as _cache_root
from irl.ranges import COORDINATE_LIMIT_M

__all__ = [
    "BODY_FIELDS",
    "JOINT_FIELDS",
    "CorpusResult",
    "SkippedFile",
    "default_cache_dir",
    "load_corpus",
    "parse_skeleton_text",
    "read_skeleton",
    "write_skeleton",
]

_log = logging.getLogger(__name__)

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

#: Scan with the numba kernel (tests and benchmarks switch it off to run the numpy version).
_USE_KERNEL = _ntu_kernel.AVAILABLE

_INT_RE = re.compile(rb"[+-]?[0-9]+")
_FLOAT_RE = re.compile(rb"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


# --------------------------------------------------------------------------------------------
# Parsed file content, shared by both parsers
# --------------------------------------------------------------------------------------------


@dataclasses.dataclass
class _Parsed:
    """Flat per-body-entry arrays of one file (E = number of body entries over all frames)."""

    n_frames: int
    frame: np.ndarray  # (E,) int64 frame index of each entry
    slot: np.ndarray  # (E,) int64 position of the entry in its frame's body list
    ids: np.ndarray  # (E,) int64 bodyID
    body: np.ndarray  # (E, 10) float64 body-line values (column 0 unused: see ids)
    joints: np.ndarray  # (E, 25, 12) float64 joint-line values


def _assemble(parsed: _Parsed, path: str | os.PathLike[str] | None) -> Recording:
    """Scatter the per-entry arrays into (F, B, ...) arrays of a :class:`Recording`."""
    n_frames = parsed.n_frames
    uniq, first, inverse = np.unique(parsed.ids, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # bodies in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    b = rank[inverse.ravel()]  # (E,) body index of each entry
    f = parsed.frame
    n_bodies = uniq.size

    # One scatter per source array; fields are then sliced out (absent bodies: NaN / -1).
    joints = np.full((n_frames, n_bodies, N_JOINTS, _N_JOINT), np.nan)
    joints[f, b] = parsed.joints
    body = np.full((n_frames, n_bodies, _N_BODY), -1.0)
    body[f, b] = parsed.body
    present = np.zeros((n_frames, n_bodies), dtype=bool)
    present[f, b] = True
    slot = np.full((n_frames, n_bodies), -1, dtype=np.int16)
    slot[f, b] = parsed.slot
    lean = body[:, :, 7:9].copy()
    lean[~present] = np.nan
    tracking = joints[..., 11]
    extra: dict[str, np.ndarray] = {
        "depth_xy": joints[..., 3:5].copy(),  # (F, B, 25, 2) [px] in the 512x424 depth image
        "color_xy": joints[..., 5:7].copy(),  # (F, B, 25, 2) [px] in the 1920x1080 image
        "orientation": joints[..., 7:11].copy(),  # (F, B, 25, 4) quaternion w, x, y, z
        "lean": lean,  # (F, B, 2) leanX, leanY
        "body_slot": slot,  # (F, B) position of the body in its frame's list
    }
    for key, col in zip(_BODY_INT_KEYS, _BODY_INT_COLS, strict=True):
        extra[key] = body[:, :, col].astype(np.int32)  # (F, B)
    return Recording(
        xyz=joints[..., 0:3].copy(),
        tracking=np.where(present[:, :, None], tracking, -1).astype(np.int8),
        present=present,
        body_ids=uniq[order].astype(np.int64),
        path=None if path is None else Path(path),
        name=None if path is None else NtuName.parse(str(path)),
        extra=extra,
    )


# --------------------------------------------------------------------------------------------
# Fast vectorised parser
# --------------------------------------------------------------------------------------------


class _Reject(Exception):
    """The fast path found something it does not accept; the reference parser takes over."""


# Number conversion works on 16-byte windows that end at each token's last byte, read as two
# little-endian uint64 words, with SWAR ("SIMD within a register") bit tricks: every step is
# one numpy operation over all tokens at once. A decimal token of at most 16 characters is
# exact: its digits form an integer M < 2**53 and the value is M / 10**r (one correctly
# rounded division), the same double as float(). Long integers (bodyIDs) are completed in
# bulk; anything else (exponents, garbage) is converted one by one with the reference rules.
_U = np.uint64
_ALL = (1 << 64) - 1


def _top_bytes(k: int) -> int:
    return 0 if k == 0 else _ALL ^ ((1 << (8 * (8 - k))) - 1)


# Per token length n (without sign): masks that keep the token's bytes in the two words.
_KEEP = np.array(
    [[_top_bytes(max(0, min(n - 8, 8))), _top_bytes(min(n, 8))] for n in range(17)],
    dtype=np.uint64,
)
_B30, _B7F = _U(0x3030303030303030), _U(0x7F7F7F7F7F7F7F7F)
_B01 = _U(0x0101010101010101)
_B2E, _B76, _B80 = _U(0x2E2E2E2E2E2E2E2E), _U(0x7676767676767676), _U(0x8080808080808080)
_FILL = _B30 & ~_KEEP  # '0' in the bytes before the token
_DEBRUIJN = 0x03F79D71B4CB0A89
# de Bruijn hash of the dot's bit (+64 when in the second word) -> digits after the dot.
# Index 0 (no dot) divides by 1 and never removes a digit (10**17 exceeds any mantissa).
_SCALE = np.ones(128)  # 10**r
_SCALE10 = np.full(128, 1e17)  # 10**(r+1)
for _k in range(7, 64, 8):
    _h = ((1 << _k) * _DEBRUIJN & _ALL) >> 58
    for _key, _r in ((_h, 15 - (_k >> 3)), (64 + _h, 7 - (_k >> 3))):
        _SCALE[_key], _SCALE10[_key] = 10.0**_r, 10.0 ** (_r + 1)


@dataclasses.dataclass
class _Tokens:
    starts: np.ndarray  # (N,) byte offset of each token
    values: np.ndarray  # (N,) float64 value of each token
    is_int: np.ndarray  # (N,) bool, the token is an integer literal
    exact: np.ndarray  # (N,) int64 exact value of long integer literals (where exact_ok)
    exact_ok: np.ndarray  # (N,) bool, ``exact`` holds the value (integers that floats round)


def _convert(
    win: np.ndarray, starts: np.ndarray, ends: np.ndarray, first: np.ndarray
) -> tuple[np.ndarray, ...]:
    """Convert tokens [starts, ends) (first byte ``first``) with the SWAR method (see above).

    Returns:
        values (N,) float64, valid where ``ok``; ok (N,) bool: a decimal of at most 16
        characters besides the sign; int_lit (N,) bool: ok and no dot; mant (N,) uint64: the
        last 16 characters' digits; neg (N,) bool; n_chars (N,) characters besides the sign;
        long_int (N,) bool: only digits but more than 16 of them (the rest is in ``mant``).
    """
    length = ends - starts
    x = win.take(ends).view("<u8").reshape(-1, 2)  # (N, 2): chars e-16..e-9, e-8..e-1
    neg = first == 45  # '-'
    n_chars = length - (neg | (first == 43))  # without the sign
    in_window = np.minimum(n_chars, 16)
    x &= _KEEP.take(in_window, axis=0)
    x |= _FILL.take(in_window, axis=0)  # sign and preceding bytes become '0'
    # Locate the first '.' per word: lowest zero byte of x ^ '........' (exact for the lowest
    # one, which is all we use).
    t = x ^ _B2E
    y = t - _B01
    np.invert(t, out=t)
    y &= t
    y &= _B80
    y &= -y  # lowest dot bit per word: 1 << (8 i + 7)
    in_lo = y[:, 1] != 0
    y[:, 0] &= in_lo.astype(np.uint64) - _U(1)  # keep one dot per token (a 2nd fails below)
    x += y >> _U(6)  # '.' + 2 = '0': parse the digits with a 0 where the dot was
    dot_bit = y[:, 0] | y[:, 1]
    has_dot = dot_bit != 0
    # Table key of r, the number of digits after the dot (key 0: no dot).
    key = ((dot_bit * _U(_DEBRUIJN)) >> _U(58)) + (in_lo.astype(np.uint64) << _U(6))
    key = key.view(np.int64)  # < 128: same bits, and take() needs no index conversion
    v = x ^ _B30
    t = v + _B76
    v |= t
    v &= _B80  # a high bit where a byte is not a digit
    digits = (v[:, 0] | v[:, 1]) == 0
    digits &= n_chars > has_dot  # at least one digit
    long_int = digits & (n_chars > 16) & ~has_dot
    ok = digits & (n_chars <= 16)
    # 8 digits per word -> integer (Lemire's three multiplications).
    p = x & _U(0x0F0F0F0F0F0F0F0F)
    p *= _U(2561)
    p >>= _U(8)
    p &= _U(0x00FF00FF00FF00FF)
    p *= _U(6553601)
    p >>= _U(16)
    p &= _U(0x0000FFFF0000FFFF)
    p *= _U(42949672960001)
    p >>= _U(32)
    mant = p[:, 0] * _U(100000000)
    mant += p[:, 1]
    int_lit = ok & ~has_dot
    ok &= mant <= _U(2**53)
    # mant = I * 10**(r+1) + F with the 0 of the dot at position r: M = mant - 9 * I * 10**r.
    # All terms are integers below 2**53, so float64 computes them exactly.
    m = mant.astype(np.float64)
    scale = _SCALE.take(key)
    high = np.floor(m / _SCALE10.take(key))
    high *= scale
    high *= 9.0
    m -= high
    m /= scale  # the one rounding: correctly rounded, as float() is
    bits = m.view(np.uint64)
    bits |= neg.astype(np.uint64) << _U(63)  # the sign bit ("-0" gives -0.0, as float())
    return m, ok, int_lit, mant, neg, n_chars, long_int


def _scan(data: bytes) -> _Tokens:
    """Split ``data`` into whitespace-separated tokens and convert all of them to numbers.

    The numba kernel (:mod:`irl.data._ntu_kernel`) when available, else :func:`_scan_numpy`; both
    convert the same tokens to the same doubles and leave the rest to the reference's rules.
    """
    if _USE_KERNEL:
        starts, ends, values, ok, is_int, exact, exact_ok = _ntu_kernel.scan_tokens(data)
    else:
        starts, ends, values, ok, is_int, exact, exact_ok = _scan_numpy(data)
    # The rest (exponents, huge integers, garbage): the reference's rules, token by token.
    slow = np.flatnonzero(~ok)
    slow_values: list[float] = []
    slow_int: list[bool] = []
    for k, s, e in zip(slow.tolist(), starts[slow].tolist(), ends[slow].tolist(), strict=True):
        tok = data[s:e]
        if _INT_RE.fullmatch(tok):
            value = int(tok)
            slow_values.append(float(value) if -_HUGE < value < _HUGE else np.inf)
            slow_int.append(True)
            if _INT64_MIN <= value <= _INT64_MAX:
                exact[k] = value
                exact_ok[k] = True
        elif _FLOAT_RE.fullmatch(tok):
            slow_values.append(float(tok))
            slow_int.append(False)
        else:
            raise _Reject
    values[slow] = slow_values
    is_int[slow] = slow_int
    if not np.isfinite(values).all():
        raise _Reject
    return _Tokens(starts=starts, values=values, is_int=is_int, exact=exact, exact_ok=exact_ok)


def _scan_numpy(data: bytes) -> tuple[np.ndarray, ...]:
    """Token boundaries and SWAR conversion with array operations (see the module docstring).

    Returns:
        (starts, ends, values, ok, is_int, exact, exact_ok), each (N,): values and is_int are
        valid where ``ok``; exact holds the int64 value of long integers (where exact_ok).
    """
    raw = np.frombuffer(data, dtype=np.uint8)
    # Separators are the 6 ASCII spaces; any other control byte stays inside a token and
    # fails the digit test.
    # One copy of the file serves both views: ``framed`` (a space on either side) for the
    # token edges, and ``win``, where win[e] holds the 16 bytes before char e (16-byte
    # records at every byte offset; bytes before the file are masked below).
    buf = b"0" * 15 + b" " + data + b" "
    framed = np.frombuffer(buf, dtype=np.uint8)[15:]
    nonspace = framed != 32
    nonspace &= (framed - 9) > 4  # not 9..13 (uint8 arithmetic wraps below 9)
    edges = np.flatnonzero(nonspace[1:] != nonspace[:-1])
    starts, ends = edges[0::2], edges[1::2]
    win = np.ndarray(shape=(len(buf) - 15,), dtype="V16", buffer=buf, strides=(1,))
    first = raw.take(starts)
    values, ok, is_int, mant, neg, n_chars, long_int = _convert(win, starts, ends, first)
    exact = np.zeros(starts.size, dtype=np.int64)
    exact_ok = np.zeros(starts.size, dtype=bool)
    # 17-19 digit integers (bodyIDs ~ 7.2e16): leading digits + the window's 16 digits.
    li = np.flatnonzero(long_int & (n_chars <= 19))
    if li.size:
        head_len = n_chars[li] - 16
        first_digit = ends[li] - n_chars[li]
        head = np.zeros(li.size, dtype=np.uint64)
        good = np.ones(li.size, dtype=bool)
        for i in range(3):
            use = head_len > i
            d = raw.take(np.where(use, first_digit + i, 0)).astype(np.uint64) - _U(48)
            good &= ~use | (d < _U(10))
            head = np.where(use, head * _U(10) + d, head)
        total = head * _U(10**16) + mant[li]  # < 10**19 < 2**64
        good &= total <= _U(_INT64_MAX)
        li, total = li[good], total[good]
        value = total.astype(np.int64)
        value[neg[li]] *= -1  # a few tokens (bodyIDs)
        values[li] = value.astype(np.float64)
        is_int[li] = ok[li] = exact_ok[li] = True
        exact[li] = value
    return starts, ends, values, ok, is_int, exact, exact_ok


def _parse_fast(data: bytes) -> _Parsed:
    """Parse a well-formed file with array operations; raise :class:`_Reject` on anything else."""
    tok = _scan(data)
    vals = tok.values
    n_tok = vals.size
    if n_tok == 0:
        raise _Reject

    # Walk the frames: the only sequential part (one step per frame, <= 300 in NTU).
    item = vals.item
    n_frames = item(0)
    if not 0 <= n_frames <= n_tok:
        raise _Reject
    pos = 1
    count_pos: list[int] = []
    n_bodies: list[int] = []
    for _ in range(int(n_frames)):
        if pos >= n_tok:
            raise _Reject
        nb = item(pos)
        if not 0 <= nb <= n_tok:
            raise _Reject
        count_pos.append(pos)
        n_bodies.append(int(nb))
        pos += 1 + _BODY_TOKENS * int(nb)
        if pos > n_tok:
            raise _Reject
    if pos != n_tok:  # trailing tokens after the last frame
        raise _Reject
    cpos = np.asarray(count_pos, dtype=np.int64)  # (F,) token index of each body count
    nbs = np.asarray(n_bodies, dtype=np.int64)
    frame = np.repeat(np.arange(nbs.size), nbs)  # (E,) frame of each body entry
    slot = np.arange(frame.size) - np.repeat(np.cumsum(nbs) - nbs, nbs)  # (E,) position in frame
    b0 = np.repeat(cpos + 1, nbs) + _BODY_TOKENS * slot  # (E,) token index of each body line
    # All tokens but the counts are body blocks of 311: one compress, then views.
    in_body = np.ones(n_tok, dtype=bool)
    in_body[0] = False
    in_body[cpos] = False
    block = vals[in_body].reshape(-1, _BODY_TOKENS)  # (E, 311)

    # Layout (values per line, no blank lines): the first token of every line follows a
    # newline directly (leading blanks on a line are left to the reference parser), and there
    # are no other newlines before the last token.
    line_first = np.concatenate([cpos, (b0[:, None] + _BODY_LINE_STARTS).ravel()])
    raw = np.frombuffer(data, dtype=np.uint8)
    if (
        np.any(raw.take(tok.starts.take(line_first) - 1) != 10)
        or np.count_nonzero(raw[: tok.starts[-1]] == 10) != line_first.size
    ):
        raise _Reject

    # Integer fields must be integer literals.
    if not (
        tok.is_int[0]
        and tok.is_int[cpos].all()
        and tok.is_int[in_body].reshape(-1, _BODY_TOKENS)[:, _BODY_INT_OFFSETS].all()
    ):
        raise _Reject
    body = block[:, :_N_BODY]  # (E, 10)
    joints = block[:, _N_BODY + 1 :].reshape(-1, N_JOINTS, _N_JOINT)  # (E, 25, 12)
    if not (
        np.all(block[:, _N_BODY] == N_JOINTS)
        and np.all(np.abs(body[:, list(_BODY_INT_COLS)]) <= _INT32_MAX)
        and np.all((joints[:, :, 11] >= 0) & (joints[:, :, 11] <= 2))
    ):
        raise _Reject
    # bodyIDs exactly (float64 merges IDs above 2**53): long ones from their digits.
    id_vals = block[:, 0]
    from_digits = tok.exact_ok[b0]
    if not np.all(from_digits | (np.abs(id_vals) <= 2.0**53)):
        raise _Reject  # e.g. beyond int64: the reference parser reports it
    ids = tok.exact[b0]
    ids[~from_digits] = id_vals[~from_digits].astype(np.int64)  # exact below 2**53
    if ids.size > 1:  # a bodyID may appear only once per frame
        key = np.lexsort((ids, frame))
        if np.any((np.diff(frame[key]) == 0) & (np.diff(ids[key]) == 0)):
            raise _Reject
    return _Parsed(
        n_frames=int(n_frames),
        frame=frame,
        slot=slot,
        ids=ids,
        body=body,
        joints=joints,
    )


# --------------------------------------------------------------------------------------------
# Line-by-line reference parser (authoritative grammar and error messages)
# --------------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------------
# Public reader / writer
# --------------------------------------------------------------------------------------------


def parse_skeleton_text(text: str | bytes, path: str | os.PathLike[str] | None = None) -> Recording:
    """Parse the content of a ``.skeleton`` file.

    Args:
        text: File content (bytes as read from disk, or already decoded text).
        path: File the content came from; used in error messages and to fill
            :attr:`Recording.name` from the NTU file-name convention.

    Returns:
        The recording. ``extra`` holds every other field: ``depth_xy``, ``color_xy``
        (F, B, 25, 2) [px], ``orientation`` (F, B, 25, 4) quaternion w, x, y, z, ``lean``
        (F, B, 2), the integer body-line fields ``clipped_edges``, ``hand_left_confidence``,
        ``hand_left_state``, ``hand_right_confidence``, ``hand_right_state``,
        ``is_restricted``, ``body_tracking`` (F, B) int32, and ``body_slot`` (F, B) int16, the
        position of the body in its frame's list (-1 / NaN where the body is absent).

    Raises:
        SkeletonFormatError: The content does not follow the format; the error names the file,
            the 1-based line and what was expected there.
    """
    if isinstance(text, str):
        try:
            data = text.encode("utf-8")
        except UnicodeEncodeError as exc:  # lone surrogates
            line = text.count("\n", 0, exc.start) + 1
            raise SkeletonFormatError(path, line, "expected ASCII text") from None
    else:
        data = bytes(text)
    try:
        parsed = _parse_fast(data)
    except _Reject:
        parsed = _parse_reference(data, path)  # raises the precise error
    rec = _assemble(parsed, path)
    finite = rec.xyz[np.isfinite(rec.xyz)]
    worst = float(np.abs(finite).max()) if finite.size else 0.0
    if worst > COORDINATE_LIMIT_M:  # a Kinect sees a few metres; this is damage
        raise SkeletonFormatError(
            path,
            None,
            f"a joint coordinate is {worst:.3g} m from the camera; valid: up to "
            f"{COORDINATE_LIMIT_M:g} m (a damaged file)",
        )
    return rec


def read_skeleton(path: str | os.PathLike[str]) -> Recording:
    """Read an NTU RGB+D ``.skeleton`` file; see :func:`parse_skeleton_text`.

    Raises:
        SkeletonFormatError: The file does not follow the format (file, line, expected).
        OSError: The file cannot be read.
    """
    with open(path, "rb") as fh:
        data = fh.read()
    return parse_skeleton_text(data, path)


def _default_ints(rec: Recording, key: str, default: int) -> np.ndarray:
    arr = rec.extra.get(key)
    if arr is None:
        return np.full((rec.n_frames, rec.n_bodies), default, dtype=np.int64)
    return np.asarray(arr)


def write_skeleton(
    path: str | os.PathLike[str], recording: Recording, *, newline: str = "\r\n"
) -> Path:
    """Write a recording in the NTU ``.skeleton`` text layout, atomically.

    Numbers are written with 7 significant digits, as the Kinect SDK files are. Fields missing
    from ``recording.extra`` are written as 0 (body tracking state 2). Within a frame, bodies
    are written in ``extra["body_slot"]`` order when present, else in body-index order.

    Args:
        path: Output file.
        recording: The recording to write.
        newline: Line terminator; NTU files use CRLF.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        InvalidParameterError: A present body has non-finite values or a tracking state
            outside 0..2.
    """
    rec = recording
    n_frames, n_bodies = rec.n_frames, rec.n_bodies
    shape = (n_frames, n_bodies, N_JOINTS)
    cols = np.zeros(shape + (_N_JOINT,), dtype=np.float64)  # (F, B, 25, 12) joint lines
    cols[..., 0:3] = rec.xyz
    for key, sl in (
        ("depth_xy", slice(3, 5)),
        ("color_xy", slice(5, 7)),
        ("orientation", slice(7, 11)),
    ):
        if key in rec.extra:
            cols[..., sl] = rec.extra[key]
    cols[..., 11] = rec.tracking
    lean = np.asarray(rec.extra.get("lean", np.zeros((n_frames, n_bodies, 2))), dtype=np.float64)
    ints = [_default_ints(rec, key, 2 if key == "body_tracking" else 0) for key in _BODY_INT_KEYS]
    present = rec.present
    bad = present[..., None, None] & ~np.isfinite(cols)
    if bad.any() or (present & ~np.isfinite(lean).all(axis=-1)).any():
        f, b = np.argwhere(bad.any(axis=(2, 3)) | (present & ~np.isfinite(lean).all(axis=-1)))[0]
        raise InvalidParameterError(
            f"cannot write {path}: body {b} has non-finite values in frame {f}"
        )
    trk = rec.tracking[present]
    if trk.size and (trk.min() < 0 or trk.max() > 2):
        raise InvalidParameterError(
            f"cannot write {path}: tracking states of present bodies must be 0, 1 or 2"
        )
    slot = rec.extra.get("body_slot")
    order_key = (
        np.asarray(slot, dtype=np.int64)
        if slot is not None
        else np.broadcast_to(np.arange(n_bodies), (n_frames, n_bodies))
    )

    nl = newline
    joint_fmt = " ".join(["%.7g"] * 11) + " %d" + nl
    body_fmt = "%d %d %d %d %d %d %d %.7g %.7g %d" + nl + f"{N_JOINTS}" + nl + joint_fmt * N_JOINTS
    ids = [int(i) for i in rec.body_ids]
    out = [f"{n_frames}{nl}"]
    for f in range(n_frames):
        bodies = np.flatnonzero(present[f])
        bodies = bodies[np.argsort(order_key[f, bodies], kind="stable")]
        out.append(f"{bodies.size}{nl}")
        for b in bodies.tolist():
            head = (
                [ids[b]]
                + [int(a[f, b]) for a in ints[:6]]
                + lean[f, b].tolist()
                + [int(ints[6][f, b])]
            )
            out.append(body_fmt % tuple(head + cols[f, b].ravel().tolist()))
    return atomic_write_text(path, "".join(out))


# --------------------------------------------------------------------------------------------
# Corpus loading with a content-addressed cache
# --------------------------------------------------------------------------------------------

# Bump when the parser's output changes so stale cache entries are not reused.
_CACHE_VERSION = 2  # 2: entries checksummed and bound to their source (irl.cache)


@dataclasses.dataclass(frozen=True)
class SkippedFile:
    """A corpus file that was not loaded.

    Attributes:
        file: The file.
        reason: Why (the parser's error message, or the OS error).
    """

    file: Path
    reason: str


@dataclasses.dataclass(frozen=True)
class CorpusResult:
    """What :func:`load_corpus` loaded.

    Attributes:
        recordings: Parsed recordings, in sorted file order.
        skipped: Files that failed to parse or read, in file order.
    """

    recordings: list[Recording]
    skipped: list[SkippedFile]


def default_cache_dir() -> Path:
    """Directory of the parsed-recording cache: :func:`irl.io.cache_dir` ``("ntu")``."""
    return _cache_root("ntu")


def _cache_file(cache_dir: Path, digest: str) -> Path:
    return cache_dir / f"{digest}.v{_CACHE_VERSION}.npz"


def _save_cached(file: Path, rec: Recording, digest: str) -> None:
    arrays = {
        "xyz": rec.xyz,
        "tracking": rec.tracking,
        "present": rec.present,
        "body_ids": rec.body_ids,
        "fps": np.float64(rec.fps),
    }
    arrays.update({f"extra__{k}": v for k, v in rec.extra.items()})
    write_arrays(file, arrays, bind=digest)  # an unwritable cache is skipped with a warning


def _load_cached(file: Path, path: Path, digest: str) -> Recording | None:
    """The cached recording of the file with SHA-256 ``digest``; None when missing or damaged
    (a damaged entry, or one copied from another file's, is removed with a warning)."""
    z = read_arrays(file, ("xyz", "tracking", "present", "body_ids", "fps"), bind=digest)
    if z is None:
        return None
    try:
        extra = {k[len("extra__") :]: z[k] for k in z if k.startswith("extra__")}
        return Recording(
            xyz=z["xyz"],
            tracking=z["tracking"],
            present=z["present"],
            body_ids=z["body_ids"],
            fps=float(z["fps"]),
            path=path,
            name=NtuName.parse(str(path)),
            extra=extra,
        )
    except Exception as exc:  # a checksummed entry of the wrong layout: re-parse
        _log.warning("ignoring corrupt cache entry %s (%s)", file, exc)
        return None


def _load_one(path: Path, cache_dir: Path | None) -> tuple[str, Any]:
    """Load one file (worker function): ("ok", Recording) or ("error", (line, expected))."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        return "error", (None, f"cannot read the file: {exc.strerror or exc}")
    entry, digest = None, ""
    if cache_dir is not None:
        digest = hashlib.sha256(data).hexdigest()
        entry = _cache_file(cache_dir, digest)
        rec = _load_cached(entry, path, digest)
        if rec is not None:
            return "ok", rec
    try:
        rec = parse_skeleton_text(data, path)
    except SkeletonFormatError as exc:
        # SkeletonFormatError does not pickle (custom __init__); send its fields instead.
        return "error", (exc.line, exc.expected)
    if entry is not None:
        _save_cached(entry, rec, digest)
    return "ok", rec


def _collect_files(
    paths_or_dir: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
) -> list[Path]:
    items = [paths_or_dir] if isinstance(paths_or_dir, (str, os.PathLike)) else list(paths_or_dir)
    files: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            files.extend(sorted(p.rglob("*.skeleton")))
        else:
            files.append(p)
    return files


def load_corpus(
    paths_or_dir: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    *,
    actions: Iterable[int] | None = None,
    strict: bool = False,
    jobs: int = 1,
    cache_dir: str | os.PathLike[str] | None | bool = None,
    progress: bool = True,
    executor: Executor | None = None,
) -> CorpusResult:
    """Parse many ``.skeleton`` files, in parallel, skipping (or raising on) bad ones.

    Parsed recordings are cached as ``.npz`` files keyed by the SHA-256 of the file content,
    so a second run over the same corpus reads the cache instead of parsing. A corrupt cache
    entry is ignored and rewritten.

    Args:
        paths_or_dir: A directory (searched recursively for ``*.skeleton``), a file, or an
            iterable of files and directories.
        actions: Keep only files whose NTU name ``SsssCcccPpppRrrrAaaa`` has one of these
            action ids (files without an NTU name are then left out). ``None`` keeps all.
        strict: Raise the first file's error (in file order) instead of skipping it.
        jobs: Worker processes; 1 parses in this process (ignored when ``executor`` is given).
        cache_dir: Cache directory; ``None`` uses :func:`default_cache_dir`, ``False``
            disables the cache.
        progress: Show a tqdm progress bar.
        executor: Where the files are parsed (:mod:`irl.executors`); default: one made from
            ``jobs``. Workers read the files by path, so they must see the same storage.

    Returns:
        The loaded recordings and the skipped files with the reason.

    Raises:
        InvalidParameterError: ``jobs`` < 1.
        SkeletonFormatError: ``strict`` and a file is malformed or unreadable.
    """
    from tqdm.auto import tqdm

    if jobs < 1:
        raise InvalidParameterError(f"jobs must be >= 1, got {jobs}")
    files = _collect_files(paths_or_dir)
    if actions is not None:
        wanted = {int(a) for a in actions}
        files = [
            f for f in files if (n := NtuName.parse(f.name)) is not None and n.action in wanted
        ]
    cache: Path | None
    if cache_dir is False:
        cache = None
    elif cache_dir is None or cache_dir is True:
        cache = default_cache_dir()
    else:
        cache = Path(cache_dir)
    if cache is not None:
        try:
            cache.mkdir(parents=True, exist_ok=True)
        except OSError as exc:  # a cache only saves time: go on without it
            _log.warning("cannot use the parse cache %s (%s); parsing without it", cache, exc)
            cache = None

    bar = tqdm(total=len(files), desc="NTU skeletons", unit="file", disable=not progress)
    try:
        with contextlib.ExitStack() as stack:
            if executor is None:
                executor = stack.enter_context(open_executor(jobs=min(jobs, max(len(files), 1))))
            outcomes = fan_out(
                executor,
                functools.partial(_load_one, cache_dir=cache),
                files,
                on_done=lambda i, o: bar.update(),
            )
    finally:
        bar.close()
    results: list[tuple[str, Any]] = [
        o.value if o.ok and o.value is not None else ("error", (None, f"not loaded: {o.error}"))
        for o in outcomes
    ]
    if strict:
        for i, res in enumerate(results):
            if res[0] == "error":
                line, expected = res[1]
                raise SkeletonFormatError(files[i], line, expected)

    recordings: list[Recording] = []
    skipped: list[SkippedFile] = []
    for f, res in zip(files, results, strict=True):
        assert res is not None
        if res[0] == "ok":
            recordings.append(res[1])
        else:
            line, expected = res[1]
            skipped.append(SkippedFile(f, str(SkeletonFormatError(f, line, expected))))
    return CorpusResult(recordings=recordings, skipped=skipped)
