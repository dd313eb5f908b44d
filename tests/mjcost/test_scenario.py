"""Scenario: JSON round trip, validation, and both placements building a world."""

from __future__ import annotations

import numpy as np
import pytest

from irl.data.ntu import write_skeleton
from irl.data.synth import synth_recording
from mjcost.errors import InvalidParameterError
from mjcost.plan.scenario import Scenario


@pytest.fixture(scope="module")
def recording_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "S001C001P001R001A113.skeleton"
    write_skeleton(path, synth_recording(0.2, np.random.default_rng(5), action=113))
    return path


def test_round_trip_and_unknown_keys(recording_file, tmp_path) -> None:
    sc = Scenario(recording=str(recording_file), radii={"A113": 0.2, "A107": 0.5}, active="A107")
    path = sc.save(tmp_path / "scenario.json")
    assert Scenario.load(path) == sc and sc.radius == 0.5
    with pytest.raises(InvalidParameterError, match="unknown scenario keys \\['radius'\\]"):
        Scenario.from_dict({"recording": "x", "radius": 0.3})
    with pytest.raises(InvalidParameterError, match="valid choices: demonstrator, facing"):
        Scenario(recording="x", placement="behind")
    # a user arm alone is a scenario (its site and joints are inferred when it is built)
    assert Scenario(recording="x", arm_path="arm.xml").arm_joints is None
    with pytest.raises(InvalidParameterError, match="valid choices: auto, pedestal, floor"):
        Scenario(recording="x", mount="table")


@pytest.mark.parametrize("placement", ["demonstrator", "facing"])
def test_both_placements_build_a_plannable_world(recording_file, placement) -> None:
    world = Scenario(
        recording=str(recording_file), radii={"A113": 0.2}, placement=placement, n_waypoints=16
    ).build()
    assert world.times.shape == (16,)
    base = world.scene.base_pos
    hand = world.replay.sample(world.times).hand
    if placement == "demonstrator":  # the arm's shoulder joint where r's shoulder was
        sh = world.replay.track(world.replay.robot_body, "ShoulderRight", world.times[-1:]).pos[0]
        assert np.allclose(base[:2], sh[:2], atol=1e-6) and base[2] == pytest.approx(
            sh[2] - 0.333, abs=1e-6
        )
    else:
        assert np.allclose(base, [0.0, 0.0, 0.8])
    assert np.all(np.linalg.norm(hand - base, axis=1) < 2.5)  # h stands within a couple of metres
