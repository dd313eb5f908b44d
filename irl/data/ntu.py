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

* a vectorised fast path (:mod:`irl.data._ntu_fast`). Token boundaries come from one pass over the bytes; every token is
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
* a line-by-line reference parser (:mod:`irl.data._ntu_grammar`, with the layout), run only when the fast path finds anything it does not
  accept. It is the single source of error messages, so a malformed file always gets the
  exact 1-based line and what was expected there (and a valid file the fast path declines,
  e.g. with blanks at line starts, is still read correctly).

bodyID is parsed as a 64-bit integer (float64 merges IDs above 2**53; the Kinect IDs are
around 2**56). Bodies are indexed by bodyID in order of first appearance. A corpus of these files
(parallel, with the parse cache) is read by :func:`irl.data.corpus.load_recordings`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from irl.data._ntu_fast import _parse_fast
from irl.data._ntu_grammar import (
    _BODY_INT_COLS,
    _BODY_INT_KEYS,
    _N_BODY,
    _N_JOINT,
    BODY_FIELDS,
    JOINT_FIELDS,
    _parse_reference,
    _Parsed,
    _Reject,
)
from irl.data.recording import N_JOINTS, NtuName, Recording
from irl.errors import InvalidParameterError, SkeletonFormatError
from irl.io import atomic_write_text
from irl.ranges import COORDINATE_LIMIT_M

__all__ = [
    "BODY_FIELDS",
    "JOINT_FIELDS",
    "parse_skeleton_text",
    "read_skeleton",
    "write_skeleton",
]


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
    far = np.where(np.isfinite(rec.xyz), np.abs(rec.xyz), 0.0).max(axis=-1)  # (F, B, 25) [m]
    if far.size and far.max() > COORDINATE_LIMIT_M:  # a Kinect sees a few metres: damage
        f, b, j = (int(i) for i in np.argwhere(far > COORDINATE_LIMIT_M)[0])
        raise SkeletonFormatError(
            path,
            _joint_line(rec, f, b, j),
            f"a joint coordinate is {far[f, b, j]:.3g} m from the camera; valid: up to "
            f"{COORDINATE_LIMIT_M:g} m (a damaged file)",
        )
    return rec


def _joint_line(rec: Recording, frame: int, body: int, joint: int) -> int:
    """1-based line of ``joint`` of ``body`` in ``frame`` of a parsed file: after the frame
    count, each frame has its body count and, per body, its info line, joint count and 25 joint
    lines (the layout the parser accepted)."""
    slot = np.asarray(rec.extra["body_slot"])  # (F, B), -1 where absent
    per_frame = 1 + (slot >= 0).sum(axis=1) * (2 + N_JOINTS)  # (F,) lines
    return int(1 + per_frame[:frame].sum() + 1 + slot[frame, body] * (2 + N_JOINTS) + 2 + joint + 1)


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
