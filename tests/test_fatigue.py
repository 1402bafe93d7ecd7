"""Short-term damage-equivalent loads (turbo.analysis.rainflow), cross-checked against pCrunch.

References: the OpenFAST record shared/refs/openfast/turb_10p5ms_seed1.csv (NREL 5-MW, 600 s at
20 Hz, loads in kN m) and its DEL table turb_10p5ms_seed1_DELs.csv (pCrunch 2.1.5 and an unbinned
ASTM count; see shared/refs/openfast/README.md), found at ../shared beside the clone.
"""

from __future__ import annotations

import csv
import math
import pathlib

import numpy as np
import polars as pl
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from turbo.analysis.rainflow import (
    BLADE_WOHLER_M,
    CHANNEL_WOHLER_M,
    SHAFT_WOHLER_M,
    TOWER_WOHLER_M,
    channel_dels,
    damage_equivalent_load,
)
from turbo.errors import ArgumentError, InputError, NonFiniteError, OutOfRangeError, ShapeError, TurboError

ROOT = pathlib.Path(__file__).parents[1]
REFS = ROOT / ".." / "shared" / "refs" / "openfast"
RECORD = REFS / "turb_10p5ms_seed1.csv"
DEL_TABLE = REFS / "turb_10p5ms_seed1_DELs.csv"

CHANNELS = ["TwrBsMyt", "TwrBsMxt", "LSShftTq", "RootMyb1", "RootMxb1"]
#: (start_s, T_s): the whole record, and 30-600 s without the start transient.
WINDOWS = [(None, 600.0), (30.0, 570.0)]

#: Table entries whose pCrunch DEL the CSV cannot reproduce to the table's digits, with pCrunch itself
#: either: the binned count puts the samples in 256 load classes, and in these channels a peak sits
#: on a class boundary, so that rounding the data (the table was most likely computed from the
#: 8-digit OpenFAST output, the CSV has 7 digits) or merely converting kN m to N m moves the DEL by
#: 2e-4 to 7e-4. They are held to 1e-3; every other entry to the table's digits.
QUANTISATION_SENSITIVE = {("TwrBsMxt", 600.0), ("TwrBsMxt", 570.0), ("RootMxb1", 600.0)}


def _skip_without(path: pathlib.Path) -> None:
    if not path.is_file():
        pytest.skip(f"OpenFAST reference {path.name} not found in {REFS} (shared/ beside the clone)")


@pytest.fixture(scope="module")
def record() -> dict[str, np.ndarray]:
    """The reference record's columns by name (Time in s, loads in kN m)."""
    _skip_without(RECORD)
    with RECORD.open() as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(RECORD, delimiter=",", skiprows=1)
    return {name: data[:, i] for i, name in enumerate(names)}


@pytest.fixture(scope="module")
def del_table() -> list[dict[str, str]]:
    """The reference DEL table's rows, values as written."""
    _skip_without(DEL_TABLE)
    with DEL_TABLE.open(newline="") as f:
        return list(csv.DictReader(f))


def _window(record: dict[str, np.ndarray], name: str, start_s: float | None) -> np.ndarray:
    x = record[name]
    return x if start_s is None else x[record["Time"] >= start_s]


def _pcrunch_del(x: np.ndarray, m: float, duration_s: float, bins: int = 100) -> float:
    pcrunch = pytest.importorskip("pCrunch", reason="pCrunch (the test extra) is not installed")
    with np.errstate(all="ignore"):  # its negative bin centres to a fractional power (see below)
        return float(
            pcrunch.FatigueParams(slope=m, bins=bins).compute_del(np.asarray(x, dtype=float), duration_s)
        )


def _half_unit_of_6th_digit(value: float) -> float:
    """The table is written with 6 significant digits (%g): half a unit of the last one."""
    return 0.5 * 10.0 ** (math.floor(math.log10(abs(value))) - 5)


# --- the Wöhler constants --------------------------------------------------------------------


def test_wohler_constants() -> None:
    assert (TOWER_WOHLER_M, SHAFT_WOHLER_M, BLADE_WOHLER_M) == (4.0, 4.0, 10.0)
    assert dict(CHANNEL_WOHLER_M) == {
        "TwrBsMyt": 4.0,
        "TwrBsMxt": 4.0,
        "LSShftTq": 4.0,
        "RootMyb1": 10.0,
        "RootMxb1": 10.0,
    }
    with pytest.raises(TypeError):
        CHANNEL_WOHLER_M["RootMzb1"] = 10.0  # type: ignore[index]


