"""Grouped means with Student-t confidence intervals, and their ``mean ± std [low, high]`` text.

>>> import polars as pl
>>> from turbo.analysis.stats import mean_pm, summarise
>>> df = pl.DataFrame({"controller": ["bo"] * 3, "power": [4.18, 4.21, 4.24]})
>>> s = summarise(df, "controller", "power")
>>> s.select("controller", "variable", "n", "mean").to_dicts()
[{'controller': 'bo', 'variable': 'power', 'n': 3, 'mean': 4.21}]
>>> row = s.row(0, named=True)
>>> mean_pm(row["mean"], row["std"], (row["ci_low"], row["ci_high"]))
'4.21 ± 0.03 [4.14, 4.28]'
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import polars as pl
from scipy import stats as scipy_stats

from turbo.errors import InputError, OutOfRangeError

__all__ = ["mean_pm", "summarise"]

#: Columns of `summarise`'s result after the group keys.
SUMMARY_COLUMNS = ("variable", "n", "mean", "std", "ci_low", "ci_high")


def _names(x: str | Sequence[str]) -> list[str]:
    return [x] if isinstance(x, str) else list(x)


def summarise(
    df: pl.DataFrame,
    by: str | Sequence[str],
    values: str | Sequence[str],
    *,
    confidence: float = 0.95,
) -> pl.DataFrame:
    """Per group and value column: count, mean, sample std and the t confidence interval of the mean.

    The interval is ``mean ± t_{(1+confidence)/2, n-1} std / sqrt(n)`` (std with ddof = 1); it
    and the std are null for a group with fewer than two values. Nulls are left out of every
    statistic (and of ``n``); a NaN value makes the group's mean, std and interval NaN.

    Args:
        df: the data, one row per observation (e.g. one row per episode or training seed).
        by: group key column(s); an empty sequence gives one group over the whole frame.
        values: numeric column(s) to summarise.
        confidence: coverage of the interval, in (0, 1).

    Returns:
        One row per group and value, groups in order of first appearance and values in the
        order given: the ``by`` columns, then ``variable`` (str), ``n`` (int), ``mean``,
        ``std``, ``ci_low``, ``ci_high`` (float, in the units of the value).

    Raises:
        InputError: a column is missing, or a value column is also a key.
        OutOfRangeError: ``confidence`` is not in (0, 1).
    """
    keys = _names(by)
    cols = _names(values)
    if not 0.0 < confidence < 1.0:
        raise OutOfRangeError(f"confidence must be in (0, 1), got {confidence}")
    missing = [c for c in keys + cols if c not in df.columns]
    if missing:
        raise InputError(f"summarise: columns {missing} not in the frame (it has {df.columns})")
    if not cols:
        raise InputError("summarise: no value column given")
    if set(keys) & set(cols):
        raise InputError(f"summarise: {sorted(set(keys) & set(cols))} are both keys and values")

    aggs: list[pl.Expr] = []
    for j, c in enumerate(cols):
        v = pl.col(c).cast(pl.Float64)
        aggs += [
            v.count().alias(f"n{j}"),
            v.mean().alias(f"mean{j}"),
            v.std(ddof=1).alias(f"std{j}"),
        ]
    if keys:
        wide = df.group_by(keys, maintain_order=True).agg(aggs)
    else:
        wide = df.select(aggs)
    wide = wide.with_row_index("_group")
    long = pl.concat(
        [
            wide.select(
                "_group",
                *keys,
                pl.lit(c).alias("variable"),
                pl.col(f"n{j}").cast(pl.Int64).alias("n"),
                pl.col(f"mean{j}").alias("mean"),
                pl.col(f"std{j}").alias("std"),
            )
            for j, c in enumerate(cols)
        ],
        how="vertical",
    )
    long = long.with_row_index("_order").sort("_group", "_order").drop("_group", "_order")

    n = long["n"].to_numpy().astype(np.float64)
    dof = np.maximum(n - 1.0, 1.0)
    quantile = np.asarray(scipy_stats.t.ppf(0.5 + 0.5 * confidence, dof), dtype=np.float64)
    half = pl.col("std") * pl.Series("_q", quantile / np.sqrt(np.maximum(n, 1.0)))
    return long.with_columns(
        pl.when(pl.col("n") >= 2).then(pl.col("mean") - half).alias("ci_low"),
        pl.when(pl.col("n") >= 2).then(pl.col("mean") + half).alias("ci_high"),
    )


def _fmt(x: float, decimals: int) -> str:
    return f"{x:.{decimals}f}"


def mean_pm(
    mean: float | None,
    std: float | None = None,
    ci: tuple[float | None, float | None] | None = None,
    *,
    decimals: int = 2,
) -> str:
    """``"4.21 ± 0.03 [4.18, 4.24]"``: mean, ± the std, and the interval, at fixed decimals.

    Parts that are None or NaN are left out; a missing mean gives ``"–"``.

    Args:
        mean: the mean.
        std: the standard deviation (same units).
        ci: ``(low, high)`` bounds of the confidence interval (same units).
        decimals: digits after the decimal point.
    """
    if mean is None or math.isnan(mean):
        return "–"
    text = _fmt(mean, decimals)
    if std is not None and not math.isnan(std):
        text += f" ± {_fmt(std, decimals)}"
    if ci is not None:
        low, high = ci
        if low is not None and high is not None and not (math.isnan(low) or math.isnan(high)):
            text += f" [{_fmt(low, decimals)}, {_fmt(high, decimals)}]"
    return text
