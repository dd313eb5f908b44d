"""Recording-format options shared by ``mjcost learn`` and ``mjcost plan`` (the ``[data]`` keys)."""

from __future__ import annotations

import argparse

__all__ = ["add_format_arguments", "format_from_args"]


def add_format_arguments(p: argparse.ArgumentParser) -> None:
    """Add --format and the marker/joint mapping options (defaults: :class:`DataFormat`)."""
    from irl.data.formats import AUTO, BVH_PRESETS, C3D_PRESETS, FORMATS, ROSBAG_PRESETS, DataFormat
    from irl.data.recording import UNITS, UP_AXES

    d = DataFormat()
    g = p.add_argument_group("recording format (C3D, BVH, ROS bag)")
    g.add_argument(
        "--format",
        choices=(AUTO, *FORMATS),
        default=d.format,
        help="recording format (default: by file extension: .skeleton, .c3d, .bvh; a "
        "directory with metadata.yaml, .mcap or .bag: rosbag)",
    )
    g.add_argument(
        "--preset",
        choices=(AUTO, *C3D_PRESETS, *BVH_PRESETS, *ROSBAG_PRESETS),
        default=d.preset,
        help="marker set (C3D), skeleton (BVH) or body tracker (rosbag) preset (default: "
        "plug-in-gait / mixamo / azure-kinect)",
    )
    g.add_argument(
        "--end-effector",
        metavar="NAME",
        help="marker (C3D), joint (BVH) or k4abt joint (rosbag) that is both people's end "
        "effector (default: the preset's, RFIN / RightHandMiddle1 / HAND_RIGHT)",
    )
    g.add_argument(
        "--joint",
        action="append",
        default=[],
        metavar="KINECT=NAME[,NAME]",
        help="map a Kinect joint to markers (their mean), BVH joint candidates or k4abt "
        "joints (their mean; names or 0..31), e.g. "
        "SpineBase=LASI,RASI,LPSI,RPSI (repeatable)",
    )
    g.add_argument("--units", choices=(AUTO, *UNITS), default=d.units, help="length units")
    g.add_argument(
        "--up",
        choices=(AUTO, *UP_AXES),
        default=d.up,
        help="up axis (auto: C3D z, BVH y, rosbag detected from the skeletons)",
    )
    g.add_argument(
        "--topic",
        default=d.topic,
        help=f"rosbag: body tracking topic, MarkerArray (default {d.topic}, the Azure Kinect "
        "ROS driver's; a single topic ending in /body_tracking_data is found too)",
    )
    g.add_argument(
        "--subject",
        action="append",
        default=[],
        metavar="NAME",
        help="C3D subject (label prefix Name:Marker) to use as a person (repeatable; default: all)",
    )
    g.add_argument(
        "--pair-rule",
        default=d.pair_rule,
        help=f"BVH file names of one demonstration's two people (default {d.pair_rule!r})",
    )
    g.add_argument(
        "--pair",
        nargs=2,
        action="append",
        default=[],
        metavar=("A.bvh", "B.bvh"),
        help="an explicit BVH pair (repeatable; instead of the rule)",
    )
    g.add_argument(
        "--feature-rate",
        type=float,
        default=d.feature_rate,
        help=f"IRL feature rate [Hz]; faster recordings are decimated (default {d.feature_rate:g})",
    )


def format_from_args(args: argparse.Namespace):
    """The :class:`irl.data.formats.DataFormat` the options describe.

    Raises:
        InvalidParameterError: A malformed --joint or an invalid choice.
    """
    from irl.data.formats import DataFormat
    from irl.errors import InvalidParameterError

    joints = {}
    for item in args.joint:
        key, sep, names = item.partition("=")
        if not sep or not names:
            raise InvalidParameterError(
                f"--joint expects KINECT=NAME[,NAME] such as HandRight=RFIN, got {item!r}"
            )
        joints[key] = tuple(n.strip() for n in names.split(",") if n.strip())
    return DataFormat(
        format=args.format,
        preset=args.preset,
        end_effector=args.end_effector,
        joints=joints,
        units=args.units,
        up=args.up,
        subjects=tuple(args.subject),
        pair_rule=args.pair_rule,
        pairs=tuple(tuple(p) for p in args.pair),
        feature_rate=args.feature_rate,
        topic=args.topic,
    )
