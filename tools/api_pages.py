"""Write the API reference pages of the docs site (docs/api/*.md) from the packages' public names.

Each public name (``irl.__all__``, ``mjcost.__all__``) is documented once, on its package's
public page; its stage page (or the support page) renders every other public member of the stage
and links to it. ``tests/test_docs.py`` fails when the pages differ from what this writes, so a
new public name or stage package shows up in the docs. Run after changing either:
``.venv/bin/python tools/api_pages.py``.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

API = Path(__file__).resolve().parents[1] / "docs" / "api"

PACKAGES = {
    "irl": "The public names of `irl` (pure NumPy/SciPy, never MuJoCo), in the order of "
    "`irl.__all__`. `import irl` is cheap: each name loads its module on first use.",
    "mjcost": "The public names of `mjcost`, in the order of `mjcost.__all__`. `import mjcost` "
    "does not import MuJoCo: each name loads its module on first use.",
}
#: Stage packages, in the order the data flows (ARCHITECTURE.md).
STAGES = {
    "irl.data": "recordings in (NTU, C3D, BVH, arrays), levelling, actors and roles, episodes, "
    "the synthetic generator",
    "irl.model": "the feature grid, the successor-table MDP, log-space ME-IRL passes, minimisers",
    "irl.costmap": "the radius ψ with its interval, body parts, the learned profile, corpus "
    "runs, radii.json, figures, the grid-world check",
    "mjcost.sim": "the MuJoCo scene, the replayed person, distances, the static SDF, IK, "
    "joint limits",
    "mjcost.plan": "the scenario, CHOMP, the planning problem, executed timing, verdicts, "
    "plan files",
    "mjcost.check": "playback, validation, rendering, the GL backend, export",
    "mjcost.live": "prediction, receding-horizon CHOMP, streaming",
    "mjcost.app": "task files, the runner, per-recording jobs, reports, the demo, the CLI",
}
#: The modules every stage may import, on one page.
SUPPORT = ("irl.errors", "mjcost.errors", "irl.status", "irl.io", "irl.executors")


def public_names() -> dict[str, dict[str, str]]:
    """Package -> {public name: defining module}."""
    return {pkg: dict(importlib.import_module(pkg)._PUBLIC) for pkg in PACKAGES}


def _page_of(module: str) -> str:
    """The stage or support page that renders ``module``."""
    for stage in STAGES:
        if module == stage or module.startswith(stage + "."):
            return stage
    if module in SUPPORT:
        return "support"
    raise ValueError(f"{module} belongs to no API page; add its stage to tools/api_pages.py")


def _filters(hidden: list[str]) -> str:
    items = ['"!^_"', *(f'"!^{name}$"' for name in hidden)]
    return "[" + ", ".join(items) + "]"


def _public_links(names: list[tuple[str, str]]) -> str:
    return ", ".join(f"[`{name}`][{module}.{name}]" for name, module in names)


def pages() -> dict[str, str]:
    """File name -> Markdown of every generated page."""
    public = public_names()
    out: dict[str, str] = {}
    hidden: dict[str, list[tuple[str, str]]] = {}
    for pkg, intro in PACKAGES.items():
        body = [f"# Public API: `{pkg}`", "", intro, ""]
        for name, module in public[pkg].items():
            body += [f"::: {module}.{name}", ""]
            hidden.setdefault(_page_of(module), []).append((name, module))
        out[f"{pkg}.md"] = "\n".join(body)
    for stage, what in STAGES.items():
        names = hidden.get(stage, [])
        body = [f"# `{stage}`", "", f"The stage package: {what}.", ""]
        if names:
            body += [f"Its public names are on the public page: {_public_links(names)}.", ""]
        body += [
            f"::: {stage}",
            "    options:",
            "      show_submodules: true",
            f"      filters: {_filters(sorted({n for n, _ in names}))}",
            "",
        ]
        out[f"{stage}.md"] = "\n".join(body)
    names = hidden.get("support", [])
    body = [
        "# Errors, statuses, I/O, executors",
        "",
        "The modules every stage may import: one error hierarchy, the optimizers' vocabulary, "
        "atomic writes, and where work runs.",
        "",
        f"Their public names are on the public pages: {_public_links(names)}.",
        "",
    ]
    for module in SUPPORT:
        body += [
            f"::: {module}",
            "    options:",
            f"      filters: {_filters(sorted({n for n, _ in names}))}",
            "",
        ]
    out["support.md"] = "\n".join(body)
    return out


def main() -> int:
    for name, text in pages().items():
        (API / name).write_text(text, encoding="utf-8")
        print(f"wrote {API / name}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    sys.exit(main())
