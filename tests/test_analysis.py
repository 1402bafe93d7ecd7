"""turbo.analysis: rainflow counting and DELs, grouped statistics, the seed's results tables."""

from __future__ import annotations

import doctest
import importlib
import math
import pathlib
from typing import Any

import numpy as np
import polars as pl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as scipy_stats
from turbo.analysis import (
    count_cycles,
    damage_equivalent_load,
    extras_table,
    format_table,
    mean_pm,
    reversals,
    seed_table_a,
    seed_table_b,
    side_by_side_a,
    side_by_side_b,
    summarise,
    table_a,
    table_b,
    to_markdown,
)
from turbo.analysis.stats import mean_ci, seed_spread, spread_text
from turbo.analysis.tables import (
    ENVELOPE_SLACK_S,
    SEED_LAMBDA_STAR,
    format_side_by_side,
    format_speed_table,
    seed_stats_table,
    speed_table,
    spread_table,
    wind_table,
)
from turbo.errors import InputError, NonFiniteError, OutOfRangeError, ShapeError

#: A rotor optimum for the tests (not the seed's 7.55, so that the parameter is seen to be used).
LAMBDA_STAR = 7.7
RATED = 1.2671


@pytest.mark.parametrize(
    "name", ["turbo.analysis", "turbo.analysis.rainflow", "turbo.analysis.stats", "turbo.analysis.tables"]
)
def test_module_doctests(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0


# --- rainflow ---------------------------------------------------------------------------------

ASTM_HISTORY = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0]  # ASTM E1049-85, Fig. 6(a)


def test_astm_e1049_example_cycle_table() -> None:
    # ASTM E1049-85 Table 4 (rainflow counting of Fig. 6): range -> cycles.
    ranges, counts = count_cycles(ASTM_HISTORY).by_range()
    assert ranges.tolist() == [3.0, 4.0, 6.0, 8.0, 9.0]
    assert counts.tolist() == [0.5, 1.5, 0.5, 1.0, 0.5]


def test_astm_e1049_example_step_by_step() -> None:
    # Worked by hand with the standard's steps: half 3 (A-B, holds S), half 4 (B-C, holds S),
    # full 4 (E-F), half 8 (C-D, holds S), then the residue D-G-H-I as half cycles 9, 8, 6.
    c = count_cycles(ASTM_HISTORY)
    assert c.ranges.tolist() == [3.0, 4.0, 4.0, 8.0, 9.0, 8.0, 6.0]
    assert c.counts.tolist() == [0.5, 0.5, 1.0, 0.5, 0.5, 0.5, 0.5]
    assert c.means.tolist() == [-0.5, -1.0, 1.0, 1.0, 0.5, 0.0, 1.0]
    assert c.start.tolist() == [0, 1, 4, 2, 3, 6, 7]
    assert c.end.tolist() == [1, 2, 5, 3, 6, 7, 8]
    assert c.total == 4.0


def test_nested_cycle_by_hand() -> None:
    # 0, 4, 1, 3, -2: the 1-3 excursion closes as a full cycle inside the 4 -> -2 fall; 0-4 holds
    # the start (half), 4 -> -2 is left in the residue (half).
    c = count_cycles([0.0, 4.0, 1.0, 3.0, -2.0])
    assert list(zip(c.ranges.tolist(), c.counts.tolist())) == [(2.0, 1.0), (4.0, 0.5), (6.0, 0.5)]


def test_reversals_collapse_plateaus_and_keep_ends() -> None:
    values, idx = reversals([0.0, 1.0, 1.0, 2.0, 1.0, 1.0, 0.0, 0.0, 3.0])
    assert values.tolist() == [0.0, 2.0, 0.0, 3.0]
    assert idx.tolist() == [0, 3, 6, 8]
    values, idx = reversals([0.0, 2.0, 2.0, 0.0])
    assert values.tolist() == [0.0, 2.0, 0.0] and idx.tolist() == [0, 1, 3]


@pytest.mark.parametrize("series", [[], [1.0], [2.0, 2.0, 2.0]])
def test_no_cycles(series: list[float]) -> None:
    assert count_cycles(series).ranges.size == 0
    assert damage_equivalent_load(series, n_equivalent=1.0) == 0.0


def test_monotone_ramp_is_one_half_cycle() -> None:
    c = count_cycles(np.linspace(-1.0, 3.0, 50))
    assert c.ranges.tolist() == [4.0] and c.counts.tolist() == [0.5]


@pytest.mark.parametrize(("amplitude", "periods"), [(1.0, 1), (2.5, 7), (1e6, 20)])
def test_sine_gives_k_cycles_of_range_2a(amplitude: float, periods: int) -> None:
    # Sampled from a peak so that every extreme is a sample: 2k half cycles of range 2A.
    t = np.arange(periods * 40 + 1) / 40.0
    x = amplitude * np.cos(2 * np.pi * t)
    c = count_cycles(x)
    np.testing.assert_allclose(c.ranges, 2 * amplitude, rtol=1e-12)
    assert c.total == pytest.approx(periods)
    for m in (3.0, 10.0):
        del_n = damage_equivalent_load(x, wohler_exponent=m, n_equivalent=periods)
        assert del_n == pytest.approx(2 * amplitude)
        # k cycles in k seconds is exactly the 1-Hz equivalent.
        assert damage_equivalent_load(x, wohler_exponent=m, duration_s=float(periods)) == pytest.approx(
            2 * amplitude
        )


