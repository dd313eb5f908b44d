"""The person's whole body as a hard constraint: distances, coverage, plans and statuses."""

from __future__ import annotations

import numpy as np
import pytest

from irl.data.synth import reach_recording
from mjcost.check.contact import body_contact
from mjcost.errors import InvalidParameterError
from mjcost.plan.person import joints_at
from mjcost.plan.planner import PlanningProblem
from mjcost.plan.verdict import PlanChecks, PlanStatus, judge
from mjcost.sim.body import BODY_MARGIN, BONE_LABELS, PersonBody, capsules_signed_distance
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene
from mjcost.sim.skeleton import BONE_RADII, BONES


def _facing(distance: float = 0.6, body: str = "obstacle", n: int = 32) -> PlanningProblem:
    """h stands ``distance`` in front of an arm at the origin (pedestal 0.75 m), a small
    costmap sphere on h's hand, so the torso (not the costmap) is what stands in the way."""
    rec = reach_recording(n_frames=45, distance=1.3, reach=0.3, human_body=0)
    pl = Placement.facing_robot(rec, 0, human_xy=(distance, 0.0), base_pos=(0.0, 0.0, 0.75))
    replay = HumanReplay(rec, 0, 1, pl)
    scene = build_scene(0.1, placement=pl)
    return PlanningProblem(scene, replay, replay.time_grid(n), body=PersonBody(body))


def _sideways(p: PlanningProblem, yaw: float) -> np.ndarray:
    q = p.scene.home_q.copy()
    q[0], q[1], q[3] = yaw, 1.2, -0.3  # the arm stretched out at chest height
    return q


def test_capsule_distance_is_exact_and_the_kernel_matches_numpy() -> None:
    rng = np.random.default_rng(3)
    joints = rng.normal(0.0, 0.3, (4, 25, 3))
    pos = rng.normal(0.0, 0.4, (4, 30, 3))
    radii = rng.uniform(0.0, 0.05, 30)
    a = capsules_signed_distance(pos, radii, joints, 0.02)
    b = capsules_signed_distance(pos, radii, joints, 0.02, use_kernel=False)
    np.testing.assert_allclose(a.distance, b.distance, atol=1e-12)
    np.testing.assert_allclose(a.normal, b.normal, atol=1e-9)
    # culling bones far from each group of points changes nothing within the band
    groups = np.array([0, 10, 11, 30])
    c = capsules_signed_distance(pos, radii, joints, 0.02, far=0.1, groups=groups)
    inside = a.distance < 0.1
    np.testing.assert_allclose(c.distance[inside], a.distance[inside], atol=1e-12)
    np.testing.assert_allclose(c.normal[inside], a.normal[inside], atol=1e-12)
    assert np.all(c.distance[~inside] >= 0.1 - 1e-12)
    # brute force: sample each bone's segment densely
    s = np.linspace(0, 1, 4001)
    for t, k in ((0, 0), (2, 17), (3, 29)):
        best = np.inf
        for (pa, pb), r in zip(BONES, BONE_RADII, strict=True):
            seg = joints[t, pa] + s[:, None] * (joints[t, pb] - joints[t, pa])
            best = min(best, float(np.linalg.norm(seg - pos[t, k], axis=1).min()) - r - 0.02)
        assert a.distance[t, k] == pytest.approx(best - radii[k], abs=1e-4)
    # the normal is the gradient (finite differences)
    h = 1e-6
    for axis in range(3):
        dp = pos.copy()
        dp[..., axis] += h
        fd = (capsules_signed_distance(dp, radii, joints, 0.02).distance - a.distance) / h
        ok = np.abs(a.distance) > 1e-3  # away from the medial kinks
        np.testing.assert_allclose(fd[ok], a.normal[..., axis][ok], atol=1e-4)


def test_body_settings_reject_bad_values_naming_the_choices() -> None:
    with pytest.raises(InvalidParameterError, match="obstacle, ignore"):
        PersonBody("wall")
    with pytest.raises(InvalidParameterError, match="body_margin"):
        PersonBody(margin=-0.01)


