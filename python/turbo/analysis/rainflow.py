"""Rainflow cycle counting (ASTM E1049-85, section 5.4.4) and damage-equivalent loads.

The history is first reduced to its reversals (turning points, with the first and last
samples kept and plateaus collapsed). The ASTM three-point algorithm then compares the most
recent range X with the previous range Y: when X >= Y, Y is counted as a full cycle, or as a
half cycle when it holds the starting point of the history (which then moves on). What is
left at the end (the residue) is counted as half cycles, one per range.

The damage-equivalent load (DEL) is the range of the constant-amplitude load that, repeated
``N_eq`` times, does the same Palmgren-Miner damage as the counted cycles on an S-N (Wöhler)
curve of inverse slope ``m``:

    DEL = (sum_i n_i S_i^m / N_eq)^(1/m),

with ``n_i`` = 1 for full cycles and 0.5 for half cycles, and ``S_i`` their ranges (no mean
stress correction). By default ``N_eq = frequency_hz * duration_s``, the "short-term DEL" at
an equivalent frequency of 1 Hz over the record that is common practice in wind-energy load
analysis (IEC 61400-13 style load post-processing and the NREL MLife tool, Hayman 2012, both
use it); ``m = 10`` is the usual exponent for glass-fibre composite blades (3 to 5 for welded
steel, e.g. towers). The DEL has the units of the series (a range, not an amplitude).

>>> import numpy as np
>>> from turbo.analysis.rainflow import count_cycles, damage_equivalent_load
>>> cycles = count_cycles([-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0])  # ASTM E1049 Fig. 6
>>> [(float(r), float(c)) for r, c in zip(*cycles.by_range())]
[(3.0, 0.5), (4.0, 1.5), (6.0, 0.5), (8.0, 1.0), (9.0, 0.5)]
>>> t = np.arange(0, 4001) * 0.025  # a 100-s record at 40 Hz: 10 periods of a 0.1-Hz swing
>>> swing = 3.0 * np.cos(0.2 * np.pi * t)
>>> round(damage_equivalent_load(swing, n_equivalent=10), 6)  # 10 cycles of range 6
6.0
>>> round(damage_equivalent_load(swing, duration_s=100.0), 3)  # N_eq = 100: 6 (10/100)^(1/10)
4.766

From a step log of `turbo.plant.rollout` (blade-root flapwise moment, N m, dt = 0.025 s; the
loads channels are filled with ``aero="bem"`` only, and are zero with the surface lookup):

>>> from turbo.plant import EnvSpec, rollout
>>> _, logs = rollout(EnvSpec(case="A", aero="bem", episode_steps=200), "baseline", [0], log=True)
>>> flap = logs[0]["flap_moment"].to_numpy()
>>> damage_equivalent_load(flap, duration_s=flap.size * 0.025) > 0.0
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from turbo.errors import InputError, NonFiniteError, OutOfRangeError, ShapeError

__all__ = ["CycleCounts", "count_cycles", "damage_equivalent_load", "reversals"]


@dataclass(frozen=True)
class CycleCounts:
    """Counted cycles, one entry per full or half cycle, in the order they were closed.

    Attributes:
        ranges: ``(k,)`` peak-to-valley ranges, in the units of the series (always >= 0).
        means: ``(k,)`` cycle means ``(peak + valley) / 2``.
        counts: ``(k,)`` 1.0 for a full cycle, 0.5 for a half cycle.
        start: ``(k,)`` sample index (into the original series) of the cycle's first reversal.
        end: ``(k,)`` sample index of the cycle's second reversal.
    """

    ranges: npt.NDArray[np.float64]
    means: npt.NDArray[np.float64]
    counts: npt.NDArray[np.float64]
    start: npt.NDArray[np.intp]
    end: npt.NDArray[np.intp]

    @property
    def total(self) -> float:
        """Number of cycles, half cycles counting 0.5."""
        return float(self.counts.sum())

    def by_range(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """The classic cycle table: ``(ranges, counts)``, unique ranges ascending, counts summed.

        Ranges are grouped by exact equality; round the series first to bin them.
        """
        if self.ranges.size == 0:
            return np.empty(0), np.empty(0)
        unique, inverse = np.unique(self.ranges, return_inverse=True)
        return unique, np.bincount(inverse, weights=self.counts).astype(np.float64)


def _as_series(series: npt.ArrayLike) -> npt.NDArray[np.float64]:
    x = np.asarray(series, dtype=np.float64)
    if x.ndim != 1:
        raise ShapeError(f"a load history must be one-dimensional, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = int(np.flatnonzero(~np.isfinite(x))[0])
        raise NonFiniteError(f"load history has a non-finite value {x[bad]} at index {bad}")
    return x


def _reversal_indices(x: npt.NDArray[np.float64]) -> npt.NDArray[np.intp]:
    if x.size < 2:
        return np.arange(x.size, dtype=np.intp)
    # Collapse plateaus: keep the first sample of each run of equal values.
    keep = np.flatnonzero(np.concatenate(([True], np.diff(x) != 0.0)))
    if keep.size < 3:
        return keep.astype(np.intp)
    slope = np.sign(np.diff(x[keep]))
    turning = np.flatnonzero(slope[1:] != slope[:-1]) + 1
    return np.concatenate(([keep[0]], keep[turning], [keep[-1]])).astype(np.intp)


def reversals(series: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.intp]]:
    """Turning points of a load history, with its first and last samples.

    Args:
        series: ``(n,)`` load history (any unit), finite.

    Returns:
        ``(values, indices)``: ``(r,)`` reversal values, alternating peaks and valleys, and their
        ``(r,)`` indices into ``series`` (the first sample of a plateau).
    """
    x = _as_series(series)
    idx = _reversal_indices(x)
    return x[idx], idx


def count_cycles(series: npt.ArrayLike) -> CycleCounts:
    """ASTM E1049-85 rainflow count (three-point algorithm, residue as half cycles).

    Args:
        series: ``(n,)`` load history (any unit), finite.

    Returns:
        The counted cycles; empty for fewer than two distinct values.
    """
    values, indices = reversals(series)
    ranges: list[float] = []
    means: list[float] = []
    counts: list[float] = []
    start: list[int] = []
    end: list[int] = []

    def record(a: int, b: int, count: float) -> None:
        ranges.append(abs(float(values[b] - values[a])))
        means.append(0.5 * float(values[a] + values[b]))
        counts.append(count)
        start.append(int(indices[a]))
        end.append(int(indices[b]))

    stack: list[int] = []  # positions in `values` not yet discarded; stack[0] is the start point
    for k in range(values.size):
        stack.append(k)
        while len(stack) >= 3:
            x_range = abs(values[stack[-1]] - values[stack[-2]])
            y_range = abs(values[stack[-2]] - values[stack[-3]])
            if x_range < y_range:
                break
            if len(stack) == 3:
                # Y holds the starting point: half a cycle, and the start moves to Y's second point.
                record(stack[0], stack[1], 0.5)
                stack.pop(0)
            else:
                record(stack[-3], stack[-2], 1.0)
                last = stack.pop()
                del stack[-2:]
                stack.append(last)
    for a, b in zip(stack[:-1], stack[1:]):
        record(a, b, 0.5)
    return CycleCounts(
        ranges=np.asarray(ranges, dtype=np.float64),
        means=np.asarray(means, dtype=np.float64),
        counts=np.asarray(counts, dtype=np.float64),
        start=np.asarray(start, dtype=np.intp),
        end=np.asarray(end, dtype=np.intp),
    )


def damage_equivalent_load(
    series: npt.ArrayLike,
    *,
    wohler_exponent: float = 10.0,
    n_equivalent: float | None = None,
    duration_s: float | None = None,
    frequency_hz: float = 1.0,
) -> float:
    """Damage-equivalent load range ``(sum n_i S_i^m / N_eq)^(1/m)`` of a load history.

    Args:
        series: ``(n,)`` load history, e.g. a blade-root flapwise moment in N m.
        wohler_exponent: S-N curve inverse slope ``m`` (10 for composite blades).
        n_equivalent: number of equivalent cycles ``N_eq``; give this or ``duration_s``.
        duration_s: record length in s (``n * dt_s`` for a step log); then
            ``N_eq = frequency_hz * duration_s``.
        frequency_hz: equivalent-load frequency in Hz (1 Hz by convention).

    Returns:
        The DEL, a range in the units of ``series``; 0.0 when there is no cycle.

    Raises:
        InputError: neither or both of ``n_equivalent`` and ``duration_s`` are given.
        OutOfRangeError: a non-positive exponent, count, duration or frequency.
    """
    if (n_equivalent is None) == (duration_s is None):
        raise InputError(
            "give exactly one of n_equivalent and duration_s (then N_eq = frequency_hz * duration_s)"
        )
    if not (np.isfinite(wohler_exponent) and wohler_exponent > 0.0):
        raise OutOfRangeError(f"wohler_exponent must be positive and finite, got {wohler_exponent}")
    if n_equivalent is None:
        assert duration_s is not None
        if not (np.isfinite(duration_s) and duration_s > 0.0):
            raise OutOfRangeError(f"duration_s must be positive and finite, got {duration_s}")
        if not (np.isfinite(frequency_hz) and frequency_hz > 0.0):
            raise OutOfRangeError(f"frequency_hz must be positive and finite, got {frequency_hz}")
        n_eq = frequency_hz * duration_s
    else:
        n_eq = n_equivalent
    if not (np.isfinite(n_eq) and n_eq > 0.0):
        raise OutOfRangeError(f"n_equivalent must be positive and finite, got {n_eq}")
    cycles = count_cycles(series)
    if cycles.ranges.size == 0:
        return 0.0
    m = float(wohler_exponent)
    # Scale by the largest range before the power, so that m = 10 on N m loads cannot overflow.
    s_max = float(cycles.ranges.max())
    if s_max == 0.0:
        return 0.0
    damage = float(np.sum(cycles.counts * (cycles.ranges / s_max) ** m))
    return s_max * float((damage / n_eq) ** (1.0 / m))