def test_sine_from_zero_counts_the_two_quarter_swings() -> None:
    # Starting and ending at 0: halves of range A at both ends, and k - 1/2 cycles of range 2A.
    amplitude, periods = 3.0, 5
    t = np.arange(periods * 40 + 1) / 40.0
    ranges, counts = count_cycles(np.round(amplitude * np.sin(2 * np.pi * t), 12)).by_range()
    assert ranges.tolist() == [amplitude, 2 * amplitude]
    assert counts.tolist() == [1.0, periods - 0.5]


def test_del_matches_the_formula_on_the_astm_history() -> None:
    cycles = {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}
    for m, n_eq in ((10.0, 1.0), (3.0, 20.0), (4.0, 7.5)):
        expected = (sum(n * s**m for s, n in cycles.items()) / n_eq) ** (1.0 / m)
        assert damage_equivalent_load(ASTM_HISTORY, wohler_exponent=m, n_equivalent=n_eq) == pytest.approx(
            expected, rel=1e-12
        )
    # N_eq = frequency_hz * duration_s: 2 Hz over 10 s is N_eq = 20.
    assert damage_equivalent_load(
        ASTM_HISTORY, wohler_exponent=3.0, duration_s=10.0, frequency_hz=2.0
    ) == pytest.approx(damage_equivalent_load(ASTM_HISTORY, wohler_exponent=3.0, n_equivalent=20.0))


def _random_load(seed: int, n: int = 2000) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(size=n)) + 3.0 * np.sin(np.arange(n) / 7.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_del_is_invariant_to_a_constant(seed: int) -> None:
    x = _random_load(seed)
    base = count_cycles(x)
    shifted = count_cycles(x + 1234.5)
    np.testing.assert_allclose(shifted.ranges, base.ranges, rtol=0, atol=1e-9)
    np.testing.assert_allclose(shifted.means, base.means + 1234.5, rtol=1e-12)
    assert np.array_equal(shifted.counts, base.counts)
    assert damage_equivalent_load(x + 1234.5, duration_s=50.0) == pytest.approx(
        damage_equivalent_load(x, duration_s=50.0), rel=1e-10
    )


@pytest.mark.parametrize("c", [-3.0, -1.0, 0.5, 2.0, 1e7])
def test_del_scales_with_the_load(c: float) -> None:
    x = _random_load(3)
    for m in (4.0, 10.0):
        assert damage_equivalent_load(c * x, wohler_exponent=m, duration_s=50.0) == pytest.approx(
            abs(c) * damage_equivalent_load(x, wohler_exponent=m, duration_s=50.0), rel=1e-10
        )


def test_del_of_large_loads_does_not_overflow() -> None:
    x = 1e40 * _random_load(4)  # (1e40)^10 overflows float64 unless scaled
    value = damage_equivalent_load(x, duration_s=50.0)
    assert math.isfinite(value) and value > 0.0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=0, max_size=60))
def test_every_range_is_counted_once(values: list[float]) -> None:
    # A full cycle uses two consecutive ranges of the reversal sequence and a half cycle one.
    r, _ = reversals(values)
    c = count_cycles(values)
    assert 2.0 * c.total == max(r.size - 1, 0)
    assert np.all(c.ranges >= 0.0)
    if r.size:
        assert np.all(c.ranges <= r.max() - r.min())


def test_rainflow_errors() -> None:
    with pytest.raises(NonFiniteError):
        count_cycles([0.0, np.nan, 1.0])
    with pytest.raises(ShapeError):
        count_cycles(np.zeros((3, 2)))
    with pytest.raises(InputError):
        damage_equivalent_load([0.0, 1.0])
    with pytest.raises(InputError):
        damage_equivalent_load([0.0, 1.0], n_equivalent=1.0, duration_s=1.0)
    with pytest.raises(OutOfRangeError):
        damage_equivalent_load([0.0, 1.0], wohler_exponent=0.0, n_equivalent=1.0)
    with pytest.raises(OutOfRangeError):
        damage_equivalent_load([0.0, 1.0], duration_s=-1.0)
    with pytest.raises(OutOfRangeError):
        damage_equivalent_load([0.0, 1.0], duration_s=1.0, frequency_hz=0.0)


def test_agrees_with_the_rainflow_package() -> None:
    rainflow = pytest.importorskip("rainflow")
    for seed in range(3):
        x = _random_load(seed, 500)
        theirs = sorted((round(r, 9), round(m, 9), n) for r, m, n, _, _ in rainflow.extract_cycles(x))
        c = count_cycles(x)
        ours = sorted(
            (round(float(r), 9), round(float(m), 9), float(n)) for r, m, n in zip(c.ranges, c.means, c.counts)
        )
        assert ours == theirs


# --- stats ------------------------------------------------------------------------------------


