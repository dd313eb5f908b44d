"""NTU .skeleton reader/writer (irl.data.ntu), loading an NTU corpus (irl.data.corpus) and the action table (irl.data.actions)."""

from __future__ import annotations

import logging
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from irl.data import _ntu_fast, _ntu_kernel, ntu
from irl.data.actions import TWO_PERSON_ACTIONS, action_name, is_two_person, parse_action_id
from irl.data.corpus import CorpusResult, default_cache_dir, load_corpus
from irl.data.ntu import parse_skeleton_text, read_skeleton, write_skeleton
from irl.data.recording import NtuName, Recording
from irl.data.synth import synth_recording, write_synthetic_corpus
from irl.errors import InvalidParameterError, SkeletonFormatError
from irl.ranges import COORDINATE_LIMIT_M

# ---------------------------------------------------------------------------------------------
# A real-format file written by hand: 4 frames (one with no body), bodies A, B, C (C only in
# the second half), CRLF line endings, the body/joint lines of a real NTU file
# (mocap-data.md), an inferred hand, an untracked all-zero joint, zero leaf orientations.
# ---------------------------------------------------------------------------------------------
ID_A, ID_B, ID_C = 72057594037934592, 72057594037934593, 72057594037934599
BODY_A = "72057594037934592 0 1 1 0 0 0 -0.007888065 -0.2749166 2"  # real body line
BODY_B = "72057594037934593 0 1 2 1 3 0 0.01 -0.05 2"
BODY_C = "72057594037934599 8 0 0 0 0 1 0.5 0.25 1"
REAL_JOINT = (
    "1.067763 0.01761447 3.249939 377.2903 206.5004 1325.108 562.327 "
    "0.8164006 -0.1097839 -0.5654604 0.04113445 2"
)  # real joint line
LEAVES = (3, 15, 19, 21, 22, 23, 24)


def _joint_line(body: int, frame: int, j: int) -> str:
    """Joint j of a body in a frame, as the SDK would print it (7 significant digits)."""
    if body == 0 and frame == 0 and j == 0:
        return REAL_JOINT
    if body == 1 and frame == 0 and j == 7:
        return "0 0 0 0 0 0 0 0 0 0 0 0"  # untracked joint, reported as zeros
    x = f"{0.5 * body - 0.02 * j + 0.001 * frame:.7g}"
    y = f"{0.69 - 0.052 * j:.7g}"
    z = f"{3.2 + 0.3 * body + 0.001 * j:.7g}"
    q = (0.01 * (j + 10), -0.01 * (j + 11), 0.01 * (j + 12), -0.001 * (j % 10 + 1))
    orient = "0 0 0 0" if j in LEAVES else " ".join(f"{v:.7g}" for v in q)
    state = 1 if (body == 0 and j == 11 and frame == 0) else 2
    return f"{x} {y} {z} {200 + j}.5 {150 + j}.25 {900 + j}.125 {500 + j}.75 {orient} {state}"


def _body_block(body: int, frame: int) -> list[str]:
    head = (BODY_A, BODY_B, BODY_C)[body]
    return [head, "25"] + [_joint_line(body, frame, j) for j in range(25)]


FRAMES = [[0, 1], [], [1, 0, 2], [2]]  # bodies listed in each frame, in file order
LINES = ["4"]
for _f, _bodies in enumerate(FRAMES):
    LINES.append(str(len(_bodies)))
    for _b in _bodies:
        LINES.extend(_body_block(_b, _f))
FIXTURE = ("\r\n".join(LINES) + "\r\n \r\n\r\n").encode()  # trailing blank lines and spaces
NAME = "S032C001P106R002A107.skeleton"


def _parse_fixture() -> Recording:
    return parse_skeleton_text(FIXTURE, NAME)


def test_fixture_structure_and_ids():
    """Frames, bodies in first-appearance order, exact int64 bodyIDs, presence, name."""
    rec = _parse_fixture()
    assert rec.n_frames == 4 and rec.n_bodies == 3
    assert rec.body_ids.dtype == np.int64
    assert rec.body_ids.tolist() == [ID_A, ID_B, ID_C]  # exact: float64 would merge them
    assert int(rec.body_ids[0]) == 72057594037934592
    np.testing.assert_array_equal(
        rec.present, [[True, True, False], [False, False, False], [True, True, True],
                      [False, False, True]]
    )  # fmt: skip
    assert rec.name == NtuName(setup=32, camera=1, performer=106, replication=2, action=107)
    assert rec.path == Path(NAME)
    np.testing.assert_array_equal(rec.extra["body_slot"][2], [1, 0, 2])  # B, A, C in frame 3


