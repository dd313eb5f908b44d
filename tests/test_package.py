"""Package-level checks: public names resolve, irl stays free of MuJoCo."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

import pytest

import irl
import mjcost


def _modules(pkg) -> list[str]:
    return [pkg.__name__] + [
        f"{pkg.__name__}.{m.name}"
        for m in pkgutil.iter_modules(pkg.__path__)
        if m.name != "__main__"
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
        "for m in pkgutil.iter_modules(irl.__path__): importlib.import_module('irl.' + m.name)\n"
        "print('mujoco' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_models_found_as_package_resources() -> None:
    """The MJCF folder ships inside the package, so an installed wheel finds it."""
    import importlib.resources as resources

    names = {p.name for p in resources.files("mjcost.models").iterdir()}
    assert any(n.endswith(".xml") for n in names), names
