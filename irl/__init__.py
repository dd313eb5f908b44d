"""irl: motion-capture ingestion, feature-space MDPs, maximum-entropy IRL and radius extraction.

This package is pure NumPy/SciPy and never imports MuJoCo. The names below are its public API
(stable; see the README); everything else may change between releases. They load on first use,
so ``import irl`` stays cheap.
"""

from __future__ import annotations

from irl._exports import lazy_exports

#: Public name -> the module that defines it.
_PUBLIC = {
    # errors and the optimizers' vocabulary
    "MjcostError": "irl.errors",
    "InvalidParameterError": "irl.errors",
    "Status": "irl.status",
    # recordings in, demonstrations out
    "Recording": "irl.recording",
    "DataFormat": "irl.formats",
    "load_recordings": "irl.formats",
    "read_skeleton": "irl.ntu",
    "write_skeleton": "irl.ntu",
    "two_person_demo": "irl.demos",
    "SynthOptions": "irl.synth",
    "synth_recording": "irl.synth",
    "write_synthetic_corpus": "irl.synth",
    # learning a costmap
    "LearnConfig": "irl.learn",
    "TaskRadius": "irl.learn",
    "learn_radius": "irl.learn",
    "learn_corpus": "irl.corpus",
    "write_radii": "irl.corpus",
    "open_executor": "irl.executors",
}

__all__ = list(_PUBLIC)

__getattr__, __dir__ = lazy_exports(__name__, _PUBLIC, globals())
