"""State-of-charge strips: one row per drone, its SoC as a line inside the row, its matching
as bands behind it. The geometry, shared by the HTML viewer and the matplotlib plots."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from uavcharge.view.motion import Trips
from uavcharge.view.track import RunTrack

__all__ = ["BAND_TOWER", "BAND_TRANSFER", "Strips", "strip_rows", "strips"]

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]
Kind = Literal["mbs", "charger"]

BAND_TOWER = "on a tower plate"  # a charging drone charging at a tower (stage 1)
BAND_TRANSFER = "stage-2 transfer"  # a charging drone sending, its MBS drone receiving
LINE_TOP, LINE_BOTTOM = 0.08, 0.92  # inside row r: SoC 100 % at r + 0.08, 0 % at r + 0.92


@dataclass(frozen=True)
class Strips:
    """Rows run top to bottom: row r spans [r, r + 1] and shows drone ``drones[r]``.

    ``line_t_s`` / ``line_y`` are the SoC polyline of every row, [n_rows, n_points] with nan
    padding; ``bands`` maps a band name to (row, start, end) arrays; drops are (row, instant).
    """

    kind: Kind
    drones: IntArray  # [n_rows]
    of: int  # drones of this kind in the run
    line_t_s: Array  # [n_rows, n_units + 1]
    line_y: Array  # [n_rows, n_units + 1]
    bands: dict[str, tuple[IntArray, Array, Array]]
    drop_row: IntArray  # [n_drops]
    drop_s: Array  # [n_drops]

    @property
    def shown(self) -> str:
        """ " (40 of 1000: the first to drop)" when the strips show a selection, else ""."""
        n = self.drones.size
        return "" if n == self.of else f" ({n} of {self.of}: the first to drop)"


def strip_rows(drop_s: Array, cap: int) -> IntArray:
    """The drones that get a strip: all of them, or the ``cap`` that drop first, by index."""
    order = np.lexsort((np.arange(drop_s.size), drop_s))[:cap]
    return np.sort(order)


def strips(track: RunTrack, legs: Trips, kind: Kind, cap: int) -> Strips:
    """The strips of one drone kind; at most ``cap`` rows (the first drones to drop)."""
    c, u_s = track.scenario.timing.charge_phase_s, track.unit_s
    t0 = np.arange(track.n_units, dtype=np.float64) * u_s  # [n_units]
    if kind == "mbs":
        drop, energy = track.mbs_drop_s, track.mbs_energy_j
    elif kind == "charger":
        drop, energy = track.charger_drop_s, track.charger_energy_j
    else:
        raise ValueError(f"kind={kind!r} is not one of ['mbs', 'charger']")
    rows = strip_rows(drop, cap)
    row_of = np.full(drop.size, -1, dtype=np.int64)
    row_of[rows] = np.arange(rows.size)
    # stage-2 transfers: from the slot after arrival to the end of u^m
    u2, j2 = np.nonzero(~np.isnan(legs.transfer_start_s))
    begin = t0[u2] + c + legs.transfer_start_s[u2, j2]
    end = t0[u2] + u_s
    raw: dict[str, tuple[NDArray[np.integer[Any]], Array, Array]] = {}
    if kind == "mbs":
        who = track.stage2_assignment[u2, j2]
        raw[BAND_TRANSFER] = (who, begin, np.minimum(end, drop[who]))  # none after a drop
    else:
        u1, j1 = np.nonzero(track.stage1_assignment >= 0)
        raw[BAND_TOWER] = (j1, t0[u1] + legs.tower_leg_s[u1, j1], t0[u1] + c)
        raw[BAND_TRANSFER] = (j2, begin, end)
    bands = {}
    for name, (drones, b, e) in raw.items():
        keep = (row_of[drones] >= 0) & (e > b)
        bands[name] = (row_of[drones][keep], b[keep], e[keep])
    # SoC polyline: the boundary values; the first boundary past a drop becomes (drop, 0)
    t_b = np.broadcast_to(np.arange(track.n_units + 1) * u_s, (rows.size, track.n_units + 1))
    soc = energy[:, rows].T / track.capacity_j(kind)  # [n_rows, n_units + 1]
    d = drop[rows][:, None]
    live = (t_b < d).sum(axis=1, keepdims=True)  # live boundaries come first
    col = np.arange(t_b.shape[1])[None, :]
    at_drop = (col == live) & np.isfinite(d)
    line_t = np.where(col < live, t_b, np.where(at_drop, d, np.nan))
    line_soc = np.where(col < live, soc, np.where(at_drop, 0.0, np.nan))
    line_y = np.arange(rows.size)[:, None] + LINE_BOTTOM - (LINE_BOTTOM - LINE_TOP) * line_soc
    gone = np.isfinite(drop[rows])
    return Strips(
        kind=kind,
        drones=rows,
        of=drop.size,
        line_t_s=line_t,
        line_y=line_y,
        bands=bands,
        drop_row=np.flatnonzero(gone),
        drop_s=drop[rows][gone],
    )
