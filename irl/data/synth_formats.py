"""The synthetic corpus in the formats real labs record: C3D (optical) and BVH (inertial).

These writers take the generator's joint arrays (:func:`irl.data.synth_demo.synth_recording`:
25 Kinect joints at 30 Hz, camera space) and record them the way each kind of system would:

* **C3D** (:func:`write_synthetic_c3d`): upsampled to ``rate`` (default 120 Hz; linearly
  between adjacent valid 30 Hz samples, so a lost joint is a gap of several samples), Vicon
  Plug-in Gait markers around the joints (:data:`PIG_MARKERS`; a joint's markers are placed so
  their mean is the joint), labelled ``P1:`` / ``P2:`` in body order, millimetres, z up,
  residuals; extra occlusion gaps (residual -1) on random markers; a spurious detection
  becomes unlabelled ``*N`` markers.
* **BVH** (:func:`write_synthetic_bvh`): one file per person, ``{demo}_p1.bvh`` and
  ``{demo}_p2.bvh``, a Mixamo-named skeleton with fixed bone lengths (each bone's mean length)
  and per-frame rotations fitted to the joints, centimetres, y up. A suit does not lose
  tracking, so the generator's lost samples are bridged in time before fitting; a spurious
  detection is not recorded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from irl.data.bvh_format import write_bvh
from irl.data.c3d_format import write_c3d
from irl.data.recording import JOINT_NAMES, ROLE_SPURIOUS, Recording, from_camera_frame
from irl.errors import InvalidParameterError

__all__ = [
    "PIG_MARKERS",
    "SYNTH_RATE",
    "upsample_joints",
    "write_synthetic",
    "write_synthetic_bvh",
    "write_synthetic_c3d",
]

#: [Hz] default rate of the synthetic C3D and BVH files.
SYNTH_RATE = 120.0

_J = {n: i for i, n in enumerate(JOINT_NAMES)}


def _pig() -> dict[str, tuple[int, tuple[float, float, float]]]:
    """Marker -> (Kinect joint, offset (right, up, forward) [m] in the body frame)."""
    out: dict[str, tuple[int, tuple[float, float, float]]] = {
        "LASI": (_J["SpineBase"], (-0.12, 0.0, 0.08)),
        "RASI": (_J["SpineBase"], (0.12, 0.0, 0.08)),
        "LPSI": (_J["SpineBase"], (-0.05, 0.0, -0.08)),
        "RPSI": (_J["SpineBase"], (0.05, 0.0, -0.08)),
        "T10": (_J["SpineMid"], (0.0, 0.0, -0.10)),
        "STRN": (_J["SpineMid"], (0.0, 0.0, 0.10)),
        "C7": (_J["Neck"], (0.0, 0.0, 0.0)),
        "LFHD": (_J["Head"], (-0.07, 0.0, 0.08)),
        "RFHD": (_J["Head"], (0.07, 0.0, 0.08)),
        "LBHD": (_J["Head"], (-0.07, 0.0, -0.08)),
        "RBHD": (_J["Head"], (0.07, 0.0, -0.08)),
    }
    for s, side in (("L", "Left"), ("R", "Right")):
        sign = -1.0 if s == "L" else 1.0
        out |= {
            f"{s}SHO": (_J[f"Shoulder{side}"], (0.0, 0.0, 0.0)),
            f"{s}ELB": (_J[f"Elbow{side}"], (0.0, 0.0, 0.0)),
            f"{s}WRA": (_J[f"Wrist{side}"], (0.0, 0.0, 0.03)),
            f"{s}WRB": (_J[f"Wrist{side}"], (0.0, 0.0, -0.03)),
            f"{s}FIN": (_J[f"Hand{side}"], (0.0, 0.0, 0.0)),
            f"{s}KNE": (_J[f"Knee{side}"], (0.0, 0.0, 0.0)),
            f"{s}ANK": (_J[f"Ankle{side}"], (0.0, 0.0, 0.0)),
            f"{s}HEE": (_J[f"Ankle{side}"], (sign * 0.01, -0.03, -0.06)),  # not in the preset
            f"{s}TOE": (_J[f"Foot{side}"], (0.0, 0.0, 0.0)),
        }
    return out


#: Plug-in Gait markers written by :func:`write_synthetic_c3d`; CLAV is placed so that the
#: mean of C7 and CLAV is SpineShoulder (the preset's rule).
PIG_MARKERS = _pig()


def upsample_joints(rec: Recording, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """The generator's joints at ``rate`` [Hz]: linear between adjacent valid samples.

    Returns:
        (F', B, 25, 3) [m] positions and (F', B, 25) validity; a sample is valid only when both
        source frames around it are (so one lost 30 Hz frame is a gap at ``rate``).
    """
    if not rate >= rec.fps:
        raise InvalidParameterError(f"rate must be >= the recording's {rec.fps} Hz, got {rate}")
    valid = rec.valid_joints()
    n_src = rec.n_frames
    n_out = int(np.floor((n_src - 1) / rec.fps * rate + 1e-9)) + 1
    s = np.arange(n_out) * rec.fps / rate  # source frame coordinate
    i0 = np.clip(np.floor(s + 1e-9).astype(int), 0, n_src - 1)
    i1 = np.clip(i0 + 1, 0, n_src - 1)
    w = np.clip(s - i0, 0.0, 1.0)
    on = w < 1e-9
    x0, x1 = np.nan_to_num(rec.xyz[i0]), np.nan_to_num(rec.xyz[i1])
    xyz = (1 - w)[:, None, None, None] * x0 + w[:, None, None, None] * x1
    ok = valid[i0] & (on[:, None, None] | valid[i1])
    return np.where(ok[..., None], xyz, np.nan), ok


def _body_axes(joints: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """(3, 3) rows right, up, forward of a body over the clip (camera frame, +Y up)."""
    pairs = ((_J["HipRight"], _J["HipLeft"]), (_J["ShoulderRight"], _J["ShoulderLeft"]))
    for a, b in pairs:
        both = ok[:, a] & ok[:, b]
        if both.any():
            right = (joints[both, a] - joints[both, b]).mean(axis=0)
            break
    else:
        right = np.array([1.0, 0.0, 0.0])
    right[1] = 0.0
    right /= max(np.linalg.norm(right), 1e-9)
    up = np.array([0.0, 1.0, 0.0])
    return np.stack([right, up, np.cross(right, up)])


def write_synthetic_c3d(
    path: str | Path,
    rec: Recording,
    rng: np.random.Generator,
    *,
    rate: float = SYNTH_RATE,
    unlabelled: tuple[int, ...] = (),
    p_occlusion: float = 0.5,
) -> Path:
    """Record a generated two-person recording as a C3D file (see the module docstring).

    Args:
        path: Output ``.c3d`` file.
        rec: The generator's recording (camera space, 30 Hz).
        rng: Residuals, occlusion gaps.
        rate: [Hz] point rate.
        unlabelled: Bodies written as unlabelled markers (spurious detections).
        p_occlusion: Probability of 1-3 extra occlusion gaps (4-30 samples) per file.
    """
    xyz, ok = upsample_joints(rec, rate)  # (F, B, 25, 3) [m], (F, B, 25)
    labels: list[str] = []
    cols: list[np.ndarray] = []
    valid: list[np.ndarray] = []
    subject = 0
    for b in range(rec.n_bodies):
        joints, jok = xyz[:, b], ok[:, b]
        if b in unlabelled:
            for k, j in enumerate(np.flatnonzero(jok.any(axis=0))[:6]):
                labels.append(f"*{len(labels) + k}")
                cols.append(joints[:, j])
                valid.append(jok[:, j])
            continue
        subject += 1
        axes = _body_axes(joints, jok)
        for marker, (j, off) in PIG_MARKERS.items():
            labels.append(f"P{subject}:{marker}")
            cols.append(joints[:, j] + np.asarray(off) @ axes)
            valid.append(jok[:, j])
        ss, neck = _J["SpineShoulder"], _J["Neck"]
        labels.append(f"P{subject}:CLAV")
        cols.append(2.0 * joints[:, ss] - joints[:, neck])
        valid.append(jok[:, ss] & jok[:, neck])
    pts = np.stack(cols, axis=1)  # (F, M, 3) [m]
    good = np.stack(valid, axis=1)  # (F, M)
    n_f, n_m = good.shape
    if rng.random() < p_occlusion:
        for _ in range(int(rng.integers(1, 4))):
            m = int(rng.integers(0, n_m))
            length = int(rng.integers(4, 31))
            start = int(rng.integers(0, max(n_f - length, 1)))
            good[start : start + length, m] = False
    return write_c3d(
        path, labels, from_camera_frame(pts, units="mm", up="z"), good, rate=rate, rng=rng
    )


#: BVH skeleton written for the synthetic corpus: (Kinect joint, BVH name, parent Kinect joint).
_BVH_SKELETON: tuple[tuple[str, str, str | None], ...] = (
    ("SpineBase", "Hips", None),
    ("SpineMid", "Spine", "SpineBase"),
    ("SpineShoulder", "Spine1", "SpineMid"),
    ("Neck", "Neck", "SpineShoulder"),
    ("Head", "Head", "Neck"),
    *(
        row
        for side in ("Left", "Right")
        for row in (
            (f"Shoulder{side}", f"{side}Arm", "SpineShoulder"),
            (f"Elbow{side}", f"{side}ForeArm", f"Shoulder{side}"),
            (f"Wrist{side}", f"{side}Hand", f"Elbow{side}"),
            (f"Hand{side}", f"{side}HandMiddle1", f"Wrist{side}"),
            (f"HandTip{side}", f"{side}HandMiddle4", f"Hand{side}"),
            (f"Thumb{side}", f"{side}HandThumb1", f"Wrist{side}"),
            (f"Hip{side}", f"{side}UpLeg", "SpineBase"),
            (f"Knee{side}", f"{side}Leg", f"Hip{side}"),
            (f"Ankle{side}", f"{side}Foot", f"Knee{side}"),
            (f"Foot{side}", f"{side}ToeBase", f"Ankle{side}"),
        )
    ),
)


def _bridge(x: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """(F, 25, 3) with every joint's invalid samples bridged linearly in time (held at ends)."""
    out = np.empty_like(x)
    t = np.arange(x.shape[0])
    for j in range(x.shape[1]):
        idx = np.flatnonzero(ok[:, j])
        if idx.size == 0:
            raise InvalidParameterError(f"joint {JOINT_NAMES[j]} is never valid; cannot fit a BVH")
        for k in range(3):
            out[:, j, k] = np.interp(t, idx, x[idx, j, k])
    return out