def test_the_arm_points_cover_the_links_so_no_bone_slips_between_them() -> None:
    # wherever the planner's points say clear with a margin, MuJoCo's own geom distance of
    # every arm geom to every bone says clear too (no false clear)
    p = _facing(0.55)
    rng = np.random.default_rng(0)
    q = rng.uniform(p.lower, p.upper, (120, p.scene.n_arm))
    joints = np.repeat(p.body_joints[:1], len(q), axis=0)
    pos = p.distance.frames(q).positions
    planner = capsules_signed_distance(pos, p.point_radii, joints, BODY_MARGIN)
    mj = body_contact(p.scene, q, joints).min_clearance
    clear = planner.distance[:, ~p.immovable_points].min(axis=1) >= 0
    assert clear.sum() > 20 and (~clear).sum() > 10  # both kinds occur
    assert np.all(mj[clear] >= 0.0)
    # without the margin the points agree with MuJoCo to within the valleys between a capsule
    # link's spheres (<= 0.134 r, 8 mm) on one side and the boxes' covering on the other
    raw = capsules_signed_distance(pos, p.point_radii, joints, 0.0).distance
    raw = raw[:, ~p.immovable_points].min(axis=1)
    near = (mj >= 0.0) & (mj < 0.3)  # outside (depths inside are measured differently)
    assert np.all(raw[near] <= mj[near] + 0.008) and np.all(mj[near] - raw[near] < 0.03)
    assert BODY_MARGIN > 0.008  # the margin covers the valleys


def test_a_straight_path_through_the_torso_goes_around_it_and_not_when_ignored() -> None:
    p = _facing(0.6)
    qs, qg = _sideways(p, -1.4), _sideways(p, 1.4)
    line = p.line(qs, qg)
    pos = p.distance.frames(line).positions
    through = capsules_signed_distance(pos, p.point_radii, p.body_joints, 0.0).distance
    bones = capsules_signed_distance(pos, p.point_radii, p.body_joints, 0.0).bone
    assert through.min() < -0.05  # the straight path sweeps through the person
    assert BONE_LABELS[int(bones.flat[np.argmin(through)])].startswith("Spine")  # the torso
    out = p.plan(q_start=qs, goal_q=qg, init="line")
    assert out.verdict.status is PlanStatus.SUCCESS, out.verdict.reason
    t, q, _, _ = out.timing.dense()
    contact = body_contact(p.scene, q, joints_at(p, p.times[0] + t))
    assert contact.frames_in_contact == 0 and contact.min_clearance.min() > 0.0
    assert out.verdict.checks.min_body_clearance_m >= 0.0
    # the paper's setting: the body is not in the problem, the arm passes through the torso
    ig = _facing(0.6, body="ignore")
    out_ig = ig.plan(q_start=qs, goal_q=qg, init="line")
    t, q, _, _ = out_ig.timing.dense()
    assert body_contact(ig.scene, q, joints_at(ig, ig.times[0] + t)).max_depth_m > 0.02
    assert out_ig.verdict.success and "body was ignored" in out_ig.verdict.reason


def test_a_start_inside_the_person_is_infeasible_and_names_the_bone() -> None:
    p = _facing(0.6)
    qs = _sideways(p, 0.0)  # stretched straight into the chest
    out = p.plan(q_start=qs, goal_q=_sideways(p, 1.4), init="line")
    assert out.verdict.status is PlanStatus.INFEASIBLE
    assert "start configuration" in out.verdict.reason and "inside the person" in out.verdict.reason
    assert not out.success


def test_a_goal_inside_the_person_is_moved_out_or_fails_with_its_reason() -> None:
    p = _facing(0.6)
    chest = p.body_joints[-1, 20] + np.array([-0.05, 0.0, 0.0])  # SpineShoulder, in the torso
    out = p.plan(q_start=_sideways(p, -1.4), goal_xyz=chest, init="line")
    assert not out.success
    assert out.verdict.status in (PlanStatus.GOAL_UNREACHABLE, PlanStatus.INFEASIBLE)
    t, q, _, _ = out.timing.dense()
    if out.verdict.status is PlanStatus.GOAL_UNREACHABLE:  # moved out: the goal is clear
        assert body_contact(p.scene, q[-1:], joints_at(p, p.times[-1:])).max_depth_m == 0.0


