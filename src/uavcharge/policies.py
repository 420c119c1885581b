"""The policy registries, one plain dict per decision; add an entry to plug a policy in."""

from __future__ import annotations

from uavcharge.matching import STAGE1, STAGE2
from uavcharge.power import POWER

__all__ = ["POWER", "STAGE1", "STAGE2", "describe"]


def describe() -> dict[str, dict[str, str]]:
    """Name -> first docstring line of every registered policy, per decision."""
    out: dict[str, dict[str, str]] = {}
    for stage, registry in (("stage1", STAGE1), ("stage2", STAGE2), ("power", POWER)):
        out[stage] = {
            name: (fn.__doc__ or "").strip().splitlines()[0] if fn.__doc__ else ""
            for name, fn in sorted(registry.items())
        }
    return out
