"""Predicting the person's hand from the frames seen so far, with an uncertainty that grows.

The streaming planner needs the costmap sphere at future times it cannot observe.
:class:`HandPredictor` keeps the recent valid hand samples of a :class:`mjcost.live.source.Frame`
stream and extrapolates them:

* velocity: least-squares line through the valid samples of the last ``window_s`` seconds
  (noise-robust), the position estimate being that line at the last valid sample;
* motion model (:data:`MODELS`): ``"hold"`` (the hand stays: the naive baseline),
  ``"constant_velocity"``, or ``"damped_velocity"`` (default: the velocity decays with time
  constant ``damping_s``, so a hand that is stopping is not flung metres ahead);
* uncertainty: the sphere is inflated by ``sigma(s) = min(sigma_max, sigma0 + rate * s)`` where
  ``s`` is the time since the last valid hand sample plus the look-ahead (capped at the
  horizon). Frames with the hand untracked therefore hold the last estimate and inflate it; after
  ``lost_after_s`` without a sample the velocity is dropped (the person is assumed to stay where
  last seen: the conservative choice when someone leaves the scene). When the source ends (a
  recording's last frame), the person is taken to stay as last seen, with the inflation of a
  fresh sample;
* speed: the estimated velocity is part of the :class:`Prediction`; the planner adds
  ``reaction_s`` x its component towards the arm (:mod:`mjcost.live.receding`), since any
  velocity estimate lags a hand that starts a reach.

The defaults (5 mm + 0.15 m/s) cover 92-95 % of the damped model's errors up to 0.5 s ahead and
79 % at 1 s on the clean and messy recordings of ``benchmarks/bench_stream.py``, which prints the
table; :func:`prediction_errors` measures them on any recordings.
"""

from __future__ import annotations

import collections
import dataclasses
import enum
from collections.abc import Iterable, Sequence

import numpy as np
import numpy.typing as npt

from mjcost.errors import InvalidParameterError
from mjcost.live.source import Frame

__all__ = [
    "MODELS",
    "HandPredictor",
    "Prediction",
    "PredictorConfig",
    "Track",
    "prediction_errors",
]

#: Values of :attr:`PredictorConfig.model`.
MODELS = ("hold", "constant_velocity", "damped_velocity")


class Track(enum.Enum):
    """What the predictor knows about the hand at a frame."""

    OBSERVED = "the hand was tracked in this frame"
    HELD = "the hand is untracked: last estimate held and inflated"
    LOST = "no hand sample for longer than lost_after_s: held where last seen, no velocity"
    ENDED = "the stream ended: last estimate held and inflated"
    NONE = "no hand sample yet"


@dataclasses.dataclass(frozen=True)
class PredictorConfig:
    """How the hand is extrapolated.

    Attributes:
        model: One of :data:`MODELS`.
        window_s: [s] velocity fit window.
        damping_s: [s] velocity decay time constant of ``"damped_velocity"``.
        sigma0_m: [m] inflation at zero look-ahead (sensor noise, one frame of latency).
        sigma_rate_m_s: [m/s] inflation growth per second since the last sample.
        sigma_max_m: [m] largest inflation.
        lost_after_s: [s] without a hand sample for this long, the velocity is dropped.
        reaction_s: [s] the hand's speed towards the arm times this is added to the inflation
            at every look-ahead and to the committed check's margin: the way a hand covers
            while the arm notices it and gets out of the way (the speed term of
            speed-and-separation monitoring, ISO/TS 15066). A velocity estimate lags a hand that
            starts to move; this term keeps the arm out of reach of one already moving.
    """

    model: str = "damped_velocity"
    window_s: float = 0.2
    damping_s: float = 0.3
    sigma0_m: float = 0.005
    sigma_rate_m_s: float = 0.15
    sigma_max_m: float = 0.1
    lost_after_s: float = 0.5
    reaction_s: float = 0.2

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise InvalidParameterError(
                f"unknown prediction model {self.model!r}; valid choices: {', '.join(MODELS)}"
            )
        for name in ("window_s", "damping_s", "lost_after_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InvalidParameterError(f"PredictorConfig.{name} must be > 0 [s], got {v}")
        for name in ("sigma0_m", "sigma_rate_m_s", "sigma_max_m", "reaction_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidParameterError(f"PredictorConfig.{name} must be >= 0, got {v}")


@dataclasses.dataclass(frozen=True, eq=False)
class Prediction:
    """The hand at future times.

    Attributes:
        times: (n,) [s] absolute query times.
        centres: (n, 3) [m] predicted sphere centres.
        inflation: (n,) [m] added to the costmap radius.
        track: What the estimate rests on.
        velocity: (3,) [m/s] the hand's estimated velocity (zero when held or lost).
    """

    times: np.ndarray
    centres: np.ndarray
    inflation: np.ndarray
    track: Track
    velocity: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))


