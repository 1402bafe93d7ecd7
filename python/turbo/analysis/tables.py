"""The seed's results tables, rebuilt from evaluation summaries, beside the seed's own numbers.

Input: per-episode summaries as `turbo.plant.rollout` returns them (``mean_power`` W,
``mean_tsr``, ``mean_rotor_speed`` rad/s, ``mean_abs_fx`` N, ...), with a ``controller``
column and a ``train_seed`` column (null or constant for an untrained controller). Each
quantity is first averaged over the evaluation episodes of one training seed; the table then
gives its mean, sample std and 95 % Student-t interval over the training seeds (so a
controller with a single training seed, e.g. the PI, shows a mean and no spread).

Deltas are ours, in percent: ``Δ = (X - PI) / PI * 100`` per training seed, with PI the mean
of the reference controller over its own seeds (its spread is not propagated); a positive
ΔP_g is a power gain. Every built table carries that convention in a ``delta_convention``
column. See `SEED_DELTA_NOTE` for the seed's own (inconsistent) convention.

>>> import polars as pl
>>> from turbo.analysis.tables import format_table, table_a, to_markdown
>>> summaries = pl.DataFrame({
...     "controller": ["pi", "pi", "bo", "bo", "bo"],
...     "train_seed": [None, None, 0, 1, 2],
...     "mean_power": [4.0e6, 4.2e6, 4.3e6, 4.4e6, 4.5e6],
...     "mean_tsr": [7.2, 7.4, 7.5, 7.6, 7.7],
...     "mean_rotor_speed": [1.20, 1.22, 1.25, 1.27, 1.29],
... })
>>> t = table_a(summaries)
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

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import polars as pl

from turbo.analysis.stats import mean_pm, summarise
from turbo.errors import InputError

__all__ = [
    "DELTA_CONVENTION",
    "LAMBDA_STAR",
    "SEED_DELTA_NOTE",
    "SEED_METHODS",
    "extras_table",
    "format_table",
    "seed_table_a",
    "seed_table_b",
    "side_by_side_a",
    "side_by_side_b",
    "table_a",
    "table_b",
    "to_markdown",
]

#: Tip-speed ratio at peak Cp used by the seed's reward r1 (its Table 2: lambda_* = 7.55).
LAMBDA_STAR = 7.55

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
    "|⟨λ⟩ - λ_*| (λ_* = 7.55): DDPG (0.30 - 0.27)/0.27 = +11.1 % exactly, BO (0.06 - 0.27)/0.27 "
    "= -78 % (printed -70.21 %). We report both Δ⟨λ⟩ and Δ|⟨λ⟩ - λ_*|. Table B's ΔF_y for DDPG "
    "(-44.38 %) fits |F_y| (0.028 vs 0.051 N), not its signed -2.8E-02; its F_y, F_z are rotor "
    "totals (about 0 N under uniform inflow), ours are the reference blade's mean |F|."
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


@dataclass(frozen=True)
class _Quantity:
    name: str  # output base name, with its unit
    source: str  # summary column
    scale: float  # output = source * scale
    label: str
    decimals: int


@dataclass(frozen=True)
class _Delta:
    name: str
    base: pl.Expr  # on the per-seed frame of quantities
    label: str


_POWER = _Quantity("power_mw", "mean_power", 1e-6, "⟨P_g⟩ [MW]", 2)
_TABLE_A = (
    _POWER,
    _Quantity("tsr", "mean_tsr", 1.0, "⟨λ⟩ [-]", 2),
    _Quantity("rotor_speed_rad_s", "mean_rotor_speed", 1.0, "⟨ω⟩ [rad/s]", 3),
)
_TABLE_B = (
    _POWER,
    _Quantity("fx_kn", "mean_abs_fx", 1e-3, "⟨|F_x|⟩ [kN]", 1),
    _Quantity("fy_n", "mean_abs_fy", 1.0, "⟨|F_y|⟩ [N]", 0),
    _Quantity("fz_n", "mean_abs_fz", 1.0, "⟨|F_z|⟩ [N]", 0),
)
_EXTRAS = (
    _Quantity("cp_max_bound_mw", "cp_max_bound", 1e-6, "Cp_max bound [MW]", 2),
    _Quantity("capture_fraction", "capture_fraction", 1.0, "captured [-]", 3),
    _Quantity("delta_kinetic_energy_mj", "delta_kinetic_energy", 1e-6, "ΔE_kin [MJ]", 2),
    _Quantity("overspeed_steps", "overspeed_steps", 1.0, "overspeed [steps]", 1),
    _Quantity("overpower_steps", "overpower_steps", 1.0, "overpower [steps]", 1),
    _Quantity("pitch_saturated_steps", "pitch_saturated_steps", 1.0, "pitch sat. [steps]", 1),
    _Quantity("torque_saturated_steps", "torque_saturated_steps", 1.0, "torque sat. [steps]", 1),
    _Quantity("pitch_travel_deg", "pitch_travel_deg", 1.0, "pitch travel [deg]", 1),
    _Quantity("torque_travel_knm", "torque_travel", 1e-3, "torque travel [kN m]", 1),
)
_EXTRAS_OPTIONAL = (
    _Quantity("invalid_action_steps", "invalid_action_steps", 1.0, "invalid actions [steps]", 1),
    _Quantity("flap_del_mnm", "flap_del", 1e-6, "flap DEL [MN m]", 3),
)
_DELTA_LABELS = {
    "d_power_pct": ("ΔP_g [%]", 1),
    "d_tsr_pct": ("Δ⟨λ⟩ [%]", 1),
    "d_tsr_error_pct": ("Δ|⟨λ⟩-λ_*| [%]", 1),
    "d_fx_pct": ("ΔF_x [%]", 1),
    "d_fy_pct": ("ΔF_y [%]", 1),
    "d_fz_pct": ("ΔF_z [%]", 1),
}
_LABELS: dict[str, tuple[str, int]] = {
    q.name: (q.label, q.decimals) for q in (*_TABLE_A, *_TABLE_B, *_EXTRAS, *_EXTRAS_OPTIONAL)
} | _DELTA_LABELS
_STATS = ("mean", "std", "ci_low", "ci_high")


def _build(
    summaries: pl.DataFrame,
    quantities: Sequence[_Quantity],
    deltas: Sequence[_Delta],
    *,
    reference: str,
    confidence: float,
) -> pl.DataFrame:
    needed = ["controller", "train_seed", *(q.source for q in quantities)]
    missing = [c for c in needed if c not in summaries.columns]
    if missing:
        hint = ""
        if "train_seed" in missing:
            hint = " (add pl.lit(None).alias('train_seed') for untrained controllers)"
        raise InputError(f"summaries lack columns {missing}{hint}")
    per_seed = summaries.group_by("controller", "train_seed", maintain_order=True).agg(
        pl.len().alias("n_episodes"),
        *((pl.col(q.source).cast(pl.Float64).mean() * q.scale).alias(q.name) for q in quantities),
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
    long = summarise(per_seed, "controller", names, confidence=confidence)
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
    reference: str = "pi",
    lambda_star: float = LAMBDA_STAR,
    confidence: float = 0.95,
) -> pl.DataFrame:
    """The seed's Table A (test case A): power, tip-speed ratio, rotor speed and deltas vs PI.

    Args:
        summaries: per-episode summaries with ``controller``, ``train_seed``, ``mean_power``
            (W), ``mean_tsr`` (-) and ``mean_rotor_speed`` (rad/s).
        reference: the controller the deltas are taken against (the seed's PI is ``"pi"``).
        lambda_star: target tip-speed ratio for the tracking-error delta.
        confidence: coverage of the intervals.

    Returns:
        One row per controller, the reference first: ``controller``, ``n_train_seeds``,
        ``n_episodes``, then ``{q}_mean``, ``{q}_std``, ``{q}_ci_low``, ``{q}_ci_high`` for
        q in ``power_mw`` (MW), ``tsr``, ``rotor_speed_rad_s``, ``d_power_pct``,
        ``d_tsr_pct`` (% of ⟨λ⟩) and ``d_tsr_error_pct`` (% change of ``|⟨λ⟩ - lambda_star|``,
        from the per-seed mean ⟨λ⟩), null for the reference; and ``delta_convention``.
    """
    deltas = (
        _Delta("d_power_pct", pl.col("power_mw"), "ΔP_g"),
        _Delta("d_tsr_pct", pl.col("tsr"), "Δ⟨λ⟩"),
        _Delta("d_tsr_error_pct", (pl.col("tsr") - lambda_star).abs(), "Δ|⟨λ⟩-λ_*|"),
    )
    return _build(summaries, _TABLE_A, deltas, reference=reference, confidence=confidence)


def table_b(summaries: pl.DataFrame, *, reference: str = "pi", confidence: float = 0.95) -> pl.DataFrame:
    """The seed's Table B (test case B): power and hub-frame forces, with deltas vs PI.

    Args:
        summaries: per-episode summaries with ``controller``, ``train_seed``, ``mean_power``
            (W) and ``mean_abs_fx``, ``mean_abs_fy``, ``mean_abs_fz`` (episode means of the
            reference blade's hub-frame |F|, N).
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
            ``cp_max_bound`` (W), ``capture_fraction`` (-), ``delta_kinetic_energy`` (J),
            ``overspeed_steps``, ``overpower_steps``, ``pitch_saturated_steps``,
            ``torque_saturated_steps``, ``pitch_travel_deg`` (deg), ``torque_travel`` (N m),
            and optionally ``invalid_action_steps`` and ``flap_del`` (the flapwise DEL in N m,
            computed by the caller with `turbo.analysis.rainflow.damage_equivalent_load`).
        confidence: coverage of the intervals.

    Returns:
        One row per controller (order of appearance): ``controller``, ``n_train_seeds``,
        ``n_episodes`` and the four statistics of ``cp_max_bound_mw`` (MW),
        ``capture_fraction``, ``delta_kinetic_energy_mj`` (MJ), the step counts per episode,
        ``pitch_travel_deg``, ``torque_travel_knm`` (kN m) and, when given,
        ``invalid_action_steps`` and ``flap_del_mnm`` (MN m).
    """
    quantities = (*_EXTRAS, *(q for q in _EXTRAS_OPTIONAL if q.source in summaries.columns))
    return _build(summaries, quantities, (), reference="", confidence=confidence)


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
        ``controller``, ``method``, ``seed_quantity``, ``our_quantity``, ``seed``,
        ``ours_mean``, ``ours_std``, ``ours_ci_low``, ``ours_ci_high``, ``ours_minus_seed``
        and ``seed_in_ci`` (null where there is no interval); quantities the seed leaves
        blank (PI's deltas) are left out.
    """
    pairs = [(q, q) for q in ("power_mw", "tsr", "rotor_speed_rad_s", "d_power_pct", "d_tsr_pct")]
    pairs.append(("d_tsr_pct", "d_tsr_error_pct"))
    return _side_by_side(ours, seed_table_a(), pairs, methods)


def side_by_side_b(ours: pl.DataFrame, *, methods: Mapping[str, str] = SEED_METHODS) -> pl.DataFrame:
    """Our Table B (from `table_b`) beside the seed's; columns as in `side_by_side_a`.

    The seed's F_y and F_z are rotor totals (about 0 N); ours are the reference blade's mean
    |F|, so only their deltas are comparable in kind.
    """
    pairs = [(q, q) for q in ("power_mw", "fx_kn", "fy_n", "fz_n", "d_fx_pct", "d_fy_pct", "d_fz_pct")]
    return _side_by_side(ours, seed_table_b(), pairs, methods)


def format_table(df: pl.DataFrame, *, decimals: int | Mapping[str, int] | None = None) -> pl.DataFrame:
    """Display form of a built table: each ``{q}_mean/_std/_ci_low/_ci_high`` quadruple becomes
    one string column ``"mean ± std [ci_low, ci_high]"`` under a labelled header.

    Args:
        df: the output of `table_a`, `table_b` or `extras_table`.
        decimals: digits after the point, for all quantities or per quantity base name
            (``{"power_mw": 3}``); defaults to a per-quantity choice.

    Returns:
        The other columns unchanged, in place, and the formatted quantities.
    """
    exprs: list[pl.Expr | pl.Series] = []
    skip: set[str] = set()
    for col in df.columns:
        if col in skip:
            continue
        base = col.removesuffix("_mean")
        quad = [f"{base}_{s}" for s in _STATS]
        if col.endswith("_mean") and all(c in df.columns for c in quad):
            skip.update(quad)
            label, default = _LABELS.get(base, (base, 3))
            if isinstance(decimals, int):
                d = decimals
            elif decimals is not None:
                d = decimals.get(base, default)
            else:
                d = default
            texts = [
                mean_pm(m, s, (lo, hi), decimals=d)
                for m, s, lo, hi in zip(*(df[c].to_list() for c in quad))
            ]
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
