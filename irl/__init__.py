"""irl: motion-capture ingestion, feature-space MDPs, maximum-entropy IRL and radius extraction.

This package is pure NumPy/SciPy and never imports MuJoCo.
"""

__all__: list[str] = []
