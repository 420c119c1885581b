"""Mean and 95 % confidence band over seeds of one metric against one parameter."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from scipy import stats

from uavcharge.sweep.collect import collect
from uavcharge.sweep.spec import SweepError
from uavcharge.sweep.store import SweepDir

__all__ = ["axis_label", "confidence_table", "plot_sweep"]

DEFAULT_HUE = "policy.stage2"
CONFIDENCE = 0.95
# Unit of a name by its suffix, the project's naming rule for SI quantities; longest first.
UNITS = {
    "_dbm_per_hz": "dBm/Hz",
    "_kg_m3": "kg/m³",
    "_pct": "%",
    "_bits": "bit",
    "_bps": "bit/s",
    "_mps": "m/s",
    "_m2": "m²",
    "_hz": "Hz",
    "_db": "dB",
    "_s": "s",
    "_m": "m",
    "_w": "W",
    "_j": "J",
}


def axis_label(name: str) -> str:
    """The column name with its unit, e.g. ``coverage_time_s [s]``."""
    unit = next((u for suffix, u in UNITS.items() if name.endswith(suffix)), None)
    return f"{name} [{unit}]" if unit else name


def confidence_table(frame: pd.DataFrame, x: str, y: str, hue: str | None) -> pd.DataFrame:
    """Per (hue, x): mean, t-interval half-width over seeds (NaN from one seed), count."""
    keys = [hue, x] if hue else [x]
    grouped = _hashable(frame, keys).groupby(keys, sort=True)[y]
    table = grouped.agg(["mean", "std", "count"]).reset_index()
    t_crit = stats.t.ppf(0.5 + CONFIDENCE / 2, table["count"] - 1)
    table["half_width"] = t_crit * table["std"] / np.sqrt(table["count"])
    return table


def plot_sweep(
    out_dir: str | Path, x: str, y: str, out: str | Path, hue: str | None = None
) -> Path:
    """Plot ``y`` against ``x``, one line per ``hue`` value, and save it to ``out``.

    ``hue`` defaults to ``policy.stage2`` when it varies, else to the first other parameter
    that varies. A parameter that varies within one (hue, x) point is refused, not averaged
    over; one zipped with ``x`` or ``hue`` is fine.
    """
    frame = collect(out_dir)
    if frame.empty:
        raise SweepError(f"{str(out_dir)!r} holds no finished runs to plot")
    params = SweepDir(Path(out_dir)).manifest()["parameters"]
    for option, name in (("--x", x), ("--hue", hue)):
        if name is not None and name not in params:
            raise SweepError(f"{option} {name}: not a parameter of the sweep ({', '.join(params)})")
    if hue == x:
        raise SweepError(f"--hue {hue}: the same as --x")
    metrics = [c for c in frame.columns if c not in params and c not in ("task_id", "seed")]
    if y not in metrics or not pd.api.types.is_numeric_dtype(frame[y]):
        numeric = [m for m in metrics if pd.api.types.is_numeric_dtype(frame[m])]
        raise SweepError(f"--y {y}: not a numeric metric of the runs ({', '.join(numeric)})")
    frame = _hashable(frame, params)
    varying = [p for p in params if frame[p].nunique() > 1]
    if hue is None:
        others = [p for p in varying if p != x]
        hue = DEFAULT_HUE if DEFAULT_HUE in others else next(iter(others), None)
    keys = [k for k in (hue, x) if k]
    rest = [p for p in varying if p not in keys]
    # A parameter zipped with x or hue is fixed within each line point; any other is refused.
    mixed = [p for p in rest if (frame.groupby(keys)[p].nunique() > 1).any()]
    if mixed:
        raise SweepError(
            f"{', '.join(mixed)} also vary: give one as --hue, or plot a subset of collect()"
        )
    table = confidence_table(frame.assign(**{y: frame[y].astype(float)}), x, y, hue)
    figure = _draw(table, x, y, hue)
    out = Path(out)
    try:
        figure.savefig(out, dpi=150)
    except (ValueError, OSError) as exc:  # unknown format, missing folder
        raise SweepError(f"--out {out}: {exc}") from None
    return out


def _draw(table: pd.DataFrame, x: str, y: str, hue: str | None) -> Figure:
    figure = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = figure.add_subplot()
    for label, part in table.groupby(hue, sort=True) if hue else [(None, table)]:
        xs, mean, half = part[x], part["mean"], part["half_width"].fillna(0.0)
        line = ax.plot(xs, mean, marker="o", label=None if label is None else str(label))[0]
        ax.fill_between(xs, mean - half, mean + half, color=line.get_color(), alpha=0.2)
    if pd.api.types.is_integer_dtype(table[x]):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # counts: no 3.2 drones
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(axis_label(y))
    seeds = int(table["count"].min())
    ax.set_title(f"mean and {CONFIDENCE:.0%} t-interval over seeds (n ≥ {seeds})", fontsize=10)
    if hue:
        ax.legend(title=hue)
    ax.grid(alpha=0.3)
    return figure


def _hashable(frame: pd.DataFrame, columns: list[Any]) -> pd.DataFrame:
    # List-valued parameters (e.g. power.tx_power_levels_w) come back as arrays: group by tuples.
    fixed = {
        c: frame[c].map(lambda v: tuple(v) if isinstance(v, list | np.ndarray) else v)
        for c in columns
        if frame[c].dtype == object
    }
    return frame.assign(**fixed) if fixed else frame
