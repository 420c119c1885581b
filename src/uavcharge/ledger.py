"""Energy ledger: where every joule of a run came from and went to."""

from __future__ import annotations

from dataclasses import asdict, dataclass

__all__ = ["Ledger"]


@dataclass(slots=True)
class Ledger:
    """Running totals in joules; sources on the left of the balance, sinks on the right.

    stored_start + tower_output = stored_end + tower_loss + transfer_loss + flight
    + hover + transmit + lost_with_drops
    """

    stored_start_j: float = 0.0  # batteries of all drones at t = 0
    tower_output_j: float = 0.0  # drawn from the towers' supply, eq. (3) / (eta_k eta_j)
    stored_end_j: float = 0.0  # batteries of the drones still in service at the end
    tower_loss_j: float = 0.0  # wireless loss on the tower -> charging-drone hop
    transfer_loss_j: float = 0.0  # wireless loss on the charging-drone -> MBS-drone hop
    flight_j: float = 0.0  # propulsion of charging drones in transit
    hover_j: float = 0.0  # hovering: MBS drones on station, charging drones waiting/transferring
    transmit_j: float = 0.0  # RF chain of the MBS drones (static + slope x radiated power)
    lost_with_drops_j: float = 0.0  # energy left in drones when they dropped (drop_soc)

    @property
    def sources_j(self) -> float:
        return self.stored_start_j + self.tower_output_j

    @property
    def sinks_j(self) -> float:
        return (
            self.stored_end_j
            + self.tower_loss_j
            + self.transfer_loss_j
            + self.flight_j
            + self.hover_j
            + self.transmit_j
            + self.lost_with_drops_j
        )

    @property
    def imbalance_j(self) -> float:
        return self.sources_j - self.sinks_j

    @property
    def rel_error(self) -> float:
        """|sources - sinks| / sources: 0 up to rounding for every run."""
        return abs(self.imbalance_j) / max(self.sources_j, 1e-300)

    def to_dict(self) -> dict[str, float]:
        out = asdict(self)
        out["imbalance_j"] = self.imbalance_j
        out["rel_error"] = self.rel_error
        return out
