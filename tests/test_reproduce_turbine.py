"""The reproduction on any turbine (issue 14, part 4): the operating point from the turbine's own
region 2.5, the scales sized with the turbine (and unchanged on the NREL 5-MW), ROSCO beside the
PI, and a tiny `turbo reproduce --turbine IEA-15-240-RWT` end to end."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import re

import numpy as np
import polars as pl
import pytest
from click.testing import CliRunner
from conftest import tiny_config
from turbo.agents.obs_scaling import ObsScaling
from turbo.cli import main
from turbo.errors import ConfigError
from turbo.experiments.config import load_config
from turbo.plant import EnvSpec, WindSeries, rollout

pytest.importorskip("openfast_io", reason="the rosco extra (openfast_io) is not installed")
pytest.importorskip("rosco.toolbox.utilities", reason="the rosco extra (rosco) is not installed")

from turbo.turbines import SHIPPED, spec_with_turbine  # noqa: E402


def tiny(folder: pathlib.Path, case: str, turbine: str = "") -> pathlib.Path:
    return tiny_config(folder, case, turbine=turbine, residual=True)


def _region25(spec: EnvSpec) -> float:
    """Where the rotor at lambda* reaches rated speed or rated power, whichever first."""
    tsr_opt, cp_max = spec.optimum
    at_speed = spec.rated_rotor_speed_rad_s * spec.radius_m / tsr_opt
    bound = spec.generator_efficiency * 0.5 * spec.air_density_kg_m3 * math.pi * spec.radius_m**2 * cp_max
    return min(at_speed, (spec.rated_power_w / bound) ** (1.0 / 3.0))


def test_region25_wind_of_the_nrel5mw_is_the_seeds_operating_point() -> None:
    # The seed runs the NREL 5-MW at 10.5 m/s, "region 2.5": the wind where the rotor at its
    # optimal tip-speed ratio reaches rated speed lies within 0.2 m/s of it, on the built-in
    # rotor and on the deck's.
    for spec in (EnvSpec(), spec_with_turbine(turbine="NREL-5MW")):
        u = spec.region25_wind_m_s
        assert u == pytest.approx(_region25(spec), rel=1e-12)
        assert u == pytest.approx(spec.rated_rotor_speed_rad_s * spec.radius_m / spec.optimum[0], rel=1e-12)
        assert abs(u - 10.5) < 0.2, u


def _steady_tsr(name: str, wind_m_s: float) -> float:
    t = np.arange(0.0, 20.0 + 1e-9, 0.025)
    spec = spec_with_turbine(
        turbine=name, wind=WindSeries(t, np.full(t.size, wind_m_s)), episode_steps=400, noise_sigma_m_s=0.0
    )
    summary, _ = rollout(spec, "baseline", [0])
    return float(summary["mean_tsr"][0])


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_region25_wind_on_the_shipped_decks(name: str) -> None:
    spec = spec_with_turbine(turbine=name)
    u = spec.region25_wind_m_s
    assert u == pytest.approx(_region25(spec), rel=1e-12)
    lo, hi = spec.operating_range_m_s
    assert lo < u < hi and 7.0 < u < 12.0, u
    # Below that wind the baseline tracks lambda* (region 2); well above it, it has left it.
    tsr_opt = spec.optimum[0]
    below, above = _steady_tsr(name, u - 1.5), _steady_tsr(name, u + 1.5)
    assert abs(below - tsr_opt) < 0.06 * tsr_opt, (name, below, tsr_opt)
    assert above < 0.96 * tsr_opt and above < below, (name, above, below, tsr_opt)


def test_scales_follow_the_turbine_and_stay_the_5mws_on_it() -> None:
    five = EnvSpec(action="pi_residual")
    assert five.size_ratios == (1.0, 1.0)
    assert five.residual_scales == (2.0, 4000.0)
    scales = dict(five.linear_scales())
    assert scales["state_scale"] == (1.0, 0.1) and scales["setpoint_scale"][1] == 5000.0
    big = spec_with_turbine(turbine="IEA-15-240-RWT", action="pi_residual")
    speed, torque = big.size_ratios
    assert speed == pytest.approx(big.rated_rotor_speed_rad_s / five.rated_rotor_speed_rad_s)
    assert torque == pytest.approx(big.params.as_dict()["rated_generator_torque_nm"] / 43_093.55)
    assert big.residual_scales == pytest.approx((2.0, 4000.0 * torque))
    big_scales = dict(big.linear_scales())
    assert big_scales["state_scale"][1] == pytest.approx(0.1 * speed)
    assert big_scales["setpoint_scale"][1] == pytest.approx(5000.0 * torque)
    # An explicit residual torque is kept in N m.
    assert spec_with_turbine(
        turbine="IEA-15-240-RWT", action="pi_residual", residual_torque_nm=1e5
    ).residual_scales == (2.0, 1e5)
    # DDPG's observation scaling: bit for bit the 5-MW's at ratios of 1.
    channels = ["wind_filtered", "rotor_speed", "pitch", "torque"]
    assert ObsScaling.sized(channels, tsr_opt=None, ratios=(1.0, 1.0, 1.0)) == ObsScaling.for_channels(
        channels
    )
    sized = ObsScaling.sized(channels, tsr_opt=None, ratios=(1.1, speed, torque))
    assert sized.offset[3] == pytest.approx(38_000.0 * torque) and sized.offset[0] == pytest.approx(
        10.5 * 1.1
    )


def test_config_turbine_key(tmp_path: pathlib.Path) -> None:
    cfg = load_config(tiny(tmp_path, "A", "IEA-15-240-RWT"))
    spec = spec_with_turbine(turbine="IEA-15-240-RWT")
    assert cfg.turbine == "IEA-15-240-RWT"
    assert cfg.env["wind_mean_m_s"] == spec.region25_wind_m_s
    # A deck by path, relative to the config file; an explicit mean wind is kept.
    deck = pathlib.Path(__file__).parent / "data" / "decks" / "NREL-5MW" / "NREL-5MW.fst"
    if deck.is_file():
        sub = tmp_path / "sub"
        sub.mkdir()
        rel = os.path.relpath(deck.resolve(), sub)
        text = tiny(sub, "A", str(rel)).read_text().replace('case = "A"', 'case = "A"\nwind_mean_m_s = 9.0')
        (sub / "rel.toml").write_text(text)
        got = load_config(sub / "rel.toml")
        assert pathlib.Path(got.env["turbine"]) == deck.resolve() and got.env["wind_mean_m_s"] == 9.0
    bad = tiny(tmp_path, "A", "no/such/deck.fst")
    with pytest.raises(
        ConfigError, match=r"tiny_A\.toml:\d+: \[env\] turbine: 'no/such/deck.fst' is neither"
    ):
        load_config(bad)
    # The default configs keep the seed's 10.5 m/s on the built-in 5-MW; --turbine moves it.
    a = load_config("case_a")
    assert a.turbine is None and a.env["wind_mean_m_s"] == 10.5
    moved = a.with_turbine("BAR_10")
    assert moved.env["wind_mean_m_s"] == spec_with_turbine(turbine="BAR_10").region25_wind_m_s


def test_evaluate_rosco_on_the_5mw_and_on_a_deck(tmp_path: pathlib.Path) -> None:
    runner = CliRunner()
    path = tiny(tmp_path, "A")
    r = runner.invoke(main, ["evaluate", "rosco", "--config", str(path), "--seed", "3"])
    assert r.exit_code == 0, r.output
    assert "rosco on tiny_A winds, 1 episode" in r.output
    r = runner.invoke(
        main, ["evaluate", "rosco", "--config", str(path), "--seed", "3", "--turbine", "IEA-15-240-RWT"]
    )
    assert r.exit_code == 0, r.output
    power = float(re.findall(r"│\s*3\s*┆\s*[-\d.e+]+\s*┆\s*([\d.e+]+)", r.output)[0])
    assert power > 5e6  # a 15-MW turbine near rated, not a 5-MW one
    r = runner.invoke(main, ["evaluate", "rosco", "--config", str(path), "--turbine", "nope"])
    assert r.exit_code == 2 and "--turbine" in r.output
    r = runner.invoke(
        main, ["reproduce", "--config", str(path), "--turbine", "nope", "--out", str(tmp_path / "o")]
    )
    assert r.exit_code == 2 and "'nope' is neither a file nor a built-in deck" in r.output
    assert not (tmp_path / "o" / "tiny_A").exists()


def test_train_on_a_deck(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    path = tiny(tmp_path, "A")
    args = ["train", "bo", "--config", str(path), "--episodes", "2", "--turbine", "IEA-15-240-RWT"]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    # Where `turbo reproduce --turbine` puts it, so that the reproduction resumes from it.
    folder = tmp_path / "out" / "IEA-15-240-RWT" / "tiny_A" / "bo" / "seed_0"
    assert (folder / "eval.parquet").is_file() and not (tmp_path / "out" / "tiny_A").exists()
    power_mw = float(re.findall(r"mean power ([\d.]+) MW", r.output)[0])
    assert power_mw > 5.0  # a 15-MW turbine near rated, not a 5-MW one
    r = CliRunner().invoke(main, [*args[:-1], "nope"])
    assert r.exit_code == 2 and "'nope' is neither a file nor a built-in deck" in r.output


def test_rosco_evaluates_on_rates_whatever_the_env_table_says(tmp_path: pathlib.Path) -> None:
    from turbo.experiments.reproduce import evaluate_task, rosco_discon

    env = {"case": "A", "episode_steps": 60, "action": "pi_residual", "action_repeat": 10}
    s = evaluate_task(env, "rosco", [1, 2], str(tmp_path / "rosco.parquet"))
    assert s["controller"].to_list() == ["rosco", "rosco"] and (s["steps"] == 60).all()
    assert rosco_discon({}).name == "DISCON.IN"
    iea = rosco_discon({"turbine": "IEA-15-240-RWT"})
    assert iea.name.endswith("DISCON.IN") and "IEA-15-240-RWT" in iea.parent.name
    # The same choice as Rosco's default; a turbine without a deck's DISCON.IN is refused.
    from turbo.controllers_rosco import turbine_discon
    from turbo.errors import ConfigError
    from turbo.turbines import resolve_turbine

    assert turbine_discon(resolve_turbine("IEA-15-240-RWT")) == iea
    no_deck = dataclasses.replace(resolve_turbine("IEA-15-240-RWT"), name="no-deck", discon_path=None)
    with pytest.raises(ConfigError, match=r"^discon: .*'no-deck'"):
        rosco_discon({"turbine": no_deck})


@pytest.mark.slow
def test_reproduce_on_the_iea15mw_end_to_end_and_resume(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    args = ["reproduce", "--config", str(tiny(tmp_path, "A")), "--config", str(tiny(tmp_path, "B"))]
    args += ["--turbine", "IEA-15-240-RWT", "--backend", "serial"]  # one process: the deck is read once
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    out = tmp_path / "out" / "IEA-15-240-RWT"  # its own folder by default, never out/ itself
    assert not (tmp_path / "out" / "tiny_A").exists()
    spec = spec_with_turbine(turbine="IEA-15-240-RWT")
    meta = json.loads((out / "tiny_B" / "config.json").read_text())
    assert meta["env"]["turbine"] == "IEA-15-240-RWT" and meta["rosco"] is True
    assert meta["env"]["wind_mean_m_s"] == spec.region25_wind_m_s
    # Case B's references are the PI's on this turbine: far above a 5-MW's thrust.
    assert meta["env"]["reference_loads"]["fx"] > 1e6
    summaries = pl.read_parquet(out / "tiny_B" / "summaries.parquet")
    assert set(summaries["controller"]) == {"none", "baseline", "pi", "rosco", "bo", "ddpg"}
    report = (out / "REPORT.md").read_text()
    u = f"{spec.region25_wind_m_s:.2f}".rstrip("0")
    for needle in ("IEA-15-240-RWT", f"mean wind {u} m/s", "ROSCO", "region 2.5", "Table A", "Table B"):
        assert needle in report, needle
    # No 5-MW facts, and no comparison with the seed's 5-MW numbers, on another turbine.
    for fact in (
        "10.5 m/s",
        "4.29 MW",
        "12.1 rpm",
        "63 m",
        "NREL 5-MW rotor",
        "beside the seed's own",
        "81.8 kN",
    ):
        assert fact not in report, fact
    assert (out / "figures" / "power_curve.png").stat().st_size > 5000
    # A rerun resumes: every finished evaluation is reused.
    stamp = (out / "tiny_A" / "eval" / "rosco.parquet").stat().st_mtime_ns
    assert CliRunner().invoke(main, args).exit_code == 0
    assert (out / "tiny_A" / "eval" / "rosco.parquet").stat().st_mtime_ns == stamp
    (out / "REPORT.md").unlink()
    assert CliRunner().invoke(main, ["report", "--out", str(out)]).exit_code == 0
    assert "IEA-15-240-RWT" in (out / "REPORT.md").read_text()
