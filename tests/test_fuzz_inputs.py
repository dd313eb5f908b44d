"""Fuzzing the places a number or a file enters mjcost (issue 24).

Hypothesis mutates valid C3D and BVH files, task-file values and command-line numbers. Every
outcome must be either a valid result (a recording whose rate and coordinates are in range, a
task whose values are in range, a parsed option in range) or an ``MjcostError`` / argparse exit
code 2 -- never another exception -- and each example must finish within the deadline (a hang
fails it). Example counts are kept small so the suite stays fast; ``benchmarks/probe_hostile.py``
runs the long version.
"""

from __future__ import annotations

import atexit
import math
import shutil
import struct
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from irl.data.bvh_format import read_bvh
from irl.data.c3d_format import read_c3d
from irl.data.ntu import parse_skeleton_text, write_skeleton
from irl.data.synth import reach_recording
from irl.data.synth_formats import write_synthetic_bvh, write_synthetic_c3d
from irl.errors import MjcostError
from irl.ranges import COORDINATE_LIMIT_M, RANGES, RATE_HZ
from mjcost.app.cli import build_parser
from mjcost.app.ranges import OPTION_RANGES, TASK_RANGES
from mjcost.app.tasks import Task

FUZZ = settings(
    max_examples=40,
    deadline=3000,  # [ms] per example: a hang or a giant allocation fails it
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    derandomize=True,  # the same examples on every run: a failure is reproducible
)

_TMP = Path(tempfile.mkdtemp(prefix="mjcost-fuzz-"))  # the seed files, shared by the properties
atexit.register(shutil.rmtree, _TMP, ignore_errors=True)
_REC = reach_recording(n_frames=24)
_C3D = write_synthetic_c3d(_TMP / "S001C001P001R001A107.c3d", _REC, np.random.default_rng(0))
_BVH = write_synthetic_bvh(_TMP, "S001C001P001R001A107", _REC, bodies=(0, 1))
_C3D_BYTES = _C3D.read_bytes()
_NTU_LINES = write_skeleton(_TMP / "S001C001P001R001A107.skeleton", _REC).read_text().splitlines()
_BVH_TEXT = _BVH[0].read_text()


def _assert_sane(rec) -> None:
    assert RATE_HZ.contains(rec.fps)
    finite = rec.xyz[np.isfinite(rec.xyz)]
    assert finite.size == 0 or np.abs(finite).max() <= COORDINATE_LIMIT_M


# ----------------------------------------------------------------------------- C3D
_HEADER_FIELDS = {  # byte offset -> struct format of the C3D header words that matter
    2: "<H",  # point count
    6: "<H",  # first frame
    8: "<H",  # last frame
    12: "<f",  # scale
    16: "<H",  # data-start block
    20: "<f",  # frame rate
}


@FUZZ
@given(
    field=st.sampled_from(sorted(_HEADER_FIELDS)),
    value=st.one_of(
        st.integers(0, 65535),
        st.floats(allow_nan=True, allow_infinity=True, width=32),
    ),
    cut=st.one_of(st.none(), st.integers(0, len(_C3D_BYTES))),
    flips=st.lists(st.tuples(st.integers(0, len(_C3D_BYTES) - 1), st.integers(0, 255)), max_size=6),
)
def test_fuzz_c3d_reader(tmp_path_factory, field, value, cut, flips) -> None:
    b = bytearray(_C3D_BYTES)
    fmt = _HEADER_FIELDS[field]
    v = int(value) if fmt == "<H" and not isinstance(value, float) else value
    if fmt == "<H" and isinstance(v, float):
        v = 0 if not math.isfinite(v) else int(abs(v)) % 65536
    b[field : field + struct.calcsize(fmt)] = struct.pack(fmt, v)
    for i, x in flips:
        b[i] = x
    if cut is not None:
        b = b[:cut]
    f = tmp_path_factory.mktemp("c3d") / "S001C001P001R001A107.c3d"
    f.write_bytes(bytes(b))
    try:
        rec = read_c3d(f)
    except MjcostError as exc:
        assert str(f) in str(exc)  # the message names the file
        return
    _assert_sane(rec)


# ----------------------------------------------------------------------------- BVH
_TOKENS = ["0", "-1", "1e-12", "1e-9", "1e300", "inf", "nan", "abc", "", "1e30", "0.0083333"]