# --- the OpenFAST reference record -----------------------------------------------------------


@pytest.mark.parametrize(("start_s", "duration_s"), WINDOWS)
@pytest.mark.parametrize("channel", CHANNELS)
def test_binned_del_equals_pcrunch(
    record: dict[str, np.ndarray], channel: str, start_s: float | None, duration_s: float
) -> None:
    x, m = _window(record, channel, start_s), CHANNEL_WOHLER_M[channel]
    theirs = _pcrunch_del(x, m, duration_s)
    ours = damage_equivalent_load(x, wohler_m=m, duration_s=duration_s, bins=100)
    assert ours == pytest.approx(theirs, rel=1e-9, abs=0.0)


@pytest.mark.parametrize(("start_s", "duration_s"), WINDOWS)
def test_channel_dels_of_the_record(
    record: dict[str, np.ndarray], start_s: float | None, duration_s: float
) -> None:
    dels = channel_dels(record, duration_s, start_s=start_s)
    assert list(dels) == CHANNELS  # every channel of CHANNEL_WOHLER_M is in the record
    for channel, value in dels.items():
        x = _window(record, channel, start_s)
        assert value == pytest.approx(
            _pcrunch_del(x, CHANNEL_WOHLER_M[channel], duration_s), rel=1e-9, abs=0.0
        )
    # A polars frame (and a pandas one, pCrunch's) gives the same numbers.
    assert channel_dels(pl.DataFrame(record), duration_s, start_s=start_s) == dels
    pd = pytest.importorskip("pandas")
    assert channel_dels(pd.DataFrame(record), duration_s, start_s=start_s) == dels


@pytest.mark.parametrize("bins", [100, None])
def test_dels_match_the_reference_table(
    record: dict[str, np.ndarray], del_table: list[dict[str, str]], bins: int | None
) -> None:
    assert len(del_table) == 10
    column = "DEL_pCrunch" if bins else "DEL_ASTM_unbinned"
    for row in del_table:
        channel, duration_s = row["channel"], float(row["T_s"])
        assert float(row["wohler_m"]) == CHANNEL_WOHLER_M[channel]
        assert float(row["Neq"]) == duration_s  # 1-Hz equivalents
        start_s = None if row["window"].startswith("0-600") else 30.0
        assert (start_s, duration_s) in WINDOWS
        ours = channel_dels(record, duration_s, bins=bins, start_s=start_s)[channel]
        ref = float(row[column])
        where = f"{channel}, {row['window']}: {ours} against the table's {row[column]}"
        if bins and (channel, duration_s) in QUANTISATION_SENSITIVE:
            assert abs(ours - ref) <= 1e-3 * ref, where
        else:
            assert abs(ours - ref) <= _half_unit_of_6th_digit(ref), where


# --- properties ------------------------------------------------------------------------------

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)
#: Zero or at least 1e-100 in magnitude, so that scaling by 2^-30 stays exact (no subnormals).
normal = finite.filter(lambda v: v == 0.0 or abs(v) >= 1e-100)
exponents = st.floats(1.0, 12.0)
durations = st.floats(0.1, 1e4)
binnings = st.one_of(st.none(), st.integers(1, 300))


@settings(max_examples=150, deadline=None)
@given(st.lists(finite, min_size=2, max_size=200), exponents, durations, binnings)
def test_del_is_non_negative_and_finite(
    values: list[float], m: float, duration_s: float, bins: int | None
) -> None:
    value = damage_equivalent_load(values, wohler_m=m, duration_s=duration_s, bins=bins)
    assert math.isfinite(value) and value >= 0.0


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.integers(-1000, 1000), min_size=2, max_size=200),
    st.floats(1e-6, 1e6).flatmap(lambda a: st.sampled_from([a, -a])),
    exponents,
    durations,
)
def test_unbinned_del_scales_with_the_amplitude(
    values: list[int], c: float, m: float, duration_s: float
) -> None:
    x = np.asarray(values, dtype=float)
    base = damage_equivalent_load(x, wohler_m=m, duration_s=duration_s)
    assert damage_equivalent_load(c * x, wohler_m=m, duration_s=duration_s) == pytest.approx(
        abs(c) * base, rel=1e-9, abs=0.0
    )


