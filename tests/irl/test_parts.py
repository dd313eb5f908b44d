"""Body parts of h: names, the synthetic demonstrator's keep-away rule, one radius per part."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from irl.costmap.corpus import learn_corpus, radii_document
from irl.costmap.learn import LearnConfig
from irl.costmap.parts import parse_parts, part_features
from irl.data.demos import two_person_demo
from irl.data.recording import joint_index
from irl.data.synth import keep_away, synth_recording, write_synthetic_corpus
from irl.errors import InvalidParameterError

HAND, HEAD, Z = 0.2, 0.5, 0.05


def test_part_names_accept_kinect_and_snake_case() -> None:
    assert joint_index("hand_right") == joint_index("HandRight") == joint_index(" head") + 8 == 11
    assert parse_parts("hand_right,hand_left,head,spine_mid") == (
        "HandRight",
        "HandLeft",
        "Head",
        "SpineMid",
    )
    with pytest.raises(
        InvalidParameterError, match="unknown joint .nose.*valid choices: SpineBase"
    ):
        parse_parts("hand_right,nose")
    with pytest.raises(InvalidParameterError, match="listed twice"):
        parse_parts("head,Head")


def test_keep_away_leaves_every_sphere_and_moves_nothing_outside(rng) -> None:
    h_joints = rng.normal(size=(50, 25, 3)) * 0.1
    h_hand = h_joints[:, 11]
    r_hand = h_joints[:, 3] + rng.normal(size=(50, 3)) * 0.3
    out = keep_away(r_hand, h_hand, 0.2, h_joints, {"Head": 0.4})
    assert np.all(np.linalg.norm(out - h_hand, axis=1) >= 0.2 - 1e-6)
    assert np.all(np.linalg.norm(out - h_joints[:, 3], axis=1) >= 0.4 - 1e-6)
    far = (np.linalg.norm(r_hand - h_hand, axis=1) > 0.2) & (
        np.linalg.norm(r_hand - h_joints[:, 3], axis=1) > 0.4
    )
    assert np.array_equal(out[far], r_hand[far])


def test_synthetic_demonstrator_touches_both_boundaries() -> None:
    """The generator's own ground truth: never closer than either distance, and each boundary
    reached by some demonstrations (the min over a clip, up to sensor noise)."""
    rng = np.random.default_rng(5)
    hand_min, head_min = [], []
    for _ in range(12):
        rec = synth_recording(HAND, rng, keep_m={"Head": HEAD}, p_untracked=0, p_dropped=0)
        demo = two_person_demo(rec)
        hand_min.append(part_features(demo, "HandRight")[:, 1].min())
        head_min.append(part_features(demo, "Head")[:, 1].min())
    hand_min, head_min = np.array(hand_min), np.array(head_min)
    assert hand_min.min() > HAND - 0.02 and head_min.min() > HEAD - 0.02
    assert np.sum(np.abs(hand_min - HAND) < 0.02) >= 3
    assert np.sum(np.abs(head_min - HEAD) < 0.02) >= 3


def test_learn_parts_recovers_hand_and_head_radii(tmp_path) -> None:
    data = tmp_path / "data"
    write_synthetic_corpus(
        data, {107: HAND}, n_demos=30, rng=np.random.default_rng(3), keep_m={107: {"Head": HEAD}}
    )
    config = LearnConfig(n_boot=0)
    result = learn_corpus(
        data, config=config, rng=np.random.default_rng(0), parts=("hand_right", "head"),
        cache_dir=False, progress=False,
    )  # fmt: skip
    learned = {p: t.radius_m for p, t in result.parts["A107"].items()}
    # naive baseline beside the method: the closest approach over all demonstrations
    naive = {p: min(part_features(d, p)[:, 1].min() for d in result.demos["A107"]) for p in learned}
    print(f"learned {learned}, naive closest approach {naive}")
    assert abs(learned["HandRight"] - HAND) <= Z and abs(learned["Head"] - HEAD) <= Z
    doc = radii_document(result)
    assert doc["version"] == 2
    task = doc["tasks"]["A107"]
    assert list(task["parts"]) == ["HandRight", "Head"]
    assert task["radius_m"] == task["parts"]["HandRight"]["radius_m"]
    # the demonstrator keeps 0.5 m from the head on purpose: identified, a costmap
    for part in ("HandRight", "Head"):
        assert task["parts"][part]["identified"] is True, task["parts"][part]["identification"]
        assert task["parts"][part]["costmap"] is True
    # without parts: version 1, no "parts" (the paper's file)
    assert "parts" not in radii_document(dataclasses.replace(result, parts={}))["tasks"]["A107"]


def test_a_part_the_handshakes_never_avoid_is_not_identified(tmp_path) -> None:
    """Issue 23: ``--parts hand_right,head`` on handshakes learned a head sphere (0.68 m) that
    covered the arm's start; the demonstrator never avoids the head, so it is no costmap."""
    from mjcost.app.commands._inputs import task_from_radii

    data = tmp_path / "data"
    write_synthetic_corpus(data, {107: HAND}, n_demos=30, rng=np.random.default_rng(3))
    result = learn_corpus(
        data, config=LearnConfig(n_boot=0), rng=np.random.default_rng(0),
        parts=("hand_right", "head"), cache_dir=False, progress=False,
    )  # fmt: skip
    ids = result.identified["A107"]
    assert ids["HandRight"].identified and ids["HandRight"].goal_part
    assert not ids["Head"].identified and "not avoided" in ids["Head"].reason
    assert ids["Head"].n_below > 0.05 * ids["Head"].n_demos
    doc = radii_document(result)
    head = doc["tasks"]["A107"]["parts"]["Head"]
    assert head["identified"] is False and head["costmap"] is False
    assert head["identification"]["demos_compared"] == 30
    path = tmp_path / "radii.json"
    path.write_text(__import__("json").dumps(doc))
    key, radius, parts = task_from_radii(path, None)
    assert [p for p, _ in parts] == ["HandRight"]  # no head sphere for the planner
    everything = radii_document(dataclasses.replace(result, parts_all=True))
    assert everything["tasks"]["A107"]["parts"]["Head"]["costmap"] is True
