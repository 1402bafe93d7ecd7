"""The plant on any turbine across its operating range: `EnvSpec(turbine=...)` on the built-in
NREL 5-MW and on the IEA 15-MW deck, with the baseline tuned from the turbine, checked on the
physics of its steady power curve (rated power above rated, Cp near Cp_max in region 2, every
region visited, no over-speed trip) and of region 1 in turbulent wind near cut-in.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import polars as pl
import pytest
from turbo import errors
from turbo.plant import EnvSpec, WindSeries, rollout

DECKS = pathlib.Path(__file__).parent / "data" / "decks"
IEA_FST = DECKS / "IEA-15-240-RWT" / "IEA-15-240-RWT-Monopile" / "IEA-15-240-RWT-Monopile.fst"


@pytest.fixture(scope="module")
def iea() -> object:
    pytest.importorskip("openfast_io", reason="the rosco extra (openfast_io) is not installed")
    pytest.importorskip("rosco.toolbox.utilities", reason="the rosco extra (rosco) is not installed")
    from turbo.turbines import Turbine

    return Turbine.from_openfast(IEA_FST, name="IEA-15-240-RWT")


def test_builtin_5mw_is_unchanged() -> None:
    """Without a turbine the spec is the built-in 5-MW with DISCON's baseline and 90-m hub."""
    spec = EnvSpec()
    gains = dict(spec.baseline_gains())
    assert gains["pitch_kp_s"] == 0.01882681 and gains["pitch_ki"] == 0.008068634
    assert spec.operating_range_m_s == (3.0, 25.0)
    assert spec.turbine_hub_height_m == 90.0


def test_iea15_spec_comes_from_the_deck(iea: object) -> None:
    from turbo.turbines import Turbine

    assert isinstance(iea, Turbine)
    spec = EnvSpec(turbine=iea)
    assert spec.rated_power_w == 15e6
    assert spec.radius_m == pytest.approx(iea.rotor.radius)  # with precone
    assert spec.turbine_hub_height_m == pytest.approx(iea.hub_height_m)
    tsr, cp = spec.optimum
    assert 8.0 < tsr < 10.0 and 0.45 < cp < 0.5
    gains = dict(spec.baseline_gains())
    # Region 2's gain is the optimum's; the pitch loop is Jonkman's design for a 1:1 drivetrain.
    k = 0.5 * 1.225 * math.pi * spec.radius_m**5 * cp / tsr**3
    assert gains["region2_k"] == pytest.approx(k, rel=1e-12)
    assert gains["pitch_ki"] / gains["pitch_kp_s"] == pytest.approx(0.6 / 1.4)
    assert gains["pitch_ref_speed_rad_s"] == pytest.approx(iea.params.rated_rotor_speed_rad_s)
    assert gains["region2_start_rad_s"] == pytest.approx(iea.min_generator_speed_rad_s)
    # The same turbine again is the cached assembly: its surface is not recomputed.
    assert dict(EnvSpec(turbine=iea, wind_mean_m_s=20.0).baseline_gains()) == gains


def test_turbine_and_params_are_exclusive(iea: object) -> None:
    from turbo.plant import TurbineParams

    with pytest.raises(errors.ConfigError, match="turbine= or params="):
        EnvSpec(turbine=iea, params=TurbineParams.nrel5mw())
    with pytest.raises(errors.ConfigError, match="turbine must have"):
        EnvSpec(turbine=object())


@pytest.mark.parametrize("mean", [2.5, 25.5, 30.0])
def test_mean_wind_outside_the_range_is_refused(mean: float) -> None:
    with pytest.raises(errors.ConfigError, match=r"wind_mean_m_s = .* cut-in 3 to cut-out 25 m/s"):
        EnvSpec(wind_mean_m_s=mean)


