"""Hostile inputs and damaged state (issue 24): each reproduction is a one-line error with exit
code 2 (or a rebuilt cache / a redone output), never a traceback, a hang or trusted garbage."""

from __future__ import annotations

import logging
import struct
import time
from pathlib import Path

import numpy as np
import pytest

from irl.cache import read_arrays, read_json, write_arrays, write_json
from irl.data.bvh_format import read_bvh
from irl.data.c3d_format import read_c3d, write_c3d
from irl.data.recording import Recording
from irl.data.synth import reach_recording
from irl.data.synth_formats import write_synthetic_bvh, write_synthetic_c3d
from irl.errors import DemonstrationError, InvalidParameterError, SkeletonFormatError
from irl.ranges import RANGES, check
from mjcost.app.cli import main
from mjcost.app.tasks import load_task
from mjcost.errors import TaskFileError


@pytest.fixture(scope="module")
def c3d_file(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("c3d")
    rec = reach_recording(n_frames=40)
    return write_synthetic_c3d(d / "S001C001P001R001A107.c3d", rec, np.random.default_rng(1))


@pytest.fixture(scope="module")
def bvh_files(tmp_path_factory) -> list[Path]:
    d = tmp_path_factory.mktemp("bvh")
    rec = reach_recording(n_frames=40)
    return write_synthetic_bvh(d, "S001C001P001R001A107", rec, bodies=(0, 1))


def _markers(n: int = 12) -> tuple[list[str], np.ndarray]:
    labels = [f"P{p}:{m}" for p in (1, 2) for m in ("RFIN", "LFIN")]
    pts = np.random.default_rng(0).normal(size=(n, 4, 3)) * 100 + 500
    return labels, pts


# ----------------------------------------------------------------------------- ranges
def test_the_range_table_has_one_message_style() -> None:
    with pytest.raises(InvalidParameterError, match=r"^--rate: 1000000.0 is out of range; valid"):
        check("replan_rate_hz", 1e6, "--rate")
    assert check("seed", 0, "x") == 0 and isinstance(check("seed", 3.0, "x"), int)
    for bad in (float("nan"), float("inf"), -1, True, "3"):
        with pytest.raises(InvalidParameterError):
            check("seed", bad, "seed")
    assert all(r.low <= r.high for r in RANGES.values())


# ----------------------------------------------------------------------------- C3D
@pytest.mark.parametrize("rate", [1e30, 1e-6, 0.5, 20_000.0])
def test_c3d_rate_out_of_range_names_file_and_field(tmp_path, rate) -> None:
    labels, pts = _markers()
    f = write_c3d(tmp_path / "r.c3d", labels, pts, np.ones(pts.shape[:2], bool), rate=rate)
    with pytest.raises(SkeletonFormatError, match=r"r\.c3d: POINT:RATE = .* out of range"):
        read_c3d(f)


def test_c3d_data_start_block_zero_is_a_format_error(c3d_file, tmp_path) -> None:
    b = bytearray(c3d_file.read_bytes())
    b[16:18] = struct.pack("<H", 0)  # header word 9: the first block of the 3D data
    bad = tmp_path / "block0.c3d"
    bad.write_bytes(bytes(b))
    with pytest.raises(SkeletonFormatError, match="block0.c3d: header data-start block = 0"):
        read_c3d(bad)


def test_c3d_coordinates_beyond_a_lab_are_refused(tmp_path) -> None:
    labels, pts = _markers()
    pts[3, 0] = 4e34  # a mutant's marker; mm -> 4e31 m
    f = write_c3d(tmp_path / "far.c3d", labels, pts, np.ones(pts.shape[:2], bool), rate=120.0)
    with pytest.raises(SkeletonFormatError, match="far.c3d: a joint coordinate is .* m from"):
        read_c3d(f)


# ----------------------------------------------------------------------------- BVH
def _with_line(path: Path, out: Path, prefix: str, line: str) -> Path:
    lines = path.read_text().splitlines()
    i = next(k for k, x in enumerate(lines) if x.startswith(prefix))
    lines[i] = line
    out.write_text("\n".join(lines) + "\n")
    return out


@pytest.mark.parametrize("frame_time", ["1e-12", "1e-9", "1e300", "inf", "nan", "0"])
def test_bvh_frame_time_out_of_range_is_fast_and_names_the_file(
    bvh_files, tmp_path, frame_time
) -> None:
    bad = _with_line(bvh_files[0], tmp_path / "ft.bvh", "Frame Time:", f"Frame Time: {frame_time}")
    t0 = time.perf_counter()
    with pytest.raises(SkeletonFormatError, match=r"ft\.bvh:\d+: Frame Time = .* out of range"):
        read_bvh(bad)
    assert time.perf_counter() - t0 < 5.0


def test_bvh_more_motion_lines_than_frames_is_refused(bvh_files, tmp_path) -> None:
    text = bvh_files[0].read_text().splitlines()
    n = int(next(x for x in text if x.startswith("Frames:")).split(":")[1])
    bad = _with_line(bvh_files[0], tmp_path / "n.bvh", "Frames:", f"Frames: {n - 3}")
    with pytest.raises(SkeletonFormatError, match=f"'Frames: {n - 3}' but the file has {n}"):
        read_bvh(bad)


def test_a_recording_rate_out_of_range_names_the_file() -> None:
    rec = reach_recording(n_frames=10)
    with pytest.raises(InvalidParameterError, match=r"x\.c3d: frame rate 1e-300 Hz is out"):
        Recording(rec.xyz, rec.tracking, rec.present, rec.body_ids, fps=1e-300, path=Path("x.c3d"))


def test_a_degenerate_skeleton_gives_no_up_direction_instead_of_nan() -> None:
    from irl.data.level import estimate_up

    rec = reach_recording(n_frames=10)
    xyz = np.ones_like(rec.xyz)  # every joint at one point
    flat = Recording(xyz, rec.tracking, rec.present, rec.body_ids, fps=30.0)
    with pytest.raises(DemonstrationError, match="no length"):
        estimate_up(flat)


# ----------------------------------------------------------------------------- task files
_HEAD = '[task]\nname = "t"\nrecordings = ["r.skeleton"]\n'


@pytest.mark.parametrize(
    ("body", "key"),
    [
        ("[data]\nfeature_rate = 1e-300\n", "data.feature_rate"),
        ("[irl]\nseed = -1\n", "irl.seed"),
        ("[run]\njobs = 1000000000000000000\n", "run.jobs"),
        ("[irl]\nbootstrap = 1000000000000000000\n", "irl.bootstrap"),
        ("[planner]\nrecordings = 0\n", "planner.recordings"),
        ("[costmap]\nradius = 1e300\n", "costmap.radius"),
        ("[robot]\nvelocity_limit = [1.0, 2.0]\n", "robot.velocity_limit"),
        ("[robot]\nacceleration_limit = 1e-300\n", "robot.acceleration_limit"),
        ("[robot]\njerk_limit = 1e-300\n", "robot.jerk_limit"),
        ("[planner]\nwaypoints = 1000000000000000000\n", "planner.waypoints"),
        ("[render]\nsize = [100000, 480]\n", "render.size"),
    ],
)
def test_check_refuses_what_the_run_would(tmp_path, capsys, body, key) -> None:
    (tmp_path / "r.skeleton").write_text("")
    f = tmp_path / "t.toml"
    f.write_text(_HEAD + body)
    section, name = key.split(".")
    with pytest.raises(TaskFileError, match=rf"{section}\]? ?\.?{name}"):
        load_task(f)
    assert main(["run", str(f), "--check"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0] and "Traceback" not in err[0]


# ----------------------------------------------------------------------------- options
@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["learn", "d", "--seed", "-1"], "--seed"),
        (["plan", "--recording", "r", "--radius", "0.3", "--waypoints", "100000000"], "--waypoints"),
        (["stream", "--recording", "r", "--radius", "0.3", "--rate", "1e6"], "--rate"),
        (["stream", "--recording", "r", "--radius", "0.3", "--budget-ms", "1e12"], "--budget-ms"),
        (["stream", "--recording", "r", "--radius", "0.3", "--horizon-s", "1e9"], "--horizon-s"),
        (["plan", "--recording", "r", "--radius", "0.3", "--velocity-limit", "1e-300"], "--velocity-limit"),
        (["learn", "d", "--feature-rate", "1e-300"], "--feature-rate"),
        (["synth", "--action", "107=0.3", "--seed", "-5", "o"], "--seed"),
    ],
)  # fmt: skip
def test_a_numeric_option_out_of_range_is_exit_2_naming_it(capsys, argv, flag) -> None:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {flag}: " in err and "out of range" in err and "rate-hz" not in err