def _kabsch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(F, 3, 3) rotations R minimising sum ||R a_i - b_i||^2; a (K, 3), b (F, K, 3)."""
    h = np.einsum("ki,fkj->fij", a, b)  # (F, 3, 3)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(np.einsum("fij,fjk->fik", u, vt)))
    fix = np.ones((b.shape[0], 3))
    fix[:, 2] = d
    return np.einsum("fji,fj,fkj->fik", vt, fix, u)


def _swing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(F, 3, 3) smallest rotations turning directions a (F, 3) onto b (F, 3)."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    v = np.cross(a, b)
    c = np.sum(a * b, axis=-1)
    vx = np.zeros(a.shape[:-1] + (3, 3))
    vx[..., 0, 1], vx[..., 0, 2], vx[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    vx = vx - np.swapaxes(vx, -1, -2)
    k = 1.0 / np.maximum(1.0 + c, 1e-9)
    return np.eye(3) + vx + np.einsum("fij,fjk->fik", vx, vx) * k[:, None, None]


def _fit_skeleton(joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (J, 3) and per-frame local rotations (F, J, 3, 3) of :data:`_BVH_SKELETON`
    reproducing ``joints`` (F, 25, 3) with fixed (mean) bone lengths."""
    index = {k: i for i, (k, _, _) in enumerate(_BVH_SKELETON)}
    parents = [index[p] if p else -1 for _, _, p in _BVH_SKELETON]
    kin = [_J[k] for k, _, _ in _BVH_SKELETON]
    n_f, n_j = joints.shape[0], len(kin)
    offsets = np.zeros((n_j, 3))
    for j in range(1, n_j):
        bone = joints[:, kin[j]] - joints[:, kin[parents[j]]]  # (F, 3)
        mean = bone.mean(axis=0)
        offsets[j] = np.linalg.norm(bone, axis=1).mean() * mean / np.linalg.norm(mean)
    children = {j: [c for c in range(n_j) if parents[c] == j] for j in range(n_j)}
    glob = np.zeros((n_f, n_j, 3, 3))
    for j in range(n_j):
        kids = children[j]
        par = glob[:, parents[j]] if parents[j] >= 0 else np.broadcast_to(np.eye(3), (n_f, 3, 3))
        if len(kids) >= 2:
            b = np.stack([joints[:, kin[c]] - joints[:, kin[j]] for c in kids], axis=1)
            glob[:, j] = _kabsch(offsets[kids], b)
        elif len(kids) == 1:
            c = kids[0]
            a = np.einsum("fij,j->fi", par, offsets[c])
            glob[:, j] = np.einsum(
                "fij,fjk->fik", _swing(a, joints[:, kin[c]] - joints[:, kin[j]]), par
            )
        else:
            glob[:, j] = par
    local = glob.copy()
    for j in range(1, n_j):
        local[:, j] = np.einsum("fji,fjk->fik", glob[:, parents[j]], glob[:, j])
    return offsets, local


