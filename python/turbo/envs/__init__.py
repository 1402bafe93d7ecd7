"""Gymnasium environments of turbo, registered as ``turbo/NREL5MW-v0`` and, for any turbine
(``turbine=`` a shipped deck's name or a ``.fst`` path), ``turbo/Turbine-v0``.

>>> import gymnasium as gym
>>> import turbo  # registers the environments
>>> env = gym.make("turbo/NREL5MW-v0", case="A", episode_steps=100)
>>> obs, info = env.reset(seed=0)
>>> obs.shape, obs.dtype
((2,), dtype('float32'))
>>> envs = gym.make_vec("turbo/NREL5MW-v0", num_envs=4, case="A", episode_steps=100)
>>> envs.reset(seed=0)[0].shape
(4, 2)

`TurbineSB3VecEnv` and `make_sb3_vec_env` (stable-baselines3's ``VecEnv`` over the native batch)
live in `turbo.envs.sb3`; importing them from here loads stable-baselines3 on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import gymnasium

from turbo.envs.single import TurbineEnv
from turbo.envs.vector import TurbineVectorEnv

if TYPE_CHECKING:
    from turbo.envs.sb3 import TurbineSB3VecEnv as TurbineSB3VecEnv
    from turbo.envs.sb3 import make_sb3_vec_env as make_sb3_vec_env

# The SB3 names stay out of __all__, so that `from turbo.envs import *` needs no stable-baselines3.
__all__ = ["ANY_TURBINE_ENV_ID", "ENV_ID", "TurbineEnv", "TurbineVectorEnv"]

ENV_ID = "turbo/NREL5MW-v0"
#: The same environments on any turbine: ``turbine=`` a shipped deck's name, a ``.fst`` path or
#: a `turbo.turbines.Turbine` (default: the built-in NREL 5-MW).
ANY_TURBINE_ENV_ID = "turbo/Turbine-v0"

for _id in (ENV_ID, ANY_TURBINE_ENV_ID):
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point="turbo.envs.single:TurbineEnv",
            vector_entry_point="turbo.envs.vector:TurbineVectorEnv",
        )

_SB3 = ("TurbineSB3VecEnv", "make_sb3_vec_env")


def __getattr__(name: str) -> Any:
    # stable-baselines3 is optional: turbo.envs.sb3 is imported on first use only.
    if name in _SB3:
        from turbo.envs import sb3

        return getattr(sb3, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
