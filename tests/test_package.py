"""Package-level checks: public names resolve, irl stays free of MuJoCo."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

import pytest

import irl
import irl.errors
import mjcost


def _modules(pkg) -> list[str]:
    """The package and every module below it, sub-packages included."""
    return [pkg.__name__] + [
        m.name
        for m in pkgutil.walk_packages(pkg.__path__, prefix=pkg.__name__ + ".")
        if not m.name.endswith("__main__")
    ]


@pytest.mark.parametrize("name", _modules(irl) + _modules(mjcost))
def test_all_names_resolve(name: str) -> None:
    """Every name listed in a module's __all__ exists (mink once shipped a stale __all__)."""
    module = importlib.import_module(name)
    for attr in getattr(module, "__all__", []):
        assert hasattr(module, attr), f"{name}.__all__ lists {attr!r}, which is not defined"


def test_irl_never_imports_mujoco() -> None:
    """irl is the pure numpy/scipy layer: importing all of it must not pull in mujoco."""
    code = (
        "import sys, pkgutil, importlib, irl\n"
        "for m in pkgutil.walk_packages(irl.__path__, 'irl.'): importlib.import_module(m.name)\n"
        "print('mujoco' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_models_found_as_package_resources() -> None:
    """The MJCF folder ships inside the package, so an installed wheel finds it."""
    import importlib.resources as resources

    names = {p.name for p in resources.files("mjcost.models").iterdir()}
    assert any(n.endswith(".xml") for n in names), names


def test_one_error_hierarchy() -> None:
    """Every exception class either package defines derives from the one root, MjcostError."""
    from irl.errors import MjcostError

    found = []
    for name in _modules(irl) + _modules(mjcost):
        module = importlib.import_module(name)
        for obj in vars(module).values():
            if (
                isinstance(obj, type)
                and issubclass(obj, BaseException)
                and obj.__module__ == module.__name__
                and not obj.__name__.startswith("_")  # private control flow never escapes
            ):
                found.append(obj)
                assert issubclass(obj, MjcostError), f"{name}.{obj.__name__} is not a MjcostError"
    assert len(found) >= 10, found  # the walk really saw both packages' errors
    from mjcost import errors

    assert errors.MjcostError is MjcostError
    assert errors.InvalidParameterError is irl.errors.InvalidParameterError


def test_one_status_vocabulary() -> None:
    """ME-IRL and CHOMP share one Status enum and one iteration-log base."""
    from irl import status
    from irl.model import optimize
    from mjcost.plan import chomp, chomp_types

    assert not any(
        isinstance(v, type) and issubclass(v, __import__("enum").Enum) and v.__name__ == "Status"
        for m in (optimize, chomp, chomp_types)
        for v in vars(m).values()
        if getattr(v, "__module__", "") == m.__name__
    )
    assert issubclass(chomp.ChompIterLog, status.IterLog)


def test_public_api_loads_lazily_and_new_task_uses_only_it() -> None:
    """``irl`` and ``mjcost`` export what a user scripts with, without importing MuJoCo, and
    examples/new_task.py needs nothing else."""
    import ast
    from pathlib import Path

    code = (
        "import sys, irl, mjcost\n"
        "print('mujoco' in sys.modules, len(irl.__all__), len(mjcost.__all__))\n"
        "for p in (irl, mjcost):\n"
        "    [getattr(p, n) for n in p.__all__]\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    lazy, n_irl, n_mjcost = out.stdout.split()
    assert lazy == "False" and int(n_irl) >= 10 and int(n_mjcost) >= 10
    example = Path(__file__).resolve().parents[1] / "examples" / "new_task.py"
    nodes = list(ast.walk(ast.parse(example.read_text(encoding="utf-8"))))
    modules = {n.module for n in nodes if isinstance(n, ast.ImportFrom) and n.module} | {
        a.name for n in nodes if isinstance(n, ast.Import) for a in n.names
    }
    ours = {m for m in modules if m.split(".")[0] in ("irl", "mjcost")}
    assert ours == {"irl", "mjcost"}, ours
