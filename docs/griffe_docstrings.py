"""Griffe extension of the documentation site: the docstrings' reST bits read as Markdown.

The docstrings are numpy style with Sphinx roles (``:class:`~uavcharge.Result```), which
Markdown would print as they are; each role becomes a code span of the name (the last part
for ``~``). A shape in brackets, ``[n_mbs]``, is escaped so that it is no reference link.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|exc|obj|const):`(~?)([^`]+)`")
CODE = re.compile(r"(``.+?``|`[^`]+`)")
SHAPE = re.compile(r"\[(\w+)\](?![\[(:])")


def markdown(text: str) -> str:
    """``text`` with roles as code spans and bracketed names escaped, code left alone."""
    text = ROLE.sub(lambda m: f"`{m.group(2).rsplit('.')[-1] if m.group(1) else m.group(2)}`", text)
    parts = CODE.split(text)
    return "".join(p if i % 2 else SHAPE.sub(r"\\[\1\\]", p) for i, p in enumerate(parts))


class ReadRestAsMarkdown(griffe.Extension):
    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)
