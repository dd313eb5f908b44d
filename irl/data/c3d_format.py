"""C3D files (optical motion capture: Vicon, OptiTrack, Qualisys) in and out.

Read and written with the ``c3d`` package (pure Python, numpy only; it reads and writes).
A two-person C3D holds both people's markers, labelled ``Subject:Marker`` (as Vicon Nexus
writes them); unlabelled markers (``*12``, no subject prefix) are ignored. Each subject becomes
a body of the :class:`irl.data.recording.Recording`; each Kinect joint of it is the mean of the
markers the mapping gives it (:class:`irl.data.formats.DataFormat`, preset ``plug-in-gait``), valid
in a frame only when all of those markers are. A marker is missing in a frame when its
residual is negative, its coordinates are not finite, or all zero: such frames are invalid for
that joint, never interpolated. Coordinates are scaled from POINT:UNITS (usually mm) and turned
from the lab's up axis (usually z) into the Recording frame (m, +Y up); the frame rate
(POINT:RATE, typically 100-240 Hz) is kept.
"""

from __future__ import annotations

import logging
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from irl.data.formats import AUTO, DataFormat
from irl.data.recording import (
    JOINT_NAMES,
    N_JOINTS,
    UNITS,
    Recording,
    joint_index,
    to_camera_frame,
)
from irl.errors import SkeletonFormatError
from irl.io import atomic_path
from irl.ranges import COORDINATE_LIMIT_M, RATE_HZ

__all__ = ["read_c3d", "read_c3d_points", "write_c3d"]

_log = logging.getLogger(__name__)

# Spellings of POINT:UNITS -> our unit names.
_UNIT_NAMES = {"mm": "mm", "millimeters": "mm", "cm": "cm", "m": "m", "meters": "m"}


def read_c3d_points(path: str | os.PathLike[str]) -> tuple[list[str], np.ndarray, float, str]:
    """The raw points of a C3D file.

    Returns:
        labels (M,), points (F, M, 4) = x, y, z, residual in the file's units, the point
        rate [Hz] and POINT:UNITS as written (may be empty).

    Raises:
        SkeletonFormatError: Not a C3D file, truncated, or without points.
    """
    import c3d

    p = Path(path)
    fh = open(p, "rb")  # a missing or unreadable file is the caller's OSError
    try:
        with fh, warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "No analog data found in file."
            reader = c3d.Reader(fh)
            _check_header(p, reader, p.stat().st_size)
            labels = [str(x).strip() for x in reader.point_labels]
            rate = float(reader.point_rate)
            _check_rate(p, rate)
            expected = int(reader.frame_count)
            try:
                units = reader.get("POINT:UNITS").string_value.strip()
            except (AttributeError, KeyError, ValueError, TypeError):
                units = ""
            frames = [pts[:, :4].astype(np.float64) for _, pts, _ in reader.read_frames()]
    except SkeletonFormatError:
        raise
    except Exception as exc:  # c3d raises struct.error, ValueError, OSError (seek), ...
        raise SkeletonFormatError(
            p, None, f"not a readable C3D file ({type(exc).__name__}: {exc}); is it truncated?"
        ) from None
    if not labels:
        raise SkeletonFormatError(p, None, "the C3D file has no point (marker) labels")
    if len(frames) != expected:
        raise SkeletonFormatError(
            p, None, f"truncated C3D: the header has {expected} frames, the file {len(frames)}"
        )
    if not frames:
        raise SkeletonFormatError(p, None, "the C3D file has no frames")
    return labels, np.stack(frames), rate, units


def _check_rate(p: Path, rate: float) -> None:
    if not RATE_HZ.contains(rate):
        raise SkeletonFormatError(
            p, None, f"POINT:RATE = {rate!r} Hz is out of range; valid: {RATE_HZ.describe()}"
        )


def _check_header(p: Path, reader: object, size: int) -> None:
    """Reject block pointers and a scale the format cannot mean (before reading any frame)."""
    header = getattr(reader, "header", None)
    param = int(getattr(header, "parameter_block", 2))
    data = int(getattr(header, "data_block", 0))
    if not param < data <= size // 512 + 1:
        raise SkeletonFormatError(
            p,
            None,
            f"header data-start block = {data} is out of range; valid: {param + 1} to "
            f"{size // 512 + 1} (after the parameter section, inside the file)",
        )
    scale = float(getattr(reader, "point_scale", 1.0))
    if not (np.isfinite(scale) and 0 < abs(scale) <= 1e6):
        raise SkeletonFormatError(
            p, None, f"POINT:SCALE = {scale!r} is out of range; valid: 0 < |scale| <= 1e6"
        )
    first, last = int(getattr(reader, "first_frame", 1)), int(getattr(reader, "last_frame", 1))
    if last < first:
        raise SkeletonFormatError(
            p, None, f"header last frame {last} is before its first frame {first}"
        )


def _check_coordinates(p: Path, xyz: np.ndarray) -> None:
    """A joint farther than :data:`irl.ranges.COORDINATE_LIMIT_M` from the origin is damage."""
    finite = xyz[np.isfinite(xyz)]
    worst = float(np.abs(finite).max()) if finite.size else 0.0
    if worst > COORDINATE_LIMIT_M:
        raise SkeletonFormatError(
            p,
            None,
            f"a joint coordinate is {worst:.3g} m from the origin; valid: up to "
            f"{COORDINATE_LIMIT_M:g} m (a damaged file, or wrong POINT:UNITS / POINT:SCALE)",
        )


