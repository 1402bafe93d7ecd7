"""stable-baselines3's TD3 on turbo's native batch (`turbo.envs.sb3`), with DDPG's fixed
observation scaling (`turbo.agents.obs_scaling`), saved so that an evaluation plays it on the
env it trained on.

A run's folder holds ``model.zip`` (SB3's) and ``td3.json``: the env keywords of its actions and
observations (``action``, ``action_repeat``, ``residual_*``, ``channels``) and the scaling.
stable-baselines3 is the ``rl`` extra.

>>> import pathlib, tempfile
>>> from turbo.agents.td3 import TD3Settings, load_policy, train_td3
>>> out = pathlib.Path(tempfile.mkdtemp())
>>> env = {"case": "A", "episode_steps": 200}
>>> _ = train_td3(env, TD3Settings(timesteps=300, learning_starts=100, num_envs=2), seed=0, out_dir=out)
>>> policy, options = load_policy(out)
>>> options["channels"], options["action_repeat"]
(['pitch', 'torque'], 1)
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from turbo.agents.obs_scaling import ObsScaling
from turbo.atomic_io import write_text_atomic
from turbo.errors import ConfigError

__all__ = ["TD3Settings", "load_policy", "train_td3"]


@dataclass(frozen=True)
class TD3Settings:
    """TD3's budget and the env it acts on. ``observe`` are the extra observation channels;
    ``action``, ``action_repeat`` and ``residual_pitch_deg`` are `turbo.plant.EnvSpec`'s."""

    timesteps: int = 16_000
    num_envs: int = 4
    learning_starts: int = 1_600
    learning_rate: float = 1e-3
    gamma: float = 0.99
    action_noise_sigma: float = 0.1
    net_arch: tuple[int, ...] = (64, 64)
    observe: tuple[str, ...] = ("pitch", "torque")
    action: str = "rate"
    action_repeat: int = 1
    residual_pitch_deg: float = 2.0

    def __post_init__(self) -> None:
        for name in ("timesteps", "num_envs", "action_repeat"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise ConfigError(f"TD3 {name} must be an integer >= 1, got {v!r}")
        if not (isinstance(self.learning_starts, int) and self.learning_starts >= 0):
            raise ConfigError(f"TD3 learning_starts must be an integer >= 0, got {self.learning_starts!r}")

    def env_options(self) -> dict[str, Any]:
        """The env keywords of the agent's actions and observations."""
        options: dict[str, Any] = {
            "action": self.action,
            "action_repeat": self.action_repeat,
            "channels": list(self.observe),
        }
        if self.action != "rate":
            options["residual_pitch_deg"] = self.residual_pitch_deg
        return options


def _scaled(venv: Any, scaling: ObsScaling) -> Any:
    """``venv`` with observations scaled by ``scaling`` (float32, as SB3 trains on them)."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class ScaledObs(VecEnvWrapper):
        def reset(self) -> Any:
            return scaling(np.asarray(self.venv.reset()))

        def step_wait(self) -> Any:
            obs, rew, done, infos = self.venv.step_wait()
            for info in infos:
                if "terminal_observation" in info:
                    info["terminal_observation"] = scaling(info["terminal_observation"])
            return scaling(np.asarray(obs)), rew, done, infos

    return ScaledObs(venv)


def train_td3(
    env: Mapping[str, Any], settings: TD3Settings, *, seed: int, out_dir: pathlib.Path
) -> pathlib.Path:
    """Trains TD3 on ``env`` (`turbo.plant.EnvSpec` keywords, the action's and the channels'
    from ``settings``); writes ``model.zip`` and ``td3.json`` to ``out_dir`` and returns it. A
    finished run (``td3.json`` there) is kept."""
    import torch
    from stable_baselines3 import TD3
    from stable_baselines3.common.noise import NormalActionNoise

    from turbo.envs.sb3 import make_sb3_vec_env

    out_dir.mkdir(parents=True, exist_ok=True)
    if (out_dir / "td3.json").is_file():
        return out_dir
    options = settings.env_options()
    venv = make_sb3_vec_env(settings.num_envs, seed=seed, **{**env, **options})
    spec = venv.get_attr("spec_plant", [0])[0]
    scaling = ObsScaling.for_channels(spec.observation_channels, tsr_opt=spec.optimum[0])
    torch.manual_seed(seed)
    model = TD3(
        "MlpPolicy",
        _scaled(venv, scaling),
        learning_rate=settings.learning_rate,
        gamma=settings.gamma,
        learning_starts=settings.learning_starts,
        action_noise=NormalActionNoise(np.zeros(2), settings.action_noise_sigma * np.ones(2)),
        policy_kwargs={"net_arch": list(settings.net_arch)},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    model.learn(total_timesteps=settings.timesteps)
    model.save(out_dir / "model.zip")
    record = {
        "env_options": options,
        "observation_channels": list(spec.observation_channels),
        "scaling": {"offset": list(scaling.offset), "scale": list(scaling.scale)},
        "settings": dataclasses.asdict(settings),
        "seed": seed,
    }
    write_text_atomic(out_dir / "td3.json", json.dumps(record, indent=2) + "\n")
    return out_dir


def load_policy(
    folder: str | pathlib.Path,
) -> tuple[Any, dict[str, Any]]:
    """A trained run's actor as a `turbo.envs.evaluation.Policy` played one plant step at a
    time (each decision held for its ``action_repeat`` steps), and the env keywords to play it
    on (its actions and observations).

    Raises:
        ConfigError: ``folder`` holds no finished TD3 run.
    """
    from stable_baselines3 import TD3

    from turbo.envs.evaluation import held_policy

    path = pathlib.Path(folder)
    if not (path / "td3.json").is_file() or not (path / "model.zip").is_file():
        raise ConfigError(f"{path} holds no finished TD3 run (model.zip and td3.json)")
    record = json.loads((path / "td3.json").read_text())
    model = TD3.load(path / "model.zip", device="cpu")
    scaling = ObsScaling(tuple(record["scaling"]["offset"]), tuple(record["scaling"]["scale"]))

    def act(obs: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        action, _ = model.predict(scaling(obs), deterministic=True)
        return np.asarray(action, dtype=np.float64)

    options = dict(record["env_options"])
    return held_policy(act, int(options["action_repeat"])), options
