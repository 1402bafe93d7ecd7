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
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from turbo.envs.spaces import action_space, observation_space
from turbo.errors import ConfigError, InputError, NonFiniteError, OutOfRangeError, ShapeError, TurboError
from turbo.plant import BatchEnv, EnvSpec

if TYPE_CHECKING:
    from turbo._core import BatchEnv as NativeBatchEnv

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
    action) and cannot reset one lane alone. While all sub-envs end their episodes on the same
    step (time limits only), that reset step runs at once for the whole batch. A sub-env whose
    episode ends while others go on (a trip) leaves the batch: it is rebuilt as a one-lane
    native env at its next episode, by replaying its seed's resets, and is stepped on its own
    until the next seeded `reset` joins every sub-env into the batch again
    (`lanes_in_batch` counts those still in it).
    """

    def __init__(self, num_envs: int, **kwargs: Any) -> None:
        num_envs = operator.index(num_envs)
        if num_envs < 1:
            raise OutOfRangeError(f"num_envs must be >= 1, got {num_envs}")
        self.spec_plant = EnvSpec(**kwargs)
        obs_space, act_space = observation_space(self.spec_plant), action_space()
        self._lanes = [SubEnv(i, self.spec_plant, obs_space, act_space) for i in range(num_envs)]
        super().__init__(num_envs, obs_space, act_space)
        self._batch = BatchEnv(self.spec_plant, num_envs=num_envs, seed=0).native
        self._channels = tuple(EnvSpec.info_channels())
        n, d, m = num_envs, self.spec_plant.obs_dim, len(self._channels)
        self._action_shape = (n, *act_space.shape)
        self._obs = np.zeros((n, d))
        self._rew = np.zeros(n)
        self._term = np.zeros(n, dtype=bool)
        self._trunc = np.zeros(n, dtype=bool)
        self._info = np.zeros((n, m))  # env-major: row i is sub-env i's info dict
        # Outputs of the reset steps, which nobody reads but the reset observations.
        self._reset_obs = np.zeros((n, d))
        self._reset_rew = np.zeros(n)
        self._reset_term = np.zeros(n, dtype=bool)
        self._reset_trunc = np.zeros(n, dtype=bool)
        self._reset_info = np.zeros((n, m))
        self._zeros = np.zeros(self._action_shape)
        # Lane bookkeeping: the seed of the last seeded reset, and per lane the unseeded
        # resets since then (for the replay that rebuilds a lane outside the batch).
        self._seed_base = 0
        self._resets = np.zeros(n, dtype=np.int64)
        self._live = np.ones(n, dtype=bool)
        self._solo: list[NativeBatchEnv | None] = [None] * n
        self._actions: npt.NDArray[np.float64] | None = None
        self._closed = False

    @property
    def lanes_in_batch(self) -> int:
        """How many sub-envs are still stepped in the batch (the others step alone)."""
        return int(self._live.sum())

    # ------------------------------------------------------------------ reset and step

    def reset(self) -> VecEnvObs:
        """Observations ``(num_envs, obs_dim)``, float32; uses the seeds of `seed` once."""
        self._check_open()
        seeds = self._seeds
        if all(s is None for s in seeds):
            if self._live.any():
                obs = self._batch.reset(None)
                self._obs[self._live] = obs[self._live]
                self._resets[self._live] += 1
            for i, solo in enumerate(self._solo):
                if solo is not None:
                    self._obs[i] = solo.reset(None)[0]
        else:
            base = self._consecutive_seed(seeds)
            self._obs[:] = self._batch.reset(base)
            self._seed_base = base
            self._resets[:] = 0
            self._live[:] = True
            self._solo = [None] * self.num_envs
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
        if self._live.any():
            # Every row; those of lanes that left the batch are overwritten below.
            self._batch.step_into(a, obs, rew, term, trunc, info)
        for i, solo in enumerate(self._solo):
            if solo is not None:
                s = slice(i, i + 1)
                solo.step_into(a[s], obs[s], rew[s], term[s], trunc[s], info[s])
        dones = term | trunc
        infos: list[dict[str, Any]] = [dict(zip(self._channels, row)) for row in info.tolist()]
        for d, t in zip(infos, (trunc & ~term).tolist()):
            d["TimeLimit.truncated"] = t
        if dones.any():
            self._autoreset(dones, infos)
        return obs.astype(np.float32), rew.astype(np.float32), dones, infos

    def _autoreset(self, dones: npt.NDArray[np.bool_], infos: list[dict[str, Any]]) -> None:
        """Starts the next episode of every done sub-env now, writing its first observation."""
        for i in np.flatnonzero(dones).tolist():
            infos[i]["terminal_observation"] = self._obs[i].astype(np.float32)
            self.reset_infos[i] = {}
        batch_done = dones & self._live
        solo_done = dones & ~self._live  # before any lane leaves the batch
        if batch_done.any():
            if np.array_equal(batch_done, self._live):
                # Every lane still in the batch ended: its reset step, all at once (lanes that
                # left the batch take a step of no consequence).
                self._batch.step_into(
                    self._zeros,
                    self._reset_obs,
                    self._reset_rew,
                    self._reset_term,
                    self._reset_trunc,
                    self._reset_info,
                )
                self._obs[batch_done] = self._reset_obs[batch_done]
                self._resets[batch_done] += 1
            else:
                for i in np.flatnonzero(batch_done).tolist():
                    self._leave_batch(i)
        for i in np.flatnonzero(solo_done).tolist():
            solo = self._solo[i]
            assert solo is not None
            s = slice(i, i + 1)
            solo.step_into(
                self._zeros[s],
                self._reset_obs[s],
                self._reset_rew[s],
                self._reset_term[s],
                self._reset_trunc[s],
                self._reset_info[s],
            )
            self._obs[i] = self._reset_obs[i]

    def _leave_batch(self, i: int) -> None:
        """Rebuilds lane ``i`` alone at its next episode and writes that episode's first obs.

        The replay synthesises the wind of every episode the lane played since its seed (about
        1 ms each with 600-s records), once per lane and seeded reset.
        """
        solo = BatchEnv(self.spec_plant, num_envs=1, seed=self._seed_base + i).native
        for _ in range(int(self._resets[i])):
            solo.reset(None)
        self._obs[i] = solo.reset(None)[0]
        self._solo[i] = solo
        self._live[i] = False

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
        """Releases the native envs; any later call but `close` raises TurboError."""
        self._closed = True
        self._solo = [None] * self.num_envs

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
