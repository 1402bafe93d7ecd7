"""The DLC 1.2 campaign (turbo.experiments.campaign): its settings, the Weibull bins, the
combination of bins (against hand sums and against pCrunch on the same per-bin data), and
`turbo campaign` end to end on a short campaign."""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib

import numpy as np
import polars as pl
import pytest
from click.testing import CliRunner
from turbo.analysis.rainflow import CHANNEL_WOHLER_M, channel_dels
from turbo.cli import main
from turbo.errors import ConfigError, OutOfRangeError
from turbo.experiments.campaign import (
    HOURS_PER_YEAR,
    CampaignSettings,
    bin_probabilities,
    combine,
    run_campaign,
    weibull_cdf,
)
from turbo.summary import CAMPAIGN_DELS


def test_bins_span_cut_in_to_cut_out() -> None:
    s = CampaignSettings()
    np.testing.assert_allclose(s.bin_centres_m_s(), np.arange(4.0, 25.0, 2.0))
    assert CampaignSettings(bin_width_m_s=11.0).bin_centres_m_s().tolist() == [8.5, 19.5]
    with pytest.raises(OutOfRangeError, match="bin_width_m_s"):
        CampaignSettings(bin_width_m_s=30.0).bin_centres_m_s()


def test_bin_probabilities_are_weibull_cdf_differences() -> None:
    scipy_stats = pytest.importorskip("scipy.stats")
    s = CampaignSettings(wind_class="II", weibull_shape=2.0)
    # Class II: mean 8.5 m/s, so A = 8.5 / Gamma(1.5).
    assert s.weibull_scale == pytest.approx(8.5 / math.gamma(1.5))
    edges = np.arange(3.0, 25.001, 2.0)
    want = np.diff(scipy_stats.weibull_min.cdf(edges, 2.0, scale=s.weibull_scale))
    np.testing.assert_allclose(bin_probabilities(s), want, rtol=1e-12)
    # No renormalisation: the time below cut-in and above cut-out is left out.
    assert bin_probabilities(s).sum() == pytest.approx(
        weibull_cdf(25.0, s.weibull_scale, 2.0) - weibull_cdf(3.0, s.weibull_scale, 2.0)
    )
    given = CampaignSettings(weibull_scale_m_s=11.0, weibull_shape=2.5)
    assert given.weibull_scale == 11.0


@pytest.mark.parametrize(
    ("kwargs", "error", "name"),
    [
        ({"turbulence_category": "D"}, ConfigError, "turbulence_category"),
        ({"wind_class": "IV"}, ConfigError, "wind_class"),
        ({"seeds_per_bin": 0}, OutOfRangeError, "seeds_per_bin"),
        ({"transient_s": 600.0}, OutOfRangeError, "transient_s"),
        ({"availability": 0.0}, OutOfRangeError, "availability"),
        ({"duration_s": float("nan")}, OutOfRangeError, "duration_s"),
        ({"duration_s": 600.01}, OutOfRangeError, "duration_s"),
        ({"aero": "vortex"}, ConfigError, "aero"),
        ({"weibull_scale_m_s": -1.0}, OutOfRangeError, "weibull_scale_m_s"),
    ],
)
def test_bad_settings_name_the_setting(kwargs: dict[str, object], error: type[Exception], name: str) -> None:
    with pytest.raises(error, match=name):
        CampaignSettings(**kwargs)  # type: ignore[arg-type]


def _runs(rng: np.random.Generator, centres: list[float], seeds: int) -> pl.DataFrame:
    rows = []
    for j, v in enumerate(centres):
        for k in range(seeds):
            rows.append(
                {
                    "controller": "law",
                    "bin": j,
                    "wind_bin_m_s": v,
                    "eval_seed": k,
                    "mean_power_w": 1e6 * (j + 1) + 1e5 * k,
                    "max_rotor_speed_rad_s": 1.2 + 0.01 * k,
                    "pitch_travel_rad": 0.5,
                    **{n: float(rng.uniform(1e5, 1e7)) for n in CAMPAIGN_DELS},
                }
            )
    return pl.DataFrame(rows)


