"""Replaying a recording's partner h in the MuJoCo world.

A recording is in Kinect camera space (metres, +y up, +z away from the sensor, 30 Hz). The
world is z-up with the floor at z = 0. :class:`Placement` is the rigid transform between them:

    world = Rz(yaw) @ C @ p_cam + translation,      C: (x, y, z)_cam -> (x, -z, y)

(C turns the camera's y-up frame into a z-up one, a proper rotation, so nobody is mirrored), plus
where the arm base stands. :meth:`Placement.default` lets the robot take the demonstrator's place:
the arm base at r's right shoulder, on a pedestal of that shoulder's height, facing h, so the
recorded geometry between r's hand and h is preserved.

:class:`HumanReplay` resamples the joints onto any time grid (linear interpolation between valid
samples only; nothing is invented: samples across gaps, beyond the ends or copied from a parent
joint are flagged in :class:`HumanTrajectory.status`) and gives the per-time mocap poses of every
joint and bone, the hand centre h(t) of the costmap sphere, the cylinder baseline and r's hand
path in the world. Pure numpy: no MuJoCo here.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from irl.data.level import estimate_up, level_points
from irl.data.recording import N_JOINTS, Recording, joint_index
from irl.errors import MjcostError
from mjcost.errors import InvalidParameterError
from mjcost.sim.skeleton import JOINT_PARENTS, BonePoses, SpineCylinder, bone_poses, spine_cylinder

__all__ = [
    "CAMERA_TO_ZUP",
    "FACING_HUMAN_XY",
    "PEDESTAL_HEIGHT",
    "HumanReplay",
    "HumanTrajectory",
    "JointTrack",
    "Placement",
    "Sample",
    "camera_to_zup",
    "facing_direction",
    "floor_height",
    "interpolate_valid",
    "levelled",
]

#: Where h stands [m] when placed facing the arm (placement "facing"); cameras look there too.
FACING_HUMAN_XY: tuple[float, float] = (1.2, 0.0)
#: Height of the arm's pedestal [m] when nothing else sets it.
PEDESTAL_HEIGHT = 0.8

#: Rotation of Kinect camera coordinates (y up, z away) into a z-up frame: (x, y, z) -> (x, -z, y).
CAMERA_TO_ZUP: np.ndarray = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

_SHOULDER_RIGHT, _SHOULDER_LEFT, _HAND_RIGHT = 8, 4, 11
_SPINE_BASE = 0
_FEET = (15, 19, 14, 18)  # FootLeft, FootRight, AnkleLeft, AnkleRight


def camera_to_zup(xyz: npt.ArrayLike) -> np.ndarray:
    """(..., 3) camera-space points -> (..., 3) z-up points (same origin, no yaw or offset)."""
    return np.asarray(xyz, dtype=float) @ CAMERA_TO_ZUP.T


def _rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _check_body(recording: Recording, body: int, what: str) -> int:
    if not 0 <= int(body) < recording.n_bodies:
        raise InvalidParameterError(
            f"{what}={body} is not a body of the recording; valid: 0..{recording.n_bodies - 1}"
        )
    return int(body)


def _mean_valid(
    recording: Recording, body: int, joint: int, frames: slice | None = None
) -> np.ndarray:
    """(3,) camera-space mean of a joint over its valid frames (optionally within ``frames``)."""
    valid = recording.valid_joint(joint)[:, body]
    xyz = recording.xyz[:, body, joint]
    if frames is not None:
        valid, xyz = valid[frames], xyz[frames]
    if not valid.any():
        raise InvalidParameterError(
            f"body {body} has no valid samples of joint {joint} "
            f"({'the clip' if frames is None else 'the frames used'}); pick another body"
        )
    return xyz[valid].mean(axis=0)


def _first_valid(
    recording: Recording, body: int, joint: int, *, last: bool = False
) -> tuple[int, np.ndarray]:
    valid = np.flatnonzero(recording.valid_joint(joint)[:, body])
    if valid.size == 0:
        raise InvalidParameterError(f"body {body} has no valid samples of joint {joint}")
    k = int(valid[-1] if last else valid[0])
    return k, recording.xyz[k, body, joint]


def floor_height(recording: Recording, bodies: Sequence[int] | None = None) -> float:
    """Camera-space y of the floor [m]: the lowest valid foot (or ankle) over the clip.

    Args:
        recording: The recording.
        bodies: Bodies whose feet count (default: all).

    Raises:
        InvalidParameterError: No valid foot or ankle sample.
    """
    bodies = range(recording.n_bodies) if bodies is None else bodies
    lows = []
    for b in bodies:
        for j in _FEET:
            valid = recording.valid_joint(j)[:, b]
            if valid.any():
                lows.append(recording.xyz[valid, b, j, 1].min())
    if not lows:
        raise InvalidParameterError(f"bodies {list(bodies)} have no valid foot or ankle sample")
    return float(min(lows))


def levelled(recording: Recording, bodies: Sequence[int]) -> tuple[Recording, np.ndarray]:
    """The recording rotated so that ``bodies`` stand upright, and that (3, 3) rotation.

    The up direction comes from :func:`irl.data.level.estimate_up` (feet over the clip, else the
    mean spine); a recording without a valid spine is left as it is (identity). Implausible
    samples (:mod:`irl.data.plausibility`: foot glitches, swapped torso samples) are marked
    untracked first, so the up direction ignores them and the replay interpolates over them.
    """
    from irl.data.plausibility import clean_recording

    recording = clean_recording(recording)[0]
    try:
        rot = estimate_up(recording, list(bodies)).rotation
    except MjcostError:
        return recording, np.eye(3)
    return dataclasses.replace(recording, xyz=level_points(recording.xyz, rot)), rot


def facing_direction(joints_zup: np.ndarray) -> np.ndarray:
    """Horizontal unit direction a person faces, from z-up joint positions (..., 25, 3).

    forward = left x up, with left = ShoulderLeft - ShoulderRight (the subject's own left).
    """
    left = joints_zup[..., _SHOULDER_LEFT, :] - joints_zup[..., _SHOULDER_RIGHT, :]
    f = np.cross(left, (0.0, 0.0, 1.0))
    f[..., 2] = 0.0
    return f / np.maximum(np.linalg.norm(f, axis=-1, keepdims=True), 1e-12)


@dataclasses.dataclass(frozen=True)
class Placement:
    """Rigid camera -> world transform of a recording, and where the arm base stands.

    ``world = Rz(yaw) @ CAMERA_TO_ZUP @ level @ p_cam + translation``, where ``level`` turns the
    recording's estimated up direction (:func:`irl.data.level.estimate_up`, from the people's feet or
    spines) into camera +Y, so people stand upright even when the Kinect looked down at them.

    Attributes:
        yaw: Rotation about world z after the z-up conversion [rad].
        translation: (3,) [m] world offset; its z puts the recording's floor at z = 0.
        base_pos: (3,) [m] arm base (top of the pedestal) in world; z = pedestal height.
        base_yaw: Heading of the arm base's x axis [rad] (0 = world +x).
        human_xy: (2,) [m] where h stands on average (mean SpineBase), for cameras and layout.
        level: (9,) row-major (3, 3) camera-space levelling rotation (identity: none).
    """

    yaw: float
    translation: tuple[float, float, float]
    base_pos: tuple[float, float, float] = (0.0, 0.0, PEDESTAL_HEIGHT)
    base_yaw: float = 0.0
    human_xy: tuple[float, float] = FACING_HUMAN_XY
    level: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        for name, size in (("translation", 3), ("base_pos", 3), ("human_xy", 2), ("level", 9)):
            value = tuple(float(v) for v in np.asarray(getattr(self, name), dtype=float).ravel())
            if len(value) != size or not np.all(np.isfinite(value)):
                raise InvalidParameterError(
                    f"Placement.{name} must be {size} finite numbers [m], got {getattr(self, name)}"
                )
            object.__setattr__(self, name, value)
        object.__setattr__(self, "yaw", float(self.yaw))
        object.__setattr__(self, "base_yaw", float(self.base_yaw))

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) camera -> world rotation ``Rz(yaw) @ CAMERA_TO_ZUP @ level``."""
        return _rot_z(self.yaw) @ CAMERA_TO_ZUP @ np.asarray(self.level).reshape(3, 3)

    def to_world(self, xyz_cam: npt.ArrayLike) -> np.ndarray:
        """(..., 3) camera-space points [m] -> (..., 3) world points [m]."""
        return np.asarray(xyz_cam, dtype=float) @ self.rotation.T + np.asarray(self.translation)

    @classmethod
    def default(
        cls,
        recording: Recording,
        human_body: int,
        robot_body: int,
        *,
        base_xy: npt.ArrayLike = (0.0, 0.0),
        base_yaw: float = 0.0,
        base_height_offset: float = 0.0,
        shoulder_joint: int | str = _SHOULDER_RIGHT,
        at: str = "last",
    ) -> Placement:
        """The robot takes the demonstrator's place.

        The arm base goes where r's right shoulder is at r's last (``at="last"``, default) or
        first valid shoulder sample, on a
        pedestal as high as that shoulder is above the floor (lowest foot over the clip), and
        faces h: the horizontal direction from r's SpineBase to h's SpineBase (clip means) maps to
        the base heading. One rigid transform moves both people, so r's hand keeps its recorded
        distance to h.

        Args:
            recording: The recording (camera space).
            human_body: Body index of the partner h.
            robot_body: Body index of the demonstrator r.
            base_xy: (2,) [m] world position of the arm base.
            base_yaw: Heading of the arm base [rad]; h ends up in that direction.
            base_height_offset: Added to the pedestal height [m]; e.g. -0.333 puts the arm's
                shoulder joint (joint2 of the Panda) rather than its base at r's shoulder.
            shoulder_joint: Joint of r the base replaces (default ShoulderRight).
            at: ``"last"``: where r stands at the end, when its hand reaches the goal (a
                demonstrator who steps towards h keeps the goal within the arm's reach);
                ``"first"``: where r starts.

        Raises:
            InvalidParameterError: Bad body indices, or missing shoulder/spine/foot samples.
        """
        h = _check_body(recording, human_body, "human_body")
        r = _check_body(recording, robot_body, "robot_body")
        if h == r:
            raise InvalidParameterError(f"human_body and robot_body must differ, both are {h}")
        recording, level = levelled(recording, [h, r])
        floor = floor_height(recording)
        if at not in ("first", "last"):
            raise InvalidParameterError(f"at must be 'first' or 'last', got {at!r}")
        _, shoulder = _first_valid(recording, r, joint_index(shoulder_joint), last=at == "last")
        direction = camera_to_zup(
            _mean_valid(recording, h, _SPINE_BASE) - _mean_valid(recording, r, _SPINE_BASE)
        )
        yaw = float(base_yaw) - float(np.arctan2(direction[1], direction[0]))
        rot = _rot_z(yaw) @ CAMERA_TO_ZUP
        base_xy = np.asarray(base_xy, dtype=float)
        height = float(shoulder[1] - floor + base_height_offset)
        if height < 0:
            raise InvalidParameterError(
                f"base_height_offset={base_height_offset} puts the arm base {height:.3f} m "
                "below the floor"
            )
        translation = np.r_[base_xy - (rot @ shoulder)[:2], -floor]
        human = rot @ _mean_valid(recording, h, _SPINE_BASE) + translation
        return cls(
            yaw=yaw,
            translation=tuple(translation),
            base_pos=(base_xy[0], base_xy[1], height),
            base_yaw=float(base_yaw),
            human_xy=tuple(human[:2]),
            level=tuple(level.ravel()),
        )

    @classmethod
    def facing_robot(
        cls,
        recording: Recording,
        human_body: int,
        *,
        human_xy: npt.ArrayLike = FACING_HUMAN_XY,
        base_pos: npt.ArrayLike = (0.0, 0.0, PEDESTAL_HEIGHT),
        base_yaw: float | None = None,
    ) -> Placement:
        """Put h at a chosen spot, facing the arm base.

        h's mean SpineBase lands on ``human_xy`` (floor at z = 0) and h's mean facing direction
        (from its shoulders) points at the base.

        Args:
            recording: The recording (camera space).
            human_body: Body index of the partner h.
            human_xy: (2,) [m] world position of h's mean SpineBase.
            base_pos: (3,) [m] arm base position (z = pedestal height).
            base_yaw: Arm heading [rad]; default: facing h.
        """
        h = _check_body(recording, human_body, "human_body")
        recording, level = levelled(recording, [h])
        floor = floor_height(recording, [h])
        valid = (
            recording.valid_joint(_SHOULDER_LEFT)[:, h]
            & recording.valid_joint(_SHOULDER_RIGHT)[:, h]
        )
        if not valid.any():
            raise InvalidParameterError(f"body {h} has no frame with both shoulders valid")
        joints = camera_to_zup(recording.xyz[valid, h])
        f = facing_direction(joints).mean(axis=0)
        base_pos = np.asarray(base_pos, dtype=float)
        human_xy = np.asarray(human_xy, dtype=float)
        to_base = base_pos[:2] - human_xy
        if np.linalg.norm(to_base) < 1e-6:
            raise InvalidParameterError("human_xy must differ from the base position")
        yaw = float(np.arctan2(to_base[1], to_base[0]) - np.arctan2(f[1], f[0]))
        rot = _rot_z(yaw) @ CAMERA_TO_ZUP
        spine = rot @ _mean_valid(recording, h, _SPINE_BASE)
        translation = np.r_[human_xy - spine[:2], -floor]
        if base_yaw is None:
            base_yaw = float(np.arctan2(-to_base[1], -to_base[0]))
        return cls(
            yaw=yaw,
            translation=tuple(translation),
            base_pos=tuple(base_pos),
            base_yaw=float(base_yaw),
            human_xy=tuple(human_xy),
            level=tuple(level.ravel()),
        )