def _subjects(labels: Sequence[str]) -> dict[str, dict[str, int]]:
    """Subject -> marker -> column, from ``Subject:Marker`` labels (others ignored)."""
    out: dict[str, dict[str, int]] = {}
    for i, label in enumerate(labels):
        subject, sep, marker = label.partition(":")
        if not sep or not subject or not marker or label.startswith("*"):
            continue
        out.setdefault(subject, {})[marker] = i
    return out


def read_c3d(path: str | os.PathLike[str], data: DataFormat | None = None) -> Recording:
    """Read a two-person C3D file into a :class:`Recording` (see the module docstring).

    Args:
        path: The file.
        data: Mapping, units and up axis (default: Plug-in Gait, POINT:UNITS, z up).

    Raises:
        SkeletonFormatError: Malformed or truncated file, fewer than two subjects, unknown
            subjects, or a subject without the mapped markers (the message lists the subjects
            or markers the file has).
    """
    data = DataFormat() if data is None else data
    p = Path(path)
    labels, points, rate, file_units = read_c3d_points(p)
    _, units, up = data.resolved("c3d")
    if units == AUTO:
        key = file_units.lower()
        if key and key not in _UNIT_NAMES:
            raise SkeletonFormatError(
                p,
                None,
                f"POINT:UNITS is {file_units!r}, which is not one of {', '.join(_UNIT_NAMES)}; "
                f"set units to one of {', '.join(UNITS)}",
            )
        units = _UNIT_NAMES.get(key, "mm")  # C3D's default unit
    found = _subjects(labels)
    if data.subjects:
        missing = [s for s in data.subjects if s not in found]
        if missing:
            raise SkeletonFormatError(
                p,
                None,
                f"no subject {missing[0]!r}; subjects in the file: "
                + (", ".join(found) or "(none: labels have no Subject: prefix)"),
            )
        chosen = list(data.subjects)
    else:
        chosen = list(found)
    if len(chosen) < 2:
        raise SkeletonFormatError(
            p,
            None,
            f"expected two people (marker labels Subject:Marker), found subjects "
            f"{chosen or '(none)'}; labels in the file: {', '.join(labels[:40])}",
        )
    table = data.joint_map("c3d")
    explicit = {JOINT_NAMES[joint_index(k)] for k in data.joints}
    explicit |= {"HandRight"} if data.end_effector else set()
    xyz_all = points[..., :3]  # (F, M, 3) file units
    resid = points[..., 3]
    marker_ok = (resid >= 0) & np.all(np.isfinite(xyz_all), axis=-1) & np.any(xyz_all != 0, axis=-1)
    n_f, n_b = points.shape[0], len(chosen)
    out = np.full((n_f, n_b, N_JOINTS, 3), np.nan)
    good = np.zeros((n_f, n_b, N_JOINTS), dtype=bool)
    for b, subject in enumerate(chosen):
        markers = found[subject]
        for joint, names in table.items():
            j = JOINT_NAMES.index(joint)
            idx = [markers.get(n) for n in names]
            if any(c is None for c in idx):
                absent = [n for n, c in zip(names, idx, strict=True) if c is None]
                if joint in explicit or joint == "HandRight":
                    what = "end effector" if j == 11 else f"joint {joint}"
                    raise SkeletonFormatError(
                        p,
                        None,
                        f"subject {subject!r} has no marker {absent[0]!r} (mapped to its "
                        f"{what}); its markers: {', '.join(markers)}",
                    )
                _log.debug("%s: subject %s lacks %s; %s left invalid", p, subject, absent, joint)
                continue
            cols = [int(c) for c in idx if c is not None]
            ok = marker_ok[:, cols].all(axis=1)
            out[:, b, j] = xyz_all[:, cols].mean(axis=1)
            good[:, b, j] = ok
    out = to_camera_frame(out, units=units, up=up)
    out[~good] = np.nan
    _check_coordinates(p, out)
    return Recording.from_tracked(out, good, fps=rate, path=p)


def write_c3d(
    path: str | os.PathLike[str],
    labels: Sequence[str],
    points: npt.ArrayLike,
    valid: npt.ArrayLike,
    *,
    rate: float,
    units: str = "mm",
    rng: np.random.Generator | None = None,
) -> Path:
    """Write markers to a C3D file (float format), atomically.

    Args:
        path: Output file.
        labels: (M,) marker labels, e.g. ``"P1:RFIN"``.
        points: (F, M, 3) marker positions in ``units``.
        valid: (F, M) bool; invalid markers are written with residual -1 and zero coordinates.
        rate: [Hz] point rate.
        units: POINT:UNITS (``mm``, ``cm`` or ``m``).
        rng: Draws the residuals of valid markers (0.3-1.5 in ``units``); fixed 1.0 when None.

    Returns:
        The path written.
    """
    import c3d

    pts = np.asarray(points, dtype=np.float64)
    ok = np.asarray(valid, dtype=bool) & np.all(np.isfinite(pts), axis=-1)
    n_f, n_m = ok.shape
    resid = np.ones((n_f, n_m)) if rng is None else rng.uniform(0.3, 1.5, size=(n_f, n_m))
    frames = np.zeros((n_f, n_m, 5), dtype=np.float32)
    frames[..., :3] = np.where(ok[..., None], pts, 0.0)
    frames[..., 3] = np.where(ok, resid, -1.0)
    writer = c3d.Writer(point_rate=float(rate), point_units=f"{units:<4s}")
    writer.set_point_labels(list(labels))
    empty = np.zeros((0, 0), dtype=np.float32)
    writer.add_frames([(frames[f], empty) for f in range(n_f)])
    p = Path(path)
    with atomic_path(p) as tmp, open(tmp, "wb") as fh, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "No analog data found in file."
        writer.write(fh)
    return p
