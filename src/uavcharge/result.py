"""The record of one run: per-unit-time arrays, drop events, the ledger and a summary."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from uavcharge.ledger import Ledger
from uavcharge.scenario import Scenario
from uavcharge.summary import RunSummary

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["DropEvent", "Result"]


def _nullable_index(assignment: NDArray[np.int32], n: int) -> pd.arrays.IntegerArray:
    """[n_units, n] of row indices or -1 as one nullable column over n_units + 1 boundaries:
    -1 (none) and the boundary after the last unit time become <NA>."""
    import pandas as pd

    a = np.vstack([assignment, np.full((1, n), -1, np.int32)]).ravel()
    return pd.arrays.IntegerArray(a, a < 0)


@dataclass(frozen=True, slots=True)
class DropEvent:
    """A drone whose battery reached its drop level; it leaves service (MBS) or is lost."""

    time_s: float  # exact instant within the run
    slot: int  # power-control slot in which it happened
    unit: int  # unit time
    phase: str  # "charge" (u^c) or "mbs" (u^m)
    kind: str  # "mbs" or "charger"
    index: int  # drone index within its kind


@dataclass(frozen=True)
class Result:
    """Everything a run produced. Arrays on the unit-time axis have n_units + 1 rows (the state
    at every boundary) unless named ``*_after_stage1`` or per decision (n_units rows)."""

    scenario: Scenario
    seed: int
    charger_energy_j: NDArray[np.float64]  # [n_units + 1, n_chg]
    charger_energy_after_stage1_j: NDArray[np.float64]  # [n_units, n_chg]
    mbs_energy_j: NDArray[np.float64]  # [n_units + 1, n_mbs]
    charger_pos_m: NDArray[np.float64]  # [n_units + 1, n_chg, 3]
    mbs_pos_m: NDArray[np.float64]  # [n_mbs, 3]
    tower_pos_m: NDArray[np.float64]  # [n_towers, 3]
    stage1_assignment: NDArray[np.int32]  # [n_units, n_chg] tower or -1
    stage2_assignment: NDArray[np.int32]  # [n_units, n_chg] MBS drone or -1
    stage2_sent_j: NDArray[np.float64]  # [n_units, n_chg] e_(i,j) actually sent
    stage1_status: tuple[str, ...]  # [n_units]
    stage2_status: tuple[str, ...]  # [n_units]
    backlog_bits: NDArray[np.float32]  # [n_slots + 1, n_mbs] Q[t] (frozen once dropped)
    tx_power_w: NDArray[np.float32]  # [n_slots, n_mbs] radiated power (0 once dropped)
    mbs_alive: NDArray[np.bool_]  # [n_slots + 1, n_mbs]
    charger_alive: NDArray[np.bool_]  # [n_units + 1, n_chg]
    events: tuple[DropEvent, ...]
    ledger: Ledger
    elapsed_s: float = 0.0
    solver_time_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------------ derived
    @property
    def n_units(self) -> int:
        return self.stage1_assignment.shape[0]

    @property
    def horizon_s(self) -> float:
        return self.n_units * self.scenario.unit_time_s

    @property
    def coverage_time_s(self) -> float:
        """Time of the first MBS drop (Sec. IV-A), or the horizon when none dropped (censored)."""
        drops = [e.time_s for e in self.events if e.kind == "mbs"]
        return min(drops) if drops else self.horizon_s

    @property
    def coverage_censored(self) -> bool:
        return not any(e.kind == "mbs" for e in self.events)

    def residual_pct(
        self,
        kind: Literal["mbs", "charger"],
        when: Literal["end", "after-stage1"] = "end",
        unit: int = -1,
    ) -> NDArray[np.float64]:
        """Residual energy in % of capacity, sorted ascending (Figs. 4-5).

        ``when`` is "end" (the boundary after unit time ``unit``; -1 is the end of the run) or
        "after-stage1" (charging drones right after stage-1 charging in unit time ``unit``,
        Fig. 4). Dropped drones count with 0 %.
        """
        if when not in ("end", "after-stage1"):
            raise ValueError(f"when={when!r} is not one of ['end', 'after-stage1']")
        if kind == "charger":
            rows = self.charger_energy_after_stage1_j if when == "after-stage1" else None
            e = rows[unit] if rows is not None else self.charger_energy_j[unit]
        elif kind == "mbs" and when == "end":
            e = self.mbs_energy_j[unit]
        else:
            raise ValueError(f"kind={kind!r} with when={when!r}: use 'charger' or 'mbs' at 'end'")
        return np.sort(100.0 * e / self.scenario.airframe(kind).battery_capacity_j)

    def alive_fraction(self) -> pd.DataFrame:
        """Fraction of MBS drones in service at every slot boundary, and of charging drones at
        every unit-time boundary (forward-filled onto the slot axis)."""
        import pandas as pd  # only the tables need it: a run does not

        per_unit = sum(self.scenario.slots_per_phase)
        n = self.mbs_alive.shape[0]
        chargers = np.repeat(self.charger_alive.mean(axis=1), per_unit)[:n]
        return pd.DataFrame(
            {
                "time_s": np.arange(n) * self.scenario.timing.slot_s,
                "mbs": self.mbs_alive.mean(axis=1),
                "chargers": chargers,
            }
        )

    def events_frame(self) -> pd.DataFrame:
        import pandas as pd

        cols = ["time_s", "slot", "unit", "phase", "kind", "index"]
        return pd.DataFrame([[getattr(e, c) for c in cols] for e in self.events], columns=cols)

    def layout_frame(self) -> pd.DataFrame:
        """Where the towers and the MBS drones are (fixed for the run), with each tower's plates
        and rated power: ``layout.csv``, which reads back as a layout file."""
        import pandas as pd

        n_m = self.mbs_pos_m.shape[0]
        sc = self.scenario
        frames = [
            pd.DataFrame(
                {
                    "kind": kind,
                    "index": np.arange(pos.shape[0]),
                    "x_m": pos[:, 0],
                    "y_m": pos[:, 1],
                    "z_m": pos[:, 2],
                    "plates": pd.array(plates, dtype="Int32"),
                    "rated_power_w": pd.array(power, dtype="Float64"),
                }
            )
            for kind, pos, plates, power in (
                ("tower", self.tower_pos_m, sc.tower_plates_each, sc.tower_rated_power_each_w),
                ("mbs", self.mbs_pos_m, [None] * n_m, [None] * n_m),
            )
        ]
        return pd.concat(frames, ignore_index=True)

    def timeseries(self) -> pd.DataFrame:
        """Long table, one row per (unit boundary, drone): what ``timeseries.parquet`` holds.

        Columns that do not apply to a row are null (pandas ``<NA>``), never -1 or NaN: the
        stage-1 tower and stage-2 MBS drone of a charging drone that had none, the charger
        columns on MBS rows, the backlog on charger rows and the decisions after the last
        boundary. docs/outputs.md documents every column.
        """
        import pandas as pd

        n_b = self.n_units + 1
        slots_per_unit = sum(self.scenario.slots_per_phase)
        frames = []
        for kind, energy, pos, alive in (
            ("charger", self.charger_energy_j, self.charger_pos_m, self.charger_alive),
            ("mbs", self.mbs_energy_j, None, self.mbs_alive[::slots_per_unit]),
        ):
            n = energy.shape[1]
            unit = np.repeat(np.arange(n_b), n)
            p = pos if pos is not None else np.broadcast_to(self.mbs_pos_m, (n_b, n, 3))
            frame = {
                "unit": unit,
                "time_s": unit * self.scenario.unit_time_s,
                "kind": kind,
                "index": np.tile(np.arange(n), n_b),
                "energy_j": energy.ravel(),
                "alive": alive.ravel(),
                "x_m": p[..., 0].ravel(),
                "y_m": p[..., 1].ravel(),
                "z_m": p[..., 2].ravel(),
            }
            if kind == "charger":
                frame["tower"] = _nullable_index(self.stage1_assignment, n)
                frame["serves_mbs"] = _nullable_index(self.stage2_assignment, n)
                sent = np.vstack([self.stage2_sent_j, np.full((1, n), np.nan)]).ravel()
                frame["sent_j"] = pd.array(sent, dtype="Float64")
                frame["backlog_bits"] = pd.array(np.full(n_b * n, np.nan), dtype="Float64")
            else:
                none = pd.array(np.full(n_b * n, None), dtype="Int32")
                frame["tower"] = frame["serves_mbs"] = none
                frame["sent_j"] = pd.array(np.full(n_b * n, np.nan), dtype="Float64")
                q = self.backlog_bits[::slots_per_unit].ravel().astype(np.float64)
                frame["backlog_bits"] = pd.array(q, dtype="Float64")
            frames.append(pd.DataFrame(frame))
        return pd.concat(frames, ignore_index=True)

    def slots_frame(self) -> pd.DataFrame:
        """One row per (power-control slot, MBS drone): what ``slots.parquet`` holds
        (``uavcharge run --slots``). ``backlog_bits`` is Q at the slot's end, eq. (19)."""
        import pandas as pd

        n_s, n = self.tx_power_w.shape
        slot = np.repeat(np.arange(n_s), n)
        return pd.DataFrame(
            {
                "slot": slot,
                "time_s": slot * self.scenario.timing.slot_s,
                "index": np.tile(np.arange(n), n_s),
                "tx_power_w": self.tx_power_w.ravel(),
                "backlog_bits": self.backlog_bits[1:].ravel(),
                "in_service": self.mbs_alive[1:].ravel(),
            }
        )

    @cached_property
    def summary(self) -> RunSummary:
        """Flat metrics of the run (what ``summary.json`` and a sweep row hold)."""
        charger = self.residual_pct("charger")
        charger_s1 = self.residual_pct("charger", "after-stage1")
        mbs = self.residual_pct("mbs")
        alive = self.mbs_alive[1:]
        served = alive.sum()
        backlog = self.backlog_bits[1:].astype(np.float64)
        return RunSummary(
            scenario=self.scenario.name,
            seed=self.seed,
            policy_stage1=self.scenario.policy.stage1,
            policy_stage2=self.scenario.policy.stage2,
            policy_power=self.scenario.policy.power,
            n_mbs=int(mbs.size),
            n_chargers=int(charger.size),
            horizon_s=self.horizon_s,
            coverage_time_s=self.coverage_time_s,
            coverage_units=self.coverage_time_s / self.scenario.unit_time_s,
            coverage_censored=self.coverage_censored,
            mbs_drops=sum(e.kind == "mbs" for e in self.events),
            charger_drops=sum(e.kind == "charger" for e in self.events),
            mbs_alive_fraction_end=float(self.mbs_alive[-1].mean()),
            charger_alive_fraction_end=float(self.charger_alive[-1].mean()),
            mbs_residual_mean_pct=float(mbs.mean()),
            mbs_residual_std_pct=float(mbs.std()),
            charger_residual_mean_pct=float(charger.mean()),
            charger_residual_std_pct=float(charger.std()),
            charger_after_stage1_mean_pct=float(charger_s1.mean()),
            charger_after_stage1_std_pct=float(charger_s1.std()),
            mean_tx_power_w=float(self.tx_power_w[alive].mean()) if served else 0.0,
            mean_backlog_bits=float(backlog[alive].mean()) if served else 0.0,
            final_backlog_bits=float(backlog[-1][alive[-1]].mean()) if alive[-1].any() else 0.0,
            tower_output_j=self.ledger.tower_output_j,
            energy_delivered_to_mbs_j=float(self.extra.get("delivered_to_mbs_j", 0.0)),
            ledger_rel_error=self.ledger.rel_error,
            # solves that hit their time limit or fell back to the greedy answer
            solves_cut_short=sum(
                s in ("fallback", "feasible") for s in self.stage1_status + self.stage2_status
            ),
            elapsed_s=self.elapsed_s,
        )
