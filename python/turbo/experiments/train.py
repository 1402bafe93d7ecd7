"""Training runs of one experiment: the linear law by GP-LCB, and DDPG, per training seed.

Each run writes its results into its own folder and resumes from it, so an interrupted
reproduction loses no completed work:

- BO: ``bo.json`` (the optimiser's state after every evaluation) and ``history.parquet``;
- DDPG: ``episodes.parquet`` (after every episode) and ``checkpoint.pt``.

BO trains on one fixed wind, the training seed's; DDPG's episode ``e`` resets with
``ddpg_seed(train_seed) + e``. `ddpg_winds` lists them, so that callers can keep evaluation
winds apart from every training wind.
"""

from __future__ import annotations

import json
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np
import polars as pl

from turbo.agents.bo import BOConfig, minimize
from turbo.experiments.config import ExperimentConfig, env_kwargs
from turbo.plant import EnvSpec, rollout

__all__ = ["bo_gains", "ddpg_seed", "ddpg_winds", "reference_forces", "resolved_env", "train_bo", "train_ddpg"]


def ddpg_seed(train_seed: int) -> int:
    """DDPG's first episode seed for training seed ``t``: ``100_000 + 1000 t``."""
    return 100_000 + 1000 * train_seed


def ddpg_winds(train_seed: int, episodes: int) -> range:
    """The wind seeds of DDPG's training episodes."""
    return range(ddpg_seed(train_seed), ddpg_seed(train_seed) + episodes)


def _spec(env: Mapping[str, Any]) -> EnvSpec:
    return EnvSpec(**env_kwargs(env))


def reference_forces(env: Mapping[str, Any], seeds: list[int]) -> tuple[float, float, float]:
    """The seed's PI episode means of |Fx|, |Fy|, |Fz| (N) on ``seeds``: case B's normalisation."""
    kwargs = {**env, "case": "A"}
    kwargs.pop("load_weight", None)
    kwargs.pop("reference_forces", None)
    summaries, _ = rollout(_spec(kwargs), "pi", seeds)
    fx, fy, fz = (float(np.mean(summaries[c].to_numpy())) for c in ("mean_abs_fx", "mean_abs_fy", "mean_abs_fz"))
    return fx, fy, fz


def resolved_env(cfg: ExperimentConfig) -> dict[str, Any]:
    """The config's ``[env]`` table, with case B's reference forces measured on the training
    winds when the config leaves them out."""
    env = dict(cfg.env)
    if cfg.case == "B" and env.get("reference_forces") is None:
        env["reference_forces"] = list(reference_forces(env, list(cfg.train_seeds)))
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
) -> pl.DataFrame:
    """GP-LCB over the linear law's gains on the training seed's wind; resumes from ``out_dir``.

    Returns:
        The history: ``episode``, ``return`` (the episode's total reward), ``best_return`` and the
        four gains ``w0..w3``.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    spec = _spec(env)

    def objective(w: np.ndarray) -> float:
        summaries, _ = rollout(spec, "linear", [train_seed], w=[float(v) for v in w])
        return -float(summaries["total_reward"].to_numpy()[0])

    config = BOConfig(bounds=((-bound, bound),) * 4, kappa=kappa, n_initial=n_initial, seed=train_seed)
    opt = minimize(objective, config, n_evals=episodes, state_path=out_dir / "bo.json")
    ys = -np.asarray(opt.ys)
    xs = np.asarray(opt.xs)
    history = pl.DataFrame(
        {
            "episode": np.arange(len(ys)),
            "return": ys,
            "best_return": np.maximum.accumulate(ys),
            **{f"w{i}": xs[:, i] for i in range(4)},
        }
    )
    history.write_parquet(out_dir / "history.parquet")
    (out_dir / "best.json").write_text(json.dumps({"w": [float(v) for v in opt.best_x], "return": float(-opt.best_y)}))
    return history


def bo_gains(out_dir: pathlib.Path) -> list[float]:
    """The best gains of a finished BO run."""
    w: list[float] = json.loads((out_dir / "best.json").read_text())["w"]
    return w


def train_ddpg(
    env: Mapping[str, Any],
    ddpg: Mapping[str, Any],
    *,
    train_seed: int,
    out_dir: pathlib.Path,
    progress: bool = False,
) -> pl.DataFrame:
    """DDPG (`turbo.agents.ddpg.train`) on the experiment's env; resumes from ``out_dir``.

    ``ddpg`` holds `turbo.agents.ddpg.DDPGConfig` fields and ``observe``, the extra observation
    channels (e.g. ``["pitch", "torque"]``).

    Returns:
        The training log, one row per episode (``return`` among its columns).
    """
    from turbo.agents.ddpg import DDPGConfig, train

    out_dir.mkdir(parents=True, exist_ok=True)
    settings = dict(ddpg)
    kwargs = env_kwargs(env, channels=list(settings.pop("observe", [])))
    config = DDPGConfig(**{**settings, "seed": ddpg_seed(train_seed)})
    result = train(config, env_kwargs=kwargs, out_dir=out_dir, resume=True, progress=progress)
    return result.log
