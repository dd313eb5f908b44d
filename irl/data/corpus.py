"""One corpus loader for every recording format: collect the files, parse them, report the rest.

:func:`load_recordings` is what ``mjcost learn``, the task runner (:mod:`mjcost.app.runner`) and
the benchmarks read a corpus with, whatever its format (:mod:`irl.data.formats`):

1. **collect** (:func:`collect_files`): a directory is searched recursively for the format's
   extensions (every known one with ``format = "auto"``; a ROS 2 bag directory is one recording),
   files are kept as given;
2. **group** per format (:func:`irl.data.formats.format_of`), keep the wanted NTU actions
   (:func:`keep_actions`) and pair the BVH files of a demonstration (:func:`pair_files`);
3. **parse**: NTU ``.skeleton`` files on the executor (``jobs`` worker processes, or one given),
   through the parse cache; C3D files, ROS bags and BVH pairs here, one recording each
   (:func:`read_recording`);
4. **report**: a bad file is skipped with the reason (:class:`SkippedFile`), or raises with
   ``strict``.

The parse cache holds one ``.npz`` per NTU file, keyed by the SHA-256 of its content and written
through :mod:`irl.cache` (checksummed and bound to that content): a damaged entry, or one copied
under another file's name, is removed with a warning and the file parsed again.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import logging
import os
import re
from collections.abc import Iterable, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from irl.cache import read_arrays, write_arrays
from irl.data.bvh_format import read_bvh_pair
from irl.data.c3d_format import read_c3d
from irl.data.formats import AUTO, EXTENSIONS, DataFormat, format_of
from irl.data.ntu import parse_skeleton_text, read_skeleton
from irl.data.recording import NtuName, Recording
from irl.data.resample import resample_recording
from irl.data.rosbag_format import read_rosbag
from irl.errors import InvalidParameterError, MjcostError, SkeletonFormatError
from irl.executors import fan_out, open_executor
from irl.io import cache_dir as _cache_root

__all__ = [
    "CorpusResult",
    "SkippedFile",
    "collect_files",
    "default_cache_dir",
    "keep_actions",
    "load_corpus",
    "load_recordings",
    "pair_files",
    "read_recording",
]

_log = logging.getLogger(__name__)

# Bump when the parser's output changes so stale cache entries are not reused.
_CACHE_VERSION = 2  # 2: entries checksummed and bound to their source (irl.cache)

_Paths = str | os.PathLike[str] | Iterable[str | os.PathLike[str]]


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
    """What :func:`load_recordings` (or :func:`load_corpus`) loaded.

    Attributes:
        recordings: Parsed recordings: NTU files in sorted file order, then C3D files and ROS
            bags, then BVH pairs.
        skipped: Files that failed to parse or read, in file order.
    """

    recordings: list[Recording]
    skipped: list[SkippedFile]


# --------------------------------------------------------------------------------------------
# Collecting and grouping the files
# --------------------------------------------------------------------------------------------


def collect_files(paths_or_dir: _Paths, data: DataFormat | None = None) -> list[Path]:
    """Recording files: directories are searched recursively for the format's extension (every
    known extension with ``format = "auto"``); files are kept as given. Sorted per directory."""
    items = [paths_or_dir] if isinstance(paths_or_dir, (str, os.PathLike)) else list(paths_or_dir)
    fmt = AUTO if data is None else data.format
    exts = {e for e, f in EXTENSIONS.items() if fmt in (AUTO, f)}
    files: list[Path] = []
    bags = fmt in (AUTO, "rosbag")
    for item in items:
        p = Path(item)
        if bags and (p / "metadata.yaml").is_file():
            files.append(p)  # a ROS 2 bag directory is one recording
        elif p.is_dir():
            walk = list(p.rglob("*"))  # one walk of the tree
            found = sorted(f for f in walk if f.suffix.lower() in exts)
            if bags:  # a bag directory stands for its storage files
                roots = {f.parent for f in walk if f.name == "metadata.yaml"}
                found = sorted({*roots, *(f for f in found if f.parent not in roots)})
            files.extend(found)
        else:
            files.append(p)
    return files


def keep_actions(files: Iterable[Path], actions: Iterable[int] | None) -> list[Path]:
    """The files whose NTU name ``SsssCcccPpppRrrrAaaa`` has one of ``actions`` (files without an
    NTU name are then left out); all of them when ``actions`` is None."""
    if actions is None:
        return list(files)
    wanted = {int(a) for a in actions}
    return [f for f in files if (n := NtuName.parse(f.name)) is not None and n.action in wanted]


def _rule_regex(rule: str) -> re.Pattern[str]:
    parts = re.split(r"(\{demo\}|\{person\})", rule)
    body = "".join(
        "(?P<demo>.+)"
        if p == "{demo}"
        else "(?P<person>[^/\\\\]+?)"
        if p == "{person}"
        else re.escape(p)
        for p in parts
    )
    return re.compile(f"^{body}$")


def pair_files(
    files: Sequence[Path], data: DataFormat
) -> tuple[list[tuple[Path, Path]], list[tuple[Path, str]]]:
    """Group BVH files into demonstrations of two people.

    With ``data.pairs`` the pairs are those (files not listed are left out); otherwise files
    whose names match ``data.pair_rule`` with the same ``{demo}`` form a pair, ordered by
    ``{person}``.

    Returns:
        The pairs (first file first), and the files that could not be paired, with the reason.
    """
    if data.pairs:
        return [(Path(a), Path(b)) for a, b in data.pairs], []
    rx = _rule_regex(data.pair_rule)
    groups: dict[tuple[Path, str], list[tuple[str, Path]]] = {}
    bad: list[tuple[Path, str]] = []
    for f in files:
        m = rx.match(f.name)
        if m is None:
            bad.append((f, f"file name does not match the BVH pair rule {data.pair_rule!r}"))
            continue
        groups.setdefault((f.parent, m["demo"]), []).append((m["person"], f))
    pairs: list[tuple[Path, Path]] = []
    for (_, demo), members in sorted(groups.items()):
        members.sort()
        if len(members) != 2:
            names = ", ".join(p.name for _, p in members)
            for _, p in members:
                bad.append(
                    (
                        p,
                        f"demonstration {demo!r} has {len(members)} BVH file(s) ({names}); "
                        f"a pair needs exactly 2 under the rule {data.pair_rule!r}",
                    )
                )
            continue
        pairs.append((members[0][1], members[1][1]))
    return pairs, bad


# --------------------------------------------------------------------------------------------
# Reading one recording
# --------------------------------------------------------------------------------------------


def read_recording(
    path: str | os.PathLike[str],
    data: DataFormat | None = None,
    *,
    partner: str | os.PathLike[str] | None = None,
) -> Recording:
    """Read one recording in any format (a BVH demonstration: its first file and ``partner``;
    without ``partner`` it is found by ``data.pairs`` or ``data.pair_rule``).

    Raises:
        SkeletonFormatError: The file is malformed or does not have the mapped markers.
        InvalidParameterError: Unknown format or no partner file for a BVH.
    """
    data = DataFormat() if data is None else data
    p = Path(path)
    fmt = format_of(p, data)
    if fmt == "ntu":
        return read_skeleton(p)
    if fmt == "c3d":
        return read_c3d(p, data)
    if fmt == "rosbag":
        return read_rosbag(p, data)
    if partner is None:
        partner = _partner(p, data)
    return read_bvh_pair(p, Path(partner), data)


def _partner(path: Path, data: DataFormat) -> Path:
    for a, b in data.pairs:
        for x, y in ((a, b), (b, a)):
            if Path(x).resolve() == path.resolve():
                return Path(y)
    pairs, _ = pair_files(collect_files(path.parent, dataclasses.replace(data, format="bvh")), data)
    for pa, pb in pairs:
        if pa.resolve() == path.resolve():
            return pb
        if pb.resolve() == path.resolve():
            return pa
    raise InvalidParameterError(
        f"{path}: no partner BVH file (the other person of the demonstration) under the rule "
        f"{data.pair_rule!r} in {path.parent}; name the pair per the rule or list it in pairs"
    )


# --------------------------------------------------------------------------------------------
# The parse cache of NTU files
# --------------------------------------------------------------------------------------------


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


def _cache_of(cache_dir: str | os.PathLike[str] | None | bool) -> Path | None:
    """The usable cache directory (None: disabled, or it cannot be made: warned)."""
    if cache_dir is False:
        return None
    cache = default_cache_dir() if cache_dir is None or cache_dir is True else Path(cache_dir)
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a cache only saves time: go on without it
        _log.warning("cannot use the parse cache %s (%s); parsing without it", cache, exc)
        return None
    return cache


def _load_ntu_file(path: Path, cache_dir: Path | None) -> tuple[str, Any]:
    """Load one NTU file (worker function): ("ok", Recording) or ("error", (line, expected))."""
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


def _parse_ntu(
    files: list[Path],
    *,
    strict: bool,
    jobs: int,
    cache_dir: str | os.PathLike[str] | None | bool,
    progress: bool,
    executor: Executor | None,
) -> CorpusResult:
    """Parse NTU files on the executor, through the cache; in file order."""
    from tqdm.auto import tqdm

    cache = _cache_of(cache_dir)
    bar = tqdm(total=len(files), desc="NTU skeletons", unit="file", disable=not progress)
    try:
        with contextlib.ExitStack() as stack:
            if executor is None:
                executor = stack.enter_context(open_executor(jobs=min(jobs, max(len(files), 1))))
            outcomes = fan_out(
                executor,
                functools.partial(_load_ntu_file, cache_dir=cache),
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
        if res[0] == "ok":
            recordings.append(res[1])
        else:
            line, expected = res[1]
            skipped.append(SkippedFile(f, str(SkeletonFormatError(f, line, expected))))
    return CorpusResult(recordings=recordings, skipped=skipped)


# --------------------------------------------------------------------------------------------
# The loader
# --------------------------------------------------------------------------------------------


def load_recordings(
    paths_or_dir: _Paths,
    data: DataFormat | None = None,
    *,
    actions: Iterable[int] | None = None,
    strict: bool = False,
    jobs: int = 1,
    cache_dir: str | os.PathLike[str] | None | bool = None,
    progress: bool = True,
    rate: float | None = None,
    executor: Executor | None = None,
) -> CorpusResult:
    """Load a corpus in any format (see the module docstring), skipping or raising on bad files.

    Args:
        paths_or_dir: Directory (searched recursively), files, or both.
        data: Format and mapping (default: by extension, the presets).
        actions: Keep only recordings whose file name has one of these NTU action ids
            (:func:`keep_actions`); None keeps all.
        strict: Raise on the first bad file (NTU files: the first in file order).
        jobs: Worker processes that parse the NTU files; 1 parses in this process (ignored
            when ``executor`` is given).
        cache_dir: Parse cache of the NTU files; None uses :func:`default_cache_dir`, False
            disables it.
        progress: Show a tqdm progress bar over the NTU files.
        rate: [Hz] decimate recordings faster than this to it
            (:func:`irl.data.resample.resample_recording`); None keeps every recording at its
            own rate.
        executor: Where the NTU files are parsed (:mod:`irl.executors`); default: one made from
            ``jobs``. Workers read the files by path, so they must see the same storage.

    Returns:
        The loaded recordings and the skipped files with the reason.

    Raises:
        InvalidParameterError: ``jobs`` < 1; with ``strict``, a file of unknown format or an
            unpaired BVH file.
        SkeletonFormatError: ``strict`` and a file is malformed or unreadable.
    """
    if jobs < 1:
        raise InvalidParameterError(f"jobs must be >= 1, got {jobs}")
    data = DataFormat() if data is None else data
    files = collect_files(paths_or_dir, data)
    if data.pairs:
        files += [Path(f) for pair in data.pairs for f in pair if Path(f) not in files]
    by_fmt: dict[str, list[Path]] = {}
    skipped: list[SkippedFile] = []
    for f in files:
        try:
            by_fmt.setdefault(format_of(f, data), []).append(f)
        except InvalidParameterError as exc:
            if strict:
                raise
            skipped.append(SkippedFile(f, str(exc)))
    if actions is not None:
        by_fmt = {k: keep_actions(v, actions) for k, v in by_fmt.items()}
    recordings: list[Recording] = []
    if by_fmt.get("ntu"):
        res = _parse_ntu(
            by_fmt["ntu"],
            strict=strict,
            jobs=jobs,
            cache_dir=cache_dir,
            progress=progress,
            executor=executor,
        )
        recordings += res.recordings
        skipped += res.skipped
    demos: list[tuple[Path, Path | None]] = [
        (f, None) for f in by_fmt.get("c3d", []) + by_fmt.get("rosbag", [])
    ]
    if by_fmt.get("bvh"):
        pairs, bad = pair_files(by_fmt["bvh"], data)
        if bad and strict:
            raise InvalidParameterError(f"{bad[0][0]}: {bad[0][1]}")
        skipped += [SkippedFile(f, why) for f, why in bad]
        demos += [(a, b) for a, b in pairs]
    for f, partner in demos:
        try:
            recordings.append(read_recording(f, data, partner=partner))
        except (MjcostError, OSError) as exc:
            if strict:
                raise
            reason = str(exc) if isinstance(exc, MjcostError) else f"{f}: cannot read: {exc}"
            skipped.append(SkippedFile(f, reason))
    if rate is not None:
        recordings = [resample_recording(r, rate) for r in recordings]
    return CorpusResult(recordings=recordings, skipped=skipped)


def load_corpus(
    paths_or_dir: _Paths,
    *,
    actions: Iterable[int] | None = None,
    strict: bool = False,
    jobs: int = 1,
    cache_dir: str | os.PathLike[str] | None | bool = None,
    progress: bool = True,
    executor: Executor | None = None,
) -> CorpusResult:
    """Load NTU RGB+D ``.skeleton`` files: :func:`load_recordings` with ``format = "ntu"``.

    A directory is searched recursively for ``*.skeleton``; files are read as NTU whatever their
    name. Parsed recordings are cached by the SHA-256 of the file content, so a second run over
    the same corpus reads the cache instead of parsing; a damaged entry is removed and rebuilt.

    Args:
        paths_or_dir: A directory, a file, or an iterable of files and directories.
        actions: As :func:`load_recordings`.
        strict: Raise the first file's error (in file order) instead of skipping it.
        jobs: As :func:`load_recordings`.
        cache_dir: As :func:`load_recordings`.
        progress: As :func:`load_recordings`.
        executor: As :func:`load_recordings`.

    Raises:
        InvalidParameterError: ``jobs`` < 1.
        SkeletonFormatError: ``strict`` and a file is malformed or unreadable.
    """
    return load_recordings(
        paths_or_dir,
        DataFormat(format="ntu"),
        actions=actions,
        strict=strict,
        jobs=jobs,
        cache_dir=cache_dir,
        progress=progress,
        executor=executor,
    )
