"""The scripted reach recording (irl.data.synth.reach_recording) that tests and examples use."""

from __future__ import annotations

import numpy as np
import pytest

from irl.data.synth import reach_recording, standing_pose
from irl.errors import InvalidParameterError


def test_layout_is_kinect_camera_space() -> None:
    rec = reach_recording(n_frames=40, floor_y=-0.8, depth=3.0)
    assert rec.xyz.shape == (40, 2, 25, 3) and rec.fps == 30.0
    assert np.all(rec.tracking == 2) and np.all(rec.present)
    head_y, foot_y = rec.xyz[:, :, 3, 1], rec.xyz[:, :, [15, 19], 1]
    assert np.all(head_y > -0.8 + 1.5) and foot_y.min() == pytest.approx(-0.8 + 0.02, abs=0.01)
    assert np.allclose(rec.xyz[..., 2].mean(), 3.0, atol=0.3)  # z: away from the sensor


def test_demonstrator_reaches_towards_the_partner() -> None:
    rec = reach_recording(n_frames=60, human_body=1, reach=0.5)
    r, h = rec.xyz[:, 0], rec.xyz[:, 1]
    gap = np.linalg.norm(r[:, 11] - h[:, 0], axis=-1)  # r's hand to h's pelvis
    assert gap[-1] < gap[0] - 0.25
    # r's hand ends `reach` in front of its shoulder (towards h), at shoulder height
    to_h = (h[0, 0] - r[0, 0]) * (1, 0, 1)
    to_h /= np.linalg.norm(to_h)
    assert (r[-1, 11] - r[-1, 8]) @ to_h == pytest.approx(0.5, abs=0.01)
    # bone lengths stay those of the standing pose
    np.testing.assert_allclose(
        np.linalg.norm(r[:, 9] - r[:, 8], axis=-1),
        np.linalg.norm(standing_pose()[9] - standing_pose()[8]),
    )


def test_dropouts_and_noise(rng: np.random.Generator) -> None:
    rec = reach_recording(n_frames=30, noise=0.01, rng=rng, dropouts=[(0, 11, 5, 9)])
    assert np.all(rec.tracking[5:9, 0, 11] == 0) and np.all(rec.xyz[5:9, 0, 11] == 0)
    assert not rec.valid_joint(11)[5:9, 0].any() and rec.valid_joint(11)[9:, 0].all()
    with pytest.raises(InvalidParameterError, match="rng"):
        reach_recording(noise=0.01)
