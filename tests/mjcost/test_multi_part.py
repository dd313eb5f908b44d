"""Several body parts: one costmap sphere per part of h, planned around, validated, exported."""

from __future__ import annotations

import json

import jsonschema
import numpy as np
import pytest

from mjcost.app.cli import main
from mjcost.app.commands._inputs import task_from_radii
from mjcost.check import export
from mjcost.check.config import ValidationConfig
from mjcost.check.validate import validate_trajectories
from mjcost.errors import InvalidParameterError, NameNotFoundError
from mjcost.plan.files import read_plan_dir
from mjcost.plan.planner import sphere_distance_only
from mjcost.sim.scene import build_scene
from mjcost.sim.signed_distance import sphere_signed_distance, spheres_signed_distance


def test_scene_puts_one_sphere_per_part_on_the_joint_bodies() -> None:
    scene = build_scene({"A107": 0.5, "A113": 0.2}, parts={"A107": {"HandRight": 0.4, "head": 0.6}})
    m = scene.model
    hand, head = scene.costmap_spheres["A107"]
    assert (hand.name, head.name) == ("costmap_A107", "costmap_A107_Head")
    assert m.body(m.geom_bodyid[head.geom_id]).name == "human_head"
    assert scene.radius("A107") == 0.4 and np.allclose(scene.sphere_radii(), [0.4, 0.6])
    assert all(m.geom_contype[s.geom_id] for s in scene.active_spheres)
    scene.set_active("A113")
    assert not m.geom_contype[head.geom_id] and m.site_rgba[head.site_id, 3] == 0.0
    assert [s.part for s in scene.active_spheres] == ["HandRight"]
    scene.set_radius("A107", 0.7, part="Head")
    assert np.allclose(scene.sphere_radii("A107"), [0.4, 0.7])
    with pytest.raises(NameNotFoundError, match="HandRight, Head"):
        scene.set_radius("A107", 0.7, part="HandLeft")
    with pytest.raises(InvalidParameterError, match="valid choices: SpineBase"):
        build_scene({"A107": 0.5}, parts={"A107": {"Nose": 0.3}})


def test_batched_distance_is_the_nearest_of_the_single_sphere_queries(rng) -> None:
    pos = rng.normal(size=(5, 7, 3))
    point_radii = rng.uniform(0.01, 0.05, 7)
    centers = rng.normal(size=(5, 3, 3))
    radii = np.array([0.3, 0.5, 0.2])
    d, normal = spheres_signed_distance(pos, point_radii, centers, radii)
    single = [sphere_signed_distance(pos, point_radii, centers[:, s], radii[s]) for s in range(3)]
    stacked = np.stack([s[0] for s in single], axis=-1)
    assert np.allclose(d, stacked.min(axis=-1))
    nearest = stacked.argmin(axis=-1)
    want = np.stack([s[1] for s in single], axis=2)  # (T, P, S, 3)
    assert np.allclose(normal, np.take_along_axis(want, nearest[..., None, None], 2)[:, :, 0])


@pytest.fixture(scope="module")
def recording_file(synth_a107_file):
    return synth_a107_file


