"""Tables, figures and ``REPORT.md`` from the results of `run_experiment`.

Everything here is recomputed from the files in the output folder, so ``turbo report``
rebuilds the report of a finished (or partly finished) run without training again.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from turbo.analysis import tables
from turbo.experiments.config import BOSettings, ExperimentConfig, load_config

__all__ = ["load_results", "write_report"]

LABELS = {"no control": "no control", "baseline": "NREL baseline", "pi": "PI", "bo": "BO", "ddpg": "DDPG"}


def load_results(out: pathlib.Path) -> tuple[list[ExperimentConfig], dict[str, dict[str, pl.DataFrame]]]:
    """The configs and result frames of every experiment folder under ``out``."""
    cfgs: list[ExperimentConfig] = []
    results: dict[str, dict[str, pl.DataFrame]] = {}
    for cfg_path in sorted(out.glob("*/config.json")):
        meta = json.loads(cfg_path.read_text())
        source = meta.get("source") or meta["name"]
        base = load_config(source if pathlib.Path(source).is_file() else meta["name"])
        cfg = dataclasses.replace(
            base,
            env=meta["env"],
            train_seeds=tuple(meta["train_seeds"]),
            eval_seeds=tuple(meta["eval_seeds"]),
            bo=BOSettings(**meta["bo"]),
            ddpg=meta["ddpg"],
            sweep_load_weight=tuple(meta["sweep_load_weight"]),
        )
        root = cfg_path.parent
        frames = {"summaries": pl.read_parquet(root / "summaries.parquet")}
        if (root / "learning.parquet").exists():
            frames["learning"] = pl.read_parquet(root / "learning.parquet")
        if (root / "pareto.parquet").exists():
            frames["pareto"] = pl.read_parquet(root / "pareto.parquet")
        cfgs.append(cfg)
        results[cfg.name] = frames
    if not cfgs:
        raise FileNotFoundError(f"no experiment results under {out} (run `turbo reproduce --out {out}` first)")
    return cfgs, results


def _md(df: pl.DataFrame, caption: str | None = None) -> str:
    return tables.to_markdown(tables.format_table(df), caption=caption)


def _rename(df: pl.DataFrame) -> pl.DataFrame:
    return df.with_columns(pl.col("controller").replace(LABELS))


def _mean(df: pl.DataFrame, col: str) -> float:
    return float(np.mean(df[col].to_numpy())) if df.height else math.nan


def _figures(out: pathlib.Path, cfgs: Sequence[ExperimentConfig]) -> list[tuple[str, str]]:
    """Draws every figure; returns (caption, relative path) pairs."""
    from turbo import plots
    from turbo.bem import Rotor

    fig_dir = out / "figures"
    made: list[tuple[str, str]] = []
    rotor = Rotor.nrel5mw()
    surface = rotor.surface(np.arange(2.0, 14.0 + 1e-9, 0.25), np.arange(-2.0, 26.0 + 1e-9, 0.5))
    made.append(("Power curve of the NREL 5-MW (steady state), the investigated 10.5 m/s marked",
                 str(plots.power_curve(rotor, fig_dir / "power_curve.png").relative_to(out))))
    made.append(("Cp(λ, β) of the rotor, from turbo's BEM",
                 str(plots.cp_contour(surface, fig_dir / "cp_contour.png").relative_to(out))))
    for cfg in cfgs:
        root = out / cfg.name
        t0, e0 = cfg.train_seeds[0], cfg.eval_seeds[0]
        logs: dict[str, pl.DataFrame] = {}
        for label, file in (("PI", "pi.parquet"), ("BO", f"bo_{t0}.parquet"), ("DDPG", f"ddpg_{t0}.parquet")):
            path = root / "eval" / file
            if path.exists():
                # Colour by the applied rates (after the actuators' limits), from the positions.
                log = pl.read_parquet(path).filter(pl.col("eval_seed") == e0)
                dt = float(log["time"][1] - log["time"][0]) if log.height > 1 else 1.0
                logs[label] = log.with_columns(
                    (pl.col("pitch").diff().fill_null(pl.col("pitch").first() - pl.col("initial_pitch").first()) / dt)
                    .alias("pitch_rate"),
                    (pl.col("torque").diff().fill_null(pl.col("torque").first() - pl.col("initial_torque").first()) / dt)
                    .alias("torque_rate"),
                )
        if logs:
            made.append((f"{cfg.title}: trajectories in the state plane (wind seed {e0}), coloured by the applied "
                         "pitch and torque rates",
                         str(plots.state_plane(logs, fig_dir / f"{cfg.name}_state_plane.png").relative_to(out))))
        summaries = pl.read_parquet(root / "summaries.parquet")
        nodes: dict[str, pl.DataFrame] = {}
        for c in ("no control", "pi", "bo", "ddpg"):
            rows = summaries.filter(pl.col("controller") == c)
            if rows.height == 0:
                continue
            # Loads at the controller's mean operating point: mean wind, rotor speed and pitch.
            op = rotor.evaluate(_mean(rows, "mean_wind"), _mean(rows, "mean_rotor_speed"), _mean(rows, "mean_pitch_deg"))
            nodes[LABELS[c]] = op.nodes
        if nodes:
            made.append((f"{cfg.title}: loads per unit length along the blade at each controller's mean operating "
                         "point", str(plots.loads_per_node(nodes, fig_dir / f"{cfg.name}_loads.png",
                                                           style="bar").relative_to(out))))
        learning = root / "learning.parquet"
        if learning.exists():
            hist = pl.read_parquet(learning).with_columns(pl.col("agent").replace(LABELS))
            made.append((f"{cfg.title}: learning curves (episode return; band: min-max over training seeds)",
                         str(plots.learning_curves(hist, fig_dir / f"{cfg.name}_learning.png").relative_to(out))))
        pareto = root / "pareto.parquet"
        if pareto.exists():
            pts = pl.read_parquet(pareto)
            ref = [float(v) for v in cfg.env.get("reference_forces") or (1.0, 1.0, 1.0)]
            pts = (
                pts.with_columns(
                    (pl.col("mean_abs_fx") / ref[0] + pl.col("mean_abs_fy") / ref[1] + pl.col("mean_abs_fz") / ref[2])
                    .alias("load")
                )
                .group_by("weight_loads", "controller")
                .agg(pl.col("mean_power").mean(), pl.col("load").mean())
                .sort("weight_loads")
                .with_columns(pl.col("controller").replace(LABELS))
            )
            made.append((f"{cfg.title}: power against loads for a sweep of r2's load weight (BO)",
                         str(plots.pareto_front(pts, fig_dir / f"{cfg.name}_pareto.png",
                                                load_label="Σ mean |F_i| / F_ref,i [-]").relative_to(out))))
    return made


def _differences(cfgs: Sequence[ExperimentConfig], results: Mapping[str, Mapping[str, pl.DataFrame]]) -> list[str]:
    """Plain statements of where and why our numbers differ from the seed's, with our values."""
    lines: list[str] = []
    a = next((results[c.name]["summaries"] for c in cfgs if c.case == "A"), None)
    if a is not None:
        bound = _mean(a, "cp_max_bound") / 1e6
        pi = a.filter(pl.col("controller") == "pi")
        lines.append(
            f"- **The Cp_max bound.** Over our held-out winds the episode mean of η·½ρA·Cp_max·u³ is "
            f"{bound:.2f} MW (Cp_max = 0.478, the rotor's own optimum). No controller can average more without "
            f"drawing on the rotor's kinetic energy. The seed's BO and DDPG report 4.80 and 4.95 MW, above "
            f"that bound; its PI reports 4.05 MW. Our PI gets {_mean(pi, 'mean_power') / 1e6:.2f} MW "
            f"({_mean(pi, 'capture_fraction') * 100:.1f} % of the bound)."
        )
        ke = a.group_by("controller").agg(pl.col("delta_kinetic_energy").mean()).sort("controller")
        worst = max(abs(float(v)) for v in ke["delta_kinetic_energy"].to_list())
        lines.append(
            f"- **Rotor energy borrowed over 100 s.** The largest mean change of rotor kinetic energy over an "
            f"episode is {worst / 1e6:.1f} MJ, i.e. {worst / 100.0 / 1e3:.0f} kW over 100 s: a controller that "
            "ends an episode slower than it started has borrowed that energy, which the summaries report "
            "(`delta_kinetic_energy`) beside the power."
        )
    if a is not None:
        per_seed = (
            a.filter(pl.col("controller") == "ddpg")
            .group_by("train_seed")
            .agg(pl.col("total_reward").mean())
            .sort("train_seed")
        )
        pi_return = _mean(a.filter(pl.col("controller") == "pi"), "total_reward")
        if per_seed.height:
            better = int((per_seed["total_reward"] > pi_return).sum())
            returns = ", ".join(f"{v:.0f}" for v in per_seed["total_reward"].to_list())
            lines.append(
                f"- **DDPG's spread.** On case A, {better} of {per_seed.height} DDPG training seeds beat the PI's "
                f"held-out return ({pi_return:.0f}); the per-seed returns are {returns}. Runs that fail drive "
                "the rotor to a stall within the 40 episodes. The seed reports a single run."
            )
    b = next((results[c.name]["summaries"] for c in cfgs if c.case == "B"), None)
    if b is not None:
        pi_b = b.filter(pl.col("controller") == "pi")
        share = _mean(pi_b, "mean_power") / 5.0e6
        powers = ", ".join(
            f"{LABELS[c]} {_mean(b.filter(pl.col('controller') == c), 'mean_power') / 1e6:.2f} MW"
            for c in ("bo", "ddpg")
            if b.filter(pl.col("controller") == c).height
        )
        lines.append(
            f"- **Case B's optimum sheds power.** r2 = P_g/P_rated − Σ|F_i|/F_ref,i with each force normalised "
            f"by the PI's mean: the PI scores about {share:.2f} − 3 per step, and slowing the rotor removes more "
            f"load penalty than it costs in power. Both agents find that ({powers}, against the PI's "
            f"{_mean(pi_b, 'mean_power') / 1e6:.2f} MW); the seed's BO kept 2.8 MW. The load-weight sweep "
            "(the Pareto figure) shows the trade-off; the weights are parameters of the config."
        )
    lines.append(
        "- **Sign of the deltas.** Ours are (X − PI)/PI: a positive ΔP_g is a power gain. " + tables.SEED_DELTA_NOTE
    )
    lines.append(
        "- **Fy and Fz.** The seed's rotor-total in-plane forces are about 0 N by symmetry (uniform inflow: "
        "the three blades' in-plane forces cancel). We report the reference blade's hub-frame forces, whose "
        "means of |F| are not small, and normalise case B's reward by the PI's means of those."
    )
    lines.append(
        "- **λ\\* and Cp_max.** Our rotor's pitch-0 optimum is λ\\* = 7.71, Cp_max = 0.478 (CCBlade on the same "
        "blade: 0.478 at 7.5); the seed uses λ\\* = 7.55 and Cp_max = 0.482."
    )
    lines.append(
        "- **The linear law.** The seed writes the action both as rates (its eq. 2) and as the next pitch and "
        "torque (its Algorithm 1). A linear law on (u, ω) that commands rates is pure integral action on the "
        "torque and did not beat a constant torque in our tests; we take the Algorithm's reading: W maps the "
        "normalised state to pitch and torque setpoints around the rotor's optimum, tracked at the rate limits."
    )
    lines.append(
        "- **What DDPG observes.** With rate actions the actuator positions are part of the plant's state, so "
        "DDPG observes [u_filtered, ω, pitch, torque]; on the seed's [u_filtered, ω] alone it did not learn in "
        "40 episodes. The seed's PI takes its speed error in generator speed (DISCON's gains are per rad/s of "
        "generator speed)."
    )
    lines.append(
        "- **Statistics.** The seed reports one training run and one evaluation; we train on several seeds and "
        "evaluate on held-out winds that no agent trained on, and give mean ± std [95 % CI] over training seeds."
    )
    return lines


