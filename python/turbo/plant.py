"""The turbine plant: NREL 5-MW drivetrain and actuators, wind, filters, environments, rollouts.

The physics is the 1-DOF rigid drivetrain referred to the low-speed shaft,
``J domega/dt = tau_aero - N tau_gen`` with ``J = J_rotor + N^2 J_gen``, rate-limited pitch
(0..90 deg, 8 deg/s) and generator torque (0..47,402.91 N m, 15,000 N m/s), and electrical
power ``P_g = eta tau_gen N omega``. Aerodynamics come from a Cp/Cq surface lookup
(``aero="surface"``) or a full BEM solve of every blade at its azimuth (``aero="bem"``).

>>> import numpy as np
>>> from turbo.plant import BatchEnv, EnvSpec, rollout
>>> spec = EnvSpec(case="A", episode_steps=400)
>>> env = BatchEnv(spec, num_envs=4, seed=0)
>>> env.reset(seed=0).shape
(4, 2)
>>> obs, reward, terminated, truncated, info = env.step(np.zeros((4, 2)))
>>> info.shape == (4, len(EnvSpec.info_channels()))
True
>>> summaries, _ = rollout(spec, "baseline", seeds=[0, 1])
>>> summaries.height
2
>>> _, logs = rollout(spec, "baseline", seeds=[0], log=True)
>>> summarise(spec, logs[0])["mean_power_w"][0] == summaries["mean_power_w"][0]
True
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import polars as pl

from turbo._core import BatchEnv as _NativeBatchEnv
from turbo._core import (
    EnvSpec,
    TurbineParams,
    WindSeries,
    butter_lowpass,
    kaimal_psd,
    lowpass,
    rollout,
    summarise_episode,
)
from turbo.errors import ConfigError

__all__ = [
    "BatchEnv",
    "EnvSpec",
    "TurbineParams",
    "WindSeries",
    "butter_lowpass",
    "kaimal_psd",
    "lowpass",
    "RENAMED_KEYWORDS",
    "rollout",
    "spec_from_keywords",
    "summarise",
]

#: `EnvSpec` keywords (and config ``[env]`` keys) of earlier releases, and their names now.
RENAMED_KEYWORDS = {
    "dt": "dt_s",
    "noise_sigma": "noise_sigma_m_s",
    "wind_mean": "wind_mean_m_s",
    "hub_height": "hub_height_m",
    "wind_record": "wind_record_s",
    "trip_speed": "trip_speed_rad_s",
}


def spec_from_keywords(**kwargs: Any) -> EnvSpec:
    """`EnvSpec(**kwargs)`, where a keyword of an earlier release raises `ConfigError` with its
    new name (what `gym.make` and the configs call)."""
    old = sorted(k for k in kwargs if k in RENAMED_KEYWORDS)
    if old:
        hints = ", ".join(f"{k} -> {RENAMED_KEYWORDS[k]}" for k in old)
        raise ConfigError(f"EnvSpec keywords were renamed with their units: {hints}")
    known = inspect.signature(EnvSpec).parameters
    unknown = sorted(k for k in kwargs if k not in known)
    if unknown:
        raise ConfigError(f"unknown EnvSpec keyword(s) {', '.join(unknown)}; known: {', '.join(known)}")
    return EnvSpec(**kwargs)


#: The columns that name an episode in a step log, where present (`summarise`'s default keys).
_KEYS = ("controller", "train_seed", "eval_seed")


def summarise(spec: EnvSpec, log: pl.DataFrame, *, by: Sequence[str] | None = None) -> pl.DataFrame:
    """One row per episode of a step log (one row per plant step, with at least
    ``EnvSpec.summary_inputs()``: the reward, info channels and the episode's start), computed
    by the same Rust code as `rollout`'s summaries: the same columns
    (``EnvSpec.summary_columns()``, bit for bit), but for the energies the plant integrates
    over its substeps (``EnvSpec.rollout_only_columns()``), NaN here.

    ``by`` names the columns that key an episode (default: those of ``controller``,
    ``train_seed``, ``eval_seed`` the log has; none: the whole log is one episode); they lead
    the result's columns.
    """
    keys = [k for k in _KEYS if k in log.columns] if by is None else list(by)
    inputs = EnvSpec.summary_inputs()
    episodes: Any = log.group_by(keys, maintain_order=True) if keys else [((), log)]
    rows: list[dict[str, Any]] = []
    for key, ep in episodes:
        columns = {
            c: np.ascontiguousarray(ep[c].to_numpy(), dtype=np.float64) for c in inputs if c in ep.columns
        }
        rows.append({**dict(zip(keys, key, strict=True)), **summarise_episode(spec, columns)})
    return pl.DataFrame(rows, schema_overrides={k: log.schema[k] for k in keys})


class BatchEnv:
    """``num_envs`` turbines stepped in parallel in Rust, with NEXT_STEP autoreset.

    Actions are ``(num_envs, 2)`` arrays in [-1, 1]: pitch rate and generator-torque rate as
    fractions of the rate limits. Out-of-range values are clipped and flagged in ``info``;
    NaN counts as 0 and raises the ``invalid_action`` flag.
    """

    def __init__(self, spec: EnvSpec, num_envs: int, *, seed: int = 0) -> None:
        self.spec = spec
        self._env = _NativeBatchEnv(spec, num_envs, seed=seed)
        #: The native batch, for callers that keep their own contiguous float64 buffers.
        self.native = self._env
        self.num_envs = num_envs
        self.info_channels: list[str] = EnvSpec.info_channels()
        self._obs = np.zeros((num_envs, spec.obs_dim))
        self._rewards = np.zeros(num_envs)
        self._terminated = np.zeros(num_envs, dtype=bool)
        self._truncated = np.zeros(num_envs, dtype=bool)
        self._info = np.zeros((num_envs, len(self.info_channels)))

    def reset(self, seed: int | None = None) -> npt.NDArray[np.float64]:
        """Observations ``(num_envs, obs_dim)``: filtered wind (m/s), rotor speed (rad/s), ..."""
        return self._env.reset(seed)

    def episode_info(self) -> dict[str, npt.NDArray[Any]]:
        """Each sub-env's current episode: ``env_seed``, ``episode``, ``wind_mean_m_s``,
        ``wind_ti`` and its initial state (``initial_rotor_speed_rad_s``, ``initial_pitch_rad``,
        ``initial_torque_nm``), arrays ``(num_envs,)``."""
        return self._env.episode_info()

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.float64],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.float64],
    ]:
        """``(obs, rewards, terminated, truncated, info)``; fresh arrays each call."""
        self.step_into(actions, self._obs, self._rewards, self._terminated, self._truncated, self._info)
        return (
            self._obs.copy(),
            self._rewards.copy(),
            self._terminated.copy(),
            self._truncated.copy(),
            self._info.copy(),
        )

    def step_into(
        self,
        actions: npt.ArrayLike,
        obs: npt.NDArray[np.float64],
        rewards: npt.NDArray[np.float64],
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
        info: npt.NDArray[np.float64],
    ) -> None:
        """Steps into preallocated arrays (no allocation; the GIL is released). ``actions`` of
        another real dtype, or a nested sequence, is cast to float64 by the native call."""
        self._env.step_into(actions, obs, rewards, terminated, truncated, info)
