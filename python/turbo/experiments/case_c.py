"""Case C: energy against lifetime fatigue, the question the seed leaves open: does a learned
controller beat the best classical one once the tower's loads count?

Every controller is judged by the same held-out DLC 1.2 campaign (`turbo.experiments.campaign`:
AEP and Miner lifetime DELs over the Weibull-weighted bins, on the structural plant):

- the classical references: the NREL baseline, and ROSCO with its fore-aft tower damper off and
  on (where the ``rosco`` extra is installed);
- the tower-feedback law (`turbo._core.NativePolicy`'s ``"tower_feedback"``: the baseline with
  a pitch offset on the tower-top fore-aft acceleration, avrSWAP 53, and its leaky integral)
  whose four gains GP-LCB tunes per training seed and per load weight ``lambda``, on its own
  training campaign (other winds), minimising ``-dAEP % + lambda dDEL %`` against the baseline
  on the same winds;
- DDPG and SB3's TD3 (where stable-baselines3 is installed; the report says when it is not),
  each a residual on the NREL baseline (``action="baseline_residual"``)
  observing the tower-top acceleration, trained on case B's reward with the tower-base
  fore-aft damage surrogate ``loads="tower_rate"``: ``r = P / P_PI - w |dM_y/dt| / <|dM_y/dt|>_PI``
  per step, over Weibull-drawn mean winds; judged by the campaign's DEL, not by the surrogate.

Per training seed each learned controller is checked against the issue's goal on the held-out
campaign: AEP within 0.5 % of the reference (ROSCO with its damper on; the baseline without the
extra) and the lifetime tower-base fore-aft DEL at least 5 % lower; k of n seeds, with a 95 %
Clopper-Pearson interval.

Layout of ``<out>/case_c``: ``train/<kind>/seed_<t>[/w_<lambda>]`` (each run resumable),
``eval/<label>/`` (one campaign each, `run_campaign`'s files), ``points.parquet`` (one row per
evaluated controller), ``goals.parquet``, ``summary.json``, ``case_c.md`` and ``case_c.png``.

>>> from turbo.experiments.case_c import CaseCSettings
>>> s = CaseCSettings().quick()
>>> len(s.train_seeds), s.campaign.seeds_per_bin, s.campaign.duration_s
(2, 2, 120.0)
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import polars as pl

from turbo.atomic_io import write_parquet_atomic, write_text_atomic
from turbo.errors import ConfigError, OutOfRangeError
from turbo.experiments.campaign import (
    GOAL_AEP_LOSS,
    GOAL_DEL_CUT,
    CampaignSettings,
    bin_runs,
    combine,
    goal_share,
    run_campaign,
)
from turbo.experiments.sweep import Task, run_tasks

__all__ = [
    "TOWER_FEEDBACK_BOUNDS",
    "CaseCSettings",
    "goal_table",
    "render",
    "run_case_c",
    "train_tower_feedback",
]

#: GP-LCB's box for the tower-feedback law's gains ``[k_v rad/(m/s), k_a rad/(m/s^2), corner
#: rad/s, limit rad]``: up to five times ROSCO's FA_KI of 0.03 on the velocity, a phase-lead
#: term of either sign, the leaky integrator's corner from 0.02 to 0.5 rad/s (all below the
#: tower's 2.05 rad/s) and at most 10 deg of pitch.
TOWER_FEEDBACK_BOUNDS: tuple[tuple[float, float], ...] = (
    (0.0, 0.15),
    (-0.02, 0.02),
    (0.02, 0.5),
    (0.0, math.radians(10.0)),
)
#: The first training wind's seed: training campaigns never meet the held-out winds (50_000 on).
TRAIN_FIRST_SEED = 200_000
#: The most bins case C's seed layout keeps apart (1000 seeds a bin, 20,000 a training seed).
MAX_BINS = 20
#: The learned agents.
AGENTS = ("ddpg", "td3")
#: The module each agent needs, and how to install it: DDPG is turbo's own on torch (the ``rl``
#: extra); TD3 is stable-baselines3's, a reference tool turbo does not install.
AGENT_NEEDS = {
    "ddpg": ("torch", "torch (pip install 'turbo-wind[rl]')"),
    "td3": ("stable_baselines3", "stable-baselines3 (pip install stable-baselines3)"),
}


def agent_installed(kind: str) -> bool:
    """Whether the library agent ``kind`` trains with is installed (`AGENT_NEEDS`)."""
    import importlib.util

    return importlib.util.find_spec(AGENT_NEEDS[kind][0]) is not None


@dataclass(frozen=True)
class CaseCSettings:
    """Case C's settings.

    Attributes:
        campaign: the held-out campaign every controller is judged on.
        train_seeds: the learned controllers' training seeds.
        load_weights: the tower-feedback law's ``lambda`` (a point on the Pareto front each).
        bo_evaluations, bo_initial: GP-LCB's budget and its initial Latin-hypercube design.
        train_seeds_per_bin, train_duration_s: each training campaign's winds (other seeds).
        agents: the RL agents trained (``"ddpg"``, ``"td3"``).
        rl_weight_loads: the agents' reward weight on the fore-aft surrogate.
        rl_episodes: training episodes of ``episode_s`` per agent and seed (DDPG's episodes;
            TD3 gets the same number of decisions).
        episode_s, action_repeat: the agents' episodes and decision interval (plant steps).
        rl_aero: the agents' training aerodynamics: ``"surface"`` (the rotor-effective wind)
            or ``"bem"``.
    """

    campaign: CampaignSettings = field(default_factory=lambda: CampaignSettings(aero="bem"))
    train_seeds: tuple[int, ...] = tuple(range(10))
    load_weights: tuple[float, ...] = (0.1, 0.3, 1.0)
    bo_evaluations: int = 20
    bo_initial: int = 8
    train_seeds_per_bin: int = 1
    train_duration_s: float = 300.0
    agents: tuple[str, ...] = AGENTS
    rl_weight_loads: float = 1.0
    rl_episodes: int = 40
    episode_s: float = 100.0
    action_repeat: int = 10
    rl_aero: str = "bem"

    def __post_init__(self) -> None:
        if not self.train_seeds or len(set(self.train_seeds)) != len(self.train_seeds):
            raise ConfigError(f"train_seeds must be distinct and at least one, got {self.train_seeds}")
        if any(not (isinstance(t, int) and 0 <= t < 1000) for t in self.train_seeds):
            raise OutOfRangeError(f"train_seeds must be integers in 0..999, got {self.train_seeds}")
        if not self.load_weights or any(not (math.isfinite(w) and w >= 0) for w in self.load_weights):
            raise OutOfRangeError(f"load_weights must be finite and >= 0, got {self.load_weights}")
        unknown = set(self.agents) - set(AGENTS)
        if unknown:
            raise ConfigError(f"agents: unknown {sorted(unknown)} ({', '.join(AGENTS)})")
        for name in ("bo_evaluations", "bo_initial", "train_seeds_per_bin", "rl_episodes", "action_repeat"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise OutOfRangeError(f"{name} must be an integer >= 1, got {v!r}")
        if self.bo_initial > self.bo_evaluations:
            raise OutOfRangeError(
                f"bo_initial ({self.bo_initial}) exceeds bo_evaluations ({self.bo_evaluations})"
            )
        if self.rl_aero not in ("surface", "bem"):
            raise ConfigError(f"rl_aero must be 'surface' or 'bem', got {self.rl_aero!r}")
        for name in ("train_duration_s", "episode_s", "rl_weight_loads"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise OutOfRangeError(f"{name} must be finite and > 0, got {v!r}")
        # Seeds are 1000 a bin: training seed t's campaign spans 20,000 from 200,000 + 20,000 t,
        # so that no two training campaigns, nor the held-out one below 200,000, share a wind.
        n_bins = len(self.campaign.bin_centres_m_s())
        if n_bins > MAX_BINS or self.campaign.first_seed + 1000 * n_bins > TRAIN_FIRST_SEED:
            raise OutOfRangeError(
                f"case C keeps its training winds apart from the held-out ones for at most {MAX_BINS} bins "
                f"and a held-out first_seed below {TRAIN_FIRST_SEED - 1000 * n_bins}; the campaign has "
                f"{n_bins} bins from seed {self.campaign.first_seed}"
            )
        if self.train_duration_s <= self.campaign.transient_s:
            raise OutOfRangeError(
                f"train_duration_s ({self.train_duration_s:g}) must exceed the campaign's transient_s "
                f"({self.campaign.transient_s:g})"
            )

    def quick(self) -> CaseCSettings:
        """The ``--quick`` variant: 2 training seeds, one load weight, 2 held-out seeds of 120 s
        per bin, and budgets of minutes."""
        return dataclasses.replace(
            self,
            campaign=dataclasses.replace(self.campaign, seeds_per_bin=2, duration_s=120.0),
            train_seeds=self.train_seeds[:2],
            load_weights=(self.load_weights[len(self.load_weights) // 2],),
            bo_evaluations=10,
            bo_initial=4,
            train_duration_s=120.0,
            rl_episodes=8,
        )

    def training_campaign(self, train_seed: int) -> CampaignSettings:
        """Training seed ``train_seed``'s own campaign: the held-out one's bins on other winds."""
        return dataclasses.replace(
            self.campaign,
            first_seed=TRAIN_FIRST_SEED + 20_000 * train_seed,
            seeds_per_bin=self.train_seeds_per_bin,
            duration_s=self.train_duration_s,
        )

    def rl_env(self) -> dict[str, Any]:
        """The agents' training env: the structural plant on Weibull-drawn mean winds (the
        campaign's site), case B's reward on the tower-base fore-aft surrogate."""
        c = self.campaign
        lo, hi = c.operating_range_m_s()
        env: dict[str, Any] = {
            "plant": "structural",
            "aero": self.rl_aero,
            "case": "B",
            "loads": "tower_rate",
            "weight_loads": self.rl_weight_loads,
            "dt_s": c.dt_s,
            "episode_steps": round(self.episode_s / c.dt_s),
            "turbulence_class": c.turbulence_category,
            "rotor_effective_wind": True,
            "wind_mean_distribution": "weibull",
            "wind_mean_m_s": c.weibull_scale * math.gamma(1.0 + 1.0 / c.weibull_shape),
            "weibull_shape": c.weibull_shape,
            "wind_mean_range_m_s": [lo, hi],
        }
        if c.turbine is not None:
            env["turbine"] = c.turbine
        return env

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> CaseCSettings:
        fields = dict(d)
        fields["campaign"] = CampaignSettings(**fields["campaign"])
        for name in ("train_seeds", "load_weights", "agents"):
            fields[name] = tuple(fields[name])
        return cls(**fields)


def _campaign_entry(
    s: CampaignSettings, controller: str, gains: Sequence[float] | None = None
) -> dict[str, float]:
    """A controller's AEP and lifetime DELs on campaign ``s``, its bins played in this process."""
    runs = pl.concat([bin_runs(s, controller, j, gains=gains) for j in range(len(s.bin_centres_m_s()))])
    _, summary = combine(runs, s)
    entry: dict[str, float] = summary["controllers"][controller]
    return entry


