"""A griffe extension for the docs build: the Sphinx conventions of the docstrings, in Markdown.

The docstrings are Google style with two Sphinx habits that mkdocstrings (Markdown) does not
read; once a package is loaded, this rewrites them:

* a role, ``:func:`name``` (``:class:``, ``:meth:``, ``:mod:``, ...), becomes an *optional*
  autorefs link: a link when the target is documented on some page of the site, plain code when
  it is not (a private helper, a third-party name), so a role never fails
  ``mkdocs build --strict``; a relative name is resolved in the object's scope, else by a unique
  object of that name in the package;
* a ``#:`` comment above a module or class attribute becomes that attribute's docstring (so the
  documented constants show up), and a ``text::`` before a literal block becomes ``text:``.

Loaded by ``mkdocs.yml`` (``extensions`` of the python handler); the packages do not use it.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

# :func:`name`, :class:`~pkg.mod.Name`, :meth:`.Class.method` (and :py:func: spellings)
_ROLE = re.compile(r":(?:py:)?(?:func|class|meth|attr|mod|data|exc|obj|const):`([^`]+)`")
# "text::" before an indented block is reStructuredText's literal block; Markdown shows ":"
_LITERAL = re.compile(r"(?<=\S)::(?=\n[ \t]*\n)")


def _objects(obj: griffe.Object) -> list[griffe.Object]:
    """``obj`` and every object defined under it (aliases left out)."""
    out = [obj]
    for member in obj.members.values():
        if not member.is_alias:
            out += _objects(member)  # type: ignore[arg-type]
    return out


def _identifier(obj: griffe.Object, name: str, by_name: dict[str, list[str]]) -> str:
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
    # imported inside a function, or named without its class: one object of that name
    candidates = by_name.get(head, [])
    if len(candidates) == 1:
        return f"{candidates[0]}.{rest}" if rest else candidates[0]
    return name


def _rewrite(obj: griffe.Object, text: str, by_name: dict[str, list[str]]) -> str:
    def link(match: re.Match[str]) -> str:
        target = match.group(1).strip()
        short = target.startswith("~")
        target = target.lstrip("~").removesuffix("()")
        shown = target.rsplit(".", 1)[-1] if short else target.lstrip(".")
        ident = _identifier(obj, target, by_name)
        return f'<autoref identifier="{ident}" optional><code>{shown}</code></autoref>'

    return _LITERAL.sub(":", _ROLE.sub(link, text))


def _comment_docstring(attr: griffe.Object) -> griffe.Docstring | None:
    """The ``#:`` comment lines right above ``attr``'s assignment, as its docstring."""
    parent = attr.parent
    if (
        attr.lineno is None
        or parent is None
        or not isinstance(parent, griffe.Module | griffe.Class)
    ):
        return None
    lines = parent.lines if isinstance(parent, griffe.Module) else parent.module.lines
    comment: list[str] = []
    k = attr.lineno - 2  # the line above, 0-based
    while k >= 0 and lines[k].strip().startswith("#:"):
        comment.insert(0, lines[k].strip()[2:].strip())
        k -= 1
    if not comment:
        return None
    return griffe.Docstring("\n".join(comment), lineno=k + 2, parent=attr)


class SphinxRoles(griffe.Extension):
    """Rewrite the roles and ``#:`` comments of every docstring of a loaded package."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        objects = _objects(pkg)
        by_name: dict[str, list[str]] = {}
        for obj in objects:
            if not obj.name.startswith("_"):
                by_name.setdefault(obj.name, []).append(obj.path)
        for obj in objects:
            if obj.is_attribute and obj.docstring is None:
                obj.docstring = _comment_docstring(obj)
            if obj.docstring is not None and ":" in obj.docstring.value:  # every role has one
                obj.docstring.value = _rewrite(obj, obj.docstring.value, by_name)
