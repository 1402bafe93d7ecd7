"""Tables, figures and ``REPORT.md`` from the results of `run_experiment`.

Everything here is recomputed from the files in the output folder, so ``turbo report``
rebuilds the report of a finished (or partly finished) run without training again. Every
sentence of the report's discussion is computed from the results (`discussion`): whether a
controller exceeds the Cp_max bound, stalls or trips, stays within the NREL baseline's speed
envelope, how it sheds load, how long the episodes are and how turbulent the winds. A gain over
the PI is stated only for a controller within the baseline's envelope (max ω and time above
1.1 x rated no worse than the baseline's on the same winds); any other gain is flagged (†).

The plant's constants (λ*, Cp_max, rated and trip speed, rated power, η, dt) come from the
case's `EnvSpec` in `write_report`, or are given as `CaseConstants`, so that the text can be
checked on synthetic results.

>>> import polars as pl
>>> from turbo.experiments.report import CaseConstants, discussion
>>> k = CaseConstants(tsr_opt=7.7, cp_max=0.48, dt_s=0.025, episode_steps=4000, rated_rotor_speed_rad_s=1.267,
...                   trip_rotor_speed_rad_s=1.52, rated_power_w=5e6, generator_efficiency=0.944, aero="surface")
>>> s = pl.DataFrame({"controller": ["pi"], "train_seed": pl.Series([None], dtype=pl.Int64), "eval_seed": [1000],
...     "steps": [2000], "mean_power_w": [4.0e6], "cp_max_bound_w": [4.2e6], "mean_wind_m_s": [10.4], "wind_ti": [0.15]})
>>> print(discussion("A", {"summaries": s}, k)[0])
- **Episodes and winds.** Each evaluation episode runs 50 s (2000 steps of 0.025 s). The 1 held-out winds average 10.40 m/s (10.40–10.40 m/s over winds), with turbulence intensity 15.0 % (15.0–15.0 %).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import polars as pl

from turbo.analysis import tables
from turbo.analysis.stats import FEW_SEEDS_NOTE, MIN_SEEDS_FOR_CI, seed_spread, spread_text
from turbo.atomic_io import write_atomic, write_text_atomic
from turbo.experiments.config import BOSettings, ExperimentConfig, load_config

__all__ = [
    "CaseConstants",
    "case_constants",
    "discussion",
    "episode_mean_nodes",
    "load_results",
    "write_report",
]

LABELS = {
    "none": "no control",
    "baseline": "NREL baseline",
    "pi": "PI",
    "rosco": "ROSCO",
    "bo": "BO",
    "ddpg": "DDPG",
}
ORDER = ("none", "baseline", "pi", "rosco", "bo", "ddpg")
AGENTS = ("bo", "ddpg")

#: An episode stalls when its minimum rotor speed is below this fraction of the turbine's rated
#: speed: on the NREL 5-MW half rated (0.63 rad/s) lies under the generator's cut-in speed (670
#: rpm, 0.72 rad/s at the rotor), which a controller on its region-2 schedule does not leave,
#: whereas 0.7 x rated is reached in an ordinary lull of a turbulent wind.
STALL_FRACTION = 0.5
#: Load shedding: a pitch this much above the PI's (deg) is "pitching", a rotor speed this fraction
#: below the PI's is "slowing".
PITCH_SHED_DEG = 0.5
SPEED_SHED_FRACTION = 0.02
#: The seed's own case-B points (its Table B): power W, thrust N.
SEED_B_POINTS = (
    ("seed's BO (2.8 MW, 81.8 kN)", 81.82e3, 2.8e6),
    ("seed's PI (4.05 MW, 295.2 kN)", 295.162e3, 4.05e6),
)
NOT_COMPUTED = "not computed (surface aerodynamics)"


@dataclass(frozen=True)
class CaseConstants:
    """The plant's constants that the report's text and figures use (from the case's `EnvSpec`).

    Attributes:
        tsr_opt: λ*, the rotor's own optimum tip-speed ratio.
        cp_max: the rotor's Cp at λ*.
        dt_s: control step, s.
        episode_steps: steps of a full episode.
        rated_rotor_speed_rad_s: rated rotor speed, rad/s.
        trip_rotor_speed_rad_s: the supervisory over-speed trip, rad/s.
        rated_power_w: rated electrical power, W.
        generator_efficiency: η (electrical power = η x mechanical power).
        aero: ``"surface"`` (Cp/Ct tables: no blade loads) or ``"bem"``.
        pi_torque_gain: the seed's PI's region-2 torque gain from λ* and Cp_max, N m/(rad/s)² on the
            generator side (None: not stated).
        turbine: the turbine's name (``"NREL 5-MW"``: the built-in one).
        seed_turbine: whether the turbine is the seed's NREL 5-MW, so that the seed's own numbers
            are compared with this run's.
        wind_mean_m_s: the episodes' mean wind (the operating point), m/s; None: not stated.
        region25_wind_m_s: the wind of the turbine's region 2.5, m/s; None: not stated.
        size_ratios: rated rotor speed and rated generator torque over the NREL 5-MW's.
        residual_scales: DDPG's residual action at ±1, (pitch deg, generator torque N m); None:
            not stated.
        reference_loads: case B's normalisation (the PI's means: ``power`` W, ``fx`` N, ...).
        rosco_installed: whether ROSCO ran beside the PI (None: not stated).
        rosco_overrides: the DISCON.IN modes ROSCO ran with switched off (its flaps, its IPC).
    """

    tsr_opt: float
    cp_max: float
    dt_s: float
    episode_steps: int
    rated_rotor_speed_rad_s: float
    trip_rotor_speed_rad_s: float
    rated_power_w: float
    generator_efficiency: float
    aero: str
    pi_torque_gain: float | None = None
    turbine: str = "NREL 5-MW"
    seed_turbine: bool = True
    wind_mean_m_s: float | None = None
    region25_wind_m_s: float | None = None
    size_ratios: tuple[float, float] = (1.0, 1.0)
    residual_scales: tuple[float, float] | None = None
    reference_loads: Mapping[str, float] | None = None
    rosco_installed: bool | None = None
    rosco_overrides: Mapping[str, int] | None = None


def _turbine_name(turbine: str | None) -> str:
    if turbine is None:
        return "NREL 5-MW"
    from turbo.turbines import SHIPPED as DECKS

    return turbine if turbine in DECKS else pathlib.Path(turbine).stem


def case_constants(
    cfg: ExperimentConfig,
    *,
    rosco_installed: bool | None = None,
    rosco_overrides: Mapping[str, int] | None = None,
) -> CaseConstants:
    """`CaseConstants` of a config, read from its `EnvSpec` (needs the native module)."""
    from turbo.agents.ddpg_config import ACTION_KEYS
    from turbo.experiments.config import env_kwargs, env_spec
    from turbo.experiments.evaluate import make_spec

    spec = make_spec(cfg.env)
    tsr_opt, cp_max = spec.optimum
    actions = {k: v for k, v in cfg.ddpg.items() if k in ACTION_KEYS}
    ddpg_spec = env_spec(env_kwargs(cfg.env, **actions)) if actions else None
    name = _turbine_name(cfg.turbine)
    return CaseConstants(
        tsr_opt=float(tsr_opt),
        cp_max=float(cp_max),
        dt_s=float(spec.dt_s),
        episode_steps=int(spec.episode_steps),
        rated_rotor_speed_rad_s=float(spec.rated_rotor_speed_rad_s),
        trip_rotor_speed_rad_s=float(spec.trip_rotor_speed_rad_s),
        rated_power_w=float(spec.rated_power_w),
        generator_efficiency=float(spec.generator_efficiency),
        aero=str(spec.aero),
        pi_torque_gain=float(spec.region2_k),
        turbine=name,
        seed_turbine=name in ("NREL 5-MW", "NREL-5MW"),
        wind_mean_m_s=float(dict(spec.linear_scales())["state_offset"][0]),
        region25_wind_m_s=float(spec.region25_wind_m_s),
        size_ratios=spec.size_ratios,
        residual_scales=None if ddpg_spec is None else ddpg_spec.residual_scales,
        reference_loads=spec.reference_loads,
        rosco_installed=rosco_installed,
        rosco_overrides=rosco_overrides,
    )


def load_results(out: pathlib.Path) -> tuple[list[ExperimentConfig], dict[str, dict[str, pl.DataFrame]]]:
    """The configs and result frames of every experiment folder under ``out``.

    Frames are read whole, so columns added by newer runs come along; keys of ``config.json``
    that an older run did not write keep the shipped config's values.
    """
    cfgs: list[ExperimentConfig] = []
    results: dict[str, dict[str, pl.DataFrame]] = {}
    for cfg_path in sorted(out.glob("*/config.json")):
        meta = json.loads(cfg_path.read_text())
        source = meta.get("source") or meta["name"]
        base = load_config(source if pathlib.Path(source).is_file() else meta["name"])
        changes: dict[str, Any] = {}
        for key in ("env", "ddpg"):
            if key in meta:
                changes[key] = meta[key]
        for key in ("train_seeds", "eval_seeds", "sweep_load_weight"):
            if key in meta:
                changes[key] = tuple(meta[key])
        if "bo" in meta:
            known = {f.name for f in dataclasses.fields(BOSettings)}
            changes["bo"] = BOSettings(**{k: v for k, v in meta["bo"].items() if k in known})
        cfg = dataclasses.replace(base, **changes)
        root = cfg_path.parent
        frames = {"summaries": pl.read_parquet(root / "summaries.parquet")}
        for name in ("learning", "pareto"):
            if (root / f"{name}.parquet").exists():
                frames[name] = pl.read_parquet(root / f"{name}.parquet")
        cfgs.append(cfg)
        results[cfg.name] = frames
    if not cfgs:
        raise FileNotFoundError(
            f"no experiment results under {out} (run `turbo reproduce --out {out}` first)"
        )
    return cfgs, results


# ----------------------------------------------------------------------------------------------
# small helpers


def _of(df: pl.DataFrame, controller: str) -> pl.DataFrame:
    return df.filter(pl.col("controller") == controller)


def _mean(df: pl.DataFrame, col: str) -> float:
    """Mean of a column over the finite values; NaN when there are none (or no column)."""
    if col not in df.columns or df.height == 0:
        return math.nan
    x = df[col].cast(pl.Float64).drop_nulls().to_numpy()
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


def _present(df: pl.DataFrame) -> list[str]:
    have = df["controller"].unique(maintain_order=True).to_list()
    return [c for c in ORDER if c in have] + [c for c in have if c not in ORDER]


def _name(controller: str) -> str:
    return LABELS.get(controller, controller)


def _join(items: Sequence[str]) -> str:
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def _pct(x: float) -> str:
    return f"{x:+.1f} %"


def _duration(k: CaseConstants, steps: float) -> str:
    return f"{steps * k.dt_s:.3g} s"


# ----------------------------------------------------------------------------------------------
# the discussion: every sentence computed from the results


def _episodes_and_winds(s: pl.DataFrame, k: CaseConstants) -> str:
    full = int(s["steps"].max())  # type: ignore[arg-type]
    short = s.filter(pl.col("steps") < full)
    text = (
        f"- **Episodes and winds.** Each evaluation episode runs {_duration(k, full)} ({full} steps of "
        f"{k.dt_s:g} s)."
    )
    if short.height:
        text += (
            f" {short.height} of {s.height} episodes ended early, the shortest after "
            f"{_duration(k, int(short['steps'].min()))}."  # type: ignore[arg-type]
        )
    if {"mean_wind_m_s", "wind_ti"} <= set(s.columns):
        w = tables.wind_table(s)
        u, ti = w["mean_wind_m_s"].to_numpy(), w["wind_ti"].to_numpy() * 100
        text += (
            f" The {w.height} held-out winds average {u.mean():.2f} m/s ({u.min():.2f}–{u.max():.2f} m/s "
            "over "
            f"winds), with turbulence intensity {ti.mean():.1f} % ({ti.min():.1f}–{ti.max():.1f} %)."
        )
    return text


def _training_winds(learning: pl.DataFrame) -> str | None:
    if "wind_seed" not in learning.columns or learning.height == 0:
        return None
    winds = {
        a: set(learning.filter(pl.col("agent") == a)["wind_seed"].drop_nulls().to_list())
        for a in learning["agent"].unique(maintain_order=True).to_list()
    }
    if len(winds) < 2:
        return None
    sets = list(winds.values())
    per = {
        a: int(learning.filter(pl.col("agent") == a).group_by("train_seed").len()["len"].to_numpy().max())
        for a in winds
    }
    agents = _join([_name(a) for a in winds])
    counts = ", ".join(f"{_name(a)} {per[a]}" for a in winds)
    if all(x == sets[0] for x in sets):
        return (
            f"- **Training winds.** {agents} trained on the same {len(sets[0])} winds (seeds "
            f"{min(sets[0])}–{max(sets[0])}); episodes per training seed: {counts}."
        )
    shared = set.intersection(*sets)
    if any(shared == x for x in sets):
        return (
            f"- **Training winds.** {agents} trained on one stream of winds but with different budgets "
            f"({counts} episodes per seed): the shorter runs saw the first {len(shared)} of those winds."
        )
    return (
        f"- **Training winds.** {agents} trained on different winds ({counts} episodes per seed; "
        f"{len(shared)} winds in common)."
    )


def _bound(s: pl.DataFrame, k: CaseConstants) -> str:
    parts: list[str] = []
    above: list[str] = []
    bound_all = _mean(s, "cp_max_bound_w") / 1e6
    for c in _present(s):
        rows = _of(s, c)
        p, b = _mean(rows, "mean_power_w") / 1e6, _mean(rows, "cp_max_bound_w") / 1e6
        if math.isnan(p) or math.isnan(b):
            continue
        parts.append(f"{_name(c)} {p:.2f} MW ({p / b * 100:.1f} %)")
        if p > b:
            ke = _mean(rows, "delta_kinetic_energy_j") / 1e6
            above.append(
                f"{_name(c)} exceeds it by {p - b:.2f} MW (its mean ΔE_kin over an episode is {ke:+.1f} MJ)"
            )
    text = (
        f"- **The Cp_max bound.** On these winds η·½ρA·Cp_max·u³ averages {bound_all:.2f} MW (Cp_max = "
        f"{k.cp_max:.3f}, η = {k.generator_efficiency:.3f}); the controllers average {_join(parts)} of it."
    )
    if above:
        text += (
            " " + "; ".join(above) + ": power above the bound is borrowed from the rotor's kinetic energy."
        )
    else:
        text += " No controller exceeds the bound."
    return text


def _max(df: pl.DataFrame, col: str) -> float:
    return float(np.max(df[col].to_numpy()))


def _distinct_decimals(reference: float, values: Sequence[float], least: int = 3, most: int = 6) -> int:
    """The fewest decimals (``least`` to ``most``) at which every value above ``reference``
    prints above it."""
    for d in range(least, most + 1):
        if all(f"{v:.{d}f}" != f"{reference:.{d}f}" for v in values if v > reference):
            return d
    return most


def _envelope(speeds: pl.DataFrame, k: CaseConstants) -> str:
    base = _of(speeds, "baseline")
    if base.height == 0:
        return (
            "- **Speed envelope.** This run has no NREL baseline, so no gain over the PI is checked like for "
            f"like; the highest ω of any controller is {_max(speeds, 'max_rotor_speed_rad_s'):.3f} rad/s."
        )
    b = base.row(0, named=True)
    inside = [
        _name(r["controller"])
        for r in speeds.iter_rows(named=True)
        if r["within_envelope"] and r["controller"] != "baseline"
    ]
    out_rows = [r for r in speeds.iter_rows(named=True) if r["within_envelope"] is False]
    # Enough decimals that a peak just above the baseline's does not print as equal to it.
    d = _distinct_decimals(b["max_rotor_speed_rad_s"], [r["max_rotor_speed_rad_s"] for r in out_rows])
    outside = [
        f"{_name(r['controller'])} ({r['time_above_1p1_rated_s']:.1f} s per episode above 1.1 × rated, "
        f"{r['trips']} trips in {r['n_episodes']} episodes, max ω {r['max_rotor_speed_rad_s']:.{d}f} rad/s)"
        for r in out_rows
    ]
    text = (
        f"- **Speed envelope.** The NREL baseline spends {b['time_above_1p1_rated_s']:.1f} s per episode "
        f"above 1.1 × rated ({1.1 * k.rated_rotor_speed_rad_s:.3f} rad/s), trips in {b['trips']} of "
        f"{b['n_episodes']} episodes and peaks at ω = {b['max_rotor_speed_rad_s']:.{d}f} rad/s "
        f"({b['max_over_rated']:.2f} × rated). A controller is within its envelope when it trips no "
        f"more often and spends at most {tables.ENVELOPE_SLACK_S:g} s longer per episode above 1.1 × "
        "rated; the peak, one sample, does not decide. "
    )
    text += f"Within that envelope: {_join(inside)}." if inside else "No other controller stays within it."
    if outside:
        text += f" Outside it (†): {_join(outside)}."
    return text


def _gains(s: pl.DataFrame, speeds: pl.DataFrame, case: str) -> str:
    pi = _of(s, "pi")
    if pi.height == 0:
        return "- **Gains over the PI.** This run has no PI, so no gain over it is stated."
    within = {r["controller"]: r["within_envelope"] for r in speeds.iter_rows(named=True)}
    p_pi, r_pi = _mean(pi, "mean_power_w"), _mean(pi, "total_reward")
    stated: list[str] = []
    flagged: list[str] = []
    losses: list[str] = []
    for c in _present(s):
        if c == "pi":
            continue
        rows = _of(s, c)
        dp = (_mean(rows, "mean_power_w") - p_pi) / p_pi * 100
        dr = _mean(rows, "total_reward") - r_pi
        what = f"{_name(c)} (ΔP_g {_pct(dp)}, Δreturn {dr:+.3g})"
        gain = dr > 0 if case == "B" else dp > 0
        if not gain:
            losses.append(what)
        elif within.get(c) is True:
            stated.append(what)
        else:
            reason = (
                "no baseline to check it against"
                if within.get(c) is None
                else "exceeds the baseline's speed envelope"
            )
            flagged.append(f"{what} † {reason}")
    objective = "return" if case == "B" else "power"
    text = f"- **Gains over the PI** (in {objective}, the case's objective; PI {p_pi / 1e6:.2f} MW, return {r_pi:.3g})."
    text += (
        f" Like for like: {_join(stated)}." if stated else " No controller gains over the PI like for like."
    )
    if flagged:
        text += f" Not like for like: {_join(flagged)}."
    if losses:
        text += f" No gain: {_join(losses)}."
    return text


def _stalls_and_trips(s: pl.DataFrame, k: CaseConstants) -> str:
    stall = STALL_FRACTION * k.rated_rotor_speed_rad_s
    parts: list[str] = []
    for label, mask in (("stalled", pl.col("min_rotor_speed_rad_s") < stall), ("tripped", pl.col("tripped"))):
        hits = s.filter(mask)
        if hits.height == 0:
            continue
        items = []
        for c in _present(hits):
            mine, all_c = _of(hits, c), _of(s, c)
            seeds = sorted({int(t) for t in mine["train_seed"].drop_nulls().to_list()})
            where = (
                f", training seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, seeds))}"
                if seeds
                else ""
            )
            items.append(f"{_name(c)} in {mine.height} of {all_c.height} episodes{where}")
        parts.append(f"{label}: {_join(items)}")
    low = s.sort("min_rotor_speed_rad_s").row(0, named=True)
    high = s.sort("max_rotor_speed_rad_s", descending=True).row(0, named=True)
    text = (
        f"- **Stalls and trips.** A stall is ω below {STALL_FRACTION:g} × rated = {stall:.3f} rad/s; the "
        "trip is at "
        f"{k.trip_rotor_speed_rad_s:.3f} rad/s. "
    )
    text += (
        ("; ".join(p[0].upper() + p[1:] for p in parts) + ".") if parts else "No episode stalled or tripped."
    )
    text += (
        f" The lowest ω of any episode is {low['min_rotor_speed_rad_s']:.3f} rad/s ({_name(low['controller'])}), "
        "the "
        f"highest {high['max_rotor_speed_rad_s']:.3f} rad/s ({_name(high['controller'])})."
    )
    return text


def _seeds(s: pl.DataFrame) -> list[str]:
    st = tables.seed_stats_table(s)
    lines: list[str] = []
    for c in st["controller"].unique(maintain_order=True).to_list():
        rows = {r["quantity"]: r for r in st.filter(pl.col("controller") == c).iter_rows(named=True)}
        ret, power = rows.get("return"), rows.get("power_mw")
        if ret is None or not ret["per_seed"]:
            continue
        n = ret["n_seeds"]
        text = f"- **{_name(c)} over {n} training seed{'s' if n != 1 else ''}.** Held-out return: "
        text += spread_text(seed_spread(ret["per_seed"]), decimals=1)
        if power is not None and power["per_seed"]:
            text += "; power [MW]: " + spread_text(seed_spread(power["per_seed"]), decimals=2)
        if ret["k_better"] is not None and math.isfinite(ret["reference_mean"]):
            text += f". {ret['k_better']} of {n} seeds beat the PI's held-out mean return ({ret['reference_mean']:.1f})."
        else:
            text += "."
        lines.append(text)
    return lines


def _spread(s: pl.DataFrame) -> str | None:
    sp = tables.spread_table(s)
    if sp.height == 0:
        return None
    parts = []
    for c in sp["controller"].unique(maintain_order=True).to_list():
        rows = {r["quantity"]: r for r in sp.filter(pl.col("controller") == c).iter_rows(named=True)}
        r, p = rows["return"], rows["power_mw"]
        if r["n_winds"] < 2:
            parts.append(f"{_name(c)} ran on one wind only (no spread)")
            continue
        parts.append(
            f"{_name(c)}'s return varies by {r['std']:.3g} (std; {r['min']:.4g} to {r['max']:.4g}) and its "
            "power by "
            f"{p['std']:.3f} MW ({p['min']:.2f}–{p['max']:.2f} MW)"
        )
    n = int(sp["n_winds"].max())  # type: ignore[arg-type]
    return (
        f"- **Wind-to-wind spread** over the {n} held-out winds: {_join(parts)}. A difference between "
        "controllers smaller than this spread is not resolved by these winds."
    )


def _tracking(s: pl.DataFrame, k: CaseConstants) -> str:
    parts = [
        f"{_name(c)} {_mean(_of(s, c), 'mean_tsr'):.2f}"
        for c in _present(s)
        if math.isfinite(_mean(_of(s, c), "mean_tsr"))
    ]
    pi = _mean(_of(s, "pi"), "mean_tsr")
    text = f"- **Tip-speed ratio.** Mean λ against the rotor's λ* = {k.tsr_opt:.2f}: {_join(parts)}."
    if math.isfinite(pi):
        side = "below" if pi < k.tsr_opt else "above"
        text += f" The PI runs {abs(pi - k.tsr_opt):.2f} {side} λ*."
    return text


def _kinetic(s: pl.DataFrame, k: CaseConstants) -> str:
    full = float(s["steps"].max()) * k.dt_s  # type: ignore[arg-type]
    ke = [(c, _mean(_of(s, c), "delta_kinetic_energy_j")) for c in _present(s)]
    ke = [(c, v) for c, v in ke if math.isfinite(v)]
    c, worst = max(ke, key=lambda cv: abs(cv[1]))
    return (
        "- **Rotor energy.** The largest mean change of rotor kinetic energy over an episode is "
        f"{worst / 1e6:+.2f} MJ "
        f"({_name(c)}), i.e. {worst / full / 1e3:+.0f} kW over {full:.3g} s beside its mean power of "
        f"{_mean(_of(s, c), 'mean_power_w') / 1e6:.2f} MW."
    )


def _shedding(s: pl.DataFrame) -> list[str]:
    pi = _of(s, "pi")
    if pi.height == 0:
        return []
    b0, w0, p0, f0 = (
        _mean(pi, c) for c in ("mean_pitch_deg", "mean_rotor_speed_rad_s", "mean_power_w", "mean_abs_fx_n")
    )
    lines = []
    for c in [c for c in _present(s) if c in AGENTS]:
        rows = _of(s, c)
        b, w, p, f = (
            _mean(rows, col)
            for col in ("mean_pitch_deg", "mean_rotor_speed_rad_s", "mean_power_w", "mean_abs_fx_n")
        )
        pitching = b - b0 > PITCH_SHED_DEG
        slowing = (w - w0) / w0 < -SPEED_SHED_FRACTION
        how = {
            (True, True): "by pitching and slowing the rotor",
            (True, False): "by pitching",
            (False, True): "by slowing the rotor",
            (False, False): "with neither more pitch nor a slower rotor",
        }
        df = (f - f0) / f0 * 100 if math.isfinite(f) and math.isfinite(f0) else math.nan
        if not math.isfinite(df):
            what = "Its thrust is not computed"
        elif df < 0:
            what = f"It sheds thrust (|F_x| {_pct(df)}) {how[(pitching, slowing)]}"
        else:
            what = f"It does not shed thrust (|F_x| {_pct(df)})"
        lines.append(
            f"- **How {_name(c)} sheds load.** {what}: mean pitch {b:.1f}° against the PI's {b0:.1f}°, ω "
            f"{w:.3f} "
            f"against {w0:.3f} rad/s ({_pct((w - w0) / w0 * 100)}), power {p / 1e6:.2f} against "
            f"{p0 / 1e6:.2f} MW "
            f"({_pct((p - p0) / p0 * 100)})."
        )
    return lines


def _in_plane(s: pl.DataFrame) -> str | None:
    pi = _of(s, "pi")
    fx, fy, fz = (_mean(pi, c) for c in ("mean_abs_fx_n", "mean_abs_fy_n", "mean_abs_fz_n"))
    if not math.isfinite(fx):
        return None
    if not (math.isfinite(fy) and math.isfinite(fz)):
        return "- **In-plane rotor forces.** |F_y| and |F_z| are not computed in this run."
    return (
        f"- **In-plane rotor forces.** Under the PI the rotor-total |F_y| and |F_z| average {fy:.3g} N and "
        f"{fz:.3g} N, "
        f"{fy / fx * 100:.2g} % and {fz / fx * 100:.2g} % of |F_x| = {fx / 1e3:.1f} kN"
        + (
            ": small beside the thrust, as the axisymmetric inflow makes them."
            if max(fy, fz) < 0.01 * fx
            else ": not small beside the thrust."
        )
    )


def _pareto(pareto: pl.DataFrame, *, seed_turbine: bool = True) -> str | None:
    from turbo.plots import nondominated

    need = {"weight_loads", "train_seed", "mean_power_w", "mean_abs_fx_n"}
    if not need <= set(pareto.columns) or pareto.height == 0:
        return None
    per_seed = pareto.group_by("weight_loads", "train_seed").agg(
        pl.col("mean_power_w").mean(), pl.col("mean_abs_fx_n").mean()
    )
    m = (
        per_seed.group_by("weight_loads")
        .agg(pl.col("mean_power_w").mean(), pl.col("mean_abs_fx_n").mean(), pl.len().alias("n"))
        .sort("weight_loads")
    )
    p, f = m["mean_power_w"].to_numpy() / 1e6, m["mean_abs_fx_n"].to_numpy() / 1e3
    front = nondominated(p, f)
    on = np.flatnonzero(front)
    interior = [i for i in on if p[i] < p[on].max() and f[i] > f[on].min()]
    n = m["n"].to_numpy()
    seeds = f"{n.min()}–{n.max()}" if n.min() != n.max() else f"{n[0]}"
    text = (
        f"- **Pareto front.** Over {m.height} load weights "
        f"({', '.join(f'{w:g}' for w in m['weight_loads'])}; {seeds} "
        f"training seeds each) BO's mean power runs from {p.max():.2f} to {p.min():.2f} MW and its thrust "
        "from "
        f"{f.max():.1f} to {f.min():.1f} kN; {front.sum()} of the {m.height} means are non-dominated, "
        f"{len(interior)} of them interior (neither the most power nor the least thrust)."
    )
    if not seed_turbine:
        return text
    label, x_seed, y_seed = SEED_B_POINTS[0]
    order = np.argsort(f[on])
    fo, po = f[on][order], p[on][order]
    if fo.size >= 2 and fo[0] <= x_seed / 1e3 <= fo[-1]:
        ours = float(np.interp(x_seed / 1e3, fo, po))
        side = "above" if y_seed / 1e6 > ours else "below"
        text += f" At the seed's BO thrust (81.8 kN) our front gives {ours:.2f} MW: the seed's 2.8 MW lies {side} it."
    else:
        text += f" The seed's BO thrust (81.8 kN) lies outside our front's range ({f.min():.1f}–{f.max():.1f} kN)."
    return text


def _seed_claims(case: str, s: pl.DataFrame, speeds: pl.DataFrame) -> str | None:
    pi = _of(s, "pi")
    if pi.height == 0:
        return None
    within = {r["controller"]: r["within_envelope"] for r in speeds.iter_rows(named=True)}
    seed = tables.seed_table_a() if case == "A" else tables.seed_table_b()
    by = {r["method"]: r for r in seed.iter_rows(named=True)}
    p_pi = _mean(pi, "mean_power_w")
    parts = []
    for c, method in (("bo", "BO"), ("ddpg", "DDPG")):
        rows = _of(s, c)
        if rows.height == 0:
            continue
        dp = (_mean(rows, "mean_power_w") - p_pi) / p_pi * 100
        sp = (by[method]["power_mw"] - by["PI"]["power_mw"]) / by["PI"]["power_mw"] * 100
        if case == "A":
            if dp > 0 and within.get(c):
                verdict = "holds like for like" + (
                    "" if dp >= sp else f" in sign, at {dp / sp:.0%} of the seed's size"
                )
            elif dp > 0:
                verdict = (
                    "holds only outside the baseline's speed envelope (†)"
                    if within.get(c) is False
                    else "holds in sign, unchecked against a baseline"
                )
            else:
                verdict = "does not hold"
            parts.append(
                f"the seed's {method} gains {_pct(sp)} power over its PI; ours {_pct(dp)}: the claim {verdict}"
            )
        else:
            f_pi, f = _mean(pi, "mean_abs_fx_n"), _mean(rows, "mean_abs_fx_n")
            df = (f - f_pi) / f_pi * 100
            sf = (by[method]["fx_kn"] - by["PI"]["fx_kn"]) / by["PI"]["fx_kn"] * 100
            holds = dp < 0 and df < 0
            parts.append(
                f"the seed's {method} cuts thrust by {_pct(sf)} at {_pct(sp)} power; ours {_pct(df)} at "
                f"{_pct(dp)}: "
                + ("less load at a cost in power, as in the seed" if holds else "not the seed's trade-off")
            )
    if not parts:
        return None
    joined = "; ".join(parts)
    text = "- **The seed's claims.** " + joined[0].upper() + joined[1:] + "."
    if case == "A":
        bound = _mean(s, "cp_max_bound_w") / 1e6
        sides = [
            f"{m} {by[m]['power_mw']:.2f} MW ({'above' if by[m]['power_mw'] > bound else 'below'})"
            for m in ("PI", "BO", "DDPG")
        ]
        text += f" Against our Cp_max bound of {bound:.2f} MW on these winds the seed's powers are {_join(sides)}."
    return text


def discussion(case: str, frames: Mapping[str, pl.DataFrame], k: CaseConstants) -> list[str]:
    """The report's discussion of one case, as Markdown bullets computed from its results.

    Args:
        case: ``"A"`` or ``"B"``.
        frames: ``"summaries"`` (one row per evaluation episode), optionally ``"learning"`` and
            ``"pareto"`` (see `write_report`).
        k: the plant's constants.

    Returns:
        One ``"- **Topic.** ..."`` line per finding; each states numbers of this run.
    """
    s = frames["summaries"]
    lines = [_episodes_and_winds(s, k)]
    learning = frames.get("learning")
    if learning is not None:
        t = _training_winds(learning)
        if t:
            lines.append(t)
    if {"mean_power_w", "cp_max_bound_w"} <= set(s.columns):
        lines.append(_bound(s, k))
    speed_cols = {
        "time_above_rated_s",
        "time_above_1p1_rated_s",
        "max_rotor_speed_rad_s",
        "min_rotor_speed_rad_s",
        "tripped",
    }
    if speed_cols <= set(s.columns):
        speeds = tables.speed_table(
            s, rated_rotor_speed_rad_s=k.rated_rotor_speed_rad_s, stall_fraction=STALL_FRACTION
        )
        lines.append(_envelope(speeds, k))
        if "total_reward" in s.columns:
            lines.append(_gains(s, speeds, case))
        lines.append(_stalls_and_trips(s, k))
        claims = _seed_claims(case, s, speeds) if "total_reward" in s.columns and k.seed_turbine else None
    else:
        claims = None
    if {"train_seed", "total_reward", "mean_power_w"} <= set(s.columns):
        lines += _seeds(s)
        spread = _spread(s)
        if spread:
            lines.append(spread)
    if case == "A" and "mean_tsr" in s.columns:
        lines.append(_tracking(s, k))
    if "delta_kinetic_energy_j" in s.columns and "steps" in s.columns:
        lines.append(_kinetic(s, k))
    if case == "B" and {"mean_pitch_deg", "mean_rotor_speed_rad_s", "mean_power_w", "mean_abs_fx_n"} <= set(
        s.columns
    ):
        lines += _shedding(s)
        in_plane = _in_plane(s)
        if in_plane:
            lines.append(in_plane)
    pareto = frames.get("pareto")
    if pareto is not None:
        pt = _pareto(pareto, seed_turbine=k.seed_turbine)
        if pt:
            lines.append(pt)
    if claims:
        lines.append(claims)
    return lines


# ----------------------------------------------------------------------------------------------
# set-up: the conventions, from the plant and the config


def _setup(cfg: ExperimentConfig, k: CaseConstants) -> list[str]:
    observe = cfg.ddpg.get("observe")
    dd = f" DDPG observes [u_filtered, ω{''.join(', ' + str(o) for o in observe)}]." if observe else ""
    lines = [_turbine_line(k)]
    lines.append(
        f"- Power is **electrical** (η = {k.generator_efficiency:.3f} included) throughout: the tables, "
        "the Cp_max bound and the rewards."
    )
    if k.seed_turbine:
        seed_note = (
            "the seed's 7.55" if abs(k.tsr_opt - tables.SEED_LAMBDA_STAR) >= 0.005 else "the seed's value"
        )
        lines.append(
            f"- λ* = {k.tsr_opt:.2f} and Cp_max = {k.cp_max:.3f} are the rotor's own optimum (from the plant), "
            f"against {seed_note} and {tables.SEED_CP_MAX:.3f}; the same λ* is in the reward r1 and the tables"
            + (
                f", and in the seed's PI's region-2 torque law, K = ρπR⁵Cp_max/(2λ*³N³) = {k.pi_torque_gain:.3f} "
                "N m/(rad/s)² (generator side; DISCON's 2.332 is tuned for λ = 7.55, Cp = 0.482, and stays the "
                "NREL baseline's)."
                if k.pi_torque_gain is not None
                else "."
            )
        )
    else:
        lines.append(
            f"- λ* = {k.tsr_opt:.2f} and Cp_max = {k.cp_max:.3f} are the {k.turbine} rotor's own optimum "
            "(from the plant's BEM surface of its deck); the same λ* is in the reward r1, the tables"
            + (
                f" and the seed's PI's region-2 torque law, K = ρπR⁵Cp_max/(2λ*³N³) = {k.pi_torque_gain:.4g} "
                "N m/(rad/s)² (generator side). The NREL baseline is tuned from the same surface."
                if k.pi_torque_gain is not None
                else "."
            )
        )
    lines.append(
        f"- Rated rotor speed {k.rated_rotor_speed_rad_s:.3f} rad/s, over-speed trip at "
        f"{k.trip_rotor_speed_rad_s:.3f} rad/s, rated power {k.rated_power_w / 1e6:.2f} MW; aerodynamics: "
        f"{k.aero}"
        + (
            " (Cp/Ct tables: blade loads, F_y, F_z, M_y, M_z are not computed)."
            if k.aero == "surface"
            else " (BEM)."
        )
        + dd
    )
    sized = _sized_line(k)
    if sized:
        lines.append(sized)
    lines.append(
        "- Deltas are ours, (X − PI)/PI: a positive ΔP_g is a power gain."
        + (f" {tables.SEED_DELTA_NOTE}" if k.seed_turbine else "")
    )
    if k.rosco_overrides:
        from turbo.controllers_rosco import PLANT_LIMITS

        off = "; ".join(
            f"`{key} = {v}` ({PLANT_LIMITS.get(key, 'set by the run')})"
            for key, v in k.rosco_overrides.items()
        )
        lines.append(f"- ROSCO runs its deck's DISCON.IN with {off}.")
    if k.rosco_installed is False:
        from turbo.experiments.reproduce import rosco_installed

        lines.append(
            "- ROSCO is not in this run"
            + (
                ": it was left out, so its row beside the PI is skipped."
                if rosco_installed()
                else ": the `rosco` extra is not installed (`pip install 'turbo-wind[rosco]'`), so its "
                "row beside the PI is skipped."
            )
        )
    return lines


def _turbine_line(k: CaseConstants) -> str:
    """The turbine and the operating point."""
    text = f"- Turbine: **{k.turbine}**"
    if k.wind_mean_m_s is not None:
        text += f"; mean wind {_speed(k.wind_mean_m_s)} m/s"
        if k.region25_wind_m_s is not None:
            at = abs(k.wind_mean_m_s - k.region25_wind_m_s) < 1e-9
            text += (
                " (the wind of its region 2.5, where the rotor at λ* reaches rated speed or rated power, "
                "whichever comes first)"
                if at
                else f" (its region 2.5, where the rotor at λ* reaches rated speed or rated power, is at "
                f"{_speed(k.region25_wind_m_s)} m/s)"
            )
    return text + "."


def _sized_line(k: CaseConstants) -> str | None:
    """What is sized for the turbine: the residual's amplitude, case B's references."""
    parts = []
    if k.residual_scales is not None:
        pitch, torque = k.residual_scales
        parts.append(
            f"DDPG's residual around the PI reaches ±{pitch:g}° of pitch and ±{torque / 1e3:.4g} kN m of "
            "generator torque"
            + (
                f" (scaled with the turbine: its rated generator torque is {k.size_ratios[1]:.4g} × the "
                "NREL 5-MW's)"
                if k.size_ratios[1] != 1.0
                else ""
            )
        )
    if k.reference_loads is not None:
        r = k.reference_loads
        parts.append(
            f"r2's references are the PI's episode means on this turbine: power {r['power'] / 1e6:.3f} MW, "
            f"|F_x| {r['fx'] / 1e3:.1f} kN"
        )
    if not parts:
        return None
    joined = "; ".join(parts)
    return "- " + joined[0].upper() + joined[1:] + "."


# ----------------------------------------------------------------------------------------------
# tables and figures


def _md(df: pl.DataFrame, caption: str | None = None) -> str:
    return tables.to_markdown(df, caption=caption)


def _dagger(df: pl.DataFrame, within: Mapping[str, bool | None]) -> pl.DataFrame:
    names = [_name(c) + (" †" if within.get(c) is False else "") for c in df["controller"].to_list()]
    out = df.with_columns(pl.Series("controller", names, dtype=pl.String))
    return out.rename(
        {k: v for k, v in (("n_train_seeds", "seeds"), ("n_episodes", "episodes")) if k in out.columns}
    )


def _case_tables(
    cfg: ExperimentConfig, frames: Mapping[str, pl.DataFrame], k: CaseConstants, table_dir: pathlib.Path
) -> list[str]:
    s = frames["summaries"]
    missing = NOT_COMPUTED if k.aero == "surface" else "–"
    speeds = tables.speed_table(
        s, rated_rotor_speed_rad_s=k.rated_rotor_speed_rad_s, stall_fraction=STALL_FRACTION
    )
    within = {r["controller"]: r["within_envelope"] for r in speeds.iter_rows(named=True)}
    if cfg.case == "A":
        main, title = tables.table_a(s, lambda_star=k.tsr_opt), "Table A"
        seed = tables.side_by_side_a(main) if k.seed_turbine else None
    else:
        main, title = tables.table_b(s), "Table B"
        seed = tables.side_by_side_b(main) if k.seed_turbine else None
    extras = tables.extras_table(s)
    agents = tables.seed_stats_table(s)
    spread = tables.spread_table(s)
    winds = tables.wind_table(s)
    for name, df in (
        ("table", main),
        ("extras", extras),
        ("vs_seed", seed),
        ("speed", speeds),
        ("winds", winds),
        ("spread", spread),
    ):
        if df is not None:
            write_atomic(table_dir / f"{cfg.name}_{name}.csv", df.write_csv)
    flat = agents.with_columns(pl.col("per_seed").cast(pl.List(pl.String)).list.join(" "))
    write_atomic(table_dir / f"{cfg.name}_agents.csv", flat.write_csv)
    note = "† exceeds the NREL baseline's speed envelope: its gain over the PI is not like for like."
    shown = [
        (
            "table",
            _dagger(tables.format_table(main.drop("delta_convention"), missing=missing), within),
            f"{title}: mean ± std [95 % CI] over training seeds (no interval below 3 seeds). {note}",
        ),
        (
            "speed",
            tables.format_speed_table(speeds, labels=LABELS),
            f"Speed constraint, every controller over all its episodes: rated {k.rated_rotor_speed_rad_s:.3f} "
            "rad/s, "
            f"trip {k.trip_rotor_speed_rad_s:.3f} rad/s, stall below {STALL_FRACTION:g} × rated.",
        ),
        *(
            [
                (
                    "vs_seed",
                    tables.format_side_by_side(seed, labels=LABELS),
                    f"{title} beside the seed's own numbers",
                )
            ]
            if seed is not None
            else []
        ),
        ("agents", _agents_md(agents), "Agents over training seeds (held-out return and power)"),
        (
            "spread",
            _spread_md(spread),
            "Wind-to-wind spread of the untrained controllers over the held-out winds",
        ),
        (
            "winds",
            winds.select(
                pl.col("eval_seed").cast(pl.String).alias("wind seed"),
                (pl.col("steps") * k.dt_s).round(1).cast(pl.String).alias("duration [s]"),
                pl.col("mean_wind_m_s").round(2).cast(pl.String).alias("mean wind [m/s]"),
                (pl.col("wind_ti") * 100).round(1).cast(pl.String).alias("TI [%]"),
            ),
            "The held-out evaluation winds (true wind, from each wind's longest episode)",
        ),
        ("extras", _dagger(tables.format_table(extras, missing=missing), within), "What the seed leaves out"),
    ]
    body: list[str] = [f"{title} on the {k.turbine}" + _at(k) + ".", ""]
    for name, df, caption in shown:
        text = _md(df)
        write_text_atomic(table_dir / f"{cfg.name}_{name}.md", text + "\n")
        body += [f"### {caption}", "", text, ""]
    return body


def _speed(u: float) -> str:
    """A wind speed to 2 decimals, without trailing zeros (10.5, 10.68)."""
    return f"{u:.2f}".rstrip("0").rstrip(".")


def _at(k: CaseConstants) -> str:
    return "" if k.wind_mean_m_s is None else f" at a mean wind of {_speed(k.wind_mean_m_s)} m/s"


def _agents_md(agents: pl.DataFrame) -> pl.DataFrame:
    rows = []
    for r in agents.iter_rows(named=True):
        if not r["per_seed"]:
            continue
        d = 1 if r["quantity"] == "return" else 2
        s = seed_spread(r["per_seed"])
        rows.append(
            {
                "agent": _name(r["controller"]),
                "quantity": "held-out return" if r["quantity"] == "return" else "⟨P_g⟩ [MW]",
                "per seed": ", ".join(f"{v:.{d}f}" for v in r["per_seed"]),
                "median [IQR]": f"{s.median:.{d}f} [{s.q1:.{d}f}, {s.q3:.{d}f}]",
                "mean [95 % CI]": spread_text(s, decimals=d, per_seed=False).split(";")[0],
                "seeds beating the PI": "–"
                if r["k_better"] is None
                else f"{r['k_better']} of {r['n_seeds']}",
            }
        )
    cols = ["agent", "quantity", "per seed", "median [IQR]", "mean [95 % CI]", "seeds beating the PI"]
    return pl.DataFrame(rows, schema={c: pl.String for c in cols})


def _spread_md(spread: pl.DataFrame) -> pl.DataFrame:
    rows = []
    for r in spread.iter_rows(named=True):
        d = 1 if r["quantity"] == "return" else 3
        std = "–" if r["std"] is None else f"{r['std']:.{d}f}"
        rows.append(
            {
                "controller": _name(r["controller"]),
                "quantity": "return" if r["quantity"] == "return" else "⟨P_g⟩ [MW]",
                "winds": str(r["n_winds"]),
                "mean": f"{r['mean']:.{d}f}",
                "std over winds": std,
                "range": f"{r['min']:.{d}f} to {r['max']:.{d}f}",
            }
        )
    cols = ["controller", "quantity", "winds", "mean", "std over winds", "range"]
    return pl.DataFrame(rows, schema={c: pl.String for c in cols})


def episode_mean_nodes(rotor: Any, logs: pl.DataFrame, *, every: int = 20) -> pl.DataFrame:
    """Episode-mean loads per blade node (the seed's Fig. 4), from step logs.

    Solves the BEM (``rotor.evaluate``) at every ``every``-th logged step of every episode in
    ``logs``, at its true wind, rotor speed and pitch, and averages the nodes' loads.

    Args:
        rotor: a `turbo.bem.Rotor`.
        logs: step logs with ``step``, ``wind`` (m/s), ``rotor_speed`` (rad/s), ``pitch`` (rad).
        every: one solve every this many steps.

    Returns:
        ``r`` (m), ``np``, ``tp`` (N/m, normal and tangential to the rotor plane), ``samples``.
    """
    picked = logs.filter(pl.col("step") % every == 0)
    picked = picked.filter(
        pl.col("wind").is_finite() & pl.col("rotor_speed").is_finite() & pl.col("pitch").is_finite()
    )
    if picked.height == 0:
        raise ValueError("episode_mean_nodes: no finite logged step")
    normal: list[np.ndarray] = []
    tangential: list[np.ndarray] = []
    r: np.ndarray | None = None
    for u, w, b in picked.select("wind", "rotor_speed", "pitch").iter_rows():
        nodes = rotor.evaluate(
            wind_speed_m_s=float(u), rotor_speed_rad_s=float(w), pitch_deg=math.degrees(float(b))
        ).nodes
        r = nodes["r_m"].to_numpy()
        normal.append(nodes["np_n_m"].to_numpy())
        tangential.append(nodes["tp_n_m"].to_numpy())
    assert r is not None
    return pl.DataFrame(
        {
            "r_m": r,
            "np_n_m": np.mean(normal, axis=0),
            "tp_n_m": np.mean(tangential, axis=0),
            "samples": np.full(r.size, len(normal)),
        }
    )


def _eval_logs(root: pathlib.Path, controller: str) -> list[pathlib.Path]:
    slug = controller.replace(" ", "_")
    ev = root / "eval"
    return sorted(p for p in [ev / f"{slug}.parquet", *ev.glob(f"{slug}_*.parquet")] if p.exists())


def _with_rates(log: pl.DataFrame) -> pl.DataFrame:
    """Applied pitch and torque rates (after the actuators' limits), from the positions."""
    dt = float(log["time"][1] - log["time"][0]) if log.height > 1 else 1.0
    first_pitch = (
        pl.col("pitch").first() - pl.col("initial_pitch").first() if "initial_pitch" in log.columns else 0.0
    )
    first_torque = (
        pl.col("torque").first() - pl.col("initial_torque").first()
        if "initial_torque" in log.columns
        else 0.0
    )
    return log.with_columns(
        (pl.col("pitch").diff().fill_null(first_pitch) / dt).alias("pitch_rate"),
        (pl.col("torque").diff().fill_null(first_torque) / dt).alias("torque_rate"),
    )


def _case_figures(
    out: pathlib.Path, cfg: ExperimentConfig, frames: Mapping[str, pl.DataFrame], k: CaseConstants
) -> list[tuple[str, str]]:
    from turbo import plots

    fig_dir = out / "figures"
    root = out / cfg.name
    s = frames["summaries"]
    made: list[tuple[str, str]] = []
    e0 = cfg.eval_seeds[0]

    def save(fig: Any, name: str, caption: str) -> None:
        made.append((caption, str(plots.save(fig, fig_dir / f"{cfg.name}_{name}.png").relative_to(out))))

    one: dict[str, pl.DataFrame] = {}
    for c in [c for c in ORDER if c != "none"]:
        paths = _eval_logs(root, c)
        if not paths:
            continue
        log = pl.read_parquet(paths[0]).filter(pl.col("eval_seed") == e0).sort("step")
        if log.height:
            one[_name(c)] = log
    if one:
        seed_of = {
            _name(c): str(pl.read_parquet(_eval_logs(root, c)[0])["train_seed"][0])
            for c in AGENTS
            if _eval_logs(root, c)
        }
        which = ", ".join(f"{n} training seed {t}" for n, t in seed_of.items())
        save(
            plots.time_series(
                one,
                rated_rotor_speed_rad_s=k.rated_rotor_speed_rad_s,
                trip_rotor_speed_rad_s=k.trip_rotor_speed_rad_s,
                title=f"{cfg.title}: wind seed {e0}",
            ),
            "time_series",
            f"{cfg.title}: every controller on held-out wind {e0} against time ({which}); rated speed "
            "dotted, the over-speed trip dashed",
        )
        save(
            plots.state_plane({n: _with_rates(v) for n, v in one.items()}),
            "state_plane",
            f"{cfg.title}: trajectories in the state plane on wind {e0}, as lines in time order, every "
            "50th step coloured by the applied pitch and torque rates",
        )
    learning = frames.get("learning")
    if learning is not None and learning.height:
        refs = {
            f"{_name(c)} (held-out mean)": _mean(_of(s, c), "total_reward")
            for c in ("pi", "baseline")
            if _of(s, c).height
        }
        save(
            plots.learning_curves(learning, references=refs, labels=LABELS),
            "learning",
            f"{cfg.title}: training returns (on training winds) per episode, BO's best so far beside its "
            "raw evaluations and DDPG's returns, mean over training seeds with the min-max band; the PI's "
            "and the baseline's mean returns are on the held-out winds",
        )
    if k.aero == "bem":
        rotor = _rotor(cfg)
        nodes: dict[str, pl.DataFrame] = {}
        for c in ("none", "pi", "rosco", "bo", "ddpg"):
            paths = _eval_logs(root, c)
            if paths:
                nodes[_name(c)] = episode_mean_nodes(
                    rotor, pl.concat([pl.read_parquet(p) for p in paths], how="diagonal_relaxed")
                )
        if nodes:
            save(
                plots.loads_per_node(
                    nodes, style="bar", title="Episode-mean loads per unit length at each node"
                ),
                "loads",
                f"{cfg.title}: episode-mean loads per unit length along the blade (BEM at every 20th step "
                "of every evaluation episode, all training seeds)",
            )
    pareto = frames.get("pareto")
    if pareto is not None and pareto.height:
        refs3 = [
            (_name(c), _mean(_of(s, c), "mean_abs_fx_n"), _mean(_of(s, c), "mean_power_w"))
            for c in ("pi", "baseline")
            if _of(s, c).height
        ]
        save(
            plots.pareto_front(pareto, references=[*refs3, *(SEED_B_POINTS if k.seed_turbine else ())]),
            "pareto",
            f"{cfg.title}: BO's mean power against mean rotor thrust over a sweep of r2's load weight "
            "(means over "
            "training seeds with std bars, per-seed dots), with the PI, the baseline"
            + (" and the seed's own points" if k.seed_turbine else ""),
        )
    return made


def _rotor(cfg: ExperimentConfig) -> Any:
    """The rotor of a config's turbine (`turbo.bem.Rotor`)."""
    from turbo.bem import Rotor

    if cfg.turbine is None:
        return Rotor.nrel5mw()
    from turbo.turbines import resolve_turbine

    return resolve_turbine(cfg.turbine).rotor


def ablation_table(out: pathlib.Path) -> pl.DataFrame | None:
    """The DDPG ablation rows that ``benches/bench_ddpg.py --out <out>/ablation/<name>.json``
    wrote, one per file (sorted by name); None when there are none."""
    rows = []
    for path in sorted((out / "ablation").glob("*.json")):
        s = json.loads(path.read_text())["summary"]
        lo, hi = s["clopper_pearson_95"]
        q1, q3 = s["margin_iqr"]
        rows.append(
            {
                "variant": s.get("label") or path.stem,
                "case": str(s["case"]).upper(),
                "changes": ", ".join(s["overrides"]) or "none (the config's [ddpg])",
                "seeds beating the PI": f"{s['beats_pi']} of {s['seeds']} [{lo:.2f}, {hi:.2f}]",
                "margin, median [IQR]": f"{s['margin_median']:+.0f} [{q1:+.0f}, {q3:+.0f}]",
                "trips": f"{s['eval_trips']} of {s['eval_episodes']}",
                "stalls": f"{s['eval_stalls']} of {s['eval_episodes']}",
                "training time (median)": f"{s['train_wall_s_median']:.0f} s",
            }
        )
    return pl.DataFrame(rows) if rows else None


def _rosco_run(root: pathlib.Path) -> tuple[bool | None, dict[str, int]]:
    """From the run in ``root`` (its ``config.json``): whether ROSCO joined it (None where it
    says not), and the DISCON.IN modes ROSCO ran with switched off."""
    path = root / "config.json"
    if not path.is_file():
        return None, {}
    meta = json.loads(path.read_text())
    ran = meta.get("rosco")
    overrides = meta.get("rosco_overrides") or {}
    return (None if ran is None else bool(ran)), {str(k): int(v) for k, v in overrides.items()}


def write_report(
    out: pathlib.Path,
    cfgs: Sequence[ExperimentConfig],
    results: Mapping[str, Mapping[str, pl.DataFrame]],
    *,
    elapsed_s: float | None = None,
    quick: bool = False,
    constants: Mapping[str, CaseConstants] | None = None,
    figures: bool = True,
    sections: Sequence[str] = (),
) -> pathlib.Path:
    """Writes ``tables/*.csv|md``, ``figures/*.png`` and ``REPORT.md``; returns the report's path.

    Args:
        out: the output folder (step logs are read from ``out/<name>/eval/``).
        cfgs: the experiments, in report order.
        results: per experiment name, ``"summaries"`` (one row per evaluation episode; see
            the module's docs for the columns), optionally ``"learning"`` (agent, train_seed,
            episode, return, wind_seed) and ``"pareto"`` (summaries plus ``weight_loads``).
        elapsed_s: wall time of the run, stated in the report.
        quick: whether the run used ``--quick``.
        constants: per experiment name, the plant's constants; default: read from each
            config's `EnvSpec`.
        figures: draw the figures (needs the native module for the power curve, the Cp map
            and the BEM loads).
        sections: markdown lines of further sections (case C's, `turbo.experiments.case_c.render`),
            placed after the cases.
    """
    table_dir = out / "tables"
    table_dir.mkdir(parents=True, exist_ok=True)
    if constants is not None:
        consts = dict(constants)
    else:
        rosco = {c.name: _rosco_run(out / c.name) for c in cfgs}
        consts = {
            c.name: case_constants(c, rosco_installed=rosco[c.name][0], rosco_overrides=rosco[c.name][1])
            for c in cfgs
        }
    names = sorted({consts[c.name].turbine for c in cfgs})
    on = f" on the {_join(names)}" if names and names != ["NREL 5-MW"] else ""
    body: list[str] = [f"# turbo: reproduction of Schena et al. (ECCOMAS 2022){on}", ""]
    few = any(1 < len(c.train_seeds) < MIN_SEEDS_FOR_CI for c in cfgs)
    mode = "quick mode (`--quick`)" if quick else "full settings"
    if few:
        mode += f"; {FEW_SEEDS_NOTE}"

    body.append(f"Run with {mode}" + (f", in {elapsed_s / 60:.1f} min." if elapsed_s is not None else "."))
    body.append("")
    made: list[tuple[str, str]] = []
    if figures:
        from turbo import plots
        from turbo.experiments.evaluate import make_spec

        fig_dir = out / "figures"
        first = cfgs[0]
        k0 = consts[first.name]
        rotor = _rotor(first)
        params = None if first.turbine is None else make_spec(first.env).params
        winds = sorted({w for c in cfgs if (w := consts[c.name].wind_mean_m_s) is not None})
        surface = rotor.surface(np.arange(2.0, 14.0 + 1e-9, 0.25), np.arange(-2.0, 26.0 + 1e-9, 0.5))
        marked = _join([f"{_speed(w)} m/s" for w in winds]) or "no wind"
        made.append(
            (
                f"Power curve of the {k0.turbine} (steady state), the investigated {marked} marked",
                str(
                    plots.save(
                        plots.power_curve(rotor, params=params, mark_wind_m_s=winds or None),
                        fig_dir / "power_curve.png",
                    ).relative_to(out)
                ),
            )
        )
        made.append(
            (
                f"Cp(λ, β) of the {k0.turbine} rotor, from turbo's BEM",
                str(plots.save(plots.cp_contour(surface), fig_dir / "cp_contour.png").relative_to(out)),
            )
        )
    for cfg in cfgs:
        frames = results[cfg.name]
        k = consts[cfg.name]
        body += [f"## {cfg.title}", ""]
        body.append(
            f"{len(cfg.train_seeds)} training seeds ({', '.join(map(str, cfg.train_seeds))}); evaluation on "
            f"{len(cfg.eval_seeds)} held-out winds ({', '.join(map(str, cfg.eval_seeds))}); "
            f"{cfg.bo.episodes} BO "
            f"episodes and {cfg.ddpg.get('total_episodes', 40)} DDPG episodes per training seed."
        )
        body += ["", "### Set-up and conventions", "", *_setup(cfg, k), ""]
        body += ["### What this run shows", "", *discussion(cfg.case, frames, k), ""]
        body += _case_tables(cfg, frames, k, table_dir)
        if figures:
            made += _case_figures(out, cfg, frames, k)
    body += list(sections)
    ablation = ablation_table(out)
    if ablation is not None:
        body += [
            "## DDPG ablation",
            "",
            "Each row is a run of `benches/bench_ddpg.py` whose `--out` is in this folder's `ablation/`: "
            "DDPG trained on the config's training winds with the `[ddpg]` table changed as listed, "
            "the final policies played on the config's held-out winds; margins are held-out returns "
            "over the PI's, with 95 % Clopper-Pearson intervals on the share of seeds.",
            "",
            _md(ablation),
            "",
        ]
    if made:
        body += ["## Figures", ""]
        for caption, rel in made:
            body += [f"![{caption}]({rel})", "", f"*{caption}*", ""]
    path = out / "REPORT.md"
    write_text_atomic(path, "\n".join(body))
    return path
