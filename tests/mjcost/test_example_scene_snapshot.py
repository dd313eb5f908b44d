"""examples/scene_snapshot.py runs headless and writes one sensible PNG per camera."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import imageio.v3 as iio

_EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "scene_snapshot.py"


def test_scene_snapshot_writes_a_png_per_camera(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("scene_snapshot", _EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "snap"
    assert (
        module.main(["--out", str(out), "--width", "200", "--height", "150", "--radius", "0.3"])
        == 0
    )
    assert sorted(p.name for p in out.glob("*.png")) == ["front.png", "side.png"]
    for name in ("front.png", "side.png"):
        image = iio.imread(out / name)
        assert image.shape == (150, 200, 3)
        assert image.std() > 10
        rgb = image.astype(int)
        green = (rgb[..., 1] > rgb[..., 0] + 30) & (rgb[..., 1] > rgb[..., 2] + 30)
        assert green.mean() > 0.005, name  # the costmap sphere is in view
