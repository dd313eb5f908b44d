"""The options of the synthetic generator: which properties of real capture it adds.

:class:`SynthOptions` is validated on construction; all off is the clean corpus of ``make demo``
and :meth:`SynthOptions.messy` turns on what real Kinect capture shows. Where each option takes
effect: the kept distance here (:meth:`SynthOptions.kept_distance`), the camera's geometry here
(:meth:`SynthOptions.camera_geometry`), the lean in :mod:`irl.data.synth_layout`, foot glitches and
tilt in :mod:`irl.data.synth_sensor`, spurious bodies in :mod:`irl.data.synth_spurious`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irl.data.recording import NtuName
from irl.errors import InvalidParameterError


@dataclasses.dataclass(frozen=True)
class SynthOptions:
    """Properties of real capture that the generator can add (all off: the clean corpus).

    Attributes:
        spread_m: [m] per-demonstrator spread: each keeps ``R + |N(0, spread_m)|``.
        p_closer: Share of demonstrations that come much closer, to U(0.5, 0.8) R.
        p_jitter_spurious: Probability per recording of a standing figure 1-2 m behind the pair,
            present for a contiguous 12-40 frames, jittering 1 cm per frame.
        p_teleport_spurious: Probability per recording of a body that jumps metres between
            frames (in about 8 % of its frames) while present in most of the clip.
        tilt_deg: (low, high) [deg] camera pitch per recording (the Kinect looks down), plus a
            roll of N(0, 2 deg) when high > 0; (0, 0) for a level camera.
        camera_pitch_deg: (mean, sd) [deg] pitch **per camera** instead: every recording of one
            setup and camera (the NTU name's S and C) gets the same pitch N(mean, sd), roll
            N(0, 2 deg) and floor height, drawn from ``camera_seed`` and the camera alone, as a
            camera that does not move within a setup; (0, 0): off. Overrides ``tilt_deg``.
        camera_seed: Seed of the per-camera geometry.
        foot_glitch: Probability per actor and frame that a foot or ankle sample jumps 0.15-0.5 m
            for 1-3 frames (real Kinect files: 10-36 of 62-79 transitions have a foot or ankle
            faster than 4 m/s), with 1 cm of extra jitter on the feet; 0: off.
        lean_deg: [deg] both people lean in towards each other by up to this much during the
            reach (0: the demonstrator alone, by up to 0.15 rad, as before).
    """

    spread_m: float = 0.0
    p_closer: float = 0.0
    p_jitter_spurious: float = 0.0
    p_teleport_spurious: float = 0.0
    tilt_deg: tuple[float, float] = (0.0, 0.0)
    camera_pitch_deg: tuple[float, float] = (0.0, 0.0)
    camera_seed: int = 0
    foot_glitch: float = 0.0
    lean_deg: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.spread_m <= 0.2:
            raise InvalidParameterError(f"spread_m must be in [0, 0.2] m, got {self.spread_m}")
        for name in ("p_closer", "p_jitter_spurious", "p_teleport_spurious"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InvalidParameterError(f"{name} must be in [0, 1], got {v}")
        lo, hi = (float(v) for v in self.tilt_deg)
        if not 0.0 <= lo <= hi <= 45.0:
            raise InvalidParameterError(
                f"tilt_deg must be (low, high) with 0 <= low <= high <= 45 deg, got {self.tilt_deg}"
            )
        object.__setattr__(self, "tilt_deg", (lo, hi))
        mean, sd = (float(v) for v in self.camera_pitch_deg)
        if not (0.0 <= mean <= 40.0 and 0.0 <= sd <= 10.0):
            raise InvalidParameterError(
                f"camera_pitch_deg must be (mean, sd) with 0 <= mean <= 40 and 0 <= sd <= 10 deg, "
                f"got {self.camera_pitch_deg}"
            )
        object.__setattr__(self, "camera_pitch_deg", (mean, sd))
        if not 0.0 <= self.foot_glitch <= 0.5:
            raise InvalidParameterError(f"foot_glitch must be in [0, 0.5], got {self.foot_glitch}")
        if not 0.0 <= self.lean_deg <= 20.0:
            raise InvalidParameterError(f"lean_deg must be in [0, 20] deg, got {self.lean_deg}")

    def camera_geometry(self, name: NtuName) -> tuple[float, float, float] | None:
        """(pitch [rad], roll [rad], floor height [m]) of a recording's camera, or None (off)."""
        mean, sd = self.camera_pitch_deg
        if mean <= 0.0:
            return None
        g = np.random.default_rng([int(self.camera_seed), 23, name.setup, name.camera])
        pitch = float(np.clip(g.normal(mean, sd), 0.0, 45.0))
        return (
            np.deg2rad(pitch),
            np.deg2rad(float(g.normal(0.0, 2.0))),
            float(g.uniform(-1.0, -0.65)),
        )

    @classmethod
    def messy(cls) -> SynthOptions:
        """Every property of real capture at the strength the issue reports seeing."""
        return cls(
            spread_m=0.025,
            p_closer=0.05,
            p_jitter_spurious=1.0,
            p_teleport_spurious=0.25,
            tilt_deg=(10.0, 25.0),
        )

    def kept_distance(self, radius_m: float, rng: np.random.Generator) -> float:
        """[m] the distance one demonstrator keeps for a task radius ``radius_m``."""
        r = float(radius_m)
        if self.p_closer and rng.random() < self.p_closer:
            return r * float(rng.uniform(0.5, 0.8))
        if self.spread_m:
            r += abs(float(rng.normal(0.0, self.spread_m)))
        return min(r, 1.0)