def test_summarise_by_hand() -> None:
    df = pl.DataFrame({"g": ["a", "b", "a", "a", "b"], "x": [1.0, 10.0, 2.0, 4.0, 14.0]})
    s = summarise(df, "g", "x")
    assert s.columns == ["g", "variable", "n", "mean", "std", "ci_low", "ci_high"]
    a, b = s.rows(named=True)
    # a: 1, 2, 4 -> mean 7/3, std sqrt(7/3); t(0.975, 2) = 4.3027 (printed t tables).
    assert a["g"] == "a" and a["n"] == 3
    assert a["mean"] == pytest.approx(7 / 3)
    assert a["std"] == pytest.approx(math.sqrt(7 / 3))
    half = 4.3027 * math.sqrt(7 / 3) / math.sqrt(3)
    assert a["ci_low"] == pytest.approx(7 / 3 - half, rel=1e-4)
    assert a["ci_high"] == pytest.approx(7 / 3 + half, rel=1e-4)
    # b: 10, 14 -> mean 12, std 2 sqrt 2, t(0.975, 1) = 12.706.
    assert (b["mean"], b["std"]) == (pytest.approx(12.0), pytest.approx(2 * math.sqrt(2)))
    assert b["ci_high"] - b["mean"] == pytest.approx(12.706 * 2 * math.sqrt(2) / math.sqrt(2), rel=1e-4)


@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_summarise_matches_scipy(confidence: float) -> None:
    rng = np.random.default_rng(7)
    df = pl.DataFrame(
        {
            "c": np.repeat(["pi", "bo", "ddpg"], [4, 5, 9]),
            "k": np.tile([0, 1], 9),
            "p": rng.normal(4e6, 1e5, 18),
            "q": rng.normal(7.5, 0.2, 18),
        }
    )
    s = summarise(df, ["c", "k"], ["p", "q"], confidence=confidence)
    for row in s.iter_rows(named=True):
        x = df.filter((pl.col("c") == row["c"]) & (pl.col("k") == row["k"]))[row["variable"]].to_numpy()
        low, high = scipy_stats.t.interval(confidence, x.size - 1, loc=x.mean(), scale=scipy_stats.sem(x))
        assert row["n"] == x.size
        assert row["mean"] == pytest.approx(x.mean(), rel=1e-12)
        assert row["std"] == pytest.approx(x.std(ddof=1), rel=1e-10)
        assert row["ci_low"] == pytest.approx(low, rel=1e-10)
        assert row["ci_high"] == pytest.approx(high, rel=1e-10)


def test_summarise_order_nulls_and_small_groups() -> None:
    df = pl.DataFrame({"g": ["z", "y", "z", "x"], "u": [1.0, 2.0, None, 5.0], "v": [1, 2, 3, 4]})
    s = summarise(df, "g", ["v", "u"])
    assert s.select("g", "variable", "n").rows() == [
        ("z", "v", 2),
        ("z", "u", 1),
        ("y", "v", 1),
        ("y", "u", 1),
        ("x", "v", 1),
        ("x", "u", 1),
    ]
    single = s.filter(pl.col("n") == 1)
    assert single["std"].null_count() == single.height
    assert single["ci_low"].null_count() == single.height and single["ci_high"].null_count() == single.height
    whole = summarise(df, [], "v")
    assert whole.columns == ["variable", "n", "mean", "std", "ci_low", "ci_high"]
    assert whole.row(0)[:3] == ("v", 4, 2.5)


def test_summarise_errors() -> None:
    df = pl.DataFrame({"g": ["a"], "x": [1.0]})
    with pytest.raises(InputError):
        summarise(df, "g", "missing")
    with pytest.raises(InputError):
        summarise(df, "g", "g")
    with pytest.raises(OutOfRangeError):
        summarise(df, "g", "x", confidence=1.0)


def test_mean_pm() -> None:
    assert mean_pm(4.2134, 0.0321, (4.1801, 4.2449)) == "4.21 ± 0.03 [4.18, 4.24]"
    assert mean_pm(4.2134, 0.0321, (4.1801, 4.2449), decimals=3) == "4.213 ± 0.032 [4.180, 4.245]"
    assert mean_pm(-1.25, None, None, decimals=1) == "-1.2"
    assert mean_pm(4.0, float("nan"), (None, None)) == "4.00"
    assert mean_pm(None) == "–" and mean_pm(float("nan"), 1.0) == "–"


# --- tables -----------------------------------------------------------------------------------


