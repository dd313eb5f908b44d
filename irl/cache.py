"""Checked cache entries: written with a checksum, verified on read, never trusted, never fatal.

Every on-disk cache of mjcost (parsed recordings, static SDFs, learned radii) stores its entries
through these four functions. An entry holds its own SHA-256 over its content, so a truncated
file, a flipped byte or a hand-edited value is detected on read: the entry is reported with a
warning, removed and rebuilt by the caller. A cache that cannot be written (read-only,
``MJCOST_CACHE_DIR`` a file, a full disk) is skipped with a warning: a cache only saves time.
Callers key entries by the content they depend on and store that key inside the entry too
(``bind``), so an entry copied under another entry's name is refused.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from irl.io import atomic_path, atomic_write_text

__all__ = ["read_arrays", "write_arrays", "read_json", "write_json"]

_log = logging.getLogger(__name__)
_SUM = "__sha256__"
_BIND = "__bind__"


def _digest(arrays: Mapping[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(arrays):
        a = np.ascontiguousarray(arrays[key])
        h.update(f"{key}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _drop(path: Path, why: str) -> None:
    _log.warning("ignoring corrupt cache entry %s (%s); rebuilding it", path, why)
    try:
        path.unlink()
    except OSError:
        pass


def write_arrays(path: str | os.PathLike[str], arrays: Mapping[str, Any], *, bind: str) -> bool:
    """Store ``arrays`` (an ``.npz``) with their checksum and ``bind`` (the entry's key).

    Returns whether the entry was written (False, with a warning, when the cache is unwritable).
    """
    p = Path(path)
    data = {k: np.asarray(v) for k, v in arrays.items()}
    data[_BIND] = np.frombuffer(bind.encode(), dtype=np.uint8)
    data[_SUM] = np.frombuffer(_digest(data).encode(), dtype=np.uint8)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(p) as tmp:
            np.savez(tmp, **data)  # type: ignore[arg-type]  # the stubs read **data as allow_pickle
    except OSError as exc:
        _log.warning("cannot write cache entry %s (%s); continuing without it", p, exc)
        return False
    return True


def read_arrays(
    path: str | os.PathLike[str], keys: Sequence[str], *, bind: str
) -> dict[str, np.ndarray] | None:
    """The arrays of an entry written by :func:`write_arrays`, or None (missing or damaged).

    A damaged entry (unreadable zip, a missing key, a checksum or ``bind`` mismatch) is logged,
    removed and reported as None, so the caller rebuilds it.
    """
    p = Path(path)
    if not p.is_file():
        return None
    try:
        # Our own handle: np.load leaks its file when the zip is damaged.
        with open(p, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:  # BadZipFile, OSError, ValueError, EOFError, zlib.error, ...
        _drop(p, f"{type(exc).__name__}: {exc}")
        return None
    stored = data.pop(_SUM, None)
    if stored is None or bytes(stored.astype(np.uint8)).decode(errors="replace") != _digest(data):
        _drop(p, "checksum mismatch")
        return None
    if (
        bytes(data.pop(_BIND, np.zeros(0, np.uint8)).astype(np.uint8)).decode(errors="replace")
        != bind
    ):
        _drop(p, "the entry belongs to other content")
        return None
    missing = [k for k in keys if k not in data]
    if missing:
        _drop(p, f"no {missing[0]!r}")
        return None
    return data


def write_json(path: str | os.PathLike[str], obj: Any, *, bind: str) -> bool:
    """Store a JSON value with its checksum and ``bind``; False (warned) when unwritable."""
    body = json.dumps(obj, sort_keys=True, allow_nan=False)
    text = json.dumps(
        {
            "sha256": hashlib.sha256(f"{bind}|{body}".encode()).hexdigest(),
            "bind": bind,
            "data": obj,
        },
        indent=1,
        allow_nan=False,
    )
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(p, text + "\n")
    except OSError as exc:
        _log.warning("cannot write cache entry %s (%s); continuing without it", p, exc)
        return False
    return True


def read_json(path: str | os.PathLike[str], *, bind: str) -> Any | None:
    """The value of an entry written by :func:`write_json`, or None (missing or damaged)."""
    p = Path(path)
    if not p.is_file():
        return None
    try:
        wrapper = json.loads(p.read_bytes().decode("utf-8"))
        obj, stored = wrapper["data"], wrapper["sha256"]
        body = json.dumps(obj, sort_keys=True, allow_nan=False)
        ok = stored == hashlib.sha256(f"{bind}|{body}".encode()).hexdigest()
    except Exception as exc:  # undecodable bytes, not JSON, not our layout, NaN in it, ...
        _drop(p, f"{type(exc).__name__}: {exc}")
        return None
    if not ok:
        _drop(p, "checksum mismatch (edited or written for other content)")
        return None
    return obj
