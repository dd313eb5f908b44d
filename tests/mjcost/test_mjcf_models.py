"""The shipped MJCF files: each compiles on its own and has what the scene builder relies on."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from irl.data.recording import JOINT_NAMES
from mjcost.sim.scene import model_path
from mjcost.sim.skeleton import BONE_BODY_NAMES, JOINT_BODY_NAMES

# Craig (modified) DH rows (a, d, alpha) of the Franka Panda, chomp-and-mujoco.md section 6.
_PANDA_DH = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
]
_PANDA_FLANGE_D = 0.107
_PANDA_LIMITS = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
]
_HOME = [0.0, 0.0, 0.0, -1.5708, 0.0, 1.5708, -0.7853]


def _mdh(a: float, d: float, alpha: float, theta: float) -> np.ndarray:
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0, 0, 0, 1],
        ]
    )


@pytest.mark.parametrize("name", ["arm7.xml", "human.xml", "scene.xml"])
def test_each_model_compiles_standalone(name: str) -> None:
    model = mujoco.MjModel.from_xml_path(str(model_path(name)))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert model.nbody > 1
    assert np.all(np.isfinite(data.xpos))
    assert model.nlight >= 1  # viewable on its own


def test_arm_kinematics_match_the_panda_dh_table(rng: np.random.Generator) -> None:
    model = mujoco.MjModel.from_xml_path(str(model_path("arm7.xml")))
    data = mujoco.MjData(model)
    hand = model.body("hand").id
    for _ in range(5):
        q = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pose = np.eye(4)
        for (a, d, alpha), theta in zip(_PANDA_DH, q, strict=True):
            pose = pose @ _mdh(a, d, alpha, theta)
        pose = pose @ _mdh(0.0, _PANDA_FLANGE_D, 0.0, 0.0)
        np.testing.assert_allclose(data.xpos[hand], pose[:3, 3], atol=1e-12)
        np.testing.assert_allclose(data.xmat[hand].reshape(3, 3)[:, 2], pose[:3, 2], atol=1e-12)


def test_arm_limits_names_home_and_site() -> None:
    model = mujoco.MjModel.from_xml_path(str(model_path("arm7.xml")))
    names = [model.joint(i).name for i in range(model.njnt)]
    assert names == [f"joint{i}" for i in range(1, 8)]
    np.testing.assert_allclose(model.jnt_range, _PANDA_LIMITS)  # radians, not degrees
    np.testing.assert_allclose(model.key("home").qpos, _HOME)
    assert model.site("ee").id >= 0
    assert model.nu == 7


def test_arm_position_servos_track_a_target(rng: np.random.Generator) -> None:
    model = mujoco.MjModel.from_xml_path(str(model_path("arm7.xml")))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    target = np.array(_HOME) + rng.uniform(-0.3, 0.3, size=7)
    data.ctrl[:] = target
    for _ in range(int(1.5 / model.opt.timestep)):
        mujoco.mj_step(model, data)
    assert np.abs(data.qpos - target).max() < 0.01
    assert np.abs(data.qvel).max() < 0.05


def test_arm_geoms_never_collide_with_each_other() -> None:
    model = mujoco.MjModel.from_xml_path(str(model_path("arm7.xml")))
    arm = [g for g in range(model.ngeom) if model.geom_bodyid[g] > 0]
    for g1 in arm:
        for g2 in arm:
            pair = (model.geom_contype[g1] & model.geom_conaffinity[g2]) or (
                model.geom_contype[g2] & model.geom_conaffinity[g1]
            )
            assert not pair, (model.geom(g1).name, model.geom(g2).name)
    floor = model.geom("arm_floor").id
    assert all(model.geom_contype[floor] & model.geom_conaffinity[g] for g in arm)


def test_human_is_mocap_bodies_that_collide_with_nothing() -> None:
    model = mujoco.MjModel.from_xml_path(str(model_path("human.xml")))
    assert model.nmocap == len(JOINT_NAMES) + 24
    for name in JOINT_BODY_NAMES + BONE_BODY_NAMES:
        body = model.body(name.removeprefix("human_"))
        assert model.body_mocapid[body.id] >= 0
    skeleton = [g for g in range(model.ngeom) if model.geom_bodyid[g] > 0]
    assert np.all(model.geom_contype[skeleton] == 0)
    assert np.all(model.geom_conaffinity[skeleton] == 0)


def test_scene_file_has_cameras_shadow_and_offscreen_size() -> None:
    path = model_path("scene.xml")
    model = mujoco.MjModel.from_xml_path(str(path))
    cameras = {model.camera(i).name for i in range(model.ncam)}
    assert {"front", "side"} <= cameras
    assert model.vis.quality.shadowsize <= 1024
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (1920, 1080)
    # procedural textures only: no file assets
    root = ET.parse(path).getroot()
    assert not [el for el in root.iter() if "file" in el.attrib]
