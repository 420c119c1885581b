"""Griffe extension of the documentation site: the docstrings' reST bits read as Markdown.

The docstrings are numpy style with Sphinx roles (``:class:`~uavcharge.Result```), which
Markdown would print as they are. A role of a full name becomes a link to its entry where the
site has one (an optional cross-reference of mkdocs-autorefs: the name of a module the site
does not render stays text), a relative one (``:class:`Scenario```) a code span; ``~`` shows
the last part only. A shape in brackets, ``[n_mbs]``, is escaped: it is no reference link.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|exc|obj|const):`(~?)([^`]+)`")
CODE = re.compile(r"(``.+?``|`[^`]+`)")
SHAPE = re.compile(r"\[(\w+)\](?![\[(:])")


def _role(m: re.Match[str]) -> str:
    """A full name as a link where the site has its entry; a relative one as code."""
    short, name = m.group(1), m.group(2)
    shown = name.rsplit(".")[-1] if short else name
    if name.startswith("uavcharge."):
        return f'<autoref optional identifier="{name}"><code>{shown}</code></autoref>'
    return f"`{shown}`"


def markdown(text: str) -> str:
    """``text`` with roles as code spans and bracketed names escaped, code left alone."""
    text = ROLE.sub(_role, text)
    parts = CODE.split(text)
    return "".join(p if i % 2 else SHAPE.sub(r"\\[\1\\]", p) for i, p in enumerate(parts))


class ReadRestAsMarkdown(griffe.Extension):
    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)
