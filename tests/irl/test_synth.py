"""Synthetic two-person recordings (irl.data.synth) and the ``mjcost synth`` command."""

from __future__ import annotations

import re

import numpy as np
import pytest

import mjcost.app.cli
from irl.data.ntu import read_skeleton, write_skeleton
from irl.data.recording import NtuName
from irl.data.synth import (
    ROLE_DEMONSTRATOR,
    ROLE_PARTNER,
    synth_recording,
    write_synthetic_corpus,
)
from irl.errors import InvalidParameterError

HAND = 11
_NAME_RE = re.compile(r"S(\d{3})C(\d{3})P(\d{3})R(\d{3})A(\d{3})\.skeleton")


def _min_hand_distance(rec, r: int, h: int) -> float:
    valid = rec.valid_joint(HAND)
    both = valid[:, r] & valid[:, h]
    d = np.linalg.norm(rec.xyz[both, r, HAND] - rec.xyz[both, h, HAND], axis=-1)
    return float(d.min())


def _role_index(rec, role: int) -> int:
    return int(np.flatnonzero(rec.extra["synth_role"] == role)[0])


@pytest.mark.parametrize("radius", [0.05, 0.2, 0.5, 0.8, 1.0])
def test_min_hand_distance_is_the_radius(radius, tmp_path):
    """Written and read back, min ||r_hand - h_hand|| over the clip is radius within 1 cm."""
    gen = np.random.default_rng(int(radius * 1000))
    for k in range(4):
        rec = synth_recording(radius, gen)
        r, h = _role_index(rec, ROLE_DEMONSTRATOR), _role_index(rec, ROLE_PARTNER)
        back = read_skeleton(write_skeleton(tmp_path / f"S018C001P001R001A107_{k}.skeleton", rec))
        np.testing.assert_array_equal(back.body_ids, rec.body_ids)  # same body indices
        assert abs(_min_hand_distance(back, r, h) - radius) < 0.01


def test_demonstrator_approaches_then_hovers(rng):
    """r starts far, reaches the radius near the end of its approach and never gets closer
    (before noise the minimum is exact: noise_m=0)."""
    rec = synth_recording(0.3, rng, noise_m=0.0, p_untracked=0.0, p_dropped=0.0)
    r, h = _role_index(rec, ROLE_DEMONSTRATOR), _role_index(rec, ROLE_PARTNER)
    d = np.linalg.norm(rec.xyz[:, r, HAND] - rec.xyz[:, h, HAND], axis=-1)
    t_closest = int(rec.extra["synth_closest_frame"][0])
    assert d.min() == pytest.approx(0.3, abs=1e-9)
    assert d[t_closest] == pytest.approx(0.3, abs=1e-9)
    assert np.all(d >= 0.3 - 1e-9)
    assert d[0] > 0.3 + 0.2
    assert np.all(d[t_closest:] >= 0.3 - 1e-9) and np.all(d[t_closest:] < 0.3 + 0.07)


@pytest.mark.parametrize("seed", range(8))
def test_skeletons_are_plausible(seed):
    """Two full skeletons of human size, feet on a floor, 2-4.6 m from the camera, facing
    each other, with bone lengths that stay constant over time."""
    rec = synth_recording(0.4, np.random.default_rng(seed), p_spurious=0.0, noise_m=0.0)
    assert rec.n_bodies == 2 and rec.xyz.shape[2:] == (25, 3)
    assert 40 <= rec.n_frames <= 120
    xyz = rec.xyz
    ok = rec.present[:, :, None] & (rec.tracking > 0)
    feet = xyz[:, :, [15, 19], 1][ok[:, :, [15, 19]]]
    assert -1.05 < feet.min() and feet.max() < -0.55
    z = xyz[..., 2][ok]
    assert 1.9 < z.min() and z.max() < 4.5
    pelvis_z = xyz[:, :, 0, 2][ok[:, :, 0]]
    assert 2.2 < pelvis_z.min() and pelvis_z.max() < 4.2
    for b in range(2):
        pres = rec.present[:, b]
        height = xyz[pres, b, 3, 1] - xyz[pres, b, 15, 1]  # head above the left foot
        assert 1.25 < np.median(height) < 1.9
        for a, c in [(0, 1), (1, 20), (20, 2), (2, 3), (4, 5), (12, 13), (13, 14), (8, 9),
                     (9, 10), (10, 11), (5, 6), (6, 7)]:  # fmt: skip
            both = ok[:, b, a] & ok[:, b, c]  # untracked joints may be reported as zeros
            length = np.linalg.norm(xyz[both, b, a] - xyz[both, b, c], axis=-1)
            assert length.std() < 0.02 and 0.05 < length.mean() < 0.5, (b, a, c)
        shoulder = np.linalg.norm(xyz[pres, b, 4] - xyz[pres, b, 8], axis=-1)
        assert 0.25 < np.median(shoulder) < 0.45
    # Facing each other: each body's forward direction (from its left-to-right shoulder
    # line) points towards the other body.
    for b, o in ((0, 1), (1, 0)):
        s = rec.present[:, b] & rec.present[:, o]
        right = xyz[s, b, 8] - xyz[s, b, 4]
        fwd = np.cross(np.array([0.0, 1.0, 0.0]), right)  # right x up = -forward
        to_other = xyz[s, o, 0] - xyz[s, b, 0]
        cos = np.sum(fwd * to_other, axis=-1) / (
            np.linalg.norm(fwd, axis=-1) * np.linalg.norm(to_other, axis=-1)
        )
        assert np.median(cos) > 0.8


