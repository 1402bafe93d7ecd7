"""Evaluation episodes: any controller on held-out winds, logged step by step and summarised.

Every controller (no control, the native baseline and PI, the linear law, DDPG) runs through
the same `turbo.plant.BatchEnv`, observing ``[u_filtered, omega, pitch, torque]``; each episode's
step log is a polars DataFrame, and one summary definition serves them all (`summarise`).

>>> from turbo.experiments.evaluate import evaluate_policy, zero_policy
>>> from turbo.plant import EnvSpec
>>> logs, summary = evaluate_policy({"case": "A", "episode_steps": 200}, zero_policy, [1000, 1001], label="no control")
>>> summary.select("controller", "eval_seed").rows()
[('no control', 1000), ('no control', 1001)]
>>> logs.height
400
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import polars as pl

from turbo.experiments.config import env_kwargs
from turbo.plant import BatchEnv, EnvSpec

__all__ = ["OBS_CHANNELS", "Policy", "evaluate_policy", "make_spec", "summarise", "zero_policy"]

#: What the evaluation envs observe: the seed's state, then the actuators (for native controllers).
OBS_CHANNELS = ["pitch", "torque"]

#: A policy for evaluation: ``(obs (n, 4), first) -> actions (n, 2)``; ``first`` marks episode starts.
Policy = Callable[[npt.NDArray[np.float64], bool], npt.NDArray[np.float64]]


def make_spec(env: Mapping[str, Any], **overrides: Any) -> EnvSpec:
    """An `EnvSpec` from a config's ``[env]`` table, observing `OBS_CHANNELS` too."""
    return EnvSpec(**env_kwargs(env, **overrides, channels=OBS_CHANNELS))


def zero_policy(obs: npt.NDArray[np.float64], first: bool) -> npt.NDArray[np.float64]:
    """No control: pitch and torque held where the episode starts them."""
    return np.zeros((obs.shape[0], 2))


def _runs(seeds: Sequence[int]) -> list[list[int]]:
    """Splits seeds into runs of consecutive values (one batch each: sub-env i gets seed + i)."""
    runs: list[list[int]] = []
    for s in seeds:
        if runs and s == runs[-1][-1] + 1:
            runs[-1].append(s)
        else:
            runs.append([s])
    return runs


