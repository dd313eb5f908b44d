"""The import direction between the stages (see ARCHITECTURE.md): each stage imports only the
stages below it, and irl never imports mjcost (nor MuJoCo: ``test_package``)."""

from __future__ import annotations

import ast
from pathlib import Path

import irl
import mjcost

#: Stage -> the stages it may import (besides itself). A module directly in a package
#: (``irl/errors.py``, ``mjcost/errors.py``) is its own stage.
_IRL_BASE = {
    "irl.errors",
    "irl.status",
    "irl.io",
    "irl.executors",
    "irl.ranges",
    "irl.cache",
    "irl._exports",
    "irl._dask_preload",
}
ALLOWED: dict[str, set[str]] = {
    "irl.errors": set(),
    "irl.status": set(),
    "irl.io": set(),
    "irl.executors": {"irl.errors", "irl._dask_preload"},
    "irl.ranges": {"irl.errors"},
    "irl.cache": {"irl.io"},
    "irl._dask_preload": set(),
    "irl._exports": set(),
    "irl": {"irl._exports"},  # the public names, loaded lazily
    "irl.data": _IRL_BASE,
    "irl.model": _IRL_BASE,
    "irl.costmap": _IRL_BASE | {"irl.data", "irl.model"},
}
_IRL = set(ALLOWED)
ALLOWED |= {
    "mjcost.errors": {"irl.errors"},
    "mjcost.sim": _IRL | {"mjcost.errors"},
    "mjcost.plan": _IRL | {"mjcost.errors", "mjcost.sim"},
    "mjcost.check": _IRL | {"mjcost.errors", "mjcost.sim", "mjcost.plan"},
    "mjcost.live": _IRL | {"mjcost.errors", "mjcost.sim", "mjcost.plan", "mjcost.check"},
    "mjcost.app": _IRL
    | {"mjcost.errors", "mjcost.sim", "mjcost.plan", "mjcost.check", "mjcost.live"},
    "mjcost.__main__": {"mjcost.app"},
    "mjcost": {"mjcost.check", "irl._exports"},  # the GL backend: before MuJoCo is imported
}


def _stage(module: str) -> str | None:
    """The stage of a dotted module name (None outside the two packages)."""
    parts = module.split(".")
    if parts[0] not in ("irl", "mjcost"):
        return None
    return ".".join(parts[:2]) if len(parts) > 1 else parts[0]


def _imports() -> list[tuple[str, str, str]]:
    """(file, importing stage, imported stage) for every import in both packages."""
    out = []
    for pkg in (irl, mjcost):
        root = Path(pkg.__file__).parent
        for path in sorted(root.rglob("*.py")):
            rel = path.relative_to(root.parent)
            parts = list(rel.with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            src = _stage(".".join(parts))
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    names = (
                        [node.module]
                        if node.module.count(".")
                        else [f"{node.module}.{a.name}" for a in node.names]
                    )
                elif isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                else:
                    continue
                for name in names:
                    dst = _stage(name)
                    if dst is not None and dst != src and src is not None:
                        out.append((str(rel), src, dst))
    return out


def test_every_module_is_in_a_stage() -> None:
    stages = {src for _, src, _ in _imports()} | {dst for _, _, dst in _imports()}
    assert stages <= set(ALLOWED), sorted(stages - set(ALLOWED))
    assert {"irl.data", "irl.model", "irl.costmap", "mjcost.sim", "mjcost.app"} <= stages


def test_stages_import_only_the_stages_below() -> None:
    wrong = [f"{f}: {src} imports {dst}" for f, src, dst in _imports() if dst not in ALLOWED[src]]
    assert not wrong, "\n".join(wrong)