def _steady_curve(spec_kwargs: dict[str, object], winds: list[float]) -> pl.DataFrame:
    """The last 20 s of 120-s episodes on the baseline, after a 1 m/s step up to each wind at 10 s
    (started at the trim of the wind before the step)."""
    rows = []
    for u in winds:
        spec = EnvSpec(
            wind=WindSeries.step(u - 1.0, u, 10.0), episode_steps=4800, noise_sigma_m_s=0.0, **spec_kwargs
        )
        summary, logs = rollout(spec, "baseline", [0], log=True)
        assert logs is not None
        tail = logs[0].tail(800)
        area = math.pi * spec.radius_m**2
        q = 0.5 * spec.air_density_kg_m3 * area * u**3
        rows.append(
            {
                "wind_m_s": u,
                "power_w": tail["power"].mean(),
                "cp": tail["aero_power"].mean() / q,
                "tsr": tail["tsr"].mean(),
                "pitch_rad": tail["pitch"].mean(),
                "rotor_speed_rad_s": tail["rotor_speed"].mean(),
                "tripped": bool(summary["tripped"][0]),
                "max_rotor_speed_rad_s": logs[0]["rotor_speed"].max(),
            }
        )
    return pl.DataFrame(rows)


def _check_physics(spec: EnvSpec, curve: pl.DataFrame, region2: list[float], region3: list[float]) -> None:
    rated = spec.rated_power_w
    tsr_opt, cp_max = spec.optimum
    assert not curve["tripped"].any()
    assert (curve["max_rotor_speed_rad_s"] < spec.trip_rotor_speed_rad_s).all()
    above = curve.filter(pl.col("wind_m_s").is_in(region3))
    assert ((above["power_w"] / rated - 1.0).abs() < 0.01).all(), above
    assert (above["pitch_rad"] > 0.0).all()
    r2 = curve.filter(pl.col("wind_m_s").is_in(region2))
    assert ((r2["cp"] / cp_max - 1.0).abs() < 0.02).all(), r2
    assert ((r2["tsr"] / tsr_opt - 1.0).abs() < 0.03).all(), r2
    # Power rises through regions 1.5, 2 and 2.5 (flat where 2.5 holds rated power) and never
    # exceeds rated by more than 1 %.
    assert (curve["power_w"] < 1.01 * rated).all()
    below = curve.filter(pl.col("wind_m_s") < min(region3))
    assert (np.diff(below["power_w"].to_numpy()) > -1e-4 * rated).all(), below


def _regions(spec: EnvSpec, curve: pl.DataFrame) -> set[str]:
    """Which regions of the baseline's schedule the steady points sit in."""
    g = dict(spec.baseline_gains())
    n = spec.rated_rotor_speed_rad_s and g["pitch_ref_speed_rad_s"] / spec.rated_rotor_speed_rad_s
    seen = set()
    for row in curve.iter_rows(named=True):
        w = row["rotor_speed_rad_s"] * n
        if row["pitch_rad"] > g["region3_min_pitch_rad"]:
            seen.add("3")
        elif w < g["region2_start_rad_s"] * 0.999:
            seen.add("1.5")
        elif abs(row["tsr"] / spec.optimum[0] - 1.0) < 0.03:
            seen.add("2")
        else:
            seen.add("2.5")
    return seen


def test_5mw_steady_power_curve() -> None:
    winds = [4.0, 6.0, 8.0, 9.0, 10.5, 11.0, 12.0, 14.0, 18.0, 24.0]
    curve = _steady_curve({}, winds)
    _check_physics(EnvSpec(), curve, region2=[8.0, 9.0], region3=[12.0, 14.0, 18.0, 24.0])
    assert _regions(EnvSpec(), curve) == {"1.5", "2", "2.5", "3"}


