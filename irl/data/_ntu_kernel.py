"""Numba kernel of the NTU reader's token scan (optional; ``irl.data._ntu_fast._scan_numpy`` is the reference).

One compiled pass over the bytes finds the tokens and converts the ones the vectorised fast path
converts, by the same rules (tests compare the two on valid files and on random bytes):

* a decimal of at most 16 characters besides an optional leading sign, at most one dot, at
  least one digit, and at most 2**53 when read as digits with the dot as a 0: its value is
  ``M / 10**r`` (M the digits without the dot, r the digits after the dot), one correctly
  rounded division, the same double as ``float()``; the sign is applied last ("-0" is -0.0);
* an integer of 17-19 digits (bodyIDs) that fits in int64: exact, also as an int64.

Everything else is left to the per-token rules of :mod:`irl.data._ntu_fast` (``ok`` is False). On files of
real NTU size (~300 KB) the numpy version streams each of some 40 temporaries through memory
once per operation; this kernel reads each byte once.
"""

from __future__ import annotations

import functools
import importlib.util

import numpy as np

#: numba is a declared dependency, but the numpy path must keep working without it. It is
#: imported at the first scan, so reading or writing a file does not pay for it otherwise.
AVAILABLE = importlib.util.find_spec("numba") is not None

__all__ = ["AVAILABLE", "scan_tokens"]

#: 10**r for r digits after the dot (exact doubles).
SCALE = np.array([10.0**r for r in range(17)])
_LIMIT_53 = 2**53
_INT64_MAX = 2**63 - 1


def _scan_tokens(raw, scale):  # pragma: no cover - compiled
    n = raw.size
    cap = n // 2 + 1  # tokens are separated: at most one per two bytes (+1)
    starts = np.empty(cap, np.int64)
    ends = np.empty(cap, np.int64)
    values = np.empty(cap, np.float64)
    ok = np.empty(cap, np.bool_)
    is_int = np.empty(cap, np.bool_)
    exact = np.empty(cap, np.int64)
    exact_ok = np.empty(cap, np.bool_)
    limit53 = np.uint64(_LIMIT_53)
    int64_max = np.uint64(_INT64_MAX)
    ten = np.uint64(10)
    k = 0
    i = 0
    while i < n:
        c = raw[i]
        if c == 32 or (c >= 9 and c <= 13):  # the 6 ASCII spaces separate tokens
            i += 1
            continue
        s = i
        while i < n:
            c = raw[i]
            if c == 32 or (c >= 9 and c <= 13):
                break
            i += 1
        e = i
        starts[k] = s
        ends[k] = e
        j = s
        neg = raw[s] == 45  # '-'
        if neg or raw[s] == 43:  # '+'
            j += 1
        n_chars = e - j
        values[k] = 0.0
        ok[k] = is_int[k] = exact_ok[k] = False
        exact[k] = 0
        w0 = max(j, e - 16)  # the last 16 characters at most
        n_dots = 0
        dot = -1
        all_digits = True
        mant = np.uint64(0)  # window digits, the dot read as a 0
        whole = np.uint64(0)  # window digits without the dot
        for p in range(w0, e):
            c = raw[p]
            if c == 46:
                n_dots += 1
                dot = p
                mant = mant * ten
            elif c >= 48 and c <= 57:
                d = np.uint64(c - 48)
                mant = mant * ten + d
                whole = whole * ten + d
            else:
                all_digits = False
        has_dot = n_dots > 0
        digits = all_digits and n_dots <= 1 and n_chars > (1 if has_dot else 0)
        if digits and n_chars <= 16:
            if mant <= limit53:
                r = e - 1 - dot if has_dot else 0
                v = np.float64(whole) / scale[r]
                values[k] = -v if neg else v
                ok[k] = True
                is_int[k] = not has_dot
        elif digits and not has_dot and n_chars <= 19:  # 17-19 digit integer
            head = np.uint64(0)
            good = True
            for p in range(j, w0):
                c = raw[p]
                if c < 48 or c > 57:
                    good = False
                    break
                head = head * ten + np.uint64(c - 48)
            if good:
                total = head * np.uint64(10**16) + mant  # < 10**19 < 2**64
                if total <= int64_max:
                    value = np.int64(total)
                    if neg:
                        value = -value
                    values[k] = np.float64(value)
                    exact[k] = value
                    ok[k] = True
                    is_int[k] = True
                    exact_ok[k] = True
        k += 1
    return starts[:k], ends[:k], values[:k], ok[:k], is_int[:k], exact[:k], exact_ok[:k]


@functools.cache
def _compiled():  # the kernel, compiled (or loaded from numba's cache) once per process
    import numba

    return numba.njit(cache=True, nogil=True)(_scan_tokens)


def scan_tokens(data: bytes) -> tuple[np.ndarray, ...]:
    """Tokens of ``data``: (starts, ends, values, ok, is_int, exact, exact_ok), each (N,).

    Needs numba (callers check :data:`AVAILABLE`).
    """
    return _compiled()(np.frombuffer(data, dtype=np.uint8), SCALE)