def _summaries() -> pl.DataFrame:
    """A hand-made evaluation: PI (untrained, 2 episodes), BO (3 training seeds x 2 episodes),
    DDPG (2 training seeds x 1 episode), listed with PI last to check the row order."""
    rows = [
        # controller, train_seed, mean_power_w W, mean_tsr, mean_rotor_speed_rad_s, fx, fy, fz (N)
        ("bo", 0, 4.3e6, 7.50, 1.25, 100e3, 50.0, 20.0),
        ("bo", 0, 4.5e6, 7.60, 1.27, 120e3, 70.0, 40.0),
        ("bo", 1, 4.6e6, 7.55, 1.28, 110e3, 55.0, 25.0),
        ("bo", 1, 4.6e6, 7.65, 1.28, 130e3, 65.0, 35.0),
        ("bo", 2, 4.8e6, 7.70, 1.30, 140e3, 80.0, 30.0),
        ("bo", 2, 4.8e6, 7.80, 1.30, 160e3, 90.0, 50.0),
        ("ddpg", 0, 5.0e6, 7.90, 1.35, 150e3, 40.0, 10.0),
        ("ddpg", 1, 5.2e6, 8.10, 1.37, 170e3, 60.0, 30.0),
        ("pi", None, 4.0e6, 7.20, 1.21, 300e3, 100.0, 40.0),
        ("pi", None, 4.2e6, 7.40, 1.23, 310e3, 120.0, 60.0),
    ]
    df = pl.DataFrame(
        rows,
        schema={
            "controller": pl.String,
            "train_seed": pl.Int64,
            "mean_power_w": pl.Float64,
            "mean_tsr": pl.Float64,
            "mean_rotor_speed_rad_s": pl.Float64,
            "mean_abs_fx_n": pl.Float64,
            "mean_abs_fy_n": pl.Float64,
            "mean_abs_fz_n": pl.Float64,
        },
        orient="row",
    )
    n = df.height
    return df.with_columns(
        cp_max_bound_w=pl.lit(4.5e6),
        capture_fraction=pl.col("mean_power_w") / 4.5e6,
        delta_kinetic_energy_j=pl.Series([1e6 * i for i in range(n)]),
        overspeed_steps=pl.Series([0, 0, 1, 3, 0, 0, 10, 20, 0, 0]),
        eval_seed=pl.Series([1000, 1001, 1000, 1001, 1000, 1001, 1000, 1000, 1000, 1001]),
        steps=pl.Series([4000, 4000, 4000, 4000, 4000, 4000, 4000, 2500, 4000, 4000]),
        total_reward=pl.col("mean_power_w") / 1e4,
        mean_wind_m_s=pl.Series([10.4, 10.7, 10.4, 10.7, 10.4, 10.7, 10.4, 10.3, 10.4, 10.7]),
        wind_ti=pl.Series([0.15, 0.18, 0.15, 0.18, 0.15, 0.18, 0.15, 0.16, 0.15, 0.18]),
        time_above_rated_s=pl.Series([5.0, 7.0, 9.0, 11.0, 20.0, 22.0, 40.0, 60.0, 0.0, 2.0]),
        time_above_1p1_rated_s=pl.Series([0.0, 0.0, 0.0, 0.5, 1.0, 3.0, 10.0, 30.0, 0.0, 0.0]),
        max_rotor_speed_rad_s=pl.Series([1.30, 1.32, 1.31, 1.33, 1.40, 1.44, 1.48, 1.52, 1.28, 1.29]),
        min_rotor_speed_rad_s=pl.Series([1.10, 1.12, 1.11, 1.13, 1.10, 1.14, 1.00, 0.50, 1.08, 1.09]),
        tripped=pl.Series([False] * 7 + [True, False, False]),
        overpower_steps=pl.lit(0),
        pitch_saturated_steps=pl.lit(5),
        torque_saturated_steps=pl.lit(7),
        pitch_travel_deg=pl.lit(12.0),
        torque_travel_nm=pl.lit(2.5e4),
        flap_del_nm=pl.Series([8e6 + 1e5 * i for i in range(n)]),
    )


def _row(df: pl.DataFrame, controller: str) -> dict[str, Any]:
    return df.filter(pl.col("controller") == controller).row(0, named=True)


def test_table_a_values_and_delta_sign() -> None:
    t = table_a(_summaries(), lambda_star=LAMBDA_STAR)
    assert t["controller"].to_list() == ["pi", "bo", "ddpg"]
    assert t["n_train_seeds"].to_list() == [1, 3, 2]
    assert t["n_episodes"].to_list() == [2, 6, 2]
    assert t["delta_convention"].unique().to_list() == ["(X - pi) / pi * 100"]
    pi, bo, ddpg = (_row(t, c) for c in ("pi", "bo", "ddpg"))
    # PI: one group of two episodes, so a mean and no spread; no deltas against itself.
    assert pi["power_mw_mean"] == pytest.approx(4.1)
    assert pi["power_mw_std"] is None and pi["d_power_pct_mean"] is None
    # BO per training seed: 4.4, 4.6, 4.8 MW -> 4.6 +- 0.2; deltas (X - 4.1)/4.1.
    assert bo["power_mw_mean"] == pytest.approx(4.6)
    assert bo["power_mw_std"] == pytest.approx(0.2)
    half = scipy_stats.t.ppf(0.975, 2) * 0.2 / math.sqrt(3)
    assert bo["power_mw_ci_low"] == pytest.approx(4.6 - half)
    assert bo["power_mw_ci_high"] == pytest.approx(4.6 + half)
    d = [(p - 4.1) / 4.1 * 100 for p in (4.4, 4.6, 4.8)]
    assert bo["d_power_pct_mean"] == pytest.approx(np.mean(d))
    assert bo["d_power_pct_std"] == pytest.approx(np.std(d, ddof=1))
    # More power than PI is a positive delta.
    assert bo["d_power_pct_mean"] > 0 and ddpg["d_power_pct_mean"] == pytest.approx((5.1 - 4.1) / 4.1 * 100)
    # TSR: BO per seed 7.55, 7.60, 7.75; PI 7.30.
    assert bo["tsr_mean"] == pytest.approx(7.6333333333)
    assert bo["rotor_speed_rad_s_mean"] == pytest.approx((1.26 + 1.28 + 1.30) / 3)
    assert bo["d_tsr_pct_mean"] == pytest.approx(np.mean([(x - 7.3) / 7.3 * 100 for x in (7.55, 7.6, 7.75)]))
    err_pi = abs(7.3 - LAMBDA_STAR)
    expected = np.mean([(abs(x - LAMBDA_STAR) - err_pi) / err_pi * 100 for x in (7.55, 7.6, 7.75)])
    assert bo["d_tsr_error_pct_mean"] == pytest.approx(expected)
    assert bo["d_tsr_error_pct_mean"] < 0  # BO tracks lambda_* better than PI