def write_synthetic_bvh(
    out_dir: str | Path,
    demo: str,
    rec: Recording,
    *,
    rate: float = SYNTH_RATE,
    bodies: tuple[int, int] = (0, 1),
) -> list[Path]:
    """Record two bodies of a generated recording as a BVH pair ``{demo}_p1/_p2.bvh``.

    Args:
        out_dir: Output directory.
        demo: Demonstration name (the ``{demo}`` of the default pair rule).
        rec: The generator's recording (camera space, 30 Hz).
        rate: [Hz] frame rate.
        bodies: The two bodies to record (a suit per person).
    """
    xyz, ok = upsample_joints(rec, rate)
    names = [n for _, n, _ in _BVH_SKELETON]
    index = {k: i for i, (k, _, _) in enumerate(_BVH_SKELETON)}
    parents = [index[p] if p else -1 for _, _, p in _BVH_SKELETON]
    written = []
    for person, b in enumerate(bodies, start=1):
        joints = _bridge(xyz[:, b], ok[:, b]) * 100.0  # [cm], y up
        offsets, local = _fit_skeleton(joints)
        path = Path(out_dir) / f"{demo}_p{person}.bvh"
        root = joints[:, _J["SpineBase"]]
        written.append(write_bvh(path, names, parents, offsets, root, local, rate=rate))
    return written


