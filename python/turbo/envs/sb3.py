"""stable-baselines3's `VecEnv` over turbo's native batch: SB3 trains on N turbines stepped in Rust.

stable-baselines3 is an optional dependency (the ``test`` extra): this module imports it, and
``turbo.envs`` imports this module only when one of its names is asked for.

>>> from turbo.envs.sb3 import TurbineSB3VecEnv
>>> venv = TurbineSB3VecEnv(4, case="A", episode_steps=100)
>>> venv.seed(0)
[0, 1, 2, 3]
>>> obs = venv.reset()
>>> obs.shape, obs.dtype
((4, 2), dtype('float32'))
>>> obs, rewards, dones, infos = venv.step(np.zeros((4, 2), dtype=np.float32))
>>> rewards.dtype, dones.shape, infos[0]["TimeLimit.truncated"], infos[0]["power"] > 0
(dtype('float32'), (4,), False, True)
"""

from __future__ import annotations

import operator
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from turbo.envs.spaces import action_space, observation_space
from turbo.errors import (
    ArgumentError,
    ConfigError,
    InputError,
    NonFiniteError,
    OutOfRangeError,
    ShapeError,
    TurboError,
)
from turbo.plant import BatchEnv, EnvSpec
from turbo.turbines import spec_with_turbine

__all__ = ["SubEnv", "TurbineSB3VecEnv", "make_sb3_vec_env"]

_U64 = 2**64


class SubEnv:
    """Sub-env ``i`` as `get_attr`, `set_attr` and `env_method` see it.

    The sub-envs are lanes of one native batch, not Python envs: this is a record of what
    describes lane ``i`` (read-only: `set_attr` refuses those names), and any other attribute
    set on it is stored here and read back, as ``setattr`` on an env would be. It has no methods,
    so `env_method` raises AttributeError for every name.
    """

    #: The names that describe the native lane; `set_attr` refuses them.
    READ_ONLY = frozenset(
        {"index", "spec_plant", "observation_space", "action_space", "metadata", "render_mode"}
    )

    def __init__(self, index: int, spec_plant: EnvSpec, obs_space: spaces.Box, act_space: spaces.Box) -> None:
        self.index = index
        self.spec_plant = spec_plant
        self.observation_space = obs_space
        self.action_space = act_space
        self.metadata: dict[str, Any] = {"render_modes": []}
        self.render_mode: str | None = None


