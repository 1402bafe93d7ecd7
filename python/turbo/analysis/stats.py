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

Over training seeds, `seed_spread` gives the per-seed values, the median and the interquartile
range beside the mean and its interval, and leaves the interval out below `MIN_SEEDS_FOR_CI`
seeds (with two seeds the t quantile is 12.7, and the interval says nothing):

>>> from turbo.analysis.stats import seed_spread, spread_text
>>> s = seed_spread([4.1, 4.3, 4.2, 4.6])
>>> s.n, round(s.median, 2), (round(s.q1, 3), round(s.q3, 3))
(4, 4.25, (4.175, 4.375))
>>> spread_text(s, decimals=2)
'4.30 [3.96, 4.64]; median 4.25, IQR 4.17–4.38; per seed 4.10, 4.30, 4.20, 4.60'
>>> spread_text(seed_spread([4.1, 4.3]), decimals=2)
'4.20; median 4.20, IQR 4.15–4.25; per seed 4.10, 4.30'
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import polars as pl
from scipy import stats as scipy_stats

from turbo.errors import InputError, OutOfRangeError

__all__ = [
    "FEW_SEEDS_NOTE",
    "MIN_SEEDS_FOR_CI",
    "SeedSpread",
    "mean_ci",
    "mean_pm",
    "seed_spread",
    "spread_text",
    "summarise",
]

#: Columns of `summarise`'s result after the group keys.
SUMMARY_COLUMNS = ("variable", "n", "mean", "std", "ci_low", "ci_high")

#: Fewest training seeds for which a t interval is printed; below it the interval is left out
#: (with n = 2 the 95 % t quantile is 12.7), and a report says so once, `FEW_SEEDS_NOTE`.
MIN_SEEDS_FOR_CI = 3
FEW_SEEDS_NOTE = (
    f"intervals over fewer than {MIN_SEEDS_FOR_CI} training seeds are not meaningful and not shown"
)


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


def _fmt(x: float, decimals: int, fmt: str | None = None) -> str:
    return format(x, fmt) if fmt is not None else f"{x:.{decimals}f}"


def mean_pm(
    mean: float | None,
    std: float | None = None,
    ci: tuple[float | None, float | None] | None = None,
    *,
    decimals: int = 2,
    fmt: str | None = None,
) -> str:
    """``"4.21 ± 0.03 [4.18, 4.24]"``: mean, ± the std, and the interval, at fixed decimals.

    Parts that are None or NaN are left out; a missing mean gives ``"–"``.

    Args:
        mean: the mean.
        std: the standard deviation (same units).
        ci: ``(low, high)`` bounds of the confidence interval (same units).
        decimals: digits after the decimal point.
        fmt: a format spec (``".3g"``) used instead of ``decimals``.
    """
    if mean is None or math.isnan(mean):
        return "–"
    text = _fmt(mean, decimals, fmt)
    if std is not None and not math.isnan(std):
        text += f" ± {_fmt(std, decimals, fmt)}"
    if ci is not None:
        low, high = ci
        if low is not None and high is not None and not (math.isnan(low) or math.isnan(high)):
            text += f" [{_fmt(low, decimals, fmt)}, {_fmt(high, decimals, fmt)}]"
    return text


def _finite(x: float | None) -> bool:
    return x is not None and not math.isnan(x)


def mean_ci(
    mean: float | None,
    ci: tuple[float | None, float | None] | None,
    *,
    n: int,
    decimals: int = 2,
    fmt: str | None = None,
    min_n: int = MIN_SEEDS_FOR_CI,
) -> str:
    """``"4.40 [4.15, 4.65]"``: a mean and its interval; the mean alone when ``n < min_n`` (the
    report says once that such intervals are not shown, `FEW_SEEDS_NOTE`) and a missing mean as
    ``"–"``.

    Args:
        mean: the mean.
        ci: ``(low, high)`` of its confidence interval, or None.
        n: how many values (training seeds) the mean is over.
        decimals: digits after the point (ignored when ``fmt`` is given).
        fmt: a format spec (``".3g"``) for quantities whose precision is not a fixed decimal.
        min_n: fewest values for which the interval is printed.

    >>> mean_ci(4.4, (4.15, 4.65), n=3), mean_ci(4.4, (1.0, 7.8), n=2), mean_ci(4.4, None, n=1)
    ('4.40 [4.15, 4.65]', '4.40', '4.40')
    """
    spec = fmt if fmt is not None else f".{decimals}f"
    if not _finite(mean):
        return "–"
    assert mean is not None
    text = format(mean, spec)
    if n < min_n:
        return text
    if ci is not None and _finite(ci[0]) and _finite(ci[1]):
        return f"{text} [{format(ci[0], spec)}, {format(ci[1], spec)}]"
    return text


@dataclass(frozen=True)
class SeedSpread:
    """One quantity over training seeds (or winds): the values and their summaries.

    Attributes:
        values: the per-seed values, in the order given (NaN left out).
        n: how many.
        mean, std: mean and sample std (std NaN for one value).
        ci: the t interval of the mean at ``confidence``, or None below ``min_n_ci`` values.
        median, q1, q3: median and quartiles (linear interpolation, numpy's default).
    """

    values: tuple[float, ...]
    n: int
    mean: float
    std: float
    ci: tuple[float, float] | None
    median: float
    q1: float
    q3: float

    @property
    def iqr(self) -> float:
        return self.q3 - self.q1


def seed_spread(
    values: Sequence[float] | npt.ArrayLike, *, confidence: float = 0.95, min_n_ci: int = MIN_SEEDS_FOR_CI
) -> SeedSpread:
    """Per-seed values, mean ± t interval (only from ``min_n_ci`` values on), median and IQR.

    Args:
        values: ``(n,)`` one value per training seed; NaN values are left out.
        confidence: coverage of the interval, in (0, 1).
        min_n_ci: fewest values for which the interval is computed.

    Raises:
        InputError: no finite value.
        OutOfRangeError: ``confidence`` is not in (0, 1).
    """
    if not 0.0 < confidence < 1.0:
        raise OutOfRangeError(f"confidence must be in (0, 1), got {confidence}")
    x = np.asarray(values, dtype=np.float64).ravel()
    x = x[~np.isnan(x)]
    if x.size == 0:
        raise InputError("seed_spread: no finite value")
    n = int(x.size)
    mean = float(x.mean())
    std = float(x.std(ddof=1)) if n > 1 else math.nan
    ci: tuple[float, float] | None = None
    if n >= max(min_n_ci, 2):
        half = float(scipy_stats.t.ppf(0.5 + 0.5 * confidence, n - 1)) * std / math.sqrt(n)
        ci = (mean - half, mean + half)
    q1, median, q3 = (float(v) for v in np.percentile(x, [25.0, 50.0, 75.0]))
    return SeedSpread(tuple(float(v) for v in x), n, mean, std, ci, median, q1, q3)


def spread_text(s: SeedSpread, *, decimals: int = 2, per_seed: bool = True) -> str:
    """``"mean [CI]; median m, IQR q1–q3; per seed v1, v2, ..."`` for a `SeedSpread`."""
    text = mean_ci(s.mean, s.ci, n=s.n, decimals=decimals)
    if s.n > 1:
        text += f"; median {s.median:.{decimals}f}, IQR {s.q1:.{decimals}f}–{s.q3:.{decimals}f}"
    if per_seed and s.n > 1:
        text += "; per seed " + ", ".join(f"{v:.{decimals}f}" for v in s.values)
    return text
