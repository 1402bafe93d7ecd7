"""Gymnasium face of the plant: check_env, registration, native vector env == SyncVectorEnv."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import turbo  # noqa: F401  (registers the environments)
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from turbo import errors
from turbo.envs import ENV_ID, TurbineEnv, TurbineVectorEnv


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(case="A", episode_steps=50),
        dict(case="A", episode_steps=50, channels=["pitch", "torque", "wind_raw", "tsr"], integrator="rk4"),
        dict(case="B", aero="bem", episode_steps=20),
    ],
)
def test_check_env(kwargs: dict[str, object]) -> None:
    check_env(gym.make(ENV_ID, **kwargs).unwrapped)


def test_registered_make_and_make_vec() -> None:
    env = gym.make(ENV_ID, case="A", episode_steps=50)
    obs, _ = env.reset(seed=3)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    vec = gym.make_vec(ENV_ID, num_envs=4, case="B", aero="bem", episode_steps=10)
    assert isinstance(vec.unwrapped, TurbineVectorEnv)
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, _ = vec.reset(seed=0)
    assert obs.shape == (4, 2)
    obs, rew, term, trunc, info = vec.step(np.zeros((4, 2), dtype=np.float32))
    assert rew.shape == (4,) and info["fy"].shape == (4,)


def test_native_vector_env_equals_sync_vector_env() -> None:
    kwargs = dict(case="A", episode_steps=30, channels=["pitch", "tsr"])
    n = 4
    native = TurbineVectorEnv(num_envs=n, **kwargs)
    sync = SyncVectorEnv(
        [lambda: TurbineEnv(**kwargs) for _ in range(n)], autoreset_mode=AutoresetMode.NEXT_STEP
    )
    o1, _ = native.reset(seed=11)
    o2, _ = sync.reset(seed=11)
    assert np.array_equal(o1, o2)
    rng = np.random.default_rng(0)
    for _ in range(75):  # two and a half episodes, two autoresets each
        a = rng.uniform(-1.2, 1.2, size=(n, 2)).astype(np.float32)
        r1 = native.step(a)
        r2 = sync.step(a)
        for x, y in zip(r1[:4], r2[:4]):
            assert np.array_equal(x, y)
    sync.close()


@pytest.mark.parametrize("copy", [True, False])
def test_vector_env_info_channels_and_copy(copy: bool) -> None:
    # The same steps with every channel, a subset and none; copy=False reuses the env's arrays.
    kwargs = dict(case="A", episode_steps=20)
    full = TurbineVectorEnv(num_envs=3, **kwargs)
    some = TurbineVectorEnv(num_envs=3, copy=copy, info_channels=["tsr", "power", "tsr"], **kwargs)
    none = TurbineVectorEnv(num_envs=3, copy=copy, info_channels=[], **kwargs)
    single = TurbineEnv(info_channels=["power"], **kwargs)
    for env in (full, some, none):
        env.reset(seed=5)
    single.reset(seed=5)
    rng = np.random.default_rng(1)
    previous = None
    for _ in range(45):  # two autoresets
        a = rng.uniform(-1.0, 1.0, size=(3, 2)).astype(np.float32)
        r_full, r_some, r_none = full.step(a), some.step(a), none.step(a)
        s_obs, s_rew, *_, s_info = single.step(a[0])
        for x, y, z in zip(r_full[:4], r_some[:4], r_none[:4]):
            assert np.array_equal(x, y) and np.array_equal(x, z)
        assert r_full[0].dtype == np.float32 and r_full[1].dtype == np.float64
        assert list(r_some[4]) == ["tsr", "power"] and r_none[4] == {}
        for c in ("tsr", "power"):
            assert np.array_equal(r_some[4][c], r_full[4][c])
        assert list(s_info) == ["power"] and s_info["power"] == r_full[4]["power"][0]
        assert np.array_equal(s_obs, r_full[0][0]) and s_rew == r_full[1][0]
        if previous is not None:
            # Fresh arrays per step with copy=True; the env's own, overwritten, with copy=False.
            assert (previous is r_some[0]) == (not copy)
        previous = r_some[0]
    with pytest.raises(errors.ConfigError, match="unknown channels"):
        TurbineVectorEnv(num_envs=2, info_channels=["power_w"])
    with pytest.raises(errors.ConfigError, match="info_channels"):
        TurbineEnv(info_channels="power")


def test_float32_observations_round_the_float64_ones() -> None:
    from turbo.plant import BatchEnv, EnvSpec

    spec = EnvSpec(case="A", episode_steps=30, channels=["pitch", "torque", "wind_raw", "tsr"])
    a64, a32 = BatchEnv(spec, num_envs=70, seed=2), BatchEnv(spec, num_envs=70, seed=2)
    n, d, m = 70, spec.obs_dim, len(EnvSpec.info_channels())
    o64, o32 = np.zeros((n, d)), np.zeros((n, d), dtype=np.float32)
    bufs = [(np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)) for _ in range(2)]
    info = np.zeros((n, m))
    rng = np.random.default_rng(3)
    for _ in range(65):
        a = rng.uniform(-1.0, 1.0, size=(n, 2))
        a64.native.step_into(a, o64, *bufs[0], info)
        a32.native.step_into(a, o32, *bufs[1], None)
        assert np.array_equal(o32, o64.astype(np.float32))
        assert all(np.array_equal(x, y) for x, y in zip(*bufs))
    with pytest.raises(errors.ShapeError, match="float64 or float32"):
        a64.native.step_into(a, o64.astype(np.int64), *bufs[0], info)


def test_bad_actions() -> None:
    env = TurbineEnv(episode_steps=10)
    env.reset(seed=0)
    with pytest.raises(gym.error.InvalidAction):
        env.step(np.zeros(3, dtype=np.float32))
    vec = TurbineVectorEnv(num_envs=2, episode_steps=10)
    vec.reset(seed=0)
    with pytest.raises(errors.ShapeError, match=r"shape \(2, 2\)"):
        vec.step(np.zeros((3, 2), dtype=np.float32))
    obs, rew, *_, info = vec.step(np.array([[np.nan, 0.0], [0.0, 0.0]], dtype=np.float32))
    assert info["invalid_action"][0] == 1.0 and np.all(np.isfinite(obs))


def test_reset_info_names_the_episode_and_its_start() -> None:
    from turbo.plant import EnvSpec, rollout

    env = gym.make(ENV_ID, episode_steps=400)
    _, first = env.reset(seed=3)
    obs, second = env.reset()
    assert (first["env_seed"], first["episode"], second["env_seed"], second["episode"]) == (3, 0, 3, 1)
    assert second["initial_rotor_speed_rad_s"] == pytest.approx(float(obs[1]), rel=1e-6)  # float32 obs
    # The episode's wind statistics are its summary's, bit for bit.
    summary, logs = rollout(EnvSpec(episode_steps=400), "pi", [3], episodes=[1], log=True)
    assert logs is not None
    assert second["wind_mean_m_s"] == summary["mean_wind_m_s"][0]
    assert second["wind_ti"] == summary["wind_ti"][0] and 0.0 < second["wind_ti"] < 0.3
    assert logs[0]["initial_rotor_speed"][0] == second["initial_rotor_speed_rad_s"]
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", episode_steps=400)
    _, infos = vec.reset(seed=2)
    assert infos["env_seed"].tolist() == [2, 3, 4] and infos["episode"].tolist() == [0, 0, 0]
    assert infos["wind_mean_m_s"][1] == first["wind_mean_m_s"]