class TurbineSB3VecEnv(VecEnv):
    """``num_envs`` turbines stepped together in Rust, with SB3's same-step autoreset.

    Keyword arguments are those of `turbo.plant.EnvSpec`, as for
    ``gym.make("turbo/NREL5MW-v0", ...)``; they are passed on untouched. `step` takes actions
    ``(num_envs, 2)`` in [-1, 1] (pitch rate and generator-torque rate as fractions of the
    limits; finite) and returns float32 observations ``(num_envs, obs_dim)``, float32 rewards,
    ``dones = terminated | truncated`` and one info dict per sub-env: the plant's channels by
    name (floats, as the single env's info), ``"TimeLimit.truncated"`` (truncated and not
    terminated) and, on a done step, ``"terminal_observation"`` (the episode's last
    observation, float32); the observation returned for a done sub-env is the first of its next
    episode. Sub-env ``i`` gets ``seed + i`` (`seed`, then `reset`); without a seed, episodes
    continue the sequence of the last one (0 before any). For the same seeds and actions it
    equals SB3's ``DummyVecEnv`` over `turbo.envs.TurbineEnv`, bit for bit.

    The native batch autoresets on the next step (Gymnasium's NEXT_STEP: that step ignores its
    action); after each step the adapter starts the next episode of the done sub-envs at once
    (`BatchEnv.reset_lanes`, one native call for all of them, which clears their pending
    autoreset), so every sub-env stays in the batch whether episodes end together or not.
    """

    def __init__(self, num_envs: int, **kwargs: Any) -> None:
        num_envs = operator.index(num_envs)
        if num_envs < 1:
            raise OutOfRangeError(f"num_envs must be >= 1, got {num_envs}")
        self.spec_plant = spec_with_turbine(**kwargs)
        # The native batch first: it refuses a batch too large for memory before any lane exists.
        batch = BatchEnv(self.spec_plant, num_envs=num_envs, seed=0).native
        obs_space, act_space = observation_space(self.spec_plant), action_space()
        self._lanes = [SubEnv(i, self.spec_plant, obs_space, act_space) for i in range(num_envs)]
        super().__init__(num_envs, obs_space, act_space)
        self._batch = batch
        self._channels = tuple(EnvSpec.info_channels())
        n, d, m = num_envs, self.spec_plant.obs_dim, len(self._channels)
        self._action_shape = (n, *act_space.shape)
        self._obs = np.zeros((n, d))
        self._rew = np.zeros(n)
        self._term = np.zeros(n, dtype=bool)
        self._trunc = np.zeros(n, dtype=bool)
        self._info = np.zeros((n, m))  # env-major: row i is sub-env i's info dict
        self._actions: npt.NDArray[np.float64] | None = None
        self._closed = False

    # ------------------------------------------------------------------ reset and step

    def reset(self) -> VecEnvObs:
        """Observations ``(num_envs, obs_dim)``, float32; uses the seeds of `seed` once."""
        self._check_open()
        seeds = self._seeds
        if all(s is None for s in seeds):
            self._obs[:] = self._batch.reset(None)  # each sub-env's sequence goes on
        else:
            self._obs[:] = self._batch.reset(self._consecutive_seed(seeds))
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        self._actions = None
        return self._obs.astype(np.float32)

    def step_async(self, actions: np.ndarray) -> None:
        self._check_open()
        try:
            a = np.array(actions, dtype=np.float64)  # a fresh C-contiguous copy
        except (TypeError, ValueError) as e:
            raise InputError(f"actions must be a numeric array of shape {self._action_shape}: {e}") from e
        if a.shape != self._action_shape:
            raise ShapeError(f"actions must have shape {self._action_shape}, got {a.shape}")
        bad = ~np.isfinite(a)
        if bad.any():
            i, j = (int(k) for k in np.argwhere(bad)[0])
            raise NonFiniteError(f"actions[{i}, {j}] = {a[i, j]} (sub-env {i}): actions must be finite")
        self._actions = a

    def step_wait(self) -> VecEnvStepReturn:
        self._check_open()
        a = self._actions
        if a is None:
            raise TurboError("step_wait() needs a step_async(actions) first")
        self._actions = None
        obs, rew, term, trunc, info = self._obs, self._rew, self._term, self._trunc, self._info
        self._batch.step_into(a, obs, rew, term, trunc, info)
        dones = term | trunc
        infos: list[dict[str, Any]] = [dict(zip(self._channels, row)) for row in info.tolist()]
        for d, t in zip(infos, (trunc & ~term).tolist()):
            d["TimeLimit.truncated"] = t
        if dones.any():
            # Same-step autoreset: keep the last observations, then start the next episodes.
            for i in np.flatnonzero(dones).tolist():
                infos[i]["terminal_observation"] = obs[i].astype(np.float32)
                self.reset_infos[i] = {}
            self._batch.reset_lanes(dones, obs)
        return obs.astype(np.float32), rew.astype(np.float32), dones, infos

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Seeds sub-env i with ``seed + i`` at the next reset (SB3's convention); ``seed`` an
        integer in 0..2^64 - num_envs, or None."""
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
                raise ArgumentError(f"seed must be an integer or None, got {seed!r}")
            if not 0 <= int(seed) <= _U64 - self.num_envs:
                raise OutOfRangeError(
                    f"seed must lie in 0..2^64 - num_envs ({_U64 - self.num_envs}), got {seed}"
                )
            seed = int(seed)
        return super().seed(seed)

    def _consecutive_seed(self, seeds: Sequence[int | None]) -> int:
        """The base of the seeds ``seed + i`` that `seed` sets (the batch takes one seed)."""
        first = seeds[0]
        if first is None or any(s is None for s in seeds):
            raise ConfigError(f"seeds must be all set or all None, got {list(seeds)}")
        base = operator.index(first)
        if list(seeds) != [base + i for i in range(self.num_envs)]:
            raise ConfigError(f"sub-env i takes seed + i (set them with seed(seed)), got {list(seeds)}")
        if base < 0 or base + self.num_envs > _U64:
            raise OutOfRangeError(f"seeds must lie in 0..2^64, got {base}..{base + self.num_envs - 1}")
        return base

    def _check_open(self) -> None:
        if self._closed:
            raise TurboError("this TurbineSB3VecEnv is closed")

    def close(self) -> None:
        """Any later call but `close` raises TurboError."""
        self._closed = True

    # ------------------------------------------------------------------ sub-env access

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self._lanes[i], attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if attr_name in SubEnv.READ_ONLY:
            raise ConfigError(
                f"{attr_name!r} describes the native batch and cannot be set per sub-env; "
                "build a new TurbineSB3VecEnv instead"
            )
        for i in self._get_indices(indices):
            setattr(self._lanes[i], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any
    ) -> list[Any]:
        return [
            getattr(self._lanes[i], method_name)(*method_args, **method_kwargs)
            for i in self._get_indices(indices)
        ]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper[Any, Any, Any, Any]], indices: VecEnvIndices = None
    ) -> list[bool]:
        # The lanes are no gymnasium envs, so no gymnasium wrapper wraps them.
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No sub-env renders: one None per sub-env."""
        return [None] * self.num_envs


def make_sb3_vec_env(
    num_envs: int, *, seed: int | None = None, monitor: bool = True, **kwargs: Any
) -> VecEnv:
    """`TurbineSB3VecEnv` of ``num_envs`` sub-envs, in a ``VecMonitor`` unless ``monitor=False``.

    The monitor gives SB3 its episode statistics (``ep_rew_mean``), as ``make_vec_env``'s
    ``Monitor`` does. ``seed`` (sub-env i gets seed + i) is used at the first reset; other
    keyword arguments go to `turbo.plant.EnvSpec`.
    """
    venv: VecEnv = TurbineSB3VecEnv(num_envs, **kwargs)
    if seed is not None:
        venv.seed(seed)
    return VecMonitor(venv) if monitor else venv