def test_table_b_values_units_and_signs() -> None:
    t = table_b(_summaries())
    pi, bo = _row(t, "pi"), _row(t, "bo")
    assert pi["fx_kn_mean"] == pytest.approx(305.0)
    assert pi["fy_n_mean"] == pytest.approx(110.0) and pi["fz_n_mean"] == pytest.approx(50.0)
    # BO per seed: Fx 110, 120, 150 kN.
    assert bo["fx_kn_mean"] == pytest.approx(380 / 3)
    assert bo["d_fx_pct_mean"] == pytest.approx(np.mean([(f - 305) / 305 * 100 for f in (110, 120, 150)]))
    assert bo["d_fx_pct_mean"] < 0  # smaller loads are negative deltas
    assert bo["d_fy_pct_mean"] == pytest.approx(np.mean([(f - 110) / 110 * 100 for f in (60, 60, 85)]))
    assert bo["d_fz_pct_mean"] == pytest.approx(np.mean([(f - 50) / 50 * 100 for f in (30, 30, 40)]))
    assert bo["d_power_pct_mean"] > 0
    for q in ("power_mw", "fx_kn", "fy_n", "fz_n", "d_power_pct", "d_fx_pct", "d_fy_pct", "d_fz_pct"):
        assert {f"{q}_{s}" for s in ("mean", "std", "ci_low", "ci_high")} <= set(t.columns)
    # Rotor-total in-plane forces of ~0 N are shown at their precision, not rounded to "0".
    tiny = _summaries().with_columns(pl.col("mean_abs_fy_n") * 1e-3, pl.col("mean_abs_fz_n") * 1e-3)
    f = format_table(table_b(tiny))
    assert f.filter(pl.col("controller") == "pi")["⟨|F_y|⟩ [N]"][0] == "0.11"


def test_reference_can_be_another_controller() -> None:
    t = table_a(_summaries(), lambda_star=LAMBDA_STAR, reference="bo")
    assert t["controller"].to_list() == ["bo", "ddpg", "pi"]  # the reference, then as listed
    assert _row(t, "pi")["d_power_pct_mean"] == pytest.approx((4.1 - 4.6) / 4.6 * 100)
    assert t["delta_convention"][0] == "(X - bo) / bo * 100"


def test_extras_table() -> None:
    t = extras_table(_summaries())
    assert t["controller"].to_list() == ["bo", "ddpg", "pi"]
    bo, ddpg = _row(t, "bo"), _row(t, "ddpg")
    assert bo["cp_max_bound_mw_mean"] == pytest.approx(4.5)
    assert bo["capture_fraction_mean"] == pytest.approx(4.6 / 4.5)
    assert bo["delta_kinetic_energy_mj_mean"] == pytest.approx(2.5)  # seeds 0.5, 2.5, 4.5 MJ
    assert bo["overspeed_steps_mean"] == pytest.approx(2 / 3) and ddpg["overspeed_steps_mean"] == 15.0
    assert bo["torque_travel_knm_mean"] == pytest.approx(25.0)
    assert bo["pitch_travel_deg_mean"] == pytest.approx(12.0)
    assert bo["flap_del_mnm_mean"] == pytest.approx(8.25)
    assert "delta_convention" not in t.columns
    assert "flap_del_mnm_mean" not in extras_table(_summaries().drop("flap_del_nm")).columns


def test_table_errors() -> None:
    with pytest.raises(InputError, match="train_seed"):
        table_a(_summaries().drop("train_seed"), lambda_star=LAMBDA_STAR)
    with pytest.raises(InputError, match="reference"):
        table_a(_summaries().filter(pl.col("controller") != "pi"), lambda_star=LAMBDA_STAR)
    with pytest.raises(InputError, match="mean_abs_fx_n"):
        table_b(_summaries().drop("mean_abs_fx_n"))


def test_seed_tables_and_their_convention() -> None:
    a, b = seed_table_a(), seed_table_b()
    assert a["method"].to_list() == b["method"].to_list() == ["PI", "BO", "DDPG"]
    assert _row_m(a, "BO")["power_mw"] == 4.80 and _row_m(a, "DDPG")["d_tsr_pct"] == 11.1
    assert _row_m(b, "PI")["fx_kn"] == 295.162 and _row_m(b, "DDPG")["fy_n"] == -2.8e-2
    # The seed's tables follow (X - PI)/PI, not its text's (PI - X)/PI (SEED_DELTA_NOTE).
    assert round((4.95 - 4.05) / 4.05 * 100, 2) == _row_m(a, "DDPG")["d_power_pct"]
    # Its Delta <lambda> fits the change of |<lambda> - lambda_*|, not of <lambda>.
    err = {m: abs(_row_m(a, m)["tsr"] - SEED_LAMBDA_STAR) for m in ("PI", "DDPG")}
    assert round((err["DDPG"] - err["PI"]) / err["PI"] * 100, 1) == 11.1
    assert round((7.85 - 7.28) / 7.28 * 100, 1) != 11.1


