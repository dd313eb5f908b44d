"""Which recording format a corpus is in, and how its markers or joints map to the two people.

Three formats produce the same :class:`irl.data.recording.Recording` (frames x bodies x 25 Kinect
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
``HandRight``, the hand whose distance is learned), the units and the up axis.

Learning reads the feature trajectories at :data:`DEFAULT_FEATURE_RATE` (30 Hz, the NTU rate the
method is validated at): faster recordings are decimated to it by
:func:`irl.data.resample.resample_recording`, which only ever picks recorded samples.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import Executor
from pathlib import Path
from typing import TYPE_CHECKING

from irl.data.k4abt import DEFAULT_TOPIC, ROSBAG_PRESETS
from irl.data.recording import JOINT_NAMES, UNITS, UP_AXES, NtuName, Recording, joint_index
from irl.errors import InvalidParameterError, MjcostError
from irl.ranges import RATE_HZ

if TYPE_CHECKING:
    from irl.data.ntu import CorpusResult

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
    "collect_files",
    "format_of",
    "load_recordings",
    "pair_files",
    "read_recording",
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


def collect_files(
    paths_or_dir: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    data: DataFormat | None = None,
) -> list[Path]:
    """Recording files: directories are searched recursively for the format's extension (every
    known extension with ``format = "auto"``); files are kept as given. Sorted per directory."""
    items = [paths_or_dir] if isinstance(paths_or_dir, (str, os.PathLike)) else list(paths_or_dir)
    fmt = AUTO if data is None else data.format
    exts = {e for e, f in EXTENSIONS.items() if fmt in (AUTO, f)}
    files: list[Path] = []
    bags = fmt in (AUTO, "rosbag")
    for item in items:
        p = Path(item)
        if bags and (p / "metadata.yaml").is_file():
            files.append(p)  # a ROS 2 bag directory is one recording
        elif p.is_dir():
            walk = list(p.rglob("*"))  # one walk of the tree
            found = sorted(f for f in walk if f.suffix.lower() in exts)
            if bags:  # a bag directory stands for its storage files
                roots = {f.parent for f in walk if f.name == "metadata.yaml"}
                found = sorted({*roots, *(f for f in found if f.parent not in roots)})
            files.extend(found)
        else:
            files.append(p)
    return files


def _rule_regex(rule: str) -> re.Pattern[str]:
    parts = re.split(r"(\{demo\}|\{person\})", rule)
    body = "".join(
        "(?P<demo>.+)"
        if p == "{demo}"
        else "(?P<person>[^/\\\\]+?)"
        if p == "{person}"
        else re.escape(p)
        for p in parts
    )
    return re.compile(f"^{body}$")


def pair_files(
    files: Sequence[Path], data: DataFormat
) -> tuple[list[tuple[Path, Path]], list[tuple[Path, str]]]:
    """Group BVH files into demonstrations of two people.

    With ``data.pairs`` the pairs are those (files not listed are left out); otherwise files
    whose names match ``data.pair_rule`` with the same ``{demo}`` form a pair, ordered by
    ``{person}``.

    Returns:
        The pairs (first file first), and the files that could not be paired, with the reason.
    """
    if data.pairs:
        return [(Path(a), Path(b)) for a, b in data.pairs], []
    rx = _rule_regex(data.pair_rule)
    groups: dict[tuple[Path, str], list[tuple[str, Path]]] = {}
    bad: list[tuple[Path, str]] = []
    for f in files:
        m = rx.match(f.name)
        if m is None:
            bad.append((f, f"file name does not match the BVH pair rule {data.pair_rule!r}"))
            continue
        groups.setdefault((f.parent, m["demo"]), []).append((m["person"], f))
    pairs: list[tuple[Path, Path]] = []
    for (_, demo), members in sorted(groups.items()):
        members.sort()
        if len(members) != 2:
            names = ", ".join(p.name for _, p in members)
            for _, p in members:
                bad.append(
                    (
                        p,
                        f"demonstration {demo!r} has {len(members)} BVH file(s) ({names}); "
                        f"a pair needs exactly 2 under the rule {data.pair_rule!r}",
                    )
                )
            continue
        pairs.append((members[0][1], members[1][1]))
    return pairs, bad


def read_recording(
    path: str | os.PathLike[str],
    data: DataFormat | None = None,
    *,
    partner: str | os.PathLike[str] | None = None,
) -> Recording:
    """Read one recording in any format (a BVH demonstration: its first file and ``partner``;
    without ``partner`` it is found by ``data.pairs`` or ``data.pair_rule``).

    Raises:
        SkeletonFormatError: The file is malformed or does not have the mapped markers.
        InvalidParameterError: Unknown format or no partner file for a BVH.
    """
    data = DataFormat() if data is None else data
    p = Path(path)
    fmt = format_of(p, data)
    if fmt == "ntu":
        from irl.data.ntu import read_skeleton

        return read_skeleton(p)
    if fmt == "c3d":
        from irl.data.c3d_format import read_c3d

        return read_c3d(p, data)
    if fmt == "rosbag":
        from irl.data.rosbag_format import read_rosbag

        return read_rosbag(p, data)
    from irl.data.bvh_format import read_bvh_pair

    if partner is None:
        partner = _partner(p, data)
    return read_bvh_pair(p, Path(partner), data)


def _partner(path: Path, data: DataFormat) -> Path:
    for a, b in data.pairs:
        for x, y in ((a, b), (b, a)):
            if Path(x).resolve() == path.resolve():
                return Path(y)
    pairs, _ = pair_files(collect_files(path.parent, dataclasses.replace(data, format="bvh")), data)
    for pa, pb in pairs:
        if pa.resolve() == path.resolve():
            return pb
        if pb.resolve() == path.resolve():
            return pa
    raise InvalidParameterError(
        f"{path}: no partner BVH file (the other person of the demonstration) under the rule "
        f"{data.pair_rule!r} in {path.parent}; name the pair per the rule or list it in pairs"
    )


def load_recordings(
    paths_or_dir: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    data: DataFormat | None = None,
    *,
    actions: Iterable[int] | None = None,
    strict: bool = False,
    jobs: int = 1,
    cache_dir: str | os.PathLike[str] | None | bool = None,
    progress: bool = True,
    rate: float | None = None,
    executor: Executor | None = None,
) -> CorpusResult:
    """Load a corpus in any format: the format dispatch in front of :func:`irl.data.ntu.load_corpus`.

    NTU files go through :func:`irl.data.ntu.load_corpus` (parallel, cached); C3D files, ROS bags and BVH
    pairs are read here, one recording per demonstration. Bad files are skipped and listed
    (``strict``: the first one raises).

    Args:
        paths_or_dir: Directory (searched recursively), files, or both.
        data: Format and mapping (default: by extension, the presets).
        actions: Keep only recordings whose file name has one of these NTU action ids.
        strict: Raise on the first bad file.
        jobs: Worker processes, as :func:`irl.data.ntu.load_corpus` (NTU files).
        cache_dir: Parse cache, as :func:`irl.data.ntu.load_corpus` (NTU files).
        progress: Progress bar, as :func:`irl.data.ntu.load_corpus` (NTU files).
        rate: [Hz] decimate recordings faster than this to it (:func:`resample_recording`);
            None keeps every recording at its own rate.
        executor: Where NTU files are parsed, as :func:`irl.data.ntu.load_corpus`.

    Returns:
        An :class:`irl.data.ntu.CorpusResult`.
    """
    from irl.data.ntu import CorpusResult, SkippedFile, load_corpus
    from irl.data.resample import resample_recording

    data = DataFormat() if data is None else data
    files = collect_files(paths_or_dir, data)
    if data.pairs:
        files += [Path(f) for pair in data.pairs for f in pair if Path(f) not in files]
    by_fmt: dict[str, list[Path]] = {}
    skipped: list[SkippedFile] = []
    for f in files:
        try:
            by_fmt.setdefault(format_of(f, data), []).append(f)
        except InvalidParameterError as exc:
            if strict:
                raise
            skipped.append(SkippedFile(f, str(exc)))
    if actions is not None:
        wanted = {int(a) for a in actions}
        by_fmt = {
            k: [f for f in v if (n := NtuName.parse(f.name)) is not None and n.action in wanted]
            for k, v in by_fmt.items()
        }
    recordings: list[Recording] = []
    if by_fmt.get("ntu"):
        res = load_corpus(
            by_fmt["ntu"],
            strict=strict,
            jobs=jobs,
            cache_dir=cache_dir,
            progress=progress,
            executor=executor,
        )
        recordings += res.recordings
        skipped += res.skipped
    jobs_list: list[tuple[Path, Path | None]] = [
        (f, None) for f in by_fmt.get("c3d", []) + by_fmt.get("rosbag", [])
    ]
    if by_fmt.get("bvh"):
        pairs, bad = pair_files(by_fmt["bvh"], data)
        if bad and strict:
            raise InvalidParameterError(f"{bad[0][0]}: {bad[0][1]}")
        skipped += [SkippedFile(f, why) for f, why in bad]
        jobs_list += [(a, b) for a, b in pairs]
    for f, partner in jobs_list:
        try:
            recordings.append(read_recording(f, data, partner=partner))
        except (MjcostError, OSError) as exc:
            if strict:
                raise
            reason = str(exc) if isinstance(exc, MjcostError) else f"{f}: cannot read: {exc}"
            skipped.append(SkippedFile(f, reason))
    if rate is not None:
        recordings = [resample_recording(r, rate) for r in recordings]
    return CorpusResult(recordings=recordings, skipped=skipped)
