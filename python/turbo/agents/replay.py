"""The DDPG agent's replay buffer: a preallocated ring of transitions, and its minibatches."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
import torch

from turbo.errors import ConfigError

__all__ = ["Batch", "ReplayBuffer"]

F32 = npt.NDArray[np.float32]


class Batch(NamedTuple):
    """A minibatch: raw ``obs`` and ``next_obs`` ``(b, obs_dim)``, ``actions`` ``(b, act_dim)``
    in [-1, 1], ``rewards`` ``(b,)`` and bootstrap ``masks`` ``(b,)`` (0 where terminated)."""

    obs: F32
    actions: F32
    rewards: F32
    next_obs: F32
    masks: F32


_BUFFER_FIELDS = ("obs", "actions", "rewards", "next_obs", "masks")


class ReplayBuffer:
    """Preallocated ring buffer of transitions, numpy float32."""

    def __init__(self, capacity: int, obs_dim: int, act_dim: int) -> None:
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.actions = np.zeros((capacity, act_dim), dtype=np.float32)
        self.rewards = np.zeros(capacity, dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.masks = np.zeros(capacity, dtype=np.float32)
        self.pos = 0  #: next row to write
        self.size = 0  #: rows filled

    def add(
        self,
        obs: npt.NDArray[Any],
        actions: npt.NDArray[Any],
        rewards: npt.NDArray[Any],
        next_obs: npt.NDArray[Any],
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
        store: npt.NDArray[np.bool_] | None = None,
    ) -> int:
        """Stores the rows ``(n, ...)`` of one vector step; returns how many it stored.

        The bootstrap mask is ``1 - terminated``. ``truncated`` (a time limit) does not stop
        the bootstrap; it is an argument only to make that explicit. Rows whose ``store`` is
        False are skipped: a sub-env's NEXT_STEP autoreset step (the action was ignored, the
        reward is 0, ``next_obs`` starts a new episode), or an idle sub-env.
        """
        del truncated  # a time limit: the value of next_obs still counts
        keep = np.ones(len(rewards), dtype=bool) if store is None else np.asarray(store, dtype=bool)
        rows = np.flatnonzero(keep)
        for r in rows:
            i = self.pos
            self.obs[i], self.actions[i], self.rewards[i] = obs[r], actions[r], rewards[r]
            self.next_obs[i] = next_obs[r]
            self.masks[i] = 0.0 if terminated[r] else 1.0
            self.pos = (self.pos + 1) % self.capacity
            self.size = min(self.size + 1, self.capacity)
        return len(rows)

    def sample(self, rng: np.random.Generator, batch_size: int) -> Batch:
        """``batch_size`` transitions drawn uniformly, with replacement."""
        idx = rng.integers(0, self.size, size=batch_size)
        return Batch(self.obs[idx], self.actions[idx], self.rewards[idx], self.next_obs[idx], self.masks[idx])

    def state_dict(self) -> dict[str, Any]:
        """The filled rows as tensors, with ``pos`` and ``size``."""
        n = self.size
        rows = {k: torch.from_numpy(getattr(self, k)[:n].copy()) for k in _BUFFER_FIELDS}
        return {"pos": self.pos, "size": n, **rows}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        n = int(state["size"])
        if n > self.capacity:
            raise ConfigError(f"the checkpoint's buffer holds {n} rows, buffer_size is {self.capacity}")
        for k in _BUFFER_FIELDS:
            arr, mine = state[k].numpy(), getattr(self, k)
            if arr.shape[1:] != mine.shape[1:]:
                raise ConfigError(f"the checkpoint's {k} rows are {arr.shape[1:]}, not {mine.shape[1:]}")
            mine[:n] = arr
        self.pos, self.size = int(state["pos"]), n