def evaluate_policy(
    env: Mapping[str, Any],
    policy: Policy,
    seeds: Sequence[int],
    *,
    label: str,
    train_seed: int | None = None,
) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Plays one episode per wind seed with ``policy``.

    Returns:
        The step logs of all episodes (columns ``controller``, ``train_seed``, ``eval_seed``,
        ``step``, ``time``, ``reward``, ``action_pitch``, ``action_torque`` and the info
        channels) and one `summarise` row per episode.
    """
    spec = make_spec(env)
    channels = EnvSpec.info_channels()
    logs: list[pl.DataFrame] = []
    for run in _runs(list(seeds)):
        n, steps = len(run), spec.episode_steps
        batch = BatchEnv(spec, num_envs=n, seed=run[0])
        obs = batch.reset(seed=run[0])
        obs0 = obs.copy()
        rewards = np.zeros((steps, n))
        actions = np.zeros((steps, n, 2))
        info = np.zeros((steps, len(channels), n))
        o, r = np.zeros_like(obs), np.zeros(n)
        term, trunc = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        done = np.zeros(n, dtype=bool)
        length = np.full(n, steps)
        for k in range(steps):
            a = np.ascontiguousarray(policy(obs, k == 0), dtype=np.float64)
            actions[k] = a
            batch.native.step_into(a, o, r, term, trunc, info[k], info_layout="channel")
            rewards[k] = r
            ended = (term | trunc) & ~done
            length[ended] = k + 1
            done |= term | trunc
            obs = o.copy()
            if done.all():
                break
        for i, seed in enumerate(run):
            m = int(length[i])
            cols: dict[str, Any] = {
                "controller": [label] * m,
                "train_seed": pl.Series([train_seed] * m, dtype=pl.Int64),
                "eval_seed": [seed] * m,
                "step": np.arange(m),
                "time": np.arange(m) * spec.dt,
                "reward": rewards[:m, i],
                "action_pitch": actions[:m, i, 0],
                "action_torque": actions[:m, i, 1],
            }
            cols.update({c: info[:m, j, i] for j, c in enumerate(channels)})
            cols["initial_rotor_speed"] = np.full(m, obs0[i, 1])
            cols["initial_pitch"] = np.full(m, obs0[i, 2])
            cols["initial_torque"] = np.full(m, obs0[i, 3])
            logs.append(pl.DataFrame(cols))
    log = pl.concat(logs)
    return log, summarise(log, spec)


def _mean(s: pl.Series) -> float:
    return float(np.mean(s.to_numpy()))


def _sum(s: pl.Series) -> float:
    return float(np.sum(s.to_numpy()))


def summarise(log: pl.DataFrame, spec: EnvSpec) -> pl.DataFrame:
    """One row per episode of a step log (see `evaluate_policy`).

    Means are over the episode's steps. ``cp_max_bound`` is the episode mean of
    ``eta rho A Cp_max u^3 / 2`` on the true wind at the steps' ends (for the periodic Kaimal
    records, the same samples as the steps' starts); ``capture_fraction`` is mean power over it;
    ``delta_kinetic_energy`` is ``J (omega_end^2 - omega_0^2) / 2``; travels are sums of absolute
    changes; ``flap_del`` is the blade-root flapwise damage-equivalent load (rainflow, Wöhler
    exponent 10, 1 Hz equivalent; 0 without BEM aerodynamics).
    """
    from turbo.analysis.rainflow import damage_equivalent_load

    _, cp_max = spec.optimum
    area = math.pi * spec.radius**2
    rho, eta, inertia = spec.air_density, spec.generator_efficiency, spec.total_inertia
    rows: list[dict[str, Any]] = []
    for key, ep in log.group_by(["controller", "train_seed", "eval_seed"], maintain_order=True):
        controller, train_seed, eval_seed = key
        n = ep.height
        u = ep["wind"].to_numpy()
        bound = float(np.mean(eta * 0.5 * rho * area * cp_max * np.clip(u, 0.0, None) ** 3))
        power = ep["power"].to_numpy()
        omega = ep["rotor_speed"].to_numpy()
        pitch = np.concatenate([ep["initial_pitch"].to_numpy()[:1], ep["pitch"].to_numpy()])
        torque = np.concatenate([ep["initial_torque"].to_numpy()[:1], ep["torque"].to_numpy()])
        omega0 = float(ep["initial_rotor_speed"].to_numpy()[0])
        flap = ep["flap_moment"].to_numpy()
        duration = n * spec.dt
        rows.append(
            {
                "controller": controller,
                "train_seed": train_seed,
                "eval_seed": eval_seed,
                "steps": n,
                "total_reward": _sum(ep["reward"]),
                "mean_power": float(power.mean()),
                "mean_wind": float(u.mean()),
                "mean_tsr": _mean(ep["tsr"]),
                "mean_rotor_speed": float(omega.mean()),
                "mean_pitch_deg": math.degrees(_mean(ep["pitch"])),
                "mean_torque": _mean(ep["torque"]),
                "cp_max_bound": bound,
                "capture_fraction": float(power.mean()) / bound,
                "delta_kinetic_energy": 0.5 * inertia * (omega[-1] ** 2 - omega0**2),
                "overspeed_steps": int(_sum(ep["overspeed"])),
                "overpower_steps": int(_sum(ep["overpower"])),
                "pitch_saturated_steps": int(_sum(ep["pitch_saturated"])),
                "torque_saturated_steps": int(_sum(ep["torque_saturated"])),
                "pitch_travel_deg": math.degrees(float(np.abs(np.diff(pitch)).sum())),
                "torque_travel": float(np.abs(np.diff(torque)).sum()),
                "mean_thrust": _mean(ep["thrust"]),
                "mean_flap_moment": float(flap.mean()),
                "flap_del": float(damage_equivalent_load(flap, duration_s=duration)) if np.any(flap) else 0.0,
                "mean_abs_fx": _mean(ep["fx"].abs()),
                "mean_abs_fy": _mean(ep["fy"].abs()),
                "mean_abs_fz": _mean(ep["fz"].abs()),
            }
        )
    return pl.DataFrame(rows, schema_overrides={"train_seed": pl.Int64})
