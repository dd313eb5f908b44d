"""Streaming: frame sources, hand prediction, the command limiter and a streamed run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from irl.data.ntu import write_skeleton
from irl.data.recording import N_JOINTS
from irl.data.synth import reach_recording
from mjcost.app.cli import main
from mjcost.errors import InvalidParameterError
from mjcost.live.prediction import HandPredictor, PredictorConfig, Track, prediction_errors
from mjcost.live.receding import MotionLimits, StreamConfig, limit_step, motion_limits
from mjcost.live.source import HAND_JOINT, Frame, FrameSource, RecordingStream
from mjcost.live.streaming import StreamStatus, oracle_comparison, run_stream
from mjcost.plan.planner import PlanningProblem
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene

# h (body 0) loses its right hand for frames 20..25 of the reach recording.
_DROPOUT = ((0, HAND_JOINT, 20, 26),)


def _frames(positions: np.ndarray, dt: float = 1 / 30, untracked=()) -> list[Frame]:
    out = []
    for k, p in enumerate(positions):
        joints = np.zeros((N_JOINTS, 3))
        joints[HAND_JOINT] = p
        valid = np.zeros(N_JOINTS, dtype=bool)
        valid[HAND_JOINT] = k not in untracked
        out.append(Frame(time=k * dt, joints=joints, valid=valid))
    return out


def test_recording_stream_delivers_world_frames_in_order_with_untracked_hands() -> None:
    rec = reach_recording(n_frames=40, dropouts=_DROPOUT)
    replay = HumanReplay(rec, 0, 1, Placement.default(rec, 0, 1))
    stream = RecordingStream(replay, start_s=0.1)
    assert isinstance(stream, FrameSource) and stream.rate_hz == 30.0
    frames = list(stream)
    assert len(frames) == len(stream) == 37  # frames 3..39
    assert np.all(np.diff([f.time for f in frames]) > 0)
    hands = [f.hand is None for f in frames]
    assert [i + 3 for i, lost in enumerate(hands) if lost] == list(range(20, 26))
    np.testing.assert_allclose(frames[0].joints, replay.world_joints(0)[3])
    with pytest.raises(InvalidParameterError, match=r"Frame.joints must be \(25, 3\)"):
        Frame(time=0.0, joints=np.zeros((3, 3)), valid=np.ones(25, bool))


def test_predictor_extrapolates_a_moving_hand_and_inflates_while_it_is_untracked() -> None:
    v = np.array([0.3, 0.0, -0.1])  # [m/s]
    frames = _frames(np.arange(30)[:, None] / 30 * v + [1.0, 0.0, 1.2], untracked={20, 21, 22})
    cv = HandPredictor(PredictorConfig(model="constant_velocity"))
    hold = HandPredictor(PredictorConfig(model="hold"))
    for f in frames[:10]:
        cv.update(f)
        hold.update(f)
    now = frames[9].time
    truth = frames[9].hand + 0.3 * v
    p_cv = cv.predict(now, [now, now + 0.3], horizon_s=1.0)
    p_hold = hold.predict(now, [now + 0.3], horizon_s=1.0)
    assert np.linalg.norm(p_cv.centres[1] - truth) < 1e-9  # exact for a constant velocity
    assert np.linalg.norm(p_hold.centres[0] - truth) == pytest.approx(0.3 * np.linalg.norm(v))
    cfg = cv.config
    assert p_cv.inflation[0] == pytest.approx(cfg.sigma0_m)
    assert p_cv.inflation[1] == pytest.approx(cfg.sigma0_m + 0.3 * cfg.sigma_rate_m_s)
    # untracked frames: the estimate is held and the sphere inflates with the time since
    for f in frames[10:22]:
        cv.update(f)
    assert cv.track is Track.HELD
    late = cv.predict(frames[21].time, [frames[21].time], horizon_s=1.0)
    assert late.inflation[0] == pytest.approx(cfg.sigma0_m + 2 / 30 * cfg.sigma_rate_m_s)
    far = cv.predict(frames[21].time, [frames[21].time + 5.0], horizon_s=1.0)
    grown = cfg.sigma0_m + (2 / 30 + 1.0) * cfg.sigma_rate_m_s  # held at the 1 s horizon
    assert far.inflation[0] == pytest.approx(min(cfg.sigma_max_m, grown))
    cv.end()
    assert cv.track is Track.ENDED
    with pytest.raises(InvalidParameterError, match="increasing time"):
        cv.update(frames[0])
    with pytest.raises(InvalidParameterError, match="no valid hand sample"):
        HandPredictor().predict(0.0, [0.0], 1.0)
    errors = prediction_errors([frames[:20]], [0.1, 0.3], PredictorConfig(model="hold"))
    assert errors[0.3].max() == pytest.approx(0.3 * np.linalg.norm(v), rel=1e-6)
    assert errors[0.1].size == 17  # frames 0..16 have one 3 frames later


def test_person_lost_for_long_is_held_still() -> None:
    frames = _frames(np.linspace([0, 0, 1], [0.3, 0, 1], 40), untracked=set(range(10, 40)))
    p = HandPredictor(PredictorConfig(lost_after_s=0.5))
    for f in frames:
        p.update(f)
    assert p.track is Track.LOST
    pred = p.predict(frames[-1].time, [frames[-1].time + 1.0], horizon_s=1.0)
    np.testing.assert_allclose(pred.centres[0], frames[9].hand, atol=1e-9)  # no velocity
    assert pred.inflation[0] == pytest.approx(p.config.sigma_max_m)


def test_limit_step_never_commands_a_jump(rng) -> None:
    lim = MotionLimits(
        lower=-np.ones(3), upper=np.ones(3), velocity=[1.0, 2.0, 0.5], acceleration=[5.0, 5, 20]
    )
    dt = 1 / 30
    q, v = np.zeros(3), np.zeros(3)
    for _ in range(200):
        target = rng.uniform(-3, 3, 3)  # anywhere, also outside the limits
        q2, v2 = limit_step(q, v, target, dt, lim)
        assert np.all(np.abs(q2 - q) <= lim.velocity * dt + 1e-12)
        assert np.all(np.abs(v2 - v) <= lim.acceleration * dt + 1e-9)
        assert np.all(q2 >= lim.lower) and np.all(q2 <= lim.upper)
        q, v = q2, v2
    with pytest.raises(InvalidParameterError, match="velocity > 0"):
        MotionLimits(lower=-np.ones(2), upper=np.ones(2), velocity=[1, 0], acceleration=[1, 1])


@pytest.fixture(scope="module")
def toy_problem() -> PlanningProblem:
    rec = reach_recording(n_frames=45, dropouts=_DROPOUT)
    placement = Placement.default(rec, 0, 1, base_height_offset=-0.333)
    replay = HumanReplay(rec, 0, 1, placement)
    scene = build_scene(0.3, placement=placement)
    return PlanningProblem(scene, replay, replay.time_grid(32))


def test_streamed_run_reaches_the_goal_within_the_limits_and_clear_of_the_true_sphere(
    toy_problem, tmp_path
) -> None:
    from mjcost.check.config import RenderConfig
    from mjcost.live.video import render_stream_video

    p = toy_problem
    offline = p.plan()
    cfg = StreamConfig(budget_ms=200.0, settle_s=1.0)  # generous: the test machine is shared
    res = run_stream(p, RecordingStream(p.replay), offline.goal.q, config=cfg)
    s = res.summary
    for key in (
        "replan_ms_p50",
        "replan_ms_p95",
        "replan_ms_max",
        "deadline_misses",
        "max_penetration_m",
        "frames_in_costmap",
        "goal_error_m",
        "status",
    ):
        assert key in s
    assert s["max_penetration_m"] <= cfg.penetration_tolerance_m
    assert s["goal_error_m"] <= cfg.goal_tolerance_m
    assert s["max_velocity_ratio"] <= 1.0 + 1e-9 and s["max_acceleration_ratio"] <= 1.0 + 1e-9
    assert res.status is StreamStatus[s["status"]]
    assert s["status"] in ("REACHED", "DEADLINE_MISSED")
    lim = motion_limits(p)
    step = np.abs(np.diff(res.q_cmd, axis=0)).max(axis=0)
    assert np.all(step <= lim.velocity * cfg.dt + 1e-9)  # never a jump
    tracks = [r["track"] for r in res.records]
    assert "HELD" in tracks  # the hand dropout was held and said so
    held = [r for r in res.records if r["track"] == "HELD"]
    assert all(len(r["q_cmd_rad"]) == 7 and np.isfinite(r["replan_ms"]) for r in held)
    assert len(res.records) == s["frames"] == len(res.times)
    video = render_stream_video(
        p, res, tmp_path / "s.mp4", config=RenderConfig(width=160, height=120), progress=False
    )
    assert video.n_frames == len(res.times) and video.video.stat().st_size > 1000
    cmp = oracle_comparison(p, offline, res, cfg.goal_tolerance_m)
    assert set(cmp) == {"offline", "stream", "ratios"}
    assert cmp["ratios"]["path_length_m"] is not None and cmp["ratios"]["path_length_m"] < 2.0


def _planner(problem: PlanningProblem, goal_q: np.ndarray):
    from mjcost.live.receding import RecedingPlanner

    return RecedingPlanner(problem, goal_q, float(problem.times[-1]), HandPredictor())


def test_a_predicted_reach_never_closes_the_goal_beyond_the_committed_part(toy_problem) -> None:
    """A hand predicted to move over the goal: beyond the committed waypoints the sphere stops
    short of the goal's body points (else CHOMP bends the plan into a detour around a goal it
    cannot reach); the committed waypoints keep the prediction as it is."""
    from mjcost.live.prediction import Prediction
    from mjcost.live.receding import _GOAL_MARGIN

    p = toy_problem
    goal_q = p.plan().goal.q
    planner = _planner(p, goal_q)
    goal_pts = p.distance.frames(goal_q[None]).positions[0]  # (P, 3)
    ee_goal = p.ee_positions(goal_q)[0]
    away = ee_goal + np.array([0.0, 0.0, 1.0])  # a hand 1 m above the goal...
    s = np.linspace(0.0, 1.0, 8)[:, None]
    centres = away + s * (ee_goal - away)  # ...predicted to come straight down onto it
    pred = Prediction(
        times=s[:, 0], centres=centres, inflation=np.full(8, 0.005), track=Track.OBSERVED
    )

    def clearance(c: np.ndarray, infl: np.ndarray) -> np.ndarray:
        d = np.linalg.norm(goal_pts[None] - c[:, None], axis=-1) - p.point_radii
        return d.min(axis=1) - p.radius - infl

    out = planner._sphere(pred, keep=3, speed_m=0.0)
    np.testing.assert_allclose(out.centres[:3], centres[:3])  # committed part: as predicted
    assert clearance(centres, pred.inflation)[-1] < -0.2  # the raw prediction covers the goal
    assert np.all(clearance(out.centres, out.inflation)[3:] >= _GOAL_MARGIN - 1e-9)
    assert np.linalg.norm(out.centres[-1] - centres[-1]) > 0.3  # held off, not just shrunk
    # a prediction moving away from the goal (further up) is left alone
    up = away + s * np.array([0.0, 0.0, 0.5])
    back = Prediction(times=s[:, 0], centres=up, inflation=pred.inflation, track=Track.OBSERVED)
    np.testing.assert_allclose(planner._sphere(back, keep=3, speed_m=0.0).centres, up)


def test_the_speed_term_counts_only_a_hand_moving_towards_the_arm(toy_problem) -> None:
    from mjcost.live.prediction import Prediction

    p = toy_problem
    q = p.scene.home_q
    planner = _planner(p, q)
    pts = p.distance.frames(q[None]).positions[0]
    hand = pts.mean(axis=0) + np.array([0.6, 0.0, 0.0])
    towards = pts[np.argmin(np.linalg.norm(pts - hand, axis=1))] - hand
    towards /= np.linalg.norm(towards)

    def term(v: np.ndarray) -> float:
        pred = Prediction(
            times=np.zeros(1),
            centres=hand[None],
            inflation=np.zeros(1),
            track=Track.OBSERVED,
            velocity=v,
        )
        return planner._speed_term(q, pred)

    reaction = planner.predictor.config.reaction_s
    assert term(0.5 * towards) == pytest.approx(reaction * 0.5)
    assert term(-0.5 * towards) == 0.0  # moving away threatens nothing
    side = np.cross(towards, [0.0, 0.0, 1.0])
    assert term(0.5 * side / np.linalg.norm(side)) == pytest.approx(0.0, abs=1e-9)


def test_a_plan_held_inside_the_sphere_does_not_park_the_arm_behind_it() -> None:
    """A messy handshake where the way to the goal passes the partner's hand: with a few CHOMP
    iterations a tick and the costmap weight reset every tick, the plan stayed inside the
    predicted sphere, every tick was STOP and the arm parked 0.63 m short of the goal
    (GOAL_MISSED). The penalty carried across ticks takes it around the hand."""
    from irl.data.demos import two_person_demo
    from irl.data.synth import SynthOptions, synth_recording
    from mjcost.plan.chomp import ChompConfig
    from mjcost.plan.scenario import DEFAULT_BASE_HEIGHT_OFFSET

    rec = synth_recording(
        0.31, np.random.default_rng(9), action=58, n_frames=45, options=SynthOptions.messy()
    )
    demo = two_person_demo(rec)
    h, r = demo.human_body, demo.robot_body
    placement = Placement.default(rec, h, r, base_height_offset=DEFAULT_BASE_HEIGHT_OFFSET)
    replay = HumanReplay(rec, h, r, placement)
    p = PlanningProblem(build_scene(0.31, placement=placement), replay, replay.time_grid(32))
    offline = p.plan()
    assert offline.verdict.success  # the goal can be reached around the hand
    # 4 iterations a tick, independent of the machine's load (the budget never binds)
    chomp = ChompConfig(extra_iter_after_free=5, max_iter=4)
    cfg = StreamConfig(budget_ms=1000.0, chomp=chomp)
    res = run_stream(p, RecordingStream(replay), offline.goal.q, config=cfg)
    s = res.summary
    assert s["status"] == "REACHED", (s["status"], s["goal_error_m"], s["fallbacks"])
    assert s["goal_error_m"] <= cfg.goal_tolerance_m
    assert s["max_penetration_m"] <= cfg.penetration_tolerance_m
    assert s["fallbacks"].get("STOP", 0) <= 5  # 80 of 90 ticks before


def test_a_budget_below_one_iteration_is_an_error_naming_the_flag(toy_problem) -> None:
    p = toy_problem
    with pytest.raises(InvalidParameterError, match="--budget-ms"):
        run_stream(
            p, RecordingStream(p.replay), p.scene.home_q, config=StreamConfig(budget_ms=1e-4)
        )


def test_cli_stream_on_a_recording_shorter_than_the_horizon(tmp_path, capsys) -> None:
    rec = reach_recording(n_frames=24)  # 0.8 s < the 1 s horizon
    path = write_skeleton(tmp_path / "S001C001P001R001A107.skeleton", rec)
    out = tmp_path / "stream"
    args = ["stream", "--recording", str(path), "--radius", "0.3", "--out", str(out)]
    code = main([*args, "--budget-ms", "200"])
    data = json.loads((out / "stream.json").read_text())
    s = data["summary"]
    assert code == (0 if s["status"] == "REACHED" else 3)
    assert s["recording_shorter_than_horizon"]
    assert s["max_penetration_m"] <= 0.01 and s["goal_error_m"] <= 0.02
    assert set(data["oracle"]) == {"offline", "stream", "ratios"}
    assert len(data["frames"]) == s["frames"]
    with np.load(out / "trajectory.npz") as z:
        assert z["q"].shape == (s["frames"] + 1, 7) and np.all(np.isfinite(z["q"]))
    assert (out / "stream.png").stat().st_size > 1000
    text = capsys.readouterr().out
    assert "status" in text and "person (obstacle): 0 simulated steps in contact" in text
    assert s["body"] == "obstacle" and s["body_max_depth_m"] == 0.0
    with pytest.raises(SystemExit) as exc:  # below the option's range (mjcost.app.ranges)
        main([*args, "--budget-ms", "0.0001", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    assert "argument --budget-ms: 0.0001 is out of range" in capsys.readouterr().err


def test_task_mode_stream_streams_every_planned_recording(tmp_path, monkeypatch) -> None:
    from mjcost.app.tasks import load_task
    from mjcost.errors import TaskFileError

    monkeypatch.setenv("MJCOST_CACHE_DIR", str(tmp_path / "cache"))
    rec = reach_recording(n_frames=30)
    path = write_skeleton(tmp_path / "S001C001P001R001A107.skeleton", rec)
    text = (
        f'[task]\nname = "toy"\nrecordings = ["{path.name}"]\n[costmap]\nradius = 0.3\n'
        '[planner]\nrecordings = 1\nwaypoints = 24\nmode = "stream"\n[render]\nenabled = false\n'
    )
    task_file = tmp_path / "toy.toml"
    task_file.write_text(text)
    out = tmp_path / "run"
    assert main(["run", str(task_file), "--out", str(out)]) == 0
    (entry,) = json.loads((out / "report.json").read_text())["recordings"]
    summary = entry["stream"]["summary"]
    assert summary["status"] in StreamStatus.__members__
    assert summary["max_penetration_m"] <= 0.01
    assert (out / "plans" / path.stem / "stream" / "stream.json").exists()
    assert "Streamed (`stream/`)" in (out / "report.md").read_text()
    task_file.write_text(text.replace('"stream"', '"online"'))
    with pytest.raises(TaskFileError, match="planner.mode = 'online' is not allowed"):
        load_task(task_file)