def train_tower_feedback(
    settings: Mapping[str, Any], train_seed: int, weight: float, out_dir: str
) -> list[float]:
    """GP-LCB over the tower-feedback law's gains (`TOWER_FEEDBACK_BOUNDS`) on training seed
    ``train_seed``'s campaign, minimising ``-dAEP % + weight dDEL %`` (the lifetime tower-base
    fore-aft DEL) against the baseline there; resumes from ``out_dir``. Writes ``best.json`` and
    ``history.parquet``; returns the gains kept (the lowest posterior mean among those
    evaluated)."""
    from turbo.agents.bo import BOConfig, minimize
    from turbo.experiments.train import read_gains

    folder = pathlib.Path(out_dir)
    best_path = folder / "best.json"
    if best_path.is_file():
        return read_gains(best_path, len(TOWER_FEEDBACK_BOUNDS))
    folder.mkdir(parents=True, exist_ok=True)
    s = CaseCSettings.from_dict(settings)
    train = s.training_campaign(train_seed)
    base = _campaign_entry(train, "baseline")

    def objective(x: np.ndarray) -> float:
        e = _campaign_entry(train, "tower-feedback", [float(v) for v in x])
        d_aep = 100.0 * (e["aep_mwh"] / base["aep_mwh"] - 1.0)
        d_del = 100.0 * (e["lifetime_tower_base_my_del_nm"] / base["lifetime_tower_base_my_del_nm"] - 1.0)
        return -d_aep + weight * d_del

    config = BOConfig(
        bounds=TOWER_FEEDBACK_BOUNDS, n_initial=s.bo_initial, kappa=2.0, noise=1e-4, seed=train_seed
    )
    opt = minimize(objective, config, n_evals=s.bo_evaluations, state_path=folder / "bo.json")
    best, mean = opt.recommend()
    history = pl.DataFrame(
        {
            "evaluation": np.arange(len(opt.ys)),
            "objective": np.asarray(opt.ys),
            **{f"w{i}": np.asarray(opt.xs)[:, i] for i in range(4)},
        }
    )
    write_parquet_atomic(history, folder / "history.parquet")
    gains = [float(v) for v in best]
    write_text_atomic(
        best_path, json.dumps({"w": gains, "predicted_objective": float(mean)}, indent=2) + "\n"
    )
    return gains


