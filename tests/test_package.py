"""The package's front door: what ``import uavcharge`` loads, and the names it offers."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys

import pytest

import uavcharge

HEAVY = ("pandas", "matplotlib", "dask", "distributed", "scipy", "numba", "highspy", "pyarrow")


def _modules_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"{code}\nimport json, sys; print(json.dumps(sorted(sys.modules)))"],
        capture_output=True, text=True, check=True, timeout=120,
    )  # fmt: skip
    return {m.split(".")[0] for m in json.loads(out.stdout.strip().splitlines()[-1])}


def test_import_uavcharge_loads_no_heavy_library() -> None:
    loaded = _modules_after("import uavcharge; uavcharge.Scenario.preset('paper')")
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


def test_a_run_loads_neither_plotting_nor_tables_nor_the_cluster() -> None:
    loaded = _modules_after(
        "import uavcharge; uavcharge.simulate(uavcharge.Scenario.preset('tiny'), 0).summary"
    )
    assert "scipy" in loaded  # the engine's solvers, loaded once it is used
    assert not loaded & {"pandas", "matplotlib", "dask", "distributed", "pyarrow", "numba"}


def test_every_exported_name_resolves() -> None:
    for name in uavcharge.__all__:
        assert getattr(uavcharge, name) is not None, name
    assert set(uavcharge.__all__) <= set(dir(uavcharge))
    assert uavcharge.simulate.__module__ == "uavcharge.engine"


def test_no_exported_name_turns_into_a_submodule() -> None:
    """Importing ``P.x`` sets attribute ``x`` of package ``P`` to that module: a name of
    ``P.__all__`` that a submodule shares (a lazily imported ``sweep.collect`` beside
    ``sweep/collect.py``) would be the module once anything imported it."""
    code = """
import importlib, pkgutil, types, uavcharge
found = []
for info in pkgutil.walk_packages(uavcharge.__path__, "uavcharge."):
    if not info.name.endswith("__main__"):  # that one runs the command line
        importlib.import_module(info.name)
for name, module in list(__import__("sys").modules.items()):
    if name.split(".")[0] == "uavcharge" and hasattr(module, "__path__"):
        found += [f"{name}.{n}" for n in module.__all__
                  if isinstance(getattr(module, n), types.ModuleType)]
print(found)
"""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_no_module_imports_the_command_line_that_uses_it() -> None:
    """The sweep, reproduce, viewer and bound commands share `uavcharge.cli_common`; the
    command line imports them, so no module may import `uavcharge.cli`, not even late inside
    a function (a circle hidden, not broken). Only `python -m uavcharge` runs it."""
    import ast
    from pathlib import Path

    src = Path(uavcharge.__file__).parent
    found = []
    for path in sorted(src.rglob("*.py")):
        if path.name == "__main__.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = (
                [node.module]
                if isinstance(node, ast.ImportFrom)
                else [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else []
            )
            found += [
                f"{path.relative_to(src)}:{node.lineno}" for n in names if n == "uavcharge.cli"
            ]
    assert not found, found


@pytest.mark.parametrize(
    "name",
    ["uavcharge", "uavcharge.bounds", "uavcharge.reproduce", "uavcharge.sweep", "uavcharge.view"],
)
def test_a_lazy_package_offers_exactly_its_all(name: str) -> None:
    """What the package imports on first use (its lazy_loader table) and what it says it
    exports (``__all__``, which the API reference reads) are one list."""
    pkg = importlib.import_module(name)
    assert sorted(dir(pkg)) == sorted(pkg.__all__)
    for attr in pkg.__all__:
        assert getattr(pkg, attr) is not None, attr


def test_the_command_line_loads_no_heavy_library() -> None:
    """`uavcharge --help` registers every command without importing what they run."""
    loaded = _modules_after("import uavcharge.cli")
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
