"""The native vector environment: the batched Rust env behind Gymnasium's `VectorEnv`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from turbo.envs.spaces import action_space, check_render_mode, info_selection, observation_space
from turbo.errors import ArgumentError, ShapeError, TurboError
from turbo.plant import BatchEnv
from turbo.turbines import spec_with_turbine


class TurbineVectorEnv(VectorEnv[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[Any]]):
    """``num_envs`` turbines stepped in parallel in Rust, NEXT_STEP autoreset.

    It equals a ``SyncVectorEnv`` of `TurbineEnv` with the same seeds, bit for bit. ``info``
    maps each plant channel to an array over the sub-envs; ``reset()``'s info maps the keys of
    `TurbineEnv`'s reset info to arrays over the sub-envs.

    Rust writes the float32 observations, the rewards, the flags and the info straight into
    numpy arrays; Python neither copies nor casts them. ``copy=True`` (the default) gives each
    step fresh arrays. ``copy=False`` returns arrays the env owns, which the next step
    overwrites (as ``SyncVectorEnv(copy=False)`` does with its observations): the fastest form,
    for a loop that uses each step's results before the next step. ``info_channels`` picks the
    info's channels (None: all of ``EnvSpec.info_channels()``; ``[]``: an empty dict, and the
    step builds no info). The other keywords are those of `turbo.plant.EnvSpec`.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        *,
        copy: bool = True,
        info_channels: Sequence[str] | None = None,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        check_render_mode(render_mode)
        self.render_mode = render_mode
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer):
            raise ArgumentError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.spec_plant = spec_with_turbine(**kwargs)
        self.num_envs = int(num_envs)
        self.copy = copy
        self._env = BatchEnv(self.spec_plant, num_envs=num_envs, seed=0)
        self._native = self._env.native
        self.single_observation_space = observation_space(self.spec_plant)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._info_channels, self._info_rows = info_selection(info_channels)
        self._every_channel = len(self._info_rows) == len(self._env.info_channels)
        self._buffers = self._new_buffers()

    def _check_open(self) -> None:
        if self.closed:
            raise TurboError("this TurbineVectorEnv is closed: make a new one")

    def _new_buffers(
        self,
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.float64] | None,
    ]:
        n = self.num_envs
        # The info is channel-major: each of the dict's arrays is one contiguous row.
        info = np.empty((len(self._env.info_channels), n)) if self._info_rows else None
        return (
            np.empty((n, self.spec_plant.obs_dim), dtype=np.float32),
            np.empty(n),
            np.empty(n, dtype=np.bool_),
            np.empty(n, dtype=np.bool_),
            info,
        )

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        self._check_open()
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
        self._check_open()
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, 2):
            raise ShapeError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
        obs, rew, term, trunc, rows = self._new_buffers() if self.copy else self._buffers
        self._native.step_into(a, obs, rew, term, trunc, rows, info_layout="channel")
        if rows is None:
            info: dict[str, Any] = {}
        elif self._every_channel:
            info = dict(zip(self._info_channels, rows))
        else:
            info = {c: rows[k] for c, k in zip(self._info_channels, self._info_rows)}
        return obs, rew, term, trunc, info