class HandPredictor:
    """Extrapolates the hand of a frame stream (see the module docstring).

    Args:
        config: Motion and uncertainty model.
    """

    def __init__(self, config: PredictorConfig | None = None) -> None:
        self.config = PredictorConfig() if config is None else config
        self._samples: collections.deque[tuple[float, np.ndarray]] = collections.deque()
        self._now = -np.inf
        self._ended = False
        self.track = Track.NONE

    @property
    def has_estimate(self) -> bool:
        """Whether any hand sample has been seen."""
        return bool(self._samples)

    def update(self, frame: Frame) -> Track:
        """Take one frame (frames must come in increasing time)."""
        if frame.time < self._now:
            raise InvalidParameterError(
                f"frames must come in increasing time: {frame.time} s after {self._now} s"
            )
        self._now = frame.time
        hand = frame.hand
        if hand is not None:
            self._samples.append((frame.time, hand))
            while self._samples[0][0] < frame.time - self.config.window_s - 1e-9:
                self._samples.popleft()
            self.track = Track.OBSERVED
        elif self._samples:
            late = frame.time - self._samples[-1][0] > self.config.lost_after_s
            self.track = Track.LOST if late else Track.HELD
        return self.track

    def end(self) -> None:
        """The stream has ended: from now on the last estimate is held."""
        self._ended = True
        if self._samples:
            self.track = Track.ENDED

    def _fit(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(t_last, position, velocity) of the line through the window's samples."""
        t = np.array([s[0] for s in self._samples])
        p = np.array([s[1] for s in self._samples])  # (k, 3)
        t_last = float(t[-1])
        if len(t) < 2 or self.config.model == "hold":
            return t_last, p[-1], np.zeros(3)
        x = t - t_last
        xm, pm = x.mean(), p.mean(axis=0)
        var = float(np.sum((x - xm) ** 2))
        v = ((x - xm) @ (p - pm)) / var
        return t_last, pm - v * xm, v

    def predict(self, now: float, times: npt.ArrayLike, horizon_s: float) -> Prediction:
        """The sphere centre and inflation at absolute ``times`` [s], as known at ``now``.

        Look-ahead beyond ``now + horizon_s`` is held at the horizon.

        Raises:
            InvalidParameterError: No hand sample has been seen yet.
        """
        times = np.atleast_1d(np.asarray(times, dtype=float))
        if not self._samples:
            raise InvalidParameterError("no valid hand sample yet: nothing to predict from")
        cfg = self.config
        t_last, p, v = self._fit()
        stale = now - t_last
        if stale > cfg.lost_after_s or self._ended:
            v = np.zeros(3)
        if self._ended:  # the source stopped: the person is taken to stay as last seen
            t_last, stale = now, 0.0
        s = np.clip(times - t_last, 0.0, max(stale, 0.0) + horizon_s)  # (n,) [s]
        if cfg.model == "damped_velocity":
            reach = cfg.damping_s * (1.0 - np.exp(-s / cfg.damping_s))
        else:
            reach = s
        centres = p + reach[:, None] * v
        inflation = np.minimum(cfg.sigma_max_m, cfg.sigma0_m + cfg.sigma_rate_m_s * s)
        return Prediction(
            times=times, centres=centres, inflation=inflation, track=self.track, velocity=v
        )


def prediction_errors(
    streams: Iterable[Sequence[Frame] | Iterable[Frame]],
    lookaheads_s: Sequence[float],
    config: PredictorConfig | None = None,
    *,
    horizon_s: float = 1.0,
) -> dict[float, np.ndarray]:
    """Measure the hand prediction error on recorded streams.

    At every frame with an estimate, the hand is predicted ``lookahead`` seconds ahead and
    compared with the frame observed then (where the hand is tracked).

    Args:
        streams: Frame streams (e.g. :class:`mjcost.live.source.RecordingStream`).
        lookaheads_s: [s] look-ahead times (rounded to whole frames of each stream).
        config: The predictor.
        horizon_s: [s] prediction horizon.

    Returns:
        Look-ahead -> (k,) [m] errors, with the inflation at that look-ahead available as
        ``config.sigma0_m + config.sigma_rate_m_s * lookahead`` (when the hand is tracked).
    """
    cfg = PredictorConfig() if config is None else config
    out: dict[float, list[float]] = {float(a): [] for a in lookaheads_s}
    for stream in streams:
        frames = list(stream)
        if len(frames) < 2:
            continue
        times = np.array([f.time for f in frames])
        dt = float(np.median(np.diff(times)))
        pred = HandPredictor(cfg)
        for k, frame in enumerate(frames):
            pred.update(frame)
            if not pred.has_estimate:
                continue
            for a, errors in out.items():
                j = k + int(round(a / dt))
                if j >= len(frames) or frames[j].hand is None:
                    continue
                c = pred.predict(frame.time, [frames[j].time], horizon_s).centres[0]
                errors.append(float(np.linalg.norm(c - frames[j].hand)))
    return {a: np.asarray(v) for a, v in out.items()}