def test_randomisation_covers_orders_ids_and_directions():
    """Body order, bodyIDs, start distance, clip length and approach direction vary."""
    gen = np.random.default_rng(7)
    first_is_r, ids, lengths, starts, dirs = [], [], [], [], []
    for _ in range(30):
        rec = synth_recording(0.3, gen, p_spurious=0.0)
        r, h = _role_index(rec, ROLE_DEMONSTRATOR), _role_index(rec, ROLE_PARTNER)
        first_is_r.append(r == 0)
        ids.extend(rec.body_ids.tolist())
        lengths.append(rec.n_frames)
        starts.append(np.linalg.norm(rec.xyz[0, r, 0] - rec.xyz[0, h, 0]))
        t = int(rec.extra["synth_closest_frame"][0])
        off = rec.xyz[t, r, HAND] - rec.xyz[t, h, HAND]
        axis = rec.xyz[t, r, 0] - rec.xyz[t, h, 0]
        axis[1] = 0.0
        cos = off @ axis / (np.linalg.norm(off) * np.linalg.norm(axis))
        dirs.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    assert 5 < sum(first_is_r) < 25
    assert len(set(ids)) == len(ids) and min(ids) > 2**56
    assert max(lengths) - min(lengths) > 30
    assert max(starts) - min(starts) > 0.4 and min(starts) > 0.9
    assert max(dirs) - min(dirs) > 30


def test_partner_hand_moves_less_than_demonstrator(rng):
    """The partner's end effector moves, but much less than the demonstrator's."""
    for _ in range(10):
        rec = synth_recording(rng.uniform(0.05, 1.0), rng, p_spurious=0.0)
        r, h = _role_index(rec, ROLE_DEMONSTRATOR), _role_index(rec, ROLE_PARTNER)
        ok = rec.valid_joint(HAND)
        var_r = np.var(rec.xyz[ok[:, r], r, HAND], axis=0).sum()
        var_h = np.var(rec.xyz[ok[:, h], h, HAND], axis=0).sum()
        assert var_h > 1e-6 and var_r > 3 * var_h


def test_sensor_artefacts_appear(rng):
    """Inferred and untracked joints and dropped frames are generated when asked."""
    rec = synth_recording(0.4, rng, p_untracked=1.0, p_dropped=1.0)
    assert (rec.tracking == 1).any() and (rec.tracking == 0).any()
    assert (~rec.present).any()
    t = int(rec.extra["synth_closest_frame"][0])
    assert rec.present[t].all()  # never at the closest approach


def test_reproducible_from_the_generator():
    a = synth_recording(0.4, np.random.default_rng(3))
    b = synth_recording(0.4, np.random.default_rng(3))
    np.testing.assert_array_equal(a.xyz, b.xyz)
    np.testing.assert_array_equal(a.body_ids, b.body_ids)


def test_bad_parameters():
    gen = np.random.default_rng(0)
    with pytest.raises(InvalidParameterError, match="radius"):
        synth_recording(0.0, gen)
    with pytest.raises(InvalidParameterError, match="A107"):
        synth_recording(0.3, gen, action=1)
    with pytest.raises(InvalidParameterError, match="n_frames"):
        synth_recording(0.3, gen, n_frames=10)


def test_write_synthetic_corpus_names_and_content(tmp_path):
    """n_demos files per action, unique NTU names with the right A field, readable."""
    paths = write_synthetic_corpus(
        tmp_path, {107: 0.5, 58: 0.2}, n_demos=3, rng=np.random.default_rng(0)
    )
    assert len(paths) == 6 and len({p.name for p in paths}) == 6
    for p in paths:
        m = _NAME_RE.fullmatch(p.name)
        assert m is not None
        name = NtuName.parse(p.name)
        assert name.action in (107, 58)
        assert 1 <= name.camera <= 3 and name.replication in (1, 2)
        assert (18 <= name.setup <= 32) if name.action == 107 else (1 <= name.setup <= 17)
        rec = read_skeleton(p)
        assert rec.name == name and rec.n_bodies >= 2
    assert sum(p.name.endswith("A058.skeleton") for p in paths) == 3


def test_cli_synth_writes_files(tmp_path, monkeypatch, capsys):
    """``mjcost synth`` writes --demos files per --action and says what it wrote."""
    assert "synth" in mjcost.app.cli._COMMANDS
    monkeypatch.setattr(mjcost.app.cli, "_COMMANDS", ("synth",))  # other commands are not needed
    out = tmp_path / "synth"
    code = mjcost.app.cli.main(
        ["synth", str(out), "--action", "107=0.5", "--action", "A113=0.2", "--demos", "2",
         "--seed", "4"]
    )  # fmt: skip
    assert code == 0
    files = sorted(out.glob("*.skeleton"))
    assert len(files) == 4
    assert sum(f.name.endswith("A107.skeleton") for f in files) == 2
    text = capsys.readouterr().out
    assert "A107 (wield knife towards other person): 2 files" in text
    assert "A113 (cheers and drink): 2 files" in text and "wrote 4 files" in text
    # Same seed, same files.
    again = tmp_path / "again"
    mjcost.app.cli.main(["synth", str(again), "--action", "107=0.5", "--action", "A113=0.2",
                     "--demos", "2", "--seed", "4"])  # fmt: skip
    assert [f.read_bytes() for f in files] == [(again / f.name).read_bytes() for f in files]


@pytest.mark.parametrize("bad", ["107", "107=abc", "1=0.5", "107=-0.2", "knife=0.5"])
def test_cli_synth_rejects_bad_action_spec(bad, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(mjcost.app.cli, "_COMMANDS", ("synth",))
    with pytest.raises(SystemExit) as info:
        mjcost.app.cli.main(["synth", str(tmp_path), "--action", bad])
    assert info.value.code == 2
    assert "--action" in capsys.readouterr().err