@FUZZ
@given(
    line=st.integers(0, _BVH_TEXT.count("\n")),
    token=st.sampled_from(_TOKENS),
    mode=st.sampled_from(["replace_value", "delete", "duplicate", "frame_time", "frames"]),
)
def test_fuzz_bvh_reader(tmp_path_factory, line, token, mode) -> None:
    lines = _BVH_TEXT.splitlines()
    i = min(line, len(lines) - 1)
    if mode == "replace_value":
        parts = lines[i].split()
        if parts:
            parts[len(parts) // 2] = token
        lines[i] = " ".join(parts)
    elif mode == "delete":
        del lines[i]
    elif mode == "duplicate":
        lines.insert(i, lines[i])
    elif mode == "frame_time":
        k = next(j for j, x in enumerate(lines) if x.startswith("Frame Time"))
        lines[k] = f"Frame Time: {token}"
    else:
        k = next(j for j, x in enumerate(lines) if x.startswith("Frames:"))
        lines[k] = f"Frames: {token}"
    f = tmp_path_factory.mktemp("bvh") / "a_p1.bvh"
    f.write_text("\n".join(lines) + "\n")
    try:
        positions, rate = read_bvh(f)
    except MjcostError as exc:
        assert str(f) in str(exc)
        return
    assert RATE_HZ.contains(rate)
    assert all(p.ndim == 2 and p.shape[1] == 3 for p in positions.values())


# ----------------------------------------------------------------------------- NTU
@FUZZ
@given(
    edits=st.lists(
        st.tuples(
            st.integers(0, len(_NTU_LINES) - 1),
            st.sampled_from([*_TOKENS, "999999999", "26", "2", "1e30 1e30 1e30"]),
            st.booleans(),
        ),
        min_size=1,
        max_size=4,
    )
)
def test_fuzz_ntu_reader(edits) -> None:
    lines = list(_NTU_LINES)
    for i, token, whole in edits:
        parts = lines[i].split()
        if whole or not parts:
            lines[i] = token
        else:
            parts[len(parts) // 2] = token
            lines[i] = " ".join(parts)
    path = _TMP / "S001C001P001R001A107.skeleton"
    try:
        rec = parse_skeleton_text("\n".join(lines) + "\n", path)
    except MjcostError as exc:
        assert str(path) in str(exc)
        return
    _assert_sane(rec)


# ----------------------------------------------------------------------------- task files
_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(2**70), 2**70),
    st.booleans(),
    st.text(max_size=5),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=9),
    st.lists(st.integers(-(2**40), 2**40), max_size=3),
)


@FUZZ
@given(key=st.sampled_from(sorted(TASK_RANGES)), value=_VALUES)
def test_fuzz_task_values(tmp_path_factory, key, value) -> None:
    d = tmp_path_factory.mktemp("task")
    (d / "r.skeleton").write_text("")
    section, name = key
    raw = {"task": {"name": "t", "recordings": [str(d / "r.skeleton")]}, section: {name: value}}
    try:
        task = Task.from_dict(raw, source=d / "t.toml")
    except MjcostError as exc:
        assert name in str(exc) or section in str(exc)
        return
    got = getattr(getattr(task, section), name)
    kind = RANGES[TASK_RANGES[key]]
    for v in got if isinstance(got, tuple) else (got,):
        assert v is None or isinstance(v, str) or kind.contains(v), (key, v)


# ----------------------------------------------------------------------------- CLI options
_PARSER = build_parser()
_REQUIRED = {
    "learn": ["learn", "d"],
    "plan": ["plan", "--recording", "r", "--radius", "0.3"],
    "stream": ["stream", "--recording", "r", "--radius", "0.3"],
    "synth": ["synth", "--action", "107=0.3", "o"],
    "gridworld": ["gridworld"],
    "validate": ["validate", "--plan-dir", "p"],
    "render": ["render", "--plan-dir", "p"],
    "export": ["export", "--plan-dir", "p", "--spheres", "s.json"],
    "run": ["run", "t.toml"],
    "demo": ["demo"],
}


def _options() -> list[tuple[str, str, int]]:
    import argparse

    sub = next(a for a in _PARSER._actions if isinstance(a, argparse._SubParsersAction))
    out = []
    for cmd, sp in sub.choices.items():
        for a in sp._actions:
            opt = next((o for o in a.option_strings if o in OPTION_RANGES), None)
            if opt is not None and cmd in _REQUIRED:
                n = a.nargs if isinstance(a.nargs, int) else 1
                out.append((cmd, opt, n))
    return out


_OPTS = _options()


@FUZZ
@given(
    which=st.sampled_from(_OPTS),
    text=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(-(2**70), 2**70).map(str),
        st.sampled_from(["nan", "inf", "-inf", "1e-300", "1e300", "1e18", "0x10", "", "abc"]),
    ),
)
def test_fuzz_numeric_options(which, text) -> None:
    cmd, opt, n = which
    argv = [*_REQUIRED[cmd], opt, *([text] * n)]
    try:
        args = _PARSER.parse_args(argv)
    except SystemExit as exc:
        assert exc.code == 2
        return
    value = getattr(args, opt.lstrip("-").replace("-", "_"))
    kind = RANGES[OPTION_RANGES[opt]]
    for v in value if isinstance(value, (list, tuple)) else (value,):
        assert isinstance(v, str) or kind.contains(v), (opt, text, v)


def test_every_numeric_option_has_a_range() -> None:
    """A new numeric option must be added to OPTION_RANGES (or it escapes the checks)."""
    import argparse

    sub = next(a for a in _PARSER._actions if isinstance(a, argparse._SubParsersAction))
    missing = []
    for cmd, sp in sub.choices.items():
        for a in sp._actions:
            name = getattr(a.type, "__name__", "")
            if name in ("int", "float", "finite_float") and not any(
                o in OPTION_RANGES for o in a.option_strings
            ):
                missing.append(f"{cmd} {a.option_strings}")
    assert not missing, missing


@pytest.mark.parametrize("opt", sorted(set(OPTION_RANGES.values())))
def test_every_range_row_named_by_an_option_exists(opt) -> None:
    assert opt in RANGES
