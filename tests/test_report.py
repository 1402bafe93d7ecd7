"""REPORT.md is written from the results: synthetic results in, text that follows them out.

The results here are made by hand with the schema `turbo reproduce` writes (one summary row per
evaluation episode, the learning history, case B's Pareto sweep, the step logs), so the tests
need no training run. They perturb the results and check that the discussion changes with them,
and that no sentence of the discussion stays the same when the results change.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import re

import numpy as np
import polars as pl
import pytest
from turbo.experiments.config import ExperimentConfig, load_config
from turbo.experiments.report import CaseConstants, discussion, episode_mean_nodes, load_results, write_report

RATED = 1.2671
EVAL = (1000, 1001, 1002, 1003)
TRAIN = (0, 1, 2)


def constants(**changes: object) -> CaseConstants:
    k = CaseConstants(
        tsr_opt=7.71,
        cp_max=0.478,
        dt_s=0.025,
        episode_steps=4000,
        rated_rotor_speed_rad_s=RATED,
        trip_rotor_speed_rad_s=1.2 * RATED,
        rated_power_w=5e6,
        generator_efficiency=0.944,
        aero="surface",
    )
    return dataclasses.replace(k, **changes)  # type: ignore[arg-type]


# Per controller: power MW, tsr, mean omega, max omega, min omega, time above 1.1 rated, pitch deg, |Fx| kN.
PROFILE = {
    "none": (3.6, 8.6, 1.38, 1.50, 1.20, 40.0, 0.0, 330.0),
    "baseline": (4.00, 7.40, 1.21, 1.33, 1.05, 2.0, 0.3, 300.0),
    "pi": (3.95, 7.30, 1.20, 1.32, 1.04, 1.5, 0.5, 295.0),
    "bo": (4.05, 7.60, 1.23, 1.31, 1.06, 1.0, 0.6, 290.0),
    "ddpg": (4.10, 7.70, 1.25, 1.36, 1.00, 4.0, 0.4, 305.0),
}


def summaries(*, shift: float = 0.0, steps: int = 4000, seeds: tuple[int, ...] = TRAIN) -> pl.DataFrame:
    """One row per (controller, training seed, wind); ``shift`` moves every number a little."""
    rows = []
    for c, (p, tsr, w, wmax, wmin, t11, pitch, fx) in PROFILE.items():
        for t in seeds if c in ("bo", "ddpg") else (None,):
            for j, e in enumerate(EVAL):
                d = 0.01 * j + (0.02 * t if t is not None else 0.0) + shift
                power = (p + d) * 1e6
                bound = (4.24 + 0.05 * j + shift) * 1e6
                rows.append(
                    {
                        "controller": c,
                        "train_seed": t,
                        "eval_seed": e,
                        "steps": steps,
                        "total_reward": -400.0 + 100 * (p + d) + (10 * shift),
                        "mean_power_w": power,
                        "mean_wind_m_s": 10.3 + 0.1 * j + shift,
                        "wind_ti": 0.15 + 0.01 * j + shift / 10,
                        "mean_tsr": tsr + d,
                        "mean_rotor_speed_rad_s": w + d / 10,
                        "min_rotor_speed_rad_s": wmin + d / 10,
                        "max_rotor_speed_rad_s": wmax + d / 10,
                        "time_above_rated_s": 3 * t11 + 1 + 10 * d,
                        "time_above_1p1_rated_s": t11 + 10 * d,
                        "tripped": False,
                        "mean_pitch_deg": pitch + d,
                        "mean_torque_nm": 4.0e4,
                        "cp_max_bound_w": bound,
                        "capture_fraction": power / bound,
                        "delta_kinetic_energy_j": (-1.0 - 3 * d) * 1e6,
                        "overspeed_steps": 0,
                        "overpower_steps": 0,
                        "pitch_saturated_steps": 0,
                        "torque_saturated_steps": 3,
                        "pitch_travel_deg": 10.0,
                        "torque_travel_nm": 2e4,
                        "mean_thrust_n": (fx + 10 * d) * 1e3,
                        "mean_flap_moment_nm": math.nan,
                        "flap_del_nm": math.nan,
                        "mean_abs_fx_n": (fx + 10 * d) * 1e3,
                        "mean_abs_fy_n": 0.05 + d / 100,
                        "mean_abs_fz_n": 0.03 + d / 100,
                        "mean_abs_my_nm": math.nan,
                        "mean_abs_mz_nm": math.nan,
                        "mean_abs_fx_rate_n_s": 1e4,
                    }
                )
    return pl.DataFrame(rows, schema_overrides={"train_seed": pl.Int64})


def learning(*, shift: float = 0.0, seeds: tuple[int, ...] = TRAIN) -> pl.DataFrame:
    rows = [
        {
            "agent": a,
            "train_seed": t,
            "episode": ep,
            "return": -300.0 + 5 * ep + 3 * t + 20 * shift + (k * 7),
            "wind_seed": 10_000 + 100 * t + ep + int(100 * shift),
        }
        for k, a in enumerate(("bo", "ddpg"))
        for t in seeds
        for ep in range(12)
    ]
    return pl.DataFrame(rows)


def pareto(*, shift: float = 0.0) -> pl.DataFrame:
    base = summaries(shift=shift).filter(pl.col("controller") == "bo")
    frames = []
    for k, w in enumerate((0.0, 0.03, 0.1, 0.3, 1.0, 3.0)):
        frames.append(
            base.with_columns(
                weight_loads=pl.lit(w),
                mean_power_w=pl.col("mean_power_w") * (1 - 0.08 * k - shift / 10),
                mean_abs_fx_n=pl.col("mean_abs_fx_n") * (1 - 0.12 * k + 0.005 * k * k),
            )
        )
    return pl.concat(frames)


def results(case: str, **kw: float) -> dict[str, pl.DataFrame]:
    frames = {"summaries": summaries(**kw), "learning": learning(**kw)}  # type: ignore[arg-type]
    if case == "B":
        frames["pareto"] = pareto(**kw)
    return frames


def config(name: str, *, train: tuple[int, ...] = TRAIN) -> ExperimentConfig:
    """A config of the shipped shape, built here (the shipped TOML files change on their own)."""
    case = name[-1].upper()
    env = {"case": case, "aero": "bem" if case == "B" else "surface", "episode_steps": 4000, "dt_s": 0.025}
    return ExperimentConfig(
        name=name,
        title=f"Test case {case}",
        env=env,
        train_seeds=train,
        eval_seeds=EVAL,
        ddpg={"total_episodes": 12, "observe": ["pitch", "torque"]},
    )


MINIMAL_TOML = """version = 1
name = "case_b"
title = "Test case B"
[env]
case = "B"
aero = "bem"
[seeds]
train = [0, 1, 2]
evaluate = [1000, 1001, 1002, 1003]
"""


def bullets(lines: list[str]) -> dict[str, str]:
    out = {}
    for line in lines:
        m = re.match(r"- \*\*(.+?)\*\*", line)
        assert m, line
        out[m.group(1)] = line
    return out


def text_a(frames: dict[str, pl.DataFrame], k: CaseConstants | None = None) -> dict[str, str]:
    return bullets(discussion("A", frames, k or constants()))


# ---------------------------------------------------------------------------------------------


def test_report_from_synthetic_results(tmp_path: pathlib.Path) -> None:
    cfgs = [config("case_a"), config("case_b")]
    res = {"case_a": results("A"), "case_b": results("B")}
    k = {"case_a": constants(), "case_b": constants(aero="bem")}
    path = write_report(tmp_path, cfgs, res, elapsed_s=90.0, constants=k, figures=False)
    text = path.read_text()
    for heading in (
        "Table A",
        "Table B",
        "Speed constraint",
        "beside the seed",
        "Agents over training seeds",
        "Wind-to-wind spread",
        "held-out evaluation winds",
        "What this run shows",
    ):
        assert heading in text
    assert "nan" not in text.lower().replace("nancy", "")
    assert "electrical** (η = 0.944" in text and "λ* = 7.71" in text
    # Readable beside-the-seed table: one row per quantity, seed | ours | difference.
    md = (tmp_path / "tables" / "case_a_vs_seed.md").read_text().splitlines()
    assert md[0] == "| controller | quantity | seed | ours (mean [95 % CI]) | ours − seed |"
    assert any(row.startswith("| BO | ⟨P_g⟩ [MW] | 4.80 | 4.08 [4.04, 4.13] | -0.71 |") for row in md)
    # Loads that the surface aerodynamics does not compute read as such, never 0.
    extras = (tmp_path / "tables" / "case_a_extras.md").read_text()
    assert "not computed (surface aerodynamics)" in extras and "0.000" not in extras
    # The speed table covers every controller.
    speed = (tmp_path / "tables" / "case_a_speed.md").read_text()
    for name in ("no control", "NREL baseline", "PI", "BO", "DDPG"):
        assert f"| {name} |" in speed
    assert "| 0 of 12 |" in speed  # trips of BO's 3 seeds x 4 winds
    assert (tmp_path / "tables" / "case_b_table.csv").exists()


def test_the_text_follows_the_results() -> None:
    frames = results("A")
    base = text_a(frames)
    s = frames["summaries"]

    # BO's power above the Cp_max bound.
    above = s.with_columns(
        pl.when(pl.col("controller") == "bo")
        .then(pl.col("cp_max_bound_w") * 1.05)
        .otherwise(pl.col("mean_power_w"))
        .alias("mean_power_w")
    )
    bound = text_a({**frames, "summaries": above})["The Cp_max bound."]
    assert "BO exceeds it by" in bound and "BO exceeds" not in base["The Cp_max bound."]
    assert "No controller exceeds the bound." in base["The Cp_max bound."]

    # DDPG stalls on one training seed.
    stall = s.with_columns(
        pl.when(
            (pl.col("controller") == "ddpg") & (pl.col("train_seed") == 1) & (pl.col("eval_seed") == 1002)
        )
        .then(0.5)
        .otherwise(pl.col("min_rotor_speed_rad_s"))
        .alias("min_rotor_speed_rad_s")
    )
    t = text_a({**frames, "summaries": stall})["Stalls and trips."]
    assert "Stalled: DDPG in 1 of 12 episodes, training seed 1" in t
    assert "No episode stalled or tripped." in base["Stalls and trips."]
    assert "0.500 rad/s (DDPG)" in t

    # A trip.
    trip = s.with_columns(
        pl.when((pl.col("controller") == "none") & (pl.col("eval_seed") == 1000))
        .then(True)
        .otherwise(pl.col("tripped"))
        .alias("tripped"),
        pl.when((pl.col("controller") == "none") & (pl.col("eval_seed") == 1000))
        .then(1200)
        .otherwise(pl.col("steps"))
        .alias("steps"),
    )
    tt = text_a({**frames, "summaries": trip})
    assert "Tripped: no control in 1 of 4 episodes" in tt["Stalls and trips."]
    assert "1 of 36 episodes ended early, the shortest after 30 s" in tt["Episodes and winds."]

    # Episode length and lambda* come from the data and the plant.
    short = text_a({**frames, "summaries": s.with_columns(steps=pl.lit(2000))})["Episodes and winds."]
    assert (
        "runs 50 s (2000 steps of 0.025 s)" in short
        and "runs 100 s (4000 steps" in base["Episodes and winds."]
    )
    assert "λ* = 7.40" in text_a(frames, constants(tsr_opt=7.40))["Tip-speed ratio."]
    assert "0.09 below λ*" in text_a(frames, constants(tsr_opt=7.40))["Tip-speed ratio."]  # PI's mean λ 7.315

    # The like-for-like rule: BO inside the baseline's envelope, DDPG outside it.
    assert "Within that envelope: PI and BO." in base["Speed envelope."]
    assert (
        "Outside it (†): no control" in base["Speed envelope."]
        and "DDPG (4.4 s per episode above 1.1 × rated" in base["Speed envelope."]
    )
    gains = base["Gains over the PI"]
    assert re.search(r"Like for like: NREL baseline \(.*\) and BO \(ΔP_g \+[0-9.]+ %", gains)
    assert re.search(
        r"Not like for like: DDPG \(ΔP_g \+[0-9.]+ %.*\) † exceeds the baseline's speed envelope", gains
    )
    # BO over 1.1 x rated for 10 s an episode loses its like-for-like gain; a higher peak alone
    # would not.
    fast = s.with_columns(
        pl.when(pl.col("controller") == "bo")
        .then(10.0)
        .otherwise(pl.col("time_above_1p1_rated_s"))
        .alias("time_above_1p1_rated_s")
    )
    peak = s.with_columns(
        pl.when(pl.col("controller") == "bo")
        .then(1.40)
        .otherwise(pl.col("max_rotor_speed_rad_s"))
        .alias("max_rotor_speed_rad_s")
    )
    assert "Not like for like: BO" not in text_a({**frames, "summaries": peak})["Gains over the PI"]
    g = text_a({**frames, "summaries": fast})["Gains over the PI"]
    like, unlike = g.split("Not like for like")
    assert "BO (ΔP_g" not in like and "BO (ΔP_g" in unlike
    claims = text_a({**frames, "summaries": fast})["The seed's claims."]
    assert "the claim holds only outside the baseline's speed envelope" in claims
    assert "The seed's BO gains +18.5 % power over its PI" in base["The seed's claims."]
    assert "holds like for like" in base["The seed's claims."]

    # Seeds that beat the PI.
    assert "3 of 3 seeds beat the PI's held-out mean return" in base["BO over 3 training seeds."]
    weak = s.with_columns(
        pl.when((pl.col("controller") == "bo") & (pl.col("train_seed") > 0))
        .then(-1000.0)
        .otherwise(pl.col("total_reward"))
        .alias("total_reward")
    )
    assert "1 of 3 seeds beat" in text_a({**frames, "summaries": weak})["BO over 3 training seeds."]


def test_case_b_says_how_each_agent_sheds_load() -> None:
    frames = results("B")
    s = frames["summaries"]
    k = constants(aero="bem")
    pitched = s.with_columns(
        pl.when(pl.col("controller") == "bo")
        .then(7.0)
        .otherwise(pl.col("mean_pitch_deg"))
        .alias("mean_pitch_deg"),
        pl.when(pl.col("controller") == "bo")
        .then(pl.col("mean_abs_fx_n") * 0.3)
        .otherwise(pl.col("mean_abs_fx_n"))
        .alias("mean_abs_fx_n"),
        pl.when(pl.col("controller") == "bo")
        .then(2.2e6)
        .otherwise(pl.col("mean_power_w"))
        .alias("mean_power_w"),
    )
    t = bullets(discussion("B", {**frames, "summaries": pitched}, k))
    assert (
        "It sheds thrust (|F_x| -" in t["How BO sheds load."]
        and "by pitching: mean pitch 7.0°" in t["How BO sheds load."]
    )
    slowed = s.with_columns(
        pl.when(pl.col("controller") == "bo")
        .then(1.0)
        .otherwise(pl.col("mean_rotor_speed_rad_s"))
        .alias("mean_rotor_speed_rad_s"),
        pl.when(pl.col("controller") == "bo")
        .then(pl.col("mean_abs_fx_n") * 0.5)
        .otherwise(pl.col("mean_abs_fx_n"))
        .alias("mean_abs_fx_n"),
    )
    t2 = bullets(discussion("B", {**frames, "summaries": slowed}, k))
    assert (
        "by slowing the rotor:" in t2["How BO sheds load."]
        and "ω 1.000 against 1.201 rad/s" in t2["How BO sheds load."]
    )
    both = slowed.with_columns(
        pl.when(pl.col("controller") == "bo")
        .then(6.0)
        .otherwise(pl.col("mean_pitch_deg"))
        .alias("mean_pitch_deg")
    )
    assert (
        "by pitching and slowing the rotor"
        in bullets(discussion("B", {**frames, "summaries": both}, k))["How BO sheds load."]
    )
    base = bullets(discussion("B", frames, k))
    assert "does not shed thrust" in base["How DDPG sheds load."]
    assert "small beside the thrust" in base["In-plane rotor forces."]
    assert "interior" in base["Pareto front."] and "6 load weights" in base["Pareto front."]
    assert (
        "less load at a cost in power, as in the seed"
        in bullets(discussion("B", {**frames, "summaries": pitched}, k))["The seed's claims."]
    )


def test_no_discussion_sentence_is_a_literal() -> None:
    """Two different result sets: every bullet of the discussion differs between them."""
    for case in ("A", "B"):
        k = constants(aero="bem" if case == "B" else "surface")
        one = bullets(discussion(case, results(case), k))
        two = bullets(discussion(case, results(case, shift=0.13), k))
        assert one.keys() == two.keys() and len(one) >= 10
        same = [topic for topic in one if one[topic] == two[topic]]
        assert same == [], f"case {case}: bullets independent of the results: {same}"
        # Every bullet carries a number of this run.
        assert all(re.search(r"\d", line) for line in one.values())


def test_quick_mode_labels_intervals_as_not_meaningful(tmp_path: pathlib.Path) -> None:
    seeds = (0, 1)
    cfg = config("case_a", train=seeds)
    res = {"case_a": {"summaries": summaries(seeds=seeds), "learning": learning(seeds=seeds)}}
    text = write_report(
        tmp_path, [cfg], res, quick=True, constants={"case_a": constants()}, figures=False
    ).read_text()
    table = (tmp_path / "tables" / "case_a_table.md").read_text()
    bo = next(row for row in table.splitlines() if row.startswith("| BO"))
    assert "no meaningful CI" not in bo and "[" not in bo  # said once, not in every cell
    assert "no meaningful CI" not in text
    assert text.count("intervals over fewer than 3 training seeds are not meaningful and not shown") == 1


def write_step_logs(root: pathlib.Path, steps: int = 240) -> None:
    """Step logs in out/<name>/eval/<controller>[_<train_seed>].parquet."""
    ev = root / "eval"
    ev.mkdir(parents=True)
    t = np.arange(steps) * 0.025
    for c, (p, _, w, *_rest) in PROFILE.items():
        for seed in TRAIN if c in ("bo", "ddpg") else (None,):
            frames = []
            for e in EVAL[:2]:
                wind = 10.5 + 0.5 * np.sin(0.3 * t + e)
                frames.append(
                    pl.DataFrame(
                        {
                            "controller": c,
                            "train_seed": pl.Series([seed] * steps, dtype=pl.Int64),
                            "eval_seed": e,
                            "step": np.arange(steps),
                            "time": t,
                            "reward": -0.1,
                            "action_pitch": 0.0,
                            "action_torque": 0.0,
                            "power": p * 1e6 + 1e5 * np.sin(t),
                            "aero_power": p * 1.06e6,
                            "tsr": 7.5,
                            "rotor_speed": w + 0.02 * np.sin(t),
                            "pitch": np.radians(1.0 + np.sin(t)),
                            "torque": 4.0e4 + 1e3 * np.sin(t),
                            "thrust": 3.0e5,
                            "aero_torque": 4.0e6,
                            "flap_moment": 1e7,
                            "edge_moment": 1e6,
                            "fx": 3.0e5,
                            "fy": 0.0,
                            "fz": 0.0,
                            "my": 0.0,
                            "mz": 0.0,
                            "wind": wind,
                            "wind_filtered": wind - 0.1,
                            "pitch_saturated": 0.0,
                            "torque_saturated": 0.0,
                            "overspeed": 0.0,
                            "overpower": 0.0,
                            "invalid_action": 0.0,
                            "initial_rotor_speed": w,
                            "initial_pitch": np.radians(1.0),
                            "initial_torque": 4.0e4,
                        }
                    )
                )
            slug = c.replace(" ", "_") + ("" if seed is None else f"_{seed}")
            pl.concat(frames).write_parquet(ev / f"{slug}.parquet")


def test_figures_from_the_step_logs(tmp_path: pathlib.Path) -> None:
    cfgs = [config("case_a"), config("case_b")]
    for cfg in cfgs:
        write_step_logs(tmp_path / cfg.name)
    res = {"case_a": results("A"), "case_b": results("B")}
    k = {"case_a": constants(), "case_b": constants(aero="bem")}
    text = write_report(tmp_path, cfgs, res, constants=k).read_text()
    figs = sorted(p.name for p in (tmp_path / "figures").glob("*.png"))
    assert figs == sorted(
        [
            "power_curve.png",
            "cp_contour.png",
            "case_a_time_series.png",
            "case_a_state_plane.png",
            "case_a_learning.png",
            "case_b_time_series.png",
            "case_b_state_plane.png",
            "case_b_learning.png",
            "case_b_loads.png",
            "case_b_pareto.png",
        ]
    )  # no loads figure for the surface-aerodynamics case A
    for name in figs:
        assert f"(figures/{name})" in text
    assert "training returns (on training winds)" in text


def test_episode_mean_nodes_averages_the_bem_over_logged_steps(rotor: object) -> None:
    from turbo.bem import Rotor

    assert isinstance(rotor, Rotor)
    steps = np.arange(60)
    log = pl.DataFrame(
        {"step": steps, "wind": np.where(steps < 30, 9.0, 11.0), "rotor_speed": 1.1, "pitch": np.radians(2.0)}
    )
    nodes = episode_mean_nodes(rotor, log, every=20)  # steps 0, 20 at 9 m/s; 40 at 11 m/s
    a, b = rotor.evaluate(9.0, 1.1, 2.0).nodes, rotor.evaluate(11.0, 1.1, 2.0).nodes
    assert nodes["samples"][0] == 3
    assert nodes["np_n_m"].to_numpy() == pytest.approx(
        (2 * a["np_n_m"].to_numpy() + b["np_n_m"].to_numpy()) / 3
    )
    assert nodes["r_m"].to_list() == a["r_m"].to_list()


def test_load_results_round_trip_and_new_columns(tmp_path: pathlib.Path) -> None:
    toml = tmp_path / "my_case_b.toml"
    toml.write_text(MINIMAL_TOML)
    cfg = load_config(toml)
    root = tmp_path / cfg.name
    root.mkdir()
    frames = results("B")
    (root / "config.json").write_text(
        json.dumps(
            {
                "name": cfg.name,
                "source": cfg.source,
                "env": cfg.env,
                "train_seeds": list(TRAIN),
                "eval_seeds": list(EVAL),
                "bo": dataclasses.asdict(cfg.bo),
                "ddpg": cfg.ddpg,
                "sweep_load_weight": [0.0, 0.03, 0.1, 0.3, 1.0, 3.0],
                "something_new": 1,
            }
        )
    )
    frames["summaries"].with_columns(brand_new=pl.lit(1.0)).write_parquet(root / "summaries.parquet")
    frames["learning"].write_parquet(root / "learning.parquet")
    frames["pareto"].write_parquet(root / "pareto.parquet")
    cfgs, back = load_results(tmp_path)
    assert [c.name for c in cfgs] == ["case_b"] and cfgs[0].eval_seeds == EVAL
    assert set(back["case_b"]) == {"summaries", "learning", "pareto"}
    assert "brand_new" in back["case_b"]["summaries"].columns
    path = write_report(tmp_path, cfgs, back, constants={"case_b": constants(aero="bem")}, figures=False)
    assert "Pareto front." in path.read_text()


def test_the_ablation_table_comes_from_the_bench_files(tmp_path: pathlib.Path) -> None:
    from turbo.experiments.report import ablation_table

    assert ablation_table(tmp_path) is None
    (tmp_path / "ablation").mkdir()
    summary = {
        "case": "a",
        "label": "rate actions",
        "overrides": ['action="rate"'],
        "beats_pi": 1,
        "seeds": 3,
        "clopper_pearson_95": [0.008, 0.906],
        "margin_median": -12.4,
        "margin_iqr": [-20.0, 3.0],
        "eval_trips": 2,
        "eval_stalls": 1,
        "eval_episodes": 24,
        "train_wall_s_median": 41.2,
    }
    (tmp_path / "ablation" / "b.json").write_text(json.dumps({"summary": summary, "seeds": []}))
    table = ablation_table(tmp_path)
    assert table is not None and table.height == 1
    row = table.row(0, named=True)
    assert row["variant"] == "rate actions" and row["seeds beating the PI"] == "1 of 3 [0.01, 0.91]"
    assert row["margin, median [IQR]"] == "-12 [-20, +3]" and row["trips"] == "2 of 24"


def test_a_peak_just_above_the_baselines_prints_above_it() -> None:
    # ROSCO's 1.389418 against the baseline's 1.388721 rad/s (the full run): equal at 3 decimals.
    from turbo.experiments.report import _distinct_decimals

    assert _distinct_decimals(1.388721, [1.389418, 1.522065]) == 4
    assert _distinct_decimals(1.388721, [1.522065]) == 3
    assert _distinct_decimals(1.388721, [1.3887211]) == 6  # never more than 6
    assert _distinct_decimals(1.388721, [1.2, 1.3887]) == 3  # only values above it count


def test_setup_names_the_rosco_modes_switched_off(tmp_path: pathlib.Path) -> None:
    """A run whose DISCON.IN needed modes switched off (the BAR 10's flaps) says so, from its
    ``config.json``; a run without says nothing of it."""
    from turbo.experiments.report import _rosco_run, _setup, case_constants

    cfg = load_config("case_a")
    (tmp_path / "config.json").write_text(json.dumps({"rosco": True, "rosco_overrides": {"Flp_Mode": 0}}))
    ran, overrides = _rosco_run(tmp_path)
    assert ran is True and overrides == {"Flp_Mode": 0}
    lines = _setup(cfg, case_constants(cfg, rosco_installed=True, rosco_overrides=overrides))
    assert any("`Flp_Mode = 0` (flap control needs flaps" in line for line in lines), lines
    plain = _setup(
        cfg, case_constants(cfg, rosco_installed=True, rosco_overrides=_rosco_run(tmp_path / "x")[1])
    )
    assert not any("Flp_Mode" in line for line in plain)
