"""Off-screen rendering: video files, the sphere's colour switch, contact sheets, GL errors."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import imageio_ffmpeg
import mujoco
import numpy as np
import pytest

from irl.data.synth import reach_recording
from mjcost.check.glbackend import (
    check_gl_backend,
    choose_render_backend,
    probe_gl_backend,
)
from mjcost.check.playback import sphere_clearance
from mjcost.check.render import (
    FrameRenderer,
    RenderConfig,
    contact_sheet,
    render_video,
)
from mjcost.errors import InvalidParameterError, NameNotFoundError, RenderBackendError
from mjcost.plan.planner import PlanningProblem
from mjcost.sim.replay import HumanReplay, Placement
from mjcost.sim.scene import build_scene

_RADIUS = 0.6  # [m] the initial (retargeted) trajectory enters it, the optimized one does not


@pytest.fixture(scope="module")
def planned() -> tuple[PlanningProblem, dict[str, np.ndarray]]:
    rec = reach_recording(n_frames=45)
    placement = Placement.default(rec, 0, 1, base_height_offset=-0.333)
    replay = HumanReplay(rec, 0, 1, placement)
    scene = build_scene(_RADIUS, placement=placement)
    problem = PlanningProblem(scene, replay, replay.time_grid(12))
    plan = problem.plan()
    return problem, {"initial": plan.initial, "optimized": plan.optimized}


def _decode(path: Path) -> tuple[dict, list[np.ndarray]]:
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen]


def _red_minus_green(image: np.ndarray) -> np.ndarray:
    rgb = image.astype(float)
    return rgb[..., 0] - rgb[..., 1]


def test_video_decodes_with_the_expected_frames_size_and_fps(planned, tmp_path: Path) -> None:
    problem, trajs = planned
    config = RenderConfig(width=160, height=120, fps=12, contact_sheet_frames=0)
    res = render_video(
        problem, {"optimized": trajs["optimized"]}, tmp_path / "v.mp4", config=config
    )
    duration = problem.times[-1] - problem.times[0]
    assert res.n_frames == round(duration * 12) == len(res.frame_times)
    assert res.contact_sheet is None and not list(tmp_path.glob("*.png"))
    meta, frames = _decode(res.video)
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert meta["fps"] == pytest.approx(12)
    assert meta["size"] == (160, 120) == (res.width, res.height)
    assert len(frames) == res.n_frames
    for f in frames[:: max(1, len(frames) // 4)]:
        assert f.mean() > 40 and f.std() > 15  # not black, not blank
    # the arm and the person move: consecutive frames differ
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]  # no temporary left over


def test_side_by_side_video_and_contact_sheet(planned, tmp_path: Path) -> None:
    problem, trajs = planned
    config = RenderConfig(width=160, height=120, fps=8, contact_sheet_frames=6)
    res = render_video(problem, trajs, tmp_path / "both.mp4", config=config)
    assert res.labels == ("initial", "optimized")
    assert (res.width, res.height) == (320, 120)
    meta, frames = _decode(res.video)
    assert meta["size"] == (320, 120) and len(frames) == res.n_frames
    # where the initial arm is inside the sphere and the optimized one clear, the left panel
    # is redder than the right one
    k = int(np.argmin(res.clearance["initial"] - res.clearance["optimized"]))
    assert res.clearance["initial"][k] < 0 <= res.clearance["optimized"][k]
    left, right = frames[k][:, :160], frames[k][:, 160:]
    assert _red_minus_green(left).mean() > _red_minus_green(right).mean() + 3
    assert res.penetrating_frames("optimized") == 0 < res.penetrating_frames("initial")
    sheet = iio.imread(res.contact_sheet)
    assert res.contact_sheet == tmp_path / "both_contact_sheet.png"
    assert sheet.shape[1] >= 3 * 320 and sheet.shape[0] >= 2 * 120  # 3 columns, 2 rows
    assert sheet.std() > 15


def test_the_sphere_turns_red_when_the_arm_penetrates_it(planned) -> None:
    problem, _ = planned
    scene = problem.scene
    human = problem.replay.sample(problem.times[:1])
    centre = human.hand[0]
    q_clear = scene.home_q
    q_inside = problem.ik.solve(centre, q_clear, tol=1e-3, max_iter=200).q
    clear = sphere_clearance(problem, np.stack([q_clear, q_inside]), np.stack([centre, centre]))
    assert clear[0] > 0 > clear[1]
    site = scene.costmap_site_ids[scene.active]
    rgba_before = scene.model.site_rgba[site].copy()
    w, h = 200, 150
    with FrameRenderer(scene, width=w, height=h, camera="side") as fr:
        scene.set_human_frame(human, 0)
        images = [
            fr.draw(q, clearance=c).copy() for q, c in zip((q_clear, q_inside), clear, strict=True)
        ]
        # project the sphere centre and radius into the image with the camera's pose
        cam = scene.model.camera("side").id
        rot = scene.data.cam_xmat[cam].reshape(3, 3)
        local = rot.T @ (centre - scene.data.cam_xpos[cam])  # camera looks along -z
        f = 0.5 * h / np.tan(np.deg2rad(scene.model.cam_fovy[cam]) / 2)
        u, v = w / 2 + f * local[0] / -local[2], h / 2 - f * local[1] / -local[2]
        r_px = f * problem.radius / -local[2]
    np.testing.assert_array_equal(scene.model.site_rgba[site], rgba_before)  # restored
    yy, xx = np.mgrid[0:h, 0:w]
    ring = (np.hypot(xx - u, yy - v) < 0.9 * r_px) & (np.hypot(xx - u, yy - v) > 0.5 * r_px)
    assert ring.sum() > 200  # the sphere is in view
    rg_clear = _red_minus_green(images[0])[ring].mean()
    rg_inside = _red_minus_green(images[1])[ring].mean()
    assert rg_clear < -10  # green
    assert rg_inside > 10  # red
    # outside the sphere (the sky in the top corners) nothing changes colour
    corner = (yy < 10) & ((xx < 10) | (xx > w - 10))
    assert (
        abs(_red_minus_green(images[0])[corner].mean() - _red_minus_green(images[1])[corner].mean())
        < 2
    )


def test_contact_sheet_places_tiles_in_a_grid() -> None:
    frames = [np.full((30, 40, 3), 10 * i, dtype=np.uint8) for i in range(1, 8)]
    captions = [[(f"t = {i}", (255, 255, 255))] for i in range(7)]
    sheet = contact_sheet(frames, captions, columns=3, font_px=10)
    gap, cap_h = 6, 10 + 4 + 6
    assert sheet.shape == (3 * (30 + cap_h + gap) + gap, 3 * 40 + 4 * gap, 3)
    for i, frame in enumerate(frames):
        r, c = divmod(i, 3)
        x, y = gap + c * (40 + gap), gap + r * (30 + cap_h + gap)
        np.testing.assert_array_equal(sheet[y : y + 30, x : x + 40], frame)
    with pytest.raises(InvalidParameterError, match="one caption per frame"):
        contact_sheet(frames, captions[:2])


def test_render_rejects_bad_settings(planned, tmp_path: Path) -> None:
    problem, trajs = planned
    with pytest.raises(InvalidParameterError, match="even integer"):
        RenderConfig(width=161)
    with pytest.raises(InvalidParameterError, match=r"must end in one of \.mp4"):
        render_video(problem, trajs, tmp_path / "v.gif")
    with pytest.raises(InvalidParameterError, match=r"\(12, 7\) array"):
        render_video(problem, {"x": np.zeros((3, 7))}, tmp_path / "v.mp4")
    with pytest.raises(NameNotFoundError, match="Available camera names: front, side, top"):
        FrameRenderer(problem.scene, camera="ceiling")
    with pytest.raises(InvalidParameterError, match="framebuffer"):
        FrameRenderer(problem.scene, width=4000, height=200)


def test_a_failing_gl_backend_raises_a_clear_error(planned, monkeypatch) -> None:
    problem, _ = planned

    def no_gl(*args, **kwargs):
        raise ImportError("Cannot initialize a EGL device display")

    monkeypatch.setattr(mujoco, "Renderer", no_gl)
    with pytest.raises(RenderBackendError) as info:
        FrameRenderer(problem.scene, width=64, height=48)
    message = str(info.value)
    assert "Cannot initialize a EGL device display" in message
    assert "sudo apt-get install libegl1 libgl1-mesa-dri" in message
    assert "MUJOCO_GL=osmesa" in message and "libosmesa6" in message


def test_an_invalid_backend_is_reported_by_the_cli(tmp_path: Path) -> None:
    env = dict(os.environ, MUJOCO_GL="invalid-backend")
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "mjcost",
            "render",
            "--plan-dir",
            str(tmp_path),
            "--out",
            str(tmp_path / "v.mp4"),
        ],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 2, out.stderr
    assert (
        "mjcost render: error: MUJOCO_GL='invalid-backend' is not an OpenGL backend" in out.stderr
    )
    assert "valid choices: egl, osmesa" in out.stderr
    assert "apt-get install libegl1" in out.stderr
    assert "Traceback" not in out.stderr


def test_backend_choice_falls_back_to_osmesa_and_fails_clearly() -> None:
    tried = []

    def egl_broken(backend: str) -> tuple[bool, str]:
        tried.append(backend)
        return backend == "osmesa", f"{backend} unavailable"

    assert choose_render_backend(egl_broken) == "osmesa"
    assert tried == ["egl", "osmesa"]
    with pytest.raises(RenderBackendError) as info:
        choose_render_backend(lambda b: (False, f"no {b} here"))
    message = str(info.value)
    assert "MUJOCO_GL=egl: no egl here" in message and "MUJOCO_GL=osmesa: no osmesa here" in message
    assert "libegl1" in message
    assert check_gl_backend(" EGL ") == "egl"
    with pytest.raises(RenderBackendError, match="valid choices"):
        check_gl_backend("vulkan")


def test_the_probe_renders_with_the_configured_backend() -> None:
    works, reason = probe_gl_backend(os.environ["MUJOCO_GL"])
    assert works, reason
    works, reason = probe_gl_backend("no-such-backend")
    assert not works and "MUJOCO_GL" in reason