def test_combine_is_the_documented_sums() -> None:
    s = CampaignSettings(bin_width_m_s=11.0, seeds_per_bin=3, availability=0.97)
    runs = _runs(np.random.default_rng(1), [8.5, 19.5], 3)
    table, summary = combine(runs, s)
    p = bin_probabilities(s)
    entry = summary["controllers"]["law"]
    power = runs.group_by("bin").agg(pl.col("mean_power_w").mean()).sort("bin")["mean_power_w"].to_numpy()
    assert entry["aep_mwh"] == pytest.approx(0.97 * HOURS_PER_YEAR * float(p @ power) / 1e6, rel=1e-12)
    for name, channel in CAMPAIGN_DELS.items():
        m = CHANNEL_WOHLER_M[channel]
        per_bin = [np.mean(runs.filter(pl.col("bin") == j)[name].to_numpy() ** m) for j in range(2)]
        want = (0.97 * float(p @ np.array(per_bin))) ** (1.0 / m)
        assert entry[f"lifetime_{name}"] == pytest.approx(want, rel=1e-12)
        # A bin's DEL is its seeds' Miner mean, not their arithmetic mean.
        assert table.filter(pl.col("bin") == 0)[name][0] == pytest.approx(per_bin[0] ** (1.0 / m), rel=1e-12)
    assert summary["reference_cycles_1hz"] == pytest.approx(20 * 365 * 24 * 3600)
    with pytest.raises(ConfigError, match=r"no runs for bins \[1\]"):
        combine(runs.filter(pl.col("bin") == 0), s)


def test_combination_matches_pcrunch_on_the_same_runs() -> None:
    """pCrunch 2.1.5 on the same per-bin records (two bins, two seeds, 20 Hz): its damage total
    (lifetime 20 years, availability 1, S-N curve through S_intercept with N_c = 1) and its
    weighted AEP (the bins' probabilities given per record, which it renormalises) against
    turbo's lifetime DEL and AEP, whose probabilities are not renormalised:
    ``DEL_life^m = D_life * S^m * sum(p) / (20 y in s)`` and ``AEP = AEP_pCrunch * sum(p)``."""
    pcrunch = pytest.importorskip("pCrunch", reason="pCrunch (the test extra) is not installed")
    s = CampaignSettings(bin_width_m_s=11.0, seeds_per_bin=2)
    centres = s.bin_centres_m_s().tolist()
    p = bin_probabilities(s)
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 120.0 + 1e-9, 0.05)
    span = float(t[-1] - t[0])
    s_intercept = 1e8
    outputs, probability, rows = [], [], []
    for j, v in enumerate(centres):
        for k in range(2):
            load = 5e6 * v + np.cumsum(rng.normal(0.0, 2e5, t.size))
            power = 1e3 * (v + rng.normal(0.0, 0.5, t.size))  # kW
            outputs.append(pcrunch.AeroelasticOutput({"Time": t, "TwrBsMyt": load, "GenPwr": power}))
            probability.append(p[j])
            dels = channel_dels({"Time": t, "TwrBsMyt": load}, span)
            rows.append(
                {
                    "controller": "law",
                    "bin": j,
                    "wind_bin_m_s": v,
                    "eval_seed": k,
                    # pCrunch's energy is the trapezoidal integral over the record.
                    "mean_power_w": 1e3 * float(np.trapezoid(power, t)) / span,
                    "max_rotor_speed_rad_s": 1.0,
                    "pitch_travel_rad": 0.0,
                    **{n: dels["TwrBsMyt"] for n in CAMPAIGN_DELS},
                }
            )
    m = CHANNEL_WOHLER_M["TwrBsMyt"]
    crunch = pcrunch.Crunch(
        outputs,
        fatigue_channels={"TwrBsMyt": pcrunch.FatigueParams(slope=m, S_intercept=s_intercept, bins=100)},
    )
    crunch.process_outputs()
    crunch.set_probability_wind_distribution(
        [v for v in centres for _ in range(2)], 10.0, kind="user", v_prob=centres, probability=list(p)
    )
    # pCrunch's per-record DELs are turbo's (the same count).
    np.testing.assert_allclose(
        crunch.dels["TwrBsMyt"].to_numpy(), [r["tower_base_my_del_nm"] for r in rows], rtol=1e-9
    )
    _, damage = crunch.compute_total_fatigue(lifetime=20.0, availability=1.0)
    aep_kwh, _ = crunch.compute_aep("GenPwr")
    _, summary = combine(pl.DataFrame(rows), s)
    entry = summary["controllers"]["law"]
    life_s = 20.0 * 365.0 * 24.0 * 3600.0
    want = (float(damage.loc["Weighted", "TwrBsMyt"]) * s_intercept**m * float(p.sum()) / life_s) ** (1.0 / m)
    assert entry["lifetime_tower_base_my_del_nm"] == pytest.approx(want, rel=1e-9)
    assert entry["aep_mwh"] == pytest.approx(aep_kwh / 1e3 * float(p.sum()), rel=1e-9)


