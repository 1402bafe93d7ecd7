"""Reading and writing the DDPG agent's checkpoints (`torch.save` of a dict of tensors and plain
values, loaded with ``weights_only=True``); `turbo.agents.ddpg.DDPGAgent` assembles their state."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import torch

from turbo.atomic_io import write_atomic
from turbo.errors import ConfigError, TurboFileError

__all__ = ["FORMAT", "read_checkpoint", "write_checkpoint"]

#: The format tag every checkpoint carries.
FORMAT = "turbo.ddpg/2"


def write_checkpoint(path: str | os.PathLike[str], state: Mapping[str, Any]) -> None:
    """Writes ``state`` with `torch.save`, atomically."""
    write_atomic(path, lambda f: torch.save(state, f))


def read_checkpoint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The state a checkpoint of `FORMAT` holds.

    Raises:
        ConfigError: the file is not a DDPG checkpoint of `FORMAT`.
        TurboFileError: there is no such file.
    """
    try:
        state = torch.load(path, weights_only=True)
    except FileNotFoundError as e:
        raise TurboFileError(f"{path}: no such checkpoint") from e
    except Exception as e:  # torch raises pickle, zip and runtime errors alike
        raise ConfigError(f"{path}: not a DDPG checkpoint ({e})") from e
    if isinstance(state, dict) and state.get("format") == "turbo.ddpg/1":
        raise ConfigError(
            f"{path}: a DDPG checkpoint of format 'turbo.ddpg/1', whose actions were actuator rates "
            f"at every plant step; checkpoints of {FORMAT!r} record the env's action form and "
            "decision interval. Retrain: loading it would misread the policy"
        )
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise ConfigError(f"{path}: not a DDPG checkpoint (format {FORMAT!r} expected)")
    return state
