"""``mjcost stream``: replan at the frame rate around a person revealed one frame at a time."""

from __future__ import annotations

import argparse
from pathlib import Path

from mjcost.check.config import CAMERAS, RenderConfig

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``stream`` subcommand."""
    from mjcost.app.commands._inputs import add_scenario_arguments
    from mjcost.live.config import StreamConfig

    defaults = StreamConfig()
    p = sub.add_parser(
        "stream",
        help="replan every frame around a person seen frame by frame (causal CHOMP)",
        description=(
            "Reveal the recording's partner h one mocap frame at a time, predict the hand with "
            "a growing uncertainty, replan CHOMP warm-started every frame within a time budget "
            "and simulate the arm with mj_step while the person replays. Writes stream.json "
            "(per-frame records and a summary), trajectory.npz, stream.png and, with --video, a "
            "video of the true (green/red) and the predicted (blue) sphere. The offline plan, "
            "which knows the future, is reported beside it. Exit code 3 when the run falls "
            "short (penetration, goal missed, deadline misses), 2 on bad input."
        ),
    )
    add_scenario_arguments(p)
    p.add_argument("--rate", type=float, default=defaults.rate_hz, help="replanning rate [Hz]")
    p.add_argument(
        "--budget-ms", type=float, default=defaults.budget_ms, help="time budget per replan [ms]"
    )
    p.add_argument(
        "--horizon-s", type=float, default=defaults.horizon_s, help="prediction horizon [s]"
    )
    p.add_argument("--out", type=Path, default=Path("stream_out"), help="output directory")
    p.add_argument("--video", type=Path, help="also render a video (.mp4) to this file")
    p.add_argument("--camera", choices=CAMERAS, default=RenderConfig.camera)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Stream, simulate, compare with the oracle and write the output directory."""
    from mjcost.app.commands._inputs import scenario_from_args
    from mjcost.check.render import VIDEO_SUFFIXES
    from mjcost.errors import InvalidParameterError
    from mjcost.live.config import StreamConfig
    from mjcost.live.source import RecordingStream
    from mjcost.live.streaming import StreamStatus, oracle_comparison, run_stream, write_stream_dir

    config = StreamConfig(rate_hz=args.rate, budget_ms=args.budget_ms, horizon_s=args.horizon_s)
    if args.video is not None and args.video.suffix.lower() not in VIDEO_SUFFIXES:
        raise InvalidParameterError(
            f"--video {args.video} must end in one of {', '.join(VIDEO_SUFFIXES)}"
        )
    scenario = scenario_from_args(args)
    world = scenario.build()
    problem = world.problem()
    offline = problem.plan()  # the oracle; its goal (r's terminal hand, made clear) is shared
    result = run_stream(problem, RecordingStream(world.replay), offline.goal.q, config=config)
    oracle = oracle_comparison(problem, offline, result, config.goal_tolerance_m)
    files = write_stream_dir(args.out, result, oracle=oracle, scenario=scenario.to_dict())
    if args.video is not None:
        from mjcost.live.video import render_stream_video

        render_stream_video(
            problem, result, args.video, config=RenderConfig(camera=args.camera), progress=False
        )
        files["video"] = args.video
    s, off = result.summary, oracle["offline"]
    print(
        f"{s['frames']} frames at {s['rate_hz']:g} Hz: replan p50 {s['replan_ms_p50']:.1f} ms, "
        f"p95 {s['replan_ms_p95']:.1f} ms, max {s['replan_ms_max']:.1f} ms, "
        f"{s['deadline_misses']} over the {s['budget_ms']:g} ms budget"
    )
    print(
        f"{'':9s} {'penetration':>12s} {'clearance':>10s} {'path':>7s} {'to goal':>8s} "
        f"{'goal err':>9s}"
    )
    for name, m in (("streamed", s), ("offline", off)):
        ttg = "never" if m["time_to_goal_s"] is None else f"{m['time_to_goal_s']:.2f} s"
        print(
            f"{name:9s} {m['max_penetration_m'] * 1e3:9.1f} mm {m['min_clearance_m']:8.3f} m "
            f"{m['path_length_m']:5.2f} m {ttg:>8s} {m['goal_error_m'] * 1e3:6.1f} mm"
        )
    touched = ", ".join(s["body_parts"]) or "none"
    print(
        f"person ({s['body']}): {s['body_frames_in_contact']} simulated steps in contact, "
        f"max {s['body_max_depth_m'] * 1e3:.1f} mm (bones: {touched})"
    )
    print(
        f"status {s['status']}: {s['status_message']}; wrote {', '.join(map(str, files.values()))}"
    )
    return 0 if result.status is StreamStatus.REACHED else 3
