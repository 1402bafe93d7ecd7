"""Case C (`turbo.experiments.case_c`): the tower-feedback law, the baseline residual, the goal
table against hand counts, and a tiny case C end to end through `turbo reproduce`'s pieces."""

from __future__ import annotations

import dataclasses
import json
import pathlib

import numpy as np
import polars as pl
import pytest
from scipy.stats import binomtest
from turbo.controllers import NativePolicy, baseline
from turbo.errors import ConfigError, OutOfRangeError
from turbo.experiments.campaign import CampaignSettings, bin_runs
from turbo.experiments.case_c import CaseCSettings, goal_table, render, run_case_c
from turbo.experiments.reproduce import rosco_installed
from turbo.plant import BatchEnv, EnvSpec

STRUCTURAL = {"plant": "structural", "episode_steps": 400, "wind_mean_m_s": 16.0}


def test_tower_feedback_with_zero_gains_acts_as_the_baseline() -> None:
    spec = EnvSpec(**STRUCTURAL, channels=["pitch", "torque", "YawBrTAxp"])
    env = BatchEnv(spec, num_envs=2, seed=3)
    zero, base = NativePolicy(spec, "tower_feedback", 2, w=[0.0, 0.0, 0.1, 0.1]), baseline(spec, 2)
    damped = NativePolicy(spec, "tower_feedback", 2, w=[0.05, 0.0, 0.1, 0.1])
    obs = env.reset(seed=3)
    for p in (zero, base, damped):
        p.reset(obs)
    moved = False
    for _ in range(200):
        a = base.act(obs)
        np.testing.assert_array_equal(zero.act(obs), a)
        moved |= not np.array_equal(damped.act(obs), a)
        obs, *_ = env.step(a)
    assert moved  # the tower moves, so the feedback acts


def test_tower_feedback_needs_the_tower_top_acceleration() -> None:
    with pytest.raises(ConfigError, match="YawBrTAxp"):
        NativePolicy(
            EnvSpec(**STRUCTURAL, channels=["pitch", "torque"]), "tower_feedback", 1, w=[0.03, 0, 0.1, 0.1]
        )
    spec = EnvSpec(**STRUCTURAL, channels=["pitch", "torque", "YawBrTAxp"])
    with pytest.raises(ConfigError, match="corner and the limit >= 0"):
        NativePolicy(spec, "tower_feedback", 1, w=[0.03, 0, -0.1, 0.1])


def test_tower_feedback_damps_the_tower_and_its_sign_matters() -> None:
    """At 16 m/s on BEM full fields: pitching to feather while the tower moves downwind lowers the
    fore-aft DEL for almost no energy; the opposite sign raises it."""
    s = CampaignSettings(aero="bem", seeds_per_bin=1, duration_s=200.0)
    bin16 = list(s.bin_centres_m_s()).index(16.0)

    def play(controller: str, w: list[float] | None = None) -> dict[str, float]:
        row: dict[str, float] = bin_runs(s, controller, bin16, gains=w).row(0, named=True)
        return row

    base = play("baseline")
    damped = play("tower-feedback", [0.05, 0.0, 0.1, 0.0873])
    excited = play("tower-feedback", [-0.03, 0.0, 0.1, 0.0873])
    assert damped["tower_base_my_del_nm"] < 0.97 * base["tower_base_my_del_nm"]
    assert abs(damped["mean_power_w"] / base["mean_power_w"] - 1) < 0.002
    assert excited["tower_base_my_del_nm"] > 1.1 * base["tower_base_my_del_nm"]


def test_a_zero_baseline_residual_is_the_baseline() -> None:
    kw = {**STRUCTURAL, "channels": ["pitch", "torque"]}
    spec, residual = EnvSpec(**kw), EnvSpec(**kw, action="baseline_residual")
    assert residual.action == "baseline_residual" and residual.residual_scales == pytest.approx((2.0, 4000.0))
    a, b = BatchEnv(spec, num_envs=1, seed=5), BatchEnv(residual, num_envs=1, seed=5)
    obs_a, obs_b = a.reset(seed=5), b.reset(seed=5)
    policy = baseline(spec, 1)
    policy.reset(obs_a)
    for _ in range(300):
        obs_a, *_ = a.step(policy.act(obs_a))
        obs_b, *_ = b.step(np.zeros((1, 2)))
    np.testing.assert_allclose(obs_b, obs_a, rtol=1e-9)


