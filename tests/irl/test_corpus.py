"""Corpus -> per-task radii: recovery on synthetic data, corrupt files skipped, strict mode."""

from __future__ import annotations

import json

import numpy as np
import pytest

from irl.costmap.corpus import learn_corpus, radii_document, task_key
from irl.costmap.learn import LearnConfig
from irl.data.synth import write_synthetic_corpus
from irl.errors import InvalidParameterError, SkeletonFormatError

_TRUTH = {107: 0.5, 113: 0.2, 58: 0.35}
_CFG = LearnConfig(n_boot=4)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    out = tmp_path_factory.mktemp("corpus")
    write_synthetic_corpus(out, _TRUTH, n_demos=24, rng=np.random.default_rng(7))
    return out


@pytest.fixture(scope="module")
def learned(corpus):
    return learn_corpus(
        corpus, config=_CFG, rng=np.random.default_rng(0), cache_dir=False, progress=False
    )


def test_radii_are_recovered_within_one_cell(learned) -> None:
    assert set(learned.tasks) == {task_key(a) for a in _TRUTH}
    for action, radius in _TRUTH.items():
        t = learned.tasks[task_key(action)]
        assert abs(t.radius_m - radius) <= _CFG.z + 1e-9, (action, t.radius_m)
        assert t.n_demos == 24


def test_radii_document_layout(learned) -> None:
    doc = radii_document(learned)
    assert doc["version"] == 1 and doc["skipped"] == []
    a107 = doc["tasks"]["A107"]
    assert a107["name"] == "wield knife towards other person"
    for key in ("radius_m", "ci95_m", "n_demos", "z_m", "threshold", "iterations"):
        assert key in a107
    json.dumps(doc)  # JSON-ready


def test_corrupt_files_are_skipped_and_the_radii_stay(corpus, learned, tmp_path) -> None:
    data = tmp_path / "mixed"
    data.mkdir()
    for f in corpus.iterdir():
        (data / f.name).write_bytes(f.read_bytes())
    good = sorted(data.glob("*A107.skeleton"))[0]
    text = good.read_text()
    (data / "S099C001P001R001A107.skeleton").write_text(text[: len(text) // 2])  # truncated
    (data / "S099C001P001R002A113.skeleton").write_text("25\nnot a number\n")
    (data / "S099C001P001R001A058.skeleton").write_bytes(b"")
    res = learn_corpus(
        data, config=_CFG, rng=np.random.default_rng(0), cache_dir=False, progress=False
    )
    for key, t in learned.tasks.items():
        assert res.tasks[key].radius_m == pytest.approx(t.radius_m)
    skipped = {s.file.name for s in res.skipped}
    assert skipped == {
        "S099C001P001R001A107.skeleton",
        "S099C001P001R002A113.skeleton",
        "S099C001P001R001A058.skeleton",
    }
    for s in res.skipped:
        assert str(s.file) in s.reason  # the reason names the file and the line
    with pytest.raises(SkeletonFormatError):
        learn_corpus(
            data,
            config=_CFG,
            rng=np.random.default_rng(0),
            strict=True,
            cache_dir=False,
            progress=False,
        )


def test_action_selection_and_missing_actions(corpus) -> None:
    res = learn_corpus(
        corpus,
        actions=[113],
        config=LearnConfig(n_boot=0),
        rng=np.random.default_rng(0),
        cache_dir=False,
        progress=False,
    )
    assert list(res.tasks) == ["A113"]
    with pytest.raises(InvalidParameterError, match="no usable recording of A050"):
        learn_corpus(
            corpus,
            actions=[50],
            config=_CFG,
            rng=np.random.default_rng(0),
            cache_dir=False,
            progress=False,
        )
