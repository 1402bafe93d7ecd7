"""The structural plant (``EnvSpec(plant="structural")``): its channels, its envs, and the
OpenFAST v5.0 reference case ``fixed_vs_8ms`` (tests/data/openfast: steady 8 m/s, ServoDyn's
simple variable-speed law, pitch 0, started from OpenFAST's own initial state)."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import polars as pl
import pytest
import turbo.envs  # noqa: F401  (registers the envs)
from gymnasium.utils.env_checker import check_env
from turbo.analysis.rainflow import damage_equivalent_load
from turbo.errors import ConfigError
from turbo.plant import BatchEnv, EnvSpec, WindSeries, rollout

DATA = Path(__file__).parent / "data" / "openfast"
RPM = np.pi / 30.0
GEARBOX = 97.0
STRUCTURAL = [
    "TwrBsMyt",
    "TwrBsMxt",
    "LSShftTq",
    "TTDspFA",
    "TTDspSS",
    "YawBrTAxp",
    "YawBrTAyp",
    "Q_DrTr",
    "RootMxb1",
    "RootMyb1",
]


def simple_vs_torque_nm(generator_rpm: float) -> float:
    """ServoDyn's simple variable-speed law of the reference deck (its README gives the formula)."""
    rated_rpm, rated_nm, k2, slip = 1161.963, 43093.55, 0.0255764, 0.10
    sync = rated_rpm / (1 + slip)
    slope = rated_nm / (rated_rpm - sync)
    transition = (slope - np.sqrt(slope * slope - 4 * k2 * slope * sync)) / (2 * k2)
    if generator_rpm < transition:
        return k2 * generator_rpm**2
    if generator_rpm < rated_rpm:
        return slope * (generator_rpm - sync)
    return rated_nm


def play_fixed_vs(aero: str, substeps: int = 1) -> pl.DataFrame:
    """turbo's run of ``fixed_vs_8ms``: 150 s at dt 0.025 s, the law applied through the torque
    actuator's rate (ServoDyn applies it at once; the rate limit never binds here)."""
    dt = 0.025
    steps = int(150 / dt)
    torque = simple_vs_torque_nm(881.73)
    spec = EnvSpec(
        plant="structural",
        aero=aero,
        structural_substeps=substeps,
        wind=WindSeries.steady(8.0),
        episode_steps=steps,
        noise_sigma_m_s=0.0,
        trip=False,
        initial="given",
        initial_conditions={"rotor_speed_rad_s": 9.09 * RPM, "generator_torque_nm": torque},
    )
    env = BatchEnv(spec, num_envs=1, seed=0)
    env.reset(seed=0)
    channels = EnvSpec.info_channels()
    i_torque, i_gen = channels.index("torque"), channels.index("generator_speed_lss")
    generator = 9.09 * RPM
    rows = np.empty((steps, len(channels)))
    for k in range(steps):
        want = simple_vs_torque_nm(generator * GEARBOX / RPM)
        _, _, _, _, info = env.step(np.array([[0.0, (want - torque) / dt / 15_000.0]]))
        rows[k] = info[0]
        torque, generator = info[0, i_torque], info[0, i_gen]
    frame = pl.DataFrame(rows, schema=list(channels))
    return frame.with_columns(time=pl.Series(dt * np.arange(1, steps + 1)))


@pytest.fixture(scope="module")
def openfast() -> pl.DataFrame:
    return pl.read_csv(DATA / "fixed_vs_8ms.csv")


@pytest.mark.parametrize("aero", ["surface", "bem"])
def test_fixed_vs_8ms_against_openfast(openfast: pl.DataFrame, aero: str) -> None:
    ours = play_fixed_vs(aero)
    t = openfast["Time"].to_numpy()
    at = lambda name, scale=1.0: np.interp(t, ours["time"].to_numpy(), ours[name].to_numpy()) / scale  # noqa: E731
    last = t >= 120.0
    # Mean electrical power over the last 30 s within 1 %.
    power = at("power", 1e3)[last].mean()
    assert power == pytest.approx(openfast["GenPwr"].to_numpy()[last].mean(), rel=0.01)
    # Rotor speed: RMS difference over the whole record under 1 % of rated.
    speed = at("rotor_speed", RPM)
    rms = np.sqrt(np.mean((speed - openfast["RotSpeed"].to_numpy()) ** 2))
    assert rms < 0.01 * 12.1
    # Tower-base fore-aft moment and tower-top deflection: means of the last 30 s within 3 %.
    for name, scale in [("TwrBsMyt", 1e3), ("TTDspFA", 1.0), ("LSShftTq", 1e3)]:
        assert at(name, scale)[last].mean() == pytest.approx(openfast[name].to_numpy()[last].mean(), rel=0.03)
    # The whole record, start transient included, under 10 % of OpenFAST's standard deviation:
    # the transient's decay is aerodynamic damping, from the apex's translation and the
    # nacelle's pitching alike (docs/structure.md).
    for name, scale in [("TwrBsMyt", 1e3), ("TTDspFA", 1.0)]:
        theirs = openfast[name].to_numpy()
        e = np.sqrt(np.mean((at(name, scale) - theirs) ** 2)) / theirs.std()
        assert e < 0.10, (name, e)


