"""Gymnasium environments of turbo, registered as ``turbo/NREL5MW-v0``.

>>> import gymnasium as gym
>>> import turbo  # registers the environments
>>> env = gym.make("turbo/NREL5MW-v0", case="A", episode_steps=100)
>>> obs, info = env.reset(seed=0)
>>> obs.shape, obs.dtype
((2,), dtype('float32'))
>>> envs = gym.make_vec("turbo/NREL5MW-v0", num_envs=4, case="A", episode_steps=100)
>>> envs.reset(seed=0)[0].shape
(4, 2)
"""

from __future__ import annotations

import gymnasium

from turbo.envs.single import TurbineEnv
from turbo.envs.vector import TurbineVectorEnv

__all__ = ["ENV_ID", "TurbineEnv", "TurbineVectorEnv"]

ENV_ID = "turbo/NREL5MW-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="turbo.envs.single:TurbineEnv",
        vector_entry_point="turbo.envs.vector:TurbineVectorEnv",
    )
