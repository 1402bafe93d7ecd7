"""The seed's results tables, rebuilt from evaluation summaries, beside the seed's own numbers.

Input: per-episode summaries as `turbo.experiments.evaluate.summarise` returns them
(``mean_power_w`` W, electrical; ``mean_tsr``; ``mean_rotor_speed_rad_s`` rad/s; ``mean_abs_fx_n`` N, ...),
with a ``controller`` column and a ``train_seed`` column (null for an untrained controller). Each
quantity is first reduced over the evaluation episodes of one training seed (a mean, or for the
speed envelope the max); the table then gives its mean, sample std and 95 % Student-t interval
over the training seeds. A controller with one training seed (e.g. the PI) shows a mean and no
spread, and with fewer than `MIN_SEEDS_FOR_CI` seeds the interval is left out (null); the
report says once why (`turbo.analysis.stats.FEW_SEEDS_NOTE`).

Deltas are ours, in percent: ``Δ = (X - PI) / PI * 100`` per training seed, with PI the mean
of the reference controller over its own seeds (its spread is not propagated); a positive
ΔP_g is a power gain. Every built table carries that convention in a ``delta_convention``
column. See `SEED_DELTA_NOTE` for the seed's own (inconsistent) convention. λ* is a parameter:
the rotor's own optimum (``EnvSpec.optimum``), never a literal.

>>> import polars as pl
>>> from turbo.analysis.tables import format_table, table_a, to_markdown
>>> summaries = pl.DataFrame({
...     "controller": ["pi", "pi", "bo", "bo", "bo"],
...     "train_seed": [None, None, 0, 1, 2],
...     "mean_power_w": [4.0e6, 4.2e6, 4.3e6, 4.4e6, 4.5e6],
...     "mean_tsr": [7.2, 7.4, 7.5, 7.6, 7.7],
...     "mean_rotor_speed_rad_s": [1.20, 1.22, 1.25, 1.27, 1.29],
...     "time_above_rated_s": [0.0, 1.0, 3.0, 4.0, 5.0],
...     "max_rotor_speed_rad_s": [1.27, 1.28, 1.30, 1.31, 1.33],
... })
>>> t = table_a(summaries, lambda_star=7.7)
>>> cols = ["controller", "n_train_seeds", "power_mw_mean", "d_power_pct_mean"]
>>> t.select(cols).with_columns(pl.col(pl.Float64).round(3)).rows()
[('pi', 1, 4.1, None), ('bo', 3, 4.4, 7.317)]
>>> print(to_markdown(format_table(t).select("controller", "⟨P_g⟩ [MW]", "ΔP_g [%]")))
| controller | ⟨P_g⟩ [MW] | ΔP_g [%] |
|:---|:---|:---|
| pi | 4.10 | – |
| bo | 4.40 ± 0.10 [4.15, 4.65] | 7.3 ± 2.4 [1.3, 13.4] |
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import polars as pl

from turbo.analysis.stats import MIN_SEEDS_FOR_CI, mean_ci, mean_pm, seed_spread, summarise
from turbo.errors import InputError

__all__ = [
    "DELTA_CONVENTION",
    "ENVELOPE_SLACK_S",
    "SEED_CP_MAX",
    "SEED_DELTA_NOTE",
    "SEED_LAMBDA_STAR",
    "SEED_METHODS",
    "extras_table",
    "format_side_by_side",
    "format_speed_table",
    "format_table",
    "seed_stats_table",
    "seed_table_a",
    "seed_table_b",
    "side_by_side_a",
    "side_by_side_b",
    "speed_table",
    "spread_table",
    "table_a",
    "table_b",
    "to_markdown",
    "wind_table",
]

#: The seed's λ* (its Table 2: 7.55), used only to read the seed's own Δ⟨λ⟩ column; our tables take
#: the rotor's own optimum as a parameter.
SEED_LAMBDA_STAR = 7.55
#: The seed's Cp_max of the NREL 5-MW (its Table 1), at `SEED_LAMBDA_STAR`.
SEED_CP_MAX = 0.482

#: Our delta convention; ``{ref}`` is the reference controller's name.
DELTA_CONVENTION = "(X - {ref}) / {ref} * 100"

#: Our controller names (lower case) -> the seed's method keys in `seed_table_a`/`seed_table_b`.
SEED_METHODS: Mapping[str, str] = {"pi": "PI", "bo": "BO", "ddpg": "DDPG"}

SEED_DELTA_NOTE = (
    "The seed's text defines ΔP_g = (P_PI - P_ML)/P_PI and Δ⟨λ⟩ = (λ_PI - λ_ML)/λ_PI, but its "
    "tables follow (X - PI)/PI: DDPG's ΔP_g = +22.22 % is (4.95 - 4.05)/4.05 exactly (the text's "
    "formula gives -22.22 %), BO's +18.1 % is near (4.80 - 4.05)/4.05 = +18.5 %, and the load "
    "deltas of Table B are negative for smaller loads. Its Δ⟨λ⟩ column fits neither sign on ⟨λ⟩ "
    "((7.61 - 7.28)/7.28 = +4.5 %, printed -70.21 %); it fits the change of the tracking error "
    "|⟨λ⟩ - λ_*| with its λ_* = 7.55: DDPG (0.30 - 0.27)/0.27 = +11.1 % exactly, BO (0.06 - 0.27)/0.27 "
    "= -78 % (printed -70.21 %). We report both Δ⟨λ⟩ and Δ|⟨λ⟩ - λ_*|, with our rotor's own λ_*. "
    "Table B's F_y and F_z are rotor totals in the hub frame in the seed and in ours (about 0 N under "
    "uniform inflow), so they compare like for like; their deltas are ratios of near-zero numbers and "
    "carry no information. The seed's ΔF_y for DDPG (-44.38 %) fits |F_y| (0.028 vs 0.051 N), not its "
    "signed -2.8E-02."
)

# The seed's Table A (label tab:testA, "Results testcase A", Sec. 5.1 of Schena et al., ECCOMAS
# 2022), as printed: <P_g> MW, <lambda> -, <omega> rad/s, Delta P_g %, Delta <lambda> %.
_SEED_A: tuple[tuple[str, str, float, float, float, float | None, float | None], ...] = (
    ("PI", "PI", 4.05, 7.28, 1.22, None, None),
    ("BO", "Linear Controller (BO)", 4.80, 7.61, 1.32, 18.1, -70.21),
    ("DDPG", "RL (DDPG)", 4.95, 7.85, 1.36, 22.22, 11.1),
)

# The seed's Table B (label tab:res-loads, "Results Testcase B", Sec. 5.2), as printed: P_g MW,
# F_x kN, F_y N, F_z N, Delta F_x %, Delta F_y %, Delta F_z % (no Delta P_g column; its means
# imply -30.9 % for BO and -31.4 % for DDPG).
_SEED_B: tuple[tuple[str, str, float, float, float, float, float | None, float | None, float | None], ...] = (
    ("PI", "PI", 4.05, 295.162, 5.1e-2, 3.0e-2, None, None, None),
    ("BO", "Linear Controller (BO)", 2.8, 81.82, 4.8e-2, 2.1e-2, -73.0, -7.0, -31.0),
    ("DDPG", "RL (DDPG)", 2.78, 142.245, -2.8e-2, 2.8e-2, -53.81, -44.38, -8.0),
)

_Agg = Literal["mean", "max", "min"]


@dataclass(frozen=True)
class _Quantity:
    name: str  # output base name, with its unit
    source: str  # summary column
    scale: float  # output = source * scale
    label: str
    decimals: int
    agg: _Agg = "mean"  # how one training seed's episodes are reduced
    fmt: str | None = None  # a format spec where fixed decimals do not fit (near-zero forces)


@dataclass(frozen=True)
class _Delta:
    name: str
    base: pl.Expr  # on the per-seed frame of quantities
    label: str


_POWER = _Quantity("power_mw", "mean_power_w", 1e-6, "⟨P_g⟩ [MW]", 2)
_TABLE_A = (
    _POWER,
    _Quantity("tsr", "mean_tsr", 1.0, "⟨λ⟩ [-]", 2),
    _Quantity("rotor_speed_rad_s", "mean_rotor_speed_rad_s", 1.0, "⟨ω⟩ [rad/s]", 3),
    _Quantity("time_above_rated_s", "time_above_rated_s", 1.0, "time ω > rated [s]", 1),
    _Quantity("max_rotor_speed_rad_s", "max_rotor_speed_rad_s", 1.0, "max ω [rad/s]", 3, agg="max"),
)
_TABLE_B = (
    _POWER,
    _Quantity("fx_kn", "mean_abs_fx_n", 1e-3, "⟨|F_x|⟩ [kN]", 1),
    _Quantity("fy_n", "mean_abs_fy_n", 1.0, "⟨|F_y|⟩ [N]", 0, fmt=".3g"),
    _Quantity("fz_n", "mean_abs_fz_n", 1.0, "⟨|F_z|⟩ [N]", 0, fmt=".3g"),
)
_EXTRAS = (
    _Quantity("cp_max_bound_mw", "cp_max_bound_w", 1e-6, "Cp_max bound [MW]", 2),
    _Quantity("capture_fraction", "capture_fraction", 1.0, "captured [-]", 3),
    _Quantity("delta_kinetic_energy_mj", "delta_kinetic_energy_j", 1e-6, "ΔE_kin [MJ]", 2),
    _Quantity("overspeed_steps", "overspeed_steps", 1.0, "overspeed [steps]", 1),
    _Quantity("overpower_steps", "overpower_steps", 1.0, "overpower [steps]", 1),
    _Quantity("pitch_saturated_steps", "pitch_saturated_steps", 1.0, "pitch sat. [steps]", 1),
    _Quantity("torque_saturated_steps", "torque_saturated_steps", 1.0, "torque sat. [steps]", 1),
    _Quantity("pitch_travel_deg", "pitch_travel_deg", 1.0, "pitch travel [deg]", 1),
    _Quantity("torque_travel_knm", "torque_travel_nm", 1e-3, "torque travel [kN m]", 1),
)
_EXTRAS_OPTIONAL = (
    _Quantity("invalid_action_steps", "invalid_action_steps", 1.0, "invalid actions [steps]", 1),
    _Quantity("flap_del_mnm", "flap_del_nm", 1e-6, "flap DEL [MN m]", 3),
    _Quantity("my_knm", "mean_abs_my_nm", 1e-3, "⟨|M_y|⟩ [kN m]", 1),
    _Quantity("mz_knm", "mean_abs_mz_nm", 1e-3, "⟨|M_z|⟩ [kN m]", 1),
    _Quantity("fx_rate_kn_s", "mean_abs_fx_rate_n_s", 1e-3, "⟨|dF_x/dt|⟩ [kN/s]", 1),
)
_DELTA_LABELS: dict[str, tuple[str, int, str | None]] = {
    "d_power_pct": ("ΔP_g [%]", 1, None),
    "d_tsr_pct": ("Δ⟨λ⟩ [%]", 1, None),
    "d_tsr_error_pct": ("Δ|⟨λ⟩-λ_*| [%]", 1, None),
    "d_fx_pct": ("ΔF_x [%]", 1, None),
    "d_fy_pct": ("ΔF_y [%]", 1, None),
    "d_fz_pct": ("ΔF_z [%]", 1, None),
}
_LABELS: dict[str, tuple[str, int, str | None]] = {
    q.name: (q.label, q.decimals, q.fmt) for q in (*_TABLE_A, *_TABLE_B, *_EXTRAS, *_EXTRAS_OPTIONAL)
} | _DELTA_LABELS
_STATS = ("mean", "std", "ci_low", "ci_high")


def _check(summaries: pl.DataFrame, needed: Sequence[str]) -> None:
    missing = [c for c in needed if c not in summaries.columns]
    if missing:
        hint = ""
        if "train_seed" in missing:
            hint = " (add pl.lit(None).alias('train_seed') for untrained controllers)"
        raise InputError(f"summaries lack columns {missing}{hint}")


def _series_mean(s: pl.Series) -> float:
    """Mean of a numeric series as a float (NaN when empty or all null)."""
    v = s.cast(pl.Float64).drop_nulls()
    return float(v.to_numpy().mean()) if v.len() else math.nan


def _reduce(q: _Quantity) -> pl.Expr:
    v = pl.col(q.source).cast(pl.Float64)
    agg = {"mean": v.mean(), "max": v.max(), "min": v.min()}[q.agg]
    return (agg * q.scale).alias(q.name)


def _build(
    summaries: pl.DataFrame,
    quantities: Sequence[_Quantity],
    deltas: Sequence[_Delta],
    *,
    reference: str,
    confidence: float,
    min_seeds_ci: int = MIN_SEEDS_FOR_CI,
) -> pl.DataFrame:
    _check(summaries, ["controller", "train_seed", *(q.source for q in quantities)])
    per_seed = summaries.group_by("controller", "train_seed", maintain_order=True).agg(
        pl.len().alias("n_episodes"), *(_reduce(q) for q in quantities)
    )
    controllers = per_seed["controller"].unique(maintain_order=True).to_list()
    names = [q.name for q in quantities]
    if deltas:
        if reference not in controllers:
            raise InputError(f"reference controller {reference!r} not in summaries (have {controllers})")
        is_ref = pl.col("controller") == reference
        ref_values = per_seed.filter(is_ref).select(d.base.mean().alias(d.name) for d in deltas).row(0)
        per_seed = per_seed.with_columns(
            pl.when(~is_ref).then((d.base - r) / r * 100.0).alias(d.name) for d, r in zip(deltas, ref_values)
        )
        names += [d.name for d in deltas]
        controllers = [reference, *(c for c in controllers if c != reference)]
    long = summarise(per_seed, "controller", names, confidence=confidence).with_columns(
        pl.when(pl.col("n") >= min_seeds_ci).then(pl.col("ci_low")).alias("ci_low"),
        pl.when(pl.col("n") >= min_seeds_ci).then(pl.col("ci_high")).alias("ci_high"),
    )
    out = (
        per_seed.group_by("controller")
        .agg(pl.len().alias("n_train_seeds"), pl.col("n_episodes").sum())
        .with_columns(pl.col("n_train_seeds").cast(pl.Int64), pl.col("n_episodes").cast(pl.Int64))
    )
    order = pl.DataFrame({"controller": controllers}, schema={"controller": per_seed.schema["controller"]})
    out = order.join(out, on="controller", how="left", maintain_order="left")
    for name in names:
        stats = long.filter(pl.col("variable") == name).select(
            "controller", *(pl.col(s).alias(f"{name}_{s}") for s in _STATS)
        )
        out = out.join(stats, on="controller", how="left", maintain_order="left")
    if deltas:
        out = out.with_columns(pl.lit(DELTA_CONVENTION.format(ref=reference)).alias("delta_convention"))
    return out


def table_a(
    summaries: pl.DataFrame,
    *,
    lambda_star: float,
    reference: str = "pi",
    confidence: float = 0.95,
) -> pl.DataFrame:
    """The seed's Table A (test case A), with the speed envelope: power, tip-speed ratio, rotor
    speed, time above rated speed, max rotor speed, and deltas vs PI.

    Args:
        summaries: per-episode summaries with ``controller``, ``train_seed``, ``mean_power_w``
            (W), ``mean_tsr`` (-), ``mean_rotor_speed_rad_s`` (rad/s), ``time_above_rated_s`` (s)
            and ``max_rotor_speed_rad_s`` (rad/s).
        lambda_star: target tip-speed ratio for the tracking-error delta: the rotor's own
            optimum (``EnvSpec.optimum[0]``).
        reference: the controller the deltas are taken against (the seed's PI is ``"pi"``).
        confidence: coverage of the intervals.

    Returns:
        One row per controller, the reference first: ``controller``, ``n_train_seeds``,
        ``n_episodes``, then ``{q}_mean``, ``{q}_std``, ``{q}_ci_low``, ``{q}_ci_high`` for
        q in ``power_mw`` (MW), ``tsr``, ``rotor_speed_rad_s``, ``time_above_rated_s`` (mean
        per episode), ``max_rotor_speed_rad_s`` (per training seed the max over its
        episodes), ``d_power_pct``, ``d_tsr_pct`` (% of ⟨λ⟩) and ``d_tsr_error_pct`` (% change
        of ``|⟨λ⟩ - lambda_star|``, from the per-seed mean ⟨λ⟩), null for the reference; and
        ``delta_convention``. Intervals are null below `MIN_SEEDS_FOR_CI` training seeds.
    """
    deltas = (
        _Delta("d_power_pct", pl.col("power_mw"), "ΔP_g"),
        _Delta("d_tsr_pct", pl.col("tsr"), "Δ⟨λ⟩"),
        _Delta("d_tsr_error_pct", (pl.col("tsr") - lambda_star).abs(), "Δ|⟨λ⟩-λ_*|"),
    )
    return _build(summaries, _TABLE_A, deltas, reference=reference, confidence=confidence)


def table_b(summaries: pl.DataFrame, *, reference: str = "pi", confidence: float = 0.95) -> pl.DataFrame:
    """The seed's Table B (test case B): power and rotor-total hub-frame forces, with deltas vs PI.

    Args:
        summaries: per-episode summaries with ``controller``, ``train_seed``, ``mean_power_w``
            (W) and ``mean_abs_fx_n``, ``mean_abs_fy_n``, ``mean_abs_fz_n`` (episode means of the
            rotor-total hub-frame |F|, N; F_x is the thrust, F_y and F_z are about 0 under
            uniform inflow). NaN where the aerodynamics mode does not compute a force.
        reference: the controller the deltas are taken against.
        confidence: coverage of the intervals.

    Returns:
        As `table_a`, for q in ``power_mw`` (MW), ``fx_kn`` (kN), ``fy_n`` (N), ``fz_n`` (N),
        ``d_power_pct``, ``d_fx_pct``, ``d_fy_pct``, ``d_fz_pct`` (%).
    """
    deltas = tuple(_Delta(f"d_{q.name.split('_')[0]}_pct", pl.col(q.name), q.label) for q in _TABLE_B)
    return _build(summaries, _TABLE_B, deltas, reference=reference, confidence=confidence)


def extras_table(summaries: pl.DataFrame, *, confidence: float = 0.95) -> pl.DataFrame:
    """Energy honesty and constraint hits, to set beside Table A or B.

    Args:
        summaries: per-episode summaries with ``controller``, ``train_seed``,
            ``cp_max_bound_w`` (W), ``capture_fraction`` (-), ``delta_kinetic_energy_j`` (J),
            ``overspeed_steps``, ``overpower_steps``, ``pitch_saturated_steps``,
            ``torque_saturated_steps``, ``pitch_travel_deg`` (deg), ``torque_travel_nm`` (N m),
            and optionally ``invalid_action_steps``, ``flap_del_nm`` (the flapwise DEL, N m),
            ``mean_abs_my_nm``, ``mean_abs_mz_nm`` (N m) and ``mean_abs_fx_rate_n_s`` (N/s); NaN or null
            where the aerodynamics mode does not compute them (shown as missing, never 0).
        confidence: coverage of the intervals.

    Returns:
        One row per controller (order of appearance): ``controller``, ``n_train_seeds``,
        ``n_episodes`` and the four statistics of ``cp_max_bound_mw`` (MW),
        ``capture_fraction``, ``delta_kinetic_energy_mj`` (MJ), the step counts per episode,
        ``pitch_travel_deg``, ``torque_travel_knm`` (kN m) and, when given,
        ``invalid_action_steps``, ``flap_del_mnm`` (MN m), ``my_knm``, ``mz_knm`` (kN m) and
        ``fx_rate_kn_s`` (kN/s).
    """
    quantities = (*_EXTRAS, *(q for q in _EXTRAS_OPTIONAL if q.source in summaries.columns))
    return _build(summaries, quantities, (), reference="", confidence=confidence)


# ----------------------------------------------------------------------------------------------
# the speed constraint, the winds, and the spread over seeds and winds


#: How much longer per episode than the reference a controller may run above 1.1 x rated and
#: stay within its speed envelope, s: 1 % of the seed's 100-s episode.
ENVELOPE_SLACK_S = 1.0


def speed_table(
    summaries: pl.DataFrame,
    *,
    rated_rotor_speed_rad_s: float,
    stall_fraction: float = 0.5,
    reference: str = "baseline",
) -> pl.DataFrame:
    """The speed constraint for every controller, over all its evaluation episodes.

    A controller is *within the envelope* when, on the same winds as ``reference``, it trips in
    no larger share of its episodes and spends at most `ENVELOPE_SLACK_S` longer per episode
    above 1.1 x rated (the mean over its episodes of ``time_above_1p1_rated_s``); only such a
    controller's gain over the PI is like for like. The peak speed (``max_rotor_speed_rad_s``)
    is reported but does not decide: it is one sample of one episode.

    Args:
        summaries: per-episode summaries with ``controller``, ``train_seed``,
            ``time_above_rated_s``, ``time_above_1p1_rated_s`` (s), ``max_rotor_speed_rad_s``,
            ``min_rotor_speed_rad_s`` (rad/s) and ``tripped`` (bool).
        rated_rotor_speed_rad_s: the rated rotor speed, rad/s.
        stall_fraction: an episode stalls when its min ω is below this fraction of rated.
        reference: the controller whose envelope is the limit (the NREL baseline).

    Returns:
        One row per controller (order of appearance): ``controller``, ``n_train_seeds``,
        ``n_episodes``, ``time_above_rated_s``, ``time_above_1p1_rated_s`` (means per episode),
        ``max_rotor_speed_rad_s``, ``min_rotor_speed_rad_s`` (max and min over episodes, rad/s),
        ``max_over_rated`` (max ω / rated), ``trips``, ``stalls`` (episodes) and
        ``within_envelope`` (bool; null for all when ``reference`` is missing).

    >>> import polars as pl
    >>> s = pl.DataFrame({"controller": ["baseline", "bo", "bo", "pi"], "train_seed": [None, 0, 1, None],
    ...     "time_above_rated_s": [2.0, 9.0, 1.0, 3.0], "time_above_1p1_rated_s": [0.0, 3.0, 0.0, 0.4],
    ...     "max_rotor_speed_rad_s": [1.35, 1.45, 1.30, 1.36], "min_rotor_speed_rad_s": [1.1, 0.5, 1.0, 1.1],
    ...     "tripped": [False, False, False, False]})
    >>> speed_table(s, rated_rotor_speed_rad_s=1.267).select("controller", "stalls", "within_envelope").rows()
    [('baseline', 0, True), ('bo', 1, False), ('pi', 0, True)]
    """
    cols = [
        "time_above_rated_s",
        "time_above_1p1_rated_s",
        "max_rotor_speed_rad_s",
        "min_rotor_speed_rad_s",
        "tripped",
    ]
    _check(summaries, ["controller", "train_seed", *cols])
    stall = stall_fraction * rated_rotor_speed_rad_s
    out = summaries.group_by("controller", maintain_order=True).agg(
        pl.col("train_seed").drop_nulls().n_unique().clip(1).cast(pl.Int64).alias("n_train_seeds"),
        pl.len().cast(pl.Int64).alias("n_episodes"),
        pl.col("time_above_rated_s").cast(pl.Float64).mean(),
        pl.col("time_above_1p1_rated_s").cast(pl.Float64).mean(),
        pl.col("max_rotor_speed_rad_s").cast(pl.Float64).max(),
        pl.col("min_rotor_speed_rad_s").cast(pl.Float64).min(),
        pl.col("tripped").cast(pl.Int64).sum().alias("trips"),
        (pl.col("min_rotor_speed_rad_s") < stall).cast(pl.Int64).sum().alias("stalls"),
    )
    out = out.with_columns(
        (pl.col("max_rotor_speed_rad_s") / rated_rotor_speed_rad_s).alias("max_over_rated")
    )
    ref = out.filter(pl.col("controller") == reference)
    if ref.height == 0:
        return out.with_columns(pl.lit(None, dtype=pl.Boolean).alias("within_envelope"))
    t_max = float(ref["time_above_1p1_rated_s"][0])
    trip_rate = float(ref["trips"][0]) / float(ref["n_episodes"][0])
    eps = 1e-9
    return out.with_columns(
        (
            (pl.col("time_above_1p1_rated_s") <= t_max + ENVELOPE_SLACK_S + eps)
            & (pl.col("trips") / pl.col("n_episodes") <= trip_rate + eps)
        ).alias("within_envelope")
    )


def format_speed_table(speeds: pl.DataFrame, *, labels: Mapping[str, str] | None = None) -> pl.DataFrame:
    """Display form of `speed_table`: one string column per quantity, trips as ``"k of n"``."""
    names = labels or {}

    def envelope(v: bool | None) -> str:
        return "–" if v is None else ("yes" if v else "no †")

    rows = []
    for r in speeds.iter_rows(named=True):
        rows.append(
            {
                "controller": names.get(r["controller"], r["controller"]),
                "episodes": str(r["n_episodes"]),
                "time ω > rated [s]": f"{r['time_above_rated_s']:.1f}",
                "time ω > 1.1 × rated [s]": f"{r['time_above_1p1_rated_s']:.1f}",
                "max ω [rad/s]": f"{r['max_rotor_speed_rad_s']:.3f}",
                "max ω / rated [-]": f"{r['max_over_rated']:.3f}",
                "min ω [rad/s]": f"{r['min_rotor_speed_rad_s']:.3f}",
                "trips": f"{r['trips']} of {r['n_episodes']}",
                "stalls": f"{r['stalls']} of {r['n_episodes']}",
                "within the baseline's envelope": envelope(r["within_envelope"]),
            }
        )
    return pl.DataFrame(rows, schema={k: pl.String for k in rows[0]} if rows else None)


def wind_table(summaries: pl.DataFrame) -> pl.DataFrame:
    """Each evaluation wind's mean and turbulence intensity, from its longest episode.

    The true wind does not depend on the controller; an episode that tripped covers only part
    of its record, so each wind is read from the longest episode on it.

    Args:
        summaries: per-episode summaries with ``eval_seed``, ``steps``, ``mean_wind_m_s`` (m/s)
            and ``wind_ti`` (-, std / mean of the episode's true wind).

    Returns:
        One row per evaluation wind, by seed: ``eval_seed``, ``steps``, ``mean_wind_m_s`` (m/s),
        ``wind_ti`` (-).
    """
    _check(summaries, ["eval_seed", "steps", "mean_wind_m_s", "wind_ti"])
    return (
        summaries.sort("steps", descending=True, maintain_order=True)
        .group_by("eval_seed", maintain_order=True)
        .agg(pl.col("steps").first(), pl.col("mean_wind_m_s").first(), pl.col("wind_ti").first())
        .sort("eval_seed")
    )


def seed_stats_table(
    summaries: pl.DataFrame,
    *,
    reference: str = "pi",
    values: Sequence[tuple[str, float, str]] = (
        ("total_reward", 1.0, "return"),
        ("mean_power_w", 1e-6, "power_mw"),
    ),
    confidence: float = 0.95,
) -> pl.DataFrame:
    """Agents trained on several seeds: per-seed values, median, IQR, mean and interval, and how
    many seeds beat the reference controller's held-out mean.

    Every controller with a non-null ``train_seed`` is an agent. Each seed's value is its mean
    over the evaluation episodes; a seed *beats* the reference when its value is above the
    reference's mean over its episodes (higher is better for the return and the power).

    Args:
        summaries: per-episode summaries with ``controller``, ``train_seed`` and the columns of
            ``values``.
        reference: the controller to beat.
        values: ``(column, scale, name)`` triples.
        confidence: coverage of the interval (null below `MIN_SEEDS_FOR_CI` seeds).

    Returns:
        One row per agent and value: ``controller``, ``quantity`` (the name), ``n_seeds``,
        ``per_seed`` (list of floats, by training seed), ``mean``, ``std``, ``ci_low``,
        ``ci_high``, ``median``, ``q1``, ``q3``, ``reference_mean`` and ``k_better``.
    """
    _check(summaries, ["controller", "train_seed", *(v[0] for v in values)])
    ref = summaries.filter(pl.col("controller") == reference)
    agents = summaries.filter(pl.col("train_seed").is_not_null())
    rows: list[dict[str, object]] = []
    for controller in agents["controller"].unique(maintain_order=True).to_list():
        if controller == reference:
            continue
        mine = agents.filter(pl.col("controller") == controller)
        per_seed = mine.group_by("train_seed").agg(*(pl.col(c).cast(pl.Float64).mean() for c, _, _ in values))
        per_seed = per_seed.sort("train_seed")
        for column, scale, name in values:
            x = (per_seed[column] * scale).to_list()
            finite = [float(v) for v in x if v is not None and not math.isnan(v)]
            ref_mean = _series_mean(ref[column]) * scale if ref.height else math.nan
            row: dict[str, object] = {
                "controller": controller,
                "quantity": name,
                "n_seeds": len(finite),
                "per_seed": finite,
                "reference_mean": ref_mean,
            }
            if finite:
                s = seed_spread(finite, confidence=confidence)
                row |= {
                    "mean": s.mean,
                    "std": s.std,
                    "ci_low": s.ci[0] if s.ci else None,
                    "ci_high": s.ci[1] if s.ci else None,
                    "median": s.median,
                    "q1": s.q1,
                    "q3": s.q3,
                    "k_better": sum(v > ref_mean for v in finite) if ref.height else None,
                }
            rows.append(row)
    schema: dict[str, pl.DataType | type[pl.DataType]] = {
        "controller": pl.String,
        "quantity": pl.String,
        "n_seeds": pl.Int64,
        "per_seed": pl.List(pl.Float64),
        "mean": pl.Float64,
        "std": pl.Float64,
        "ci_low": pl.Float64,
        "ci_high": pl.Float64,
        "median": pl.Float64,
        "q1": pl.Float64,
        "q3": pl.Float64,
        "reference_mean": pl.Float64,
        "k_better": pl.Int64,
    }
    return pl.DataFrame(rows, schema=schema)


def spread_table(
    summaries: pl.DataFrame,
    *,
    controllers: Sequence[str] = ("pi", "baseline"),
    values: Sequence[tuple[str, float, str]] = (
        ("total_reward", 1.0, "return"),
        ("mean_power_w", 1e-6, "power_mw"),
    ),
) -> pl.DataFrame:
    """Wind-to-wind spread of untrained controllers: mean, std, min and max over the evaluation winds.

    Returns:
        One row per controller present and value: ``controller``, ``quantity``, ``n_winds``,
        ``mean``, ``std`` (sample std over winds), ``min``, ``max``.
    """
    _check(summaries, ["controller", *(v[0] for v in values)])
    frames = []
    for c in controllers:
        sub = summaries.filter(pl.col("controller") == c)
        if sub.height == 0:
            continue
        for column, scale, name in values:
            v = pl.col(column).cast(pl.Float64) * scale
            frames.append(
                sub.select(
                    pl.lit(c).alias("controller"),
                    pl.lit(name).alias("quantity"),
                    pl.len().cast(pl.Int64).alias("n_winds"),
                    v.mean().alias("mean"),
                    v.std(ddof=1).alias("std"),
                    v.min().alias("min"),
                    v.max().alias("max"),
                )
            )
    schema = {
        "controller": pl.String,
        "quantity": pl.String,
        "n_winds": pl.Int64,
        "mean": pl.Float64,
        "std": pl.Float64,
        "min": pl.Float64,
        "max": pl.Float64,
    }
    return pl.concat(frames) if frames else pl.DataFrame(schema=schema)


# ----------------------------------------------------------------------------------------------
# the seed's tables


def seed_table_a() -> pl.DataFrame:
    """The seed's Table A as printed: ``method``, ``label``, ``power_mw``, ``tsr``,
    ``rotor_speed_rad_s``, ``d_power_pct``, ``d_tsr_pct`` (null for PI)."""
    return pl.DataFrame(
        _SEED_A,
        schema={
            "method": pl.String,
            "label": pl.String,
            "power_mw": pl.Float64,
            "tsr": pl.Float64,
            "rotor_speed_rad_s": pl.Float64,
            "d_power_pct": pl.Float64,
            "d_tsr_pct": pl.Float64,
        },
        orient="row",
    )


def seed_table_b() -> pl.DataFrame:
    """The seed's Table B as printed: ``method``, ``label``, ``power_mw``, ``fx_kn``, ``fy_n``,
    ``fz_n``, ``d_fx_pct``, ``d_fy_pct``, ``d_fz_pct`` (null for PI)."""
    names = ("method", "label", "power_mw", "fx_kn", "fy_n", "fz_n", "d_fx_pct", "d_fy_pct", "d_fz_pct")
    return pl.DataFrame(
        _SEED_B, schema={n: pl.String if i < 2 else pl.Float64 for i, n in enumerate(names)}, orient="row"
    )


_SIDE_BY_SIDE_SCHEMA = {
    "controller": pl.String,
    "method": pl.String,
    "seed_quantity": pl.String,
    "our_quantity": pl.String,
    "seed": pl.Float64,
    "ours_n": pl.Int64,
    "ours_mean": pl.Float64,
    "ours_std": pl.Float64,
    "ours_ci_low": pl.Float64,
    "ours_ci_high": pl.Float64,
    "ours_minus_seed": pl.Float64,
    "seed_in_ci": pl.Boolean,
}


def _side_by_side(
    ours: pl.DataFrame, seed: pl.DataFrame, pairs: Sequence[tuple[str, str]], methods: Mapping[str, str]
) -> pl.DataFrame:
    by_method = {r["method"]: r for r in seed.iter_rows(named=True)}
    rows: list[dict[str, object]] = []
    for row in ours.iter_rows(named=True):
        method = methods.get(str(row["controller"]).lower())
        if method is None or method not in by_method:
            continue
        for seed_q, our_q in pairs:
            s = by_method[method].get(seed_q)
            if s is None:
                continue
            m, sd, lo, hi = (row.get(f"{our_q}_{k}") for k in _STATS)
            rows.append(
                {
                    "controller": row["controller"],
                    "method": method,
                    "seed_quantity": seed_q,
                    "our_quantity": our_q,
                    "seed": s,
                    "ours_n": row.get("n_train_seeds"),
                    "ours_mean": m,
                    "ours_std": sd,
                    "ours_ci_low": lo,
                    "ours_ci_high": hi,
                    "ours_minus_seed": None if m is None else m - s,
                    "seed_in_ci": None if lo is None or hi is None else bool(lo <= s <= hi),
                }
            )
    return pl.DataFrame(rows, schema=_SIDE_BY_SIDE_SCHEMA)


def side_by_side_a(ours: pl.DataFrame, *, methods: Mapping[str, str] = SEED_METHODS) -> pl.DataFrame:
    """Our Table A (from `table_a`) beside the seed's, one row per controller and quantity.

    The seed's ``d_tsr_pct`` is set against both our ``d_tsr_pct`` and our
    ``d_tsr_error_pct`` (which its numbers fit; see `SEED_DELTA_NOTE`).

    Args:
        ours: the output of `table_a`.
        methods: our controller name (lower case) -> the seed's method (``"PI"``, ``"BO"``,
            ``"DDPG"``); controllers not in it are left out.

    Returns:
        ``controller``, ``method``, ``seed_quantity``, ``our_quantity``, ``seed``, ``ours_n``
        (training seeds), ``ours_mean``, ``ours_std``, ``ours_ci_low``, ``ours_ci_high``,
        ``ours_minus_seed`` and ``seed_in_ci`` (null where there is no interval); quantities
        the seed leaves blank (PI's deltas) are left out.
    """
    pairs = [(q, q) for q in ("power_mw", "tsr", "rotor_speed_rad_s", "d_power_pct", "d_tsr_pct")]
    pairs.append(("d_tsr_pct", "d_tsr_error_pct"))
    return _side_by_side(ours, seed_table_a(), pairs, methods)


def side_by_side_b(ours: pl.DataFrame, *, methods: Mapping[str, str] = SEED_METHODS) -> pl.DataFrame:
    """Our Table B (from `table_b`) beside the seed's; columns as in `side_by_side_a`.

    Both the seed's F_y, F_z and ours are rotor totals in the hub frame (about 0 N under
    uniform inflow), so they compare like for like.
    """
    pairs = [(q, q) for q in ("power_mw", "fx_kn", "fy_n", "fz_n", "d_fx_pct", "d_fy_pct", "d_fz_pct")]
    return _side_by_side(ours, seed_table_b(), pairs, methods)


def format_side_by_side(df: pl.DataFrame, *, labels: Mapping[str, str] | None = None) -> pl.DataFrame:
    """Display form of `side_by_side_a`/`side_by_side_b`: one row per controller and quantity,
    columns ``controller | quantity | seed | ours (mean [95 % CI]) | ours − seed``, each number
    rounded to the quantity's precision; intervals only from `MIN_SEEDS_FOR_CI` seeds on."""
    names = labels or {}
    rows = []
    for r in df.iter_rows(named=True):
        label, decimals, fmt = _LABELS.get(r["our_quantity"], (r["our_quantity"], 3, None))
        if r["seed_quantity"] != r["our_quantity"]:
            seed_label = _LABELS.get(r["seed_quantity"], (r["seed_quantity"], 3, None))[0]
            label = f"{label} (the seed's {seed_label})"
        spec = fmt if fmt is not None else f".{decimals}f"
        n = int(r["ours_n"]) if r["ours_n"] is not None else 1
        diff = r["ours_minus_seed"]
        rows.append(
            {
                "controller": names.get(r["controller"], r["controller"]),
                "quantity": label,
                "seed": format(r["seed"], spec),
                "ours (mean [95 % CI])": mean_ci(
                    r["ours_mean"], (r["ours_ci_low"], r["ours_ci_high"]), n=n, decimals=decimals, fmt=fmt
                ),
                "ours − seed": "–" if diff is None or math.isnan(diff) else format(diff, "+" + spec),
            }
        )
    columns = ["controller", "quantity", "seed", "ours (mean [95 % CI])", "ours − seed"]
    return pl.DataFrame(rows, schema={c: pl.String for c in columns})


def format_table(
    df: pl.DataFrame,
    *,
    decimals: int | Mapping[str, int] | None = None,
    missing: str = "–",
) -> pl.DataFrame:
    """Display form of a built table: each ``{q}_mean/_std/_ci_low/_ci_high`` quadruple becomes
    one string column ``"mean ± std [ci_low, ci_high]"`` under a labelled header.

    Where the table has ``n_train_seeds`` and a row has more than one but fewer than
    `MIN_SEEDS_FOR_CI`, the interval is left out (the report says so once: `FEW_SEEDS_NOTE`).

    Args:
        df: the output of `table_a`, `table_b` or `extras_table`.
        decimals: digits after the point, for all quantities or per quantity base name
            (``{"power_mw": 3}``); defaults to a per-quantity choice.
        missing: the text for a quantity that was not computed (null or NaN mean in every row),
            e.g. ``"not computed (surface aerodynamics)"``; a single missing cell (the
            reference's own delta) reads ``"–"``.

    Returns:
        The other columns unchanged, in place, and the formatted quantities.
    """
    exprs: list[pl.Expr | pl.Series] = []
    skip: set[str] = set()
    seeds = df["n_train_seeds"].to_list() if "n_train_seeds" in df.columns else [None] * df.height
    for col in df.columns:
        if col in skip:
            continue
        base = col.removesuffix("_mean")
        quad = [f"{base}_{s}" for s in _STATS]
        if col.endswith("_mean") and all(c in df.columns for c in quad):
            skip.update(quad)
            label, default, fmt = _LABELS.get(base, (base, 3, None))
            if isinstance(decimals, int):
                d, fmt = decimals, None
            elif decimals is not None and base in decimals:
                d, fmt = decimals[base], None
            else:
                d = default
            texts = []
            means = df[col].to_list()
            computed = any(m is not None and not math.isnan(m) for m in means)
            for m, s, lo, hi, n in zip(*(df[c].to_list() for c in quad), seeds):
                if m is None or math.isnan(m):
                    texts.append("–" if computed else missing)
                elif n is not None and 1 < n < MIN_SEEDS_FOR_CI:
                    texts.append(mean_pm(m, s, None, decimals=d, fmt=fmt))
                else:
                    texts.append(mean_pm(m, s, (lo, hi), decimals=d, fmt=fmt))
            exprs.append(pl.Series(label, texts, dtype=pl.String))
        else:
            exprs.append(pl.col(col))
    return df.select(exprs)


def _cell(x: object, float_decimals: int | None) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        return f"{x:.{float_decimals}f}" if float_decimals is not None else f"{x:.6g}"
    return str(x).replace("|", "\\|").replace("\n", "<br>")


def to_markdown(df: pl.DataFrame, *, float_decimals: int | None = None, caption: str | None = None) -> str:
    """A GitHub-flavoured Markdown table of ``df`` (numbers right-aligned, nulls empty).

    Args:
        df: any flat frame (e.g. `format_table`'s output, or a seed table).
        float_decimals: fixed decimals for float cells; default 6 significant digits.
        caption: a line set under the table, after a blank line.

    Returns:
        The table's lines joined by newlines (no trailing newline).
    """
    header = "| " + " | ".join(_cell(c, None) for c in df.columns) + " |"
    align = "|" + "|".join("---:" if df.schema[c].is_numeric() else ":---" for c in df.columns) + "|"
    body = ["| " + " | ".join(_cell(x, float_decimals) for x in row) + " |" for row in df.iter_rows()]
    lines = [header, align, *body]
    if caption:
        lines += ["", caption]
    return "\n".join(lines)
