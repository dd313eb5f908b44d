"""Off-screen rendering of planned trajectories: an mp4 and a contact sheet a person can judge.

:func:`render_video` plays one or more trajectories of a :class:`mjcost.plan.planner.PlanningProblem`
at video rate: every frame the human is posed through the mocap bodies at that instant, each
trajectory's arm configuration is interpolated between its waypoints
(:func:`mjcost.check.playback.interpolate_joints`), the translucent costmap sphere is coloured green
while the arm is clear of it and red while any body point penetrates, ``mj_forward`` runs (camera
and light poses: ``mj_kinematics`` alone renders black) and one :class:`mujoco.Renderer` draws it.
Several trajectories (``--side-by-side``: initial and optimized) are drawn into panels of one
frame, each labelled with its name, the time and its clearance. Frames stream into ffmpeg
(bundled with ``imageio-ffmpeg``: H.264, yuv420p) while the next frame renders, and ~12 of them
go into a contact-sheet PNG with timestamps.

Shadows are off by default: at 640x480 with Mesa (EGL on a CPU) they cut the frame rate about
3.5x (measured 4.5 vs 15.8 fps); ``RenderConfig(shadows=True)`` turns them on (the scene's
shadow map is 1024 px).

The OpenGL backend is chosen before MuJoCo is imported (:mod:`mjcost.check.glbackend`); when no
context can be created, :func:`make_renderer` raises :class:`mjcost.errors.RenderBackendError`
saying what to install.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

from irl.io import atomic_path
from mjcost.check.config import RenderConfig
from mjcost.check.contact import measure_body
from mjcost.check.glbackend import RENDER_BACKEND_FIX
from mjcost.check.playback import frame_times, interpolate_joints, sphere_clearance
from mjcost.errors import InvalidParameterError, NameNotFoundError, RenderBackendError
from mjcost.plan.planner import PlanningProblem
from mjcost.sim.compiled_scene import Scene

__all__ = [
    "CLEAR_RGB",
    "PENETRATED_RGB",
    "VIDEO_SUFFIXES",
    "FrameRenderer",
    "RenderConfig",
    "RenderResult",
    "annotate",
    "contact_sheet",
    "make_renderer",
    "render_video",
    "video_writer",
    "write_png",
]

#: Costmap sphere colour while the arm is clear of it (translucent green, as the scene draws it).
CLEAR_RGB = (0.1, 0.8, 0.2)
#: Costmap sphere colour while the arm penetrates it.
PENETRATED_RGB = (0.95, 0.1, 0.1)
#: Containers the H.264 stream can be written to.
VIDEO_SUFFIXES = (".mp4", ".mkv", ".mov")

_PENETRATED_ALPHA = 0.4  # a little more opaque than the clear sphere, so the switch stands out
_TEXT_CLEAR = (90, 230, 110)  # label colours [0-255]
_TEXT_HIT = (255, 90, 80)
_TEXT_PLAIN = (240, 240, 240)


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A :class:`mujoco.Renderer` of the given size, with errors that say how to fix them.

    Raises:
        InvalidParameterError: The size exceeds the model's off-screen framebuffer.
        RenderBackendError: No OpenGL context could be created (names the packages to install).
    """
    max_w, max_h = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
    if not (0 < width <= max_w and 0 < height <= max_h):
        raise InvalidParameterError(
            f"image size {width}x{height} is outside the model's off-screen framebuffer "
            f"{max_w}x{max_h}; choose a smaller size or raise <visual><global offwidth=... "
            "offheight=.../></visual> in the scene MJCF"
        )
    try:
        return mujoco.Renderer(model, height=int(height), width=int(width))
    except Exception as exc:  # the GL backends raise ImportError, RuntimeError, FatalError
        backend = os.environ.get("MUJOCO_GL", "")
        raise RenderBackendError(
            f"cannot create an off-screen OpenGL context with MUJOCO_GL={backend!r} "
            f"({type(exc).__name__}: {exc}). {RENDER_BACKEND_FIX}"
        ) from exc