def _row_m(df: pl.DataFrame, method: str) -> dict[str, Any]:
    return df.filter(pl.col("method") == method).row(0, named=True)


def test_side_by_side() -> None:
    s = side_by_side_a(table_a(_summaries(), lambda_star=LAMBDA_STAR))
    assert set(s["controller"].to_list()) == {"pi", "bo", "ddpg"}
    pi_rows = s.filter(pl.col("controller") == "pi")
    assert pi_rows["seed_quantity"].to_list() == ["power_mw", "tsr", "rotor_speed_rad_s"]
    is_bo_power = (pl.col("controller") == "bo") & (pl.col("our_quantity") == "power_mw")
    bo_power = s.filter(is_bo_power).row(0, named=True)
    assert bo_power["seed"] == 4.80 and bo_power["ours_mean"] == pytest.approx(4.6)
    assert bo_power["ours_minus_seed"] == pytest.approx(-0.2)
    assert bo_power["seed_in_ci"] == (bo_power["ours_ci_low"] <= 4.80 <= bo_power["ours_ci_high"])
    assert s.filter(pl.col("our_quantity") == "d_tsr_error_pct").height == 2
    # Controllers the seed does not have are left out; a mapping can add them.
    renamed = _summaries().with_columns(pl.col("controller").replace("ddpg", "baseline"))
    assert "baseline" not in side_by_side_a(table_a(renamed, lambda_star=LAMBDA_STAR))["controller"].to_list()
    mapped = side_by_side_a(
        table_a(renamed, lambda_star=LAMBDA_STAR), methods={"pi": "PI", "baseline": "DDPG"}
    )
    assert "baseline" in mapped["controller"].to_list()
    b = side_by_side_b(table_b(_summaries()))
    assert b.filter(pl.col("controller") == "bo")["seed_quantity"].to_list() == [
        "power_mw",
        "fx_kn",
        "fy_n",
        "fz_n",
        "d_fx_pct",
        "d_fy_pct",
        "d_fz_pct",
    ]


def test_format_table_and_markdown_shape() -> None:
    f = format_table(table_a(_summaries(), lambda_star=LAMBDA_STAR))
    assert f.columns[:3] == ["controller", "n_train_seeds", "n_episodes"]
    assert "⟨P_g⟩ [MW]" in f.columns and "ΔP_g [%]" in f.columns and f.columns[-1] == "delta_convention"
    assert _row(f, "bo")["⟨P_g⟩ [MW]"] == mean_pm(4.6, 0.2, (4.6 - 0.4968, 4.6 + 0.4968))
    assert _row(f, "pi")["ΔP_g [%]"] == "–"
    assert (
        format_table(table_a(_summaries(), lambda_star=LAMBDA_STAR), decimals=4)["⟨P_g⟩ [MW]"][0] == "4.1000"
    )
    md = to_markdown(f, caption="Δ = (X - PI)/PI")
    lines = md.split("\n")
    assert len(lines) == 2 + f.height + 2
    assert lines[-1] == "Δ = (X - PI)/PI" and lines[-2] == ""
    table_lines = lines[: 2 + f.height]
    unescaped = [ln.replace("\\|", "") for ln in table_lines]
    assert all(ln.startswith("|") and ln.endswith("|") for ln in table_lines)
    assert {ln.count("|") for ln in unescaped} == {f.width + 1}
    assert lines[1].split("|")[1:-1][:3] == [":---", "---:", "---:"]
    assert lines[2].startswith("| pi | 1 | 2 | 4.10 |")
    plain = to_markdown(seed_table_b(), float_decimals=2)
    assert plain.split("\n")[2] == "| PI | PI | 4.05 | 295.16 | 0.05 | 0.03 |  |  |  |"
    assert to_markdown(pl.DataFrame({"a|b": ["x|y"]})) == "| a\\|b |\n|:---|\n| x\\|y |"


def test_csv_round_trip(tmp_path: pathlib.Path) -> None:
    t = table_b(_summaries())
    path = tmp_path / "table_b.csv"
    t.write_csv(path)
    back = pl.read_csv(path, schema=t.schema)
    assert back.equals(t)