def _points(rows: list[tuple[str, str, float | None, int | None, float, float]]) -> pl.DataFrame:
    return pl.DataFrame(
        [
            {
                "label": label,
                "kind": kind,
                "weight": weight,
                "train_seed": seed,
                "aep_mwh": aep,
                "lifetime_tower_base_my_del_nm": fa,
                "lifetime_shaft_torque_del_nm": 4e5,
                "max_rotor_speed_rad_s": 1.3,
            }
            for label, kind, weight, seed, aep, fa in rows
        ],
        schema_overrides={"weight": pl.Float64, "train_seed": pl.Int64},
    )


def test_goal_table_counts_seeds_by_hand() -> None:
    points = _points(
        [
            ("ref", "ref", None, None, 1000.0, 10e6),
            # met: -0.4 % AEP, -6 % DEL; not met: -0.6 % AEP; not met: -4 % DEL; met: +1 %, -5 %
            ("a0", "a", 1.0, 0, 996.0, 9.4e6),
            ("a1", "a", 1.0, 1, 994.0, 9.0e6),
            ("a2", "a", 1.0, 2, 1000.0, 9.6e6),
            ("a3", "a", 1.0, 3, 1010.0, 9.5e6),
            ("b0", "b", None, 0, 1000.0, 11e6),
        ]
    )
    goals = goal_table(points, "ref")
    a = goals.filter(pl.col("kind") == "a").row(0, named=True)
    ci = binomtest(2, 4).proportion_ci(confidence_level=0.95, method="exact")
    assert (a["seeds"], a["goal_met"]) == (4, 2)
    assert (a["goal_ci_low"], a["goal_ci_high"]) == pytest.approx((ci.low, ci.high))
    assert a["mean_del_change"] == pytest.approx(np.mean([-0.06, -0.10, -0.04, -0.05]))
    assert goals.filter(pl.col("kind") == "b")["goal_met"].item() == 0


def test_render_says_when_no_learned_controller_meets_the_goal() -> None:
    points = _points(
        [
            ("rosco-damper", "rosco-damper", None, None, 1000.0, 10e6),
            ("ddpg_seed0", "ddpg", None, 0, 990.0, 10.5e6),
            ("ddpg_seed1", "ddpg", None, 1, 1001.0, 10.2e6),
        ]
    )
    s = CaseCSettings(train_seeds=(0, 1))
    summary = {
        "settings": json.loads(json.dumps(s.to_dict())),
        "reference": "rosco-damper",
        "bins_m_s": [4.0, 6.0],
        "weibull_scale_m_s": 11.28,
        "wind_model": "winds",
        "wall_s": 60.0,
    }
    text = "\n".join(render(points, goal_table(points, "rosco-damper"), summary))
    assert "| ddpg | 0 of 2 |" in text
    assert "No learned controller meets the goal in at least 2 of 2 training seeds." in text
    assert "No reinforcement-learning agent beats rosco-damper" in text
    assert "Most energy: **rosco-damper**" in text
    assert "No learned controller beats rosco-damper: none has a lower fore-aft DEL" in text


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"train_seeds": ()}, "train_seeds must be distinct"),
        ({"train_seeds": (1, 1)}, "train_seeds must be distinct"),
        ({"load_weights": (float("nan"),)}, "load_weights must be finite"),
        ({"agents": ("ppo",)}, "agents: unknown"),
        ({"bo_initial": 50}, "bo_initial"),
        ({"rl_aero": "cfd"}, "rl_aero"),
        ({"train_duration_s": 10.0}, "train_duration_s"),
        ({"campaign": CampaignSettings(bin_width_m_s=1.0)}, "at most 20 bins"),
    ],
)
def test_bad_settings_are_refused_naming_them(change: dict[str, object], message: str) -> None:
    with pytest.raises((ConfigError, OutOfRangeError), match=message):
        CaseCSettings(**change)  # type: ignore[arg-type]


def test_case_c_end_to_end_and_resume(tmp_path: pathlib.Path) -> None:
    """Two bins, one training seed, every learned controller trained for seconds: the files,
    a report whose table is the points' numbers, and a rerun that reuses every run."""
    s = CaseCSettings(
        campaign=CampaignSettings(
            aero="bem", bin_width_m_s=10.0, seeds_per_bin=1, duration_s=60.0, transient_s=20.0
        ),
        train_seeds=(0,),
        load_weights=(1.0,),
        bo_evaluations=3,
        bo_initial=2,
        train_duration_s=60.0,
        rl_episodes=4,
        episode_s=20.0,
    )
    out = tmp_path / "case_c"
    points, goals, summary, section = run_case_c(
        s, out, rosco=rosco_installed(), backend="serial", progress=False
    )
    for name in ("points.parquet", "goals.parquet", "summary.json", "case_c.md", "case_c.png"):
        assert (out / name).is_file(), name
    reference = "rosco-damper" if rosco_installed() else "baseline"
    assert summary["reference"] == reference
    assert set(points["kind"]) >= {"baseline", "tower-feedback", "ddpg", "td3"}
    assert goals["seeds"].to_list() == [1, 1, 1]
    feedback = points.filter(pl.col("kind") == "tower-feedback").row(0, named=True)
    assert f"| tower-feedback λ=1 | 1 | {feedback['aep_mwh']:,.0f} |" in "\n".join(section)
    gains = json.loads((out / "train" / "bo" / "seed_0" / "w_1" / "best.json").read_text())["w"]
    assert len(gains) == 4
    again, *_ = run_case_c(s, out, rosco=rosco_installed(), backend="serial", progress=False)
    assert again.equals(points)
    with pytest.raises(ConfigError, match="other settings"):
        run_case_c(
            dataclasses.replace(s, bo_evaluations=4), out, rosco=False, backend="serial", progress=False
        )


