"""Peers on the same budget: stable-baselines3's DDPG, TD3 and SAC against turbo's DDPG and BO.

    pip install '.[rl,test]' && python benches/bench_agents.py --seeds 5
    python benches/bench_agents.py --seeds 3 --out agents.json            # the run in docs/reproduce.md
    python benches/bench_agents.py --seeds 1 --episodes 8 --algos sac,bo   # a quick look

Every agent trains on case A's protocol (``configs/case_a.toml``): training seed ``t`` plays
``--episodes`` episodes (40, the seed's budget), episode ``e`` on env seed
``training_wind(t, e) = 100000 + 1000 t + e``, and is then evaluated on the 8 held-out winds
(``[seeds].evaluate``, 1000..1007) step by step like every controller in the study; the PI plays
the same winds. A seed *beats the PI* when its mean held-out return exceeds the PI's.

- ``ddpg``, ``td3``, ``sac``: stable-baselines3 on the env turbo's DDPG acts on (the ``[ddpg]``
  table's env options: a residual around the PI of at most 2 deg and 4 kN m, one decision per
  0.25 s, observing ``[wind_filtered, rotor_speed, pitch, torque]``), one ``gym.make`` env whose
  e-th reset is seeded ``training_wind(t, e)``. SB3's defaults (learning rates, batch 256, one
  gradient step per transition, buffer, tau) except: ``learning_starts`` turbo's (1600),
  ``gamma = 0.99`` per decision, the seed's widths ``net_arch = dict(pi=[32, 32], qf=[64, 32,
  32])``, ``NormalActionNoise(0, 0.1)`` for DDPG and TD3 (turbo's Gaussian 0.1), ``device="cpu"``,
  ``seed=t``. Training stops after ``--episodes`` episodes (a trip ends one early, as for turbo's
  DDPG), at most ``--episodes`` x 400 decisions. The observations are scaled as
  turbo's DDPG scales them (`ObsScaling.for_channels`: the torque channel is ~4e4 N m raw);
  ``--raw-obs`` gives SB3 the raw ones.
- ``turbo-ddpg``: `turbo.experiments.train.train_ddpg` with the ``[ddpg]`` table (bench_ddpg.py's
  ``run_seed``).
- ``bo``: `turbo.experiments.train.train_bo` with the ``[bo]`` table, the kept gains evaluated.

Prints, and writes to ``--out`` as JSON (rewritten after every run), per algorithm: the held-out
mean return (mean over seeds), mean power, time above rated rotor speed per episode, trips and
stalls (bench_ddpg.py's) in all evaluation episodes, k of n seeds that beat the PI with the 95 % Clopper-Pearson interval,
and the median training wall time. Runs are sequential, one torch thread each, seed-major (every
algorithm on seed 0, then seed 1, ...): the times are one core's, on whatever else the machine
is doing.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import polars as pl
from bench_ddpg import held_out_stats, k_of_n, run_seed  # benches/ is this script's folder
from turbo.errors import ConfigError

ALGOS = ("ddpg", "td3", "sac", "turbo-ddpg", "bo")
SB3_ALGOS = ("ddpg", "td3", "sac")


class TrainingWinds(gym.Wrapper[Any, Any, Any, Any]):
    """Seeds the env's e-th reset with ``training_wind(train_seed, e)``, whatever seed it is given
    (SB3 seeds only its first reset)."""

    def __init__(self, env: gym.Env[Any, Any], train_seed: int) -> None:
        super().__init__(env)
        self.train_seed = train_seed
        self.episodes = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        from turbo.experiments.train import training_wind

        wind = training_wind(self.train_seed, self.episodes)
        self.episodes += 1
        return self.env.reset(seed=wind, options=options)


class Scaled(gym.ObservationWrapper[Any, Any, Any]):
    """Observations scaled by a `turbo.agents.ddpg.ObsScaling`, float32."""

    def __init__(self, env: gym.Env[Any, Any], scale: Callable[[np.ndarray], np.ndarray]) -> None:
        super().__init__(env)
        self.scale = scale
        shape = env.observation_space.shape
        assert shape is not None
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape, dtype=np.float32)

    def observation(self, observation: Any) -> Any:
        return self.scale(np.asarray(observation)[None])[0]


def split_ddpg(ddpg: Mapping[str, Any]) -> tuple[list[str], dict[str, Any]]:
    """The ``[ddpg]`` table's extra observation channels and env action options."""
    from turbo.agents.ddpg import ACTION_KEYS

    return list(ddpg.get("observe", [])), {k: ddpg[k] for k in ACTION_KEYS if k in ddpg}


@dataclass(frozen=True)
class Study:
    """What every run shares: case A's env, its [ddpg] and [bo] tables, the held-out winds and
    the PI's summaries on them."""

    env: dict[str, Any]
    ddpg: dict[str, Any]
    bo: Any  # turbo.experiments.config.BOSettings
    winds: list[int]
    pi: pl.DataFrame
    rated_rad_s: float
    root: pathlib.Path


