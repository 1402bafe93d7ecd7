"""The seed's study end to end: train BO and DDPG on every training seed, evaluate every
controller on held-out winds, and write tables, figures and ``REPORT.md``.

Layout of the output folder, per experiment (``case_a``, ``case_b``)::

    <out>/<name>/config.json              the configuration as run (reference forces included)
    <out>/<name>/bo/seed_<t>/             BO state, history and best gains (resumable)
    <out>/<name>/ddpg/seed_<t>/           DDPG checkpoint and episode log (resumable)
    <out>/<name>/sweep/w_<w>/seed_<t>/    BO for each load weight (case B's Pareto front)
    <out>/<name>/eval/<controller>_<t>.parquet   step logs of the evaluation episodes
    <out>/<name>/summaries.parquet        one row per evaluation episode
    <out>/<name>/learning.parquet         every training episode's return
    <out>/REPORT.md, <out>/tables/, <out>/figures/

Every task writes its results before the next stage reads them, and finished tasks are
skipped when the command runs again: an interrupted run resumes.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from turbo.experiments.config import ExperimentConfig
from turbo.experiments.evaluate import evaluate_policy, zero_policy
from turbo.experiments.sweep import Task, run_tasks
from turbo.experiments.train import bo_gains, ddpg_winds, reference_forces

__all__ = ["Stage", "evaluate_task", "run_experiment"]

#: Controllers in the order of the tables.
CONTROLLERS = ("no control", "baseline", "pi", "bo", "ddpg")


@dataclasses.dataclass(frozen=True)
class Stage:
    """Where a run stands, for progress messages."""

    name: str
    tasks: int


def _slug(label: str) -> str:
    return label.lower().replace(" ", "_")


def evaluate_task(
    env: Mapping[str, Any],
    controller: str,
    seeds: Sequence[int],
    out_path: str,
    train_seed: int | None = None,
    gains: Sequence[float] | None = None,
    checkpoint: str | None = None,
) -> pl.DataFrame:
    """Evaluates one controller on ``seeds``; writes the step logs to ``out_path`` (parquet)
    and returns the summaries. Reuses the file when it is already there."""
    from turbo.experiments.evaluate import make_spec, summarise

    path = pathlib.Path(out_path)
    if path.exists():
        return summarise(pl.read_parquet(path), make_spec(env))
    spec = make_spec(env)
    policy: Any
    if controller == "no control":
        policy = zero_policy
    elif controller in ("baseline", "pi", "bo"):
        from turbo._core import NativePolicy

        name = {"baseline": "baseline", "pi": "pi", "bo": "linear"}[controller]
        natives: dict[int, NativePolicy] = {}

        def policy(obs: np.ndarray, first: bool) -> np.ndarray:
            k = obs.shape[0]
            if k not in natives:
                natives[k] = NativePolicy(spec, name, k, w=None if gains is None else list(gains))
            if first:
                natives[k].reset(obs)
            return natives[k].act(obs)

    elif controller == "ddpg":
        from turbo.agents.ddpg import DDPGAgent

        if checkpoint is None:
            raise ValueError("DDPG evaluation needs a checkpoint")
        agent = DDPGAgent.from_checkpoint(checkpoint)
        cols = [spec.observation_channels.index(c) for c in agent.channels]

        def policy(obs: np.ndarray, first: bool) -> np.ndarray:
            return np.asarray(agent.act(obs[:, cols]), dtype=np.float64)

    else:
        raise ValueError(f"unknown controller {controller!r}")
    logs, summaries = evaluate_policy(env, policy, seeds, label=controller, train_seed=train_seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    logs.write_parquet(tmp)
    tmp.replace(path)
    return summaries


def _bo_task(env: Mapping[str, Any], cfg: ExperimentConfig, seed: int, out: pathlib.Path) -> Task:
    return Task(
        "turbo.experiments.train:train_bo",
        {
            "env": dict(env),
            "train_seed": seed,
            "episodes": cfg.bo.episodes,
            "bound": cfg.bo.bound,
            "kappa": cfg.bo.kappa,
            "n_initial": cfg.bo.n_initial,
            "out_dir": out,
        },
        label=f"BO seed {seed}",
    )


def run_experiment(
    cfg: ExperimentConfig,
    out: pathlib.Path,
    *,
    backend: str = "process",
    max_workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
) -> dict[str, pl.DataFrame]:
    """Trains, evaluates and summarises one experiment into ``out / cfg.name``.

    Returns:
        ``summaries`` (one row per evaluation episode), ``learning`` (every training
        episode's return) and, for experiments with a sweep, ``pareto``.
    """
    root = out / cfg.name
    root.mkdir(parents=True, exist_ok=True)
    env = dict(cfg.env)
    ddpg_episodes = int(cfg.ddpg.get("total_episodes", 40))
    for t in cfg.train_seeds:
        clash = set(ddpg_winds(t, ddpg_episodes)) & set(cfg.eval_seeds)
        if clash:
            raise ValueError(f"evaluation seeds {sorted(clash)} are DDPG training winds of seed {t}")
    if cfg.case == "B" and env.get("reference_forces") is None:
        env["reference_forces"] = list(reference_forces(env, list(cfg.train_seeds)))
    (root / "config.json").write_text(
        json.dumps(
            {
                "name": cfg.name,
                "source": cfg.source,
                "env": env,
                "train_seeds": cfg.train_seeds,
                "eval_seeds": cfg.eval_seeds,
                "bo": dataclasses.asdict(cfg.bo),
                "ddpg": cfg.ddpg,
                "sweep_load_weight": cfg.sweep_load_weight,
            },
            indent=2,
        )
    )

    def run(tasks: list[Task], description: str) -> list[Any]:
        return run_tasks(tasks, backend=backend, max_workers=max_workers, ray_address=ray_address,
                         progress=progress, description=description)

    # Training: BO and DDPG per seed, and BO per load weight for the Pareto front.
    tasks = [_bo_task(env, cfg, t, root / "bo" / f"seed_{t}") for t in cfg.train_seeds]
    tasks += [
        Task(
            "turbo.experiments.train:train_ddpg",
            {"env": env, "ddpg": cfg.ddpg, "train_seed": t, "out_dir": root / "ddpg" / f"seed_{t}"},
            label=f"DDPG seed {t}",
        )
        for t in cfg.train_seeds
    ]
    sweep_seeds = cfg.train_seeds[:2]
    sweep = [(w, t) for w in cfg.sweep_load_weight for t in sweep_seeds]
    tasks += [
        _bo_task({**env, "load_weight": w}, cfg, t, root / "sweep" / f"w_{w:g}" / f"seed_{t}") for w, t in sweep
    ]
    histories = run(tasks, f"{cfg.name}: training")
    n_bo = len(cfg.train_seeds)
    learning = pl.concat(
        [
            h.select(pl.lit("bo").alias("agent"), pl.lit(t).alias("train_seed"), "episode", "return")
            for h, t in zip(histories[:n_bo], cfg.train_seeds)
        ]
        + [
            h.select(
                pl.lit("ddpg").alias("agent"),
                pl.lit(t).alias("train_seed"),
                pl.col("episode").cast(pl.Int64),
                pl.col("return").cast(pl.Float64),
            )
            for h, t in zip(histories[n_bo : 2 * n_bo], cfg.train_seeds)
        ],
        how="vertical_relaxed",
    )
    learning.write_parquet(root / "learning.parquet")

    # Evaluation on the held-out winds.
    ev = root / "eval"
    seeds = list(cfg.eval_seeds)
    jobs: list[Task] = []
    for c in ("no control", "baseline", "pi"):
        jobs.append(Task("turbo.experiments.reproduce:evaluate_task", {
            "env": env, "controller": c, "seeds": seeds, "out_path": str(ev / f"{_slug(c)}.parquet")}))
    for t in cfg.train_seeds:
        jobs.append(Task("turbo.experiments.reproduce:evaluate_task", {
            "env": env, "controller": "bo", "seeds": seeds, "train_seed": t,
            "gains": bo_gains(root / "bo" / f"seed_{t}"), "out_path": str(ev / f"bo_{t}.parquet")}))
        jobs.append(Task("turbo.experiments.reproduce:evaluate_task", {
            "env": env, "controller": "ddpg", "seeds": seeds, "train_seed": t,
            "checkpoint": str(root / "ddpg" / f"seed_{t}" / "checkpoint.pt"),
            "out_path": str(ev / f"ddpg_{t}.parquet")}))
    for w, t in sweep:
        jobs.append(Task("turbo.experiments.reproduce:evaluate_task", {
            "env": {**env, "load_weight": w}, "controller": "bo", "seeds": seeds, "train_seed": t,
            "gains": bo_gains(root / "sweep" / f"w_{w:g}" / f"seed_{t}"),
            "out_path": str(ev / "sweep" / f"bo_w{w:g}_{t}.parquet")}))
    results = run(jobs, f"{cfg.name}: evaluation")
    n_main = 3 + 2 * len(cfg.train_seeds)
    summaries = pl.concat(results[:n_main], how="vertical_relaxed")
    summaries.write_parquet(root / "summaries.parquet")
    out_frames = {"summaries": summaries, "learning": learning}
    if sweep:
        pareto = pl.concat(
            [r.with_columns(pl.lit(w).alias("weight_loads")) for r, (w, _) in zip(results[n_main:], sweep)],
            how="vertical_relaxed",
        )
        pareto.write_parquet(root / "pareto.parquet")
        out_frames["pareto"] = pareto
    return out_frames
