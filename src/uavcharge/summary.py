"""The flat metrics of one run: what ``summary.json`` and a sweep row hold."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields
from functools import cache
from typing import TYPE_CHECKING, ClassVar

if TYPE_CHECKING:
    from pydantic import TypeAdapter

__all__ = ["RunSummary", "SummaryError", "SummaryValue"]

SummaryValue = str | int | float | bool  # what one summary key holds, as JSON has it


class SummaryError(ValueError):
    """A summary read back is not one a run writes; the message names the key."""


@dataclass(frozen=True, slots=True, eq=False)
class RunSummary(Mapping[str, SummaryValue]):
    """Flat metrics of a run, one typed field per key of ``summary.json`` in the file's order.

    It is also a read-only mapping (``summary["coverage_time_s"]``, ``dict(summary)``, equal to
    a dict with the same items); :meth:`to_dict` gives the plain dict that JSON takes and
    :meth:`from_json` reads one back, checked key by key. Residual energies are in % of the
    drone's battery capacity, counted 0 % for dropped drones. docs/outputs.md lists the keys.
    """

    # strict: JSON's types as written (an integer is not a flag, text is not a number)
    __pydantic_config__: ClassVar[dict[str, object]] = {
        "strict": True,
        "extra": "forbid",
        "allow_inf_nan": False,
    }

    scenario: str
    """Name of the scenario."""
    seed: int
    """Seed of the run's random streams."""
    policy_stage1: str
    """Stage-1 policy (towers → charging drones)."""
    policy_stage2: str
    """Stage-2 policy (charging drones → MBS drones)."""
    policy_power: str
    """Transmit-power policy."""
    n_mbs: int
    """MBS drones |M|."""
    n_chargers: int
    """Charging drones |C|."""
    horizon_s: float
    """Simulated time [s]."""
    coverage_time_s: float
    """Time of the first MBS drop (Sec. IV-A), or the horizon when none dropped [s]."""
    coverage_units: float
    """``coverage_time_s`` over the unit time u, the axis of Fig. 6 [unit times]."""
    coverage_censored: bool
    """True when no MBS drone dropped within the horizon."""
    mbs_drops: int
    """MBS drones that dropped."""
    charger_drops: int
    """Charging drones that dropped."""
    mbs_alive_fraction_end: float
    """Fraction of MBS drones in service at the end [1]."""
    charger_alive_fraction_end: float
    """Fraction of charging drones in service at the end [1]."""
    mbs_residual_mean_pct: float
    """MBS residual energy at the end, mean over drones [%]."""
    mbs_residual_std_pct: float
    """MBS residual energy at the end, standard deviation across drones [%]."""
    charger_residual_mean_pct: float
    """Charging-drone residual energy at the end, mean over drones [%]."""
    charger_residual_std_pct: float
    """Charging-drone residual energy at the end, standard deviation across drones [%]."""
    charger_after_stage1_mean_pct: float
    """Charging-drone energy right after the last stage-1 charging, mean (Fig. 4) [%]."""
    charger_after_stage1_std_pct: float
    """Charging-drone energy right after the last stage-1 charging, standard deviation [%]."""
    mean_tx_power_w: float
    """Radiated power, mean over serving drones and slots; 0 when none served [W]."""
    mean_backlog_bits: float
    """Queue backlog Q, mean over serving drones and slots; 0 when none served [bit]."""
    final_backlog_bits: float
    """Queue backlog at the end, mean over drones in service; 0 when none is [bit]."""
    tower_output_j: float
    """Energy the towers put out, eq. (3) over the efficiencies [J]."""
    energy_delivered_to_mbs_j: float
    """Energy the MBS drones received from charging drones [J]."""
    ledger_rel_error: float
    """Energy-ledger imbalance relative to the energy moved, 0 up to rounding [1]."""
    solves_cut_short: int
    """Matching solves that hit their time limit or fell back to the greedy answer."""
    elapsed_s: float
    """Wall time of the run [s]."""

    # ------------------------------------------------------------------ mapping
    def __getitem__(self, key: str) -> SummaryValue:
        if key not in _KEYS:
            raise KeyError(key)
        value: SummaryValue = getattr(self, key)
        return value

    def __iter__(self) -> Iterator[str]:
        return iter(_KEYS)

    def __len__(self) -> int:
        return len(_KEYS)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, SummaryValue]:
        """The plain dict ``summary.json`` holds: every key, in the file's order."""
        return {key: getattr(self, key) for key in _KEYS}

    @classmethod
    def from_json(cls, text: str | bytes) -> RunSummary:
        """Read a summary as ``summary.json`` holds it (:meth:`to_dict` through ``json.dumps``).

        Raises
        ------
        SummaryError
            One line naming the first key that is missing, unknown or of the wrong type (or
            saying that the text is not one JSON object).
        """
        from pydantic import ValidationError

        try:
            return _adapter().validate_json(text)
        except ValidationError as exc:
            error = exc.errors(include_url=False)[0]
            if error["type"] == "json_invalid":
                raise SummaryError(f"not valid JSON ({error['ctx']['error']})") from None
            if not error["loc"]:
                got = type(error["input"]).__name__
                raise SummaryError(f"expected a JSON object, got {got}") from None
            key = error["loc"][0]
            if error["type"] == "missing":
                raise SummaryError(f"key {key!r} is missing") from None
            if error["type"] == "unexpected_keyword_argument":
                raise SummaryError(f"key {key!r} is not a summary key") from None
            raise SummaryError(f"{key}={error['input']!r}: {error['msg']}") from None


_KEYS = tuple(f.name for f in fields(RunSummary))


@cache
def _adapter() -> TypeAdapter[RunSummary]:
    from pydantic import TypeAdapter

    return TypeAdapter(RunSummary)
