"""Video of a streamed run: the simulated arm, the true sphere and the predicted one.

Every tick of a :class:`mjcost.live.streaming.StreamResult` becomes a frame: the person at the tick
(the truth), the simulated arm, the true costmap sphere coloured green while clear and red while
penetrated (as :mod:`mjcost.check.render` does), and a translucent blue sphere: where the planner had
predicted the hand to be at this instant ``commit_s`` earlier, with its inflated radius.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from irl.io import atomic_path
from mjcost.check.render import (
    VIDEO_SUFFIXES,
    FrameRenderer,
    RenderConfig,
    RenderResult,
    annotate,
    video_writer,
)
from mjcost.errors import InvalidParameterError
from mjcost.live.streaming import StreamResult
from mjcost.plan.planner import PlanningProblem

__all__ = ["PREDICTED_RGBA", "render_stream_video"]

#: Colour of the predicted (inflated) sphere.
PREDICTED_RGBA = (0.2, 0.45, 1.0, 0.25)
_TEXT = (240, 240, 240)


def render_stream_video(
    problem: PlanningProblem,
    result: StreamResult,
    out: str | Path,
    *,
    config: RenderConfig | None = None,
    commit_s: float | None = None,
    progress: bool | None = None,
) -> RenderResult:
    """Render a streamed run at its tick rate (the video plays in real time).

    Args:
        problem: The problem the run was made on (scene, replay).
        result: The run.
        out: Video path (``.mp4``, ``.mkv`` or ``.mov``), written atomically.
        config: Camera and size (its ``fps`` is replaced by the tick rate).
        commit_s: [s] look-ahead of the recorded predictions (default: the run's).
        progress: Show a progress bar (None: only on a terminal).

    Raises:
        InvalidParameterError: Bad path; RenderBackendError: no OpenGL backend.
    """
    from tqdm import tqdm

    out = Path(out)
    if out.suffix.lower() not in VIDEO_SUFFIXES:
        raise InvalidParameterError(
            f"video file {out} must end in one of {', '.join(VIDEO_SUFFIXES)}"
        )
    cfg = RenderConfig() if config is None else config
    wall = time.perf_counter()
    t = result.times
    fps = float(result.summary["rate_hz"])
    human = problem.replay.sample(t)
    lead = float(result.summary["commit_s"] if commit_s is None else commit_s)
    shift = int(round(lead * fps))
    scene = problem.scene
    w, h = cfg.width, cfg.height
    frame = np.empty((h, w, 3), dtype=np.uint8)
    with FrameRenderer(scene, width=w, height=h, camera=cfg.camera, shadows=cfg.shadows) as fr:
        with atomic_path(out) as tmp:
            writer = video_writer(tmp, w, h, dataclasses.replace(cfg, fps=fps))
            try:
                bar = tqdm(
                    range(len(t)),
                    desc=f"render {out.name}",
                    disable=None if progress is None else not progress,
                )
                for k in bar:
                    scene.set_human_frame(human, k)
                    j = k - shift  # the prediction made commit_s ago for this instant
                    markers = []
                    if j >= 0:
                        markers.append(
                            (result.predicted_centre[j], result.predicted_radius[j], PREDICTED_RGBA)
                        )
                    c = float(result.clearance[k])
                    fr.draw(result.q_sim[k + 1], clearance=c, out=frame, markers=markers)
                    annotate(
                        frame,
                        [
                            (f"streamed   t = {t[k]:.2f} s", _TEXT),
                            (f"true sphere clearance {c * 100:+.1f} cm", _TEXT),
                            (f"blue: predicted {lead:.2f} s ahead, inflated", (120, 160, 255)),
                            (f"replan {result.replan_ms[k]:.1f} ms", _TEXT),
                        ],
                    )
                    writer.send(frame)
            finally:
                writer.close()
    return RenderResult(
        video=out,
        contact_sheet=None,
        labels=("streamed",),
        n_frames=len(t),
        fps=fps,
        width=w,
        height=h,
        frame_times=t,
        clearance={"streamed": result.clearance},
        seconds=time.perf_counter() - wall,
    )