def test_fixture_values():
    """Every field of the real lines lands in the right array with the right value."""
    rec = _parse_fixture()
    np.testing.assert_array_equal(rec.xyz[0, 0, 0], [1.067763, 0.01761447, 3.249939])
    np.testing.assert_array_equal(rec.extra["depth_xy"][0, 0, 0], [377.2903, 206.5004])
    np.testing.assert_array_equal(rec.extra["color_xy"][0, 0, 0], [1325.108, 562.327])
    np.testing.assert_array_equal(
        rec.extra["orientation"][0, 0, 0], [0.8164006, -0.1097839, -0.5654604, 0.04113445]
    )
    np.testing.assert_array_equal(rec.extra["lean"][0, 0], [-0.007888065, -0.2749166])
    assert rec.extra["hand_left_confidence"][0, 0] == 1
    assert rec.extra["hand_left_state"][0, 1] == 2
    assert rec.extra["hand_right_state"][0, 1] == 3
    assert rec.extra["clipped_edges"][2, 2] == 8
    assert rec.extra["is_restricted"][3, 2] == 1
    assert rec.extra["body_tracking"][3, 2] == 1
    # Tracking states: inferred hand, untracked zero joint, tracked otherwise, -1 when absent.
    assert rec.tracking.dtype == np.int8
    assert rec.tracking[0, 0, 11] == 1
    assert rec.tracking[0, 1, 7] == 0
    np.testing.assert_array_equal(rec.xyz[0, 1, 7], [0.0, 0.0, 0.0])
    assert rec.tracking[2, 0, 11] == 2
    assert (rec.tracking[1] == -1).all() and np.isnan(rec.xyz[1]).all()
    assert np.isnan(rec.extra["depth_xy"][0, 2]).all() and rec.extra["hand_left_state"][0, 2] == -1
    # Leaf joints carry zero orientations.
    np.testing.assert_array_equal(rec.extra["orientation"][0, 0, list(LEAVES)], 0.0)
    # Every joint line against an independent float() of its tokens.
    for f, bodies in enumerate(FRAMES):
        for b in bodies:
            for j in range(25):
                vals = [float(t) for t in _joint_line(b, f, j).split()]
                np.testing.assert_array_equal(rec.xyz[f, b, j], vals[0:3])
                np.testing.assert_array_equal(rec.extra["orientation"][f, b, j], vals[7:11])
                assert rec.tracking[f, b, j] == vals[11]


def test_fixture_valid_joint_mask():
    """valid_joint drops the untracked zero joint and absent bodies."""
    rec = _parse_fixture()
    valid = rec.valid_joint(7)
    assert not valid[0, 1] and valid[0, 0] and not valid[1].any()
    assert rec.valid_joint(11)[0, 0]  # inferred counts by default
    assert not rec.valid_joint(11, min_tracking=2)[0, 0]


def test_lf_and_leading_blanks_parse_the_same():
    """LF endings and blanks at line starts (reference path) give the same recording."""
    crlf = _parse_fixture()
    for text in (FIXTURE.replace(b"\r\n", b"\n"), FIXTURE.replace(b"\r\n", b"\r\n  \t")):
        other = parse_skeleton_text(text, NAME)
        np.testing.assert_array_equal(other.xyz, crlf.xyz)
        np.testing.assert_array_equal(other.tracking, crlf.tracking)
        np.testing.assert_array_equal(other.body_ids, crlf.body_ids)


def test_write_reproduces_the_fixture_exactly(tmp_path):
    """write_skeleton prints the NTU layout: parse -> write gives back the same bytes."""
    out = write_skeleton(tmp_path / NAME, _parse_fixture())
    assert out == tmp_path / NAME
    expected = FIXTURE.rstrip(b" \r\n") + b"\r\n"
    assert out.read_bytes() == expected
    assert [p.name for p in tmp_path.iterdir()] == [NAME]  # no temporary left behind
    lf = write_skeleton(tmp_path / "lf.skeleton", _parse_fixture(), newline="\n")
    assert lf.read_bytes() == expected.replace(b"\r\n", b"\n")


