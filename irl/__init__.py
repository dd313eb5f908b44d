"""irl: motion-capture ingestion, feature-space MDPs, maximum-entropy IRL and radius extraction.

This package is pure NumPy/SciPy and never imports MuJoCo. The names below are its public API
(stable; see the API reference, docs/api/); everything else may change between releases. They
load on first use, so ``import irl`` stays cheap.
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
    "Recording": "irl.data.recording",
    "DataFormat": "irl.data.formats",
    "load_recordings": "irl.data.corpus",
    "read_skeleton": "irl.data.ntu",
    "write_skeleton": "irl.data.ntu",
    "two_person_demo": "irl.data.demos",
    "SynthOptions": "irl.data.synth_options",
    "synth_recording": "irl.data.synth_demo",
    "write_synthetic_corpus": "irl.data.synth_corpus",
    # learning a costmap
    "LearnConfig": "irl.costmap.learn",
    "TaskRadius": "irl.costmap.learn",
    "learn_radius": "irl.costmap.learn",
    "learn_corpus": "irl.costmap.corpus",
    "write_radii": "irl.costmap.corpus",
    "open_executor": "irl.executors",
}

__all__ = list(_PUBLIC)

__getattr__, __dir__ = lazy_exports(__name__, _PUBLIC, globals())
