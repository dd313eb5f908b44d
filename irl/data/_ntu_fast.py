"""The vectorised fast path of the NTU reader (:mod:`irl.data.ntu`; see its docstring).

Token boundaries come from one pass over the bytes (the numba kernel :mod:`irl.data._ntu_kernel`
when installed, else :func:`_scan_numpy`); every token is converted at once with SWAR bit tricks;
the known structure turns into index arrays that gather every field, and the layout is verified,
not assumed. Anything it does not accept raises :class:`irl.data._ntu_grammar._Reject`, and the
reference parser (:mod:`irl.data._ntu_grammar`) takes over.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irl.data import _ntu_kernel
from irl.data._ntu_grammar import (
    _BODY_INT_COLS,
    _BODY_INT_OFFSETS,
    _BODY_LINE_STARTS,
    _BODY_TOKENS,
    _FLOAT_RE,
    _HUGE,
    _INT32_MAX,
    _INT64_MAX,
    _INT64_MIN,
    _INT_RE,
    _N_BODY,
    _N_JOINT,
    _Parsed,
    _Reject,
)
from irl.data.recording import N_JOINTS

#: Scan with the numba kernel (tests and benchmarks switch it off to run the numpy version).
_USE_KERNEL = _ntu_kernel.AVAILABLE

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
