"""``mjcost render``: an mp4 of planned trajectories around the replayed person, plus a contact
sheet."""

from __future__ import annotations

import argparse
from pathlib import Path

from mjcost.app.commands._inputs import add_input_arguments
from mjcost.check.config import CAMERAS, INTERPOLATIONS, RenderConfig

__all__ = ["parse_size", "register", "run"]


def parse_size(text: str) -> tuple[int, int]:
    """``"640x480"`` -> (640, 480).

    Raises:
        argparse.ArgumentTypeError: Not ``WIDTHxHEIGHT`` with positive even integers.
    """
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"size must be WIDTHxHEIGHT, e.g. 640x480, got {text!r}"
        ) from None
    if w < 16 or h < 16 or w % 2 or h % 2:
        raise argparse.ArgumentTypeError(
            f"size {text!r}: width and height must be even and >= 16 (H.264 yuv420p)"
        )
    from irl.ranges import violation

    problem = violation("pixels", max(w, h))
    if problem is not None:
        raise argparse.ArgumentTypeError(f"size {text!r}: {problem}")
    return w, h


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``render`` subcommand."""
    p = sub.add_parser(
        "render",
        help="render a video of the arm moving around the replayed person with the costmap",
        description=(
            "Render a planned trajectory off-screen (MUJOCO_GL=egl by default, osmesa as a "
            "fallback) into an H.264 video: the arm, the replayed person and the translucent "
            "costmap sphere on the person's hand, green while the arm is clear of it and red "
            "while the arm is inside. --side-by-side shows the initial and the optimized "
            "trajectory in one frame. A contact sheet (a grid of frames with timestamps) is "
            "written next to the video."
        ),
    )
    add_input_arguments(p)
    p.add_argument("--out", type=Path, default=Path("video.mp4"), help="video file (.mp4)")
    d = RenderConfig()
    p.add_argument("--camera", default=d.camera, choices=CAMERAS)
    p.add_argument(
        "--size",
        type=parse_size,
        default=(d.width, d.height),
        metavar="WxH",
        help=f"size of one view [px] (default {d.width}x{d.height})",
    )
    p.add_argument(
        "--fps", type=float, default=d.fps, help=f"frames per second (default {d.fps:g})"
    )
    p.add_argument(
        "--side-by-side",
        action="store_true",
        help="initial (left) and optimized (right) in one frame",
    )
    p.add_argument("--shadows", action="store_true", help="render shadows (about 3x slower)")
    p.add_argument("--no-labels", action="store_true", help="no text on the frames")
    p.add_argument(
        "--sheet-frames",
        type=int,
        default=d.contact_sheet_frames,
        help=f"frames in the contact sheet (0: none; default {d.contact_sheet_frames})",
    )
    p.add_argument("--interpolation", choices=INTERPOLATIONS, default=d.interpolation)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Render the video and the contact sheet."""
    from mjcost.check.glbackend import ensure_render_backend

    backend = ensure_render_backend()  # before MuJoCo is imported: EGL, else OSMesa

    from mjcost.app.commands._inputs import load_inputs
    from mjcost.check.render import render_video
    from mjcost.errors import InvalidParameterError

    config = RenderConfig(
        camera=args.camera,
        width=args.size[0],
        height=args.size[1],
        fps=args.fps,
        shadows=args.shadows,
        interpolation=args.interpolation,
        labels=not args.no_labels,
        contact_sheet_frames=args.sheet_frames,
    )
    inputs = load_inputs(args)
    if args.side_by_side:
        if "initial" not in inputs.trajectories:
            raise InvalidParameterError(
                f"--side-by-side needs the initial trajectory: {inputs.source} has no q_init"
            )
        trajectories = inputs.trajectories
    else:
        trajectories = {inputs.main: inputs.trajectories[inputs.main]}
    result = render_video(inputs.problem, trajectories, args.out, config=config)
    clear = ", ".join(
        f"{k}: {result.penetrating_frames(k)} of {result.n_frames} frames inside the costmap"
        for k in result.labels
    )
    print(
        f"wrote {result.video} ({result.n_frames} frames, {result.width}x{result.height}, "
        f"{result.fps:g} fps, {result.render_fps:.1f} frames/s, MUJOCO_GL={backend}); {clear}"
    )
    if result.contact_sheet is not None:
        print(f"wrote {result.contact_sheet}")
    return 0
