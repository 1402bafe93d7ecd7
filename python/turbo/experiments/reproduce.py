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
import importlib.util
import json
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import polars as pl

from turbo.atomic_io import output_folder, write_parquet_atomic, write_text_atomic
from turbo.errors import ConfigError
from turbo.experiments.config import ExperimentConfig
from turbo.experiments.evaluate import evaluate_policy, zero_policy
from turbo.experiments.sweep import Task, run_tasks
from turbo.experiments.train import bo_gains, resolved_env, training_winds

__all__ = [
    "evaluate_task",
    "play_controller",
    "rosco_discon",
    "rosco_installed",
    "run_experiment",
    "run_experiments",
]

#: Controllers in the order of the tables (``rosco`` where the ``rosco`` extra is installed).
CONTROLLERS = ("none", "baseline", "pi", "rosco", "bo", "ddpg", "tower_feedback", "td3")


def rosco_installed() -> bool:
    """Whether ROSCO's compiled controller can join the reproduction (the ``rosco`` extra)."""
    return importlib.util.find_spec("rosco") is not None


def rosco_discon(env: Mapping[str, Any]) -> pathlib.Path:
    """The DISCON.IN ROSCO runs on an ``[env]`` table's turbine (`turbine_discon`, which
    `turbo.controllers.Rosco` also defaults to): its deck's (``DLL_InFile`` of its ServoDyn), or
    the NREL 5-MW deck's that the ``rosco`` wheel ships for the built-in 5-MW.

    Raises:
        ConfigError: the turbine has no known DISCON.IN.
        DeckError: rosco is not installed.
    """
    from turbo.controllers_rosco import turbine_discon
    from turbo.turbines import resolve_turbine

    turbine = env.get("turbine")
    return turbine_discon(None if turbine is None else resolve_turbine(turbine))


def _rosco_overrides(env: Mapping[str, Any]) -> dict[str, int]:
    """What ROSCO runs with switched off on an ``[env]`` table's turbine (`plant_overrides`)."""
    from turbo.controllers_rosco import plant_overrides

    return plant_overrides(rosco_discon(env))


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
    logs, summaries = play_controller(
        env, controller, seeds, train_seed=train_seed, gains=gains, checkpoint=checkpoint
    )
    write_parquet_atomic(logs, path)
    return summaries


def play_controller(
    env: Mapping[str, Any],
    controller: str,
    seeds: Sequence[int],
    *,
    train_seed: int | None = None,
    gains: Sequence[float] | None = None,
    checkpoint: str | None = None,
    discon_overrides: Mapping[str, float] | None = None,
) -> tuple[pl.DataFrame, pl.DataFrame]:
    """One controller (`CONTROLLERS`) on an ``[env]`` table's winds ``seeds``: its step logs and
    summaries (`turbo.experiments.evaluate.evaluate_policy`). ``gains`` are the BO law's,
    ``checkpoint`` DDPG's; ``discon_overrides`` are DISCON.IN values ROSCO runs with besides
    those that switch off what the plant cannot run (`turbo.controllers_rosco.plant_overrides`)."""
    from turbo.experiments.evaluate import make_spec

    spec = make_spec(env)
    policy: Any
    overrides: dict[str, Any] = {}
    if controller == "none":
        policy = zero_policy
    elif controller in ("baseline", "pi", "bo"):
        from turbo.envs.evaluation import native_policy

        name = {"baseline": "baseline", "pi": "pi", "bo": "linear"}[controller]
        policy = native_policy(spec, name, gains)
    elif controller == "tower_feedback":
        from turbo.envs.evaluation import native_policy
        from turbo.experiments.evaluate import OBS_CHANNELS

        if gains is None:
            raise ConfigError("the tower-feedback law needs its gains [k_v, k_a, corner_rad_s, limit_rad]")
        # The law reads the tower-top fore-aft acceleration, as a turbine's controller does.
        overrides = {"channels": [*OBS_CHANNELS, "YawBrTAxp"]}
        policy = native_policy(make_spec(env, **overrides), "tower_feedback", gains)

    elif controller == "ddpg":
        from turbo.agents.ddpg import DDPGAgent

        if checkpoint is None:
            raise ConfigError("DDPG evaluation needs a checkpoint")
        agent = DDPGAgent.from_checkpoint(checkpoint)
        # Evaluated step by step like every controller, on the env's actions the agent trained
        # with, each decision held for its `action_repeat` plant steps as the training env did,
        # observing at least what it observed.
        overrides = agent.plant_step_options()
        extra = [c for c in agent.channels if c not in spec.observation_channels]
        if extra:
            overrides["channels"] = [*spec.observation_channels[2:], *extra]  # after wind and speed
        policy = agent.plant_step_policy(make_spec(env, **overrides).observation_channels)
    elif controller == "td3":
        from turbo.agents.td3 import load_policy

        if checkpoint is None:
            raise ConfigError("TD3 evaluation needs its run's folder (checkpoint)")
        policy, options = load_policy(checkpoint)
        overrides = {**options, "action_repeat": 1}

    elif controller == "rosco":
        return _play_rosco(env, seeds, discon_overrides or {})
    else:
        raise ConfigError(f"unknown controller {controller!r} ({', '.join(CONTROLLERS)})")
    return evaluate_policy(env, policy, seeds, label=controller, train_seed=train_seed, overrides=overrides)


