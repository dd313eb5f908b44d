"""``mjcost learn DATA_DIR``: learn one costmap radius per task from NTU, C3D or BVH recordings."""

from __future__ import annotations

import argparse
from pathlib import Path

from mjcost.app.commands._executor import add_executor_arguments
from mjcost.app.commands._formats import add_format_arguments, format_from_args

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``learn`` subcommand."""
    from irl.costmap.learn import LearnConfig

    d = LearnConfig()
    p = sub.add_parser(
        "learn",
        help="learn per-task costmap radii from two-person recordings (NTU, C3D, BVH)",
        description=(
            "Parse the recordings under DATA_DIR (NTU .skeleton files in parallel, cached; C3D "
            "files; BVH pairs; ROS bags of body tracking), turn each "
            "recording into a demonstration (demonstrator r, partner h, right hands), learn a "
            "reward per task with maximum-entropy IRL and extract its costmap radius with a "
            "bootstrap interval. Writes radii.json (atomically) and, with --plots, the "
            "paper's figures per task."
        ),
    )
    p.add_argument(
        "data_dir",
        type=Path,
        metavar="DATA_DIR",
        help="directory of recordings (.skeleton, .c3d, .bvh pairs, or ROS bags)",
    )
    p.add_argument(
        "--action",
        type=str,
        action="append",
        metavar="ID",
        help="NTU action id to learn, e.g. 107 or A107 (repeatable; default: every "
        "two-person action found)",
    )
    p.add_argument("--z", type=float, default=d.z, help=f"discretization [m] (default {d.z})")
    from irl.costmap.radius import PSI_METHODS

    p.add_argument(
        "--psi",
        choices=PSI_METHODS,
        default=d.psi,
        help=f"radius rule: 'robust' (a step of the reward that {100 * d.min_support:.0f} %% of "
        "the demonstrations reach) or 'paper' (eq. 4: the smallest phi1 over any visited row "
        f"where dR/dphi1 > --threshold) (default {d.psi})",
    )
    p.add_argument(
        "--threshold",
        type=float,
        default=d.threshold,
        help=f"eq. 4 threshold on dR/dphi1 [reward/m] for --psi paper (default {d.threshold:g})",
    )
    p.add_argument(
        "--bootstrap",
        type=int,
        default=d.n_boot,
        help=f"bootstrap resamples for the 95%% interval (default {d.n_boot}; 0: none)",
    )
    p.add_argument(
        "--parts",
        help="body parts of h to learn one radius each for, comma-separated, e.g. "
        "hand_right,hand_left,head,spine_mid (phi1 = distance from r's end effector to that "
        'joint; writes radii.json version 2 with "parts" per task; default: the right hand, '
        "version 1)",
    )
    p.add_argument(
        "--parts-all",
        action="store_true",
        help="with --parts: make every learned part a costmap, also those the demonstrations "
        'do not identify (never avoided; by default written with "costmap": false and left out '
        "by the planner)",
    )
    p.add_argument(
        "--camera-group",
        metavar="RULE",
        help="which recordings share a camera and are levelled together: ntu (the default: "
        "setup and camera of the NTU name, SsssCccc), recording (each its own), all (one "
        "camera), or a regular expression whose first group (or match) in the file path names "
        "the camera",
    )
    p.add_argument("--out", type=Path, default=Path("radii.json"), help="output radii.json")
    p.add_argument("--plots", type=Path, help="directory for per-task figures")
    add_executor_arguments(
        p, jobs_help="worker processes for parsing and the bootstrap refits (default 1)"
    )
    p.add_argument("--strict", action="store_true", help="fail on the first bad file")
    p.add_argument("--no-cache", action="store_true", help="do not read or write the parse cache")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_format_arguments(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Learn and write radii.json."""
    import time

    import numpy as np

    from irl.costmap.corpus import learn_corpus, write_radii
    from irl.costmap.learn import LearnConfig
    from irl.costmap.plots import save_task_figures
    from irl.data.actions import parse_action_id
    from irl.errors import InvalidParameterError
    from mjcost.app.commands._executor import executor_from_args

    if not args.data_dir.is_dir():
        raise InvalidParameterError(f"DATA_DIR {args.data_dir} is not a directory")
    actions = None if not args.action else [parse_action_id(a) for a in args.action]
    if args.jobs is not None and args.jobs < 1:
        raise InvalidParameterError(f"--jobs must be >= 1, got {args.jobs}")
    config = LearnConfig(z=args.z, threshold=args.threshold, n_boot=args.bootstrap, psi=args.psi)
    parts = None
    if args.parts is not None:
        from irl.costmap.parts import parse_parts

        parts = parse_parts(args.parts)
    t0 = time.perf_counter()
    with executor_from_args(args) as executor:
        result = learn_corpus(
            args.data_dir,
            actions=actions,
            config=config,
            rng=np.random.default_rng(args.seed),
            jobs=args.jobs or 1,
            strict=args.strict,
            cache_dir=False if args.no_cache else None,
            progress=not args.quiet,
            executor=executor,
            data_format=format_from_args(args),
            parts=parts,
            parts_all=args.parts_all,
            camera_group=args.camera_group,
        )
    write_radii(args.out, result)
    from irl.data.actions import action_name

    print(
        f"{'task':6s} {'name':40s} {'radius':>8s} {'95% CI':>21s} {'cell':>6s} {'demos':>6s} "
        f"{'time':>7s}"
    )
    for key, t in result.tasks.items():
        ci = t.ci_label
        print(
            f"{key:6s} {action_name(int(key[1:]))[:40]:40s} {t.radius_m:6.2f} m {ci:>21s} "
            f"{t.config.z:5.3f}m {t.n_demos:6d} {t.seconds:6.2f}s"
        )
        if args.plots is not None:
            save_task_figures(args.plots, key, action_name(int(key[1:])), t)
        for part, pt in result.parts.get(key, {}).items():
            ci = pt.ci_label
            ident = result.identified.get(key, {}).get(part)
            mark = ""
            if ident is not None and not ident.identified:
                mark = "  not identified" + ("" if args.parts_all else ": no costmap")
            print(
                f"{'':6s} {'  part ' + part:40s} {pt.radius_m:6.2f} m {ci:>21s} {'':6s} "
                f"{pt.n_demos:6d}{mark}"
            )
            if ident is not None and not ident.identified:
                print(f"{'':6s}   {ident.reason}")
            if args.plots is not None:
                save_task_figures(args.plots, f"{key}_{part}", f"{key} {part}", pt)
    if result.cameras:
        print(f"{'camera':12s} {'tilt':>7s} {'method':6s} {'recordings':>10s} {'spread':>7s}")
        from irl.costmap.corpus import camera_summary

        for cam, c in camera_summary(result).items():
            spread = "-" if c["spread_deg"] is None else f"{c['spread_deg']}°"
            print(
                f"{cam[:12]:12s} {c['tilt_deg']!s:>6s}° {c['method']!s:6s} "
                f"{c['recordings']!s:>10s} {spread:>7s}"
            )
    for s in result.skipped:
        if s.reason.startswith("task "):
            print(f"{s.file}: {s.reason}")
    files = [s for s in result.skipped if not s.reason.startswith("task ")]
    if files:
        print(f"skipped {len(files)} file(s) (listed in {args.out}):")
        for s in files[:10]:
            print(f"  {s.file}: {s.reason}")
        if len(files) > 10:
            print(f"  ... and {len(files) - 10} more")
    print(f"wrote {args.out} in {time.perf_counter() - t0:.1f} s")
    return 0