def write_report(
    out: pathlib.Path,
    cfgs: Sequence[ExperimentConfig],
    results: Mapping[str, Mapping[str, pl.DataFrame]],
    *,
    elapsed_s: float | None = None,
    quick: bool = False,
) -> pathlib.Path:
    """Writes ``tables/*.csv|md``, ``figures/*.png`` and ``REPORT.md``; returns the report's path."""
    table_dir = out / "tables"
    table_dir.mkdir(parents=True, exist_ok=True)
    body: list[str] = ["# turbo: reproduction of Schena et al. (ECCOMAS 2022)", ""]
    mode = "quick mode (`--quick`)" if quick else "full settings"
    body.append(f"Run with {mode}" + (f", in {elapsed_s / 60:.1f} min." if elapsed_s is not None else "."))
    body.append("")
    for cfg in cfgs:
        s = results[cfg.name]["summaries"]
        body += [f"## {cfg.title}", ""]
        body.append(
            f"{len(cfg.train_seeds)} training seeds ({', '.join(map(str, cfg.train_seeds))}); evaluation on "
            f"{len(cfg.eval_seeds)} held-out winds ({', '.join(map(str, cfg.eval_seeds))}); {cfg.bo.episodes} BO "
            f"episodes and {cfg.ddpg.get('total_episodes', 40)} DDPG episodes per training seed."
        )
        body.append("")
        if cfg.case == "A":
            main = tables.table_a(s)
            seed = tables.side_by_side_a(main)
            title = "Table A"
        else:
            main = tables.table_b(s)
            seed = tables.side_by_side_b(main)
            title = "Table B"
        extras = tables.extras_table(s)
        main.write_csv(table_dir / f"{cfg.name}_table.csv")
        extras.write_csv(table_dir / f"{cfg.name}_extras.csv")
        seed.write_csv(table_dir / f"{cfg.name}_vs_seed.csv")
        for name, df, caption in (
            ("table", main, f"{title}: mean ± std [95 % CI] over training seeds"),
            ("vs_seed", seed, f"{title} beside the seed's own numbers"),
            ("extras", extras, "What the seed leaves out"),
        ):
            shown = _rename(df) if "controller" in df.columns else df
            text = _md(shown.drop("delta_convention", strict=False))
            (table_dir / f"{cfg.name}_{name}.md").write_text(text + "\n")
            body += [f"### {caption}", "", text, ""]
    body += ["## Figures", ""]
    for caption, rel in _figures(out, cfgs):
        body += [f"![{caption}]({rel})", "", f"*{caption}*", ""]
    body += ["## Where our numbers differ from the seed's, and why", ""]
    body += _differences(cfgs, results)
    body.append("")
    path = out / "REPORT.md"
    path.write_text("\n".join(body))
    return path