def test_the_velocity_estimate_follows_the_tower_tops_velocity() -> None:
    """`YawBrTVxp_est` (the accelerometer's leaky integral) tracks `YawBrTVxp` once the start's
    transient has decayed."""
    spec = EnvSpec(
        **{**STRUCTURAL, "episode_steps": 4000}, channels=["pitch", "torque", "YawBrTVxp", "YawBrTVxp_est"]
    )
    env, policy = BatchEnv(spec, num_envs=1, seed=2), baseline(spec, 1)
    obs = env.reset(seed=2)
    policy.reset(obs)
    rows = []
    for _ in range(3999):
        obs, *_ = env.step(policy.act(obs))
        rows.append(obs[0, 4:6].copy())
    true, estimate = np.array(rows[1200:]).T
    assert np.corrcoef(true, estimate)[0, 1] > 0.95
    assert np.std(estimate) == pytest.approx(np.std(true), rel=0.15)


def test_the_baseline_residual_cannot_overload_the_generator() -> None:
    """Full positive torque residual at 16 m/s: the power stays at what the baseline's own
    demand gives."""
    kw = {**STRUCTURAL, "channels": ["pitch", "torque"], "action": "baseline_residual"}
    spec = EnvSpec(**kw)
    peak = []
    column = EnvSpec.info_channels().index("power")
    for a in (0.0, 1.0):
        env = BatchEnv(spec, num_envs=1, seed=7)
        env.reset(seed=7)
        power = [env.step(np.array([[0.0, a]]))[4][0, column] for _ in range(399)]
        peak.append(max(power))
    assert peak[1] <= peak[0] * 1.005


def test_the_case_c_command_passes_its_budget(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from click.testing import CliRunner
    from turbo.cli import main
    from turbo.experiments import case_c

    seen: list[CaseCSettings] = []

    def fake(settings: CaseCSettings, out: pathlib.Path, **kw: object) -> tuple[None, None, None, list[str]]:
        seen.append(settings)
        return None, None, None, []

    monkeypatch.setattr(case_c, "run_case_c", fake)
    args = ["case-c", "--quick", "--out", str(tmp_path), "--train-seeds", "3", "--load-weight", "0.1"]
    r = CliRunner().invoke(main, [*args, "--load-weight", "1", "--agent", "td3", "--seeds-per-bin", "1"])
    assert r.exit_code == 0, r.output
    (s,) = seen
    assert s.train_seeds == (0, 1, 2) and s.load_weights == (0.1, 1.0) and s.agents == ("td3",)
    assert s.campaign.seeds_per_bin == 1 and s.campaign.duration_s == 120.0
    r = CliRunner().invoke(main, ["case-c", "--out", str(tmp_path), "--load-weight", "nan"])
    assert r.exit_code == 2 and "--load-weight" in r.output


def test_an_agent_whose_library_is_missing_is_left_out_and_said_so(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """stable-baselines3 is a reference tool, not a dependency: without it case C runs without
    TD3 and says so (the main job installs only the rl extra)."""
    from turbo.experiments import case_c

    monkeypatch.setattr(case_c, "agent_installed", lambda kind: kind != "td3")
    s = CaseCSettings(
        campaign=CampaignSettings(bin_width_m_s=10.0, seeds_per_bin=1, duration_s=40.0, transient_s=10.0),
        train_seeds=(0,),
        load_weights=(1.0,),
        bo_evaluations=2,
        bo_initial=2,
        train_duration_s=40.0,
        agents=("td3",),
    )
    points, goals, summary, section = run_case_c(
        s, tmp_path / "c", rosco=False, backend="serial", progress=False
    )
    assert "td3" not in set(points["kind"]) and summary["left_out"] == {"td3": case_c.AGENT_NEEDS["td3"][1]}
    assert "- Left out: td3, which needs stable-baselines3 (pip install stable-baselines3)." in section
