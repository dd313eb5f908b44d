"""The import direction between the stages (see ARCHITECTURE.md): each stage imports only the
stages below it, irl never imports mjcost (nor MuJoCo: ``test_package``), and no module imports
itself through others (no import circles)."""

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


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of both packages (a package is its
    ``__init__``)."""
    mods: dict[str, Path] = {}
    for pkg in (irl, mjcost):
        root = Path(pkg.__file__).parent
        for path in sorted(root.rglob("*.py")):
            parts = list(path.relative_to(root.parent).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            mods[".".join(parts)] = path
    return mods


def import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports: every import statement counts, at module level,
    inside functions and under ``TYPE_CHECKING`` (a lazy import does not excuse a circle).
    ``from pkg import name`` is an import of ``pkg.name`` when that is a module, else of ``pkg``."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [
                    f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in mods else node.module
                    for a in node.names
                ]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                while name and name not in mods:  # a name inside a module: that module
                    name = name.rpartition(".")[0]
                if name and name != mod:
                    graph[mod].add(name)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``graph``: its strongly connected components of more than one
    module (Tarjan's algorithm, iterative), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, edges = work[-1]
            nxt = next(edges, None)
            if nxt is not None:
                if nxt not in index:
                    index[nxt] = low[nxt] = len(index)
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(graph[nxt]))))
                elif nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    comp.append(member)
                    if member == node:
                        break
                if len(comp) > 1:
                    found.append(sorted(comp))
    return found


def test_the_cycle_finder_finds_circles() -> None:
    """It must be able to fail: two- and three-module circles, and none in a chain."""
    assert cycles({"a": {"b"}, "b": {"a"}, "c": {"a"}}) == [["a", "b"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_the_graph_counts_every_import() -> None:
    """Lazy and TYPE_CHECKING imports are edges too (known ones of the packages)."""
    graph = import_graph()
    assert "irl.data.corpus" in graph["irl.costmap.corpus"]  # module level
    assert "mjcost.app.batch" in graph["mjcost.app.runner"]  # inside a function
    assert "mjcost.sim.scene" in graph["mjcost.plan.person"]  # under TYPE_CHECKING


def test_no_import_circles() -> None:
    """No two modules import each other, directly or through others: a shared thing gets its
    own home both import."""
    graph = import_graph()
    found = cycles(graph)
    lines = [
        " <-> ".join(c)
        + ": "
        + "; ".join(f"{a} -> {b}" for a in c for b in sorted(graph[a] & set(c)))
        for c in found
    ]
    assert not found, "\n".join(lines)