def _play_rosco(
    env: Mapping[str, Any], seeds: Sequence[int], discon_overrides: Mapping[str, float]
) -> tuple[pl.DataFrame, pl.DataFrame]:
    """ROSCO's libdiscon (`turbo.controllers.Rosco`) on the turbine's DISCON.IN, one instance
    per sub-env, on rate actions at every plant step (the evaluation env's own, whatever an
    ``[env]`` table says of its actions), with the modes turbo's plant cannot run switched off
    (`turbo.controllers_rosco.plant_overrides`: the BAR 10's flaps, the NREL 2.8-127's IPC) and
    ``discon_overrides``."""
    from turbo.controllers_rosco import STRUCTURAL_OBSERVATION, Rosco, plant_overrides
    from turbo.experiments.evaluate import OBS_CHANNELS, make_spec

    discon = rosco_discon(env)
    switched_off = {**plant_overrides(discon), **discon_overrides}
    rates: dict[str, Any] = {"action": "rate", "action_repeat": 1}
    if env.get("plant") == "structural":
        # ROSCO's structural signals: the generator's speed, the tower-top accelerations, the
        # azimuth and the nacelle's pitch acceleration.
        rates["channels"] = [*OBS_CHANNELS, *STRUCTURAL_OBSERVATION]
    spec = make_spec(env, **rates)
    made: dict[int, Rosco] = {}

    def policy(obs: np.ndarray, first: bool) -> np.ndarray:
        k = obs.shape[0]
        if k not in made:
            made[k] = Rosco(spec, k, discon=discon, discon_overrides=switched_off)
        return made[k].policy(obs, first)

    try:
        return evaluate_policy(env, policy, seeds, label="rosco", overrides=rates)
    finally:
        for r in made.values():
            r.close()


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
            "noise": cfg.bo.noise,
            "warp": cfg.bo.warp,
            "out_dir": out,
        },
        label=f"BO seed {seed}",
    )


@dataclasses.dataclass
class _Plan:
    """One experiment's folders, environment and task lists."""

    cfg: ExperimentConfig
    root: pathlib.Path
    env: dict[str, Any]
    sweep: list[tuple[float, int]]
    #: Whether ROSCO is evaluated beside the PI (`rosco_installed`).
    rosco: bool = False


def _prepare(cfg: ExperimentConfig, out: pathlib.Path, *, rosco: bool) -> _Plan:
    root = out / cfg.name
    root.mkdir(parents=True, exist_ok=True)
    episodes = max(int(cfg.ddpg.get("total_episodes", 40)), cfg.bo.episodes)
    for t in cfg.train_seeds:
        clash = set(training_winds(t, episodes)) & set(cfg.eval_seeds)
        if clash:
            raise ConfigError(f"evaluation seeds {sorted(clash)} are training winds of seed {t}")
    env = resolved_env(cfg)
    overrides = _rosco_overrides(env) if rosco else {}
    write_text_atomic(
        root / "config.json",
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
                "sweep_seeds": cfg.sweep_seeds,
                "rosco": rosco,
                **({"rosco_overrides": overrides} if overrides else {}),
            },
            indent=2,
        ),
    )
    # BO's Pareto sweep: the first `sweep_seeds` training seeds at every load weight.
    sweep = [(w, t) for w in cfg.sweep_load_weight for t in cfg.train_seeds[: cfg.sweep_seeds]]
    return _Plan(cfg, root, env, sweep, rosco=rosco)


