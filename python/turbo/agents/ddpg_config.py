"""The settings of DDPG (`DDPGConfig`), apart from `turbo.agents.ddpg` so that configs are
checked without importing torch."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from turbo.agents.obs_scaling import ObsScaling
from turbo.errors import ConfigError

__all__ = ["ACTION_KEYS", "DDPGConfig"]

#: Env keywords that fix what an action means; a checkpoint records them (`env_options`).
ACTION_KEYS = ("action", "action_repeat", "residual_pitch_deg", "residual_torque_nm")


@dataclass(frozen=True)
class DDPGConfig:
    """Settings of DDPG. Counts are in transitions (steps of one sub-env) unless named otherwise.

    Attributes:
        total_episodes: completed episodes over all sub-envs (40, the seed's budget).
        num_envs: sub-envs of the vector env. Choose a divisor of ``total_episodes``: the
            surplus sub-envs of a last, partial round idle.
        seed: episode ``e`` is reset with ``seed + e``; also seeds the networks and the RNG.
        gamma: discount per step of 0.025 s (0.99: a horizon of about 100 steps, 2.5 s).
        tau: Polyak factor of the target networks, in (0, 1].
        batch_size, buffer_size: minibatch size and replay capacity.
        learning_starts: transitions of uniform random actions before the actor acts and
            learns. Too short a warm-up lets the first actor updates drive the torque to a
            limit, where the critic sees no effect of the action; 8,000 is two full episodes.
        actor_lr, critic_lr: Adam learning rates.
        policy_frequency: critic updates per actor (and target) update, as in cleanrl.
        updates_per_step: gradient updates per step of the vector env.
        noise: ``"ou"`` (Ornstein-Uhlenbeck, correlated in time, as in Lillicrap et al.) or
            ``"gaussian"`` (white). White noise on a rate barely moves the plant.
        noise_sigma: noise standard deviation per step, in action units ([-1, 1]).
        ou_theta: OU mean reversion per step; OU's stationary std is
            ``sigma / sqrt(2 theta - theta^2)`` (0.19 for the defaults).
        actor_hidden, critic_action_hidden, critic_state_hidden, critic_hidden: layer widths
            (tuples; lists, as TOML gives them, are turned into tuples).
        obs_offset, obs_scale: the observation scaling ``s = (obs - offset) / scale``, one entry
            per channel; ``None`` takes `ObsScaling.for_channels` of the env's channels.
        final_layer_init: the output layers of actor and critic start uniform in ``[-x, x]``,
            as in Lillicrap et al. (3e-3), so the first policy holds the actuators (rates near
            0) instead of ramping them to a limit; ``None`` keeps torch's default.
        torch_threads: torch CPU threads while training (1: deterministic, and fastest for
            networks this small).
    """

    total_episodes: int = 40
    num_envs: int = 1
    seed: int = 0
    gamma: float = 0.99
    tau: float = 0.005
    batch_size: int = 256
    buffer_size: int = 1_000_000
    learning_starts: int = 8000
    actor_lr: float = 3e-4
    critic_lr: float = 3e-4
    policy_frequency: int = 2
    updates_per_step: int = 1
    noise: Literal["gaussian", "ou"] = "ou"
    noise_sigma: float = 0.1
    ou_theta: float = 0.15
    actor_hidden: tuple[int, ...] = (32, 32)
    critic_action_hidden: tuple[int, ...] = (64,)
    critic_state_hidden: tuple[int, ...] = (32, 32)
    critic_hidden: tuple[int, ...] = (32, 32)
    obs_offset: tuple[float, ...] | None = None
    obs_scale: tuple[float, ...] | None = None
    final_layer_init: float | None = 3e-3
    torch_threads: int = 1

    def __post_init__(self) -> None:
        for name in (
            "actor_hidden",
            "critic_action_hidden",
            "critic_state_hidden",
            "critic_hidden",
            "obs_offset",
            "obs_scale",
        ):
            if isinstance(getattr(self, name), list):  # e.g. from TOML or JSON
                object.__setattr__(self, name, tuple(getattr(self, name)))

        def need_int(name: str, low: int) -> None:
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < low:
                raise ConfigError(f"{name} must be an int >= {low}, got {v!r}")

        def need_float(name: str, low: float, high: float, *, open_low: bool = False) -> None:
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            if not ok or not (low < v if open_low else low <= v) or v > high:
                bracket = "(" if open_low else "["
                raise ConfigError(f"{name} must be a number in {bracket}{low}, {high}], got {v!r}")

        for name in ("total_episodes", "num_envs", "batch_size", "buffer_size"):
            need_int(name, 1)
        for name in ("policy_frequency", "updates_per_step", "torch_threads"):
            need_int(name, 1)
        need_int("seed", 0)
        need_int("learning_starts", 0)
        if self.buffer_size < self.batch_size:
            raise ConfigError(f"buffer_size ({self.buffer_size}) must be >= batch_size ({self.batch_size})")
        need_float("gamma", 0.0, 1.0)
        need_float("tau", 0.0, 1.0, open_low=True)
        need_float("actor_lr", 0.0, math.inf, open_low=True)
        need_float("critic_lr", 0.0, math.inf, open_low=True)
        need_float("noise_sigma", 0.0, math.inf)
        need_float("ou_theta", 0.0, 1.0, open_low=True)
        if self.final_layer_init is not None:
            need_float("final_layer_init", 0.0, math.inf, open_low=True)
        if self.noise not in ("gaussian", "ou"):
            raise ConfigError(f"noise must be 'gaussian' or 'ou', got {self.noise!r}")
        for name, widths in self.architecture().items():
            if (
                not isinstance(widths, tuple)
                or not widths
                or not all(isinstance(w, int) and not isinstance(w, bool) and w >= 1 for w in widths)
            ):
                raise ConfigError(f"{name} must be a non-empty tuple of ints >= 1, got {widths!r}")
        if (self.obs_offset is None) != (self.obs_scale is None):
            raise ConfigError("give both obs_offset and obs_scale, or neither")
        if self.obs_offset is not None and self.obs_scale is not None:
            ObsScaling(tuple(self.obs_offset), tuple(self.obs_scale))  # validates them

    def architecture(self) -> dict[str, tuple[int, ...]]:
        """The layer widths, which a checkpoint must match."""
        return {
            "actor_hidden": self.actor_hidden,
            "critic_action_hidden": self.critic_action_hidden,
            "critic_state_hidden": self.critic_state_hidden,
            "critic_hidden": self.critic_hidden,
        }
