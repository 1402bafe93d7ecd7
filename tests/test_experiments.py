"""The reproduction pipeline: configs, evaluation summaries, sweeps on a process pool and Ray,
and a tiny `turbo reproduce` end to end through the CLI."""

from __future__ import annotations

import pathlib
from fractions import Fraction

import numpy as np
import polars as pl
import pytest
from click.testing import CliRunner
from conftest import tiny_config
from turbo import summary as schema
from turbo.cli import main
from turbo.errors import ConfigError
from turbo.experiments.config import load_config
from turbo.experiments.evaluate import evaluate_policy, make_spec
from turbo.experiments.reproduce import evaluate_task, rosco_installed
from turbo.experiments.sweep import Task, run_tasks
from turbo.plant import rollout


def tiny(tmp_path: pathlib.Path, case: str) -> pathlib.Path:
    return tiny_config(tmp_path, case, sweep=case == "B")


def test_shipped_configs_hold_the_seeds_settings() -> None:
    for name, case in (("case_a", "A"), ("case_b", "B"), ("case_b_fatigue", "B")):
        cfg = load_config(name)
        assert cfg.case == case and cfg.env["episode_steps"] == 4000 and cfg.env["dt_s"] == 0.025
        assert cfg.env["wind_mean_m_s"] == 10.5 and cfg.env["noise_sigma_m_s"] == 0.1
        assert cfg.bo.episodes == 40 and cfg.ddpg["total_episodes"] == 40
        assert len(cfg.train_seeds) == 5 and not set(cfg.train_seeds) & set(cfg.eval_seeds)
    assert load_config("case_b").env["aero"] == "bem" and load_config("case_b").sweep_load_weight


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("weight_overspeed = -1.0", "weight_overspeed = -1 is out of range"),
        ("weight_tsr = -0.5", "weight_tsr = -0.5 is out of range"),
        ("trip_speed_rad_s = 1.0", "trip speed .max_rotor_speed_rad_s. = 1 is out of range: above the rated"),
        ("wind_mean = 9.0", "renamed with their units: wind_mean -> wind_mean_m_s"),
        ('loads = "tower"', "loads must be 'thrust', 'blade', 'thrust_rate' or 'tower_rate'"),
        ("tsr_weight = 1.0", "unknown key in \\[env\\] \\(did you mean 'weight_tsr'\\?\\)"),
        ("trip_penalty = nan", "must be finite, got nan"),
    ],
)
def test_bad_env_values_name_the_file_and_the_key(tmp_path: pathlib.Path, line: str, message: str) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(f'version = 1\n[env]\ncase = "A"\n{line}\n[seeds]\ntrain = [0]\nevaluate = [9]\n')
    with pytest.raises(ConfigError, match=f"{bad}(:4)?: \\[env\\]( \\w+)?: .*{message}"):
        load_config(bad)


def test_bad_configs(tmp_path: pathlib.Path) -> None:
    with pytest.raises(ConfigError, match="no experiment config"):
        load_config("case_z")
    bad = tmp_path / "bad.toml"
    bad.write_text('version = 1\n[env]\ncase = "A"\n[seeds]\ntrain = [0, 1]\nevaluate = [1]\n')
    with pytest.raises(ConfigError, match="also training seeds"):
        load_config(bad)
    bad.write_text("version = 2\n")
    with pytest.raises(ConfigError, match="version: must be 1"):
        load_config(bad)
    bad.write_text(
        'version = 1\n[env]\ncase = "A"\n[seeds]\ntrain = [0]\nevaluate = [9]\n[bo]\nepisods = 3\n'
    )
    with pytest.raises(ConfigError, match="episods: unknown key in \\[bo\\]"):
        load_config(bad)
    with pytest.raises(ConfigError, match="overlap"):
        load_config("case_a").with_seeds(1001)


def test_evaluation_summaries_agree_with_native_rollouts(tmp_path: pathlib.Path) -> None:
    # One summary implementation (Rust's) for every controller: the evaluation's summary of its
    # step logs equals the native rollout's summary of the same episodes, bit for bit.
    env = {"case": "A", "episode_steps": 400}
    summary = evaluate_task(env, "baseline", [7, 8], str(tmp_path / "b.parquet"))
    native, _ = rollout(make_spec(env), "baseline", [7, 8])
    assert summary.columns == list(schema.EVALUATION_COLUMNS)
    shared = [c for c in schema.COLUMNS if c not in schema.ROLLOUT_ONLY]
    assert summary.select(shared).equals(native.select(shared))
    assert native["eval_seed"].to_list() == summary["eval_seed"].to_list() == [7, 8]
    # Surface aerodynamics compute no in-plane loads: NaN in both.
    assert summary["mean_abs_fy_n"].is_nan().all() and native["mean_abs_fy_n"].is_nan().all()
    logs = pl.read_parquet(tmp_path / "b.parquet")
    assert logs.height == 800 and set(logs["eval_seed"].unique()) == {7, 8}
    # Reused step logs give the same summaries.
    assert evaluate_task(env, "baseline", [7, 8], str(tmp_path / "b.parquet")).equals(summary)