def test_5mw_region1_near_cut_in() -> None:
    """Region 1: in turbulent wind at cut-in, lulls slow the rotor below the baseline's cut-in
    speed, where it holds no generator torque and the wind alone drives (or, past Cp = 0 at the
    lull's high tip-speed ratio, brakes) the rotor; in steady wind the rotor stays in region 1.5."""
    from turbo.experiments.power_curve import cut_in_rad_s, power_curve

    spec = EnvSpec(wind_mean_m_s=3.0, turbulence_class="A", episode_steps=24_000)
    cut_in = cut_in_rad_s(spec)
    assert cut_in == pytest.approx(670.0 * math.pi / 30.0 / 97.0)
    summary, logs = rollout(spec, "baseline", [0], log=True)
    log = logs[0]
    w = log["rotor_speed"].to_numpy()
    w0 = np.concatenate([[log["initial_rotor_speed"][0]], w[:-1]])  # at each step's start
    torque, aero = log["torque"].to_numpy(), log["aero_torque"].to_numpy()
    region1 = w0 < cut_in
    assert 0.05 < region1.mean() < 0.9 and not summary["tripped"][0]
    assert np.isfinite(w).all() and (w > 0).all()
    # No generator torque there beyond what the rate limit is still taking off, no power.
    assert (torque[region1] < 0.01 * spec.max_torque_nm).all()
    assert (log["power"].to_numpy()[region1] < 1e-3 * spec.rated_power_w).all()
    # The drivetrain: J dw/dt = Q_aero - N Q_gen, so in region 1 the wind's torque alone.
    n = spec.params.gearbox_ratio
    balance = spec.total_inertia_kg_m2 * (w - w0) / spec.dt_s - (aero - n * torque)
    assert np.abs(balance).max() < 1e-9 * np.abs(aero).max()
    # Past Cp = 0 (tip-speed ratio about 18 at fine pitch) the wind brakes the rotor.
    braking = region1 & (aero < 0)
    assert braking.sum() > 100 and (log["tsr"].to_numpy()[braking] > 17.0).mean() > 0.9
    curve = power_curve(winds_m_s=[3.0], turbulence_classes=["A"], duration_s=600.0, average_s=600.0)
    steady, turbulent = curve.row(0, named=True), curve.row(1, named=True)
    assert steady["region1_fraction"] == 0.0 and steady["power_w"] > 0
    assert turbulent["region1_fraction"] == pytest.approx(region1.mean(), abs=1e-3)


def test_iea15_steady_power_curve(iea: object) -> None:
    winds = [4.0, 5.0, 7.0, 8.0, 9.5, 10.5, 12.0, 14.0, 18.0, 24.0]
    curve = _steady_curve({"turbine": iea}, winds)
    spec = EnvSpec(turbine=iea)
    _check_physics(spec, curve, region2=[7.0, 8.0], region3=[12.0, 14.0, 18.0, 24.0])
    # On the IEA 15-MW region 2's parabola reaches rated power (15.9 of 15.7 MW shaft power at
    # 99 % of rated speed) about where the rotor reaches rated speed: region 2.5 is a sliver.
    assert {"1.5", "2", "3"} <= _regions(spec, curve)
    g = dict(spec.baseline_gains())
    w = g["rated_speed_rad_s"]
    assert g["region2_k"] * w**3 > g["rated_power_w"]


def test_nrel_2p8_steady_power_curve() -> None:
    """The NREL 2.8-127 (PC_FinePit 0 above a -10 deg pitch limit): its optimal torque reaches
    2.8 MW below rated speed, where the torque law's cap holds rated power (without it the
    steady power at 9.5 m/s was 2.95 MW); the rotor then runs up to rated speed and pitches."""
    pytest.importorskip("openfast_io", reason="the rosco extra (openfast_io) is not installed")
    pytest.importorskip("rosco.toolbox.utilities", reason="the rosco extra (rosco) is not installed")
    from turbo.turbines import Turbine

    deck = Turbine.from_openfast(DECKS / "NREL_2p8_127" / "NREL-2p8-127.fst")
    assert deck.fine_pitch_rad == 0.0 and deck.params.as_dict()["min_pitch_rad"] < 0.0
    spec = EnvSpec(turbine=deck)
    winds = [3.0, 5.0, 7.0, 8.0, 9.0, 9.5, 9.75, 12.0, 16.0, 24.0]
    curve = _steady_curve({"turbine": deck}, winds)
    _check_physics(spec, curve, region2=[7.0, 8.0], region3=[12.0, 16.0, 24.0])
    assert {"1.5", "2", "3"} <= _regions(spec, curve)
    assert (curve.filter(pl.col("wind_m_s") == 9.5)["power_w"] / 2.8e6 - 1.0).abs().max() < 0.01
    assert (curve["pitch_rad"] >= 0.0).all()


