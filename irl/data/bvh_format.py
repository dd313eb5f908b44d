"""BVH files (inertial suits: Xsens, Rokoko; retargeted skeletons) in and out.

Read with ``bvhio`` (its forward kinematics gives every joint's world position per frame).
A BVH file holds one person, so a two-person demonstration is a pair of files
(:func:`irl.data.corpus.pair_files`). Each file becomes one body of the
:class:`irl.data.recording.Recording`; each Kinect joint is the first joint of the mapping's
candidates (:class:`irl.data.formats.DataFormat`, preset ``mixamo``) that the file has. Units (BVH
has none: cm by default) and the up axis (y by default) are converted into the Recording frame
(m, +Y up); the frame rate (1 / Frame Time) is kept. Two files with different frame counts are
aligned at their first frame; the shorter person is absent after its last frame (nothing is
padded). Both files must have the same frame rate.

:func:`write_bvh` writes a skeleton from offsets and per-frame local rotations (root position
channels plus Z-X-Y Euler rotation channels, the common layout).
"""

from __future__ import annotations

import logging
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from irl.data.formats import DataFormat
from irl.data.recording import (
    JOINT_NAMES,
    N_JOINTS,
    Recording,
    joint_index,
    to_camera_frame,
)
from irl.errors import SkeletonFormatError
from irl.io import atomic_write_text
from irl.ranges import COORDINATE_LIMIT_M, RATE_HZ

__all__ = ["read_bvh", "read_bvh_pair", "write_bvh"]

_log = logging.getLogger(__name__)