class Sample(enum.IntEnum):
    """How a resampled joint value was obtained (:attr:`HumanTrajectory.status`)."""

    OBSERVED = 0  #: between two adjacent valid frames (or on one)
    GAP = 1  #: interpolated across frames where the joint was not valid
    HELD = 2  #: before the first / after the last valid frame: the nearest valid value, held
    SUBSTITUTED = 3  #: the joint is never valid: its nearest valid ancestor joint's track


def interpolate_valid(
    src_times: np.ndarray, values: np.ndarray, valid: np.ndarray, times: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation of tracks using only their valid samples.

    Args:
        src_times: (F,) [s] increasing sample times.
        values: (F, J, D) sample values (anything where invalid).
        valid: (F, J) bool, which samples may be used.
        times: (T,) [s] query times.

    Returns:
        ``(out, status)``: (T, J, D) interpolated values (NaN for a track with no valid sample)
        and (T, J) int8 :class:`Sample` codes (OBSERVED, GAP or HELD; SUBSTITUTED is the
        caller's business).
    """
    times = np.atleast_1d(np.asarray(times, dtype=float))
    n_t, (_, n_j, n_d) = times.shape[0], values.shape
    out = np.full((n_t, n_j, n_d), np.nan)
    status = np.full((n_t, n_j), Sample.HELD, dtype=np.int8)
    for j in range(n_j):
        idx = np.flatnonzero(valid[:, j])
        if idx.size == 0:
            continue
        t_v = src_times[idx]
        for k in range(n_d):
            out[:, j, k] = np.interp(times, t_v, values[idx, j, k])
        inside = (times >= t_v[0]) & (times <= t_v[-1])
        # the valid samples bracketing each query: adjacent frames = observed, else a gap
        right = np.clip(np.searchsorted(t_v, times, side="left"), 0, idx.size - 1)
        left = np.clip(right - 1, 0, idx.size - 1)
        on_sample = np.isclose(t_v[right], times, rtol=0.0, atol=1e-9)
        adjacent = (idx[right] - idx[left]) <= 1
        status[inside, j] = np.where(on_sample | adjacent, Sample.OBSERVED, Sample.GAP)[inside]
    return out, status


@dataclasses.dataclass(frozen=True)
class JointTrack:
    """One joint of one body resampled onto a time grid, in the world frame.

    Attributes:
        times: (T,) [s].
        pos: (T, 3) [m] world positions.
        status: (T,) int8 :class:`Sample` codes.
    """

    times: np.ndarray
    pos: np.ndarray
    status: np.ndarray

    @property
    def observed(self) -> np.ndarray:
        """(T,) bool, samples resting on adjacent valid frames."""
        return self.status == Sample.OBSERVED


@dataclasses.dataclass(frozen=True)
class HumanTrajectory:
    """The partner h on a time grid, world frame: everything the scene's mocap bodies need.

    Attributes:
        times: (T,) [s] since the recording's first frame.
        joints: (T, 25, 3) [m] joint positions (mocap positions of ``human_<joint>``).
        status: (T, 25) int8 :class:`Sample` codes per joint.
        bones: Bone poses (T, 24, ...) for ``human_bone_<child>``.
        cylinder: Cylinder baseline (T, ...).
    """

    times: np.ndarray
    joints: np.ndarray
    status: np.ndarray
    bones: BonePoses
    cylinder: SpineCylinder

    def __len__(self) -> int:
        return int(self.times.shape[0])

    @property
    def hand(self) -> np.ndarray:
        """(T, 3) [m] h's right hand: the costmap sphere centre h(t)."""
        return self.joints[:, _HAND_RIGHT]

    @property
    def observed(self) -> np.ndarray:
        """(T, 25) bool, joint samples resting on adjacent valid frames."""
        return self.status == Sample.OBSERVED


class HumanReplay:
    """Places a recording's partner h (and demonstrator r) in the world and resamples them.

    Args:
        recording: The recording (camera space, ``recording.fps``).
        human_body: Body index of the partner h (replayed as the human model).
        robot_body: Body index of the demonstrator r (the robot takes its place); needed for
            the default placement and :meth:`robot_hand_path`.
        placement: The camera -> world transform; default :meth:`Placement.default` (requires
            ``robot_body``), else :meth:`Placement.facing_robot` when ``robot_body`` is None.
        min_tracking: Minimum Kinect tracking state of a usable sample (1: inferred or tracked;
            2: tracked only).
        ee_joint: r's end-effector joint, the default of :meth:`robot_hand_path` and
            :meth:`valid_interval` (h's costmap centre is always its HandRight).

    Raises:
        InvalidParameterError: Bad body indices, or h's right hand is never valid.
    """

    def __init__(
        self,
        recording: Recording,
        human_body: int,
        robot_body: int | None = None,
        placement: Placement | None = None,
        *,
        min_tracking: int = 1,
        ee_joint: int | str = _HAND_RIGHT,
    ) -> None:
        self.recording = recording
        self.ee_joint = joint_index(ee_joint)
        self.human_body = _check_body(recording, human_body, "human_body")
        self.robot_body = (
            None if robot_body is None else _check_body(recording, robot_body, "robot_body")
        )
        if placement is None:
            if self.robot_body is None:
                placement = Placement.facing_robot(recording, self.human_body)
            else:
                placement = Placement.default(recording, self.human_body, self.robot_body)
        self.placement = placement
        self.min_tracking = int(min_tracking)
        self._world = placement.to_world(recording.xyz)  # (F, B, 25, 3) [m], NaN where absent
        self._valid = np.stack(
            [recording.valid_joint(j, min_tracking=self.min_tracking) for j in range(N_JOINTS)],
            axis=-1,
        )  # (F, B, 25)
        if not self._valid[:, self.human_body, _HAND_RIGHT].any():
            raise InvalidParameterError(
                f"body {self.human_body} (human_body) has no valid HandRight sample with "
                f"tracking >= {self.min_tracking}: nothing to centre the costmap on"
            )

    @classmethod
    def from_demo(cls, demo: Any, placement: Placement | None = None, **kwargs: Any) -> HumanReplay:
        """Replay an :class:`irl.data.demos.TwoPersonDemo` (or anything with its ``recording``,
        ``human_body``, ``robot_body`` and ``ee_joint`` attributes); keywords as for the class."""
        kwargs.setdefault("ee_joint", demo.ee_joint)
        return cls(demo.recording, demo.human_body, demo.robot_body, placement, **kwargs)

    @property
    def times(self) -> np.ndarray:
        """(F,) [s] the recording's frame times."""
        return self.recording.times

    @property
    def duration(self) -> float:
        """Time of the last frame [s]."""
        return float(self.times[-1])

    def valid_interval(self, *, robot_joint: int | str | None = None) -> tuple[float, float]:
        """``[t0, t1]`` [s] from the first to the last frame where h's right hand is valid, and
        r's ``robot_joint`` (default ``ee_joint``) too when ``robot_body`` is set: a planner
        grid inside it holds nothing at the ends."""
        ok = self._valid[:, self.human_body, _HAND_RIGHT].copy()
        if self.robot_body is not None:
            j = self.ee_joint if robot_joint is None else joint_index(robot_joint)
            ok &= self._valid[:, self.robot_body, j]
        frames = np.flatnonzero(ok)
        if frames.size == 0:
            raise InvalidParameterError("no frame has both end effectors valid")
        return float(self.times[frames[0]]), float(self.times[frames[-1]])

    def time_grid(self, n: int, *, robot_joint: int | str | None = None) -> np.ndarray:
        """(n,) [s] evenly spaced times over :meth:`valid_interval`."""
        if n < 2:
            raise InvalidParameterError(f"a time grid needs n >= 2 points, got {n}")
        t0, t1 = self.valid_interval(robot_joint=robot_joint)
        return np.linspace(t0, t1, n)

    def world_joints(self, body: int) -> np.ndarray:
        """(F, 25, 3) [m] a body's joints at the recording's frames, world frame (NaN if absent)."""
        return self._world[:, _check_body(self.recording, body, "body")]

    def track(self, body: int, joint: int | str, times: npt.ArrayLike) -> JointTrack:
        """One joint of one body resampled onto ``times`` [s], world frame.

        Raises:
            InvalidParameterError: The joint has no valid sample in this body.
        """
        b = _check_body(self.recording, body, "body")
        j = joint_index(joint)
        times = np.atleast_1d(np.asarray(times, dtype=float))
        pos, status = interpolate_valid(
            self.times, self._world[:, b, j : j + 1], self._valid[:, b, j : j + 1], times
        )
        if np.isnan(pos).any():
            raise InvalidParameterError(f"body {b} has no valid sample of joint {joint!r}")
        return JointTrack(times=times, pos=pos[:, 0], status=status[:, 0])

    def robot_hand_path(
        self, times: npt.ArrayLike, *, joint: int | str | None = None
    ) -> np.ndarray:
        """(T, 3) [m] r's end effector (``ee_joint``, or ``joint``) in the world: the path the
        arm retargets. Interpolated between valid samples only, held beyond them (see
        :meth:`track` for the flags).

        Raises:
            InvalidParameterError: The replay has no ``robot_body``.
        """
        if self.robot_body is None:
            raise InvalidParameterError("robot_hand_path needs HumanReplay(robot_body=...)")
        return self.track(self.robot_body, self.ee_joint if joint is None else joint, times).pos

    def sample(self, times: npt.ArrayLike) -> HumanTrajectory:
        """h on a time grid: joint positions, bone poses and cylinder baseline, world frame.

        Args:
            times: (T,) [s] query times (recording time: frame k is at k / fps).
        """
        times = np.atleast_1d(np.asarray(times, dtype=float))
        if not np.all(np.isfinite(times)):
            raise InvalidParameterError("times must be finite [s]")
        h = self.human_body
        joints, status = interpolate_valid(self.times, self._world[:, h], self._valid[:, h], times)
        for j in range(N_JOINTS):  # a never-valid joint follows its nearest ancestor with data
            a = j
            while np.isnan(joints[0, a, 0]) and JOINT_PARENTS[a] >= 0:
                a = JOINT_PARENTS[a]
            if a != j:
                joints[:, j] = joints[:, a]
                status[:, j] = Sample.SUBSTITUTED
        if np.isnan(joints).any():  # SpineBase itself never valid: fall back to SpineMid, etc.
            anchor = joints[:, _HAND_RIGHT]
            missing = np.isnan(joints[..., 0])
            joints[missing] = np.broadcast_to(anchor[:, None], joints.shape)[missing]
            status[missing] = Sample.SUBSTITUTED
        return HumanTrajectory(
            times=times,
            joints=joints,
            status=status,
            bones=bone_poses(joints),
            cylinder=spine_cylinder(joints),
        )
