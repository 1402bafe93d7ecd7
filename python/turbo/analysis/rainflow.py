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
stress correction). By default ``N_eq = reference_hz * duration_s``, the "short-term DEL" at
an equivalent frequency of 1 Hz over the record that is common practice in wind-energy load
analysis (IEC 61400-13 style load post-processing and the NREL MLife tool, Hayman 2012, both
use it); ``m = 10`` is the usual exponent for glass-fibre composite blades (3 to 5 for welded
steel, e.g. towers: `TOWER_WOHLER_M`, `BLADE_WOHLER_M`, `CHANNEL_WOHLER_M`). The DEL has the
units of the series (a range, not an amplitude).

Two counts are offered (``bins`` of `damage_equivalent_load`):

- ``bins=None``: the unbinned ASTM count above (`count_cycles`), residue as half cycles.
- ``bins=k``: the count of pCrunch 2.1.5's ``FatigueParams(slope=m, bins=k).compute_del(x, T)``
  (NREL's post-processor, which counts with fatpack 0.7): the samples are first put in
  ``PCRUNCH_LOAD_CLASSES + 1`` = 257 load classes of equal width (the class boundaries run from
  ``min - w/2`` to ``max + w/2``, ``w = (max - min) / 256``; a sample on a boundary goes to the
  class above) and replaced by their class centres; the reversals of that series are counted
  with the four-point rainflow rule, and the residue is closed by counting the residue followed
  by itself once more, so that every cycle is a full one. The ranges are then put in ``k`` bins
  of equal width between the *smallest and the largest* counted range (numpy's histogram, with
  ``k`` halved until the bins' edges are distinct, as pCrunch does) and each bin's cycles are
  given the range at the bin's centre. pCrunch and fatpack are not needed.

When all the counted ranges are equal, numpy's bins span that range +- 0.5 in the series' own
units, so the range counted is a bin centre off by 0.5/k or so (a pure sine): such a DEL then
depends on the units and does not scale with the load. More generally, the 256-class
quantisation and the binning make the pCrunch count sensitive to the last digits of the data:
a peak on a class boundary moves a whole class when the series is rounded or rescaled, and
with it the range of every cycle it closes (and, if it is the largest range, every bin's
centre). On a 600-s OpenFAST record in kN m, rounding to 7 significant digits or converting to
N m moves some channels' binned DEL by up to about 1e-3 (relative); the unbinned count moves by
less than 1e-6.

>>> import numpy as np
>>> from turbo.analysis.rainflow import count_cycles, damage_equivalent_load
>>> cycles = count_cycles([-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0])  # ASTM E1049 Fig. 6
>>> [(float(r), float(c)) for r, c in zip(*cycles.by_range())]
[(3.0, 0.5), (4.0, 1.5), (6.0, 0.5), (8.0, 1.0), (9.0, 0.5)]
>>> t = np.arange(0, 4001) * 0.025  # a 100-s record at 40 Hz: 10 periods of a 0.1-Hz swing
>>> swing = 3.0 * np.cos(0.2 * np.pi * t)
>>> round(damage_equivalent_load(swing, n_equivalent=10), 6)  # 10 cycles of range 6
6.0
>>> round(damage_equivalent_load(swing, wohler_m=10, duration_s=100.0), 3)  # 6 (10/100)^(1/10)
4.766
>>> round(damage_equivalent_load(swing, wohler_m=10, duration_s=100.0, bins=100), 3)  # range 6.005
4.77

From a step log of `turbo.plant.rollout` (blade-root flapwise moment, N m, dt = 0.025 s; the
loads channels are filled with ``aero="bem"`` only, and are zero with the surface lookup):

>>> from turbo.plant import EnvSpec, rollout
>>> _, logs = rollout(EnvSpec(case="A", aero="bem", episode_steps=200), "baseline", [0], log=True)
>>> flap = logs[0]["flap_moment"].to_numpy()
>>> damage_equivalent_load(flap, wohler_m=BLADE_WOHLER_M, duration_s=flap.size * 0.025) > 0.0
True

Every Wöhler channel of an OpenFAST output table (a polars or pandas frame, or a mapping of
columns, here kN m at 20 Hz), as pCrunch counts them, over 30-600 s of a 600-s record: 57
cycles of range 20000 kN m in 570 s give 20000 (57/570)^(1/4) at m = 4, and 114 of 4000 give
4000 (114/570)^(1/10) at m = 10:

>>> t = np.arange(12001) * 0.05
>>> record = {
...     "Time": t,
...     "TwrBsMyt": 5e4 + 1e4 * np.cos(2 * np.pi * t / 10.0),
...     "RootMyb1": 6e3 + 2e3 * np.cos(2 * np.pi * t / 5.0),
... }
>>> {k: round(v, 1) for k, v in channel_dels(record, 570.0, start_s=30.0).items()}
{'TwrBsMyt': 11246.8, 'RootMyb1': 3405.4}
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Final, Protocol

import numpy as np
import numpy.typing as npt

from turbo.errors import ArgumentError, InputError, NonFiniteError, OutOfRangeError, ShapeError

__all__ = [
    "BLADE_WOHLER_M",
    "CHANNEL_WOHLER_M",
    "PCRUNCH_LOAD_CLASSES",
    "SHAFT_WOHLER_M",
    "TIME_COLUMN",
    "TOWER_WOHLER_M",
    "CycleCounts",
    "channel_dels",
    "count_cycles",
    "damage_equivalent_load",
    "reversals",
]

#: Wöhler (S-N curve) inverse slope ``m`` of welded-steel tower sections (tower-base moments).
TOWER_WOHLER_M: Final[float] = 4.0
#: Wöhler inverse slope ``m`` of the steel low-speed shaft (shaft torque).
SHAFT_WOHLER_M: Final[float] = 4.0
#: Wöhler inverse slope ``m`` of glass-fibre composite blades (blade-root moments).
BLADE_WOHLER_M: Final[float] = 10.0

#: Wöhler exponent of each OpenFAST load channel that `channel_dels` counts, by channel name
#: (tower-base fore-aft and side-side moments, low-speed shaft torque, blade-1 root flapwise and
#: edgewise moments).
CHANNEL_WOHLER_M: Final[Mapping[str, float]] = MappingProxyType(
    {
        "TwrBsMyt": TOWER_WOHLER_M,
        "TwrBsMxt": TOWER_WOHLER_M,
        "LSShftTq": SHAFT_WOHLER_M,
        "RootMyb1": BLADE_WOHLER_M,
        "RootMxb1": BLADE_WOHLER_M,
    }
)

#: The time column of an OpenFAST output table, in s (`channel_dels`'s ``start_s``).
TIME_COLUMN: Final[str] = "Time"

#: Load classes of pCrunch's reversal quantisation (its ``fatpack.find_reversals(x, k=256)``).
PCRUNCH_LOAD_CLASSES: Final[int] = 256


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
        raise ShapeError(f"series: a load history must be one-dimensional, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = int(np.flatnonzero(~np.isfinite(x))[0])
        raise NonFiniteError(f"series: the load history has a non-finite value {x[bad]} at index {bad}")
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


def _quantised(x: npt.NDArray[np.float64], classes: int) -> npt.NDArray[np.float64]:
    """``x`` with each sample replaced by the centre of its load class, as fatpack's
    ``find_reversals(x, k=classes)`` classifies them (the same floating-point operations)."""
    x_min, x_max = x.min(), x.max()
    half = (x_max - x_min) / (2.0 * classes)
    boundaries = np.linspace(x_min - half, x_max + half, classes + 2)
    width = boundaries[1] - boundaries[0]
    index = np.digitize(x, boundaries)
    return np.asarray(boundaries[0] + width / 2.0 + (index - 1) * width, dtype=np.float64)


def _four_point(values: Sequence[float]) -> tuple[list[float], list[float]]:
    """Four-point rainflow pass over a reversal sequence: the ranges of the closed (full)
    cycles, and the residue (the reversals left open)."""
    ranges: list[float] = []
    residue: list[float] = []
    for v in values:
        residue.append(v)
        while len(residue) >= 4:
            s0, s1, s2, s3 = residue[-4:]
            inner = abs(s2 - s1)
            if inner <= abs(s1 - s0) and inner <= abs(s3 - s2):
                ranges.append(inner)
                del residue[-3:-1]
            else:
                break
    return ranges, residue


def _repeated(residue: list[float]) -> list[float]:
    """The residue followed by itself, joined so that the sequence still alternates (fatpack's
    ``concatenate_reversals(residue, residue)``)."""
    start, end, join = residue[1] - residue[0], residue[-1] - residue[-2], residue[0] - residue[-1]
    keep_first = join * end < 0.0  # the join turns: keep the second copy's first point
    keep_last = (start * end > 0.0) == keep_first  # and the first copy's last point
    return residue[: len(residue) if keep_last else -1] + residue[0 if keep_first else 1 :]


def _pcrunch_ranges(x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Ranges of the full cycles pCrunch 2.1.5 counts (``fatpack.find_rainflow_ranges(x, k=256)``):
    quantised reversals, four-point count, residue closed by repeating it once."""
    z = _quantised(x, PCRUNCH_LOAD_CLASSES)
    values: list[float] = z[_reversal_indices(z)].tolist()
    if len(values) < 2:
        return np.empty(0)
    closed, residue = _four_point(values)
    from_residue, _ = _four_point(_repeated(residue))
    return np.asarray(closed + from_residue, dtype=np.float64)


def _range_histogram(
    ranges: npt.NDArray[np.float64], bins: int
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.float64]]:
    """numpy's ``histogram(ranges, bins)``, with pCrunch's fallback: when the ranges are too close
    together for ``bins`` distinct bin edges, the bins are halved until they fit."""
    while True:
        try:
            hist, edges = np.histogram(ranges, bins=bins)
        except ValueError:  # "Too many bins for data range"; one bin always fits
            if bins <= 1:
                raise
            bins = int(bins * 0.5)
        else:
            return hist, edges


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ArgumentError(f"{name} must be a number, got {type(value).__name__}")
    if not (math.isfinite(value) and value > 0.0):
        raise OutOfRangeError(f"{name} must be positive and finite, got {value}")
    return float(value)


def _one_of(name: str, value: float | None, old_name: str, old_value: float | None, default: float) -> float:
    """The value of an argument that also goes by an older keyword, checked positive."""
    if value is not None and old_value is not None:
        raise InputError(f"give {name} or its older name {old_name}, not both")
    if value is not None:
        return _positive(name, value)
    return _positive(old_name, old_value) if old_value is not None else default


def damage_equivalent_load(
    series: npt.ArrayLike,
    *,
    wohler_m: float | None = None,
    duration_s: float | None = None,
    bins: int | None = None,
    reference_hz: float | None = None,
    n_equivalent: float | None = None,
    wohler_exponent: float | None = None,
    frequency_hz: float | None = None,
) -> float:
    """Damage-equivalent load range ``(sum n_i S_i^m / N_eq)^(1/m)`` of a load history.

    Args:
        series: ``(n,)`` load history, e.g. a blade-root flapwise moment in kN m; finite, and at
            least 2 samples when ``duration_s`` is given.
        wohler_m: S-N curve inverse slope ``m`` (default 10, `BLADE_WOHLER_M`; 4 for steel).
        duration_s: record length ``T`` in s; then ``N_eq = reference_hz * duration_s``. Give
            this or ``n_equivalent``.
        bins: ``None`` for the unbinned ASTM E1049 count (residue as half cycles); an integer
            ``k`` >= 1 for pCrunch's count (quantised to 256 load classes, residue closed as
            full cycles, ranges in ``k`` bins and taken at the bins' centres; see the module
            notes). ``bins=100`` equals pCrunch 2.1.5's
            ``FatigueParams(slope=m, bins=100).compute_del(series, duration_s)``.
        reference_hz: equivalent-load frequency in Hz (default 1 Hz).
        n_equivalent: number of equivalent cycles ``N_eq``, instead of ``duration_s``.
        wohler_exponent: older name of ``wohler_m``.
        frequency_hz: older name of ``reference_hz``.

    Returns:
        The DEL, a range in the units of ``series``; 0.0 when there is no cycle (a constant
        series, or with ``n_equivalent``, fewer than 2 samples).

    Raises:
        InputError: neither or both of ``n_equivalent`` and ``duration_s``, an argument and its
            older name, or ``reference_hz`` with ``n_equivalent``, are given.
        ArgumentError: an exponent, duration or frequency that is not a number, or a ``bins``
            that is not an integer.
        OutOfRangeError: a non-positive exponent, duration, frequency, count or ``bins``.
        NonFiniteError: a non-finite sample.
        ShapeError: a ``series`` that is not one-dimensional, or shorter than 2 samples with
            ``duration_s``.

    With ``bins``, two degenerate cases differ from pCrunch on purpose. Where fatpack finds
    fewer than two reversals (a monotone series after quantisation), pCrunch falls back to a
    single zero range and reports a spurious DEL; here such a series is counted like any other
    (a ramp of range S is one full cycle of S). Where every counted range is the same S < 0.5
    (in the series' units), numpy's bins (S +- 0.5) have negative centres: pCrunch then returns
    NaN for a fractional ``m`` (an empty bin's centre to the power ``m``), or a negative DEL
    where S falls in such a bin; here only the bins that hold cycles count, and a negative
    centre counts as a zero range.
    """
    if (n_equivalent is None) == (duration_s is None):
        raise InputError(
            "give exactly one of n_equivalent and duration_s (then N_eq = reference_hz * duration_s)"
        )
    m = _one_of("wohler_m", wohler_m, "wohler_exponent", wohler_exponent, BLADE_WOHLER_M)
    if duration_s is not None:
        hz = _one_of("reference_hz", reference_hz, "frequency_hz", frequency_hz, 1.0)
        n_eq = _positive("reference_hz * duration_s", hz * _positive("duration_s", duration_s))
    else:
        assert n_equivalent is not None
        if reference_hz is not None or frequency_hz is not None:
            raise InputError("reference_hz (frequency_hz) applies with duration_s, not n_equivalent")
        n_eq = _positive("n_equivalent", n_equivalent)
    if bins is not None:
        if isinstance(bins, bool) or not isinstance(bins, (int, np.integer)):
            raise ArgumentError(f"bins must be None or an integer, got {type(bins).__name__}")
        if bins < 1:
            raise OutOfRangeError(f"bins must be at least 1, got {bins}")
    x = _as_series(series)
    if duration_s is not None and x.size < 2:
        raise ShapeError(f"series: a load record needs at least 2 samples for a DEL, got {x.size}")
    if bins is None:
        cycles = count_cycles(x)
        ranges, counts = cycles.ranges, cycles.counts
    else:
        full = _pcrunch_ranges(x)
        if full.size == 0:
            return 0.0
        hist, edges = _range_histogram(full, int(bins))
        centres = edges[:-1] + np.diff(edges) / 2.0  # fatpack's find_range_count
        populated = hist > 0
        # Every range the same S < 0.5: numpy's S +- 0.5 bins have negative centres, which turn
        # pCrunch's DEL negative or NaN; here only held bins count, a negative centre as zero.
        ranges, counts = np.maximum(centres[populated], 0.0), hist[populated].astype(np.float64)
    if ranges.size == 0:
        return 0.0
    # Scale by the largest range before the power, so that m = 10 on N m loads cannot overflow.
    s_max = float(ranges.max())
    if s_max <= 0.0:
        return 0.0
    damage = float(np.sum(counts * (ranges / s_max) ** m))
    return s_max * float((damage / n_eq) ** (1.0 / m))


class _Table(Protocol):
    """A table of named columns: a polars or pandas ``DataFrame``."""

    @property
    def columns(self) -> Any: ...

    def __getitem__(self, name: str, /) -> Any: ...


def channel_dels(
    frame_or_mapping: _Table | Mapping[str, npt.ArrayLike],
    duration_s: float,
    *,
    bins: int | None = 100,
    start_s: float | None = None,
) -> dict[str, float]:
    """DELs of every channel of `CHANNEL_WOHLER_M` in an OpenFAST output table.

    Args:
        frame_or_mapping: the channels by OpenFAST name (a polars or pandas ``DataFrame``, or a
            mapping of name to ``(n,)`` array), e.g. ``TwrBsMyt`` in kN m; channels it lacks are
            left out, other columns ignored.
        duration_s: length ``T`` in s of the window counted (after ``start_s``); the DELs are
            1-Hz equivalents over it (``N_eq = T``).
        bins: `damage_equivalent_load`'s: 100 for pCrunch's count, ``None`` for the unbinned
            ASTM count.
        start_s: when given, only the samples with ``Time >= start_s`` (s) are counted.

    Returns:
        ``{channel: DEL}``, in the order of `CHANNEL_WOHLER_M`, in the channels' units.

    Raises:
        InputError: ``start_s`` without a ``Time`` column, or a ``duration_s`` more than one
            sample interval away from the counted window's time span (e.g. the whole record's
            length given with ``start_s``).
        ShapeError: a channel whose length is not ``Time``'s, and as `damage_equivalent_load`
            (a ``start_s`` that leaves fewer than 2 samples).
        OutOfRangeError, NonFiniteError: as `damage_equivalent_load`.
    """
    duration_s = _positive("duration_s", duration_s)
    columns = frame_or_mapping.columns if hasattr(frame_or_mapping, "columns") else frame_or_mapping.keys()
    names = {str(c) for c in columns}

    def column(name: str, size: int | None = None) -> npt.NDArray[np.float64]:
        values = np.asarray(frame_or_mapping[name], dtype=np.float64)
        if values.ndim != 1:
            raise ShapeError(f"{name}: a channel must be one-dimensional, got shape {values.shape}")
        if size is not None and values.size != size:
            raise ShapeError(f"{name}: {values.size} samples, but {TIME_COLUMN} has {size}")
        return values

    size: int | None = None
    keep: npt.NDArray[np.bool_] | slice = slice(None)
    if TIME_COLUMN in names:
        time = column(TIME_COLUMN)
        size = time.size
        if start_s is not None:
            if not math.isfinite(start_s):
                raise NonFiniteError(f"start_s must be finite, got {start_s}")
            keep = time >= start_s
            time = time[keep]
        if time.size >= 2:
            span, step = float(time[-1] - time[0]), float(np.max(np.diff(time)))
            if abs(duration_s - span) > step * (1.0 + 1e-9):
                raise InputError(
                    f"duration_s = {duration_s} s, but the samples counted span {span:g} s "
                    f"({time[0]:g} to {time[-1]:g} s); give the counted window's length"
                )
    elif start_s is not None:
        raise InputError(f"start_s needs a {TIME_COLUMN!r} column (s); the columns are {sorted(names)}")
    return {
        name: damage_equivalent_load(column(name, size)[keep], wohler_m=m, duration_s=duration_s, bins=bins)
        for name, m in CHANNEL_WOHLER_M.items()
        if name in names
    }