def swept_env(env: Mapping[str, Any], weight_loads: float) -> dict[str, Any]:
    """The ``[env]`` table of the Pareto sweep at load weight ``weight_loads``. Above weight 1
    the trip's penalty per step left grows with the weight, ``trip_penalty * weight_loads``: a
    law that loads the rotor as the PI does pays ``weight_loads`` per step for its thrust (r2
    divides it by the PI's mean), so at weight 3 a trip at the default penalty of 2 per step
    left would cost less than running on.

    >>> swept_env({"trip_penalty": 2.0}, 3.0)
    {'trip_penalty': 6.0, 'weight_loads': 3.0}
    """
    penalty = float(env.get("trip_penalty", 2.0)) * max(1.0, weight_loads)
    return {**env, "trip_penalty": penalty, "weight_loads": weight_loads}


def _training_tasks(p: _Plan) -> tuple[list[Task], list[Task]]:
    """(DDPG tasks, BO tasks): BO per seed, then BO per load weight of the sweep."""
    cfg, root, env = p.cfg, p.root, p.env
    ddpg = [
        Task(
            "turbo.experiments.train:train_ddpg",
            {"env": env, "ddpg": cfg.ddpg, "train_seed": t, "out_dir": root / "ddpg" / f"seed_{t}"},
            label=f"{cfg.name} DDPG seed {t}",
        )
        for t in cfg.train_seeds
    ]
    bo = [_bo_task(env, cfg, t, root / "bo" / f"seed_{t}") for t in cfg.train_seeds]
    bo += [_bo_task(swept_env(env, w), cfg, t, root / "sweep" / f"w_{w:g}" / f"seed_{t}") for w, t in p.sweep]
    return ddpg, bo


def _learning(p: _Plan, ddpg: Sequence[pl.DataFrame], bo: Sequence[pl.DataFrame]) -> pl.DataFrame:
    seeds = p.cfg.train_seeds
    learning = pl.concat(
        [
            h.select(
                pl.lit("bo").alias("agent"),
                pl.lit(t).alias("train_seed"),
                pl.col("episode").cast(pl.Int64),
                pl.col("return").cast(pl.Float64),
                pl.col("wind_seed").cast(pl.Int64),
            )
            for h, t in zip(bo[: len(seeds)], seeds)
        ]
        + [
            h.select(
                pl.lit("ddpg").alias("agent"),
                pl.lit(t).alias("train_seed"),
                pl.col("episode").cast(pl.Int64),
                pl.col("return").cast(pl.Float64),
                pl.col("seed").cast(pl.Int64).alias("wind_seed"),
            )
            for h, t in zip(ddpg, seeds)
        ],
        how="vertical_relaxed",
    )
    write_parquet_atomic(learning, p.root / "learning.parquet")
    return learning


def _eval_tasks(p: _Plan) -> list[Task]:
    """No control, baseline and PI; BO and DDPG per training seed; then the sweep's BO laws."""
    cfg, root, env = p.cfg, p.root, p.env
    ev = root / "eval"
    seeds = list(cfg.eval_seeds)
    target = "turbo.experiments.reproduce:evaluate_task"

    def job(controller: str, path: pathlib.Path, **kw: Any) -> Task:
        return Task(
            target, {"env": env, "controller": controller, "seeds": seeds, "out_path": str(path), **kw}
        )

    jobs = [job(c, ev / f"{_slug(c)}.parquet") for c in _untrained(p)]
    for t in cfg.train_seeds:
        jobs.append(
            job("bo", ev / f"bo_{t}.parquet", train_seed=t, gains=bo_gains(root / "bo" / f"seed_{t}"))
        )
        jobs.append(
            job(
                "ddpg",
                ev / f"ddpg_{t}.parquet",
                train_seed=t,
                checkpoint=str(root / "ddpg" / f"seed_{t}" / "checkpoint.pt"),
            )
        )
    for w, t in p.sweep:
        jobs.append(
            Task(
                target,
                {
                    "env": swept_env(env, w),
                    "controller": "bo",
                    "seeds": seeds,
                    "train_seed": t,
                    "gains": bo_gains(root / "sweep" / f"w_{w:g}" / f"seed_{t}"),
                    "out_path": str(ev / "sweep" / f"bo_w{w:g}_{t}.parquet"),
                },
            )
        )
    return jobs


