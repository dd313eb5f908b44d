"""``mjcost synth``: write synthetic two-person NTU ``.skeleton`` files with a known radius.

Example::

    mjcost synth data/synth --action 107=0.5 --action 113=0.2 --demos 50 --seed 0
    mjcost synth data/messy --action 58=0.31 --messy --seed 7   # the properties of real capture
"""

from __future__ import annotations

import argparse

from irl.data.formats import FORMATS

__all__ = ["register", "run", "parse_action_radius"]


def parse_action_radius(text: str) -> tuple[int, float]:
    """Parse ``ACTION=RADIUS`` (e.g. ``107=0.5`` or ``A107=0.5``) for ``--action``.

    Raises:
        argparse.ArgumentTypeError: Malformed text, unknown two-person action or bad radius;
            the message lists the valid action ids.
    """
    from irl.data.actions import TWO_PERSON_ACTIONS, parse_action_id
    from irl.errors import InvalidParameterError

    action, sep, radius = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(
            f"expected ACTION=RADIUS such as 107=0.5 (radius in metres), got {text!r}"
        )
    try:
        aid = parse_action_id(action)
    except InvalidParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if aid not in TWO_PERSON_ACTIONS:
        valid = ", ".join(str(a) for a in TWO_PERSON_ACTIONS)
        raise argparse.ArgumentTypeError(
            f"action {aid} is not a two-person NTU class; valid ids: {valid}"
        )
    try:
        r = float(radius)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a radius in metres after '=', got {radius!r}"
        ) from None
    if not 0.0 < r <= 1.0:
        raise argparse.ArgumentTypeError(f"radius must be in (0, 1] m, got {r}")
    return aid, r


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``synth`` subcommand."""
    parser = subparsers.add_parser(
        "synth",
        help="write synthetic two-person NTU skeleton files with a known kept distance",
        description=(
            "Write NTU RGB+D .skeleton files of two people in which the demonstrator's right "
            "hand approaches the partner's and keeps a known distance (the ground-truth "
            "radius) from it. Files are named SsssCcccPpppRrrrAaaa.skeleton."
        ),
    )
    parser.add_argument("out_dir", metavar="OUT_DIR", help="output directory (created)")
    parser.add_argument(
        "--action",
        dest="actions",
        metavar="ACTION=RADIUS",
        action="append",
        type=parse_action_radius,
        required=True,
        help="two-person action id and its kept distance in metres, e.g. 107=0.5; repeatable",
    )
    parser.add_argument("--demos", type=int, default=50, help="files per action (default: 50)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    from irl.data.synth_options import SynthOptions

    d, m = SynthOptions(), SynthOptions.messy()
    g = parser.add_argument_group(
        "properties of real capture (default: off, the clean corpus; --messy turns all on, "
        "the flags below override single ones)"
    )
    g.add_argument("--messy", action="store_true", help="all of the properties below")
    g.add_argument(
        "--spread",
        type=float,
        metavar="SIGMA",
        help=f"per-demonstrator spread [m]: each keeps R + |N(0, SIGMA)| (--messy: {m.spread_m})",
    )
    g.add_argument(
        "--closer",
        type=float,
        metavar="SHARE",
        help=f"share of demonstrations that come to 0.5-0.8 R (--messy: {m.p_closer})",
    )
    g.add_argument(
        "--jitter-spurious",
        type=float,
        metavar="P",
        help="probability of a jittering standing figure 1-2 m behind the pair "
        f"(--messy: {m.p_jitter_spurious})",
    )
    g.add_argument(
        "--teleport-spurious",
        type=float,
        metavar="P",
        help=f"probability of a body that jumps metres between frames (--messy: "
        f"{m.p_teleport_spurious})",
    )
    g.add_argument(
        "--tilt",
        type=float,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help=f"camera pitch range [deg] (default {d.tilt_deg[0]:g} {d.tilt_deg[1]:g}; --messy: "
        f"{m.tilt_deg[0]:g} {m.tilt_deg[1]:g})",
    )
    g.add_argument(
        "--camera-pitch",
        type=float,
        nargs=2,
        metavar=("MEAN", "SD"),
        help="pitch [deg] per camera instead of per recording: every recording of one setup "
        "and camera gets the same N(MEAN, SD) pitch, roll and floor (e.g. 17 3)",
    )
    g.add_argument("--cameras", type=int, metavar="N", help="record with N cameras only")
    g.add_argument(
        "--foot-glitch",
        type=float,
        metavar="P",
        help="probability per actor and frame of a foot or ankle sample jumping 0.15-0.5 m",
    )
    g.add_argument(
        "--lean", type=float, metavar="DEG", help="both people lean in by up to DEG degrees"
    )
    parser.add_argument(
        "--format",
        choices=FORMATS,
        default=FORMATS[0],
        help="ntu: .skeleton files; c3d: Plug-in Gait markers at 120 Hz, mm, z up; bvh: a "
        "pair of files NAME_p1.bvh / NAME_p2.bvh per demonstration, 120 Hz, cm, y up; "
        "rosbag: one ROS 2 bag (MCAP) per demonstration, the Azure Kinect ROS driver's "
        "/body_tracking_data markers at 30 Hz, metres, depth camera frame (y down) "
        "(default: ntu)",
    )
    parser.set_defaults(run=run)


def synth_options(args: argparse.Namespace):
    """The :class:`~irl.data.synth_options.SynthOptions` of the flags (``--messy``, then each)."""
    import dataclasses

    from irl.data.synth_options import SynthOptions

    opts = SynthOptions.messy() if args.messy else SynthOptions()
    over = {
        "spread_m": args.spread,
        "p_closer": args.closer,
        "p_jitter_spurious": args.jitter_spurious,
        "p_teleport_spurious": args.teleport_spurious,
        "tilt_deg": None if args.tilt is None else tuple(args.tilt),
        "camera_pitch_deg": None if args.camera_pitch is None else tuple(args.camera_pitch),
        "foot_glitch": args.foot_glitch,
        "lean_deg": args.lean,
    }
    return dataclasses.replace(opts, **{k: v for k, v in over.items() if v is not None})


def run(args: argparse.Namespace) -> int:
    """Write the files and print what was written."""
    import numpy as np

    from irl.data.actions import action_name
    from irl.data.synth_corpus import write_synthetic_corpus
    from irl.data.synth_options import SynthOptions
    from irl.errors import InvalidParameterError

    if args.demos < 1:
        raise InvalidParameterError(f"--demos must be >= 1, got {args.demos}")
    if args.cameras is not None and not 1 <= args.cameras <= 45:
        raise InvalidParameterError(f"--cameras must be in 1..45, got {args.cameras}")
    radii: dict[int, float] = {}
    for aid, radius in args.actions:
        if aid in radii and radii[aid] != radius:
            raise InvalidParameterError(
                f"--action {aid} given twice with different radii ({radii[aid]} and {radius})"
            )
        radii[aid] = radius
    opts = synth_options(args)
    paths = write_synthetic_corpus(
        args.out_dir,
        radii,
        n_demos=args.demos,
        rng=np.random.default_rng(args.seed),
        options=opts,
        format=args.format,
        cameras=args.cameras,
    )
    for aid, radius in radii.items():
        n = sum(1 for p in paths if p.stem.split("_")[0].endswith(f"A{aid:03d}"))
        print(f"A{aid:03d} ({action_name(aid)}): {n} files, kept distance {radius:.3f} m")
    if opts != SynthOptions():
        print(f"with {opts}")
    size = (
        sum(
            sum(f.stat().st_size for f in p.rglob("*") if f.is_file())
            if p.is_dir()
            else p.stat().st_size
            for p in paths
        )
        / 1e6
    )
    print(f"wrote {len(paths)} files ({size:.1f} MB) to {args.out_dir}")
    return 0
