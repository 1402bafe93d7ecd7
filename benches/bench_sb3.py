"""stable-baselines3 through turbo's native batch against SB3's own vectorisation, in the same run.

    pip install '.[test]' && python benches/bench_sb3.py --num-envs 8

Ours: `turbo.envs.sb3.make_sb3_vec_env(N)`, a `TurbineSB3VecEnv` (N turbines stepped together
in Rust, SB3's same-step autoreset) in a `VecMonitor`. The peer: SB3's
`make_vec_env("turbo/NREL5MW-v0", n_envs=N)`, a `DummyVecEnv` over N `gym.make` single envs,
each in a `Monitor` (its render_mode warning is silenced). Same N, same seeds (sub-env i gets
i), same `EnvSpec` (the default case A: 4000-step episodes, 600-s wind records, the trip).
Before timing, the script checks that both return the same observations, rewards and dones,
bit for bit, for the same random actions.

Prints env steps per second (`VecEnv.step` calls times N) and the ratio for:
  - `VecEnv.step` with random actions (drawn beforehand, the same for both);
  - `PPO.collect_rollouts`: SB3's rollout collection (policy forward, buffer), no update;
  - `PPO.learn` with SB3's default update (10 epochs of minibatches of 64), which costs both
    the same and so narrows the ratio.
The policy is a small MLP (16, 16) on one torch thread (a second thread only spins on 2 cores).
The best of `--repeats` windows counts and the contenders' windows take turns (as in
bench_envs.py). A sub-env whose episode ends alone (a trip) is reset in the batch
(`BatchEnv.reset_lanes`), so all N stay in one native call per step.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np


def race(cases: list[Callable[[], object]], repeats: int) -> list[float]:
    """Best wall seconds of each case over `repeats` runs, the cases' runs interleaved."""
    best = [float("inf")] * len(cases)
    for _ in range(repeats):
        for i, f in enumerate(cases):
            t0 = time.perf_counter()
            f()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def make_pair(n: int, env_kwargs: dict[str, Any]) -> tuple[Any, Any]:
    """(ours, peer), both seeded 0 for their first reset."""
    from stable_baselines3.common.env_util import make_vec_env
    from turbo.envs.sb3 import make_sb3_vec_env

    ours = make_sb3_vec_env(n, seed=0, **env_kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium: render_mode='rgb_array' is not supported
        peer = make_vec_env("turbo/NREL5MW-v0", n_envs=n, seed=0, env_kwargs=env_kwargs)
    return ours, peer


def check_same(n: int, env_kwargs: dict[str, Any], calls: int) -> str:
    """Steps ours and the peer side by side; raises on any difference."""
    ours, peer = make_pair(n, env_kwargs)
    if not np.array_equal(ours.reset(), peer.reset()):
        raise AssertionError("first observations differ")
    rng = np.random.default_rng(1)
    dones = alone = 0
    for k in range(calls):
        a = rng.uniform(-1.0, 1.0, (n, 2)).astype(np.float32)
        a[:, 1] = np.clip(a[:, 1] - 0.5, -1.0, 1.0)  # torque leans down: some trips
        o1, r1, d1, _ = ours.step(a)
        o2, r2, d2, _ = peer.step(a)
        if not (np.array_equal(o1, o2) and np.array_equal(r1, r2) and np.array_equal(d1, d2)):
            raise AssertionError(f"step {k}: observations, rewards or dones differ")
        dones += int(d1.sum())
        alone += int(d1.sum()) if not d1.all() else 0
    return (
        f"{calls} steps x {n} envs, {dones} episode ends ({alone} out of step): observations, "
        "rewards and dones equal bit for bit"
    )


def ppo(venv: Any, n_steps: int, n_epochs: int, batch_size: int) -> Any:
    from stable_baselines3 import PPO

    return PPO(
        "MlpPolicy",
        venv,
        n_steps=n_steps,
        n_epochs=n_epochs,
        batch_size=batch_size,
        policy_kwargs={"net_arch": [16, 16]},
        seed=0,
        device="cpu",
        verbose=0,
    )


def step_case(venv: Any, n: int, calls: int) -> Callable[[], object]:
    actions = np.random.default_rng(2).uniform(-1.0, 1.0, (calls, n, 2)).astype(np.float32)
    venv.reset()

    def loop() -> None:
        for a in actions:
            venv.step(a)

    return loop


def collect_case(venv: Any, n_steps: int) -> Callable[[], object]:
    model = ppo(venv, n_steps, 1, 64)
    _, callback = model._setup_learn(total_timesteps=10**12, callback=None)  # resets the env
    callback.on_training_start(locals(), globals())

    def loop() -> None:
        model.collect_rollouts(model.env, callback, model.rollout_buffer, n_rollout_steps=n_steps)

    return loop


def learn_case(venv: Any, n: int, n_steps: int) -> Callable[[], object]:
    model = ppo(venv, n_steps, 10, 64)
    model.learn(total_timesteps=n_steps * n)  # the first reset, outside the timing

    def loop() -> None:
        model.learn(total_timesteps=n_steps * n, reset_num_timesteps=False)

    return loop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--num-envs", type=int, default=8, help="sub-envs N of both VecEnvs")
    parser.add_argument("--steps", type=int, default=2000, help="VecEnv.step calls per timed window")
    parser.add_argument("--rollout-steps", type=int, default=256, help="PPO n_steps (per sub-env)")
    parser.add_argument(
        "--episode-steps", type=int, default=None, help="EnvSpec episode_steps (default 4000)"
    )
    parser.add_argument("--repeats", type=int, default=3, help="timed windows per case; the best counts")
    args = parser.parse_args()

    import torch
    import turbo  # noqa: F401  (registers turbo/NREL5MW-v0)

    torch.set_num_threads(1)
    n, calls, rollout = args.num_envs, args.steps, args.rollout_steps
    env_kwargs: dict[str, Any] = {"case": "A"}
    if args.episode_steps is not None:
        env_kwargs["episode_steps"] = args.episode_steps
    t_start = time.perf_counter()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print("same results (TurbineSB3VecEnv vs make_vec_env):")
    print(f"  ok  {check_same(n, env_kwargs, 300)}")

    rows: list[tuple[str, int, float, float]] = []
    for name, build, env_steps in [
        ("VecEnv.step, random actions", lambda v: step_case(v, n, calls), calls * n),
        (f"PPO.collect_rollouts, n_steps={rollout}", lambda v: collect_case(v, rollout), rollout * n),
        (f"PPO.learn, n_steps={rollout}, 10 epochs of 64", lambda v: learn_case(v, n, rollout), rollout * n),
    ]:
        ours, peer = make_pair(n, env_kwargs)
        t_ours, t_peer = race([build(ours), build(peer)], args.repeats)
        rows.append((name, env_steps, env_steps / t_ours, env_steps / t_peer))

    print(
        f"\nN = {n} sub-envs; EnvSpec {env_kwargs}; {os.cpu_count()} cores, load average at start "
        f"{load:.2f}; best of {args.repeats}, contenders interleaved; one torch thread"
    )
    print(f"{'case':44s} {'env steps':>9s} {'turbo steps/s':>14s} {'make_vec_env':>13s} {'ratio':>7s}")
    for name, env_steps, r_ours, r_peer in rows:
        print(f"{name:44s} {env_steps:9d} {r_ours:14,.0f} {r_peer:13,.0f} {r_ours / r_peer:6.2f}x")
    print(f"\nwall time {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