def train_agent(settings: Mapping[str, Any], kind: str, train_seed: int, out_dir: str) -> str:
    """Trains one agent (``"ddpg"`` or ``"td3"``) on `CaseCSettings.rl_env`; resumes from, and
    returns, ``out_dir`` (DDPG's checkpoint file inside it, or TD3's folder)."""
    from turbo.experiments.train import train_ddpg, training_wind

    s = CaseCSettings.from_dict(settings)
    env = s.rl_env()
    folder = pathlib.Path(out_dir)
    observe = ["pitch", "torque", "YawBrTAxp", "YawBrTVxp_est"]
    decisions = s.rl_episodes * round(s.episode_s / s.campaign.dt_s) // s.action_repeat
    if kind == "ddpg":
        train_ddpg(
            env,
            {
                "total_episodes": s.rl_episodes,
                "num_envs": 4,
                "action": "baseline_residual",
                "residual_pitch_deg": 2.0,
                "action_repeat": s.action_repeat,
                "gamma": 0.99,
                "noise": "gaussian",
                "noise_sigma": 0.1,
                "learning_starts": min(1600, decisions // 4),
                "updates_per_step": 2,
                "actor_lr": 1e-4,
                "observe": observe,
            },
            train_seed=train_seed,
            out_dir=folder,
        )
        return str(folder / "checkpoint.pt")
    if kind == "td3":
        from turbo.agents.td3 import TD3Settings, train_td3

        td3 = TD3Settings(
            timesteps=decisions,
            learning_starts=min(1600, decisions // 4),
            observe=tuple(observe),
            action="baseline_residual",
            action_repeat=s.action_repeat,
        )
        train_td3(env, td3, seed=training_wind(train_seed, 0), out_dir=folder)
        return str(folder)
    raise ConfigError(f"unknown agent {kind!r} ({', '.join(AGENTS)})")


def evaluate_on_campaign(
    settings: Mapping[str, Any],
    controller: str,
    out_dir: str,
    gains: Sequence[float] | None = None,
    checkpoint: str | None = None,
) -> dict[str, Any]:
    """One controller on the held-out campaign, its bins in this process (`run_campaign` into
    ``out_dir``, resumable): its summary entry."""
    s = CaseCSettings.from_dict(settings)
    _, summary = run_campaign(
        s.campaign,
        [controller],
        out_dir,
        backend="serial",
        gains=gains,
        checkpoint=checkpoint,
        progress=False,
        figures=False,
    )
    entry: dict[str, Any] = summary["controllers"][controller]
    return entry


def goal_table(points: pl.DataFrame, reference: str) -> pl.DataFrame:
    """Each learned controller kind (``kind``, ``weight``) against ``reference`` on the held-out
    campaign: in how many training seeds it meets the goal (AEP within `GOAL_AEP_LOSS` of the
    reference, lifetime fore-aft DEL at least `GOAL_DEL_CUT` lower), the 95 % Clopper-Pearson
    interval of that share, and the seeds' mean changes."""

    ref = points.filter(pl.col("label") == reference).row(0, named=True)
    learned = points.filter(pl.col("train_seed").is_not_null()).with_columns(
        (pl.col("aep_mwh") / ref["aep_mwh"] - 1).alias("d_aep"),
        (pl.col("lifetime_tower_base_my_del_nm") / ref["lifetime_tower_base_my_del_nm"] - 1).alias("d_del"),
        (pl.col("lifetime_shaft_torque_del_nm") / ref["lifetime_shaft_torque_del_nm"] - 1).alias("d_shaft"),
    )
    rows = []
    for (kind, weight), part in learned.group_by(["kind", "weight"], maintain_order=True):
        share = goal_share(part)
        rows.append(
            {
                "kind": kind,
                "weight": weight,
                "seeds": share.pop("n"),
                **share,
                "mean_shaft_del_change": float(part["d_shaft"].mean()),  # type: ignore[arg-type]
            }
        )
    return pl.DataFrame(rows)


def _pct(x: float) -> str:
    """A change in percent, signed; rounding noise prints as +0.00."""
    return f"{(x if abs(x) >= 0.005 else 0.0):+.2f} %"


def _label(kind: str, weight: float | None) -> str:
    return kind if weight is None else f"{kind} λ={weight:g}"


def render(
    points: pl.DataFrame, goals: pl.DataFrame, summary: Mapping[str, Any], figure: str = "case_c.png"
) -> list[str]:
    """Case C's section of REPORT.md, every statement computed from ``points`` and ``goals``;
    ``figure`` is the plot's path relative to the markdown file."""
    reference = summary["reference"]
    ref = points.filter(pl.col("label") == reference).row(0, named=True)
    mean = (
        points.group_by("kind", "weight", maintain_order=True)
        .agg(
            pl.col("aep_mwh").mean(),
            pl.col("lifetime_tower_base_my_del_nm").mean(),
            pl.col("lifetime_shaft_torque_del_nm").mean(),
            pl.col("max_rotor_speed_rad_s").max(),
            pl.len().alias("n"),
        )
        .with_columns(
            (100 * (pl.col("aep_mwh") / ref["aep_mwh"] - 1)).alias("d_aep_pct"),
            (
                100 * (pl.col("lifetime_tower_base_my_del_nm") / ref["lifetime_tower_base_my_del_nm"] - 1)
            ).alias("d_del_pct"),
        )
    )
    c = summary["settings"]["campaign"]
    lines = [
        "## Case C: energy against lifetime fatigue",
        "",
        f"Every controller plays the same held-out DLC 1.2 campaign on the structural plant: "
        f"{len(summary['bins_m_s'])} bins of {c['bin_width_m_s']:g} m/s, {c['seeds_per_bin']} seeds "
        f"of {c['duration_s']:g} s each, {summary['wind_model']}, Weibull A = {summary['weibull_scale_m_s']:.2f} m/s, "
        f"k = {c['weibull_shape']:g}. The learned controllers trained on other winds "
        f"({len(summary['settings']['train_seeds'])} training seeds each). Changes are against "
        f"**{reference}**; the goal is AEP within {100 * GOAL_AEP_LOSS:g} % of it and a lifetime "
        f"tower-base fore-aft DEL at least {100 * GOAL_DEL_CUT:g} % lower.",
        "",
        "| controller | seeds | AEP, MWh | ΔAEP | lifetime TwrBsMyt DEL, MN m | ΔDEL | shaft DEL, MN m | max rotor speed, rad/s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in mean.iter_rows(named=True):
        lines.append(
            f"| {_label(r['kind'], r['weight'])} | {r['n']} | {r['aep_mwh']:,.0f} | {_pct(r['d_aep_pct'])} | "
            f"{r['lifetime_tower_base_my_del_nm'] / 1e6:.3f} | {_pct(r['d_del_pct'])} | "
            f"{r['lifetime_shaft_torque_del_nm'] / 1e6:.4f} | {r['max_rotor_speed_rad_s']:.3f} |"
        )
    lines += [
        "",
        "Learned controllers against the goal, per training seed (95 % Clopper-Pearson interval):",
        "",
    ]
    lines += [
        "| controller | goal met | 95 % CI | mean ΔAEP | mean ΔDEL | mean Δshaft DEL |",
        "|---|---|---|---|---|---|",
    ]
    for g in goals.iter_rows(named=True):
        lines.append(
            f"| {_label(g['kind'], g['weight'])} | {g['goal_met']} of {g['seeds']} | "
            f"{g['goal_ci_low']:.2f}-{g['goal_ci_high']:.2f} | {_pct(100 * g['mean_aep_change'])} | "
            f"{_pct(100 * g['mean_del_change'])} | {_pct(100 * g['mean_shaft_del_change'])} |"
        )
    lines.append("")
    best_aep = mean.sort("aep_mwh", descending=True).row(0, named=True)
    lines.append(
        f"- Most energy: **{_label(best_aep['kind'], best_aep['weight'])}**, {best_aep['aep_mwh']:,.0f} MWh "
        f"({_pct(best_aep['d_aep_pct'])} against {reference})."
    )
    within = mean.filter(pl.col("d_aep_pct") >= -100 * GOAL_AEP_LOSS).sort("lifetime_tower_base_my_del_nm")
    if within.height:
        w = within.row(0, named=True)
        lines.append(
            f"- Lowest fore-aft DEL with AEP within {100 * GOAL_AEP_LOSS:g} % of {reference}: "
            f"**{_label(w['kind'], w['weight'])}**, {w['lifetime_tower_base_my_del_nm'] / 1e6:.3f} MN m "
            f"({_pct(w['d_del_pct'])})."
        )
    lowest = mean.sort("lifetime_tower_base_my_del_nm").row(0, named=True)
    lines.append(
        f"- Lowest fore-aft DEL at any energy: **{_label(lowest['kind'], lowest['weight'])}**, "
        f"{lowest['lifetime_tower_base_my_del_nm'] / 1e6:.3f} MN m, at {_pct(lowest['d_aep_pct'])} AEP."
    )
    n_seeds = len(summary["settings"]["train_seeds"])
    needed = math.ceil(0.8 * n_seeds)
    winners = goals.filter(pl.col("goal_met") >= needed)
    if winners.height:
        names = ", ".join(_label(r["kind"], r["weight"]) for r in winners.iter_rows(named=True))
        lines.append(f"- Meets the goal in at least {needed} of {n_seeds} training seeds: {names}.")
    else:
        lines.append(
            f"- No learned controller meets the goal in at least {needed} of {n_seeds} training seeds."
        )
    # A learned controller beats a classical one when its mean AEP is within the goal's bound of
    # it and its mean fore-aft DEL lower.
    learned = mean.filter(pl.col("kind").is_in(["tower-feedback", *AGENTS]))
    for classical in mean.filter(~pl.col("kind").is_in(["tower-feedback", *AGENTS])).iter_rows(named=True):
        beat = learned.filter(
            (pl.col("aep_mwh") >= (1 - GOAL_AEP_LOSS) * classical["aep_mwh"])
            & (pl.col("lifetime_tower_base_my_del_nm") < classical["lifetime_tower_base_my_del_nm"])
        )
        if beat.height:
            names = ", ".join(_label(r["kind"], r["weight"]) for r in beat.iter_rows(named=True))
            lines.append(
                f"- Beat {classical['kind']} (AEP within {100 * GOAL_AEP_LOSS:g} %, lower fore-aft DEL): {names}."
            )
        else:
            lines.append(
                f"- No learned controller beats {classical['kind']}: none has a lower fore-aft DEL with "
                f"AEP within {100 * GOAL_AEP_LOSS:g} % of it."
            )
    rl = learned.filter(pl.col("kind").is_in(list(AGENTS)))
    rl_beats = rl.filter(
        (pl.col("aep_mwh") >= (1 - GOAL_AEP_LOSS) * ref["aep_mwh"])
        & (pl.col("lifetime_tower_base_my_del_nm") < ref["lifetime_tower_base_my_del_nm"])
    )
    if rl.height and not rl_beats.height:
        lines.append(
            f"- No reinforcement-learning agent beats {reference}: none lowers the fore-aft DEL on "
            f"average with AEP within {100 * GOAL_AEP_LOSS:g} %."
        )
    for agent, why in summary.get("left_out", {}).items():
        lines.append(f"- Left out: {agent}, which needs {why}.")
    lines += [
        "",
        f"![Case C: AEP against the lifetime DELs]({figure})",
        "",
        f"*Case C: AEP against the lifetime tower-base fore-aft DEL and the shaft DEL, one point per "
        f"controller and training seed, each controller's mean ringed and the non-dominated means joined; dashed: "
        f"{reference}. Case C ran in "
        f"{summary['wall_s'] / 60:.1f} min.*",
        "",
    ]
    return lines


def run_case_c(
    settings: CaseCSettings,
    out: str | pathlib.Path,
    *,
    rosco: bool,
    backend: str = "process",
    workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
) -> tuple[pl.DataFrame, pl.DataFrame, dict[str, Any], list[str]]:
    """Trains every learned controller on every training seed, plays every controller on the
    held-out campaign, and writes ``points.parquet``, ``goals.parquet``, ``summary.json``,
    ``case_c.md`` and ``case_c.png`` into ``out``. Finished runs are kept: a rerun resumes.

    Returns:
        The points (one row per evaluated controller and seed), the goal table, the summary and
        the section of a report in ``out``'s parent folder (`render`).
    """
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    claim = folder / "settings.json"
    d = settings.to_dict()
    if claim.is_file() and json.loads(claim.read_text()) != json.loads(json.dumps(d)):
        raise ConfigError(
            f"{folder} holds a case C run with other settings: give another out folder, or remove it"
        )
    write_text_atomic(claim, json.dumps(d, indent=2) + "\n")
    t0 = time.perf_counter()

    def run(tasks: list[Task], description: str) -> list[Any]:
        return run_tasks(
            tasks,
            backend=backend,
            max_workers=workers,
            ray_address=ray_address,
            progress=progress,
            description=description,
        )

    bo = [(t, w) for t in settings.train_seeds for w in settings.load_weights]
    left_out = {k: AGENT_NEEDS[k][1] for k in settings.agents if not agent_installed(k)}
    agents = [(k, t) for k in settings.agents if k not in left_out for t in settings.train_seeds]
    training = [
        Task(
            "turbo.experiments.case_c:train_tower_feedback",
            {
                "settings": d,
                "train_seed": t,
                "weight": w,
                "out_dir": str(folder / "train" / "bo" / f"seed_{t}" / f"w_{w:g}"),
            },
            label=f"BO seed {t} λ={w:g}",
        )
        for t, w in bo
    ] + [
        Task(
            "turbo.experiments.case_c:train_agent",
            {"settings": d, "kind": k, "train_seed": t, "out_dir": str(folder / "train" / k / f"seed_{t}")},
            label=f"{k} seed {t}",
        )
        for k, t in agents
    ]
    trained = run(training, "case C training")
    gains = dict(zip(bo, trained[: len(bo)]))
    checkpoints = dict(zip(agents, trained[len(bo) :]))
    references = ["baseline", *(["rosco", "rosco-damper"] if rosco else [])]
    evals: list[tuple[str, str, int | None, float | None, dict[str, Any]]] = [
        (c, c, None, None, {}) for c in references
    ]
    evals += [
        (f"tower-feedback_w{w:g}_seed{t}", "tower-feedback", t, w, {"gains": gains[(t, w)]}) for t, w in bo
    ]
    evals += [(f"{k}_seed{t}", k, t, None, {"checkpoint": checkpoints[(k, t)]}) for k, t in agents]
    entries = run(
        [
            Task(
                "turbo.experiments.case_c:evaluate_on_campaign",
                {"settings": d, "controller": c, "out_dir": str(folder / "eval" / label), **kw},
                label=label,
            )
            for label, c, _, _, kw in evals
        ],
        "case C evaluation",
    )
    points = pl.DataFrame(
        [
            {
                "label": label,
                "kind": controller,
                "weight": weight,
                "train_seed": t,
                **{k: float(v) for k, v in entry.items()},
            }
            for (label, controller, t, weight, _), entry in zip(evals, entries)
        ],
        schema_overrides={"weight": pl.Float64, "train_seed": pl.Int64},
    )
    reference = "rosco-damper" if rosco else "baseline"
    goals = goal_table(points, reference)
    c = settings.campaign
    summary: dict[str, Any] = {
        "settings": json.loads(json.dumps(d)),
        "reference": reference,
        "bins_m_s": [float(v) for v in c.bin_centres_m_s()],
        "weibull_scale_m_s": c.weibull_scale,
        "wind_model": c.wind_model(),
        "wall_s": time.perf_counter() - t0,
        "controllers": {
            r["label"]: {k: v for k, v in r.items() if k != "label"} for r in points.iter_rows(named=True)
        },
        "goals": goals.to_dicts(),
        "left_out": left_out,
    }
    write_parquet_atomic(points, folder / "points.parquet")
    write_parquet_atomic(goals, folder / "goals.parquet")
    write_text_atomic(folder / "summary.json", json.dumps(summary, indent=2) + "\n")
    from turbo.plots import case_c as plot_case_c

    plot_case_c(points, reference, folder / "case_c.png")
    write_text_atomic(folder / "case_c.md", "\n".join(render(points, goals, summary)))
    return points, goals, summary, render(points, goals, summary, figure=f"{folder.name}/case_c.png")
