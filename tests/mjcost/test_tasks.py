"""Task files: every example validates, malformed files give named errors, TOML round trip."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from mjcost.app.tasks import Task, default_task_dict, load_task
from mjcost.errors import TaskFileError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "tasks"


@pytest.fixture
def task_dir(tmp_path) -> Path:
    (tmp_path / "data").mkdir()
    return tmp_path


def _write(d: Path, text: str) -> Path:
    p = d / "t.toml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("name", ["wield_knife.toml", "cheers_and_drink.toml", "handshake.toml"])
def test_every_example_task_file_validates(task_dir, name) -> None:
    shutil.copy(EXAMPLES / name, task_dir / name)
    task = load_task(task_dir / name)
    assert task.task.name and task.task.actions
    assert task.path(task.task.data_dir) == task_dir / "data"


@pytest.mark.parametrize(
    ("name", "fmt", "data_dir"),
    [("hand_over_c3d.toml", "c3d", "data_c3d"), ("hand_over_bvh.toml", "bvh", "data_bvh")],
)
def test_format_example_task_files_validate(tmp_path, name, fmt, data_dir) -> None:
    (tmp_path / data_dir).mkdir()
    shutil.copy(EXAMPLES / name, tmp_path / name)
    task = load_task(tmp_path / name)
    assert task.data.format == fmt and task.data.feature_rate == 30.0
    assert task.path(task.task.data_dir) == tmp_path / data_dir


def test_examples_are_all_tested() -> None:
    assert {p.name for p in EXAMPLES.glob("*.toml")} == {
        "wield_knife.toml",
        "cheers_and_drink.toml",
        "handshake.toml",
        "hand_over_c3d.toml",
        "hand_over_bvh.toml",
        "your_arm.toml",  # tests/mjcost/test_user_arms.py
    }


def test_data_section_errors_name_the_file_and_list_choices(task_dir) -> None:
    base = '[task]\nname = "x"\ndata_dir = "data"\n'
    with pytest.raises(TaskFileError, match=r"t.toml: \[data\] unknown format 'fbx'.*c3d, bvh"):
        load_task(_write(task_dir, base + '[data]\nformat = "fbx"\n'))
    with pytest.raises(TaskFileError, match="unknown up axis 'x'.*y, z"):
        load_task(_write(task_dir, base + '[data]\nformat = "c3d"\nup = "x"\n'))
    with pytest.raises(TaskFileError, match="needs demonstrations"):
        load_task(_write(task_dir, base))  # NTU data needs actions
    task = load_task(_write(task_dir, base + '[data]\nformat = "c3d"\n'))
    assert task.data.format == "c3d" and not task.task.actions  # every file in data_dir
    again = Task.from_dict(__import__("tomllib").loads(task.to_toml()), source=task.source)
    assert again == task


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n[planner]\nwaypoint = 3\n',
            r"unknown key planner\.waypoint; valid keys of \[planner\]: waypoints",
        ),
        (
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n[plan]\n',
            r"unknown section \[plan\]",
        ),
        (
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n[planner]\nwaypoints = "64"\n',
            r"planner\.waypoints must be an integer, got '64'",
        ),
        (
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "nowhere"\n',
            r"task\.data_dir .*nowhere is not a directory",
        ),
        (
            '[task]\nname = "x"\nrecordings = ["missing.skeleton"]\n',
            r"task\.recordings lists .*missing\.skeleton",
        ),
        ('[task]\nactions = [107]\ndata_dir = "data"\n', r"task\.name is required"),
        (
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n[render]\ncamera = "back"\n',
            r"render\.camera = 'back' is not allowed; valid choices: front, side, top",
        ),
        (
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n[robot]\nmodel = "arm.xml"\n',
            r"robot\.model .*arm\.xml does not exist",
        ),
        (
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n[robot]\ngoal = {xy = [1, 2]}\n',
            r"robot\.goal must be a table with exactly one of xyz, q",
        ),
        (
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n[features]\nz = -1\n',
            r"features\.z: -1.0 is out of range",
        ),
        ('[task\nname = "x"\n', r"not valid TOML"),
    ],
)
def test_malformed_task_files_name_the_file_and_key(task_dir, text, match) -> None:
    path = _write(task_dir, text)
    with pytest.raises(TaskFileError, match=match) as err:
        load_task(path)
    assert str(path) in str(err.value)


def test_missing_task_file(tmp_path) -> None:
    with pytest.raises(TaskFileError, match="does not exist"):
        load_task(tmp_path / "none.toml")


def test_toml_round_trip_and_defaults(task_dir) -> None:
    task = load_task(
        _write(
            task_dir,
            '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n'
            "[robot]\ngoal = {xyz = [0.5, 0.1, 1.2]}\n",
        )
    )
    again = Task.from_dict(__import__("tomllib").loads(task.to_toml()), source=task.source)
    assert again == task
    defaults = default_task_dict()
    assert defaults["planner"]["waypoints"] == 64 and defaults["features"]["z"] == 0.05
    assert set(defaults) == {
        "task",
        "data",
        "features",
        "irl",
        "costmap",
        "robot",
        "human",
        "planner",
        "render",
        "run",
    }


def test_run_section_and_all_recordings(task_dir) -> None:
    base = '[task]\nname = "x"\nactions = [107]\ndata_dir = "data"\n'
    task = load_task(
        _write(task_dir, base + '[planner]\nrecordings = "all"\n[run]\ndask = "local:2"\n')
    )
    assert task.planner.recordings == "all" and task.run.dask == "local:2"
    assert task.run.jobs == 1
    with pytest.raises(TaskFileError, match='planner.recordings must be an integer >= 0 or "all"'):
        load_task(_write(task_dir, base + '[planner]\nrecordings = "some"\n'))
    with pytest.raises(TaskFileError, match="run.dask.*valid forms"):
        load_task(_write(task_dir, base + '[run]\ndask = "cluster"\n'))