def test_tables_from_a_native_rollout() -> None:
    from turbo.plant import EnvSpec, rollout

    spec = EnvSpec(case="B", aero="bem", episode_steps=200)
    frames = []
    for name in ("pi", "baseline"):
        s, logs = rollout(spec, name, [0, 1], log=True)
        assert logs is not None
        dels = [damage_equivalent_load(log["flap_moment"], duration_s=log.height * spec.dt_s) for log in logs]
        frames.append(s.with_columns(pl.Series("flap_del_nm", dels), train_seed=pl.col("eval_seed")))
    df = pl.concat(frames)
    for t in (table_a(df, lambda_star=spec.optimum[0]), table_b(df), extras_table(df)):
        assert t["controller"].to_list()[0] == "pi" or "delta_convention" not in t.columns
        means = t.select(pl.col("^.*_mean$"))
        assert means.width > 0
        assert all(v is None or math.isfinite(v) for v in means.row(1))
    assert all(v > 0 for v in extras_table(df)["flap_del_mnm_mean"].to_list())
    speeds = speed_table(df, rated_rotor_speed_rad_s=spec.rated_rotor_speed_rad_s)
    assert speeds["controller"].to_list() == ["pi", "baseline"] and speeds["trips"].to_list() == [0, 0]
    assert wind_table(df).height == 2


# --- spreads over seeds, the speed constraint, the winds ---------------------------------------


def test_seed_spread_and_its_text() -> None:
    s = seed_spread([1.0, 2.0, 4.0, float("nan")])
    assert s.values == (1.0, 2.0, 4.0) and s.n == 3
    assert (s.median, s.q1, s.q3) == (2.0, 1.5, 3.0) and s.iqr == 1.5
    assert s.ci is not None
    low, high = scipy_stats.t.interval(0.95, 2, loc=7 / 3, scale=scipy_stats.sem([1.0, 2.0, 4.0]))
    assert s.ci == (pytest.approx(low), pytest.approx(high))
    # Two seeds: no interval (t = 12.7), and the text says so instead of printing one.
    two = seed_spread([1.0, 3.0])
    assert two.ci is None and two.std == pytest.approx(math.sqrt(2))
    assert "[" not in spread_text(two)
    assert math.isnan(seed_spread([5.0]).std) and spread_text(seed_spread([5.0])) == "5.00"
    with pytest.raises(InputError):
        seed_spread([float("nan")])
    assert mean_ci(float("nan"), None, n=3) == "–"
    assert mean_ci(0.051, (0.04, 0.06), n=3, fmt=".2g") == "0.051 [0.04, 0.06]"


def test_intervals_are_left_out_below_three_seeds() -> None:
    t = table_a(_summaries(), lambda_star=LAMBDA_STAR)
    ddpg = _row(t, "ddpg")  # two training seeds
    assert ddpg["power_mw_std"] is not None and ddpg["power_mw_ci_low"] is None
    f = format_table(t)
    assert _row(f, "ddpg")["⟨P_g⟩ [MW]"] == "5.10 ± 0.14"
    assert "[" in _row(f, "bo")["⟨P_g⟩ [MW]"]


def test_table_a_speed_envelope_columns() -> None:
    t = table_a(_summaries(), lambda_star=LAMBDA_STAR)
    bo, pi = _row(t, "bo"), _row(t, "pi")
    # Per training seed the max over its episodes (1.32, 1.33, 1.44), then the mean over seeds.
    assert bo["max_rotor_speed_rad_s_mean"] == pytest.approx((1.32 + 1.33 + 1.44) / 3)
    assert bo["time_above_rated_s_mean"] == pytest.approx((6.0 + 10.0 + 21.0) / 3)
    assert pi["max_rotor_speed_rad_s_mean"] == pytest.approx(1.29)
    # lambda_star is a parameter: another optimum changes the tracking delta, not the rest.
    other = table_a(_summaries(), lambda_star=7.55)
    assert _row(other, "bo")["d_tsr_error_pct_mean"] != pytest.approx(bo["d_tsr_error_pct_mean"])
    assert _row(other, "bo")["power_mw_mean"] == pytest.approx(bo["power_mw_mean"])


def test_speed_table_envelope_trips_and_stalls() -> None:
    s = pl.concat(
        [
            _summaries(),
            _summaries()
            .filter(pl.col("controller") == "pi")
            .with_columns(
                controller=pl.lit("baseline"), max_rotor_speed_rad_s=pl.lit(1.35), time_above_1p1_rated_s=0.5
            ),
        ],
        how="diagonal_relaxed",
    )
    t = speed_table(s, rated_rotor_speed_rad_s=RATED)
    assert t["controller"].to_list() == ["bo", "ddpg", "pi", "baseline"]
    bo, ddpg, pi, base = (_row(t, c) for c in ("bo", "ddpg", "pi", "baseline"))
    assert bo["max_rotor_speed_rad_s"] == pytest.approx(1.44) and bo[
        "min_rotor_speed_rad_s"
    ] == pytest.approx(1.10)
    assert bo["time_above_1p1_rated_s"] == pytest.approx(4.5 / 6)
    assert bo["n_train_seeds"] == 3 and pi["n_train_seeds"] == 1 and bo["n_episodes"] == 6
    # BO peaks above the baseline's 1.35, but one sample does not decide: it spends 0.75 s per
    # episode above 1.1 x rated against the baseline's 0.5 (within ENVELOPE_SLACK_S); PI stays
    # inside; DDPG tripped once (the baseline never) and stalled once (min 0.50 < 0.5 x 1.2671).
    assert (bo["within_envelope"], pi["within_envelope"], base["within_envelope"]) == (True, True, True)
    assert ddpg["within_envelope"] is False
    assert (ddpg["trips"], ddpg["stalls"], bo["trips"], bo["stalls"]) == (1, 1, 0, 0)
    assert ddpg["max_over_rated"] == pytest.approx(1.52 / RATED)
    # Time above 1.1 x rated decides: PI at the baseline's peak speed but 1.5 s longer above 1.1.
    longer = s.with_columns(
        pl.when(pl.col("controller") == "pi")
        .then(0.5 + ENVELOPE_SLACK_S + 0.5)
        .otherwise(pl.col("time_above_1p1_rated_s"))
        .alias("time_above_1p1_rated_s")
    )
    assert _row(speed_table(longer, rated_rotor_speed_rad_s=RATED), "pi")["within_envelope"] is False
    # Without the baseline there is no envelope to judge by.
    assert speed_table(_summaries(), rated_rotor_speed_rad_s=RATED)["within_envelope"].null_count() == 3
    f = format_speed_table(t, labels={"baseline": "NREL baseline"})
    assert (
        _row(f, "ddpg")["trips"] == "1 of 2" and _row(f, "ddpg")["within the baseline's envelope"] == "no †"
    )
    assert "NREL baseline" in f["controller"].to_list()