def test_no_control_holds_the_actuators() -> None:
    logs, summary = evaluate_policy(
        {"case": "A", "episode_steps": 50}, lambda o, f: np.zeros((o.shape[0], 2)), [3], label="none"
    )
    assert summary["pitch_travel_deg"][0] == 0.0 and summary["torque_travel_nm"][0] == 0.0
    assert logs["action_pitch"].abs().max() == 0.0


def test_process_pool_and_ray_run_tasks() -> None:
    tasks = [Task("fractions:Fraction", {"numerator": k, "denominator": 4}) for k in range(4)]
    want = [Fraction(k, 4) for k in range(4)]
    assert run_tasks(tasks, backend="process", max_workers=2) == want
    # The test install has the ray extra: a local Ray instance runs the same tasks.
    assert run_tasks(tasks, backend="ray") == want
    with pytest.raises(ConfigError, match="backend"):
        run_tasks(tasks, backend="dask")
    with pytest.raises(ConfigError, match="module:function"):
        run_tasks([Task("hypot")], backend="serial")


@pytest.mark.slow
def test_reproduce_end_to_end_and_resume(tmp_path: pathlib.Path) -> None:
    out = tmp_path / "out"
    args = [
        "reproduce",
        "--no-case-c",
        "--out",
        str(out),
        "--config",
        str(tiny(tmp_path, "A")),
        "--config",
        str(tiny(tmp_path, "B")),
        "--workers",
        "2",
    ]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    report = (out / "REPORT.md").read_text()
    for needle in (
        "Table A",
        "Table B",
        "beside the seed's own numbers",
        "What the seed leaves out",
        "Speed constraint",
        "What this run shows",
        "held-out evaluation winds",
        "figures/power_curve.png",
    ):
        assert needle in report, needle
    for fig in (
        "power_curve",
        "cp_contour",
        "tiny_A_state_plane",
        "tiny_B_loads",
        "tiny_A_learning",
        "tiny_B_pareto",
    ):
        assert (out / "figures" / f"{fig}.png").stat().st_size > 5000
    summaries = pl.read_parquet(out / "tiny_B" / "summaries.parquet")
    # ROSCO joins the PI where the rosco extra is installed (on the NREL-5MW deck's DISCON.IN).
    rosco = {"rosco"} if rosco_installed() else set()
    assert set(summaries["controller"]) == {"none", "baseline", "pi", "bo", "ddpg"} | rosco
    assert set(pl.read_parquet(out / "tiny_A" / "summaries.parquet")["controller"]) >= rosco
    # Rotor totals: the in-plane forces cancel under uniform inflow.
    assert (summaries["mean_abs_fy_n"] < 1e-6 * summaries["mean_abs_fx_n"]).all()
    # A rerun reuses every finished task, and `turbo report` rebuilds the report alone.
    stamp = (out / "tiny_A" / "eval" / "bo_0.parquet").stat().st_mtime_ns
    assert CliRunner().invoke(main, args).exit_code == 0
    assert (out / "tiny_A" / "eval" / "bo_0.parquet").stat().st_mtime_ns == stamp
    (out / "REPORT.md").unlink()
    assert CliRunner().invoke(main, ["report", "--out", str(out)]).exit_code == 0
    assert (out / "REPORT.md").exists()


def test_cli_exit_codes(tmp_path: pathlib.Path) -> None:
    runner = CliRunner()
    assert runner.invoke(main, ["reproduce", "--config", "case_z", "--out", str(tmp_path)]).exit_code == 2
    # Evaluation winds that DDPG would train on are refused before any run starts.
    clash = tmp_path / "clash.toml"
    clash.write_text(tiny(tmp_path, "A").read_text().replace("evaluate = [500]", "evaluate = [100001]", 1))
    r = runner.invoke(main, ["reproduce", "--config", str(clash), "--out", str(tmp_path / "c")])
    assert r.exit_code == 2 and "are training winds of seed 0" in r.output
    with pytest.raises(ConfigError, match="unknown controller"):
        evaluate_task({"case": "A", "episode_steps": 10}, "mpc", [1], str(tmp_path / "x.parquet"))
    assert runner.invoke(main, ["report", "--out", str(tmp_path / "nothing")]).exit_code == 2
    r = runner.invoke(main, ["wind", "--seed", "3", "--csv", str(tmp_path / "w.csv")])
    assert r.exit_code == 0 and "TI" in r.output and (tmp_path / "w.csv").exists()
    assert runner.invoke(main, ["wind", "--duration", "-1"]).exit_code == 2
    r = runner.invoke(main, ["evaluate", "pi", "--seed", "5", "--log", str(tmp_path / "pi.parquet")])
    assert r.exit_code == 0 and "capture_fraction" in r.output
    assert runner.invoke(main, ["evaluate", "linear"]).exit_code == 2
    for command in ("reproduce", "train", "evaluate", "surface", "wind", "report", "plot"):
        assert runner.invoke(main, [command, "--help"]).exit_code == 0
