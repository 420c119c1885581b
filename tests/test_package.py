"""The package's front door: what ``import uavcharge`` loads, and the names it offers."""

from __future__ import annotations

import json
import subprocess
import sys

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
