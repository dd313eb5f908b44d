"""A griffe extension for the docs build: Sphinx roles in docstrings become cross-references.

The docstrings use Sphinx's ``:func:`name``` roles (Google style otherwise). mkdocstrings renders
Markdown, so this rewrites each role, once the package is loaded, to an *optional* autorefs link:
a link when the target is documented on some page of the site, plain code when it is not (a
private helper, a third-party name), so a role never fails ``mkdocs build --strict``. A
reStructuredText ``text::`` before a literal block becomes ``text:``. Loaded by
``mkdocs.yml`` (``extensions`` of the python handler); the packages themselves do not use it.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

# :func:`name`, :class:`~pkg.mod.Name`, :meth:`.Class.method` (and :py:func: spellings)
_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|mod|data|exc|obj|const):`([^`]+)`")
# "text::" before an indented block is reStructuredText's literal block; Markdown shows ":"
_LITERAL = re.compile(r"(?<=\S)::(?=\n[ \t]*\n)")


def _identifier(obj: griffe.Object, name: str) -> str:
    """The full dotted path ``name`` refers to in ``obj``'s scope (``name`` itself if unknown)."""
    name = name.lstrip(".")
    if name.split(".", 1)[0] in ("irl", "mjcost"):
        return name
    head, _, rest = name.partition(".")
    scope: griffe.Object | None = obj
    while scope is not None:
        try:
            path = scope.resolve(head)
        except (griffe.NameResolutionError, griffe.AliasResolutionError, KeyError):
            scope = scope.parent
            continue
        return f"{path}.{rest}" if rest else path
    return name


def _rewrite(obj: griffe.Object, text: str) -> str:
    def link(match: re.Match[str]) -> str:
        target = match.group(1).strip()
        short = target.startswith("~")
        target = target.lstrip("~").removesuffix("()")
        shown = target.rsplit(".", 1)[-1] if short else target.lstrip(".")
        ident = _identifier(obj, target)
        return f'<autoref identifier="{ident}" optional><code>{shown}</code></autoref>'

    return _LITERAL.sub(":", _ROLE.sub(link, text))


def _walk(obj: griffe.Object) -> None:
    if obj.docstring is not None and ":" in obj.docstring.value:  # every role and "::" has one
        obj.docstring.value = _rewrite(obj, obj.docstring.value)
    for member in obj.members.values():
        if not member.is_alias:
            _walk(member)  # type: ignore[arg-type]


class SphinxRoles(griffe.Extension):
    """Rewrite the roles of every docstring of a loaded package."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        _walk(pkg)