@dataclasses.dataclass(frozen=True, eq=False)
class RenderResult:
    """What :func:`render_video` wrote.

    Attributes:
        video: The video file.
        contact_sheet: The contact-sheet PNG (None if not written).
        labels: Panel names, left to right.
        n_frames: Frames in the video.
        fps: Frame rate.
        width: Frame width [px] (panels x panel width).
        height: Frame height [px].
        frame_times: (N,) [s] recording time of every frame.
        clearance: Label -> (N,) [m] arm-to-sphere clearance per frame (negative: red sphere).
        seconds: Wall time of the whole render [s].
        body_clearance: Label -> (N, 24) [m] the arm's geoms to each of the person's bone
            capsules (``mj_geomDistance``; negative: the bone is drawn red).
    """

    video: Path
    contact_sheet: Path | None
    labels: tuple[str, ...]
    n_frames: int
    fps: float
    width: int
    height: int
    frame_times: np.ndarray
    clearance: dict[str, np.ndarray]
    seconds: float
    body_clearance: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    @property
    def render_fps(self) -> float:
        """Frames produced per wall-clock second (interpolation, rendering and encoding)."""
        return self.n_frames / self.seconds if self.seconds > 0 else float("inf")

    def penetrating_frames(self, label: str) -> int:
        """Number of frames in which ``label``'s arm is inside the sphere (drawn red)."""
        return int(np.count_nonzero(self.clearance[label] < 0))


class FrameRenderer:
    """One renderer for one scene, camera and size; colours the costmap by clearance.

    The human is posed by the caller (:meth:`mjcost.sim.compiled_scene.Scene.set_human_frame`); :meth:`draw`
    sets the arm, the sphere colour, runs ``mj_forward`` and renders. Uses ``scene.data``. The
    sphere's colour is restored by :meth:`close`.

    Args:
        scene: The scene (its active costmap sphere is coloured).
        width: Image width [px].
        height: Image height [px].
        camera: Camera name.
        shadows: Render shadows.

    Raises:
        NameNotFoundError: Unknown camera (lists the scene's cameras).
        RenderBackendError: No OpenGL backend.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        width: int = RenderConfig.width,
        height: int = RenderConfig.height,
        camera: str = RenderConfig.camera,
        shadows: bool = RenderConfig.shadows,
    ) -> None:
        if camera not in scene.cameras:
            raise NameNotFoundError("camera", camera, scene.cameras, where="the scene")
        self.scene = scene
        self.camera = camera
        self.width, self.height = int(width), int(height)
        self.renderer = make_renderer(scene.model, self.width, self.height)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = bool(shadows)
        m = scene.model
        spheres = scene.active_spheres  # every body part's sphere is drawn and coloured
        self._site = np.array([sp.site_id for sp in spheres]) if spheres else None
        self._geom = np.array([sp.geom_id for sp in spheres]) if spheres else None
        if self._site is not None:
            self._saved_site = m.site_rgba[self._site].copy()
            self._saved_geom = m.geom_rgba[self._geom].copy()
            alpha = float(self._saved_site[0, 3])
            self._clear_rgba = np.r_[CLEAR_RGB, alpha]
            self._hit_rgba = np.r_[PENETRATED_RGB, max(alpha, _PENETRATED_ALPHA)]
        self._bones = scene.human_bone_geom_ids
        self._saved_bones = m.geom_rgba[self._bones].copy()

    def set_touched(self, touched: npt.ArrayLike | None) -> None:
        """Colour the person's touched bones (24,) bool red, the others as the scene draws."""
        m = self.scene.model
        m.geom_rgba[self._bones] = self._saved_bones
        if touched is not None:
            hit = np.asarray(touched, dtype=bool)
            m.geom_rgba[self._bones[hit]] = np.r_[PENETRATED_RGB, 1.0]

    def set_penetrated(self, penetrated: bool) -> None:
        """Colour the active spheres red (penetrated) or green (clear)."""
        if self._site is None:
            return
        rgba = self._hit_rgba if penetrated else self._clear_rgba
        m = self.scene.model
        m.site_rgba[self._site] = rgba
        m.geom_rgba[self._geom] = rgba

    def draw(
        self,
        q: npt.ArrayLike,
        *,
        clearance: float | None = None,
        out: np.ndarray | None = None,
        markers: Sequence[tuple[npt.ArrayLike, float, Sequence[float]]] = (),
        touched: npt.ArrayLike | None = None,
    ) -> np.ndarray:
        """Render the arm at ``q`` with the human as currently posed.

        Args:
            q: (n,) [rad] arm configuration.
            clearance: [m] the arm's clearance to the sphere (negative: drawn red); None keeps
                the current colour.
            out: Optional (height, width, 3) uint8 C-contiguous buffer to render into.
            markers: Extra spheres drawn (not simulated): ``(centre (3,) [m], radius [m],
                rgba)`` each, e.g. a predicted costmap.
            touched: (24,) bool, the person's bones the arm is in (drawn red).

        Returns:
            (height, width, 3) uint8 RGB image (``out`` if given).
        """
        self.scene.set_arm_q(q, ctrl=False)
        if clearance is not None:
            self.set_penetrated(bool(clearance < 0))
        self.set_touched(touched)
        mujoco.mj_forward(self.scene.model, self.scene.data)  # cameras and lights need it
        self.renderer.update_scene(self.scene.data, camera=self.camera)
        scn = self.renderer.scene
        for centre, radius, rgba in markers:
            if scn.ngeom >= scn.maxgeom:
                break
            mujoco.mjv_initGeom(
                scn.geoms[scn.ngeom],
                int(mujoco.mjtGeom.mjGEOM_SPHERE),
                np.array([radius, 0.0, 0.0]),
                np.asarray(centre, dtype=float),
                np.eye(3).ravel(),
                np.asarray(rgba, dtype=np.float32),
            )
            scn.ngeom += 1
        return self.renderer.render(out=out)

    def close(self) -> None:
        """Restore the sphere's colour and release the OpenGL context."""
        if self._site is not None:
            self.scene.model.site_rgba[self._site] = self._saved_site
            self.scene.model.geom_rgba[self._geom] = self._saved_geom
        self.scene.model.geom_rgba[self._bones] = self._saved_bones
        self.renderer.close()

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _font(px: int):
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=px)
    except TypeError:  # Pillow < 10.1: fixed-size bitmap font
        return ImageFont.load_default()


