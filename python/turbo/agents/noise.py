"""The DDPG agent's exploration noise: white Gaussian, or Ornstein-Uhlenbeck per sub-env."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
import torch

from turbo.errors import ConfigError

__all__ = ["GaussianNoise", "OrnsteinUhlenbeckNoise"]

F64 = npt.NDArray[np.float64]


class GaussianNoise:
    """White Gaussian noise ``N(0, sigma^2)``, ``(n_envs, act_dim)`` per step."""

    def __init__(self, sigma: float, n_envs: int, act_dim: int) -> None:
        self.sigma, self.shape = sigma, (n_envs, act_dim)

    def reset(self, envs: npt.NDArray[np.bool_] | None = None) -> None:
        """Starts new episodes: nothing to forget for white noise."""

    def sample(self, rng: np.random.Generator) -> F64:
        return self.sigma * rng.standard_normal(self.shape)

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        pass


class OrnsteinUhlenbeckNoise:
    """Ornstein-Uhlenbeck noise ``x += -theta x + sigma N(0, 1)`` per step (dt = one step), one
    process per sub-env and action entry, ``(n_envs, act_dim)``."""

    def __init__(self, sigma: float, theta: float, n_envs: int, act_dim: int) -> None:
        self.sigma, self.theta = sigma, theta
        self.x = np.zeros((n_envs, act_dim))

    def reset(self, envs: npt.NDArray[np.bool_] | None = None) -> None:
        """Sets the processes of sub-envs ``envs`` (a mask; all if ``None``) to 0."""
        if envs is None:
            self.x[:] = 0.0
        else:
            self.x[envs] = 0.0

    def sample(self, rng: np.random.Generator) -> F64:
        self.x += -self.theta * self.x + self.sigma * rng.standard_normal(self.x.shape)
        return self.x.copy()

    def state_dict(self) -> dict[str, Any]:
        return {"x": torch.from_numpy(self.x.copy())}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        x = state["x"].numpy()
        if x.shape != self.x.shape:
            raise ConfigError(f"the checkpoint's OU noise has shape {x.shape}, expected {self.x.shape}")
        self.x[:] = x
