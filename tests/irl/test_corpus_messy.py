"""Bad input at the corpus level: an all-rejected task is listed under skipped with reasons,
a task without a supported boundary says so, the other tasks are kept; a messy corpus."""

from __future__ import annotations

import numpy as np
import pytest

from irl.costmap.corpus import learn_corpus, radii_document
from irl.costmap.learn import LearnConfig
from irl.costmap.radius import extract_radius_robust
from irl.data.ntu import write_skeleton
from irl.data.recording import Recording
from irl.data.synth import SynthOptions, synth_recording, write_synthetic_corpus
from irl.errors import InvalidParameterError, NoBoundaryError
from irl.model.grid import FeatureGrid


def test_all_rejected_task_is_skipped_with_reasons_and_others_are_kept(tmp_path):
    write_synthetic_corpus(tmp_path, {113: 0.2}, n_demos=10, rng=np.random.default_rng(1))
    rng = np.random.default_rng(2)
    for k in range(3):  # A058 recordings with one person only
        rec = synth_recording(0.3, rng, action=58, p_spurious=0.0)
        one = Recording(
            xyz=rec.xyz[:, :1], tracking=rec.tracking[:, :1], present=rec.present[:, :1],
            body_ids=rec.body_ids[:1],
        )  # fmt: skip
        write_skeleton(tmp_path / f"S001C001P00{k}R001A058.skeleton", one)
    res = learn_corpus(
        tmp_path, config=LearnConfig(n_boot=0), rng=rng, cache_dir=False, progress=False
    )
    assert set(res.tasks) == {"A113"}  # nothing learned is lost
    doc = radii_document(res)
    task_entries = [s for s in doc["skipped"] if s["file"] == "A058"]
    assert len(task_entries) == 1
    assert "all 3 recordings were rejected" in task_entries[0]["reason"]
    assert "expected two people" in task_entries[0]["reason"]
    assert doc["tasks"]["A113"]["actors"][0]["why"].startswith("together in")


def test_no_supported_boundary_is_an_error_not_a_number():
    grid = FeatureGrid((0.0, 0.0), (0.05, 0.05), (4, 12))
    R = np.zeros(grid.shape)
    R[:, 3:] = 1.0  # one step at column 3 ...
    with pytest.raises(NoBoundaryError, match="no supported boundary"):
        extract_radius_robust(R, grid, closest_bins=[8, 9, 8, 8, 2, 9])  # ... by 1 of 6
    est = extract_radius_robust(R, grid, closest_bins=[3, 9, 8, 2])
    assert est.radius_m == pytest.approx(0.15) and est.n_below == 1 and est.support == 0.5


def test_messy_corpus_is_learned_within_a_cell(tmp_path):
    write_synthetic_corpus(
        tmp_path, {58: 0.27}, n_demos=20, rng=np.random.default_rng(3),
        options=SynthOptions.messy(),
    )  # fmt: skip
    res = learn_corpus(
        tmp_path, config=LearnConfig(n_boot=0), rng=np.random.default_rng(0), cache_dir=False,
        progress=False,
    )  # fmt: skip
    t = res.tasks["A058"]
    assert abs(t.radius_m - 0.27) <= 0.05 and t.fit.status.converged


def test_radius_is_placed_inside_the_boundary_cell_by_the_inliers():
    grid = FeatureGrid((0.0, 0.0), (0.05, 0.05), (4, 12))
    R = np.zeros(grid.shape)
    R[:, 6:] = 1.0  # the reward steps at cell 6: [0.275, 0.325) m
    bins = [6] * 9 + [7, 2]  # one outlier far below, one inlier a cell up
    dist = [0.281, 0.290, 0.300, 0.301, 0.302, 0.303, 0.304, 0.310, 0.320, 0.36, 0.11]
    est = extract_radius_robust(R, grid, closest_bins=bins, closest_m=dist)
    assert est.centre_m == pytest.approx(0.30) and est.boundary_m == pytest.approx(0.275)
    inliers = np.array(dist[:10])  # the outlier (bin 2) does not pull it down
    assert est.radius_m == pytest.approx(np.quantile(inliers, 0.1)) and est.n_below == 1
    high = extract_radius_robust(R, grid, closest_bins=[6] * 4, closest_m=[0.33] * 4)
    assert high.radius_m == pytest.approx(0.325)  # clamped: never leaves the boundary cell
    assert extract_radius_robust(R, grid, closest_bins=bins).radius_m == pytest.approx(0.30)
    with pytest.raises(InvalidParameterError, match="closest_m"):
        extract_radius_robust(R, grid, closest_bins=bins, closest_m=dist[:3])
    everyone_closer = extract_radius_robust(R, grid, closest_bins=[3, 4], closest_m=[0.15, 0.2])
    assert everyone_closer.radius_m == pytest.approx(0.30) and everyone_closer.n_below == 2
