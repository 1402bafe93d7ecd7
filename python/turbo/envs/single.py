"""One turbine as a `gymnasium.Env`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from turbo.envs.spaces import action_space, check_render_mode, info_selection, observation_space
from turbo.plant import BatchEnv
from turbo.turbines import spec_with_turbine


class TurbineEnv(gym.Env[npt.NDArray[Any], npt.NDArray[Any]]):
    """The NREL 5-MW in region 2.5, as in the seed: ``case="A"`` (tracking) or ``"B"`` (loads).

    Keyword arguments are those of `turbo.plant.EnvSpec` (``case``, ``aero``, ``episode_steps``,
    ``wind``, ``channels``, ...). Observations are float32 ``[u_filtered, omega, extras...]``,
    actions float32 in [-1, 1]^2. ``info`` carries the plant's channels by name (power, tsr,
    pitch, torque, thrust, loads, saturation flags). Episodes end by truncation after
    ``episode_steps`` (4000 of 0.025 s by default) or by termination on enabled limits.
    Reproducibility comes from ``reset(seed=...)``; without one, episodes continue the
    sequence of the last seed (0 before any). ``info_channels`` picks the step info's channels
    (None: all; ``[]``: an empty dict, and the step builds no info).

    ``reset()``'s info says where the episode comes from and how it starts: ``env_seed`` and
    ``episode`` (its place in that seed's sequence, 0 the first), ``wind_mean_m_s`` and
    ``wind_ti`` of its true wind, and ``initial_rotor_speed_rad_s``, ``initial_pitch_rad`` and
    ``initial_torque_nm`` (generator torque).

    >>> import gymnasium as gym
    >>> import turbo.envs
    >>> env = gym.make("turbo/NREL5MW-v0", episode_steps=100)
    >>> obs, info = env.reset(seed=3)
    >>> info["env_seed"], info["episode"], 9.0 < info["wind_mean_m_s"] < 12.0
    (3, 0, True)
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self, *, info_channels: Sequence[str] | None = None, render_mode: str | None = None, **kwargs: Any
    ) -> None:
        check_render_mode(render_mode)
        self.render_mode = render_mode
        self.spec_plant = spec_with_turbine(**kwargs)
        self._env = BatchEnv(self.spec_plant, num_envs=1, seed=0)
        self.observation_space = observation_space(self.spec_plant)
        self.action_space = action_space()
        self._native = self._env.native
        self._channels, self._rows = info_selection(info_channels)
        self._every_channel = len(self._rows) == len(self._env.info_channels)
        self._rew = np.zeros(1)
        self._term = np.zeros(1, dtype=bool)
        self._trunc = np.zeros(1, dtype=bool)
        self._info = np.zeros((1, len(self._env.info_channels))) if self._rows else None
        self._info_row = None if self._info is None else self._info[0]
        self._action = np.zeros((1, 2))
        self._obs_shape = (1, self.spec_plant.obs_dim)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        obs = self._env.reset(seed)
        return obs[0].astype(np.float32), {k: v[0].item() for k, v in self._env.episode_info().items()}

    def step(
        self, action: npt.NDArray[Any]
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (2,):
            raise gym.error.InvalidAction(f"action must have shape (2,), got {a.shape}")
        self._action[0] = a
        # Rust writes the float32 observation into a fresh array: no cast or copy here.
        obs = np.empty(self._obs_shape, dtype=np.float32)
        self._native.step_into(self._action, obs, self._rew, self._term, self._trunc, self._info)
        if self._info_row is None:
            info: dict[str, Any] = {}
        elif self._every_channel:
            info = dict(zip(self._channels, self._info_row.tolist()))
        else:
            values = self._info_row.tolist()
            info = {c: values[k] for c, k in zip(self._channels, self._rows)}
        # item() gives the Python float and bools of the one-element arrays.
        return obs[0], self._rew.item(), self._term.item(), self._trunc.item(), info