def _round7(a: np.ndarray) -> np.ndarray:
    flat = [float(f"{v:.7g}") if np.isfinite(v) else v for v in np.asarray(a, float).ravel()]
    return np.array(flat).reshape(np.shape(a))


def test_synth_round_trip_equals_to_printed_precision(tmp_path, rng):
    """synth -> write -> read gives every field back, rounded to the 7 printed digits."""
    rec = synth_recording(0.4, rng, n_frames=40, p_untracked=1.0, p_dropped=1.0)
    path = write_skeleton(tmp_path / "S020C001P001R001A107.skeleton", rec)
    back = read_skeleton(path)
    assert back.name == NtuName(20, 1, 1, 1, 107)
    np.testing.assert_array_equal(back.body_ids, rec.body_ids)
    np.testing.assert_array_equal(back.present, rec.present)
    np.testing.assert_array_equal(back.tracking, rec.tracking)
    np.testing.assert_array_equal(back.xyz, _round7(rec.xyz))
    for key in ("depth_xy", "color_xy", "orientation", "lean"):
        np.testing.assert_array_equal(back.extra[key], _round7(rec.extra[key]), err_msg=key)
    for key in ("hand_left_state", "hand_right_confidence", "body_tracking", "body_slot"):
        np.testing.assert_array_equal(back.extra[key], rec.extra[key], err_msg=key)
    # Writing what was read reproduces the file byte for byte.
    again = write_skeleton(tmp_path / "again.skeleton", back)
    assert again.read_bytes() == path.read_bytes()


# Both token scanners: the numba kernel (the default when numba is installed) and numpy's.
_SCANNERS = [False, True]  # numpy scan, numba kernel (numba is a dependency: no silent skip)


@pytest.fixture(params=_SCANNERS, ids=lambda k: "kernel" if k else "numpy")
def scanner(request, monkeypatch):
    monkeypatch.setattr(_ntu_fast, "_USE_KERNEL", request.param)
    return request.param


def test_fast_path_agrees_with_reference_parser(rng, tmp_path, scanner):
    """The vectorised parser and the line-by-line reference give identical arrays."""
    rec = synth_recording(0.3, rng, n_frames=35, p_spurious=1.0)
    data = write_skeleton(tmp_path / "a.skeleton", rec).read_bytes()
    for text in (data, FIXTURE):
        fast, ref = ntu._parse_fast(text), ntu._parse_reference(text, None)
        for field in ("frame", "slot", "ids", "body", "joints"):
            np.testing.assert_array_equal(getattr(fast, field), getattr(ref, field))
        assert fast.n_frames == ref.n_frames


def test_numbers_convert_exactly_like_float(scanner):
    """The SWAR number conversion equals float() (and int()) on every kind of token."""
    gen = np.random.default_rng(1)
    tokens = []
    for fmt in ("%.7g", "%.3f", "%d", "%.10g", "%.1f", "%.12f", "%.15g", "%.16g", "%g"):
        for x in gen.normal(size=400) * 10.0 ** gen.integers(-4, 7, size=400):
            tokens.append(fmt % x)
    tokens += ["0", "-0", "5.", ".5", "-.5", "+3", "+.25", "1e5", "4.172325E-07",
               "1234567890123456", "9007199254740993", "0.9999999999999999",
               "72057594037934592", "-72057594037934592", "9223372036854775807",
               "0000000000000000000001", "12345678901234567890"]  # fmt: skip
    scanned = _ntu_fast._scan(" ".join(tokens).encode())
    for k, tok in enumerate(tokens):
        value = float(tok)
        assert scanned.values[k] == value and np.signbit(scanned.values[k]) == np.signbit(value)
        is_int = tok.lstrip("+-").isdigit()
        assert scanned.is_int[k] == is_int, tok
        if is_int and 2**53 < abs(int(tok)) < 2**63:
            assert scanned.exact_ok[k] and scanned.exact[k] == int(tok), tok


# ---------------------------------------------------------------------------------------------
# Malformed input: one error type, with the file, the 1-based line and what was expected.
# ---------------------------------------------------------------------------------------------
def _replace_line(text: bytes, lineno: int, new: bytes) -> bytes:
    lines = text.split(b"\r\n")
    lines[lineno - 1] = new
    return b"\r\n".join(lines)


