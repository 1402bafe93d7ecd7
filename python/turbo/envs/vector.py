"""The native vector environment: the batched Rust env behind Gymnasium's `VectorEnv`."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from turbo.envs.spaces import action_space, observation_space
from turbo.errors import ShapeError
from turbo.plant import BatchEnv, spec_from_keywords


class TurbineVectorEnv(VectorEnv[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[Any]]):
    """``num_envs`` turbines stepped in parallel in Rust, NEXT_STEP autoreset.

    It equals a ``SyncVectorEnv`` of `TurbineEnv` with the same seeds, bit for bit. ``info``
    maps each plant channel to an array over the sub-envs; ``reset()``'s info maps the keys of
    `TurbineEnv`'s reset info to arrays over the sub-envs.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, **kwargs: Any) -> None:
        self.spec_plant = spec_from_keywords(**kwargs)
        self.num_envs = num_envs
        self._env = BatchEnv(self.spec_plant, num_envs=num_envs, seed=0)
        self._native = self._env.native
        self.single_observation_space = observation_space(self.spec_plant)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._obs = np.zeros((num_envs, self.spec_plant.obs_dim))
        self._rew = np.zeros(num_envs)
        self._term = np.zeros(num_envs, dtype=bool)
        self._trunc = np.zeros(num_envs, dtype=bool)
        self._info_channels = tuple(self._env.info_channels)
        self._n_info = len(self._info_channels)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        if isinstance(seed, list):
            raise ShapeError("TurbineVectorEnv.reset takes one seed (sub-env i gets seed + i), not a list")
        super().reset(seed=seed)
        obs = self._env.reset(seed).astype(np.float32)
        return obs, self._env.episode_info()

    def step(
        self, actions: npt.NDArray[np.float32]
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, Any],
    ]:
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 2):
            raise ShapeError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
        # A fresh channel-major info array per step: the info dict's arrays are its rows.
        info_rows = np.empty((self._n_info, self.num_envs))
        self._native.step_into(
            a, self._obs, self._rew, self._term, self._trunc, info_rows, info_layout="channel"
        )
        info = dict(zip(self._info_channels, info_rows))
        return self._obs.astype(np.float32), self._rew.copy(), self._term.copy(), self._trunc.copy(), info