@settings(max_examples=100, deadline=None)
@given(
    st.lists(normal, min_size=2, max_size=200),
    st.integers(-30, 30),
    exponents,
    durations,
    st.integers(1, 300),
)
def test_binned_del_scales_with_the_amplitude(
    values: list[float], k: int, m: float, duration_s: float, bins: int
) -> None:
    # A power of two scales the class boundaries and the bins exactly; another factor can move a
    # sample across a class boundary by rounding (see the module notes), which changes the count.
    # When every counted range is the same, numpy's bins span it +- 0.5 in absolute units (see
    # test_binned_sine_shows_numpys_half_unit_bins), which does not scale: left out.
    fatpack = pytest.importorskip("fatpack", reason="pCrunch (the test extra) is not installed")
    x = np.asarray(values)
    try:
        ranges = fatpack.find_rainflow_ranges(x, k=256)
    except (IndexError, ValueError):
        ranges = np.zeros(1)  # fatpack finds no reversal pair: one range here
    assume(ranges.min() < ranges.max())
    base = damage_equivalent_load(x, wohler_m=m, duration_s=duration_s, bins=bins)
    scaled = damage_equivalent_load(2.0**k * x, wohler_m=m, duration_s=duration_s, bins=bins)
    assert scaled == pytest.approx(2.0**k * base, rel=1e-12, abs=0.0)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.integers(-4000, 4000), min_size=2, max_size=200),
    st.integers(-(10**6), 10**6),
    exponents,
    durations,
)
def test_del_is_unchanged_by_a_constant(values: list[int], shift: int, m: float, duration_s: float) -> None:
    # Quarter units and a whole shift add exactly, so the ranges are the same numbers.
    x = np.asarray(values, dtype=float) / 4.0
    base = damage_equivalent_load(x, wohler_m=m, duration_s=duration_s)
    assert damage_equivalent_load(x + shift, wohler_m=m, duration_s=duration_s) == base


@settings(max_examples=100, deadline=None)
@given(
    st.floats(1e-3, 1e6),
    st.integers(1, 40),
    st.integers(1, 16).map(lambda h: 2 * h),
    durations,
    exponents,
)
def test_sine_del_is_2a_times_the_cycle_rate(
    amplitude: float, cycles: int, samples_per_cycle: int, duration_s: float, m: float
) -> None:
    # N whole cycles, crest to crest, with every crest and trough a sample: DEL = 2A (N / T)^(1/m).
    phase = 2.0 * np.pi * np.arange(cycles * samples_per_cycle + 1) / samples_per_cycle
    x = amplitude * np.cos(phase)
    expected = 2.0 * amplitude * (cycles / duration_s) ** (1.0 / m)
    assert damage_equivalent_load(x, wohler_m=m, duration_s=duration_s) == pytest.approx(expected, rel=1e-9)


def test_binned_sine_shows_numpys_half_unit_bins() -> None:
    # Equal ranges S: numpy's histogram spans S +- 0.5 (in the load's units), so pCrunch's 100 bins
    # are 0.01 wide and the range counted is a bin centre 0.005 away from S.
    x = 3.0 * np.cos(2.0 * np.pi * np.arange(401) / 40.0)  # 10 cycles of range 6
    ours = damage_equivalent_load(x, wohler_m=4.0, duration_s=10.0, bins=100)
    assert ours == pytest.approx(_pcrunch_del(x, 4.0, 10.0), rel=1e-9, abs=0.0)
    assert abs(ours - 6.0) == pytest.approx(0.005, rel=1e-9)