def test_a_short_campaign_end_to_end(tmp_path: pathlib.Path) -> None:
    s = CampaignSettings(bin_width_m_s=11.0, seeds_per_bin=2, duration_s=40.0, transient_s=10.0)
    table, summary = run_campaign(
        s, ["baseline", "pi", "baseline"], tmp_path, backend="serial", progress=False
    )
    assert table.height == 4 and set(table["controller"]) == {"baseline", "pi"}
    runs = pl.read_parquet(tmp_path / "runs.parquet")
    assert runs.height == 8 and runs["eval_seed"].n_unique() == 4
    # The same winds for every controller.
    assert sorted(runs.filter(pl.col("controller") == "pi")["eval_seed"]) == sorted(
        runs.filter(pl.col("controller") == "baseline")["eval_seed"]
    )
    written = json.loads((tmp_path / "summary.json").read_text())
    assert set(written["controllers"]) == {"baseline", "pi"}
    for entry in written["controllers"].values():
        assert entry["aep_mwh"] > 0 and all(entry[f"lifetime_{n}"] > 0 for n in CAMPAIGN_DELS)
    assert (tmp_path / "campaign.png").stat().st_size > 0
    # A rerun reuses every finished run (the files are not rewritten).
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "runs").glob("*.parquet")}
    run_campaign(s, ["baseline", "pi"], tmp_path, backend="serial", progress=False)
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "runs").glob("*.parquet")} == stamps
    # Another campaign into the same folder is refused, naming what differs: its runs are
    # not this one's.
    with pytest.raises(ConfigError, match="other duration_s"):
        run_campaign(
            dataclasses.replace(s, duration_s=50.0), ["pi"], tmp_path, backend="serial", progress=False
        )
    with pytest.raises(ConfigError, match="other bo"):
        run_campaign(s, ["bo"], tmp_path / "law", backend="serial", progress=False, gains=[0, 0, 0, 0])
        run_campaign(s, ["bo"], tmp_path / "law", backend="serial", progress=False, gains=[1, 0, 0, 0])


