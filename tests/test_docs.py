"""The README and the documentation site stay in step with the code (the site itself is built by
``make docs``, ``mkdocs build --strict``, in CI)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _api_pages_module():
    spec = importlib.util.spec_from_file_location("api_pages", ROOT / "tools" / "api_pages.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_api_pages_are_those_tools_api_pages_writes() -> None:
    """A new public name or stage package must reach the API reference."""
    api_pages = _api_pages_module()
    for name, text in api_pages.pages().items():
        page = DOCS / "api" / name
        assert page.exists(), f"{page} missing: run .venv/bin/python tools/api_pages.py"
        assert page.read_text(encoding="utf-8") == text, (
            f"{page} is stale: run .venv/bin/python tools/api_pages.py"
        )


def test_every_public_name_is_documented_once_on_its_public_page() -> None:
    import irl
    import mjcost

    api_pages = _api_pages_module()
    for pkg in (irl, mjcost):
        page = (DOCS / "api" / f"{pkg.__name__}.md").read_text(encoding="utf-8")
        directives = re.findall(r"^::: (\S+)$", page, flags=re.M)
        assert [d.rsplit(".", 1)[1] for d in directives] == list(pkg.__all__)
        for d in directives:
            module, name = d.rsplit(".", 1)
            stage = api_pages._page_of(module)
            stage_page = (DOCS / "api" / f"{stage}.md").read_text(encoding="utf-8")
            assert f'"!^{name}$"' in stage_page  # not rendered a second time there


def test_readme_is_short_and_keeps_the_two_commands() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 250
    block = re.search(r"```bash\n(.*?)```", readme, flags=re.S)
    assert block is not None
    commands = [line.split("#")[0].strip() for line in block.group(1).splitlines()]
    assert commands == ["make demo", "make test"]
    makefile = (ROOT / "Makefile").read_text(encoding="utf-8")
    for target in ("demo", "test", "docs", "lint"):
        assert re.search(rf"^{target}:", makefile, flags=re.M), target


def test_readme_links_point_at_files_that_exist() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", readme)
    local = [link for link in links if not link.startswith(("http://", "https://"))]
    assert len(local) >= 15
    missing = [link for link in local if not (ROOT / link).exists()]
    assert not missing, missing


def test_every_docs_page_is_in_the_nav() -> None:
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8").split("\nnav:", 1)[1]
    in_nav = set(re.findall(r"([\w./-]+\.md)", nav))
    pages = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")}
    assert pages == in_nav, (pages - in_nav, in_nav - pages)


def test_architecture_page_includes_architecture_md() -> None:
    page = (DOCS / "architecture.md").read_text(encoding="utf-8")
    assert '--8<-- "ARCHITECTURE.md"' in page
    arch = (ROOT / "ARCHITECTURE.md").read_text(encoding="utf-8")
    assert "## The planner's stages" in arch
    # the stage table names the stage functions and the planner methods that exist
    from mjcost.plan import executed, goals, initial, metrics, stages
    from mjcost.plan.planner import PlanningProblem

    section = arch.split("## The planner's stages", 1)[1].split("\n## ", 1)[0]
    named = set(re.findall(r"`(\w+)`", section))
    functions = re.findall(r"^\| \d \| [^|]+ \| ([^|]+) \|", section, flags=re.MULTILINE)
    assert len(functions) == 7  # one row per stage
    modules = (stages, goals, initial, executed, metrics)
    for name in re.findall(r"`(\w+)`", " ".join(functions)):
        assert any(callable(getattr(m, name, None)) for m in modules), name
    for method in ("optimize", "retarget", "line", "goal_from_target", "with_costmap_at"):
        assert method in named and hasattr(PlanningProblem, method), method
    for method in ("executed_checks", "fields", "evaluate"):
        assert method in named and hasattr(PlanningProblem, method), method


def test_griffe_extension_turns_roles_into_links_and_comments_into_docstrings() -> None:
    """The docs build's reading of the Sphinx habits (tools/griffe_sphinx_roles.py)."""
    import griffe

    spec = importlib.util.spec_from_file_location(
        "griffe_sphinx_roles", ROOT / "tools" / "griffe_sphinx_roles.py"
    )
    assert spec is not None and spec.loader is not None
    roles = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(roles)
    pkg = griffe.load(
        "irl",
        search_paths=[str(ROOT)],
        extensions=griffe.load_extensions(roles.SphinxRoles()),
    )
    rate = pkg["data.formats.DEFAULT_FEATURE_RATE"]
    assert rate.docstring is not None and rate.docstring.value.startswith("[Hz] rate of the IRL")
    doc = pkg["data.corpus.load_recordings"].docstring.value
    assert ":func:" not in doc and ":class:" not in doc
    # a full path stays as written; a short name is found in the module's scope
    assert (
        '<autoref identifier="irl.data.resample.resample_recording" optional>'
        "<code>irl.data.resample.resample_recording</code></autoref>"
    ) in doc
    assert (
        '<autoref identifier="irl.data.corpus.keep_actions" optional>'
        "<code>keep_actions</code></autoref>"
    ) in doc