def _strip(name: str) -> str:
    """Joint name without a namespace prefix (``mixamorig:RightHand`` -> ``RightHand``)."""
    return name.rpartition(":")[2]


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    """(F, 4) unit quaternions (w, x, y, z) -> (F, 3, 3) rotation matrices."""
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def read_bvh(path: str | os.PathLike[str]) -> tuple[dict[str, np.ndarray], float]:
    """World positions of every joint of a BVH file.

    bvhio parses the file into per-frame local transforms (its keyframes: the position channels
    or offset, and the rotation channels as a quaternion); the forward kinematics
    ``p_child = p_parent + R_parent t_child``, ``R_child = R_parent R_local`` is composed here
    with numpy over all frames at once (bvhio's own per-frame ``loadPose`` gives the same
    positions, tested, but takes seconds per file).

    Returns:
        Joint name (namespace prefix removed) -> (F, 3) positions in the file's units and
        axes, and the frame rate [Hz].

    Raises:
        SkeletonFormatError: Not a BVH file, truncated motion, or no frames.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PendingDeprecationWarning)  # bvhio's "import glm"
        import bvhio

    p = Path(path)
    text = p.read_text(encoding="utf-8", errors="replace")
    declared = _declared_frames(p, text)
    try:
        bvh = bvhio.readAsBvh(str(p))
    except Exception as exc:  # bvhio raises ValueError, IndexError, ... on bad text
        raise SkeletonFormatError(
            p, None, f"not a readable BVH file ({type(exc).__name__}: {exc})"
        ) from None
    n_frames = int(bvh.FrameCount)
    if n_frames < 1:
        raise SkeletonFormatError(p, None, "the BVH file has no frames")
    if declared is not None and n_frames != declared:
        raise SkeletonFormatError(
            p, None, f"truncated BVH: 'Frames: {declared}' but {n_frames} motion lines"
        )
    frame_time = float(bvh.FrameTime)
    if not frame_time > 0:
        raise SkeletonFormatError(p, None, f"'Frame Time' must be > 0 s, got {frame_time}")
    out: dict[str, np.ndarray] = {}
    stack: list[tuple[Any, np.ndarray | None, np.ndarray | None]] = [(bvh.Root, None, None)]
    while stack:
        joint, p_par, r_par = stack.pop()
        keys = joint.Keyframes[:n_frames]
        t = np.array([tuple(k.Position) for k in keys], dtype=np.float64)  # (F, 3)
        q = np.array([(k.Rotation.w, k.Rotation.x, k.Rotation.y, k.Rotation.z) for k in keys])
        rot = _quat_matrix(q)  # (F, 3, 3)
        if p_par is None or r_par is None:
            pos, glob = t, rot
        else:
            pos = p_par + np.einsum("fij,fj->fi", r_par, t)
            glob = np.einsum("fij,fjk->fik", r_par, rot)
        out[_strip(joint.Name)] = pos
        stack.extend((c, pos, glob) for c in reversed(joint.Children))
    rate = 1.0 / frame_time
    if abs(rate - round(rate)) < 1e-4 * rate:  # Frame Time is written rounded (0.0083333)
        rate = float(round(rate))
    return out, rate


def _declared_frames(path: Path, text: str) -> int | None:
    """Check the MOTION section line by line: 'Frames: N' and N complete motion lines."""
    lines = text.splitlines()
    try:
        k = next(i for i, line in enumerate(lines) if line.strip().upper() == "MOTION")
    except StopIteration:
        raise SkeletonFormatError(path, None, "no MOTION section: not a BVH file") from None
    head = lines[k + 1 : k + 3]
    if len(head) < 2 or not head[0].strip().lower().startswith("frames:"):
        raise SkeletonFormatError(path, k + 2, "expected 'Frames: N' after MOTION")
    try:
        declared = int(head[0].split(":", 1)[1])
    except ValueError:
        raise SkeletonFormatError(path, k + 2, "expected 'Frames: N' with an integer N") from None
    _frame_time(path, head[1], k + 3)
    motion = [line for line in lines[k + 3 :] if line.strip()]
    if declared < 1:
        raise SkeletonFormatError(path, k + 2, f"'Frames: {declared}': a BVH needs >= 1 frame")
    if len(motion) < declared:
        raise SkeletonFormatError(
            path, None, f"truncated BVH: 'Frames: {declared}' but {len(motion)} motion lines"
        )
    if len(motion) > declared:
        raise SkeletonFormatError(
            path,
            k + 2,
            f"'Frames: {declared}' but the file has {len(motion)} motion lines (a damaged "
            "header or two files joined); fix the count",
        )
    widths = {len(line.split()) for line in motion[:declared]}
    if len(widths) > 1:
        bad = next(
            i
            for i, line in enumerate(motion[:declared])
            if len(line.split()) != len(motion[0].split())
        )
        raise SkeletonFormatError(
            path,
            k + 4 + bad,
            f"motion line has {len(motion[bad].split())} values, the first has "
            f"{len(motion[0].split())} (truncated or damaged file)",
        )
    return declared


def _frame_time(path: Path, line: str, number: int) -> float:
    """The 'Frame Time: T' line [s]; 1 / T must be a rate in :data:`irl.ranges.RATE_HZ`."""
    if not line.strip().lower().startswith("frame time:"):
        raise SkeletonFormatError(path, number, "expected 'Frame Time: T' after 'Frames: N'")
    try:
        frame_time = float(line.split(":", 1)[1])
    except ValueError:
        raise SkeletonFormatError(
            path, number, "expected 'Frame Time: T' with a number T"
        ) from None
    rate = 1.0 / frame_time if np.isfinite(frame_time) and frame_time > 0 else 0.0
    if not RATE_HZ.contains(rate):
        raise SkeletonFormatError(
            path,
            number,
            f"Frame Time = {frame_time!r} s is out of range; valid: {1 / RATE_HZ.high:g} to "
            f"{1 / RATE_HZ.low:g} s (a rate of {RATE_HZ.describe()})",
        )
    return frame_time


def _map_joints(
    path: Path, positions: dict[str, np.ndarray], data: DataFormat
) -> tuple[np.ndarray, np.ndarray]:
    """(F, 25, 3) positions and (F, 25) validity of the Kinect joints of one file."""
    table = data.joint_map("bvh")
    explicit = {JOINT_NAMES[joint_index(k)] for k in data.joints}
    explicit |= {"HandRight"} if data.end_effector else set()
    n_f = next(iter(positions.values())).shape[0]
    xyz = np.full((n_f, N_JOINTS, 3), np.nan)
    for joint, candidates in table.items():
        name = next((c for c in candidates if c in positions), None)
        if name is None:
            if joint in explicit or joint == "HandRight":
                what = "end effector" if joint == "HandRight" else f"joint {joint}"
                raise SkeletonFormatError(
                    path,
                    None,
                    f"no joint {' or '.join(repr(c) for c in candidates)} (mapped to the "
                    f"{what}); joints in the file: {', '.join(positions)}",
                )
            _log.debug("%s: no joint for %s (%s); left invalid", path, joint, candidates)
            continue
        xyz[:, JOINT_NAMES.index(joint)] = positions[name]
    valid = np.all(np.isfinite(xyz), axis=-1)
    return xyz, valid


def read_bvh_pair(
    path_a: str | os.PathLike[str],
    path_b: str | os.PathLike[str],
    data: DataFormat | None = None,
) -> Recording:
    """Read a demonstration recorded as two BVH files (one per person) into a Recording.

    Body 0 is ``path_a``'s person, body 1 ``path_b``'s; the recording's path is ``path_a``.

    Raises:
        SkeletonFormatError: A malformed file, a missing mapped joint (the message lists the
            joints the file has) or different frame rates.
    """
    data = DataFormat() if data is None else data
    _, units, up = data.resolved("bvh")
    bodies, rates = [], []
    for path in (Path(path_a), Path(path_b)):
        positions, rate = read_bvh(path)
        bodies.append(_map_joints(path, positions, data))
        rates.append(rate)
    if abs(rates[0] - rates[1]) > 1e-6 * rates[0]:
        raise SkeletonFormatError(
            Path(path_b),
            None,
            f"frame rate {rates[1]:.6g} Hz differs from its pair {Path(path_a).name} "
            f"({rates[0]:.6g} Hz); resample one of them first",
        )
    n_f = max(x.shape[0] for x, _ in bodies)
    xyz = np.full((n_f, 2, N_JOINTS, 3), np.nan)
    good = np.zeros((n_f, 2, N_JOINTS), dtype=bool)
    for b, (x, v) in enumerate(bodies):
        xyz[: x.shape[0], b] = x
        good[: x.shape[0], b] = v
    xyz = to_camera_frame(xyz, units=units, up=up)
    xyz[~good] = np.nan
    for b, path in enumerate((Path(path_a), Path(path_b))):
        finite = xyz[:, b][np.isfinite(xyz[:, b])]
        worst = float(np.abs(finite).max()) if finite.size else 0.0
        if worst > COORDINATE_LIMIT_M:
            raise SkeletonFormatError(
                path,
                None,
                f"a joint is {worst:.3g} m from the origin; valid: up to {COORDINATE_LIMIT_M:g} m "
                "(damaged channels or wrong units)",
            )
    return Recording.from_tracked(xyz, good, fps=rates[0], path=Path(path_a))


def _euler_zxy(rot: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 3) [deg] angles (z, x, y), R = Rz Rx Ry."""
    from scipy.spatial.transform import Rotation

    shape = rot.shape[:-2]
    angles = Rotation.from_matrix(rot.reshape(-1, 3, 3)).as_euler("ZXY", degrees=True)
    return angles.reshape(*shape, 3)