def test_wind_table_reads_each_wind_from_its_longest_episode() -> None:
    w = wind_table(_summaries())
    assert w["eval_seed"].to_list() == [1000, 1001]
    assert w["mean_wind_m_s"].to_list() == [10.4, 10.7] and w["wind_ti"].to_list() == [0.15, 0.18]
    assert w["steps"].to_list() == [4000, 4000]


def test_seed_stats_and_spread_tables() -> None:
    t = seed_stats_table(_summaries())
    assert t.select("controller", "quantity").rows() == [
        ("bo", "return"),
        ("bo", "power_mw"),
        ("ddpg", "return"),
        ("ddpg", "power_mw"),
    ]
    bo = t.row(1, named=True)
    assert bo["per_seed"] == pytest.approx([4.4, 4.6, 4.8]) and bo["median"] == pytest.approx(4.6)
    assert bo["q1"] == pytest.approx(4.5) and bo["q3"] == pytest.approx(4.7)
    assert bo["reference_mean"] == pytest.approx(4.1) and bo["k_better"] == 3
    assert bo["ci_low"] is not None
    ddpg = t.row(3, named=True)
    assert ddpg["n_seeds"] == 2 and ddpg["ci_low"] is None and ddpg["k_better"] == 2
    # A reference that beats every seed.
    strong = _summaries().with_columns(
        pl.when(pl.col("controller") == "pi")
        .then(9e6)
        .otherwise(pl.col("mean_power_w"))
        .alias("mean_power_w")
    )
    assert seed_stats_table(strong)["k_better"].to_list()[1::2] == [0, 0]
    sp = spread_table(_summaries())
    assert sp["controller"].to_list() == ["pi", "pi"]  # no baseline in these summaries
    power = sp.filter(pl.col("quantity") == "power_mw").row(0, named=True)
    assert power["n_winds"] == 2 and power["std"] == pytest.approx(np.std([4.0, 4.2], ddof=1))
    assert (power["min"], power["max"]) == (pytest.approx(4.0), pytest.approx(4.2))


def test_format_side_by_side_is_readable() -> None:
    side = side_by_side_b(table_b(_summaries()))
    f = format_side_by_side(side, labels={"bo": "BO"})
    assert f.columns == ["controller", "quantity", "seed", "ours (mean [95 % CI])", "ours − seed"]
    row = f.filter((pl.col("controller") == "BO") & (pl.col("quantity") == "⟨|F_x|⟩ [kN]")).row(0, named=True)
    assert row["seed"] == "81.8" and row["ours − seed"] == "+44.8"  # 126.67 - 81.82
    assert row["ours (mean [95 % CI])"].startswith("126.7 [")
    pi_fy = f.filter((pl.col("controller") == "pi") & (pl.col("quantity") == "⟨|F_y|⟩ [N]")).row(
        0, named=True
    )
    assert pi_fy["seed"] == "0.051" and pi_fy["ours (mean [95 % CI])"] == "110"
    a = format_side_by_side(side_by_side_a(table_a(_summaries(), lambda_star=LAMBDA_STAR)))
    ddpg_power = a.filter((pl.col("controller") == "ddpg") & (pl.col("quantity") == "⟨P_g⟩ [MW]")).row(0)
    assert ddpg_power[2:] == ("4.95", "5.10", "+0.15")
    assert a.filter(pl.col("quantity").str.contains("the seed's")).height == 2
    # No raw dumps: every cell is text, and no column repeats another.
    assert all(dt == pl.String for dt in a.dtypes) and len(set(a.columns)) == a.width


def test_missing_quantities_are_not_zero() -> None:
    s = _summaries().with_columns(
        flap_del_nm=pl.lit(float("nan")), mean_abs_my_nm=pl.lit(None, dtype=pl.Float64)
    )
    f = format_table(extras_table(s), missing="not computed (surface aerodynamics)")
    assert set(f["flap DEL [MN m]"].to_list()) == {"not computed (surface aerodynamics)"}
    assert set(f["⟨|M_y|⟩ [kN m]"].to_list()) == {"not computed (surface aerodynamics)"}