def test_pitch_loop_tuning_from_the_turbine(iea: object) -> None:
    """A turbine's own pitch-loop frequency and damping (ROSCO's IEA15MW.yaml: omega_pc 0.2 rad/s,
    zeta_pc 1.0) replace Jonkman's 0.6 rad/s and 0.7 in the gains."""
    import dataclasses

    slow = dataclasses.replace(iea, pitch_natural_frequency_rad_s=0.2, pitch_damping_ratio=1.0)
    fast = dict(EnvSpec(turbine=iea).baseline_gains())
    g = dict(EnvSpec(turbine=slow).baseline_gains())
    assert g["pitch_kp_s"] == pytest.approx(fast["pitch_kp_s"] * (0.2 * 1.0) / (0.6 * 0.7))
    assert g["pitch_ki"] == pytest.approx(fast["pitch_ki"] * 0.2**2 / 0.6**2)
    assert g["pitch_kk_rad"] == fast["pitch_kk_rad"]


def _episode_means(spec: EnvSpec, n: int, seed: int = 0) -> np.ndarray:
    summary, _ = rollout(spec, "baseline", [seed] * n, episodes=list(range(n)))
    return summary["mean_wind_m_s"].to_numpy()


@pytest.mark.parametrize(
    ("kwargs", "lo", "hi"),
    [
        (dict(wind_mean_distribution="uniform", wind_mean_range_m_s=(5.0, 20.0)), 5.0, 20.0),
        (dict(wind_mean_distribution="rayleigh", wind_mean_m_s=10.0), 3.0, 25.0),
        (dict(wind_mean_distribution="weibull", wind_mean_m_s=9.0, weibull_shape=2.5), 3.0, 25.0),
        (dict(wind_mean_distribution="bins", wind_mean_bins_m_s=[6.0, 12.0, 18.0]), 6.0, 18.0),
    ],
)
def test_mean_wind_per_episode(kwargs: dict[str, object], lo: float, hi: float) -> None:
    """Each episode draws its mean from its own seed: the same episode has the same wind in a
    rollout and in a batch, the means vary and stay in range (record means, 100-s episodes of
    600-s records, so they scatter around the drawn means by the turbulence)."""
    from turbo.plant import BatchEnv

    spec = EnvSpec(episode_steps=400, **kwargs)  # type: ignore[arg-type]
    assert spec.wind_mean_distribution == kwargs["wind_mean_distribution"]
    means = _episode_means(spec, 12)
    assert np.ptp(means) > 2.0
    sigma = 3.0 * 0.14 * (0.75 * hi + 5.6)
    assert (means > lo - sigma).all() and (means < hi + sigma).all()
    assert np.array_equal(means, _episode_means(spec, 12))
    batch = BatchEnv(spec, 3, seed=0)  # lane i: seed i, episode 0
    summary, _ = rollout(spec, "baseline", [0, 1, 2])
    lanes = batch.episode_info()["wind_mean_m_s"]
    assert lanes == pytest.approx(summary["mean_wind_m_s"].to_numpy(), rel=1e-9)


