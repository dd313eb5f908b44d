"""C3D and BVH recordings: round trips to the NTU radius, units and axes, gaps, pairs, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from irl.costmap.corpus import learn_corpus
from irl.costmap.learn import LearnConfig
from irl.data.bvh_format import read_bvh, read_bvh_pair, write_bvh
from irl.data.c3d_format import read_c3d, write_c3d
from irl.data.corpus import load_recordings, pair_files
from irl.data.demos import two_person_demo
from irl.data.formats import DataFormat
from irl.data.recording import JOINT_NAMES, Recording, from_camera_frame, to_camera_frame
from irl.data.resample import resample_recording
from irl.data.synth import synth_recording, write_synthetic_corpus
from irl.errors import InvalidParameterError, SkeletonFormatError

_CFG = LearnConfig(n_boot=0)
_HAND = JOINT_NAMES.index("HandRight")


@pytest.fixture(scope="module")
def corpora(tmp_path_factory):
    """The same 10 demonstrations (radius 0.3 m) as NTU files, C3D files and BVH pairs."""
    out = {}
    for fmt in ("ntu", "c3d", "bvh"):
        d = tmp_path_factory.mktemp(fmt)
        write_synthetic_corpus(d, {58: 0.3}, n_demos=10, rng=np.random.default_rng(3), format=fmt)
        out[fmt] = d
    return out


@pytest.mark.parametrize("fmt", ["c3d", "bvh"])
def test_round_trip_recovers_the_ntu_radius(corpora, fmt) -> None:
    ntu = learn_corpus(
        corpora["ntu"], config=_CFG, rng=np.random.default_rng(0), cache_dir=False, progress=False
    )
    other = learn_corpus(
        corpora[fmt], config=_CFG, rng=np.random.default_rng(0), progress=False
    )  # format by extension
    assert other.skipped == [] and ntu.skipped == []
    assert other.tasks["A058"].n_demos == ntu.tasks["A058"].n_demos == 10
    # the same boundary cell; inside it the closest approaches agree to the formats' precision
    assert other.tasks["A058"].estimate.centre_m == pytest.approx(
        ntu.tasks["A058"].estimate.centre_m
    )
    assert other.tasks["A058"].radius_m == pytest.approx(ntu.tasks["A058"].radius_m, abs=1e-3)
    assert abs(other.tasks["A058"].radius_m - 0.3) <= _CFG.z + 1e-9


def test_c3d_is_the_ntu_geometry_at_120_hz(corpora) -> None:
    ntu = load_recordings(corpora["ntu"], cache_dir=False, progress=False).recordings
    c3d = load_recordings(corpora["c3d"], progress=False).recordings
    assert [r.fps for r in c3d] == [120.0] * 10
    for a, b in zip(ntu, c3d, strict=True):
        assert str(a.name) == str(b.name)
        da, db = two_person_demo(a), two_person_demo(resample_recording(b, 30.0))
        # Same hand (RFIN is written at HandRight), same goal, mm float32 precision.
        assert np.allclose(da.goal, db.goal, atol=1e-4)
        d_a = np.linalg.norm(da.r_hand - da.h_hand, axis=1).min()
        d_b = np.linalg.norm(db.r_hand - db.h_hand, axis=1).min()
        assert d_a == pytest.approx(d_b, abs=1e-3)


def _two_people(n: int = 40) -> np.ndarray:
    """(n, 2, 25, 3) [m] y-up joints of two standing people 1 m apart, moving a little (person
    shaped, so actor selection takes both)."""
    from irl.data.synth import _standing

    rng = np.random.default_rng(0)
    people = []
    for x in (0.0, 1.0):
        root = np.tile([x, 0.0, 3.0], (n, 1))
        people.append(_standing(n, root, rng)[0])
    t = np.arange(n)[:, None, None, None] / 30.0
    return np.stack(people, axis=1) + 0.02 * np.sin(t + np.arange(25)[None, None, :, None])


def test_from_arrays_units_and_up_axis_land_in_the_same_place() -> None:
    m_yup = _two_people()
    mm_zup = from_camera_frame(m_yup, units="mm", up="z")
    assert np.allclose(mm_zup[..., 2], 1000 * m_yup[..., 1])  # z up in mm
    a = Recording.from_arrays(m_yup, 30.0)
    b = Recording.from_arrays(mm_zup, 30.0, units="mm", up="z")
    assert np.allclose(a.xyz, b.xyz) and a.valid_joint(_HAND).all()
    # A proper rotation: nobody is mirrored.
    assert np.allclose(
        to_camera_frame(np.eye(3), units="m", up="z"), [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    )
    # Only some joints, the rest invalid; NaN and valid=False are missing samples.
    hands = m_yup[:, :, [_HAND, 8]]
    hands[5, 0, 0] = np.nan
    valid = np.ones(hands.shape[:3], dtype=bool)
    valid[6, 1, 0] = False
    c = Recording.from_arrays(hands, 30.0, joints=["HandRight", "ShoulderRight"], valid=valid)
    ok = c.valid_joint(_HAND)
    assert not ok[5, 0] and not ok[6, 1] and ok.sum() == ok.size - 2
    assert not c.valid_joint(0).any()
    with pytest.raises(InvalidParameterError, match="unknown units 'inch'.*m, cm, mm"):
        Recording.from_arrays(m_yup, 30.0, units="inch")
    with pytest.raises(InvalidParameterError, match="unknown joint 'Hand'"):
        Recording.from_arrays(hands, 30.0, joints=["Hand", "ShoulderRight"])


def _c3d(
    path, joints_m_yup, *, units="mm", up="z", rate=120.0, valid=None, markers=("RFIN", "RSHO")
):
    """Write P1:/P2: markers at HandRight and ShoulderRight of each person."""
    pts, labels = [], []
    for b in range(joints_m_yup.shape[1]):
        for name, j in zip(markers, (_HAND, 8), strict=False):
            labels.append(f"P{b + 1}:{name}")
            pts.append(joints_m_yup[:, b, j])
    pts = from_camera_frame(np.stack(pts, axis=1), units=units, up=up)
    ok = np.ones(pts.shape[:2], dtype=bool) if valid is None else valid
    return write_c3d(path, labels, pts, ok, rate=rate, units=units)


def test_c3d_in_mm_z_up_lands_where_m_y_up_does(tmp_path) -> None:
    joints = _two_people()
    data = DataFormat(joints={"ShoulderRight": ("RSHO",)})
    a = read_c3d(_c3d(tmp_path / "mm.c3d", joints), data)  # units from POINT:UNITS
    b = read_c3d(_c3d(tmp_path / "m.c3d", joints, units="m", up="y"), DataFormat(up="y"))
    assert a.fps == 120.0 and a.n_bodies == 2
    assert np.allclose(a.xyz[:, :, _HAND], joints[:, :, _HAND], atol=1e-4)
    assert np.allclose(a.xyz[:, :, _HAND], b.xyz[:, :, _HAND], atol=1e-4)
    assert np.allclose(a.xyz[:, :, 8], joints[:, :, 8], atol=1e-4)


def test_c3d_marker_gaps_are_invalid_frames_never_interpolated(tmp_path) -> None:
    joints = _two_people(120)
    valid = np.ones((120, 4), dtype=bool)
    valid[10:25, 0] = False  # P1:RFIN occluded (residual -1)
    pts = joints.copy()
    pts[40:43, 1, _HAND] = np.nan  # P2:RFIN NaN
    rec = read_c3d(_c3d(tmp_path / "gaps.c3d", pts, valid=valid))
    ok = rec.valid_joint(_HAND)
    assert not ok[10:25, 0].any() and ok[:10, 0].all() and ok[25:, 0].all()
    assert not ok[40:43, 1].any() and ok[:40, 1].all()
    assert np.isnan(rec.xyz[10:25, 0, _HAND]).all()
    demo = two_person_demo(rec)
    assert demo.frames.size == 120 - 15 - 3
    assert np.allclose(demo.r_hand, joints[demo.frames, demo.robot_body, _HAND], atol=1e-4)
    # Decimated to 30 Hz: only recorded samples, the 15-sample gap stays a gap.
    low = resample_recording(rec, 30.0)
    assert low.fps == 30.0 and low.n_frames == 30
    lo_ok = low.valid_joint(_HAND)[:, 0]
    assert not lo_ok[4:6].any() and lo_ok[:2].all()
    picked = low.xyz[lo_ok, 0, _HAND]
    recorded = rec.xyz[ok[:, 0], 0, _HAND]
    assert all(np.any(np.all(np.isclose(p, recorded), axis=1)) for p in picked)
    assert resample_recording(low, 60.0) is low  # never upsampled


def test_c3d_wrong_marker_names_list_the_names_that_exist(tmp_path) -> None:
    path = _c3d(tmp_path / "m.c3d", _two_people(), markers=("RHAND", "RSHO"))
    with pytest.raises(SkeletonFormatError, match=r"no marker 'RFIN'.*its markers: RHAND, RSHO"):
        read_c3d(path)
    assert read_c3d(path, DataFormat(end_effector="RHAND")).valid_joint(_HAND).all()
    with pytest.raises(
        SkeletonFormatError, match="no subject 'Anna'; subjects in the file: P1, P2"
    ):
        read_c3d(path, DataFormat(end_effector="RHAND", subjects=("Anna", "P2")))


def test_truncated_and_foreign_c3d_files_are_format_errors(tmp_path) -> None:
    good = _c3d(tmp_path / "good.c3d", _two_people(400)).read_bytes()
    (tmp_path / "cut.c3d").write_bytes(good[: len(good) // 2])
    with pytest.raises(SkeletonFormatError, match=r"cut.c3d: .*(truncated|not a readable)"):
        read_c3d(tmp_path / "cut.c3d")
    (tmp_path / "text.c3d").write_text("hello")
    with pytest.raises(SkeletonFormatError, match="text.c3d: not a readable C3D"):
        read_c3d(tmp_path / "text.c3d")
    res = load_recordings(tmp_path, progress=False)
    assert len(res.recordings) == 1 and {s.file.name for s in res.skipped} == {
        "cut.c3d",
        "text.c3d",
    }


def _bvh(path, n: int, *, rate: float = 100.0, names=("Hips", "RightArm", "RightHandMiddle1")):
    """A 3-joint chain whose root moves along x: hand at root + (0, 10, 0) rotated about z."""
    t = np.arange(n) / rate
    root = np.stack([100 * t, 90 + 0 * t, 300 + 0 * t], axis=1)  # [cm]
    ang = np.radians(30 * np.sin(2 * t))
    c, s = np.cos(ang), np.sin(ang)
    rz = np.zeros((n, 3, 3, 3))
    rz[:] = np.eye(3)
    rz[:, 1] = np.stack([np.stack([c, -s, 0 * c], -1), np.stack([s, c, 0 * c], -1),
                         np.stack([0 * c, 0 * c, 1 + 0 * c], -1)], -2)  # fmt: skip
    offsets = np.array([[0, 0, 0], [20, 40, 0], [0, 50, 0]], dtype=float)
    write_bvh(path, list(names), [-1, 0, 1], offsets, root, rz, rate=rate)
    shoulder = root + offsets[1]
    hand = shoulder + np.einsum("fij,j->fi", rz[:, 1], offsets[2])
    return path, hand


def test_bvh_forward_kinematics_matches_bvhio_and_the_truth(tmp_path) -> None:
    import bvhio

    path, hand = _bvh(tmp_path / "a.bvh", 50)
    pos, rate = read_bvh(path)
    assert rate == pytest.approx(100.0)
    assert np.allclose(pos["RightHandMiddle1"], hand, atol=1e-4)
    root = bvhio.readAsHierarchy(str(path))
    for f in (0, 17, 49):
        root.loadPose(f)
        for j, _, _ in root.layout():
            assert np.allclose(tuple(j.PositionWorld), pos[j.Name][f], atol=1e-3)


def test_bvh_pair_with_different_frame_counts(tmp_path) -> None:
    a, hand_a = _bvh(tmp_path / "S001C001P001R001A058_p1.bvh", 60)
    b, hand_b = _bvh(tmp_path / "S001C001P001R001A058_p2.bvh", 45)
    rec = read_bvh_pair(a, b, DataFormat(joints={"ShoulderRight": ("RightArm",)}))
    assert rec.n_frames == 60 and rec.fps == pytest.approx(100.0) and rec.name.action == 58
    assert rec.present[:, 0].all() and rec.present[:45, 1].all() and not rec.present[45:, 1].any()
    assert np.allclose(rec.xyz[:, 0, _HAND], hand_a / 100.0, atol=1e-6)  # cm -> m
    assert np.isnan(rec.xyz[45:, 1]).all()  # nothing padded
    pairs, unpaired = pair_files(sorted(tmp_path.glob("*.bvh")), DataFormat())
    assert pairs == [(a, b)] and unpaired == []
    (tmp_path / "lonely_p1.bvh").write_bytes(a.read_bytes())
    pairs, unpaired = pair_files(sorted(tmp_path.glob("*.bvh")), DataFormat())
    assert pairs == [(a, b)] and [f.name for f, _ in unpaired] == ["lonely_p1.bvh"]
    c, _ = _bvh(tmp_path / "fast.bvh", 45, rate=120.0)
    with pytest.raises(SkeletonFormatError, match="frame rate 120 Hz differs from its pair"):
        read_bvh_pair(a, c)


def test_bad_bvh_files(tmp_path) -> None:
    a, _ = _bvh(tmp_path / "x_p1.bvh", 30, names=("Hips", "RightArm", "RightWrist"))
    with pytest.raises(
        SkeletonFormatError,
        match=r"no joint 'RightHandMiddle1'.*joints in the file: Hips, RightArm, RightWrist",
    ):
        read_bvh_pair(a, a)
    lines = a.read_text().splitlines()
    (tmp_path / "cut.bvh").write_text("\n".join(lines[:-5]) + "\n")
    with pytest.raises(
        SkeletonFormatError, match="truncated BVH: 'Frames: 30' but 25 motion lines"
    ):
        read_bvh(tmp_path / "cut.bvh")
    (tmp_path / "half.bvh").write_text("\n".join(lines[:-1] + [lines[-1][:20]]) + "\n")
    with pytest.raises(SkeletonFormatError, match=r"half.bvh:\d+: motion line has"):
        read_bvh(tmp_path / "half.bvh")
    (tmp_path / "none.bvh").write_text("HIERARCHY\nROOT Hips\n")
    with pytest.raises(SkeletonFormatError, match="no MOTION section"):
        read_bvh(tmp_path / "none.bvh")


def test_generated_c3d_has_gaps_and_unlabelled_markers(tmp_path) -> None:
    from irl.data.c3d_format import read_c3d_points
    from irl.data.synth_formats import write_synthetic_c3d

    rng = np.random.default_rng(5)
    rec = synth_recording(0.4, rng, p_spurious=1.0, p_untracked=1.0)
    path = write_synthetic_c3d(tmp_path / "x.c3d", rec, rng, unlabelled=(0,), p_occlusion=1.0)
    labels, points, rate, units = read_c3d_points(path)
    assert rate == 120.0 and units == "mm"
    assert any(lab.startswith("*") for lab in labels)
    assert (points[..., 3] < 0).any()  # gaps are written as residual -1
    back = read_c3d(path)
    assert back.n_bodies == rec.n_bodies - 1  # unlabelled markers are no person


def test_one_loader_for_every_format(corpora, tmp_path) -> None:
    """irl.load_recordings is the corpus loader; load_corpus is its NTU case; a mixed list of
    directories loads every format in one call, NTU first, then C3D, then BVH pairs."""
    import irl
    from irl.data import corpus

    assert irl.load_recordings is corpus.load_recordings
    mixed = corpus.load_recordings(
        [corpora["bvh"], corpora["c3d"], corpora["ntu"]], cache_dir=False, progress=False
    )
    names = [r.path.suffix for r in mixed.recordings]
    assert names == [".skeleton"] * 10 + [".c3d"] * 10 + [".bvh"] * 10 and not mixed.skipped
    ntu = corpus.load_corpus(corpora["ntu"], cache_dir=False, progress=False).recordings
    assert [r.path for r in ntu] == [r.path for r in mixed.recordings[:10]]
    assert all(
        np.array_equal(a.xyz, b.xyz, equal_nan=True)
        for a, b in zip(ntu, mixed.recordings[:10], strict=True)
    )
    files = sorted(corpora["ntu"].glob("*.skeleton"))
    assert corpus.keep_actions(files, [58]) == files and corpus.keep_actions(files, [59]) == []
    assert corpus.keep_actions([tmp_path / "no_ntu_name.c3d"], [58]) == []
    with pytest.raises(InvalidParameterError, match="jobs must be >= 1, got 0"):
        corpus.load_recordings(corpora["c3d"], jobs=0, progress=False)
