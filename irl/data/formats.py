"""Which recording format a corpus is in, and how its markers or joints map to the two people.

Four formats produce the same :class:`irl.data.recording.Recording` (frames x bodies x 25 Kinect
joints x 3, metres, +Y up, validity, the file's own frame rate):

* ``ntu``: NTU RGB+D ``.skeleton`` files (:mod:`irl.data.ntu`), one file per demonstration;
* ``c3d``: optical motion capture (Vicon, OptiTrack, Qualisys) ``.c3d`` files
  (:mod:`irl.data.c3d_format`), one file per demonstration with both people's markers, labelled
  ``Subject:Marker``;
* ``bvh``: inertial suits (Xsens, Rokoko) or retargeted skeletons ``.bvh``
  (:mod:`irl.data.bvh_format`), one file per person: two files per demonstration, paired by a
  naming rule (``{demo}_{person}.bvh``) or an explicit list;
* ``rosbag``: ROS 2 bags (a directory with ``metadata.yaml``, MCAP or sqlite3; a bare ``.mcap``;
  a ROS 1 ``.bag``) of body tracking markers as the Azure Kinect ROS driver publishes them
  (:mod:`irl.data.rosbag_format`), one bag per demonstration.

:class:`DataFormat` says how a C3D's markers or a BVH's joints become the Kinect joints the rest
of the pipeline uses: a preset for a common marker set or skeleton (:data:`C3D_PRESETS`,
:data:`BVH_PRESETS`), per-joint overrides, the end effector (the marker or joint that becomes
``HandRight``, the hand whose distance is learned), the units and the up axis. Reading a corpus
of any of them is :func:`irl.data.corpus.load_recordings`.

Learning reads the feature trajectories at :data:`DEFAULT_FEATURE_RATE` (30 Hz, the NTU rate the
method is validated at): faster recordings are decimated to it by
:func:`irl.data.resample.resample_recording`, which only ever picks recorded samples.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from irl.data.k4abt import DEFAULT_TOPIC, ROSBAG_PRESETS
from irl.data.recording import JOINT_NAMES, UNITS, UP_AXES, joint_index
from irl.errors import InvalidParameterError
from irl.ranges import RATE_HZ

__all__ = [
    "AUTO",
    "BVH_PRESETS",
    "C3D_PRESETS",
    "DEFAULT_FEATURE_RATE",
    "DEFAULT_PAIR_RULE",
    "EXTENSIONS",
    "FORMATS",
    "ROSBAG_PRESETS",
    "DataFormat",
    "format_of",
]

#: Recording formats.
FORMATS: tuple[str, ...] = ("ntu", "c3d", "bvh", "rosbag")
#: File extension -> format (what ``format = "auto"`` goes by; a directory with
#: ``metadata.yaml`` is a ROS 2 bag).
EXTENSIONS: dict[str, str] = {
    ".skeleton": "ntu",
    ".c3d": "c3d",
    ".bvh": "bvh",
    ".mcap": "rosbag",
    ".db3": "rosbag",
    ".bag": "rosbag",
}
#: The value of any :class:`DataFormat` choice that is decided by the file.
AUTO = "auto"
#: [Hz] rate of the IRL feature trajectories (the NTU / Kinect v2 rate).
DEFAULT_FEATURE_RATE = 30.0
#: How the two BVH files of a demonstration are named: same ``{demo}``, one ``{person}`` each.
DEFAULT_PAIR_RULE = "{demo}_{person}.bvh"


def _sides(table: Mapping[str, tuple[str, ...]]) -> dict[str, tuple[str, ...]]:
    """Expand ``{"Shoulder{S}": ("{s}SHO",)}`` into the Left/Right joints of both sides."""
    out: dict[str, tuple[str, ...]] = {}
    for joint, names in table.items():
        if "{S}" not in joint:
            out[joint] = names
            continue
        for side, s, word in (("Left", "L", "Left"), ("Right", "R", "Right")):
            out[joint.replace("{S}", side)] = tuple(
                n.replace("{s}", s).replace("{Side}", word) for n in names
            )
    return out


#: C3D marker sets: Kinect joint -> the markers whose mean is that joint.
C3D_PRESETS: dict[str, dict[str, tuple[str, ...]]] = {
    # Vicon Plug-in Gait (full body): the joint is the mean of the markers around it.
    "plug-in-gait": _sides(
        {
            "SpineBase": ("LASI", "RASI", "LPSI", "RPSI"),
            "SpineMid": ("T10", "STRN"),
            "Neck": ("C7",),
            "Head": ("LFHD", "RFHD", "LBHD", "RBHD"),
            "SpineShoulder": ("C7", "CLAV"),
            "Shoulder{S}": ("{s}SHO",),
            "Elbow{S}": ("{s}ELB",),
            "Wrist{S}": ("{s}WRA", "{s}WRB"),
            "Hand{S}": ("{s}FIN",),
            "HandTip{S}": ("{s}FIN",),
            "Hip{S}": ("{s}ASI", "{s}PSI"),
            "Knee{S}": ("{s}KNE",),
            "Ankle{S}": ("{s}ANK",),
            "Foot{S}": ("{s}TOE",),
        }
    ),
}

#: BVH skeletons: Kinect joint -> candidate joint names (the first one the file has is used).
#: ``mixamo`` covers Mixamo (a ``mixamorig:`` prefix is ignored), Rokoko and CMU-style names.
BVH_PRESETS: dict[str, dict[str, tuple[str, ...]]] = {
    "mixamo": _sides(
        {
            "SpineBase": ("Hips",),
            "SpineMid": ("Spine",),
            "SpineShoulder": ("Spine2", "Spine1", "Chest"),
            "Neck": ("Neck",),
            "Head": ("Head",),
            "Shoulder{S}": ("{Side}Arm",),
            "Elbow{S}": ("{Side}ForeArm",),
            "Wrist{S}": ("{Side}Hand",),
            "Hand{S}": ("{Side}HandMiddle1", "{Side}HandIndex1", "{Side}FingerBase"),
            "HandTip{S}": ("{Side}HandMiddle4", "{Side}HandMiddle3", "{Side}HandIndex3"),
            "Thumb{S}": ("{Side}HandThumb1", "{s}Thumb"),
            "Hip{S}": ("{Side}UpLeg",),
            "Knee{S}": ("{Side}Leg",),
            "Ankle{S}": ("{Side}Foot",),
            "Foot{S}": ("{Side}ToeBase",),
        }
    ),
}

#: Per format: default preset, units and up axis when the file does not say.
_DEFAULTS: dict[str, tuple[str, str, str]] = {
    "c3d": ("plug-in-gait", "mm", "z"),  # units: POINT:UNITS when the file has it
    "bvh": ("mixamo", "cm", "y"),
    "ntu": ("", "m", "y"),
    "rosbag": ("azure-kinect", "m", AUTO),  # up: detected from the skeletons
}


_PRESETS = {"c3d": C3D_PRESETS, "bvh": BVH_PRESETS, "rosbag": ROSBAG_PRESETS}


@dataclasses.dataclass(frozen=True)
class DataFormat:
    """How to read a corpus and map it to two people and their end effectors (``[data]``).

    Attributes:
        format: ``"auto"`` (by file extension), ``"ntu"``, ``"c3d"`` or ``"bvh"``.
        preset: Marker set (C3D: ``plug-in-gait``) or skeleton (BVH: ``mixamo``); ``"auto"``
            is the format's default.
        end_effector: Marker (C3D) or joint (BVH) that is the end effector of both people,
            i.e. becomes ``HandRight``; default: the preset's (``RFIN``, ``RightHandMiddle1``).
        joints: Kinect joint -> marker/joint names, overriding the preset per joint (C3D: the
            mean of the markers; BVH: the first joint the file has).
        units: ``"auto"`` (C3D: POINT:UNITS; BVH: cm), ``"m"``, ``"cm"`` or ``"mm"``.
        up: ``"auto"`` (C3D: z, BVH: y), ``"y"`` or ``"z"``.
        subjects: C3D subject names (label prefixes ``Name:Marker``) to use as the two
            people; default: every prefix in the file.
        pair_rule: BVH: file names of a demonstration's two people, with ``{demo}`` (shared)
            and ``{person}`` (one per file), e.g. ``"{demo}_{person}.bvh"``.
        pairs: BVH: explicit ``(file_a, file_b)`` pairs instead of the rule.
        feature_rate: [Hz] rate of the IRL feature trajectories; faster recordings are
            decimated to it (recorded samples only), slower ones are kept as they are.
        topic: ROS bags: the body tracking topic (default the Azure Kinect ROS driver's).
    """

    format: str = AUTO
    preset: str = AUTO
    end_effector: str | None = None
    joints: dict[str, tuple[str, ...]] = dataclasses.field(default_factory=dict)
    units: str = AUTO
    up: str = AUTO
    subjects: tuple[str, ...] = ()
    pair_rule: str = DEFAULT_PAIR_RULE
    pairs: tuple[tuple[str, str], ...] = ()
    feature_rate: float = DEFAULT_FEATURE_RATE
    topic: str = DEFAULT_TOPIC

    def __post_init__(self) -> None:
        def choose(what: str, value: str, valid: Iterable[str]) -> None:
            valid = (AUTO, *valid)
            if value not in valid:
                raise InvalidParameterError(
                    f"unknown {what} {value!r}; valid choices: {', '.join(valid)}"
                )

        choose("format", self.format, FORMATS)
        choose("preset", self.preset, (*C3D_PRESETS, *BVH_PRESETS, *ROSBAG_PRESETS))
        if not str(self.topic).strip("/ "):
            raise InvalidParameterError(f"topic must name a ROS topic, got {self.topic!r}")
        choose("units", self.units, UNITS)
        choose("up axis", self.up, UP_AXES)
        for joint in self.joints:
            joint_index(joint)  # lists the valid Kinect names
        if not RATE_HZ.contains(self.feature_rate):
            raise InvalidParameterError(
                f"feature_rate: {self.feature_rate!r} is out of range; valid: {RATE_HZ.describe()}"
            )
        if "{demo}" not in self.pair_rule or "{person}" not in self.pair_rule:
            raise InvalidParameterError(
                f"pair_rule {self.pair_rule!r} must contain {{demo}} and {{person}}, e.g. "
                f"{DEFAULT_PAIR_RULE!r}"
            )
        object.__setattr__(self, "subjects", tuple(self.subjects))
        object.__setattr__(self, "pairs", tuple((str(a), str(b)) for a, b in self.pairs))
        object.__setattr__(self, "joints", {k: tuple(v) for k, v in self.joints.items()})

    def resolved(self, fmt: str) -> tuple[str, str, str]:
        """(preset, units, up) for a file of format ``fmt`` (``units`` may stay ``"auto"``
        for C3D, where the file says)."""
        preset, units, up = _DEFAULTS[fmt]
        presets = _PRESETS.get(fmt, {})
        if self.preset != AUTO:
            if fmt != "ntu" and self.preset not in presets:
                raise InvalidParameterError(
                    f"preset {self.preset!r} is not a {fmt} preset; valid choices: "
                    + ", ".join(presets)
                )
            preset = self.preset
        if fmt == "c3d" and self.units == AUTO:
            units = AUTO
        return (
            preset,
            units if self.units == AUTO else self.units,
            up if self.up == AUTO else self.up,
        )

    def joint_map(self, fmt: str) -> dict[str, tuple[str, ...]]:
        """Kinect joint -> marker/joint names for a C3D, BVH or bag file: preset, overrides, end
        effector (``HandRight``)."""
        preset, _, _ = self.resolved(fmt)
        table = dict(_PRESETS[fmt][preset])
        table.update({JOINT_NAMES[joint_index(k)]: v for k, v in self.joints.items()})
        if self.end_effector is not None:
            table["HandRight"] = (self.end_effector,)
        return table

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form (``DataFormat(**d)`` reads it back)."""
        d = dataclasses.asdict(self)
        d["joints"] = {k: list(v) for k, v in self.joints.items()}
        d["subjects"] = list(self.subjects)
        d["pairs"] = [list(p) for p in self.pairs]
        return d


def format_of(path: str | os.PathLike[str], data: DataFormat | None = None) -> str:
    """The format of one file: ``data.format`` unless auto, else by extension.

    Raises:
        InvalidParameterError: Unknown extension with ``format = "auto"``.
    """
    if data is not None and data.format != AUTO:
        return data.format
    if (Path(path) / "metadata.yaml").is_file():
        return "rosbag"
    ext = Path(path).suffix.lower()
    if ext not in EXTENSIONS:
        raise InvalidParameterError(
            f"{path}: cannot tell the format from the extension {ext!r}; known extensions: "
            + ", ".join(f"{e} ({f})" for e, f in EXTENSIONS.items())
            + "; or set the format (--format / [data] format)"
        )
    return EXTENSIONS[ext]