def write_bvh(
    path: str | os.PathLike[str],
    names: Sequence[str],
    parents: Sequence[int],
    offsets: npt.ArrayLike,
    root_position: npt.ArrayLike,
    rotations: npt.ArrayLike,
    *,
    rate: float,
) -> Path:
    """Write a skeleton animation as BVH text, atomically.

    Args:
        path: Output file.
        names: (J,) joint names; joint 0 is the root.
        parents: (J,) parent index of each joint (-1 for the root); parents come first.
        offsets: (J, 3) rest offset of each joint from its parent (the root's is ignored).
        root_position: (F, 3) root position per frame.
        rotations: (F, J, 3, 3) local rotation of each joint per frame.
        rate: [Hz] frame rate.

    Returns:
        The path written.
    """
    off = np.asarray(offsets, dtype=float)
    pos = np.asarray(root_position, dtype=float)
    angles = _euler_zxy(np.asarray(rotations, dtype=float))  # (F, J, 3)
    children: dict[int, list[int]] = {}
    for j, par in enumerate(parents):
        children.setdefault(par, []).append(j)
    lines = ["HIERARCHY"]

    def emit(j: int, depth: int) -> None:
        pad = "  " * depth
        kind = "ROOT" if parents[j] < 0 else "JOINT"
        lines.append(f"{pad}{kind} {names[j]}")
        lines.append(f"{pad}{{")
        o = np.zeros(3) if parents[j] < 0 else off[j]
        lines.append(f"{pad}  OFFSET {o[0]:.6f} {o[1]:.6f} {o[2]:.6f}")
        if parents[j] < 0:
            lines.append(
                f"{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
            )
        else:
            lines.append(f"{pad}  CHANNELS 3 Zrotation Xrotation Yrotation")
        kids = children.get(j, [])
        for c in kids:
            emit(c, depth + 1)
        if not kids:
            tip = 0.25 * o if np.linalg.norm(o) > 0 else np.array([0.0, 1.0, 0.0])
            lines.extend(
                [
                    f"{pad}  End Site",
                    f"{pad}  {{",
                    f"{pad}    OFFSET {tip[0]:.6f} {tip[1]:.6f} {tip[2]:.6f}",
                    f"{pad}  }}",
                ]
            )
        lines.append(f"{pad}}}")

    emit(0, 0)
    order: list[int] = []

    def walk(j: int) -> None:  # channel order = depth-first hierarchy order
        order.append(j)
        for c in children.get(j, []):
            walk(c)

    walk(0)
    n_f = pos.shape[0]
    lines += ["MOTION", f"Frames: {n_f}", f"Frame Time: {1.0 / float(rate):.10f}"]
    body = np.concatenate([pos[:, None, :], angles[:, order]], axis=1).reshape(n_f, -1)
    lines += [" ".join(f"{v:.6f}" for v in row) for row in body]
    return atomic_write_text(path, "\n".join(lines) + "\n")