_CASES = {
    "empty file": (b"", 1, "frame count"),
    "only spaces": (b"  \r\n ", 1, "frame count"),
    "truncated in a body line": (FIXTURE[: FIXTURE.index(b"72057594037934593")] + b"7205",
                                 3 + 27, "body line"),
    "garbage coordinate": (_replace_line(FIXTURE, 5, REAL_JOINT.replace("3.249939", "3.2x").encode()),
                           5, "z of joint 1"),
    "joint count 24": (_replace_line(FIXTURE, 4, b"24"), 4, "joint count 25"),
    "13 values on a joint line": (_replace_line(FIXTURE, 5, (REAL_JOINT + " 7").encode()), 5,
                                  "12 values"),
    "negative body count": (_replace_line(FIXTURE, 2, b"-1"), 2, "non-negative integer"),
    "fractional body count": (_replace_line(FIXTURE, 2, b"2.0"), 2, "an integer"),
    "tracking state 3": (_replace_line(FIXTURE, 5, REAL_JOINT[:-1].encode() + b"3"), 5,
                         "trackingState"),
    "nan coordinate": (_replace_line(FIXTURE, 5, REAL_JOINT.replace("1.067763", "nan").encode()),
                       5, "a number"),
    "infinite coordinate": (_replace_line(FIXTURE, 5, REAL_JOINT.replace("1.067763", "1e999").encode()),
                            5, "finite"),
    "bodyID beyond int64": (_replace_line(FIXTURE, 3, BODY_A.replace("72057594037934592", "9223372036854775808").encode()),
                            3, "bodyID"),
    "same bodyID twice in a frame": (_replace_line(FIXTURE, 30, BODY_A.encode()), 30,
                                     "not yet used"),
    "blank line inside": (_replace_line(FIXTURE, 4, b"\r\n25"), 4, "blank line"),
    "non-UTF-8 byte": (_replace_line(FIXTURE, 6, b"\xff\xfe 1"), 6, "byte 0xff"),
    "frame count too large": (_replace_line(FIXTURE, 1, b"5"), 168, "body count of frame 5"),
    "trailing data": (FIXTURE.rstrip() + b"\r\n1\r\n", 168, "end of file"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(_CASES))
def test_malformed_input_names_file_line_and_expectation(case):
    """Each malformed input raises SkeletonFormatError at the offending line."""
    text, line, fragment = _CASES[case]
    with pytest.raises(SkeletonFormatError) as info:
        parse_skeleton_text(text, "bad.skeleton")
    err = info.value
    assert err.line == line, str(err)
    assert err.path == Path("bad.skeleton")
    assert fragment in err.expected, str(err)
    assert str(err).startswith(f"bad.skeleton:{line}: expected")


def test_fixture_line_numbers_used_above():
    """The line numbers in the cases above refer to the right lines of the fixture."""
    lines = FIXTURE.split(b"\r\n")
    assert lines[2].startswith(b"72057594037934592") and lines[3] == b"25"
    assert lines[1] == b"2" and lines[29] == b"72057594037934593 0 1 2 1 3 0 0.01 -0.05 2"
    assert len([x for x in lines if x.strip()]) == 167  # so 'end of file' is line 168


def test_read_skeleton_reports_the_path(tmp_path):
    """Errors from a file on disk carry its path; missing files raise OSError."""
    bad = tmp_path / "S001C001P001R001A050.skeleton"
    bad.write_bytes(FIXTURE[:200])
    with pytest.raises(SkeletonFormatError) as info:
        read_skeleton(bad)
    assert info.value.path == bad and str(bad) in str(info.value)
    with pytest.raises(OSError):
        read_skeleton(tmp_path / "missing.skeleton")


# Mutations of a valid file for the fuzzer.
_GARBAGE = [b"abc", b"1.2.3", b"nan", b"inf", b"-", b".", b"1e", b"e5", b"0x10", b"1_0", b"++1",
            b"9" * 30, b"2.5", b"-1", b"\xff", b"\x00", b"1-2", b"25", b"0", b"3"]  # fmt: skip
_TOKEN_SPANS = [(m.start(), m.end()) for m in re.finditer(rb"\S+", FIXTURE)]


@st.composite
def _mutated(draw) -> bytes:
    kind = draw(
        st.sampled_from(["truncate", "token", "count", "insert", "line", "layout", "random"])
    )
    data = FIXTURE
    if kind == "truncate":
        return data[: draw(st.integers(0, len(data)))]
    if kind == "token":
        s, e = draw(st.sampled_from(_TOKEN_SPANS))
        new = draw(st.one_of(st.sampled_from(_GARBAGE), st.binary(max_size=4)))
        return data[:s] + new + data[e:]
    if kind == "count":
        lineno = draw(st.sampled_from([0, 1, 3, 29, 30]))  # frame/body/joint counts
        lines = data.split(b"\r\n")
        lines[lineno] = str(draw(st.integers(-3, 30))).encode()
        return b"\r\n".join(lines)
    if kind == "insert":
        at = draw(st.integers(0, len(data)))
        return data[:at] + draw(st.binary(min_size=1, max_size=8)) + data[at:]
    if kind == "line":
        lines = data.split(b"\r\n")
        i = draw(st.integers(0, len(lines) - 1))
        if draw(st.booleans()):
            del lines[i]
        else:
            lines.insert(i, lines[i])
        return b"\r\n".join(lines)
    if kind == "layout":  # blank lines, split lines, joined lines, stray spaces
        at = draw(st.integers(0, len(data)))
        new = draw(st.sampled_from([b"\r\n", b"\n", b" ", b"\t", b"\r\n\r\n", b"\r"]))
        how = draw(st.sampled_from(["insert", "replace", "move"]))
        if how == "insert":
            return data[:at] + new + data[at:]
        nl = draw(st.sampled_from([m.start() for m in re.finditer(rb"\r\n", data)]))
        data = data[:nl] + (new if how == "replace" else b" ") + data[nl + 2 :]
        if how == "move":  # the same number of lines, one break elsewhere
            spaces = [m.start() for m in re.finditer(rb" ", data)]
            at = draw(st.sampled_from(spaces))
            data = data[:at] + b"\r\n" + data[at + 1 :]
        return data
    return draw(st.binary(max_size=300))


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mutated())
def test_fuzz_reader_raises_only_its_own_error(data):
    """Arbitrary damage gives a recording or a SkeletonFormatError with a sane line number;
    the fast path never accepts what the reference parser rejects, and agrees with it."""
    n_lines = data.count(b"\n") + 1
    try:
        ref = ntu._parse_reference(data, "fuzz.skeleton")
    except SkeletonFormatError as exc:
        ref_err = exc
        ref = None
    try:
        rec = parse_skeleton_text(data, "fuzz.skeleton")
    except SkeletonFormatError as exc:
        assert exc.line is not None and 1 <= exc.line <= n_lines + 1, (exc.line, n_lines)
        if ref is not None:  # parsed, but a coordinate no camera sees: the line that holds it
            assert "from the camera" in str(exc)
            xyz = [float(v) for v in data.splitlines()[exc.line - 1].split()[:3]]
            assert max(abs(v) for v in xyz) > COORDINATE_LIMIT_M
            return
        assert str(exc) == str(ref_err)
        return
    assert ref is not None, "the fast path accepted what the reference rejects"
    assert isinstance(rec, Recording) and rec.n_frames == ref.n_frames
    try:
        fast = ntu._parse_fast(data)
    except ntu._Reject:  # allowed: the fast path may leave unusual layouts to the reference
        return
    for field in ("frame", "slot", "ids", "body", "joints"):
        np.testing.assert_array_equal(getattr(fast, field), getattr(ref, field))