def write_synthetic(
    out_dir: Path, name: str, rec: Recording, fmt: str, rng: np.random.Generator
) -> list[Path]:
    """Write one generated recording in ``fmt`` (``ntu``, ``c3d``, ``bvh`` or ``rosbag``: a
    bag directory, :func:`irl.data.rosbag_format.write_synthetic_rosbag`); the files."""
    from irl.data.ntu import write_skeleton

    role = rec.extra.get("synth_role", np.zeros(rec.n_bodies))
    spurious = tuple(int(b) for b in np.flatnonzero(role == ROLE_SPURIOUS))
    if fmt == "ntu":
        return [write_skeleton(out_dir / f"{name}.skeleton", rec)]
    if fmt == "c3d":  # a child stream: the demonstrations stay those of the NTU corpus
        child = rng.spawn(1)[0]
        return [write_synthetic_c3d(out_dir / f"{name}.c3d", rec, child, unlabelled=spurious)]
    if fmt == "bvh":
        people = [b for b in range(rec.n_bodies) if b not in spurious][:2]
        return write_synthetic_bvh(out_dir, name, rec, bodies=(people[0], people[1]))
    if fmt == "rosbag":  # a child stream, as for C3D
        from irl.data.rosbag_writer import write_synthetic_rosbag

        return [write_synthetic_rosbag(out_dir / name, rec, rng.spawn(1)[0])]
    from irl.data.formats import FORMATS

    raise InvalidParameterError(f"unknown format {fmt!r}; valid choices: {', '.join(FORMATS)}")