def test_a_plan_stopped_inside_the_person_touches_it_with_depth_time_and_bone() -> None:
    from mjcost.plan.chomp import ChompConfig

    p = _facing(0.6)
    out = p.plan(
        q_start=_sideways(p, -1.4),
        goal_q=_sideways(p, 1.4),
        init="line",
        config=ChompConfig(max_iter=1),
        fallback_init=False,
        retime_rounds=0,
    )
    v = out.verdict
    assert v.status is PlanStatus.TOUCHES_PERSON, v.reason
    assert "mm at t = " in v.reason and v.checks.body_part in v.reason
    assert v.checks.body_part in BONE_LABELS and v.checks.body_penetration_m > 0.05


def test_the_verdict_never_says_success_for_a_motion_that_enters_the_person() -> None:
    base = PlanChecks(True, 0, 0, 0, 0.0, 0.01, 0.0, None, 0.0, 0.5, 0.5, 0.5)
    assert judge(base).success
    touch = PlanChecks(
        True, 0, 0, 0, 0.0, 0.01, 0.0, None, 0.0, 0.5, 0.5, 0.5,
        body_penetration_m=0.004, body_time_s=1.25, body_part="SpineMid-SpineShoulder",
    )  # fmt: skip
    v = judge(touch)
    assert v.status is PlanStatus.TOUCHES_PERSON
    assert "SpineMid-SpineShoulder by 4.0 mm at t = 1.25 s" in v.reason
    ignored = PlanChecks(
        True, 0, 0, 0, 0.0, 0.01, 0.0, None, 0.0, 0.5, 0.5, 0.5,
        body_obstacle=False, body_penetration_m=0.004, body_part="Neck-Head",
    )  # fmt: skip
    assert judge(ignored).success and "ignored" in judge(ignored).reason


def test_validation_and_video_report_the_bones_the_arm_enters(tmp_path) -> None:
    from mjcost.check.render import RenderConfig, render_video
    from mjcost.check.validate import validate_trajectory

    p = _facing(0.6, body="ignore")
    qs, qg = _sideways(p, -1.4), _sideways(p, 1.4)
    line = p.line(qs, qg)  # straight through the torso
    v = validate_trajectory(p, line, label="line").summary
    assert v["body_frames_in_contact"] > 0 and v["body_max_depth_m"] > 0.05
    assert v["body_deepest_bone"] in BONE_LABELS and not v["body_clear"]
    assert all(x["frames_in_contact"] > 0 for x in v["body_parts"].values())
    assert any(k.startswith("Spine") for k in v["body_parts"])
    config = RenderConfig(width=96, height=72, fps=8, contact_sheet_frames=0)
    bones = p.scene.human_bone_geom_ids
    before = p.scene.model.geom_rgba[bones].copy()
    res = render_video(p, {"line": line}, tmp_path / "v.mp4", config=config)
    body = res.body_clearance["line"]
    assert body.shape == (res.n_frames, 24) and (body < 0).any() and (body > 0).any()
    np.testing.assert_array_equal(p.scene.model.geom_rgba[bones], before)  # colours restored


