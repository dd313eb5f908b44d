"""A Dask worker plugin that imports modules when a worker starts (only imported with Dask)."""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from typing import Any

from distributed.diagnostics.plugin import WorkerPlugin

__all__ = ["ImportModules"]


class ImportModules(WorkerPlugin):
    """Import ``modules`` on every worker, those running and those that join or restart later,
    so a worker's first task does not pay for them (MuJoCo, SciPy, Numba's cached kernels...).

    Args:
        modules: Dotted module names.
    """

    name = "mjcost-import-modules"

    def __init__(self, modules: Sequence[str]) -> None:
        self.modules = tuple(modules)

    def setup(self, worker: Any) -> None:
        for m in self.modules:
            importlib.import_module(m)
