"""Levelling per camera (issue 23): one up direction per camera group, robust to foot glitches
and people leaning in, beside today's per-recording estimate."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from irl.costmap.corpus import learn_corpus, radii_document
from irl.costmap.learn import LearnConfig
from irl.data.demos import two_person_demo
from irl.data.level import estimate_up
from irl.data.levelling import camera_key, level_groups
from irl.data.ntu import write_skeleton
from irl.data.recording import NtuName, Recording
from irl.data.synth import SynthOptions, synth_recording
from irl.errors import InvalidParameterError

OPTS = SynthOptions(camera_pitch_deg=(17.0, 3.0), camera_seed=1, foot_glitch=0.08, lean_deg=10.0)
Y = np.array([0.0, 1.0, 0.0])


def _deg(a, b) -> float:
    return float(
        np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
    )


def _corpus(cameras: int, per_camera: int, seed: int) -> list[Recording]:
    rng = np.random.default_rng(seed)
    return [
        synth_recording(0.15, rng, action=58, name=NtuName(1, c, 1 + k, 1, 58), options=OPTS)
        for c in range(1, cameras + 1)
        for k in range(per_camera)
    ]


def test_the_generator_gives_one_tilt_per_camera() -> None:
    recs = _corpus(2, 3, 0)
    ups = [r.extra["synth_tilt"] @ Y for r in recs]
    assert max(_deg(a, b) for a, b in itertools.combinations(ups[:3], 2)) < 1e-9
    assert _deg(ups[0], ups[3]) > 0.1  # another camera, another pitch
    assert all(8.0 < _deg(u, Y) < 26.0 for u in ups)  # 17 +- 3 deg pitch, 2 deg roll
    # the same camera from another corpus seed of the same camera_seed: the same tilt
    again = synth_recording(
        0.2, np.random.default_rng(9), name=NtuName(1, 1, 50, 2, 58), options=OPTS
    )
    assert _deg(again.extra["synth_tilt"] @ Y, ups[0]) < 1e-9


def test_each_camera_is_levelled_within_two_degrees_and_better_than_naive() -> None:
    recs = _corpus(3, 4, 2)
    pairs = []
    for r in recs:
        d = two_person_demo(r)
        pairs.append((r, [d.robot_body, d.human_body]))
    keys, groups, alone = level_groups(pairs)
    assert keys[:4] == ["S001C001"] * 4 and set(keys) == {"S001C001", "S001C002", "S001C003"}
    truth = [r.extra["synth_tilt"] @ Y for r in recs]
    err = [_deg(groups[k].level.up, t) for k, t in zip(keys, truth, strict=True)]
    naive = [_deg(estimate_up(r, b).up, t) for (r, b), t in zip(pairs, truth, strict=True)]
    print(f"camera: worst {max(err):.2f} deg; naive per recording: worst {max(naive):.2f} deg")
    assert max(err) <= 2.0
    assert max(naive) > 2.0  # the corpus is hard: today's estimate misses by more
    for g in groups.values():
        assert g.n_recordings == 4 and g.level.method in ("feet", "spine") and g.why
    assert all(a is not None for a in alone)


def test_camera_group_rules(tmp_path) -> None:
    rec = synth_recording(0.3, np.random.default_rng(0), name=NtuName(3, 2, 1, 1, 58))
    assert camera_key(rec) == "S003C002"
    other = Recording.from_arrays(rec.xyz, 30.0, path=tmp_path / "lab_cam7_take3.npz")
    assert camera_key(other) == str(tmp_path / "lab_cam7_take3.npz")  # no NTU name: its own
    assert camera_key(other, r"(cam\d+)") == "cam7"
    assert camera_key(other, "all") == "all"
    assert camera_key(rec, "recording") == "S003C002P001R001A058"
    with pytest.raises(InvalidParameterError, match="valid choices: ntu, recording, all"):
        camera_key(other, "cam(")


def test_learn_reports_each_recordings_estimate_the_cameras_and_the_spread(tmp_path: Path) -> None:
    data = tmp_path / "data"
    data.mkdir()
    for r in _corpus(2, 3, 3):
        write_skeleton(data / f"{r.name}.skeleton", r)
    result = learn_corpus(
        data, config=LearnConfig(n_boot=0), rng=np.random.default_rng(0), cache_dir=False,
        progress=False,
    )  # fmt: skip
    doc = json.loads(json.dumps(radii_document(result)))
    assert set(doc["cameras"]) == {"S001C001", "S001C002"}
    cam = doc["cameras"]["S001C001"]
    assert cam["recordings"] == 3 and cam["spread_deg"] is not None
    actors = doc["tasks"]["A058"]["actors"]
    assert len(actors) == 6
    for a in actors:
        lv = a["level"]
        assert lv["tilt_deg"] == doc["cameras"][lv["camera"]]["tilt_deg"] == a["tilt_deg"]
        assert {"own_tilt_deg", "naive_tilt_deg", "spread_deg", "method"} <= set(lv)


def test_a_corpus_recorded_by_two_cameras(tmp_path) -> None:
    from irl.data.synth import write_synthetic_corpus

    files = write_synthetic_corpus(
        tmp_path, {58: 0.15}, n_demos=6, rng=np.random.default_rng(0), options=OPTS, cameras=2
    )
    names = {NtuName.parse(str(p)) for p in files}
    assert {(n.setup, n.camera) for n in names if n is not None} <= {(1, 1), (1, 2)}
