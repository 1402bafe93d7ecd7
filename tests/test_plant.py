"""The plant from Python: filter against scipy, wind, environments, native rollouts, bad input."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import polars as pl
import pytest
from scipy.signal import butter, sosfilt, sosfilt_zi, sosfreqz
from turbo import errors
from turbo.errors import ShapeError
from turbo.plant import (
    BatchEnv,
    EnvSpec,
    TurbineParams,
    WindSeries,
    butter_lowpass,
    kaimal_psd,
    lowpass,
    rollout,
    summarise,
)


@pytest.fixture(scope="module")
def spec() -> EnvSpec:
    return EnvSpec(case="A", episode_steps=200)


def test_butterworth_equals_scipy() -> None:
    x = 10.5 + np.random.default_rng(0).normal(0.0, 1.0, 4000)
    sos = butter(5, 0.25, fs=40, output="sos")
    assert np.max(np.abs(lowpass(x) - sosfilt(sos, x))) < 1e-9
    zi = sosfilt_zi(sos) * x[0]
    assert np.max(np.abs(lowpass(x, steady=True) - sosfilt(sos, x, zi=zi)[0])) < 1e-9
    # Same transfer function, whatever the section pairing.
    _, h_ours = sosfreqz(butter_lowpass(), worN=512, fs=40)
    _, h_ref = sosfreqz(sos, worN=512, fs=40)
    assert np.max(np.abs(h_ours - h_ref)) < 1e-10
    for order, cutoff, fs in [(2, 1.0, 100.0), (3, 0.1, 10.0), (8, 4.0, 20.0)]:
        y = np.sin(np.arange(500) * 0.2)
        assert (
            np.max(
                np.abs(
                    lowpass(y, order=order, cutoff_hz=cutoff, fs_hz=fs)
                    - sosfilt(butter(order, cutoff, fs=fs, output="sos"), y)
                )
            )
            < 1e-9
        )


def test_kaimal_record_is_reproducible_and_turbulent() -> None:
    a = WindSeries.kaimal(seed=3)
    b = WindSeries.kaimal(seed=3)
    assert np.array_equal(a.speed, b.speed) and a.speed.size == 4001
    ti = (
        np.mean(
            [WindSeries.kaimal(seed=s, duration_s=3600.0, turbulence_class="C").speed.std() for s in range(4)]
        )
        / 10.5
    )
    assert ti == pytest.approx(0.12 * (0.75 * 10.5 + 5.6) / 10.5, rel=0.05)


def test_kaimal_psd_is_iec_and_what_the_synthesis_draws() -> None:
    f = np.array([0.0, 0.01, 0.1, 1.0])
    sigma, length = 0.14 * (0.75 * 10.5 + 5.6), 8.1 * 0.7 * 60.0  # IEC 61400-1 ed. 3, class B
    expected = 4 * sigma**2 * (length / 10.5) / (1 + 6 * f * length / 10.5) ** (5 / 3)
    np.testing.assert_allclose(kaimal_psd(f, mean_m_s=10.5), expected, rtol=1e-14)
    # The periodogram of long records averages to the spectrum (band 0.05..1 Hz).
    dt, samples = 0.025, 144_000  # one hour
    grid = np.fft.rfftfreq(samples, dt)
    band = (grid > 0.05) & (grid < 1.0)
    records = [WindSeries.kaimal(seed=s, duration_s=samples * dt).speed[:-1] - 10.5 for s in range(3)]
    psd = np.mean([2 * dt / samples * np.abs(np.fft.rfft(u)) ** 2 for u in records], axis=0)
    ratio = psd[band].mean() / kaimal_psd(grid[band], mean_m_s=10.5).mean()
    assert ratio == pytest.approx(1.0, rel=0.1)
    for name, bad in (
        ("mean_m_s", {"mean_m_s": 0.0}),
        ("mean_m_s", {"mean_m_s": math.nan}),
        ("hub_height_m", {"mean_m_s": 10.0, "hub_height_m": -1.0}),
    ):
        with pytest.raises((errors.OutOfRangeError, errors.NonFiniteError), match=name):
            kaimal_psd(f, **bad)
    with pytest.raises(errors.OutOfRangeError, match="f_hz"):
        kaimal_psd(np.array([-1.0]), mean_m_s=10.5)
    with pytest.raises(errors.ConfigError, match="turbulence_class"):
        kaimal_psd(f, mean_m_s=10.5, turbulence_class="D")


def test_rotor_effective_wind_is_the_disc_average_of_iecs_coherence() -> None:
    """The rotor-effective spectrum against the source's average, computed here independently:
    RAFT's closed form (modified Struve and Bessel functions) of IEC's exponential coherence over
    a disc, and a scipy quadrature over the distance between two points of the disc."""
    from scipy.integrate import quad
    from scipy.special import iv, modstruve

    mean, length = 14.0, 8.1 * 42.0  # IEC 61400-1: L_c = 8.1 Lambda_1, Lambda_1 = 42 m above 60 m
    f = np.array([0.0, 0.002, 0.01, 0.03, 0.1, 0.5, 2.0])
    point = kaimal_psd(f, mean_m_s=mean, hub_height_m=150.0)
    kappa = 12 * np.sqrt((f / mean) ** 2 + (0.12 / length) ** 2)
    last = np.ones_like(f)
    for radius in (10.0, 63.0, 120.0):
        chi = kaimal_psd(f, mean_m_s=mean, hub_height_m=150.0, rotor_radius_m=radius) / point
        x = 2 * radius * kappa
        closed = (2 / (radius * kappa) ** 3) * (
            modstruve(1, x)
            - iv(1, x)
            - 2 / np.pi
            + radius * kappa * (-2 * modstruve(-2, x) + 2 * iv(2, x) + 1)
        )
        ok = x < 15  # the closed form cancels catastrophically beyond
        np.testing.assert_allclose(chi[ok], closed[ok], rtol=1e-6)

        def density(d: float, r: float = radius) -> float:
            s = d / (2 * r)
            return 4 * d / (np.pi * r * r) * (np.arccos(s) - s * np.sqrt(1 - s * s))

        for k, c in zip(kappa, chi):
            ref = quad(
                lambda d, k=k: density(d) * np.exp(-k * d),
                0,
                2 * radius,
                limit=400,
                points=[1e-3, 0.1, 1, 10],
            )[0]
            assert c == pytest.approx(ref, rel=1e-6)
        # It falls with frequency and with the radius.
        assert np.all(np.diff(chi) < 0) and np.all(chi < last) and chi[0] < 1
        last = chi
    # A 600-s record: the same phases, less variance, and the variance the spectrum says.
    kw = {"mean_m_s": mean, "hub_height_m": 150.0, "duration_s": 600.0, "seed": 4, "match_sigma": True}
    hub, disc = WindSeries.kaimal(**kw), WindSeries.kaimal(**kw, rotor_radius_m=120.0)
    grid = np.fft.rfftfreq(24_000, 0.025)[1:-1]
    s_hub = kaimal_psd(grid, mean_m_s=mean, hub_height_m=150.0)
    s_disc = kaimal_psd(grid, mean_m_s=mean, hub_height_m=150.0, rotor_radius_m=120.0)
    assert disc.speed[:-1].var() == pytest.approx(hub.speed[:-1].var() * s_disc.sum() / s_hub.sum(), rel=1e-9)
    assert np.corrcoef(hub.speed, disc.speed)[0, 1] > 0.5
    with pytest.raises(errors.OutOfRangeError, match="rotor_radius_m"):
        kaimal_psd(f, mean_m_s=mean, rotor_radius_m=0.0)


def test_rotor_effective_wind_in_the_env() -> None:
    """Off by default (the hub point, bit for bit); on, the episodes' wind is the disc's."""
    hub = EnvSpec(episode_steps=400)
    again = EnvSpec(episode_steps=400, rotor_effective_wind=False)
    disc = EnvSpec(episode_steps=400, rotor_effective_wind=True)
    a, _ = rollout(hub, "baseline", [0, 1], log=True)
    b, _ = rollout(again, "baseline", [0, 1], log=True)
    c, _ = rollout(disc, "baseline", [0, 1], log=True)
    assert a.equals(b)
    assert np.all(c["wind_ti"].to_numpy() < a["wind_ti"].to_numpy())
    with pytest.raises(errors.ConfigError, match="rotor_effective_wind"):
        EnvSpec(wind=WindSeries.steady(9.0), rotor_effective_wind=True)


def test_env_shapes_autoreset_and_flags(spec: EnvSpec) -> None:
    env = BatchEnv(spec, num_envs=3, seed=1)
    obs = env.reset(seed=1)
    assert obs.shape == (3, 2) and np.all(obs[:, 0] > 5)
    actions = np.zeros((3, 2))
    actions[0] = [np.nan, 0.0]
    actions[1] = [3.0, -3.0]
    obs, rew, term, trunc, info = env.step(actions)
    col = {c: i for i, c in enumerate(env.info_channels)}
    assert info[0, col["invalid_action"]] == 1.0 and info[1, col["pitch_saturated"]] == 1.0
    assert np.all(np.isfinite(obs)) and rew.shape == (3,)
    done = 1
    while not trunc[0]:
        obs, rew, term, trunc, info = env.step(np.zeros((3, 2)))
        done += 1
    assert done == spec.episode_steps and not term.any()
    obs, rew, term, trunc, info = env.step(np.zeros((3, 2)))  # the autoreset step
    assert np.all(rew == 0.0) and not trunc.any()


def test_same_seed_same_episode(spec: EnvSpec) -> None:
    runs = []
    for _ in range(2):
        env = BatchEnv(spec, num_envs=2, seed=5)
        env.reset(seed=5)
        runs.append(np.array([env.step(np.full((2, 2), 0.1))[1] for _ in range(20)]))
    assert np.array_equal(runs[0], runs[1])


@pytest.mark.parametrize("aero", ["surface", "bem"])
def test_a_step_log_summary_is_the_rollouts_summary(aero: str) -> None:
    # One summary implementation: the rollout's step logs, summarised, give its own summaries
    # bit for bit, but for the energies the plant integrates over its substeps (NaN).
    spec = EnvSpec(case="A", aero=aero, episode_steps=300)
    summaries, logs = rollout(spec, "pi", seeds=[3, 4], log=True)
    assert logs is not None
    ours = pl.concat([summarise(spec, log) for log in logs])
    assert ours.columns == EnvSpec.summary_columns()
    shared = [c for c in EnvSpec.summary_columns() if c not in EnvSpec.rollout_only_columns()]
    assert ours.select(shared).equals(summaries.select(shared))
    assert all(ours[c].is_nan().all() for c in EnvSpec.rollout_only_columns())
    assert summaries.columns == ["controller", "eval_seed", "episode", *EnvSpec.summary_columns()]
    with pytest.raises(ShapeError, match="no column"):
        summarise(spec, logs[0].drop("wind"))


def test_native_rollouts(spec: EnvSpec) -> None:
    full = EnvSpec(case="A")
    summaries, logs = rollout(full, "baseline", seeds=[0, 1], log=True)
    assert isinstance(summaries, pl.DataFrame) and summaries.height == 2
    assert logs is not None and logs[0].height == 4000 and "power" in logs[0].columns
    s = summaries.row(0, named=True)
    # Seed 0's 100 s average 11.5 m/s: gusts above rated, where no controller reaches the bound.
    assert 0.6 < s["capture_fraction"] < 1.05
    assert s["aero_energy_j"] == pytest.approx(
        s["electrical_energy_j"] + s["loss_energy_j"] + s["delta_kinetic_energy_j"], rel=1e-6
    )
    pi, _ = rollout(full, "pi", seeds=[0])
    lin, _ = rollout(full, "linear", seeds=[0], w=(0.0, 0.0, 0.0, 0.0))
    assert pi.height == lin.height == 1
    # The zero linear law holds the initial torque; it tracks worse than the baseline.
    assert lin["total_reward"][0] < summaries["total_reward"][0]


def test_load_case_with_bem() -> None:
    spec_b = EnvSpec(case="B", aero="bem", episode_steps=100, reference_loads={"fx": 4.0e5})
    summaries, _ = rollout(spec_b, "pi", seeds=[0])
    s = summaries.row(0, named=True)
    # Rotor totals: thrust, and in-plane forces that cancel under uniform inflow.
    assert s["mean_abs_fx_n"] > 1e5 and s["mean_abs_fy_n"] < 1e-6 * s["mean_abs_fx_n"]
    assert s["mean_abs_fz_n"] < 1e-6 * s["mean_abs_fx_n"] and s["mean_flap_moment_nm"] > 1e6
    # The reference blade's in-plane forces do not cancel.
    assert s["mean_abs_blade_fy_n"] > 1e3


def test_case_b_resolves_the_pis_reference_loads_on_its_own_winds() -> None:
    spec = EnvSpec(case="B", aero="bem", episode_steps=200)
    ref = spec.reference_loads
    assert ref is not None and set(ref) == {
        "power",
        "fx",
        "blade_fx",
        "blade_fy",
        "blade_fz",
        "fx_rate",
        "tower_my_rate",
    }
    assert 2e5 < ref["fx"] < 1e6 and 1e6 < ref["power"] < 5.1e6
    # Computed once per process: a second spec with the same settings gets the same numbers.
    assert EnvSpec(case="B", aero="bem", episode_steps=200).reference_loads == ref
    # Thrust comes with the surface lookup too, so case B runs there (without blade loads).
    fast = EnvSpec(case="B", episode_steps=200)
    assert fast.reference_loads is not None and fast.reference_loads["fx"] == pytest.approx(
        ref["fx"], rel=0.02
    )
    summaries, _ = rollout(fast, "pi", seeds=[0])
    assert math.isnan(summaries["mean_abs_fy_n"][0]) and math.isnan(
        summaries["flap_del_nm"][0] if "flap_del_nm" in summaries.columns else math.nan
    )
    # Explicit references win.
    assert EnvSpec(case="B", reference_loads={"fx": 1.0}).reference_loads["fx"] == 1.0  # type: ignore[index]


def test_every_controller_meets_the_same_speed_limit(spec: EnvSpec) -> None:
    assert spec.trip and spec.trip_rotor_speed_rad_s == pytest.approx(1.2 * spec.rated_rotor_speed_rad_s)
    summaries, _ = rollout(spec, "baseline", seeds=[0, 1, 2])
    assert not summaries["tripped"].any()
    assert (summaries["max_rotor_speed_rad_s"] < spec.trip_rotor_speed_rad_s).all()
    assert (summaries["time_above_rated_s"] >= summaries["time_above_1p1_rated_s"]).all()
    # A law that sheds torque in gusts runs the rotor away: it trips, and pays for every step left.
    long = EnvSpec(case="A", episode_steps=4000)
    runaway, _ = rollout(long, "linear", seeds=[0], w=[0.0, 0.0, -5.0, 0.0])
    r = runaway.row(0, named=True)
    assert r["tripped"] and r["steps"] < long.episode_steps
    assert r["total_reward"] < -2.0 * (long.episode_steps - r["steps"])
    free = EnvSpec(case="A", episode_steps=4000, trip=False)
    assert not rollout(free, "linear", seeds=[0], w=[0.0, 0.0, -5.0, 0.0])[0]["tripped"][0]


def test_episodes_start_from_trim_and_winds_differ_in_mean_and_intensity() -> None:
    spec = EnvSpec(case="A", episode_steps=400)
    summaries, _ = rollout(spec, "baseline", seeds=list(range(8)))
    assert summaries["mean_wind_m_s"].std() > 0.2 and summaries["wind_ti"].std() > 0.005
    # A 13 m/s wind starts at rated speed, not at lambda* (1.6 rad/s, 7 MW).
    high = EnvSpec(case="A", wind_mean_m_s=13.0, episode_steps=40)
    s, _ = rollout(high, "baseline", seeds=[0])
    assert s["max_rotor_speed_rad_s"][0] < 1.1 * high.rated_rotor_speed_rad_s
    old = EnvSpec(case="A", episode_steps=400, wind_record_s=None, initial="optimum")
    periodic, _ = rollout(old, "baseline", seeds=list(range(4)))
    assert periodic["mean_wind_m_s"].std() < 0.01


def test_episodes_cut_from_one_record() -> None:
    """`wind_episodes_per_record=k`: episode 0 keeps the default's wind, the next k - 1 play the
    record's next windows (the batch's lanes the same as rollouts), and the count is checked."""
    default = EnvSpec(case="A", episode_steps=400, wind_record_s=20.0)
    cut = EnvSpec(case="A", episode_steps=400, wind_record_s=20.0, wind_episodes_per_record=2)
    assert (default.wind_episodes_per_record, cut.wind_episodes_per_record) == (1, 2)
    seeds, episodes = [5, 5, 5, 6], [0, 1, 2, 0]
    ours, logs = rollout(cut, "baseline", seeds, episodes=episodes, log=True)
    theirs, _ = rollout(default, "baseline", seeds, episodes=episodes)
    assert logs is not None
    numeric = [c for c in ours.columns if ours[c].dtype.is_numeric()]
    a, b = ours.select(numeric).to_numpy(), theirs.select(numeric).to_numpy()
    same = [np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b)]
    # Episode 0 of each record is the default's episode; episode 1 is not, episode 2 starts a
    # new record (seeded by its own seed, as the default's episode 2).
    assert same == [True, False, True, True]
    # Episode 1 starts where episode 0's wind ends, in the steady state of that wind.
    batch = BatchEnv(cut, num_envs=1, seed=5)
    batch.reset(seed=5)
    first = batch.episode_info()["wind_mean_m_s"]
    obs, rew = np.zeros((1, 2)), np.zeros(1)
    term, trunc = np.zeros(1, dtype=bool), np.zeros(1, dtype=bool)
    info = np.zeros((1, len(batch.info_channels)))
    wind = []
    for _ in range(401):
        batch.step_into(np.zeros((1, 2)), obs, rew, term, trunc, info)
        wind.append(info[0, batch.info_channels.index("wind")])
    assert wind[-2] == logs[0]["wind"][-1]
    assert batch.episode_info()["episode"][0] == 1
    assert batch.episode_info()["wind_mean_m_s"][0] == pytest.approx(ours["mean_wind_m_s"][1], rel=1e-12)
    assert first[0] == pytest.approx(ours["mean_wind_m_s"][0], rel=1e-12)
    for bad in (0, 3):
        with pytest.raises(errors.OutOfRangeError, match="wind_episodes_per_record"):
            EnvSpec(episode_steps=400, wind_record_s=20.0, wind_episodes_per_record=bad)
    with pytest.raises(errors.ConfigError, match="wind_episodes_per_record"):
        EnvSpec(wind=WindSeries.steady(8.0), wind_episodes_per_record=2)


def test_turbine_params_file(tmp_path: pathlib.Path) -> None:
    p = TurbineParams.nrel5mw()
    path = tmp_path / "turbine.toml"
    path.write_text(p.to_toml())
    q = TurbineParams.load(path)
    assert q.total_inertia_kg_m2 == pytest.approx(38_759_227 + 97**2 * 534.116)
    path.write_text("gearbox_ratio = 97.0\n")
    with pytest.raises(errors.ConfigError, match="missing field"):
        TurbineParams.load(path)


def test_bad_input(spec: EnvSpec, tmp_path: pathlib.Path) -> None:
    env = BatchEnv(spec, num_envs=2)
    with pytest.raises(errors.ShapeError, match=r"actions must have shape \(2, 2\)"):
        env.step(np.zeros((3, 2)))
    with pytest.raises(errors.ConfigError, match="unknown observation channel"):
        EnvSpec(channels=["speed"])
    with pytest.raises(errors.ConfigError, match='reference_loads: unknown key "fy"'):
        EnvSpec(case="B", reference_loads={"fy": 1.0})
    with pytest.raises(errors.OutOfRangeError, match="blade's loads need BEM"):
        EnvSpec(case="B", loads="blade", reference_loads={"blade_fx": 1.0, "blade_fy": 1.0, "blade_fz": 1.0})
    with pytest.raises(errors.ConfigError, match="loads must be"):
        EnvSpec(case="B", loads="tower")
    with pytest.raises(errors.OutOfRangeError, match="weight_overspeed"):
        EnvSpec(weight_overspeed=-1.0)
    with pytest.raises(errors.OutOfRangeError, match="trip speed"):
        EnvSpec(trip_speed_rad_s=1.0)
    # A record too long to allocate is refused before anything is allocated.
    with pytest.raises(errors.OutOfRangeError, match="wind record duration / dt"):
        EnvSpec(wind_record_s=1e12)
    with pytest.raises(errors.OutOfRangeError, match="wind record duration"):
        EnvSpec(wind_record_s=50.0)
    with pytest.raises(errors.ConfigError, match="'linear' needs w"):
        rollout(spec, "linear", seeds=[0])
    bad = tmp_path / "w.csv"
    bad.write_text("time_s,wind_speed_m_s\n0,9\n1,x\n")
    with pytest.raises(errors.WindFileError, match="line 3"):
        WindSeries.from_csv(bad)
    with pytest.raises(errors.WindFileError, match="byte 0"):
        (tmp_path / "f.bts").write_bytes(b"\x01\x00\x00")
        WindSeries.from_turbsim(tmp_path / "f.bts")
    with pytest.raises(errors.OutOfRangeError, match="filter cutoff"):
        lowpass(np.zeros(3), cutoff_hz=30.0)


def test_baseline_settles_near_the_optimum_in_steady_region2_wind(spec: EnvSpec) -> None:
    tsr_opt, cp_max = spec.optimum
    assert 7.0 < tsr_opt < 8.0 and 0.47 < cp_max < 0.49
    steady = EnvSpec(case="A", wind=WindSeries.steady(8.0), noise_sigma_m_s=0.0, episode_steps=8000)
    summaries, logs = rollout(steady, "baseline", seeds=[0], log=True)
    assert logs is not None
    tsr_end = logs[0]["tsr"].to_numpy()[-1]
    # DISCON's K (2.332 N m/(rad/s)^2) is tuned for a slightly different Cp curve than ours.
    assert tsr_end == pytest.approx(tsr_opt, rel=0.03)
    assert summaries["capture_fraction"][0] > 0.99
