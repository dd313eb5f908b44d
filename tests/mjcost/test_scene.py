"""The composed scene: ids, costmap spheres, cylinder baseline, user arms and soft contact."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from irl.data.recording import JOINT_NAMES
from irl.data.synth import standing_pose
from mjcost.errors import InvalidParameterError, ModelError, NameNotFoundError
from mjcost.sim.distance import ArmDistance
from mjcost.sim.scene import ARM_COLLISION, ArmConfig, Scene, build_scene, model_path
from mjcost.sim.skeleton import BONE_BODY_NAMES, BONES, JOINT_BODY_NAMES, SpineCylinder

_USER_ARM = """
<mujoco model="user_arm">
  <compiler angle="radian"/>
  <worldbody>
    <light name="sun" pos="0 0 3"/>
    <geom name="ground" type="plane" size="1 1 0.1"/>
    <body name="base">
      <geom name="base_g" type="cylinder" size="0.05 0.05"/>
      <body name="l1" pos="0 0 0.1">
        <joint name="shoulder" axis="0 0 1" range="-2 2"/>
        <geom name="l1_g" type="capsule" fromto="0 0 0 0 0 0.3" size="0.04"/>
        <body name="l2" pos="0 0 0.3">
          <joint name="elbow" axis="0 1 0" range="-2 2"/>
          <geom name="l2_g" type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
          <site name="tool" pos="0.3 0 0"/>
        </body>
      </body>
      <body name="side_arm">
        <joint name="unrelated" axis="1 0 0"/>
        <geom name="side_g" type="sphere" size="0.01" pos="0 0.2 0"/>
      </body>
    </body>
  </worldbody>
  <actuator><position name="a1" joint="shoulder" kp="100"/></actuator>
  <keyframe><key name="home" qpos="0.3 -0.2 0"/></keyframe>