def run_sb3(algo: str, study: Study, t: int, episodes: int, raw_obs: bool) -> dict[str, Any]:
    """Trains SB3's ``algo`` on seed ``t``'s training winds and evaluates it on the held-out ones."""
    from stable_baselines3 import DDPG, SAC, TD3
    from stable_baselines3.common.callbacks import StopTrainingOnMaxEpisodes
    from stable_baselines3.common.noise import NormalActionNoise
    from turbo.agents.ddpg import ObsScaling
    from turbo.envs import ENV_ID
    from turbo.experiments.config import env_kwargs
    from turbo.experiments.evaluate import evaluate_policy, held_policy, make_spec
    from turbo.plant import EnvSpec

    channels, actions = split_ddpg(study.ddpg)
    kwargs = env_kwargs(study.env, channels=channels, **actions)
    spec = EnvSpec(**kwargs)
    repeat = int(actions.get("action_repeat", 1))
    decisions = spec.episode_steps // repeat  # per full episode
    scaling = ObsScaling.for_channels(spec.observation_channels, tsr_opt=spec.optimum[0])
    scale: Callable[[np.ndarray], np.ndarray] = (
        (lambda o: np.asarray(o, dtype=np.float32)) if raw_obs else scaling
    )
    winds_env = TrainingWinds(gym.make(ENV_ID, **kwargs), t)
    train_env: gym.Env[Any, Any] = winds_env if raw_obs else Scaled(winds_env, scaling)
    common: dict[str, Any] = {
        "learning_starts": int(study.ddpg["learning_starts"]),
        "gamma": 0.99,
        "policy_kwargs": {"net_arch": {"pi": [32, 32], "qf": [64, 32, 32]}},
        "device": "cpu",
        "seed": t,
        "verbose": 0,
    }
    noise = NormalActionNoise(np.zeros(2), np.full(2, 0.1))
    cls = {"ddpg": DDPG, "td3": TD3, "sac": SAC}[algo]
    model = cls("MlpPolicy", train_env, **common, **({} if algo == "sac" else {"action_noise": noise}))
    stop = StopTrainingOnMaxEpisodes(episodes)
    t0 = time.perf_counter()
    model.learn(total_timesteps=episodes * decisions, callback=stop)
    wall = time.perf_counter() - t0
    # Evaluated step by step on the study's env, each decision held for `repeat` plant steps.
    eval_channels = make_spec(study.env).observation_channels
    cols = [eval_channels.index(c) for c in spec.observation_channels]
    policy = held_policy(lambda obs: model.predict(scale(obs[:, cols]), deterministic=True)[0], repeat)
    _, ev = evaluate_policy(
        study.env, policy, study.winds, label=algo, train_seed=t, overrides={**actions, "action_repeat": 1}
    )
    return {
        "train_seed": t,
        "train_wall_s": wall,
        "episodes": int(stop.n_episodes),
        "train_steps": int(model.num_timesteps),
        **held_out_stats(ev, study.pi, study.rated_rad_s),
    }


def run_bo(study: Study, t: int, episodes: int) -> dict[str, Any]:
    """turbo's GP-LCB over the linear law on seed ``t``, the kept gains evaluated."""
    from turbo.experiments.reproduce import evaluate_task
    from turbo.experiments.train import bo_gains, train_bo

    out, bo = study.root / f"bo_{t}", study.bo
    t0 = time.perf_counter()
    history = train_bo(
        study.env,
        train_seed=t,
        episodes=episodes,
        bound=bo.bound,
        kappa=bo.kappa,
        n_initial=min(bo.n_initial, episodes),
        noise=bo.noise,
        warp=bo.warp,
        out_dir=out,
    )
    wall = time.perf_counter() - t0
    ev = evaluate_task(
        study.env, "bo", study.winds, str(out / "eval.parquet"), train_seed=t, gains=bo_gains(out)
    )
    return {
        "train_seed": t,
        "train_wall_s": wall,
        "episodes": history.height,
        **held_out_stats(ev, study.pi, study.rated_rad_s),
    }


def run_one(algo: str, study: Study, t: int, episodes: int, raw_obs: bool) -> dict[str, Any]:
    if algo in SB3_ALGOS:
        return run_sb3(algo, study, t, episodes, raw_obs)
    if algo == "bo":
        return run_bo(study, t, episodes)
    ddpg = {**study.ddpg, "total_episodes": episodes}
    return run_seed(study.env, ddpg, t, study.winds, study.root / "turbo-ddpg", study.pi)


