"""docs/tutorial.ipynb runs from top to bottom (nbclient, ipykernel), and the outputs it holds,
which the site shows, are the ones it gives today.

After a change that moves its numbers, store the new outputs with
``python tests/docs/test_tutorial.py`` (the same execution as this test) and read them.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import nbformat
from nbclient import NotebookClient

from uavcharge import Scenario, simulate

NOTEBOOK = Path(__file__).resolve().parents[2] / "docs" / "tutorial.ipynb"


def execute(folder: Path) -> Any:
    """The tutorial executed in ``folder`` (a fresh kernel), without timing metadata."""
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(
        nb, timeout=300, kernel_name="python3", record_timing=False,
        resources={"metadata": {"path": str(folder)}},
    )  # fmt: skip
    return client.execute()


def outputs(nb: Any) -> list[list[tuple[str, str, tuple[str, ...]]]]:
    """Per code cell, each output's type, text and kinds of data (pictures by kind only)."""
    cells = []
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        cells.append(
            [
                (o.output_type, o.get("text", "") or o.get("data", {}).get("text/plain", ""),
                 tuple(sorted(o.get("data", {}))))
                for o in cell.outputs
            ]
        )  # fmt: skip
    return cells


def test_the_tutorial_runs_and_its_outputs_are_current(tmp_path: Path) -> None:
    ran = execute(tmp_path)
    stored = nbformat.read(NOTEBOOK, as_version=4)
    fresh, kept = outputs(ran), outputs(stored)
    assert fresh == kept, "stale outputs: run `python tests/docs/test_tutorial.py`"
    # what it printed is what the library gives: the first run's coverage-time
    text = "".join(t for cell in fresh for kind, t, _ in cell if kind == "stream")
    shown = int(re.search(r"coverage-time (\d+) s", text).group(1))  # type: ignore[union-attr]
    sc = Scenario.preset("paper-coverage").with_overrides(
        {"fleet.n_mbs": 10, "timing.horizon_s": 3600.0}
    )
    assert shown == round(simulate(sc, 0).summary["coverage_time_s"])
    # a picture for the SoC strips and for each of the two sweep plots
    assert sum("image/png" in kinds for cell in fresh for _, _, kinds in cell) == 3


if __name__ == "__main__":  # store the outputs of a fresh execution in the notebook
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        nbformat.write(execute(Path(tmp)), NOTEBOOK)