</mujoco>
"""


@pytest.fixture
def user_arm(tmp_path) -> ArmConfig:
    path = tmp_path / "user_arm.xml"
    path.write_text(_USER_ARM)
    return ArmConfig(path, "tool", ("shoulder", "elbow"))


def _contacts(scene: Scene) -> set[tuple[str, str]]:
    m, d = scene.model, scene.data
    return {
        tuple(sorted((m.geom(c.geom1).name, m.geom(c.geom2).name))) for c in d.contact[: d.ncon]
    }


def test_composed_scene_compiles_with_cached_ids(scene: Scene) -> None:
    m = scene.model
    assert scene.n_arm == 7 and m.nq == 7  # the human and costmaps add no degrees of freedom
    assert scene.arm_joint_names == tuple(f"arm/joint{i}" for i in range(1, 8))
    np.testing.assert_array_equal(
        scene.arm_qpos_adr, [m.joint(n).qposadr[0] for n in scene.arm_joint_names]
    )
    assert m.site(scene.ee_site_id).name == "arm/ee"
    assert m.body(scene.hand_body_id).name == "human_hand_right"
    assert m.body_mocapid[scene.hand_body_id] == scene.hand_mocap_id
    assert len(scene.human_joint_mocap_ids) == len(JOINT_NAMES)
    assert len(set(scene.human_joint_mocap_ids) | set(scene.human_bone_mocap_ids)) == 49
    assert {"front", "side", "top"} <= set(scene.cameras)
    np.testing.assert_allclose(scene.home_q, [0, 0, 0, -1.5708, 0, 1.5708, -0.7853])
    np.testing.assert_allclose(scene.arm_q(), scene.home_q)
    np.testing.assert_array_equal(scene.arm_actuator_ids, np.arange(7))
    assert scene.data.ncon == 0  # the default standing human's sphere does not touch the arm
    feet = [scene.data.xpos[m.body(f"human_{f}").id] for f in ("foot_left", "foot_right")]
    # 1.2 m in front of the base, toes (0.1 m ahead of the ankles) towards the arm
    np.testing.assert_allclose(np.mean(feet, axis=0), (1.1, 0.0, 0.03), atol=1e-9)
    assert scene.joint_limits.shape == (7, 2) and np.all(
        scene.joint_limits[:, 0] < scene.joint_limits[:, 1]
    )


def test_sphere_radius_equals_task_radius(scene: Scene) -> None:
    m = scene.model
    for task, radius in {"A107": 0.5, "A113": 0.2}.items():
        assert scene.radius(task) == radius
        assert m.geom_size[scene.costmap_geom_ids[task], 0] == radius
        assert m.site_size[scene.costmap_site_ids[task], 0] == radius
        assert m.geom_bodyid[scene.costmap_geom_ids[task]] == scene.hand_body_id
        assert m.site_bodyid[scene.costmap_site_ids[task]] == scene.hand_body_id
    assert scene.active == "A107" and scene.active_radius == 0.5
    site = scene.costmap_site_ids["A107"]
    assert 0.25 <= m.site_rgba[site, 3] <= 0.35 and m.site_group[site] <= 2  # drawn, translucent


def test_set_active_switches_collision_and_visibility(fresh_scene: Scene) -> None:
    s, m = fresh_scene, fresh_scene.model
    s.set_active("A113")
    assert s.active == "A113" and s.active_radius == 0.2
    on, off = s.costmap_geom_ids["A113"], s.costmap_geom_ids["A107"]
    assert (m.geom_contype[on], m.geom_conaffinity[on]) == (1, 2)
    assert (m.geom_contype[off], m.geom_conaffinity[off]) == (0, 0)
    assert m.site_rgba[s.costmap_site_ids["A107"], 3] == 0.0
    assert m.site_group[s.costmap_site_ids["A107"]] > 2
    s.set_active(None)
    assert s.active is None
    with pytest.raises(InvalidParameterError, match="A107"):
        _ = s.active_radius
    with pytest.raises(NameNotFoundError, match="A107, A113"):
        s.set_active("A999")


def test_only_the_active_sphere_collides_and_radius_edits_take_effect(fresh_scene: Scene) -> None:
    s = fresh_scene
    s.set_active("A113")  # 0.2 m
    s.data.mocap_pos[s.hand_mocap_id] = s.ee_pos() + (0.0, 0.3, 0.0)  # 0.3 m beside the tool
    s.forward()
    assert not _contacts(s)  # too far for 0.2 m (and the inactive 0.5 m sphere is off)
    s.set_radius("A113", 0.33)  # in place, no recompilation
    assert s.model.geom_size[s.costmap_geom_ids["A113"], 0] == 0.33
    assert s.model.site_size[s.costmap_site_ids["A113"], 0] == 0.33
    assert s.spec.geom("costmap_A113").size[0] == 0.33
    s.forward()
    touching = _contacts(s)
    assert touching and all("costmap_A113" in pair for pair in touching)
    assert all(any(n.startswith("arm/") for n in pair) for pair in touching)
    with pytest.raises(InvalidParameterError, match="> 0"):
        s.set_radius("A113", -1.0)


def test_costmap_geoms_touch_the_arm_and_nothing_else(fresh_scene: Scene) -> None:
    s = fresh_scene
    s.set_radius("A107", 0.6)
    table = s.model.body("table").id
    # engulf the table and the floor with both costmaps, away from the arm
    s.data.mocap_pos[s.hand_mocap_id] = s.data.xpos[table] + (0.2, 0.4, 0.5)
    s.set_cylinder_enabled(True)
    s.set_cylinder(SpineCylinder(s.data.xpos[table] + (0, 0.1, 0.4), (1, 0, 0, 0), 0.5, 0.4))
    s.forward()
    assert (
        mujoco.mj_geomDistance(
            s.model, s.data, s.costmap_geom_ids["A107"], s.model.geom("floor").id, 1.0, None
        )
        < 0
    )
    assert (
        mujoco.mj_geomDistance(
            s.model, s.data, s.cylinder_geom_id, s.model.geom("table_top").id, 1.0, None
        )
        < 0
    )
    assert not _contacts(s)
    for g in range(s.model.ngeom):  # the bits themselves: costmaps pair with arm geoms only
        name = s.model.geom(g).name
        pairs_with_costmap = bool(s.model.geom_contype[g] & 2 or s.model.geom_conaffinity[g] & 1)
        assert pairs_with_costmap == name.startswith("arm/"), name


def test_cylinder_baseline_toggles(fresh_scene: Scene) -> None:
    s = fresh_scene
    s.set_active(None)
    joints = standing_pose() + (0.7, 0.0, 0.0)  # a person 0.7 m in front of the base
    s.set_human_pose(joints)
    s.forward()
    assert not _contacts(s)  # disabled: no contact although it overlaps the arm
    s.set_cylinder_enabled(True)
    assert s.cylinder_enabled
    s.forward()
    assert any("costmap_cylinder" in pair for pair in _contacts(s))
    g = s.cylinder_geom_id
    reach = np.linalg.norm((joints[11] - joints[1])[:2])
    np.testing.assert_allclose(s.model.geom_size[g, 0], reach)
    np.testing.assert_allclose(2 * s.model.geom_size[g, 1], np.linalg.norm(joints[3] - joints[0]))
    np.testing.assert_allclose(s.data.geom_xpos[g], 0.5 * (joints[0] + joints[3]))
    s.set_cylinder_enabled(False)
    s.forward()
    assert not _contacts(s)


def test_human_pose_puts_joints_and_bones_in_place(
    fresh_scene: Scene, rng: np.random.Generator
) -> None:
    s = fresh_scene
    joints = standing_pose() + (1.2, 0.1, 0.0) + rng.normal(0, 0.02, size=standing_pose().shape)
    s.set_human_pose(joints)
    s.forward()
    m, d = s.model, s.data
    for j, name in enumerate(JOINT_BODY_NAMES):
        np.testing.assert_allclose(d.xpos[m.body(name).id], joints[j], atol=1e-12)
    for (a, b), name in zip(BONES, BONE_BODY_NAMES, strict=True):
        g = m.geom(name).id
        axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
        half = m.geom_size[g, 1]
        ends = d.geom_xpos[g] - half * axis, d.geom_xpos[g] + half * axis
        np.testing.assert_allclose(ends[0], joints[a], atol=1e-9)
        np.testing.assert_allclose(ends[1], joints[b], atol=1e-9)
    np.testing.assert_allclose(s.hand_pos(), joints[11])
    with pytest.raises(InvalidParameterError, match="25, 3"):
        s.set_human_pose(joints[:10])


def test_arm_sits_on_a_pedestal_of_the_configured_height() -> None:
    s = build_scene(0.3, base_pos=(0.2, -0.1, 1.25), base_yaw=0.5, table=False)
    m, d = s.model, s.data
    np.testing.assert_allclose(d.xpos[m.body("arm/link0").id], (0.2, -0.1, 1.25))
    ped = m.geom("pedestal").id
    np.testing.assert_allclose(d.geom_xpos[ped][2] + m.geom_size[ped, 1], 1.25)
    np.testing.assert_allclose(d.geom_xpos[ped][2] - m.geom_size[ped, 1], 0.0, atol=1e-12)
    heading = d.xmat[m.body("arm/link0").id].reshape(3, 3)[:, 0]
    np.testing.assert_allclose(heading, (np.cos(0.5), np.sin(0.5), 0.0), atol=1e-12)
    assert s.tasks == ("default",) and s.active_radius == 0.3
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "table") == -1


def test_soft_contact_pushes_a_penetrating_arm_out_gently(fresh_scene: Scene) -> None:
    s = fresh_scene
    s.set_active("A113")
    s.set_radius("A113", 0.15)
    center = s.ee_pos() + (0.0, 0.12, 0.0)  # the gripper is 4 cm deep inside the sphere
    s.data.mocap_pos[s.hand_mocap_id] = center
    s.forward()
    dist = ArmDistance(s)

    def depth() -> float:
        return float(dist.to_sphere(s.arm_q()[None], center[None]).distance.min())

    before = depth()
    assert before < -0.03
    q0 = s.arm_q()
    max_vel = max_acc = 0.0
    for _ in range(500):  # 1 s with the servos holding q0
        mujoco.mj_step(s.model, s.data)
        max_vel = max(max_vel, float(np.abs(s.data.qvel).max()))
        max_acc = max(max_acc, float(np.abs(s.data.qacc).max()))
    after = depth()
    assert np.isfinite(s.data.qpos).all() and np.isfinite(s.data.qacc).all()
    assert after > before + 0.005  # pushed outward
    assert max_vel < 1.0 and max_acc < 100.0  # gently: no explosion
    assert np.abs(s.arm_q() - q0).max() < 0.1


def test_user_arm_by_path(user_arm: ArmConfig) -> None:
    s = build_scene({"t": 0.2}, arm=user_arm)
    m = s.model
    assert s.arm_joint_names == ("arm/shoulder", "arm/elbow")
    np.testing.assert_allclose(s.home_q, (0.3, -0.2))  # from the arm's "home" keyframe
    assert m.site(s.ee_site_id).name == "arm/tool"
    np.testing.assert_array_equal(s.arm_actuator_ids >= 0, (True, False))
    for name in ("arm/l1_g", "arm/l2_g"):  # user collision bits replaced: no self-collision
        g = m.geom(name).id
        assert (m.geom_contype[g], m.geom_conaffinity[g]) == ARM_COLLISION
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "arm/ground") == -1  # its floor dropped
    s.set_arm_q((0.1, 0.2))
    s.forward()
    np.testing.assert_allclose(s.arm_q(), (0.1, 0.2))
    assert len(ArmDistance(s).points) >= 2


def test_wrong_site_name_lists_valid_sites(user_arm: ArmConfig) -> None:
    bad = ArmConfig(user_arm.path, "gripper_tip", user_arm.joints)
    with pytest.raises(
        NameNotFoundError, match=r"site 'gripper_tip' does not exist.*: tool"
    ) as err:
        build_scene(0.2, arm=bad)
    assert err.value.valid == ["tool"] and str(user_arm.path) in str(err.value)


def test_wrong_joint_name_lists_valid_joints(user_arm: ArmConfig) -> None:
    bad = ArmConfig(user_arm.path, "tool", ("shoulder", "wrist"))
    with pytest.raises(NameNotFoundError, match="elbow, shoulder, unrelated") as err:
        build_scene(0.2, arm=bad)
    assert err.value.kind == "joint" and err.value.name == "wrist"


def test_joint_that_does_not_move_the_site_is_refused(user_arm: ArmConfig) -> None:
    bad = ArmConfig(user_arm.path, "tool", ("shoulder", "unrelated"))
    with pytest.raises(InvalidParameterError, match="Joints that do: shoulder, elbow"):
        build_scene(0.2, arm=bad)


def test_missing_model_path_lists_files_there(tmp_path, user_arm: ArmConfig) -> None:
    with pytest.raises(ModelError, match=r"does not exist.*user_arm\.xml"):
        build_scene(0.2, arm=ArmConfig(user_arm.path.parent / "panda.xml", "tool", ("a",)))
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ModelError, match="cannot parse arm model"):
        build_scene(0.2, arm=ArmConfig(broken, "tool", ("a",)))
    with pytest.raises(ModelError, match="Shipped models"):
        model_path("franka.xml")


def test_bad_radii_are_refused() -> None:
    with pytest.raises(InvalidParameterError, match="A107"):
        build_scene({"A107": 0.0})
    with pytest.raises(NameNotFoundError, match="A107"):
        build_scene({"A107": 0.5}, active="A113")


def test_render_draws_the_scene_from_named_cameras(fresh_scene: Scene) -> None:
    s = fresh_scene
    s.set_human_pose(standing_pose() @ np.diag([-1.0, -1.0, 1.0]) + (1.1, 0.0, 0.0))  # facing -x
    s.data.mocap_pos[s.hand_mocap_id] = (0.8, 0.0, 1.2)
    s.forward()
    try:
        image = s.render("side", width=160, height=120)
        assert image.shape == (120, 160, 3) and image.dtype == np.uint8
        assert image.std() > 10  # not a blank or black frame
        rgb = image.astype(int)
        green = (rgb[..., 1] > rgb[..., 0] + 30) & (rgb[..., 1] > rgb[..., 2] + 30)
        assert green.mean() > 0.01  # the translucent sphere shows
        with pytest.raises(NameNotFoundError, match="front, side, top"):
            s.render("overhead", width=160, height=120)
    finally:
        s.close()


_CUBE_OBJ = "\n".join(
    [
        f"v {x} {y} {z}"
        for z in (-0.05, 0.05)
        for x, y in ((-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05))
    ]
    + ["f 1 3 2", "f 1 4 3", "f 5 6 7", "f 5 7 8", "f 1 2 6", "f 1 6 5"]
    + ["f 2 3 7", "f 2 7 6", "f 3 4 8", "f 3 8 7", "f 4 1 5", "f 4 5 8"]
)


def test_user_arm_with_mesh_assets_resolves_them_relative_to_its_file(tmp_path) -> None:
    (tmp_path / "assets").mkdir()
    (tmp_path / "assets" / "cube.obj").write_text(_CUBE_OBJ)
    (tmp_path / "mesh_arm.xml").write_text(
        '<mujoco><compiler meshdir="assets"/><asset><mesh name="cube" file="cube.obj"/></asset>'
        '<worldbody><body name="b"><joint name="j" axis="0 0 1"/>'
        '<geom name="box" type="mesh" mesh="cube" pos="0.2 0 0"/><site name="tip" pos="0.3 0 0"/>'
        "</body></worldbody></mujoco>"
    )
    s = build_scene(0.3, arm=ArmConfig(tmp_path / "mesh_arm.xml", "tip", ("j",)))
    g = s.model.geom("arm/box").id
    assert s.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
    np.testing.assert_allclose(s.model.geom_aabb[g, 3:], 0.05, atol=1e-6)
    points = ArmDistance(s).points
    assert set(points.geom_ids) == {g} and np.all(points.radii >= np.sqrt(2) * 0.05)