def test_plan_cli_exits_3_naming_the_bone_when_the_only_way_is_through_the_person(
    tmp_path, capsys
) -> None:
    from irl.data.ntu import write_skeleton
    from mjcost.app.cli import main
    from mjcost.plan.scenario import Scenario

    rec = tmp_path / "S001C001P001R001A107.skeleton"
    write_skeleton(rec, reach_recording(n_frames=45, distance=1.3, reach=0.3, human_body=0))
    place = ["--placement", "facing", "--human-xy", "0.6", "0", "--radius", "0.1"]
    world = Scenario(str(rec), placement="facing", human_xy=(0.6, 0.0), radii=(("x", 0.1),))
    problem = world.build().problem()
    chest = problem.body_joints[-1, 1] + np.array([-0.03, 0.0, 0.0])  # SpineMid, in the torso
    goal = ["--goal-xyz", *(f"{x:.4f}" for x in chest)]
    out = tmp_path / "plan"
    code = main(["plan", "--recording", str(rec), *place, *goal, "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 3, text
    assert "inside the person's Spine" in text and "falls short" in text
    # the paper's setting: the body is ignored, the same goal is planned into it
    code = main(["plan", "--recording", str(rec), *place, *goal, "--body", "ignore",
                 "--out", str(tmp_path / "ig")])  # fmt: skip
    text = capsys.readouterr().out
    assert "ignored (--body ignore)" in text
    # a bad mode is exit 2 naming the choices
    with pytest.raises(SystemExit) as exc:
        main(["plan", "--recording", str(rec), *place, "--body", "wall", "--out", str(out)])
    assert exc.value.code == 2


def test_a_stream_around_the_torso_keeps_the_true_body_out_and_reports_it() -> None:
    from mjcost.live.receding import StreamConfig
    from mjcost.live.source import RecordingStream
    from mjcost.live.streaming import run_stream

    p = _facing(0.6)
    qs, qg = _sideways(p, -1.4), _sideways(p, 1.4)
    cfg = StreamConfig(budget_ms=200.0, settle_s=1.5)  # generous: the test machine is shared
    res = run_stream(p, RecordingStream(p.replay), qg, q_start=qs, config=cfg)
    s = res.summary
    assert s["body"] == "obstacle" and s["body_margin_m"] == BODY_MARGIN
    assert s["body_frames_in_contact"] == 0 and s["body_max_depth_m"] == 0.0, s["body_parts"]
    assert s["status"] != "TOUCHED_PERSON"
    # the planner's field saw the held body: a straight line through the torso is penetrating
    from mjcost.live.prediction import HandPredictor
    from mjcost.live.receding import RecedingPlanner

    rp = RecedingPlanner(p, qg, float(p.times[-1]), HandPredictor(), cfg)
    frame = next(iter(RecordingStream(p.replay)))
    rp.observe_body(frame.joints, frame.valid)
    line = p.line(qs, qg)
    pen = rp._penetration(line, np.tile(p.hand[0], (len(line), 1)), np.full(len(line), 0.1))
    assert pen.max() > 0.05


def test_the_default_start_moves_off_home_when_the_person_covers_it() -> None:
    from mjcost.plan.person import START_CLEARANCE, default_start

    p = _facing(0.4)  # the person stands within the sweep of the home pose
    home = p.scene.home_q
    pos = p.distance.frames(home[None]).positions
    d = capsules_signed_distance(pos, p.point_radii, p.body_joints[:1], BODY_MARGIN).distance
    assert d[0, ~p.immovable_points].min() < -0.05
    q = default_start(p)
    pos = p.distance.frames(q[None]).positions
    d = capsules_signed_distance(pos, p.point_radii, p.body_joints[:1], BODY_MARGIN).distance
    assert d[0, ~p.immovable_points].min() >= START_CLEARANCE - 1e-6
    assert 0.0 < np.abs(q - home).max() < 0.5  # near home: the nearest clear configuration
    out = p.plan(init="line", goal_q=_sideways(p, 1.4))
    assert out.verdict.status is not PlanStatus.INFEASIBLE, out.verdict.reason
    np.testing.assert_allclose(out.optimized[0], q)
    # an explicit start inside the person is the user's: INFEASIBLE, never moved
    bad = p.plan(init="line", q_start=home, goal_q=_sideways(p, 1.4))
    assert bad.verdict.status is PlanStatus.INFEASIBLE


_LINK_OBJ = "\n".join(  # a 0.3 x 0.06 x 0.06 m bar along +x, as a mesh
    [f"v {x} {y} {z}" for x in (0.0, 0.3) for y in (-0.03, 0.03) for z in (-0.03, 0.03)]
    + ["f 1 2 4", "f 1 4 3", "f 5 7 8", "f 5 8 6", "f 1 5 6", "f 1 6 2"]
    + ["f 3 4 8", "f 3 8 7", "f 1 3 7", "f 1 7 5", "f 2 6 8", "f 2 8 4"]
)
_MESH_ARM = """
<mujoco model="bar_arm">
  <compiler angle="radian" meshdir="assets"/>
  <asset><mesh name="bar" file="bar.obj"/></asset>
  <worldbody>
    <body name="base">
      <geom name="base_g" type="cylinder" size="0.06 0.05"/>
      <body name="l1" pos="0 0 0.1">
        <joint name="yaw" axis="0 0 1" range="-3 3"/>
        <geom name="l1_g" type="cylinder" fromto="0 0 0 0 0 0.35" size="0.05"/>
        <body name="l2" pos="0 0 0.35">
          <joint name="pitch" axis="0 1 0" range="-2.5 2.5"/>
          <geom name="l2_g" type="mesh" mesh="bar"/>
          <body name="l3" pos="0.3 0 0">
            <joint name="elbow" axis="0 1 0" range="-2.5 2.5"/>
            <geom name="l3_g" type="box" size="0.15 0.025 0.025" pos="0.15 0 0"/>
            <body name="l4" pos="0.3 0 0">
              <joint name="wrist" axis="1 0 0" range="-3 3"/>
              <geom name="l4_g" type="capsule" fromto="0 0 0 0.1 0 0" size="0.03"/>
              <site name="tool" pos="0.12 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position joint="yaw" kp="200"/><position joint="pitch" kp="200"/>
    <position joint="elbow" kp="200"/><position joint="wrist" kp="200"/>
  </actuator>
  <keyframe><key name="home" qpos="0 0.4 0.6 0"/></keyframe>
</mujoco>
"""


def test_an_arm_of_meshes_and_boxes_is_covered_and_planned_around_the_person(tmp_path) -> None:
    from mjcost.sim.scene import ArmConfig

    (tmp_path / "assets").mkdir()
    (tmp_path / "assets" / "bar.obj").write_text(_LINK_OBJ)
    (tmp_path / "bar_arm.xml").write_text(_MESH_ARM)
    arm = ArmConfig(tmp_path / "bar_arm.xml", "tool", ("yaw", "pitch", "elbow", "wrist"))
    rec = reach_recording(n_frames=45, distance=1.3, reach=0.3, human_body=0)
    pl = Placement.facing_robot(rec, 0, human_xy=(0.45, 0.0), base_pos=(0.0, 0.0, 0.75))
    replay = HumanReplay(rec, 0, 1, pl)
    scene = build_scene(0.1, placement=pl, arm=arm)
    p = PlanningProblem(scene, replay, replay.time_grid(32))
    # coverage: the planner's spheres never call clear what MuJoCo's geoms put in a bone
    rng = np.random.default_rng(5)
    q = rng.uniform(p.lower, p.upper, (300, scene.n_arm))
    joints = np.repeat(p.body_joints[:1], len(q), axis=0)
    pos = p.distance.frames(q).positions
    d = capsules_signed_distance(pos, p.point_radii, joints, BODY_MARGIN).distance
    clear = d[:, ~p.immovable_points].min(axis=1) >= 0
    mj = body_contact(scene, q, joints).min_clearance
    assert clear.sum() > 10 and (mj < 0).sum() > 5
    assert np.all(mj[clear] >= 0.0)
    # a sweep from one side to the other around the person: never SUCCESS inside it
    qs = np.array([-1.3, 0.2, 0.9, 0.0])
    qg = np.array([1.3, 0.2, 0.9, 0.0])
    line = p.line(qs, qg)
    assert body_contact(scene, line, p.body_joints).max_depth_m > 0.05  # straight: through
    out = p.plan(q_start=qs, goal_q=qg, init="line")
    assert out.verdict.status is PlanStatus.SUCCESS, out.verdict.reason
    t, qd, _, _ = out.timing.dense()
    assert body_contact(scene, qd, joints_at(p, p.times[0] + t)).frames_in_contact == 0
