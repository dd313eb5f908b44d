"""Parameters of playback, validation and rendering (no MuJoCo import: the CLI and the task
files read their defaults and choices before a rendering backend is chosen)."""

from __future__ import annotations

import dataclasses

import numpy as np

from mjcost.errors import InvalidParameterError

__all__ = ["CAMERAS", "INTERPOLATIONS", "VALIDATION_MODES", "RenderConfig", "ValidationConfig"]

#: Cameras of the built-in scene; the first is the default.
CAMERAS = ("front", "side", "top")
#: How the arm moves between waypoints in playback; the first is the default.
INTERPOLATIONS = ("cubic", "linear")
#: How validation moves the arm (:attr:`ValidationConfig.mode`); the first is the default.
VALIDATION_MODES = ("auto", "dynamic", "kinematic")


@dataclasses.dataclass(frozen=True)
class RenderConfig:
    """What the video looks like.

    Attributes:
        camera: Scene camera (``front``, ``side`` or ``top``).
        width: Width of one panel [px] (even: yuv420p).
        height: Height [px] (even).
        fps: Frames per second; the video has ``round(duration * fps)`` frames.
        shadows: Render shadows (about 3.5x slower with Mesa).
        interpolation: ``"cubic"`` or ``"linear"`` between waypoints.
        labels: Draw each panel's name, time and clearance.
        contact_sheet_frames: Frames in the contact sheet (0: no sheet).
        quality: imageio-ffmpeg quality 1..10 (H.264 CRF = 51 (1 - quality / 10)).
        preset: x264 speed preset (``veryfast`` keeps encoding well below rendering cost).
    """

    camera: str = CAMERAS[0]
    width: int = 640
    height: int = 480
    fps: float = 30.0
    shadows: bool = False
    interpolation: str = INTERPOLATIONS[0]
    labels: bool = True
    contact_sheet_frames: int = 12
    quality: float = 6.0
    preset: str = "veryfast"

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (isinstance(v, (int, np.integer)) and v >= 16 and v % 2 == 0):
                raise InvalidParameterError(
                    f"RenderConfig.{name} must be an even integer >= 16 [px] (H.264 yuv420p "
                    f"needs even sizes), got {v!r}"
                )
        if not (np.isfinite(self.fps) and 0 < self.fps <= 240):
            raise InvalidParameterError(f"RenderConfig.fps must be in (0, 240], got {self.fps}")
        if self.interpolation not in INTERPOLATIONS:
            raise InvalidParameterError(
                f"unknown interpolation {self.interpolation!r}; valid choices: "
                + ", ".join(INTERPOLATIONS)
            )
        if self.contact_sheet_frames < 0:
            raise InvalidParameterError("RenderConfig.contact_sheet_frames must be >= 0")
        if not 1 <= self.quality <= 10:
            raise InvalidParameterError(
                f"RenderConfig.quality must be in 1..10, got {self.quality}"
            )


@dataclasses.dataclass(frozen=True)
class ValidationConfig:
    """How to play a trajectory back.

    Attributes:
        interpolation: ``"cubic"`` (clamped spline through the waypoints) or ``"linear"``.
        penetration_tolerance: [m] largest simulated penetration that still passes.
        max_timestep: [s] longest simulation step (None: the model's ``opt.timestep``).
        mode: ``"dynamic"`` (``mj_step`` with position servos), ``"kinematic"``
            (``qpos = q_ref``, ``mj_forward``) or ``"auto"`` (dynamic when every planned joint
            has a position actuator).
        velocity_feedforward: Command ``ctrl = q_ref + (kv / kp) q_ref'`` so a damped position
            servo (force ``kp (ctrl - q) - kv q'``) acts as PD tracking of position and velocity
            instead of lagging ``kv / kp`` seconds behind (0.1 s for the built-in arm).
    """

    interpolation: str = INTERPOLATIONS[0]
    penetration_tolerance: float = 0.005
    max_timestep: float | None = None
    mode: str = VALIDATION_MODES[0]
    velocity_feedforward: bool = True

    def __post_init__(self) -> None:
        if self.interpolation not in INTERPOLATIONS:
            raise InvalidParameterError(
                f"unknown interpolation {self.interpolation!r}; valid choices: "
                + ", ".join(INTERPOLATIONS)
            )
        if self.mode not in VALIDATION_MODES:
            raise InvalidParameterError(
                f"unknown validation mode {self.mode!r}; valid choices: {', '.join(VALIDATION_MODES)}"
            )
        if not (np.isfinite(self.penetration_tolerance) and self.penetration_tolerance >= 0):
            raise InvalidParameterError(
                f"penetration_tolerance must be >= 0 [m], got {self.penetration_tolerance}"
            )
        if self.max_timestep is not None and not (
            np.isfinite(self.max_timestep) and self.max_timestep > 0
        ):
            raise InvalidParameterError(f"max_timestep must be > 0 [s], got {self.max_timestep}")