# ----------------------------------------------------------------------------- output paths
def test_output_paths_are_checked_before_any_work(tmp_path, capsys) -> None:
    a_file = tmp_path / "f"
    a_file.write_text("x")
    cases = [
        (["learn", str(tmp_path), "--out", str(tmp_path)], "--out", "is a directory"),
        (["learn", str(tmp_path), "--out", str(a_file / "r.json")], "--out", "is a file"),
        (["plan", "--recording", "r", "--radius", "0.3", "--out", str(a_file)], "--out", "file"),
        (["synth", "--action", "107=0.3", str(a_file)], "OUT_DIR", "existing file"),
        (["run", "t.toml", "--out", str(a_file)], "--out", "existing file"),
        (
            ["stream", "--recording", "r", "--radius", "0.3", "--out", str(tmp_path / "s"),
             "--video", str(tmp_path)],
            "--video",
            "is a directory",
        ),
    ]  # fmt: skip
    for argv, flag, what in cases:
        t0 = time.perf_counter()
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"mjcost {argv[0]}: error: {flag}: "), err
        assert what in err[0] and time.perf_counter() - t0 < 2.0
    assert not (tmp_path / "s").exists()  # stream wrote nothing before failing


def test_an_output_folder_that_refuses_files_is_named(tmp_path, monkeypatch) -> None:
    import mjcost.app.outputs as outputs

    monkeypatch.setattr(outputs, "_can_create_in", lambda folder: False)  # read-only, as root
    assert "read-only or no permission" in (outputs.output_problem(tmp_path / "x", "dir") or "")


