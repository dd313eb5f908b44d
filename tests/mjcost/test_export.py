"""``mjcost export`` and :mod:`mjcost.check.export`: every format read back by its own consumer."""

from __future__ import annotations

import json
import math

import jsonschema
import mujoco
import numpy as np
import pytest
import trimesh

from mjcost.app.cli import main
from mjcost.check import export
from mjcost.plan.files import read_plan_dir
from mjcost.plan.scenario import Scenario


@pytest.fixture(scope="module")
def recording_file(synth_a107_file):
    return synth_a107_file


@pytest.fixture(scope="module")
def world(recording_file):
    return Scenario(recording=str(recording_file), radii=(("A107", 0.4),)).build()


def test_costmap_frames_follow_the_hand_in_the_base_frame(world) -> None:
    c = export.costmap_frames(world)
    assert len(c) == world.recording.n_frames and c.names == ("costmap_A107",)
    assert c.parts == ("HandRight",) and np.allclose(c.radii, [0.4])
    hand = world.replay.sample(c.times).hand
    assert np.allclose(c.centers_world[:, 0], hand)
    # base frame: yaw undone, base at the origin
    yaw, base = world.scene.base_yaw, world.scene.base_pos
    back = c.centers_base[:, 0] @ np.array(
        [[math.cos(yaw), math.sin(yaw), 0], [-math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    )
    assert np.allclose(back + base, hand)
    with pytest.raises(Exception, match="frame 9999 is out of range"):
        export.costmap_frames(world, 9999)


@pytest.mark.parametrize("suffix", [".stl", ".obj", ".glb"])
def test_mesh_round_trip_has_the_sphere_volume(world, tmp_path, suffix) -> None:
    c = export.costmap_frames(world, [7])
    out = export.export_mesh(c, tmp_path / f"costmap{suffix}")
    mesh = trimesh.load(out, force="mesh")
    volume = 4 / 3 * math.pi * 0.4**3
    assert abs(mesh.volume - volume) / volume < 0.02
    assert np.allclose(mesh.bounds.mean(axis=0), c.centers_base[0, 0], atol=2e-3)
    assert np.allclose(mesh.extents, 0.8, rtol=0.02)


def test_mesh_per_frame_is_one_glb_node_per_frame_or_a_folder(world, tmp_path) -> None:
    c = export.costmap_frames(world, [0, 10, 20])
    scene = trimesh.load(export.export_mesh(c, tmp_path / "all.glb", per_frame=True))
    assert sorted(scene.graph.nodes_geometry) == ["frame_00000", "frame_00010", "frame_00020"]
    folder = export.export_mesh(c, tmp_path / "all.stl", per_frame=True)
    files = sorted(p.name for p in folder.iterdir())
    assert files == ["frame_00000.stl", "frame_00010.stl", "frame_00020.stl"]
    m = trimesh.load(folder / "frame_00020.stl")
    assert np.allclose(m.bounds.mean(axis=0), c.centers_base[2, 0], atol=2e-3)


def test_spheres_json_validates_against_its_schema(world, tmp_path) -> None:
    c = export.costmap_frames(world)
    doc = json.loads(export.export_spheres(c, tmp_path / "spheres.json").read_text())
    jsonschema.validate(doc, export.SPHERES_SCHEMA)
    assert len(doc["frames"]) == len(c) and doc["spheres"][0]["radius_m"] == 0.4
    assert np.allclose(doc["frames"][12]["centers_m"], c.centers_base[12], atol=1e-6)
    broken = dict(doc, frames=[{"frame": -1, "time_s": 0.0, "centers_m": [[0, 0]]}])
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(broken, export.SPHERES_SCHEMA)


def test_cli_export_from_a_plan_dir_writes_all_three(recording_file, tmp_path, capsys) -> None:
    plan = tmp_path / "plan"
    args = ["plan", "--recording", str(recording_file), "--radius", "0.4", "--waypoints", "24"]
    assert main([*args, "--out", str(plan)]) == 0
    xml, mesh, spheres = tmp_path / "scene.xml", tmp_path / "c.stl", tmp_path / "s.json"
    argv = ["export", "--plan-dir", str(plan), "--mjcf", str(xml), "--mesh", str(mesh)]
    assert main([*argv, "--spheres", str(spheres)]) == 0
    assert "wrote MJCF" in capsys.readouterr().out
    files = read_plan_dir(plan)
    model = mujoco.MjModel.from_xml_path(str(xml))
    world = files.scenario.build()
    n_frames = world.recording.n_frames
    assert model.nkey == n_frames
    # keyframe k: the sphere's mocap body sits at h's hand, the arm at the plan's configuration
    k = n_frames // 2
    c = export.costmap_frames(world, k)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, k)
    mujoco.mj_forward(model, data)
    assert np.allclose(data.geom_xpos[model.geom("costmap_default").id], c.centers_world[0, 0])
    q = export.plan_configurations(files.times, files.optimized, c.times)[0]
    adr = [model.joint(f"arm/joint{i}").qposadr[0] for i in range(1, 8)]
    assert np.allclose(data.qpos[adr], q)
    assert model.key_time[k] == pytest.approx(c.times[0])
    jsonschema.validate(json.loads(spheres.read_text()), export.SPHERES_SCHEMA)
    assert trimesh.load(mesh).volume > 0


def test_cli_export_errors_are_one_line(recording_file, tmp_path, capsys) -> None:
    base = ["export", "--recording", str(recording_file)]
    assert main([*base, "--radius", "0.4", "--mesh", str(tmp_path / "x.fbx")]) == 2
    assert "valid choices: .glb" in capsys.readouterr().err
    assert main([*base, "--mesh", str(tmp_path / "x.stl")]) == 2
    assert "--radius R" in capsys.readouterr().err
    assert main([*base, "--radius", "0.4"]) == 2
    assert "nothing to export" in capsys.readouterr().err
    assert main([*base, "--radius", "0.4", "--frame", "5000", "--spheres", "s.json"]) == 2
    assert "out of range" in capsys.readouterr().err
