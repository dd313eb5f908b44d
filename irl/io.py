"""Atomic file output: results are written to a temporary file and renamed into place.

A crash or a bad input never leaves a half-written output behind, and never destroys the
previous version of a file.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import socket
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "cache_dir",
    "atomic_path",
    "remove_stale_temporaries",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_write_json",
]


def cache_dir(name: str) -> Path:
    """The folder of one of mjcost's on-disk caches (parsed recordings, SDFs, learned radii).

    ``$MJCOST_CACHE_DIR/<name>`` when the variable is set, else ``$XDG_CACHE_HOME/mjcost/<name>``,
    else ``~/.cache/mjcost/<name>``.
    """
    root = os.environ.get("MJCOST_CACHE_DIR")
    if root:
        return Path(root).expanduser() / name
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "mjcost" / name


def _owner() -> str:
    """``host-pid`` of this process: a temporary file names its writer (see below)."""
    host = re.sub(r"[^A-Za-z0-9_.]", "_", socket.gethostname())[:40] or "host"
    return f"{host}-{os.getpid()}"


_TEMP_RE = re.compile(r"^\..*\.~(?P<host>[A-Za-z0-9_.]+)-(?P<pid>\d+)~\.")
#: [s] A temporary file of another host is stale when untouched this long.
STALE_FOREIGN_S = 24 * 3600.0


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's live process
    return True


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files of :func:`atomic_path` whose writer is gone (killed).

    A temporary file names its writer (``.<stem>.~host-pid~.XXXX<suffix>``): one of this host
    whose process no longer runs is stale; one of another host is stale after
    :data:`STALE_FOREIGN_S` untouched. Live writers (a concurrent run) are left alone.
    Returns the files removed.
    """
    removed: list[Path] = []
    root = Path(folder)
    if not root.is_dir():
        return removed
    here = _owner().rsplit("-", 1)[0]
    for f in root.rglob(".*"):
        m = _TEMP_RE.match(f.name)
        if m is None or not f.is_file():
            continue
        try:
            if m["host"] == here:
                stale = not _alive(int(m["pid"]))
            else:
                stale = time.time() - f.stat().st_mtime > STALE_FOREIGN_S
            if stale:
                f.unlink()
                removed.append(f)
        except OSError:
            continue
    return removed


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    The temporary file keeps ``path``'s suffix (or ``suffix``) so writers that infer the format
    from the extension (matplotlib, imageio, numpy) still work.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.stem}.~{_owner()}~.",
        suffix=suffix if suffix is not None else target.suffix,
        dir=target.parent,
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates 0600 files; give the output the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, target)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and return the path."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically and return the path."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically and return the path."""
    return atomic_write_text(
        path, json.dumps(obj, indent=2, sort_keys=False, allow_nan=False) + "\n"
    )
