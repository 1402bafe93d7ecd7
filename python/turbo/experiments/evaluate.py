"""Evaluation episodes of the experiments: any controller on held-out winds, logged step by
step and summarised.

Every controller (no control, the native baseline and PI, the linear law, DDPG) runs through
the same `turbo.plant.BatchEnv` (`turbo.envs.evaluation.play`), observing
``[u_filtered, omega, pitch, torque]``; each episode's step log is a polars DataFrame, and one
summary definition serves them all: the native rollouts' (`turbo.plant.summarise`), with the
flapwise DEL added (`summarise`).

>>> from turbo.experiments.evaluate import evaluate_policy, zero_policy
>>> from turbo.plant import EnvSpec
>>> logs, summary = evaluate_policy({"case": "A", "episode_steps": 200}, zero_policy, [1000, 1001], label="none")
>>> summary.select("controller", "eval_seed").rows()
[('none', 1000), ('none', 1001)]
>>> logs.height
400
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import polars as pl

from turbo import summary as schema
from turbo.envs.evaluation import Policy, held_policy, play, zero_policy
from turbo.experiments.config import env_spec
from turbo.plant import EnvSpec
from turbo.plant import summarise as summarise_log

__all__ = [
    "OBS_CHANNELS",
    "Policy",
    "evaluate_policy",
    "held_policy",
    "make_spec",
    "summarise",
    "zero_policy",
]

#: What the evaluation envs observe: the seed's state, then the actuators (for native controllers).
OBS_CHANNELS = ["pitch", "torque"]


def make_spec(env: Mapping[str, Any], **overrides: Any) -> EnvSpec:
    """An `EnvSpec` from a config's ``[env]`` table, observing `OBS_CHANNELS` too (or the
    ``channels`` of ``overrides``)."""
    return env_spec(env, **{"channels": OBS_CHANNELS, **overrides})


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
        The step logs of all episodes (`turbo.envs.evaluation.play`'s) and one `summarise` row
        per episode.
    """
    spec = make_spec(env, **(overrides or {}))
    log, base = play(spec, policy, seeds, label=label, train_seed=train_seed)
    return log, _with_del(base, log, spec)


def summarise(log: pl.DataFrame, spec: EnvSpec) -> pl.DataFrame:
    """One row per episode of a step log (see `evaluate_policy`), with the columns
    `turbo.summary.EVALUATION_COLUMNS`: `turbo.plant.summarise`'s (the native rollouts'
    summary, computed by the same code) but for the energies only a rollout integrates, and
    ``flap_del_nm``, the blade-root flapwise damage-equivalent load (rainflow, Wöhler exponent
    10, 1 Hz equivalent; NaN with surface aerodynamics, which compute no flap moment), and the
    structural plant's tower-base and shaft DELs (`turbo.summary.STRUCTURAL_DELS`: m = 4, the
    same count; NaN on the rigid plant).

    The columns are described in docs/plant.md (`rollout`'s summaries).
    """
    return _with_del(summarise_log(spec, log, by=list(schema.EPISODE_KEYS)), log, spec)


def _with_del(base: pl.DataFrame, log: pl.DataFrame, spec: EnvSpec) -> pl.DataFrame:
    """``base`` (`turbo.plant.summarise` of ``log``) with ``flap_del_nm`` and the structural
    plant's DELs (`turbo.summary.STRUCTURAL_DELS`), in the evaluations' columns."""
    from turbo.analysis.rainflow import BLADE_WOHLER_M, CHANNEL_WOHLER_M, damage_equivalent_load

    bem, structural, dt = spec.aero == "bem", spec.plant == "structural", spec.dt_s
    episodes = [ep for _, ep in log.group_by(list(schema.EPISODE_KEYS), maintain_order=True)]

    def dels(channel: str, wohler_m: float, on: bool) -> pl.Series:
        values = [
            float(
                damage_equivalent_load(ep[channel].to_numpy(), wohler_m=wohler_m, duration_s=ep.height * dt)
            )
            if on
            else float("nan")
            for ep in episodes
        ]
        return pl.Series(values, dtype=pl.Float64)

    columns = {schema.FLAP_DEL: dels("flap_moment", BLADE_WOHLER_M, bem)}
    for column, channel in schema.STRUCTURAL_DELS.items():
        columns[column] = dels(channel, CHANNEL_WOHLER_M[channel], structural)
    return base.with_columns(**columns).select(schema.EVALUATION_COLUMNS)
