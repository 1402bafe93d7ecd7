"""stable-baselines3 trains on the single env as Gymnasium makes it, with no wrappers of ours."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import turbo  # noqa: F401  (registers the environments)
from stable_baselines3 import TD3
from turbo.envs import ENV_ID


def test_sb3_td3_trains_and_predicts() -> None:
    env = gym.make(ENV_ID, case="A", episode_steps=100)
    model = TD3("MlpPolicy", env, learning_starts=100, batch_size=64, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=300)  # three episodes: autoreset and time-limit handling included
    assert model.num_timesteps == 300
    obs, _ = env.reset(seed=1)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (2,) and env.action_space.contains(action.astype(np.float32))
    batch, _ = model.predict(np.stack([obs, obs]), deterministic=True)
    assert batch.shape == (2, 2)
    env.close()
