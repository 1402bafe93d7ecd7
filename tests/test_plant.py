"""The plant from Python: filter against scipy, wind, environments, native rollouts, bad input."""

from __future__ import annotations

import pathlib

import numpy as np
import polars as pl
import pytest
from scipy.signal import butter, sosfilt, sosfilt_zi, sosfreqz

from turbo import errors
from turbo.plant import BatchEnv, EnvSpec, TurbineParams, WindSeries, butter_lowpass, lowpass, rollout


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
        assert np.max(np.abs(lowpass(y, order=order, cutoff=cutoff, fs=fs) - sosfilt(butter(order, cutoff, fs=fs, output="sos"), y))) < 1e-9


def test_kaimal_record_is_reproducible_and_turbulent() -> None:
    a = WindSeries.kaimal(seed=3)
    b = WindSeries.kaimal(seed=3)
    assert np.array_equal(a.speed, b.speed) and a.speed.size == 4001
    ti = np.mean([WindSeries.kaimal(seed=s, duration=3600.0, turbulence_class="C").speed.std() for s in range(4)]) / 10.5
    assert ti == pytest.approx(0.12 * (0.75 * 10.5 + 5.6) / 10.5, rel=0.05)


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


def test_native_rollouts(spec: EnvSpec) -> None:
    full = EnvSpec(case="A")
    summaries, logs = rollout(full, "baseline", seeds=[0, 1], log=True)
    assert isinstance(summaries, pl.DataFrame) and summaries.height == 2
    assert logs is not None and logs[0].height == 4000 and "power" in logs[0].columns
    s = summaries.row(0, named=True)
    assert 0.85 < s["capture_fraction"] < 1.05
    assert s["aero_energy"] == pytest.approx(s["electrical_energy"] + s["loss_energy"] + s["delta_kinetic_energy"], rel=1e-6)
    pi, _ = rollout(full, "pi", seeds=[0])
    lin, _ = rollout(full, "linear", seeds=[0], w=(0.0, 0.0, 0.0, 0.0))
    assert pi.height == lin.height == 1
    # The zero linear law holds the initial torque; it tracks worse than the baseline.
    assert lin["total_reward"][0] < summaries["total_reward"][0]


def test_load_case_with_bem() -> None:
    spec_b = EnvSpec(case="B", aero="bem", episode_steps=100, reference_forces=(2.0e5, 5.0e4, 5.0e4))
    summaries, _ = rollout(spec_b, "pi", seeds=[0])
    assert summaries["mean_abs_fy"][0] > 1e3 and summaries["mean_flap_moment"][0] > 1e6


def test_turbine_params_file(tmp_path: pathlib.Path) -> None:
    p = TurbineParams.nrel5mw()
    path = tmp_path / "turbine.toml"
    path.write_text(p.to_toml())
    q = TurbineParams.load(path)
    assert q.total_inertia == pytest.approx(38_759_227 + 97**2 * 534.116)
    path.write_text("gearbox_ratio = 97.0\n")
    with pytest.raises(errors.ConfigError, match="missing field"):
        TurbineParams.load(path)


def test_bad_input(spec: EnvSpec, tmp_path: pathlib.Path) -> None:
    env = BatchEnv(spec, num_envs=2)
    with pytest.raises(errors.ShapeError, match=r"actions must have shape \(2, 2\)"):
        env.step(np.zeros((3, 2)))
    with pytest.raises(errors.ConfigError, match="unknown observation channel"):
        EnvSpec(channels=["speed"])
    with pytest.raises(errors.ConfigError, match="reference_forces"):
        EnvSpec(case="B", aero="bem")
    with pytest.raises(errors.OutOfRangeError, match="load reward needs BEM"):
        EnvSpec(case="B", reference_forces=(1.0, 1.0, 1.0))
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
        lowpass(np.zeros(3), cutoff=30.0)


def test_baseline_settles_near_the_optimum_in_steady_region2_wind(spec: EnvSpec) -> None:
    tsr_opt, cp_max = spec.optimum
    assert 7.0 < tsr_opt < 8.0 and 0.47 < cp_max < 0.49
    steady = EnvSpec(case="A", wind=WindSeries.steady(8.0), noise_sigma=0.0, episode_steps=8000)
    summaries, logs = rollout(steady, "baseline", seeds=[0], log=True)
    assert logs is not None
    tsr_end = logs[0]["tsr"].to_numpy()[-1]
    # DISCON's K (2.332 N m/(rad/s)^2) is tuned for a slightly different Cp curve than ours.
    assert tsr_end == pytest.approx(tsr_opt, rel=0.03)
    assert summaries["capture_fraction"][0] > 0.99