_TOKEN_BYTES = b"0123456789" * 3 + b"..--++eE \t\r\n\x00\xff9"


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.one_of(
        _mutated(),
        st.lists(st.sampled_from(list(_TOKEN_BYTES)), max_size=120).map(bytes),
        st.lists(
            st.one_of(
                st.floats(allow_nan=False, allow_infinity=False).map(lambda x: f"{x:.7g}"),
                st.integers(-(2**65), 2**65).map(str),
                st.sampled_from([g.decode("latin-1") for g in _GARBAGE]),
            ),
            max_size=30,
        ).map(lambda toks: " ".join(toks).encode("latin-1")),
    )
)
def test_kernel_scan_equals_numpy_scan(data):
    """The numba scanner finds the same tokens as the numpy one and converts the same ones to
    the same doubles (bit for bit), leaving the same ones to the per-token rules."""
    assert _ntu_kernel.AVAILABLE, "numba is a dependency of mjcost; the kernel must compile"
    got = _ntu_kernel.scan_tokens(data)
    want = _ntu_fast._scan_numpy(data)
    starts, ends, values, ok, is_int, exact, exact_ok = got
    for name, a, b in zip(("starts", "ends", "ok", "exact", "exact_ok"), (starts, ends, ok, exact, exact_ok), (want[0], want[1], want[3], want[5], want[6]), strict=True):  # fmt: skip
        np.testing.assert_array_equal(a, b, err_msg=name)
    np.testing.assert_array_equal(values[ok].view(np.uint64), want[2][ok].view(np.uint64))
    np.testing.assert_array_equal(is_int[ok], want[4][ok])