def annotate(
    image: np.ndarray,
    lines: Sequence[tuple[str, tuple[int, int, int]]],
    *,
    font_px: int | None = None,
    corner: str = "top-left",
) -> None:
    """Draw coloured text lines on a dark translucent box into ``image`` (in place).

    Args:
        image: (H, W, 3) uint8 image (a view into a larger frame is fine).
        lines: (text, (r, g, b)) per line.
        font_px: Font size [px] (default H / 22, at least 10).
        corner: ``"top-left"`` or ``"bottom-left"``.
    """
    from PIL import Image, ImageDraw

    h, w = image.shape[:2]
    px = max(10, round(h / 22)) if font_px is None else int(font_px)
    font = _font(px)
    pad, gap = max(3, px // 4), max(2, px // 5)
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    widths = [probe.textbbox((0, 0), text, font=font)[2] for text, _ in lines]
    box_w = min(w, max(widths, default=0) + 2 * pad)
    box_h = min(h, len(lines) * (px + gap) + 2 * pad - gap)
    y0 = 0 if corner == "top-left" else h - box_h
    region = np.ascontiguousarray(image[y0 : y0 + box_h, :box_w])
    # darken the box (readable on the bright floor and sky), then write the text
    region[:] = (region.astype(np.uint16) * 2 // 5).astype(np.uint8)
    pil = Image.fromarray(region)
    draw = ImageDraw.Draw(pil)
    for i, (text, colour) in enumerate(lines):
        draw.text((pad, pad + i * (px + gap)), text, fill=tuple(colour), font=font)
    image[y0 : y0 + box_h, :box_w] = np.asarray(pil)


def _clearance_line(value: float, body: float | None = None) -> tuple[str, tuple[int, int, int]]:
    """The label's clearance line: to the costmap and, when measured, to the person's body."""
    text = f"INSIDE costmap {value * 100:+.1f} cm" if value < 0 else f"clear {value * 100:+.1f} cm"
    hit = value < 0
    if body is not None:
        text += f"   person {'INSIDE ' if body < 0 else ''}{body * 100:+.1f} cm"
        hit = hit or body < 0
    return text, _TEXT_HIT if hit else _TEXT_CLEAR


def contact_sheet(
    frames: Sequence[np.ndarray],
    captions: Sequence[Sequence[tuple[str, tuple[int, int, int]]]],
    *,
    columns: int = 4,
    max_width: int = 2400,
    title: str | None = None,
    font_px: int = 16,
) -> np.ndarray:
    """A grid of frames with a caption under each (and an optional title line).

    Args:
        frames: Equal-sized (H, W, 3) uint8 images.
        captions: Per frame, (text, colour) lines drawn under it.
        columns: Tiles per row.
        max_width: Tiles are scaled down so the sheet is at most this wide [px].
        title: Text above the grid.
        font_px: Caption font size [px].

    Returns:
        (H_sheet, W_sheet, 3) uint8 image.
    """
    from PIL import Image, ImageDraw

    if not frames:
        raise InvalidParameterError("a contact sheet needs at least one frame")
    if len(captions) != len(frames):
        raise InvalidParameterError(
            f"{len(frames)} frames but {len(captions)} captions; give one caption per frame"
        )
    h, w = frames[0].shape[:2]
    cols = max(1, min(columns, len(frames)))
    rows = -(-len(frames) // cols)
    gap = 6
    scale = min(1.0, (max_width - (cols + 1) * gap) / (cols * w))
    tw, th = max(1, int(w * scale)), max(1, int(h * scale))
    n_lines = max(len(c) for c in captions)
    cap_h = n_lines * (font_px + 4) + 6
    title_h = font_px + 16 if title else 0
    sheet = Image.new(
        "RGB",
        (cols * tw + (cols + 1) * gap, title_h + rows * (th + cap_h + gap) + gap),
        (28, 28, 32),
    )
    draw = ImageDraw.Draw(sheet)
    font = _font(font_px)
    if title:
        draw.text((gap, 8), title, fill=_TEXT_PLAIN, font=_font(font_px + 2))
    for i, (frame, caption) in enumerate(zip(frames, captions, strict=True)):
        r, c = divmod(i, cols)
        x = gap + c * (tw + gap)
        y = title_h + gap + r * (th + cap_h + gap)
        tile = Image.fromarray(np.ascontiguousarray(frame))
        if (tw, th) != (w, h):
            tile = tile.resize((tw, th), Image.Resampling.LANCZOS)
        sheet.paste(tile, (x, y))
        for j, (text, colour) in enumerate(caption):
            draw.text((x + 2, y + th + 4 + j * (font_px + 4)), text, fill=tuple(colour), font=font)
    return np.asarray(sheet)


def write_png(path: str | Path, image: np.ndarray) -> Path:
    """Write an RGB image as PNG, atomically (zlib level 3: 2-3x faster than 9, ~10% larger)."""
    import imageio.v3 as iio

    path = Path(path)
    with atomic_path(path, suffix=".png") as tmp:
        iio.imwrite(tmp, image, extension=".png", compress_level=3)
    return path


def _check_trajectories(
    problem: PlanningProblem, trajectories: Mapping[str, npt.ArrayLike]
) -> dict[str, np.ndarray]:
    if not trajectories:
        raise InvalidParameterError("no trajectory to render")
    out = {}
    shape = (problem.n, problem.scene.n_arm)
    for label, Q in trajectories.items():
        arr = np.asarray(Q, dtype=float)
        if arr.shape != shape or not np.all(np.isfinite(arr)):
            raise InvalidParameterError(
                f"trajectory {label!r} must be a finite {shape} array (one row per waypoint of "
                f"the problem's grid), got {arr.shape}"
            )
        out[str(label)] = arr
    return out


def video_writer(path: str | Path, width: int, height: int, config: RenderConfig):
    """A started imageio-ffmpeg H.264 writer: ``send`` (height, width, 3) uint8 frames, then
    ``close``."""
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(
        str(path),
        (width, height),
        fps=config.fps,
        codec="libx264",
        pix_fmt_in="rgb24",
        pix_fmt_out="yuv420p",
        quality=config.quality,
        macro_block_size=2,  # sizes are even: never rescale
        ffmpeg_log_level="error",
        output_params=["-preset", config.preset],
    )
    writer.send(None)  # start ffmpeg
    return writer


def render_video(
    problem: PlanningProblem,
    trajectories: Mapping[str, npt.ArrayLike],
    out: str | Path,
    *,
    config: RenderConfig | None = None,
    contact_sheet_path: str | Path | None = None,
    title: str | None = None,
    progress: bool | None = None,
) -> RenderResult:
    """Render trajectories side by side (one panel each, left to right) into a video.

    Args:
        problem: The planning problem (scene, replay, grid, body points for the clearance).
        trajectories: Label -> (n, d) [rad] waypoints on ``problem.times``; one entry renders a
            single view, ``{"initial": Q0, "optimized": Q}`` a side-by-side comparison.
        out: Video path (``.mp4``, ``.mkv`` or ``.mov``); written atomically.
        config: Camera, size, fps, ... (default :class:`RenderConfig`).
        contact_sheet_path: Contact-sheet PNG (default: ``<out stem>_contact_sheet.png`` beside
            the video; ignored when ``config.contact_sheet_frames`` is 0).
        title: Contact-sheet title (default: the panels, radius and camera).
        progress: Show a tqdm progress bar (None: only on a terminal).

    Returns:
        A :class:`RenderResult`.

    Raises:
        InvalidParameterError: Bad trajectories, path or configuration.
        NameNotFoundError: Unknown camera.
        RenderBackendError: No OpenGL backend (says what to install).
    """
    from tqdm import tqdm

    cfg = RenderConfig() if config is None else config
    out = Path(out)
    if out.suffix.lower() not in VIDEO_SUFFIXES:
        raise InvalidParameterError(
            f"video file {out} must end in one of {', '.join(VIDEO_SUFFIXES)}"
        )
    trajs = _check_trajectories(problem, trajectories)
    labels = tuple(trajs)
    scene = problem.scene
    wall = time.perf_counter()

    t = frame_times(problem.times, cfg.fps)  # (N,)
    n_frames = len(t)
    human = problem.replay.sample(t)
    q_frames = {
        k: interpolate_joints(problem.times, Q, t, cfg.interpolation) for k, Q in trajs.items()
    }
    centers = problem.sphere_centers(human)  # (N, S, 3)
    clearance = {k: sphere_clearance(problem, q, centers) for k, q in q_frames.items()}
    body = {  # the arm's geoms against every bone, as MuJoCo measures them
        k: measure_body(scene, problem.distance, q, human.joints).clearance
        for k, q in q_frames.items()
    }

    pw, ph = cfg.width, cfg.height
    width = pw * len(labels)
    frame = np.empty((ph, width, 3), dtype=np.uint8)
    panel = np.empty((ph, pw, 3), dtype=np.uint8)
    n_sheet = min(cfg.contact_sheet_frames, n_frames)
    sheet_at = set(np.unique(np.linspace(0, n_frames - 1, n_sheet).round().astype(int)).tolist())
    sheet_frames: list[np.ndarray] = []
    sheet_captions: list[list[tuple[str, tuple[int, int, int]]]] = []

    def _line(k: str, i: int) -> tuple[str, tuple[int, int, int]]:
        return _clearance_line(float(clearance[k][i]), float(body[k][i].min()))

    with FrameRenderer(scene, width=pw, height=ph, camera=cfg.camera, shadows=cfg.shadows) as fr:
        with atomic_path(out) as tmp:
            writer = video_writer(tmp, width, ph, cfg)
            try:
                bar = tqdm(
                    range(n_frames),
                    desc=f"render {out.name}",
                    unit="frame",
                    disable=None if progress is None else not progress,
                )
                for i in bar:
                    scene.set_human_frame(human, i)
                    for j, label in enumerate(labels):
                        c = float(clearance[label][i])
                        b = body[label][i]
                        fr.draw(q_frames[label][i], clearance=c, out=panel, touched=b < 0)
                        view = frame[:, j * pw : (j + 1) * pw]
                        view[:] = panel
                        if j:
                            view[:, :2] = 20  # a dark divider between the panels
                        if cfg.labels:
                            annotate(
                                view,
                                [
                                    (f"{label}   t = {t[i]:.2f} s", _TEXT_PLAIN),
                                    _clearance_line(c, float(b.min())),
                                ],
                            )
                    writer.send(frame)
                    if i in sheet_at:
                        sheet_frames.append(frame.copy())
                        sheet_captions.append(
                            [(f"t = {t[i]:.2f} s", _TEXT_PLAIN)]
                            + [
                                (
                                    f"{k}: {_line(k, i)[0]}",
                                    _line(k, i)[1],
                                )
                                for k in labels
                            ]
                        )
            finally:
                writer.close()

    sheet_path = None
    if n_sheet > 0:
        sheet_path = (
            out.with_name(f"{out.stem}_contact_sheet.png")
            if contact_sheet_path is None
            else Path(contact_sheet_path)
        )
        if title is None:
            panels = (
                " | ".join(
                    f"{side}: {k}" for side, k in zip(("left", "right"), labels, strict=False)
                )
                if len(labels) == 2
                else ", ".join(labels)
            )
            title = (
                f"{panels}   costmap sphere r = {problem.radius:.2f} m (green: clear, red: arm "
                f"inside)   camera {cfg.camera}"
            )
        sheet = contact_sheet(
            sheet_frames, sheet_captions, columns=4 if len(labels) == 1 else 3, title=title
        )
        write_png(sheet_path, sheet)
    return RenderResult(
        video=out,
        contact_sheet=sheet_path,
        labels=labels,
        n_frames=n_frames,
        fps=float(cfg.fps),
        width=width,
        height=ph,
        frame_times=t,
        clearance=clearance,
        seconds=time.perf_counter() - wall,
        body_clearance=body,
    )