def summarise(algo: str, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """One algorithm's row: means over seeds, totals over evaluation episodes, k of n."""
    return {
        "algo": algo,
        "mean_return": float(np.mean([r["mean_return"] for r in rows])),
        "mean_power_w": float(np.mean([r["mean_power_w"] for r in rows])),
        "time_above_rated_s": float(np.mean([r["time_above_rated_s"] for r in rows])),
        "eval_episodes": sum(len(r["returns"]) for r in rows),
        **k_of_n(rows),
    }


def print_table(pi: dict[str, Any], table: list[dict[str, Any]]) -> None:
    print(
        f"\n{'algorithm':11s} {'return':>9s} {'MW':>6s} {'above rated s':>13s} {'trips':>8s} "
        f"{'stalls':>8s} {'beats PI (95 % CI)':>22s} {'train s':>8s}"
    )
    n_pi = len(pi["returns"])
    print(
        f"{'pi':11s} {pi['mean_return']:9.1f} {pi['mean_power_w'] / 1e6:6.3f} {pi['time_above_rated_s']:13.2f} "
        f"{pi['trips']:>3d} of {n_pi:<2d} {0:>3d} of {n_pi:<2d} {'-':>22s} {'-':>8s}"
    )
    for s in table:
        lo, hi = s["clopper_pearson_95"]
        beats = f"{s['beats_pi']} of {s['seeds']} ({lo:.2f}-{hi:.2f})"
        n = s["eval_episodes"]
        print(
            f"{s['algo']:11s} {s['mean_return']:9.1f} {s['mean_power_w'] / 1e6:6.3f} {s['time_above_rated_s']:13.2f} "
            f"{s['eval_trips']:>3d} of {n:<2d} {s['eval_stalls']:>3d} of {n:<2d} {beats:>22s} "
            f"{s['train_wall_s_median']:8.1f}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="training seeds 0 .. n-1")
    ap.add_argument("--algos", default=",".join(ALGOS), help=f"comma-separated, of {', '.join(ALGOS)}")
    ap.add_argument("--episodes", type=int, default=40, help="training episodes per run (the seed's 40)")
    ap.add_argument("--raw-obs", action="store_true", help="SB3 agents observe the unscaled channels")
    ap.add_argument("--out", type=pathlib.Path, default=None, help="JSON results")
    args = ap.parse_args()
    algos = [a.strip() for a in args.algos.split(",") if a.strip()]
    unknown = sorted(set(algos) - set(ALGOS))
    if unknown or not algos:
        raise ConfigError(f"--algos: unknown {unknown} (choose from {', '.join(ALGOS)})")
    if args.seeds < 1 or args.episodes < 1:
        raise ConfigError("--seeds and --episodes must be >= 1")

    import torch
    from turbo.experiments.config import load_config
    from turbo.experiments.evaluate import make_spec
    from turbo.experiments.reproduce import evaluate_task
    from turbo.experiments.train import resolved_env

    torch.set_num_threads(1)
    cfg = load_config("case_a")
    env = resolved_env(cfg)
    winds = list(cfg.eval_seeds)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    t_start = time.perf_counter()
    rows: dict[str, list[dict[str, Any]]] = {a: [] for a in algos}
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        pi_ev = evaluate_task(env, "pi", winds, str(root / "pi.parquet"))
        rated = make_spec(env).rated_rotor_speed_rad_s
        study = Study(env, dict(cfg.ddpg), cfg.bo, winds, pi_ev, rated, root)
        pi = held_out_stats(pi_ev, pi_ev, rated)
        print(
            f"case A, {args.episodes} training episodes per run, held-out winds {winds[0]}..{winds[-1]}; "
            f"{os.cpu_count()} cores, load average at start {load:.2f}; SB3 observations "
            f"{'raw' if args.raw_obs else 'scaled as turbo DDPG scales them'}"
        )
        print(f"PI mean held-out return {pi['mean_return']:.1f}")
        print(
            f"{'algorithm':11s} {'seed':>4s} {'return':>9s} {'vs PI':>8s} {'MW':>6s} {'trips':>5s} "
            f"{'episodes':>8s} {'wall s':>7s}"
        )
        table: list[dict[str, Any]] = []
        for t in range(args.seeds):
            for algo in algos:
                r = run_one(algo, study, t, args.episodes, args.raw_obs)
                rows[algo].append(r)
                print(
                    f"{algo:11s} {t:>4d} {r['mean_return']:>9.1f} {r['margin']:>+8.1f} "
                    f"{r['mean_power_w'] / 1e6:>6.3f} {r['trips']:>5d} {r['episodes']:>8d} {r['train_wall_s']:>7.1f}",
                    flush=True,
                )
                table = [summarise(a, rs) for a, rs in rows.items() if rs]
                if args.out is not None:  # after every run: an interrupted bench keeps its results
                    result = {
                        "command": " ".join(["python", *sys.argv]),
                        "episodes": args.episodes,
                        "raw_obs": args.raw_obs,
                        "eval_winds": winds,
                        "load_average_start": load,
                        "pi": pi,
                        "summary": table,
                        "runs": rows,
                    }
                    args.out.write_text(json.dumps(result, indent=2))
    print_table(pi, table)
    end = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"\nwall time {time.perf_counter() - t_start:.0f} s; load average at the end {end:.2f}")


if __name__ == "__main__":
    main()