def _random_record(seed: int, n: int, scale: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return scale * (np.cumsum(rng.normal(size=n)) + 3.0 * np.sin(np.arange(n) / 7.0))


@settings(max_examples=60, deadline=None)
@given(
    st.one_of(
        st.lists(finite, min_size=3, max_size=300).map(np.asarray),
        st.builds(_random_record, st.integers(0, 2**32 - 1), st.integers(3, 3000), st.floats(1e-3, 1e5)),
    ),
    st.sampled_from([1, 2, 10, 100, 257]),
    st.sampled_from([1.0, 3.0, 4.0, 5.5, 10.0]),
    durations,
)
def test_binned_del_equals_pcrunch_on_any_record(
    x: np.ndarray, bins: int, m: float, duration_s: float
) -> None:
    fatpack = pytest.importorskip("fatpack", reason="pCrunch (the test extra) is not installed")
    try:
        ranges = fatpack.find_rainflow_ranges(x, k=256)
    except (IndexError, ValueError):
        assume(False)  # fatpack finds no reversal pair; pCrunch then counts a zero range instead
    # Equal ranges below 0.5 may fall in a bin centred below zero (test_tiny_equal_ranges...).
    assume(ranges.min() < ranges.max() or ranges[0] >= 0.5)
    theirs = _pcrunch_del(x, m, duration_s, bins=bins)
    ours = damage_equivalent_load(x, wohler_m=m, duration_s=duration_s, bins=bins)
    assert ours == pytest.approx(theirs, rel=1e-9, abs=0.0)


def test_tiny_equal_ranges_are_not_negative() -> None:
    # One range S < 0.5 and 2 bins: numpy's bins are [S - 0.5, S, S + 0.5], centred at S -+ 0.25.
    # pCrunch's DEL is NaN for a fractional m (the empty bin's negative centre to the power m),
    # and with S = 0.01 in the lower bin, the negative centre itself for m = 1. Here only held bins
    # count, and a negative centre as a zero range.
    for s, held_centre in ((0.01, 0.01 - 0.25), (0.1, 0.1 + 0.25)):
        x = np.array([0.0, s, 0.0])
        assert _pcrunch_del(x, 1.0, 1.0, bins=2) == pytest.approx(held_centre)
        assert math.isnan(_pcrunch_del(x, 4.5, 1.0, bins=2))
        for m in (1.0, 4.5):
            ours = damage_equivalent_load(x, wohler_m=m, duration_s=1.0, bins=2)
            assert ours == pytest.approx(max(held_centre, 0.0), abs=1e-15)


def test_bins_halve_when_the_ranges_are_too_close_for_them() -> None:
    # Two ranges of 4377.0069 kN m, 3e-11 apart: numpy cannot make 35 (or 100) distinct bin edges
    # between them, and pCrunch halves the bins (to 17, or 50 then 25) until it can; so does this.
    x = np.array([556972.0, 560256.8829090556, 0.0, 3296.0, 0.0])
    for bins in (35, 100):
        ours = damage_equivalent_load(x, wohler_m=4.0, duration_s=1.0, bins=bins)
        assert ours == pytest.approx(_pcrunch_del(x, 4.0, 1.0, bins=bins), rel=1e-9, abs=0.0)


# --- reference_hz, the older keywords, degenerate series -------------------------------------


def test_reference_frequency_and_the_older_keywords() -> None:
    x = _random_record(5, 500, 1.0)
    for bins in (None, 100):
        at_1hz = damage_equivalent_load(x, wohler_m=4.0, duration_s=50.0, bins=bins)
        assert damage_equivalent_load(x, wohler_m=4.0, duration_s=50.0, bins=bins, reference_hz=2.0) == (
            pytest.approx(at_1hz * 2.0 ** (-1.0 / 4.0), rel=1e-12)
        )
        assert damage_equivalent_load(x, wohler_m=4.0, n_equivalent=100.0, bins=bins) == pytest.approx(
            damage_equivalent_load(x, wohler_m=4.0, duration_s=50.0, reference_hz=2.0, bins=bins), rel=1e-12
        )
        assert (
            damage_equivalent_load(x, wohler_exponent=4.0, duration_s=50.0, frequency_hz=1.0, bins=bins)
            == at_1hz
        )
    # wohler_m defaults to the blades' 10.
    assert damage_equivalent_load(x, duration_s=50.0) == damage_equivalent_load(
        x, wohler_m=BLADE_WOHLER_M, duration_s=50.0
    )


@pytest.mark.parametrize("bins", [None, 100])
def test_constant_series_has_no_damage(bins: int | None) -> None:
    assert damage_equivalent_load([2.0, 2.0, 2.0], wohler_m=4.0, duration_s=1.0, bins=bins) == 0.0


def test_two_samples_are_one_range() -> None:
    # Unbinned, one half cycle; pCrunch's count closes the residue, so one full cycle.
    assert damage_equivalent_load([0.0, 2.0], wohler_m=4.0, duration_s=1.0) == pytest.approx(2.0 * 0.5**0.25)
    assert damage_equivalent_load([0.0, 2.0], wohler_m=4.0, duration_s=1.0, bins=100) == pytest.approx(2.005)


# --- errors ----------------------------------------------------------------------------------


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("bins", [None, 100])
def test_non_finite_sample(bad: float, bins: int | None) -> None:
    with pytest.raises(NonFiniteError, match="series"):
        damage_equivalent_load([0.0, 1.0, bad, 0.0], wohler_m=4.0, duration_s=1.0, bins=bins)


@pytest.mark.parametrize("series", [[], [1.0]])
@pytest.mark.parametrize("bins", [None, 100])
def test_too_short_series(series: list[float], bins: int | None) -> None:
    with pytest.raises(ShapeError, match="series"):
        damage_equivalent_load(series, wohler_m=4.0, duration_s=1.0, bins=bins)


@pytest.mark.parametrize(
    ("keywords", "error", "name"),
    [
        ({"wohler_m": 0.0}, OutOfRangeError, "wohler_m"),
        ({"wohler_m": -4.0}, OutOfRangeError, "wohler_m"),
        ({"wohler_m": np.nan}, OutOfRangeError, "wohler_m"),
        ({"wohler_exponent": 0.0}, OutOfRangeError, "wohler_exponent"),
        ({"duration_s": 0.0}, OutOfRangeError, "duration_s"),
        ({"duration_s": -600.0}, OutOfRangeError, "duration_s"),
        ({"duration_s": np.inf}, OutOfRangeError, "duration_s"),
        ({"reference_hz": 0.0}, OutOfRangeError, "reference_hz"),
        ({"bins": 0}, OutOfRangeError, "bins"),
        ({"bins": 2.5}, ArgumentError, "bins"),
        ({"bins": True}, ArgumentError, "bins"),
        ({"wohler_m": "4"}, ArgumentError, "wohler_m"),
        ({"wohler_m": 4.0, "wohler_exponent": 4.0}, InputError, "wohler_m"),
        ({"reference_hz": 1.0, "frequency_hz": 1.0}, InputError, "reference_hz"),
        ({"n_equivalent": 600.0}, InputError, "n_equivalent"),
        ({"duration_s": None, "n_equivalent": 600.0, "reference_hz": 2.0}, InputError, "reference_hz"),
    ],
)
def test_bad_arguments(keywords: dict[str, object], error: type[Exception], name: str) -> None:
    arguments: dict[str, object] = {"wohler_m": 4.0, "duration_s": 600.0, "bins": 100}
    if "wohler_exponent" in keywords and "wohler_m" not in keywords:
        del arguments["wohler_m"]
    arguments.update(keywords)
    with pytest.raises(error, match=name) as caught:
        damage_equivalent_load([0.0, 1.0, -1.0, 0.5], **arguments)  # type: ignore[arg-type]
    assert isinstance(caught.value, TurboError) and isinstance(caught.value, ValueError)


def test_channel_dels_arguments() -> None:
    t = np.arange(201) * 0.05
    table = {"Time": t, "RootMyb1": np.sin(t), "RootMzb1": np.cos(t)}
    assert list(channel_dels(table, 10.0)) == ["RootMyb1"]  # RootMzb1 has no Wöhler constant
    assert channel_dels({"GenPwr": np.ones(3)}, 1.0) == {}
    with pytest.raises(InputError, match="duration_s"):
        channel_dels(table, 10.0, start_s=5.0)  # the window is 5 s long
    assert channel_dels(table, 5.0, start_s=5.0) == {
        "RootMyb1": damage_equivalent_load(np.sin(t[t >= 5.0]), wohler_m=10.0, duration_s=5.0, bins=100)
    }
    with pytest.raises(InputError, match="start_s"):
        channel_dels({"RootMyb1": np.sin(t)}, 10.0, start_s=5.0)
    with pytest.raises(ShapeError, match="series"):
        channel_dels(table, 1.0, start_s=10.0)  # one sample left
    with pytest.raises(NonFiniteError, match="series"):
        channel_dels({"Time": t, "TwrBsMyt": np.where(t > 3.0, np.nan, 1.0)}, 10.0)
    with pytest.raises(ShapeError, match="TwrBsMyt"):
        channel_dels({"Time": t, "TwrBsMyt": np.ones(t.size - 1)}, 10.0)
    with pytest.raises(OutOfRangeError, match="duration_s"):
        channel_dels(table, -10.0)
