"""Output paths are checked before any work: a run that cannot write its results fails at once.

:data:`OUTPUTS` lists, per command, the options that name an output and whether each is a
directory or a file. :func:`check_outputs` (called by the CLI after parsing, before the
command runs) refuses, with one line naming the option and the path:

- a directory option naming an existing file, a file option naming an existing directory;
- a path under an existing *file* (``out.txt/plan``);
- a folder in which a file cannot be created (read-only, no permission): tried by creating and
  removing a probe file, which also catches read-only file systems and root squash.

Nothing is created by the check (a missing directory is created later by the writer).
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from mjcost.errors import InvalidParameterError

__all__ = ["OUTPUTS", "check_outputs", "output_problem"]

#: command -> {argparse dest: "dir" | "file"}.
OUTPUTS: dict[str, dict[str, str]] = {
    "demo": {"out": "dir"},
    "run": {"out": "dir"},
    "gridworld": {"out": "dir"},
    "synth": {"out_dir": "dir"},
    "learn": {"out": "file", "plots": "dir"},
    "plan": {"out": "dir"},
    "validate": {"out": "dir"},
    "render": {"out": "file"},
    "stream": {"out": "dir", "video": "file"},
    "export": {"mesh": "file", "mjcf": "file", "spheres": "file"},
}


def _can_create_in(folder: Path) -> bool:
    try:
        with tempfile.TemporaryFile(dir=folder, prefix=".mjcost-probe-"):
            return True
    except OSError:
        return False


def output_problem(path: str | os.PathLike[str], kind: str) -> str | None:
    """Why ``path`` cannot be written as a ``kind`` (``"dir"`` or ``"file"``); None when it can."""
    p = Path(path).expanduser()
    if p.exists():
        if kind == "dir" and not p.is_dir():
            return f"{p} is an existing file; give a directory"
        if kind == "file" and p.is_dir():
            return f"{p} is a directory; give a file name"
        folder = p if kind == "dir" else p.parent
    else:
        folder = p.parent
        while not folder.exists() and folder != folder.parent:
            folder = folder.parent
        if not folder.is_dir():
            return f"{folder} is a file, so {p} cannot be created under it"
    if not _can_create_in(folder.resolve()):
        return f"cannot create files in {folder.resolve()} (read-only or no permission)"
    return None


def check_outputs(args: argparse.Namespace) -> None:
    """Check every output option of ``args.command`` (see :data:`OUTPUTS`).

    Raises:
        InvalidParameterError: An output path cannot be written; the message names the option.
    """
    for dest, kind in OUTPUTS.get(str(getattr(args, "command", "")), {}).items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        problem = output_problem(value, kind)
        if problem is not None:
            flag = dest.upper() if dest == "out_dir" else f"--{dest.replace('_', '-')}"
            raise InvalidParameterError(f"{flag}: {problem}")