# ---------------------------------------------------------------------------------------------
# write_skeleton input checks
# ---------------------------------------------------------------------------------------------
def test_write_rejects_non_finite_present_body_and_keeps_old_file(tmp_path):
    """A NaN coordinate of a present body is refused; an existing file stays intact."""
    rec = _parse_fixture()
    target = write_skeleton(tmp_path / "x.skeleton", rec)
    before = target.read_bytes()
    xyz = rec.xyz.copy()
    xyz[0, 0, 5, 1] = np.nan
    broken = Recording(xyz, rec.tracking, rec.present, rec.body_ids, extra=rec.extra)
    with pytest.raises(InvalidParameterError, match="non-finite"):
        write_skeleton(target, broken)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.skeleton"]


# ---------------------------------------------------------------------------------------------
# Corpus loader
# ---------------------------------------------------------------------------------------------
@pytest.fixture
def corpus(tmp_path) -> tuple[Path, list[Path], Path]:
    """4 good files of two actions, one corrupt file and one file without an NTU name."""
    root = tmp_path / "corpus"
    good = write_synthetic_corpus(
        root, {107: 0.5, 113: 0.2}, n_demos=2, rng=np.random.default_rng(5)
    )
    bad = root / "S001C001P001R001A058.skeleton"
    bad.write_bytes(FIXTURE[:3000])
    other = root / "nested" / "recording.skeleton"
    other.parent.mkdir()
    other.write_bytes(FIXTURE)
    return root, good, bad


def test_corpus_loader_skips_and_lists_bad_files(corpus, tmp_path):
    """Bad files are skipped with the parser's message; the rest load in file order."""
    root, good, bad = corpus
    res = load_corpus(root, cache_dir=tmp_path / "cache", progress=False)
    assert isinstance(res, CorpusResult)
    assert len(res.recordings) == len(good) + 1  # + the non-NTU-named file
    assert [s.file for s in res.skipped] == [bad]
    assert str(bad) in res.skipped[0].reason and "expected" in res.skipped[0].reason
    assert sorted(r.path for r in res.recordings) == sorted(
        good + [root / "nested" / "recording.skeleton"]
    )


def test_corpus_loader_selects_actions(corpus, tmp_path):
    """actions= keeps files by the A field of their NTU name only."""
    root, good, _ = corpus
    res = load_corpus(root, actions=[113], cache_dir=False, progress=False)
    assert {r.name.action for r in res.recordings} == {113}
    assert len(res.recordings) == sum(p.name.endswith("A113.skeleton") for p in good)
    assert res.skipped == []
    res = load_corpus(root, actions=[58], cache_dir=False, progress=False)
    assert res.recordings == [] and len(res.skipped) == 1


def test_corpus_loader_strict_raises_first_error(corpus, tmp_path):
    """strict=True re-raises the (first) bad file's error, naming it."""
    root, _, bad = corpus
    with pytest.raises(SkeletonFormatError) as info:
        load_corpus(root, strict=True, cache_dir=tmp_path / "c", progress=False)
    assert info.value.path == bad and info.value.line is not None


def test_corpus_loader_parallel_matches_serial(corpus, tmp_path):
    """jobs=2 (process pool) loads the same recordings and skips the same files."""
    root, _, bad = corpus
    serial = load_corpus(root, jobs=1, cache_dir=False, progress=False)
    parallel = load_corpus(root, jobs=2, cache_dir=tmp_path / "pc", progress=False)
    assert [s.file for s in parallel.skipped] == [bad]
    assert [r.path for r in parallel.recordings] == [r.path for r in serial.recordings]
    for a, b in zip(parallel.recordings, serial.recordings, strict=True):
        np.testing.assert_array_equal(a.xyz, b.xyz)
        np.testing.assert_array_equal(a.body_ids, b.body_ids)
    with pytest.raises(SkeletonFormatError):
        load_corpus(root, jobs=2, strict=True, cache_dir=False, progress=False)