def _untrained(p: _Plan) -> tuple[str, ...]:
    """The controllers evaluated without training: no control, the baseline, the PI, and ROSCO
    where the plan has it."""
    return ("none", "baseline", "pi", "rosco") if p.rosco else ("none", "baseline", "pi")


def _evaluation(p: _Plan, results: Sequence[pl.DataFrame]) -> dict[str, pl.DataFrame]:
    n_main = len(_untrained(p)) + 2 * len(p.cfg.train_seeds)
    summaries = pl.concat(results[:n_main], how="vertical_relaxed")
    write_parquet_atomic(summaries, p.root / "summaries.parquet")
    frames = {"summaries": summaries}
    if p.sweep:
        pareto = pl.concat(
            [r.with_columns(pl.lit(w).alias("weight_loads")) for r, (w, _) in zip(results[n_main:], p.sweep)],
            how="vertical_relaxed",
        )
        write_parquet_atomic(pareto, p.root / "pareto.parquet")
        frames["pareto"] = pareto
    return frames


def run_experiments(
    cfgs: Sequence[ExperimentConfig],
    out: pathlib.Path,
    *,
    backend: str = "process",
    max_workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    rosco: bool | None = None,
) -> dict[str, dict[str, pl.DataFrame]]:
    """Trains, evaluates and summarises experiments into ``out / cfg.name``.

    All experiments' training runs share one pool, the long DDPG runs first, and then all
    evaluations share one, so that no worker idles while another experiment has work.

    ``rosco``: evaluate ROSCO's compiled controller beside the PI (on the turbine's DISCON.IN;
    the built-in 5-MW runs the NREL-5MW deck's); None: where the ``rosco`` extra is installed.

    Returns:
        Per experiment: ``summaries`` (one row per evaluation episode), ``learning`` (every
        training episode's return) and, for experiments with a sweep, ``pareto``.

    Raises:
        OutputLockedError: another process holds ``out`` (`turbo.atomic_io.output_folder`).
    """
    with output_folder(out):
        return _run_experiments(
            cfgs,
            out,
            backend=backend,
            max_workers=max_workers,
            ray_address=ray_address,
            progress=progress,
            rosco=rosco,
        )


def _run_experiments(
    cfgs: Sequence[ExperimentConfig],
    out: pathlib.Path,
    *,
    backend: str,
    max_workers: int | None,
    ray_address: str | None,
    progress: bool,
    rosco: bool | None,
) -> dict[str, dict[str, pl.DataFrame]]:
    with_rosco = rosco_installed() if rosco is None else rosco
    plans = [_prepare(c, out, rosco=with_rosco) for c in cfgs]

    def run(tasks: list[Task], description: str) -> list[Any]:
        return run_tasks(
            tasks,
            backend=backend,
            max_workers=max_workers,
            ray_address=ray_address,
            progress=progress,
            description=description,
        )

    split = [_training_tasks(p) for p in plans]
    ddpg_tasks = [t for d, _ in split for t in d]
    bo_tasks = [t for _, b in split for t in b]
    trained = run(ddpg_tasks + bo_tasks, "training")
    ddpg_out, bo_out = trained[: len(ddpg_tasks)], trained[len(ddpg_tasks) :]
    results: dict[str, dict[str, pl.DataFrame]] = {}
    i = j = 0
    for p, (d, b) in zip(plans, split):
        results[p.cfg.name] = {"learning": _learning(p, ddpg_out[i : i + len(d)], bo_out[j : j + len(b)])}
        i, j = i + len(d), j + len(b)
    evals = [_eval_tasks(p) for p in plans]
    evaluated = run([t for e in evals for t in e], "evaluation")
    k = 0
    for p, e in zip(plans, evals):
        results[p.cfg.name].update(_evaluation(p, evaluated[k : k + len(e)]))
        k += len(e)
    return results


def run_experiment(
    cfg: ExperimentConfig,
    out: pathlib.Path,
    *,
    backend: str = "process",
    max_workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    rosco: bool | None = None,
) -> dict[str, pl.DataFrame]:
    """`run_experiments` for one experiment."""
    return run_experiments(
        [cfg],
        out,
        backend=backend,
        max_workers=max_workers,
        ray_address=ray_address,
        progress=progress,
        rosco=rosco,
    )[cfg.name]
