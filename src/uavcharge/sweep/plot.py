"""Mean and 95 % confidence band over seeds of one metric against one parameter, or each
hue value's difference from a reference paired by seed (``--vs``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from uavcharge.sweep.columns import label, unit
from uavcharge.sweep.compare import (
    CONFIDENCE,
    confidence_table,
    default_hue,
    hashable,
    paired_table,
)
from uavcharge.sweep.spec import SweepError
from uavcharge.sweep.store import SweepDir
from uavcharge.sweep.table import collect

__all__ = ["plot_sweep", "sweep_figure"]


def sweep_figure(
    out_dir: str | Path, x: str, y: str, hue: str | None = None, vs: str | None = None
) -> tuple[Figure, pd.DataFrame]:
    """The figure of :func:`plot_sweep` and the table its lines are drawn from.

    Without ``vs``: per (hue, x) the mean of ``y`` over seeds and its t-interval
    (:func:`~uavcharge.sweep.compare.confidence_table`). With ``vs``: per (hue, x) the mean of
    ``y`` minus that of ``hue = vs`` in the same seed, and its t-interval
    (:func:`~uavcharge.sweep.compare.paired_table`).
    """
    frame = collect(out_dir)
    if frame.empty:
        raise SweepError(f"{str(out_dir)!r} holds no finished runs to plot")
    params = SweepDir(Path(out_dir)).manifest().parameters
    for option, name in (("--x", x), ("--hue", hue)):
        if name is not None and name not in params:
            raise SweepError(f"{option} {name}: not a parameter of the sweep ({', '.join(params)})")
    if hue == x:
        raise SweepError(f"--hue {hue}: the same as --x")
    metrics = [c for c in frame.columns if c not in params and c not in ("task_id", "seed")]
    if y not in metrics or not pd.api.types.is_numeric_dtype(frame[y]):
        numeric = [m for m in metrics if pd.api.types.is_numeric_dtype(frame[m])]
        raise SweepError(f"--y {y}: not a numeric metric of the runs ({', '.join(numeric)})")
    frame = hashable(frame, params)
    hue = hue or default_hue(frame, params, x)
    keys = [k for k in (hue, x) if k]
    varying = [p for p in params if frame[p].nunique() > 1]
    # A parameter zipped with x or hue is fixed within each line point; any other is refused.
    mixed = [p for p in varying if p not in keys and (frame.groupby(keys)[p].nunique() > 1).any()]
    if mixed:
        raise SweepError(
            f"{', '.join(mixed)} also vary: give one as --hue, or plot a subset of collect()"
        )
    frame = frame.assign(**{y: frame[y].astype(float)})
    if vs is None:
        table = confidence_table(frame, keys, y)
        return _draw(table, x, hue, axis_label=label(y), reference=None), table
    if hue is None:
        raise SweepError(f"--vs {vs}: no parameter but --x varies, so there is nothing to pair")
    table = paired_table(frame, params, hue, vs, [y])
    if x not in table.columns:
        raise SweepError(f"--x {x} is zipped with --hue {hue}: no two runs share an x and a seed")
    found = unit(y)
    axis = f"Δ {y} vs {hue} = {vs}" + (f" [{found}]" if found else "")
    lines = table.rename(columns={"mean_diff": "mean", "n_pairs": "count"})
    return _draw(lines, x, hue, axis_label=axis, reference=vs), table


def plot_sweep(
    out_dir: str | Path,
    x: str,
    y: str,
    out: str | Path,
    hue: str | None = None,
    vs: str | None = None,
) -> Path:
    """Plot ``y`` against ``x``, one line per ``hue`` value, and save it to ``out``.

    ``hue`` defaults to ``policy.stage2`` when it varies, else to the first other parameter
    that varies. A parameter that varies within one (hue, x) point is refused, not averaged
    over; one zipped with ``x`` or ``hue`` is fine. ``vs`` (a value of ``hue``) plots every
    other hue value's difference from it, paired by seed; see :func:`sweep_figure`.
    """
    figure, _ = sweep_figure(out_dir, x, y, hue=hue, vs=vs)
    out = Path(out)
    try:
        figure.savefig(out, dpi=150)
    except (ValueError, OSError) as exc:  # unknown format, missing folder
        raise SweepError(f"--out {out}: {exc}") from None
    return out


def _draw(
    table: pd.DataFrame, x: str, hue: str | None, *, axis_label: str, reference: str | None
) -> Figure:
    figure = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = figure.add_subplot()
    if reference is not None:
        ax.axhline(0.0, color="black", linewidth=1.0, label=f"{reference} (reference)")
    for name, part in table.groupby(hue, sort=True) if hue else [(None, table)]:
        part = part.sort_values(x)
        xs, mean, half = part[x], part["mean"], part["half_width"].fillna(0.0)
        line = ax.plot(xs, mean, marker="o", label=None if name is None else str(name))[0]
        ax.fill_between(xs, mean - half, mean + half, color=line.get_color(), alpha=0.2)
    if pd.api.types.is_integer_dtype(table[x]):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # counts: no 3.2 drones
    ax.set_xlabel(label(x))
    ax.set_ylabel(axis_label)
    n = int(table["count"].min())
    what = "paired by seed: mean difference" if reference is not None else "mean"
    counted = "pairs" if reference is not None else "seeds"
    ax.set_title(f"{what} and {CONFIDENCE:.0%} t-interval over seeds (n ≥ {n} {counted})")
    ax.title.set_fontsize(10)
    if hue:
        ax.legend(title=hue)
    ax.grid(alpha=0.3)
    return figure
