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

from turbo.experiments.config import env_spec
from turbo.plant import BatchEnv, EnvSpec

__all__ = ["OBS_CHANNELS", "Policy", "evaluate_policy", "make_spec", "summarise", "zero_policy"]

#: What the evaluation envs observe: the seed's state, then the actuators (for native controllers).
OBS_CHANNELS = ["pitch", "torque"]

#: A policy for evaluation: ``(obs (n, 4), first) -> actions (n, 2)``; ``first`` marks episode starts.
Policy = Callable[[npt.NDArray[np.float64], bool], npt.NDArray[np.float64]]


def make_spec(env: Mapping[str, Any], **overrides: Any) -> EnvSpec:
    """An `EnvSpec` from a config's ``[env]`` table, observing `OBS_CHANNELS` too."""
    return env_spec(env, **overrides, channels=OBS_CHANNELS)


def zero_policy(obs: npt.NDArray[np.float64], first: bool) -> npt.NDArray[np.float64]:
    """No control: pitch and torque held where the episode starts them."""
    return np.zeros((obs.shape[0], 2))


def held_policy(act: Callable[[npt.NDArray[np.float64]], npt.ArrayLike], repeat: int) -> Policy:
    """A `Policy` that calls ``act`` every ``repeat`` plant steps and holds its action between:
    a policy trained with ``action_repeat = repeat``, played one plant step at a time."""
    step, held = 0, np.zeros((0, 2))

    def policy(obs: npt.NDArray[np.float64], first: bool) -> npt.NDArray[np.float64]:
        nonlocal step, held
        step = 0 if first else step
        if step % repeat == 0:
            held = np.asarray(act(obs), dtype=np.float64)
        step += 1
        return held

    return policy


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
    overrides: Mapping[str, Any] | None = None,
) -> tuple[pl.DataFrame, pl.DataFrame]:
    """Plays one episode per wind seed with ``policy``, one call per plant step; ``overrides``
    are `EnvSpec` keywords over ``env`` (e.g. a DDPG agent's action form).

    Returns:
        The step logs of all episodes (columns ``controller``, ``train_seed``, ``eval_seed``,
        ``step``, ``time``, ``reward``, ``action_pitch``, ``action_torque`` and the info
        channels) and one `summarise` row per episode.
    """
    spec = make_spec(env, **(overrides or {}))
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
    """One row per episode of a step log (see `evaluate_policy`), with the columns of
    `turbo.plant.rollout`'s summaries.

    Means are over the episode's steps. ``mean_power`` is electrical (generator efficiency
    included). ``mean_wind`` and ``wind_ti`` (std / mean) describe the episode's true wind;
    ``cp_max_bound`` is the episode mean of ``eta rho A Cp_max u^3 / 2`` on the true wind at the
    steps' ends; ``capture_fraction`` is mean power over it; ``delta_kinetic_energy`` is
    ``J (omega_end^2 - omega_0^2) / 2``; ``time_above_rated_s`` and ``time_above_1p1_rated_s``
    count the time above rated rotor speed and 1.1 x rated; ``tripped`` marks an episode ended
    by the over-speed trip; travels are sums of absolute changes; ``mean_abs_fx`` (the rotor's
    thrust), ``mean_abs_fy``, ``mean_abs_fz`` and ``mean_abs_my``, ``mean_abs_mz`` are rotor
    totals in the hub frame, ``mean_abs_blade_f*`` the reference blade's; ``flap_del`` is the
    blade-root flapwise damage-equivalent load (rainflow, Wöhler exponent 10, 1 Hz equivalent).
    What surface aerodynamics do not compute (flap moment, in-plane forces, moments, blade
    forces) is NaN.
    """
    from turbo.analysis.rainflow import damage_equivalent_load

    _, cp_max = spec.optimum
    area = math.pi * spec.radius**2
    rho, eta, inertia = spec.air_density, spec.generator_efficiency, spec.total_inertia
    rated, dt, bem = spec.rated_rotor_speed, spec.dt, spec.aero == "bem"
    nan = math.nan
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
        thrust = ep["thrust"].to_numpy()

        def loads(col: str, ep: pl.DataFrame = ep) -> float:
            return _mean(ep[col].abs()) if bem else nan

        rows.append(
            {
                "controller": controller,
                "train_seed": train_seed,
                "eval_seed": eval_seed,
                "steps": n,
                "tripped": bool(spec.trip and ep["overspeed"][-1] > 0.5),
                "total_reward": _sum(ep["reward"]),
                "mean_power": float(power.mean()),
                "mean_wind": float(u.mean()),
                "wind_ti": float(u.std() / u.mean()),
                "mean_tsr": _mean(ep["tsr"]),
                "mean_rotor_speed": float(omega.mean()),
                "min_rotor_speed": float(omega.min()),
                "max_rotor_speed": float(omega.max()),
                "time_above_rated_s": float(np.count_nonzero(omega > rated)) * dt,
                "time_above_1p1_rated_s": float(np.count_nonzero(omega > 1.1 * rated)) * dt,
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
                "mean_thrust": float(thrust.mean()),
                "mean_flap_moment": float(flap.mean()) if bem else nan,
                "flap_del": float(damage_equivalent_load(flap, duration_s=n * dt)) if bem else nan,
                "mean_abs_fx": _mean(ep["fx"].abs()),
                "mean_abs_fy": loads("fy"),
                "mean_abs_fz": loads("fz"),
                "mean_abs_my": loads("my"),
                "mean_abs_mz": loads("mz"),
                "mean_abs_blade_fx": loads("blade_fx"),
                "mean_abs_blade_fy": loads("blade_fy"),
                "mean_abs_blade_fz": loads("blade_fz"),
                # The first step's rate is 0, as in the environment's reward.
                "mean_abs_fx_rate": float(np.abs(np.diff(thrust)).sum() / dt / n),
            }
        )
    return pl.DataFrame(rows, schema_overrides={"train_seed": pl.Int64})
