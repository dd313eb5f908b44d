"""Streaming sources: the person revealed one mocap frame at a time.

A streaming planner never sees the future: it reads :class:`Frame` objects from a
:class:`FrameSource` and knows only the frames whose time has come. :class:`RecordingStream`
feeds a recorded partner h this way; a live skeleton tracker plugs in with the same small
interface, from Python::

    class MyTracker:                          # any object with these two members is a source
        rate_hz = 30.0                        # frames per second it delivers (nominal)

        def __iter__(self):                   # frames in increasing time, as they arrive
            while running:
                cam = read_kinect_joints()    # (25, 3) camera-space joints [m], NaN if absent
                yield Frame(time=now_s(), joints=placement.to_world(cam), valid=tracked)

``joints`` are the 25 Kinect joints of the person in the *world* frame (convert camera space
with :meth:`mjcost.sim.replay.Placement.to_world`), ``valid`` says which of them the tracker
reports as tracked this frame (all False when the person is not seen at all). A source ends by
stopping its iteration (the person left, the recording ended); the planner then keeps its last
estimate (see :mod:`mjcost.live.prediction`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import Protocol, runtime_checkable

import numpy as np

from irl.data.recording import N_JOINTS
from mjcost.errors import InvalidParameterError
from mjcost.sim.replay import HumanReplay

__all__ = ["HAND_JOINT", "Frame", "FrameSource", "RecordingStream"]

#: Joint the costmap sphere is centred on (h's HandRight).
HAND_JOINT = 11


@dataclasses.dataclass(frozen=True, eq=False)
class Frame:
    """One observation of the person.

    Attributes:
        time: [s] time stamp (recording time for a recording).
        joints: (25, 3) [m] world positions of the Kinect joints (anything where not valid).
        valid: (25,) bool, which joints were tracked in this frame.
    """

    time: float
    joints: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        joints = np.asarray(self.joints, dtype=float)
        valid = np.asarray(self.valid, dtype=bool)
        if joints.shape != (N_JOINTS, 3) or valid.shape != (N_JOINTS,):
            raise InvalidParameterError(
                f"Frame.joints must be ({N_JOINTS}, 3) [m] and Frame.valid ({N_JOINTS},) bool, "
                f"got {joints.shape} and {valid.shape}"
            )
        if not np.isfinite(self.time):
            raise InvalidParameterError(f"Frame.time must be finite [s], got {self.time}")
        valid = valid & np.all(np.isfinite(joints), axis=1)  # a NaN joint is never valid
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "valid", valid)
        object.__setattr__(self, "time", float(self.time))

    @property
    def hand(self) -> np.ndarray | None:
        """(3,) [m] the costmap centre (HandRight), or None when it is not tracked."""
        return self.joints[HAND_JOINT].copy() if self.valid[HAND_JOINT] else None


@runtime_checkable
class FrameSource(Protocol):
    """What a streaming planner reads: frames in increasing time at about ``rate_hz``."""

    rate_hz: float

    def __iter__(self) -> Iterator[Frame]: ...


class RecordingStream:
    """The partner h of a replayed recording as a stream of frames.

    Each frame is one recording frame, world frame, with the validity the replay uses (present,
    finite, non-zero and tracked at least ``replay.min_tracking``); nothing is interpolated, so a
    frame where h's hand is untracked arrives as such.

    Args:
        replay: The replayed recording (its ``human_body`` and placement are used).
        start_s: [s] first frame time to deliver.
        stop_s: [s] last frame time to deliver (None: to the end of the recording).
    """

    def __init__(
        self, replay: HumanReplay, *, start_s: float = 0.0, stop_s: float | None = None
    ) -> None:
        self.replay = replay
        self.rate_hz = float(replay.recording.fps)
        rec, h = replay.recording, replay.human_body
        self._joints = replay.world_joints(h)  # (F, 25, 3) [m]
        self._valid = np.stack(
            [rec.valid_joint(j, min_tracking=replay.min_tracking)[:, h] for j in range(N_JOINTS)],
            axis=-1,
        )  # (F, 25)
        times = replay.times
        stop = np.inf if stop_s is None else float(stop_s)
        self._frames = np.flatnonzero((times >= float(start_s) - 1e-9) & (times <= stop + 1e-9))

    def __len__(self) -> int:
        return int(self._frames.size)

    def __iter__(self) -> Iterator[Frame]:
        times = self.replay.times
        for f in self._frames:
            yield Frame(time=float(times[f]), joints=self._joints[f], valid=self._valid[f])