@pytest.fixture(scope="module")
def plan_dir(recording_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    argv = ["plan", "--recording", str(recording_file), "--radius", "0.45"]
    assert main([*argv, "--part", "SpineMid=0.45", "--out", str(out)]) == 0
    return out


def _part_clearance(problem, Q) -> np.ndarray:
    """(S,) smallest signed distance of the arm to each sphere separately."""
    pos = problem.distance.frames(Q).positions
    return np.array(
        [
            sphere_distance_only(pos, problem.point_radii, problem.centers[:, i], r).distance.min()
            for i, r in enumerate(problem.sphere_radii)
        ]
    )


def test_plan_avoids_every_part(plan_dir) -> None:
    files = read_plan_dir(plan_dir)
    assert files.scenario.parts == (("HandRight", 0.45), ("SpineMid", 0.45))
    problem = files.scenario.build().problem()
    assert problem.centers.shape == (64, 2, 3)
    before, after = (
        _part_clearance(problem, files.initial),
        _part_clearance(problem, files.optimized),
    )
    assert np.all(before < -0.02)  # the demonstrator's path enters both spheres
    assert np.all(after >= 0.0)
    assert files.metrics["optimized"]["max_penetration_m"] == 0.0


def test_validation_and_export_show_each_part(plan_dir, tmp_path) -> None:
    files = read_plan_dir(plan_dir)
    world = files.scenario.build()
    problem = world.problem()
    config = ValidationConfig(mode="kinematic")
    res = validate_trajectories(problem, {"optimized": files.optimized}, config)["optimized"]
    assert res.summary["part_radii_m"] == {"HandRight": 0.45, "SpineMid": 0.45}
    assert res.summary["kinematic_min_clearance_m"] >= -0.005
    c = export.costmap_frames(world)
    assert c.parts == ("HandRight", "SpineMid") and c.centers_world.shape[1] == 2
    doc = json.loads(export.export_spheres(c, tmp_path / "s.json").read_text())
    jsonschema.validate(doc, export.SPHERES_SCHEMA)
    assert [s["name"] for s in doc["spheres"]] == ["costmap_default", "costmap_default_SpineMid"]


def test_radii_json_v2_parts_and_v1_both_load(tmp_path) -> None:
    v1 = tmp_path / "v1.json"
    v1.write_text(json.dumps({"version": 1, "tasks": {"A107": {"radius_m": 0.5}}}))
    assert task_from_radii(v1, "107") == ("A107", 0.5, ())
    v2 = tmp_path / "v2.json"
    parts = {"HandRight": {"radius_m": 0.3}, "Head": {"radius_m": 0.6}}
    v2.write_text(json.dumps({"version": 2, "tasks": {"A107": {"radius_m": 0.3, "parts": parts}}}))
    assert task_from_radii(v2, None) == ("A107", 0.3, (("HandRight", 0.3), ("Head", 0.6)))


def test_bad_part_option_is_one_line(recording_file, tmp_path, capsys) -> None:
    argv = ["plan", "--recording", str(recording_file), "--radius", "0.4", "--out", str(tmp_path)]
    assert main([*argv, "--part", "Nose=0.3"]) == 2
    assert "JOINT one of SpineBase" in capsys.readouterr().err
    assert main([*argv, "--part", "Head=-1"]) == 2
    assert "R > 0" in capsys.readouterr().err


def test_learn_parts_then_plan_avoids_hand_and_head(tmp_path, capsys) -> None:
    """Done-when of issue 14: distinct hand and head radii learned, then both avoided."""
    from irl.data.synth import write_synthetic_corpus

    data = tmp_path / "data"
    files = write_synthetic_corpus(
        data, {107: 0.2}, n_demos=24, rng=np.random.default_rng(3), keep_m={107: {"Head": 0.5}}
    )
    radii = tmp_path / "radii.json"
    argv = ["learn", str(data), "--parts", "hand_right,head", "--bootstrap", "0", "--quiet"]
    assert main([*argv, "--no-cache", "--out", str(radii)]) == 0
    assert "part Head" in capsys.readouterr().out
    parts = json.loads(radii.read_text())["tasks"]["A107"]["parts"]
    assert abs(parts["HandRight"]["radius_m"] - 0.2) <= 0.05
    assert abs(parts["Head"]["radius_m"] - 0.5) <= 0.05
    # h 0.9 m in front of the arm: r's terminal hand is within its reach (at the default 1.2 m
    # the plans honestly end GOAL_UNREACHABLE). The first recording whose retargeted path
    # enters both spheres is the test case.
    facing = ["--placement", "facing", "--human-xy", "0.9", "0"]
    for i, rec in enumerate(sorted(files)[:4]):
        out = tmp_path / f"plan{i}"
        argv = ["plan", "--recording", str(rec), "--radii", str(radii), *facing]
        assert main([*argv, "--out", str(out)]) == 0
        plan = read_plan_dir(out)
        assert [p for p, _ in plan.scenario.parts] == ["HandRight", "Head"]
        problem = plan.scenario.build().problem()
        if _part_clearance(problem, plan.initial).max() < 0:  # r's path enters both spheres
            break
    else:
        pytest.fail("no recording's retargeted path enters both the hand and the head sphere")
    assert _part_clearance(problem, plan.optimized).min() >= 0
    assert plan.metrics["optimized"]["status"] == "SUCCESS"
