"""Synthetic two-person NTU recordings with a known kept distance (ground truth for tests).

A demonstrator r walks towards a partner h and moves the right hand from a rest pose to the
partner's right hand, stops at a chosen distance ``radius_m`` from it and hovers there (never
closer), while the partner's hand moves a little. Everything else is randomised so a learner
cannot lean on quirks of the generator: body heights, where the pair stands and at which angle
to the camera, start distance, walking and reaching schedules (speeds, durations 40-120
frames), approach direction (azimuth and elevation around the partner's hand), hover
behaviour, which body comes first in the file, bodyIDs, sensor jitter, inferred and untracked
joints, dropped frames and, occasionally, a spurious detection of 3-30 frames.

:class:`SynthOptions` adds the properties of real Kinect capture (all off by default, so the
default corpus is the clean one of ``make demo``; :meth:`SynthOptions.messy` turns them on):
per-demonstrator spread of the kept distance (``R + |N(0, spread)|``), a share of
demonstrations that come much closer (0.5-0.8 R), jittery spurious bodies (a standing figure
1-2 m behind the pair for a contiguous 12-40 frames, jittering 1 cm per frame), teleporting
spurious bodies (jumping metres in about 8 % of their frames) and a tilted camera. Radii are
arbitrary floats (nothing snaps them to a grid). Layouts are drawn once; the only redraws are
physically impossible ones (a hand out of its arm's reach), never to satisfy a rule of the
learner (such as "r's hand moves more than h's").

Coordinates follow Kinect v2 camera space: metres, +Y up, +Z away from the sensor, 30 Hz.

One import for the generator's names, each defined in the module of its concept:

* :mod:`irl.data.synth_options`: :class:`SynthOptions`, which properties of real capture to add;
* :mod:`irl.data.synth_body`: the people's skeletons (template, lean, step, two-bone IK arms),
  :func:`standing_pose`, :data:`BODY_HEIGHT`;
* :mod:`irl.data.synth_layout`: one demonstration's motion (layout, walk, reach, hover) and
  :func:`keep_away`;
* :mod:`irl.data.synth_sensor`: the sensor's effects (jitter, foot glitches, :func:`tilt_rotation`,
  inferred, untracked and dropped samples, the other NTU fields);
* :mod:`irl.data.synth_spurious`: spurious detections (short, jittering, teleporting);
* :mod:`irl.data.synth_names`: :func:`synth_name`, NTU names and Kinect bodyIDs;
* :mod:`irl.data.synth_demo`: :func:`synth_recording`, one recording assembled from the above;
* :mod:`irl.data.synth_corpus`: :func:`write_synthetic_corpus`, a corpus on disk in any format
  (:mod:`irl.data.synth_formats` records it as C3D, BVH or ROS 2 bags);
* :mod:`irl.data.synth_reach`: :func:`reach_recording`, a scripted scene for tests and examples.
"""

from __future__ import annotations

# Explicit re-exports (``X as X``, so no ``__all__``): each name is documented once, in its own
# module; with ``__all__`` the API reference would render every object a second time here.
# ruff: noqa: PLC0414
from irl.data.recording import ROLE_DEMONSTRATOR as ROLE_DEMONSTRATOR
from irl.data.recording import ROLE_PARTNER as ROLE_PARTNER
from irl.data.recording import ROLE_SPURIOUS as ROLE_SPURIOUS
from irl.data.synth_body import BODY_HEIGHT as BODY_HEIGHT
from irl.data.synth_body import standing_pose as standing_pose
from irl.data.synth_corpus import write_synthetic_corpus as write_synthetic_corpus
from irl.data.synth_demo import synth_recording as synth_recording
from irl.data.synth_layout import keep_away as keep_away
from irl.data.synth_names import synth_name as synth_name
from irl.data.synth_options import SynthOptions as SynthOptions
from irl.data.synth_reach import reach_recording as reach_recording
from irl.data.synth_sensor import tilt_rotation as tilt_rotation
from irl.data.synth_spurious import _standing as _standing  # tests/irl/test_formats.py
