"""The code blocks of the documentation pages, as a reader would run them.

A page becomes one Python script, ``<page>.py``, in which every line of a block stands on the
line it has in the page (a traceback names the page's line): ``python`` blocks verbatim, and each
``uavcharge ...`` command of a ``sh`` block as a call of :func:`sh` under
``if __name__ == "__main__":``, so that a worker process importing the script (Dask spawns
them) runs the page's Python as a reader's script would, and no command twice. The script runs
in a fresh interpreter in a folder holding a copy of ``examples/``.

:func:`sh` runs a command through the command-line app in the same process
(``typer.testing.CliRunner``): the same code, argument parsing and exit code as the console
script, without an interpreter start (2-3 s) for each of the ~40 commands.
"""

from __future__ import annotations

import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from markdown_it import MarkdownIt

ROOT = Path(__file__).resolve().parents[2]
PAGES = (
    "README.md",
    *sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md")),
    "benchmarks/README.md",
)
PRELUDE = "from docs_blocks import sh  # noqa"  # line 1 of a script: a page's title line


@dataclass(frozen=True)
class Block:
    page: str
    lang: str
    line: int  # of the block's first line of code, from 1
    code: str

    @property
    def first(self) -> str:
        return self.code.splitlines()[0] if self.code else ""


def blocks(page: str) -> list[Block]:
    """The fenced code blocks of a page."""
    tokens = MarkdownIt("commonmark").parse((ROOT / page).read_text(encoding="utf-8"))
    return [
        Block(page, t.info.split()[0] if t.info else "", t.map[0] + 2, t.content)
        for t in tokens
        if t.type == "fence" and t.map is not None
    ]


def commands(block: Block) -> list[tuple[int, str]]:
    """(line, command) of a shell block: continuation lines joined, comments dropped."""
    out: list[tuple[int, str]] = []
    pending: tuple[int, str] | None = None
    for i, raw in enumerate(block.code.splitlines()):
        text = raw.rstrip()
        line, before = pending or (block.line + i, "")
        if text.endswith("\\"):
            pending = (line, before + text[:-1])
            continue
        pending = None
        words = shlex.split(before + text, comments=True)
        if words:
            out.append((line, shlex.join(words)))
    return out


def script(page: str, skip: dict[tuple[str, str], str], used: set[tuple[str, str]]) -> str:
    """The page as one script (see the module docstring); ``used`` collects the skips taken."""
    n_lines = len((ROOT / page).read_text(encoding="utf-8").splitlines())
    lines = [""] * (n_lines + 1)
    lines[0] = PRELUDE
    for block in blocks(page):
        if block.lang == "python":
            if (page, block.first) in skip:
                used.add((page, block.first))
                continue
            for i, text in enumerate(block.code.splitlines()):
                lines[block.line - 1 + i] = text
        elif block.lang == "sh":
            for line, command in commands(block):
                if (page, command) in skip:
                    used.add((page, command))
                    continue
                if not command.startswith("uavcharge "):
                    raise ValueError(f"{page}:{line}: `{command}` is neither run nor skipped")
                lines[line - 1] = f'if __name__ == "__main__": sh({page!r}, {line}, {command!r})'
    return "\n".join(lines) + "\n"


def sh(page: str, line: int, command: str) -> None:
    """Run one ``uavcharge ...`` command; raise, naming the page and line, if it fails."""
    from typer.testing import CliRunner

    from uavcharge.cli import app

    started = time.perf_counter()
    # As from the console script, whose main module does nothing when imported: worker
    # processes that Dask spawns meanwhile import this stand-in, not the page's script.
    script_main, sys.modules["__main__"] = sys.modules["__main__"], ModuleType("__main__")
    try:
        res = CliRunner().invoke(app, shlex.split(command)[1:], prog_name="uavcharge")
    finally:
        sys.modules["__main__"] = script_main
    took = time.perf_counter() - started
    print(f"$ {command}    # {page}:{line}, {took:.1f} s\n{res.output}", flush=True)
    if res.exit_code != 0:
        raise RuntimeError(
            f"{page}:{line}: `{command}` exited with {res.exit_code}\n{res.output}"
        ) from res.exception
