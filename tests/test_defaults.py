"""Defaults live once: no literal default is written in two places.

The scan reads every module of both packages (AST, no import) and collects the literal defaults
of dataclass fields, of function parameters and of command-line options, keyed by their name
(with the few aliases under which one setting travels, e.g. ``[planner] clearance`` is CHOMP's
``epsilon``). Two places that give the same name the same literal are one default written
twice: one of them must refer to the other. ``DISTINCT`` lists the few settings that share a
name and a value by coincidence, not by meaning.
"""

from __future__ import annotations

import ast
import collections
from pathlib import Path

import irl
import mjcost

#: One setting under several names: task-file / CLI name <- library name.
ALIASES = {
    "n_waypoints": "waypoints",
    "epsilon": "clearance",
    "w_smooth": "smoothness_weight",
    "default_obstacle_weight": "costmap_weight",
    "n_boot": "bootstrap",
    "demos": "n_demos",
    "penetration_tolerance": "tolerance",
}
#: Values too generic to mean a shared setting.
TRIVIAL = (None, True, False, 0, 1, 0.0, 1.0, "", ())
#: Same name and value, different meaning (each entry: the places that may keep their own).
DISTINCT = {
    "fps": {"Recording.fps", "RenderConfig.fps"},  # the Kinect's rate; the video's rate
    "n_demos": {"write_synthetic_corpus(n_demos)", "DemoConfig.n_demos", "--demos"},
    "max_iter": {"ChompConfig.max_iter", "minimize(max_iter)"},  # CHOMP; the IRL minimiser
    "tol": {"solve(tol)", "_distinct(tol)"},  # an IK residual [m]; configurations apart [rad]
}


def _literal(node: ast.AST) -> tuple[object, bool]:
    try:
        value = ast.literal_eval(node)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        return None, False
    if isinstance(value, list):
        value = tuple(value)
    try:
        if any(value == t for t in TRIVIAL):
            return None, False
        hash(value)
    except TypeError:
        return None, False
    return value, True


def _defaults() -> dict[tuple[str, str], list[tuple[str, str]]]:
    """(name, repr(value)) -> [(where, label)] over both packages."""
    found: dict[tuple[str, str], list[tuple[str, str]]] = collections.defaultdict(list)

    def add(name: str, value: object, where: str, label: str) -> None:
        found[(ALIASES.get(name, name), repr(value))].append((where, label))

    for pkg in (irl, mjcost):
        root = Path(pkg.__file__).parent
        for path in sorted(root.rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            rel = f"{pkg.__name__}/{path.relative_to(root)}"
            for node in ast.walk(tree):
                if isinstance(node, ast.ClassDef):
                    for st in node.body:
                        if (
                            isinstance(st, ast.AnnAssign)
                            and st.value is not None
                            and isinstance(st.target, ast.Name)
                        ):
                            v, ok = _literal(st.value)
                            if ok:
                                label = f"{node.name}.{st.target.id}"
                                add(st.target.id, v, f"{rel}:{st.lineno}", label)
                elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    a = node.args
                    pos = a.posonlyargs + a.args
                    pairs = list(zip(pos[len(pos) - len(a.defaults) :], a.defaults, strict=True))
                    pairs += [(k, d) for k, d in zip(a.kwonlyargs, a.kw_defaults, strict=True) if d]
                    for arg, d in pairs:
                        v, ok = _literal(d)
                        if ok:
                            label = f"{node.name}({arg.arg})"
                            add(arg.arg, v, f"{rel}:{d.lineno}", label)
                elif (
                    isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "add_argument"
                ):
                    flags = [
                        a.value
                        for a in node.args
                        if isinstance(a, ast.Constant)
                        and isinstance(a.value, str)
                        and a.value.startswith("--")
                    ]
                    for kw in node.keywords:
                        if kw.arg == "default" and flags:
                            v, ok = _literal(kw.value)
                            if ok:
                                name = flags[0][2:].replace("-", "_")
                                add(name, v, f"{rel}:{kw.value.lineno}", flags[0])
    return found


def test_the_scan_sees_defaults() -> None:
    """The scan finds the library's config defaults (so an empty result cannot pass)."""
    found = _defaults()
    assert ("clearance", "0.03") in found and ("z", "0.05") in found
    assert len(found) > 100


def test_no_default_is_written_twice() -> None:
    repeated = []
    for (name, value), places in sorted(_defaults().items()):
        own = [p for p in places if p[1] not in DISTINCT.get(name, set())]
        if len(own) > 1:
            repeated.append(f"{name} = {value}: " + ", ".join(f"{w} {lbl}" for w, lbl in places))
    assert not repeated, "defaults written twice (refer to one of them):\n" + "\n".join(repeated)
