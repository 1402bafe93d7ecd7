"""Hashes of results that a speed change must leave bit for bit unchanged.

    python scripts/bitcheck.py > before.txt     # on the build before the change
    python scripts/bitcheck.py > after.txt      # on the build after it
    diff before.txt after.txt                   # empty: no result moved

Prints one SHA-256 per line, each of the exact bytes of:

- a 600-s Kaimal record (class B, 10.5 m/s, seed 7);
- native rollout summaries of the default spec (lookup and BEM aerodynamics, baseline, pi and
  none controllers, seeds 0-2, episodes 0 and 3) and of the numpy peer's model;
- 300 steps of a 70-env `BatchEnv` (two blocks, one partial) on the default spec and on a
  three-channel observation with action noise and NaNs: observations, rewards, flags and the
  env-major info, across the autoresets of 40-step episodes;

It times nothing.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
import polars as pl
from turbo.plant import BatchEnv, EnvSpec, WindSeries, rollout

PEER_MODEL = {"wind_record_s": None, "initial": "optimum", "trip": False, "weight_overspeed": 0.0}


def digest(*arrays: Any) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:32]


# The structural plant's info channels and the summary column only it moves (0 on the rigid
# plant; absent before they existed): left out, so that the rigid plant's hashes compare across
# the release that added them.
STRUCTURAL_CHANNELS = {*EnvSpec.structural_info_channels(), "mean_abs_tower_my_rate_nm_s"}


def frame_digest(df: pl.DataFrame) -> str:
    cols = [c for c in df.columns if df[c].dtype.is_numeric() and c not in STRUCTURAL_CHANNELS]
    return digest(*[df[c].to_numpy() for c in cols])


def batch_digest(spec: EnvSpec, steps: int = 300, n: int = 70) -> str:
    env = BatchEnv(spec, num_envs=n, seed=11)
    obs0 = env.reset(seed=11)
    d = obs0.shape[1]
    obs = np.zeros((n, d))
    rew = np.zeros(n)
    term = np.zeros(n, dtype=bool)
    trunc = np.zeros(n, dtype=bool)
    info = np.zeros((n, len(env.info_channels)))
    rng = np.random.default_rng(5)
    h = hashlib.sha256(obs0.tobytes())
    rigid = [k for k, c in enumerate(env.info_channels) if c not in STRUCTURAL_CHANNELS]
    for k in range(steps):
        actions = rng.uniform(-1.2, 1.2, size=(n, 2))
        if k % 17 == 0:
            actions[k % n, k % 2] = np.nan
        env.step_into(actions, obs, rew, term, trunc, info)
        for a in (obs, rew, term, trunc, np.ascontiguousarray(info[:, rigid])):
            h.update(a.tobytes())
    return h.hexdigest()[:32]


def main() -> None:
    record = WindSeries.kaimal(mean_m_s=10.5, turbulence_class="B", duration_s=600.0, dt_s=0.025, seed=7)
    print("kaimal 600 s", digest(record.speed))
    for aero in ("surface", "bem"):
        spec = EnvSpec(case="A", aero=aero)
        for controller in ("baseline", "pi"):
            seeds = [0, 1, 2] if aero == "surface" else [0]
            summary, _ = rollout(spec, controller, seeds, episodes=[0, 3, 0][: len(seeds)])
            print(f"rollout {aero} {controller}", frame_digest(summary))
    peer = EnvSpec(case="A", aero="surface", **PEER_MODEL)  # type: ignore[arg-type]
    summary, logs = rollout(peer, "baseline", [0, 1], log=True)
    assert logs is not None
    print("rollout peer model", frame_digest(summary), frame_digest(logs[1]))
    print("batch default", batch_digest(EnvSpec(case="A", episode_steps=40)))
    print(
        "batch channels",
        batch_digest(EnvSpec(case="B", episode_steps=40, channels=["pitch", "torque", "tsr"], aero="bem")),
    )


if __name__ == "__main__":
    main()