def test_tower_del_converges_in_substeps() -> None:
    """Halving the structural sub-step at the same 0.025-s control step, loads taken at 20 Hz,
    changes the tower-base fore-aft DEL of a 600-s turbulent case at 10.5 m/s (class B, the
    baseline) by under 0.5 %."""
    dels = []
    for substeps in (1, 2):
        spec = EnvSpec(plant="structural", structural_substeps=substeps, episode_steps=24_000)
        _, logs = rollout(spec, "baseline", seeds=[0], log=True)
        assert logs is not None
        series = logs[0]["TwrBsMyt"].to_numpy()[1::2]
        dels.append(damage_equivalent_load(series, wohler_m=4.0, duration_s=600.0, bins=100))
    assert dels[1] == pytest.approx(dels[0], rel=0.005)


def test_rigid_plant_reports_no_structure() -> None:
    assert EnvSpec.structural_info_channels() == [*STRUCTURAL[:-2], "generator_speed_lss", *STRUCTURAL[-2:]]
    summaries, logs = rollout(EnvSpec(episode_steps=200), "baseline", seeds=[0], log=True)
    assert logs is not None
    for name in STRUCTURAL:
        assert (logs[0][name] == 0.0).all()
    assert logs[0]["generator_speed_lss"].to_numpy() == pytest.approx(logs[0]["rotor_speed"].to_numpy())


def test_structural_env_starts_in_equilibrium_and_plays() -> None:
    """From the trim, the tower and shaft start in static equilibrium: in steady wind with the
    baseline they barely move, and the loads are those of the operating point."""
    spec = EnvSpec(plant="structural", wind=WindSeries.steady(8.0), episode_steps=400, noise_sigma_m_s=0.0)
    _, logs = rollout(spec, "baseline", seeds=[0], log=True)
    assert logs is not None
    log = logs[0]
    for name in STRUCTURAL:
        assert np.isfinite(log[name].to_numpy()).all()
    fa = log["TTDspFA"].to_numpy()
    assert 0.15 < fa.mean() < 0.25  # OpenFAST: 0.199 m at 8 m/s
    assert fa.std() < 0.01 * fa.mean()
    # The shaft carries the aerodynamic torque.
    assert log["LSShftTq"].mean() == pytest.approx(log["aero_torque"].mean(), rel=0.01)


def test_structural_gym_env_passes_check_env() -> None:
    env = gym.make("turbo/NREL5MW-v0", plant="structural", episode_steps=100)
    check_env(env.unwrapped, skip_render_check=True)
    _, info = env.reset(seed=1)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert np.isfinite(info["TwrBsMyt"])
    assert info["TwrBsMyt"] > 1e6


MOTION = [
    "generator_speed_lss",
    "azimuth",
    "TTDspFA",
    "TTDspSS",
    "YawBrTVxp",
    "YawBrTVyp",
    "YawBrTAxp",
    "YawBrTAyp",
    "NcIMURAys",
    "RootMyc1",
    "RootMyc2",
    "RootMyc3",
]


def test_motion_observations_are_the_plants() -> None:
    """The motion channels observe what the info reports: the same deflections, accelerations
    and generator speed; the velocities integrate to the deflections; the nacelle's pitch
    acceleration is the fore-aft one times the mode's slope at the top; the azimuth turns at the
    rotor's speed."""
    spec = EnvSpec(plant="structural", episode_steps=400, channels=MOTION)
    assert spec.observation_channels == ["wind_filtered", "rotor_speed", *MOTION]
    env = BatchEnv(spec, num_envs=1, seed=3)
    obs = env.reset(seed=3)
    channels = EnvSpec.info_channels()
    col = {c: i for i, c in enumerate(spec.observation_channels)}
    assert obs[0, col["TTDspFA"]] > 0.1  # the trim's static deflection, before any step
    rows, infos = [], []
    for _ in range(400):
        obs, _, _, _, info = env.step(np.zeros((1, 2)))
        rows.append(obs[0])
        infos.append(info[0])
    o, i = np.array(rows), np.array(infos)
    for name in ["generator_speed_lss", "TTDspFA", "TTDspSS", "YawBrTAxp", "YawBrTAyp"]:
        np.testing.assert_array_equal(o[:, col[name]], i[:, channels.index(name)], err_msg=name)
    dt = spec.dt_s
    fa_from_velocity = o[0, col["TTDspFA"]] + np.cumsum(o[1:, col["YawBrTVxp"]]) * dt
    assert np.abs(fa_from_velocity - o[1:, col["TTDspFA"]]).max() < 0.02 * np.ptp(o[:, col["TTDspFA"]])
    slope = o[:, col["NcIMURAys"]] / o[:, col["YawBrTAxp"]]
    assert np.allclose(slope, 0.0185, rtol=0.01)  # TwFAM1Sh's slope at the top, per m
    turned = np.unwrap(o[:, col["azimuth"]])
    assert np.diff(turned) == pytest.approx(o[1:, col["rotor_speed"]] * dt, rel=0.02)