def test_cache_is_hit_on_second_run(corpus, tmp_path, monkeypatch):
    """The second run reads the cache: parsing is disabled and the results are equal."""
    root, good, _ = corpus
    cache = tmp_path / "cache"
    first = load_corpus(good, cache_dir=cache, progress=False)
    assert len(list(cache.glob("*.npz"))) == len(good)

    def fail(*args, **kwargs):
        raise AssertionError("parsed again despite the cache")

    monkeypatch.setattr(ntu, "parse_skeleton_text", fail)
    second = load_corpus(good, cache_dir=cache, progress=False)
    assert len(second.recordings) == len(good) and second.skipped == []
    for a, b in zip(first.recordings, second.recordings, strict=True):
        assert a.path == b.path and a.name == b.name
        np.testing.assert_array_equal(a.xyz, b.xyz)
        np.testing.assert_array_equal(a.tracking, b.tracking)
        np.testing.assert_array_equal(a.body_ids, b.body_ids)
        assert a.extra.keys() == b.extra.keys()
        for key in a.extra:
            np.testing.assert_array_equal(a.extra[key], b.extra[key])


def test_corrupt_cache_entry_is_ignored_and_rewritten(corpus, tmp_path, caplog):
    """A damaged .npz is not trusted: the file is parsed again and the entry replaced."""
    _, good, _ = corpus
    cache = tmp_path / "cache"
    first = load_corpus(good[:1], cache_dir=cache, progress=False).recordings[0]
    (entry,) = cache.glob("*.npz")
    entry.write_bytes(b"PK\x03\x04 not really a zip")
    with caplog.at_level(logging.WARNING, logger="irl.data.corpus"):
        again = load_corpus(good[:1], cache_dir=cache, progress=False).recordings[0]
    assert "corrupt cache entry" in caplog.text
    np.testing.assert_array_equal(again.xyz, first.xyz)
    with np.load(entry) as z:  # rewritten with valid content
        np.testing.assert_array_equal(z["xyz"], first.xyz)


def test_default_cache_dir_honours_environment(monkeypatch, tmp_path):
    """MJCOST_CACHE_DIR moves the cache; otherwise it lives under ~/.cache/mjcost/ntu."""
    monkeypatch.setenv("MJCOST_CACHE_DIR", str(tmp_path / "c"))
    assert default_cache_dir() == tmp_path / "c" / "ntu"
    monkeypatch.delenv("MJCOST_CACHE_DIR")
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / ".cache" / "mjcost" / "ntu"


def test_corpus_loader_rejects_bad_jobs(tmp_path):
    with pytest.raises(InvalidParameterError, match="jobs"):
        load_corpus(tmp_path, jobs=0, progress=False)


# ---------------------------------------------------------------------------------------------
# Action table
# ---------------------------------------------------------------------------------------------
def test_two_person_action_table():
    """A050-A060 and A106-A120, with the official names of the two actions used here."""
    assert sorted(TWO_PERSON_ACTIONS) == list(range(50, 61)) + list(range(106, 121))
    assert action_name(107) == "wield knife towards other person"
    assert action_name(113) == "cheers and drink"
    assert is_two_person(58) and not is_two_person(1) and not is_two_person(61)
    with pytest.raises(InvalidParameterError, match="A107"):
        action_name(1)
    assert parse_action_id("A107") == 107 and parse_action_id("058") == 58
    with pytest.raises(InvalidParameterError):
        parse_action_id("knife")


def test_a_far_coordinate_is_reported_on_its_own_line(tmp_path) -> None:
    """A parsed file with a joint 1e30 m from the camera names the line that holds it."""
    rec = synth_recording(0.3, np.random.default_rng(5), action=58, n_frames=30, p_dropped=0.0)
    path = tmp_path / "S001C001P001R001A058.skeleton"
    write_skeleton(path, rec)
    lines = path.read_bytes().split(b"\r\n")
    # frame 3's second body, joint 7: lines are counted as the NTU layout lays them out
    at = 1
    for _ in range(3):
        nb = int(lines[at])
        at += 1 + nb * 27
    nb = int(lines[at])
    assert nb >= 2
    target = at + 1 + 1 * 27 + 2 + 7  # 0-based index of the joint line
    parts = lines[target].split(b" ")
    parts[0] = b"1e30"
    lines[target] = b" ".join(parts)
    path.write_bytes(b"\r\n".join(lines))
    with pytest.raises(SkeletonFormatError, match="from the camera") as exc:
        read_skeleton(path)
    assert exc.value.line == target + 1
