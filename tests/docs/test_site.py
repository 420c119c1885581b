"""The pages docs/hooks.py makes for the site: the scenario reference and the links.

``make docs`` builds the whole site with warnings as errors; these check what it holds.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from uavcharge.scenario import Scenario, field_ranges

pytest.importorskip("mkdocs")  # the docs extra
ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("site_hooks", ROOT / "docs" / "hooks.py")
hooks = importlib.util.module_from_spec(_spec)  # type: ignore[arg-type]
_spec.loader.exec_module(hooks)  # type: ignore[union-attr]


def _rows() -> dict[str, list[str]]:
    rows = {}
    for line in hooks.scenario_reference().splitlines():
        if line.startswith("| `"):
            cells = [c.strip() for c in line.strip("|").split(" | ")]
            rows[cells[0].strip("`")] = cells
    return rows


def test_the_scenario_reference_has_a_row_for_every_field() -> None:
    rows = _rows()
    schema = Scenario.model_json_schema()
    sections = {n for n, p in schema["properties"].items() if "$ref" in p}
    # every bounded number, and fields that are no numbers
    fields = set(field_ranges()) | {"name", "policy.stage1", "channel.environment", "layout.file"}
    assert fields <= set(rows)
    assert not any(name in rows for name in sections)  # a section is a heading, not a row
    assert all(len(cells) == 6 and cells[5] for cells in rows.values())


def test_a_row_gives_the_models_type_default_range_unit_and_description() -> None:
    rows = _rows()
    slot = Scenario.model_fields["timing"].annotation.model_fields["slot_s"]  # type: ignore[union-attr]
    assert rows["timing.slot_s"] == [
        "`timing.slot_s`", "float", "`1`", "[0.001, 3600]", "s", slot.description,
    ]  # fmt: skip
    assert rows["fleet.n_mbs"][1:5] == ["int", "`25`", "[1, 100000]", "1"]
    assert rows["drone.drop_soc"][3] == "[0, 1)"  # lt: the upper end excluded
    assert rows["propulsion.induced_w"][3] == "(0, 100000]"  # gt: the lower end excluded
    assert rows["channel.environment"][1:5] == [
        'one of `"suburban"`, `"urban"`, `"dense-urban"`, `"highrise-urban"`', '`"urban"`', "—",
        "—",
    ]  # fmt: skip
    # a kind's field defaults to the shared one, with its range
    assert rows["mbs_drone.speed_mps"][2:5] == ["`drone.speed_mps`", "[0.1, 100]", "m/s"]
    assert rows["charger_drone.propulsion.induced_w"][2] == "`propulsion.induced_w`"
    assert rows["layout.towers"][1] == "list of `[x, y]` or `[x, y, z]`"
    assert rows["power.tx_power_levels_w"][3] == "[0, 1000]; at most 100 items"


@pytest.mark.parametrize(
    ("markdown", "source", "site", "want"),
    [
        ("[m](docs/model.md)", "README.md", "index.md", "[m](model.md)"),
        ("![f](docs/figures/a.png)", "README.md", "index.md", "![f](figures/a.png)"),
        ("[b](benchmarks/README.md)", "README.md", "index.md", "[b](benchmarks.md)"),
        ("[o](outputs.md#cols)", "docs/limits.md", "limits.md", "[o](outputs.md#cols)"),
        (
            "[e](../examples/nearest_charger.py)",
            "docs/policies.md",
            "policies.md",
            "[e](examples/nearest_charger.md)",
        ),
        ("[x](../src/uavcharge/x.py)", "docs/a.md", "a.md", "[x](../src/uavcharge/x.py)"),
        ("[w](https://example.org/a.md)", "README.md", "index.md", "[w](https://example.org/a.md)"),
    ],
)
def test_links_to_repository_files_become_links_of_the_site(markdown, source, site, want) -> None:
    """A file the site holds gets its page; anything else is left for the strict check."""
    assert hooks.rewrite_links(markdown, source, site) == want
