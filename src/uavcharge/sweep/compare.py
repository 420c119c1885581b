"""Statistics over seeds of a collected sweep: t-intervals of means, and paired differences.

Runs of one seed share their random draws (layout, initial energies, arrivals) whatever the
policy, so the difference of two policies seed by seed (common random numbers) has a much
narrower interval than the two means apart; :func:`paired_table` gives it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from uavcharge.sweep.columns import unit
from uavcharge.sweep.spec import SweepError

__all__ = ["CONFIDENCE", "DEFAULT_HUE", "confidence_table", "default_hue", "paired_table"]

CONFIDENCE = 0.95
DEFAULT_HUE = "policy.stage2"
NOT_METRICS = ("task_id", "seed", "status", "elapsed_s")  # columns never compared


def confidence_table(frame: pd.DataFrame, by: list[str], y: str) -> pd.DataFrame:
    """Per group ``by``: mean, std, count and t-interval half-width (NaN from one seed) of ``y``.

    The half-width is ``t(0.975, n - 1) · s / √n`` over the n rows of the group.
    """
    grouped = hashable(frame, by).groupby(by, sort=True)[y]
    table = grouped.agg(["mean", "std", "count"]).reset_index()
    t_crit = stats.t.ppf(0.5 + CONFIDENCE / 2, table["count"] - 1)
    table["half_width"] = t_crit * table["std"] / np.sqrt(table["count"])
    return table


def default_hue(frame: pd.DataFrame, params: list[str], x: str | None) -> str | None:
    """``policy.stage2`` when it varies, else the first other varied parameter, else None."""
    varying = [p for p in params if p != x and hashable(frame, [p])[p].nunique() > 1]
    return DEFAULT_HUE if DEFAULT_HUE in varying else next(iter(varying), None)


def paired_table(
    frame: pd.DataFrame, params: list[str], hue: str, vs: str, metrics: list[str] | None = None
) -> pd.DataFrame:
    """Each ``hue`` value's difference from ``hue = vs``, paired by seed, with its t-interval.

    Runs pair when they share the seed and every varied parameter but ``hue`` (and those zipped
    with it). One row per (hue value, those parameters, metric): ``mean_diff`` (value minus the
    reference's, averaged over the pairs), ``half_width`` of its 95 % t-interval (NaN from one
    pair), ``n_pairs``, and the metric's ``unit``. ``vs`` is matched as text, so ``--vs 10``
    finds the number 10. ``metrics`` default to every numeric column but ids and times.
    """
    frame = hashable(frame, params)
    if hue not in params:
        raise SweepError(f"--hue {hue}: not a parameter of the sweep ({', '.join(params)})")
    values = {str(v): v for v in frame[hue].unique()}
    if vs not in values:
        raise SweepError(f"--vs {vs}: not a value of {hue} ({', '.join(sorted(values))})")
    if metrics is None:
        metrics = [
            c
            for c in frame.columns
            if c not in params and c not in NOT_METRICS and _numeric(frame[c])
        ]
    varying = [p for p in params if frame[p].nunique() > 1]
    keys = [p for p in varying if p != hue and not _determined_by(frame, p, hue)]
    if frame.duplicated([*keys, hue, "seed"]).any():
        raise SweepError(f"more than one run per ({', '.join([*keys, hue])}, seed): cannot pair")
    columns = [*keys, hue, "seed"]
    long = frame[columns + metrics].melt(id_vars=columns, var_name="metric", value_name="value")
    long["value"] = long["value"].astype(float)
    wide = long.pivot(index=[*keys, "seed", "metric"], columns=hue, values="value")
    reference = wide[values[vs]]
    others = [c for c in wide.columns if str(c) != vs]
    diffs = (
        wide[others]
        .sub(reference, axis=0)
        .rename_axis(columns=hue)
        .stack(future_stack=True)
        .dropna()
        .rename("diff")  # type: ignore[call-overload]  # stack of one level: a Series
        .reset_index()
    )
    if diffs.empty:
        raise SweepError(f"no run pairs with a run of {hue} = {vs} by seed: nothing to compare")
    table = confidence_table(diffs, [hue, *keys, "metric"], "diff")
    table = table.rename(columns={"mean": "mean_diff", "count": "n_pairs"})
    table = table.assign(unit=table["metric"].map(unit), vs=values[vs])
    table = table[[hue, *keys, "metric", "unit", "vs", "mean_diff", "half_width", "n_pairs"]]
    order = {m: i for i, m in enumerate(metrics)}
    return table.sort_values(
        [hue, *keys, "metric"], key=lambda c: c.map(order) if c.name == "metric" else c
    ).reset_index(drop=True)


def hashable(frame: pd.DataFrame, columns: list[Any]) -> pd.DataFrame:
    """List-valued parameters (e.g. power.tx_power_levels_w) as tuples, so they group."""
    fixed = {
        c: frame[c].map(lambda v: tuple(v) if isinstance(v, list | np.ndarray) else v)
        for c in columns
        if frame[c].dtype == object
    }
    return frame.assign(**fixed) if fixed else frame


def _determined_by(frame: pd.DataFrame, p: str, hue: str) -> bool:
    # A parameter zipped with the hue takes one value per hue value: runs never share it.
    return bool((frame.groupby(hue)[p].nunique() <= 1).all())


def _numeric(column: pd.Series) -> bool:
    return pd.api.types.is_numeric_dtype(column) or pd.api.types.is_bool_dtype(column)
