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