def test_fixed_mean_is_unchanged() -> None:
    """The default draws nothing: the episodes are those of before (the same records)."""
    a = _episode_means(EnvSpec(episode_steps=400), 3)
    b = _episode_means(EnvSpec(episode_steps=400, wind_mean_distribution="fixed"), 3)
    assert np.array_equal(a, b)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(wind_mean_distribution="uniform", wind_mean_range_m_s=(2.0, 20.0)), "wind_mean_range_m_s = 2"),
        (dict(wind_mean_distribution="bins", wind_mean_bins_m_s=[6.0, 26.0]), "wind_mean_bins_m_s = 26"),
        (dict(wind_mean_distribution="bins"), "needs wind_mean_bins_m_s"),
        (dict(wind_mean_distribution="gauss"), "wind_mean_distribution must be"),
        (dict(wind_mean_bins_m_s=[6.0]), "wind_mean_bins_m_s is for"),
        (dict(wind_mean_distribution="uniform", wind=WindSeries.steady(8.0)), "recorded wind"),
    ],
)
def test_bad_mean_wind_names_the_argument(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(errors.ConfigError, match=match):
        EnvSpec(**kwargs)  # type: ignore[arg-type]


def test_backwards_range_is_out_of_range() -> None:
    with pytest.raises(errors.OutOfRangeError, match="wind_mean_range_m_s"):
        EnvSpec(wind_mean_distribution="uniform", wind_mean_range_m_s=(20.0, 5.0))


def test_operating_curve_figure() -> None:
    """The figure draws every panel from the table, with no NaN in what it draws."""
    from turbo.experiments.power_curve import COLUMNS, power_curve
    from turbo.plots import OPERATING_PANELS, operating_curve

    curve = power_curve(winds_m_s=[6.0, 10.0, 14.0], duration_s=10.0, average_s=5.0)
    assert tuple(curve.columns) == COLUMNS and curve.height == 3
    fig = operating_curve(curve)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in visible] == [label for _, _, label in OPERATING_PANELS]
    for ax, (column, scale, _) in zip(visible, OPERATING_PANELS):
        (line,) = ax.get_lines()
        y = np.asarray(line.get_ydata(), dtype=float)
        assert np.isfinite(y).all() and np.allclose(y, curve[column].to_numpy() * scale)
    with pytest.raises(errors.InputError, match="no rows"):
        operating_curve(curve.clear())


def test_power_curve_doctest() -> None:
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module("turbo.experiments.power_curve"))
    assert result.attempted > 0 and result.failed == 0


def test_iea15_gym_env_by_name_passes_check_env(iea: object) -> None:
    """`turbo/Turbine-v0` takes a shipped deck's name or a .fst path (picklable keywords), and
    its single and vector envs are the plant on that deck."""
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    from turbo.envs import ANY_TURBINE_ENV_ID
    from turbo.turbines import resolve_turbine

    env = gym.make(ANY_TURBINE_ENV_ID, turbine=str(IEA_FST), wind_mean_m_s=12.0, episode_steps=200)
    check_env(env.unwrapped)
    spec = env.unwrapped.spec_plant  # type: ignore[attr-defined]
    assert spec.rated_power_w == pytest.approx(15e6) and spec.turbine_hub_height_m == pytest.approx(150.0)
    assert resolve_turbine(str(IEA_FST)) is resolve_turbine(IEA_FST)  # read once per process
    envs = gym.make_vec(
        ANY_TURBINE_ENV_ID, num_envs=3, turbine=str(IEA_FST), wind_mean_m_s=12.0, episode_steps=50
    )
    obs, info = envs.reset(seed=4)
    assert obs.shape == (3, 2) and np.all(np.isfinite(obs)) and np.all(info["wind_mean_m_s"] > 0)
    for _ in range(50):
        obs, *_ = envs.step(np.zeros((3, 2), dtype=np.float32))
    assert np.all(np.isfinite(obs))
    with pytest.raises(errors.ConfigError, match="turbine must be"):
        gym.make(ANY_TURBINE_ENV_ID, turbine=15)
    with pytest.raises(errors.DeckError, match="no_such.fst"):
        gym.make(ANY_TURBINE_ENV_ID, turbine="no_such.fst")
