"""Training runs of one experiment: the linear law by GP-LCB, and DDPG, per training seed.

Each run writes its results into its own folder and resumes from it, so an interrupted
reproduction loses no completed work:

- BO: ``bo.json`` (the optimiser's state after every evaluation), ``history.parquet`` and
  ``best.json``;
- DDPG: ``episodes.parquet`` (after every episode) and ``checkpoint.pt``.

One training protocol: both agents train on the same stream of winds, a fresh one per episode.
Episode ``e`` of training seed ``t`` plays the first episode of env seed
``training_wind(t, e) = 100_000 + 1000 t + e`` (`training_winds` lists them), so callers can
keep evaluation winds apart from every training wind.

>>> from turbo.experiments.train import training_winds
>>> list(training_winds(2, 3))
[102000, 102001, 102002]
"""

from __future__ import annotations

import json
import math
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np
import polars as pl
from tqdm import tqdm

from turbo.agents.bo import BOConfig, minimize
from turbo.atomic_io import write_parquet_atomic, write_text_atomic
from turbo.errors import ConfigError
from turbo.experiments.config import ExperimentConfig, env_kwargs, env_spec
from turbo.plant import rollout

__all__ = [
    "bo_gains",
    "read_gains",
    "resolved_env",
    "train_bo",
    "train_ddpg",
    "training_wind",
    "training_winds",
]


def training_wind(train_seed: int, episode: int) -> int:
    """The env seed of training episode ``episode`` of ``train_seed``: ``100_000 + 1000 t + e``."""
    return 100_000 + 1000 * train_seed + episode


def training_winds(train_seed: int, episodes: int) -> range:
    """The env seeds of a training run's episodes, in order."""
    return range(training_wind(train_seed, 0), training_wind(train_seed, episodes))


def resolved_env(cfg: ExperimentConfig) -> dict[str, Any]:
    """The config's ``[env]`` table, with case B's reference loads (the PI's episode means on
    the spec's own reference winds) filled in when the config leaves them out, so that every
    task and ``config.json`` use the same numbers."""
    env = dict(cfg.env)
    if cfg.case == "B" and env.get("reference_loads") is None:
        env["reference_loads"] = env_spec(env).reference_loads
    return env


def train_bo(
    env: Mapping[str, Any],
    *,
    train_seed: int,
    episodes: int,
    bound: float,
    kappa: float,
    n_initial: int,
    out_dir: pathlib.Path,
    noise: float = 0.1,
    warp: float | None = None,
    progress: bool = False,
) -> pl.DataFrame:
    """GP-LCB over the linear law's gains, episode ``e`` on wind ``training_wind(train_seed, e)``;
    resumes from ``out_dir``. The law kept is the evaluated one with the best GP posterior mean
    (the best single return on a noisy objective is biased by its lucky wind) among those whose
    training episode did not trip. ``progress`` shows a tqdm bar of the evaluations.

    Returns:
        The history: ``episode``, ``wind_seed``, ``return`` (the episode's total reward),
        ``best_return`` (running maximum), ``tripped`` and the four gains ``w0..w3``.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    spec = env_spec(env)

    bar = tqdm(total=episodes, desc="BO", unit="ep", disable=not progress)

    def objective(w: np.ndarray, e: int) -> float:
        summaries, _ = rollout(spec, "linear", [training_wind(train_seed, e)], w=[float(v) for v in w])
        bar.update(e + 1 - bar.n)
        return -float(summaries["total_reward"].to_numpy()[0])

    config = BOConfig(
        bounds=((-bound, bound),) * 4,
        kappa=kappa,
        n_initial=n_initial,
        noise=noise,
        warp=warp,
        seed=train_seed,
    )
    with bar:
        opt = minimize(objective, config, n_evals=episodes, state_path=out_dir / "bo.json", indexed=True)
    ys = -np.asarray(opt.ys)
    xs = np.asarray(opt.xs)
    winds = list(training_winds(train_seed, len(ys)))
    # Which evaluations tripped, replayed (native rollouts are cheap) so that a resumed run
    # needs no extra state: a law whose training episode tripped is not kept.
    tripped = [
        bool(rollout(spec, "linear", [wind], w=[float(v) for v in x])[0]["tripped"][0])
        for x, wind in zip(xs, winds)
    ]
    history = pl.DataFrame(
        {
            "episode": np.arange(len(ys)),
            "wind_seed": np.asarray(winds),
            "return": ys,
            "best_return": np.maximum.accumulate(ys),
            "tripped": tripped,
            **{f"w{i}": xs[:, i] for i in range(4)},
        }
    )
    write_parquet_atomic(history, out_dir / "history.parquet")
    best, mean = opt.recommend(admissible=[not t for t in tripped])
    write_text_atomic(
        out_dir / "best.json", json.dumps({"w": [float(v) for v in best], "predicted_return": -mean})
    )
    return history


def bo_gains(out_dir: pathlib.Path) -> list[float]:
    """The best gains of a finished BO run."""
    return read_gains(out_dir / "best.json")


def read_gains(path: pathlib.Path, n: int | None = None) -> list[float]:
    """The gains ``w`` of a BO run's ``best.json`` (``{"w": [...], ...}``), ``n`` of them where
    given, every one finite.

    Raises:
        ConfigError: the file is not such a JSON object, naming it.
    """
    try:
        w = json.loads(path.read_text())["w"]
        gains = [float(v) for v in w]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ConfigError(f'{path} is not BO\'s best.json (a JSON object with "w", its gains): {e}') from e
    if (n is not None and len(gains) != n) or not all(math.isfinite(v) for v in gains):
        raise ConfigError(f'{path}: "w" must hold {n or "its"} finite gains, got {w}')
    return gains


def train_ddpg(
    env: Mapping[str, Any],
    ddpg: Mapping[str, Any],
    *,
    train_seed: int,
    out_dir: pathlib.Path,
    progress: bool = False,
) -> pl.DataFrame:
    """DDPG (`turbo.agents.ddpg.train`) on the experiment's env; resumes from ``out_dir``.

    ``ddpg`` holds `turbo.agents.ddpg.DDPGConfig` fields, ``observe`` (the extra observation
    channels, e.g. ``["pitch", "torque"]``) and the env's action keywords
    (`turbo.agents.ddpg.ACTION_KEYS`: ``action``, ``action_repeat``, ``residual_*``).

    Returns:
        The training log, one row per episode (``return`` among its columns).
    """
    from turbo.agents.ddpg import ACTION_KEYS, DDPGConfig, train

    out_dir.mkdir(parents=True, exist_ok=True)
    settings = dict(ddpg)
    actions = {k: settings.pop(k) for k in ACTION_KEYS if k in settings}
    kwargs = env_kwargs(env, channels=list(settings.pop("observe", [])), **actions)
    config = DDPGConfig(**{**settings, "seed": training_wind(train_seed, 0)})
    result = train(config, env_kwargs=kwargs, out_dir=out_dir, resume=True, progress=progress)
    return result.log