# ----------------------------------------------------------------------------- caches
def test_a_cache_entry_is_checksummed_and_bound(tmp_path, caplog) -> None:
    f = tmp_path / "e.npz"
    assert write_arrays(f, {"a": np.arange(100.0)}, bind="k1")
    assert np.array_equal(read_arrays(f, ("a",), bind="k1")["a"], np.arange(100.0))
    assert read_arrays(f, ("a",), bind="k2") is None and not f.exists()  # foreign: dropped
    for damage in ("truncate", "flip"):
        write_arrays(f, {"a": np.arange(100.0)}, bind="k1")
        b = bytearray(f.read_bytes())
        if damage == "truncate":
            b = b[: len(b) // 2]
        else:
            b[len(b) // 3] ^= 0x01
        f.write_bytes(bytes(b))
        with caplog.at_level(logging.WARNING):
            assert read_arrays(f, ("a",), bind="k1") is None
        assert "corrupt cache entry" in caplog.text


@pytest.mark.parametrize(
    "content",
    [
        b"\xff\xfe random \x00 bytes",
        b"{}",
        b'{"sha256": "x", "bind": "k", "data": {"radius_m": NaN}}',
    ],
)
def test_a_damaged_json_cache_entry_is_rebuilt_not_fatal(tmp_path, content) -> None:
    f = tmp_path / "summary.json"
    f.write_bytes(content)
    assert read_json(f, bind="k") is None


def test_an_edited_learned_radius_is_not_trusted(tmp_path) -> None:
    from mjcost.app.learn_cache import valid_learned_summary

    f = tmp_path / "summary.json"
    write_json(f, {"radius_m": 0.3, "ci95_m": [0.25, 0.35], "n_demos": 4}, bind="k")
    assert read_json(f, bind="k")["radius_m"] == 0.3
    f.write_text(f.read_text().replace("0.3,", "0.9,"))
    assert read_json(f, bind="k") is None  # checksum
    for bad in ({}, {"radius_m": float("nan"), "n_demos": 3}, {"radius_m": 9.0, "n_demos": 3}):
        assert valid_learned_summary(bad, f) is None
    assert valid_learned_summary({"radius_m": 0.3, "ci95_m": None, "n_demos": 2}, f) is not None


def test_an_unwritable_cache_is_skipped_with_a_warning(tmp_path, caplog) -> None:
    a_file = tmp_path / "cache"
    a_file.write_text("x")
    with caplog.at_level(logging.WARNING):
        assert not write_arrays(a_file / "sdf" / "e.npz", {"a": np.zeros(2)}, bind="k")
        assert not write_json(a_file / "learn" / "s.json", {"a": 1}, bind="k")
    assert caplog.text.count("cannot write cache entry") == 2


def test_a_parse_cache_entry_copied_from_another_recording_is_not_used(tmp_path, caplog) -> None:
    from irl.data.corpus import load_corpus
    from irl.data.ntu import write_skeleton

    a = write_skeleton(tmp_path / "S001C001P001R001A107.skeleton", reach_recording(n_frames=20))
    b = write_skeleton(
        tmp_path / "S001C001P002R001A107.skeleton", reach_recording(n_frames=30, distance=1.1)
    )
    cache = tmp_path / "cache"
    load_corpus([a, b], cache_dir=cache, progress=False)
    entries = sorted(cache.glob("*.npz"), key=lambda p: p.stat().st_size)
    small, large = entries  # a (20 frames), b (30 frames)
    large.write_bytes(small.read_bytes())  # a's entry under b's name
    with caplog.at_level(logging.WARNING):
        (rec,) = load_corpus([b], cache_dir=cache, progress=False).recordings
    assert rec.n_frames == 30 and "other content" in caplog.text


def test_a_damaged_sdf_cache_entry_is_rebuilt(tmp_path, caplog) -> None:
    import mujoco

    from mjcost.sim.sdf import build_static_sdf

    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><geom type="box" size="0.1 0.1 0.1"/></worldbody></mujoco>'
    )
    args = (model, [0], [-0.3] * 3, [0.3] * 3)
    first = build_static_sdf(*args, spacing=0.1, cache_dir=tmp_path)
    (entry,) = tmp_path.glob("*.npz")
    b = bytearray(entry.read_bytes())
    b[len(b) // 2] ^= 0xFF
    entry.write_bytes(bytes(b))
    with caplog.at_level(logging.WARNING):
        again = build_static_sdf(*args, spacing=0.1, cache_dir=tmp_path)
    assert "corrupt cache entry" in caplog.text
    assert np.array_equal(first.values, again.values)
    assert build_static_sdf(*args, spacing=0.1, cache_dir=tmp_path).values.shape == (7, 7, 7)


# ----------------------------------------------------------------------------- plan dirs
def test_validate_on_a_truncated_plan_npz_is_one_line(tmp_path, capsys) -> None:
    from mjcost.plan.scenario import Scenario

    d = tmp_path / "plan"
    d.mkdir()
    Scenario(recording=str(tmp_path / "r.skeleton"), radii=(("d", 0.3),)).save(d / "scenario.json")
    np.savez(d / "trajectory.npz", t=np.zeros(3), q=np.zeros((3, 7)), q_init=np.zeros((3, 7)))
    (d / "trajectory.npz").write_bytes((d / "trajectory.npz").read_bytes()[:200])
    assert main(["validate", "--plan-dir", str(d), "--out", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "trajectory.npz is not a trajectory file" in err[0]


@pytest.mark.parametrize("content", [b"{}", b"[1, 2]", b"\xff\xfe\x00garbage", b'{"recording": 3}'])
def test_a_damaged_scenario_file_is_one_line(tmp_path, capsys, content) -> None:
    d = tmp_path / "plan"
    d.mkdir()
    (d / "scenario.json").write_bytes(content)
    assert main(["validate", "--plan-dir", str(d), "--out", str(tmp_path / "v")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scenario" in err[0] and "internal error" not in err[0]


def test_a_feature_grid_too_large_for_memory_is_refused_before_allocation() -> None:
    from irl.model.grid import FeatureGrid

    with pytest.raises(InvalidParameterError, match="valid: up to 100000"):
        FeatureGrid(lower=(0.0, 0.0), z=(0.001, 0.001), shape=(3000, 3000))