def test_motion_observations_on_the_rigid_plant() -> None:
    spec = EnvSpec(episode_steps=50, channels=["generator_speed_lss", "azimuth"])
    env = BatchEnv(spec, num_envs=2, seed=0)
    env.reset(seed=0)
    obs, *_ = env.step(np.zeros((2, 2)))
    np.testing.assert_array_equal(obs[:, 2], obs[:, 1])


def test_structural_gym_env_observes_the_tower() -> None:
    env = gym.make("turbo/NREL5MW-v0", plant="structural", episode_steps=100, channels=MOTION)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert obs.shape == (14,)


def test_structural_vector_env_matches_single() -> None:
    spec = EnvSpec(plant="structural", episode_steps=50, aero="bem")
    batch = BatchEnv(spec, num_envs=3, seed=4)
    single = BatchEnv(spec, num_envs=1, seed=4)
    batch.reset(seed=4)
    single.reset(seed=4)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(30, 3, 2))
    for a in actions:
        _, _, _, _, info = batch.step(a)
        _, _, _, _, info1 = single.step(a[:1])
        np.testing.assert_array_equal(info[0], info1[0])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"plant": "flexible"}, "plant must be 'rigid' or 'structural'"),
        ({"plant": "structural", "structural_substeps": 0}, "structural_substeps"),
        ({"initial": "given"}, "needs initial_conditions"),
        ({"initial_conditions": {"rotor_speed_rad_s": 1.0}}, "only with initial='given'"),
        ({"initial": "given", "initial_conditions": {"rotor_speed": 1.0}}, 'unknown key "rotor_speed"'),
        ({"initial": "given", "initial_conditions": {"tower_top_fa_m": float("nan")}}, "tower_top_fa_m"),
        ({"initial": "given", "initial_conditions": {"tower_top_fa_m": 0.5}}, "need plant='structural'"),
        (
            {"plant": "structural", "initial": "given", "initial_conditions": {"tower_top_ss_m": 1e9}},
            "tower_top_ss_m",
        ),
        ({"channels": ["YawBrTAxp"]}, "needs plant='structural'"),
        ({"case": "B", "loads": "tower_rate"}, "need plant='structural'"),
        ({"channels": ["TTDspFA_m"]}, "unknown observation channel"),
    ],
)
def test_structural_settings_are_checked(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises((ConfigError, ValueError), match=message):
        EnvSpec(**kwargs)  # type: ignore[arg-type]


def test_tower_rate_reward_is_power_against_the_tower_moments_rate() -> None:
    """Case B with loads='tower_rate': each step's r2 is power over the PI's mean power less
    weight_loads times |dTwrBsMyt/dt| over the PI's mean of it (0 on the first step), the speed
    penalty aside; the summary's mean |dTwrBsMyt/dt| is the same from a rollout and from its log."""
    spec = EnvSpec(
        case="B", plant="structural", loads="tower_rate", weight_loads=0.5, episode_steps=300, trip=False
    )
    ref = spec.reference_loads
    assert ref is not None and ref["tower_my_rate"] > 1e6
    summaries, logs = rollout(spec, "baseline", seeds=[3], log=True)
    assert logs is not None
    log = logs[0]
    rate = np.abs(np.diff(log["TwrBsMyt"].to_numpy(), prepend=np.nan)) / spec.dt_s
    rate[0] = 0.0
    want = log["power"].to_numpy() / ref["power"] - 0.5 * rate / ref["tower_my_rate"]
    above = log["rotor_speed"].to_numpy() > spec.rated_rotor_speed_rad_s
    np.testing.assert_allclose(log["reward"].to_numpy()[~above], want[~above], rtol=1e-9, atol=1e-12)
    assert summaries["mean_abs_tower_my_rate_nm_s"][0] == pytest.approx(rate.mean(), rel=1e-12)
    from turbo.plant import summarise

    again = summarise(spec, log)
    assert again["mean_abs_tower_my_rate_nm_s"][0] == summaries["mean_abs_tower_my_rate_nm_s"][0]