def test_campaign_cli(tmp_path: pathlib.Path) -> None:
    args = ["campaign", "--controller", "baseline", "--bin-width", "11", "--seeds-per-bin", "1"]
    args += ["--duration", "30", "--transient", "5", "--backend", "serial", "--out", str(tmp_path)]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert "DLC 1.2: 2 bins (8.5..19.5 m/s) x 1 seeds x 30 s" in result.output
    assert "aep_mwh" in result.output and "biased" in result.output
    bad = CliRunner().invoke(main, ["campaign", "--controller", "bo", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2 and "--w" in bad.output
    # The tower-feedback law with its gains, beside the baseline it adds a term to.
    law = ["--controller", "tower-feedback", "--w", "0.03", "0", "0.1", "0.0873"]
    both = CliRunner().invoke(main, [*args[:-1], str(tmp_path / "tf"), *law])
    assert both.exit_code == 0, both.output
    assert "tower-feedback" in both.output and "2 controller(s)" in both.output
    bad = CliRunner().invoke(main, ["campaign", "--controller", "td3", "--out", str(tmp_path / "z")])
    assert bad.exit_code == 2 and "checkpoint" in bad.output
    wind = CliRunner().invoke(
        main, [*args[:-2], "--out", str(tmp_path / "y"), "--wind-dir", str(tmp_path), "--aero", "bem"]
    )
    assert wind.exit_code == 2 and "turb_8.5ms_seed1.bts" in wind.output


def test_turbsim_inputs_follow_the_template() -> None:
    from turbo.experiments.campaign import turbsim_input

    s = CampaignSettings(turbulence_category="A", shear_exp=0.14, duration_s=300.0)
    lines = turbsim_input(s, 12.0, 3).splitlines()
    # TurbSim reads its input by line: the keys sit on the lines its own template has them on.
    at = {line.split()[-1]: n + 1 for n, line in enumerate(lines) if line and not line.startswith(("-", "="))}
    assert (at["RandSeed1"], at["NumGrid_Z"], at["URef"], at["PLExp"], at["SCMod1"], at["CTStartTime"]) == (
        5,
        19,
        40,
        42,
        55,
        70,
    )
    values = {line.split()[-1]: line.split()[0] for line in lines if line and not line.startswith(("-", "="))}
    assert values["URef"] == "12" and values["IECturbc"] == '"A"' and values["PLExp"] == "0.14"
    assert (
        values["UsableTime"] == "300"
        and values["HubHt"] == "90"
        and values["RandSeed1"] == str(50_000 + 4000 + 3)
    )


TOOLS = pathlib.Path(__file__).parents[2] / "shared" / "tools" / "openfast"


@pytest.mark.skipif(not (TOOLS / "install").is_file(), reason="needs TurbSim (shared/tools/openfast)")
def test_a_campaign_on_turbsim_boxes(tmp_path: pathlib.Path) -> None:
    import subprocess
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "scripts"))
    try:
        from validate_turbulent import tools
    finally:
        sys.path.pop(0)
    try:
        turbsim = tools() / "turbsim"
    except (subprocess.CalledProcessError, OSError) as e:
        pytest.skip(f"TurbSim could not be installed here: {e}")
    s = CampaignSettings(
        bin_width_m_s=11.0,
        seeds_per_bin=1,
        duration_s=40.0,
        transient_s=10.0,
        aero="bem",
        wind_dir=str(tmp_path / "wind"),
    )
    _, summary = run_campaign(
        s, ["baseline"], tmp_path / "out", backend="serial", turbsim=str(turbsim), progress=False
    )
    assert sorted(p.name for p in (tmp_path / "wind").glob("*.bts")) == [
        "turb_19.5ms_seed1.bts",
        "turb_8.5ms_seed1.bts",
    ]
    assert summary["wind_model"] == "TurbSim full fields, at every blade node"
    # turbo's own IEC fields (no wind_dir) load the blades as TurbSim's do: the flapwise DEL,
    # mostly the shear's once-per-revolution, within a third on these two 30-s windows (over the
    # whole DLC, 1.0 %: docs/campaign.md); the rotor-effective records on the surface, with no
    # shear, carry less than half of it.
    own = dataclasses.replace(s, wind_dir=None)
    _, ours = run_campaign(own, ["baseline"], tmp_path / "own", backend="serial", progress=False)
    assert ours["wind_model"].startswith("turbo's IEC full fields")
    field = summary["controllers"]["baseline"]["lifetime_blade_root_my_del_nm"]
    assert ours["controllers"]["baseline"]["lifetime_blade_root_my_del_nm"] == pytest.approx(field, rel=0.35)
    flat = dataclasses.replace(own, aero="surface")
    _, uniform = run_campaign(flat, ["baseline"], tmp_path / "flat", backend="serial", progress=False)
    assert field > 2.0 * uniform["controllers"]["baseline"]["lifetime_blade_root_my_del_nm"]
    # A box shorter than the records is refused, naming it (it would be held at its end).
    swapped = tmp_path / "swapped"
    swapped.mkdir()
    (swapped / "turb_8.5ms_seed1.bts").symlink_to(tmp_path / "wind" / "turb_19.5ms_seed1.bts")
    with pytest.raises(
        ConfigError, match=r"turb_8.5ms_seed1.bts has a mean of 1[89].* outside its bin 3..14 m/s"
    ):
        run_campaign(
            dataclasses.replace(s, wind_dir=str(swapped)),
            ["baseline"],
            tmp_path / "sw",
            backend="serial",
            progress=False,
        )
    longer = dataclasses.replace(s, duration_s=400.0)
    with pytest.raises(ConfigError, match=r"turb_8.5ms_seed1.bts lasts .* shorter than the records' 400 s"):
        run_campaign(longer, ["baseline"], tmp_path / "longer", backend="serial", progress=False)


def test_render_is_computed_from_the_summary() -> None:
    from turbo.experiments.campaign import render

    s = CampaignSettings(bin_width_m_s=11.0, seeds_per_bin=3)
    runs = _runs(np.random.default_rng(2), [8.5, 19.5], 3)
    both = pl.concat(
        [runs, runs.with_columns(pl.lit("rosco").alias("controller"), pl.col("mean_power_w") * 0.99)]
    )
    _, summary = combine(both, s)
    text = render(summary)
    assert "changes are against rosco" in text and "biased low" in text
    law = next(line for line in text.splitlines() if line.startswith("| law |"))
    aep = summary["controllers"]["law"]["aep_mwh"]
    assert f"{aep:,.0f} (+{100 * (1 / 0.99 - 1):.2f} %)" in law


def test_goal_counts_pair_the_seed_sets() -> None:
    from turbo.experiments.campaign import goal_counts, seed_sets

    s = CampaignSettings(bin_width_m_s=11.0, seeds_per_bin=4)
    ref = _runs(np.random.default_rng(3), [8.5, 19.5], 4).with_columns(pl.lit("ref").alias("controller"))
    # 8 % less fore-aft DEL on every run, the same power: the goal on every seed set.
    better = ref.with_columns(pl.lit("better").alias("controller"), pl.col("tower_base_my_del_nm") * 0.92)
    # 1 % less power: outside the AEP allowance on every set, whatever its loads.
    poorer = better.with_columns(pl.lit("poorer").alias("controller"), pl.col("mean_power_w") * 0.99)
    sets = seed_sets(pl.concat([ref, better, poorer]), s)
    assert sets.filter(pl.col("controller") == "ref").height == 4
    goals = {r["controller"]: r for r in goal_counts(sets, "ref").iter_rows(named=True)}
    assert set(goals) == {"better", "poorer"}
    assert goals["better"]["goal_met"] == 4 and goals["poorer"]["goal_met"] == 0
    assert goals["better"]["mean_del_change"] == pytest.approx(-0.08)
    assert goals["poorer"]["mean_aep_change"] == pytest.approx(-0.01)
    # Clopper-Pearson, 95 %: 4 of 4 gives (0.40, 1), 0 of 4 gives (0, 0.60).
    assert goals["better"]["goal_ci_low"] == pytest.approx(0.3976, abs=1e-4)
    assert goals["poorer"]["goal_ci_high"] == pytest.approx(0.6024, abs=1e-4)


def test_ray_plays_the_same_campaign(tmp_path: pathlib.Path) -> None:
    pytest.importorskip("ray", reason="Ray (the ray extra) is not installed")
    s = CampaignSettings(bin_width_m_s=11.0, seeds_per_bin=1, duration_s=30.0, transient_s=5.0)
    _, serial = run_campaign(s, ["baseline"], tmp_path / "serial", backend="serial", progress=False)
    _, ray = run_campaign(s, ["baseline"], tmp_path / "ray", backend="ray", progress=False)
    assert ray["controllers"] == serial["controllers"]
