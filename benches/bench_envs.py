"""Throughput of turbo's environments against a numpy peer of the same model, measured in the same run.

    pip install . && python benches/bench_envs.py

The peer (`numpy_env.NumpyBatchEnv`, beside this file) is the same 1-DOF NREL 5-MW case-A model
written as well-vectorised numpy: Kaimal wind by FFT at every (auto)reset, noisy measurement
through the 5th-order Butterworth as second-order sections, rate-limited actuators, bilinear Cq/Ct
lookup in turbo's own surface, explicit Euler, reward r1, NEXT_STEP autoreset, float32
observations and an info dict of fresh arrays. Before timing, the script checks that the peer is
the same model: with the same wind (steady, step and ramp, noise 0) and the same actions (zero,
then random with NaNs, across autoresets) its rotor speed, power, tip-speed ratio, thrust, pitch
and torque equal turbo's to 1e-12 relative, its filtered wind and reward to 1e-9, and its Kaimal
records carry the same variance as turbo's.

Prints steps per second (env steps: step calls times envs) and the ratio against the peer at the
same env count for: the peer at 1, 1024 and 8192 envs; turbo's `gymnasium.make` single env (step
and its info dict, reset at episode end); turbo's `gymnasium.make_vec` at 1024 and 8192 envs
(autoreset and info included), and in its fastest form (`copy=False, info_channels=[]`: the
env's own arrays, no info); turbo's raw `BatchEnv.step_into` (preallocated float64 outputs,
env-major info) at 1024 and 8192 envs. Every timed window is whole episodes, so each includes its resets (the new wind
records); the best of 3 windows counts (bench_plant.py's `rate`), and the contenders at one env
count take turns, so that a load that comes and goes (a compile beside the bench) hits them alike.
A "cores" column gives the CPU seconds per wall second of each best run: the peer is one thread,
turbo's batch runs on rayon's pool. Then the goals: >= 30 M steps/s for make_vec at 1024 envs,
>= 5x the peer for make_vec at 1024 and 8192 envs, >= 200 k steps/s for the single env.
"""

from __future__ import annotations

import gc
import os
import pathlib
import sys
import time
from collections.abc import Callable

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from numpy_env import NumpyBatchEnv, turbo_tables  # noqa: E402
from turbo.plant import BatchEnv, EnvSpec, TurbineParams, WindSeries  # noqa: E402

#: turbo's env set to the peer's model: 100-s periodic wind records, episodes from lambda*, no
#: speed constraint (the defaults cut winds from 600-s records, start from trim and trip).
PEER_MODEL = {"wind_record_s": None, "initial": "optimum", "trip": False, "weight_overspeed": 0.0}

DT = 0.025
EPISODE = 4000
CORES = os.cpu_count() or 1
GOAL_VEC_1024 = 30e6
GOAL_SINGLE = 200e3
GOAL_RATIO = 5.0  # make_vec against the numpy peer at 1024 and 8192 envs


def race(cases: list[tuple[Callable[[], object], int]], repeats: int = 3) -> list[tuple[float, float]]:
    """Best steps per second over `repeats` runs of each `f` (which takes `steps` steps), as
    bench_plant.py's `rate`, for several cases with their runs interleaved (case 1, case 2, ...,
    case 1, ...) so that a load that comes and goes hits them alike. Returns (best steps/s, CPU
    seconds per wall second of that run) per case: the second says how many cores it kept busy."""
    best = [(float("inf"), 0.0)] * len(cases)
    for _ in range(repeats):
        for i, (f, _steps) in enumerate(cases):
            t0, c0 = time.perf_counter(), time.process_time()
            f()
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if wall < best[i][0]:
                best[i] = (wall, cpu / wall)
    return [(steps / wall, load) for (wall, load), (_, steps) in zip(best, cases)]


# ----------------------------------------------------------------------------- same model


def check_same_model() -> list[str]:
    """Steps turbo's BatchEnv and the peer side by side on shared winds; raises on disagreement."""
    report = []
    p = TurbineParams.nrel5mw()
    ref = NumpyBatchEnv(1, 0, wind=np.full(EPISODE + 1, 10.5), noise_sigma=0.0)
    assert abs(DT / ref._dt_over_j - p.total_inertia_kg_m2) <= 1e-9 * p.total_inertia_kg_m2
    assert (ref._ngb, ref._eta, ref._rated) == (p.gearbox_ratio, p.generator_efficiency, p.rated_power_w)
    assert (ref.tables.tsr_opt, ref.tables.cp_max) == EnvSpec(case="A").optimum
    del ref
    exact = ("rotor_speed", "power", "tsr", "thrust", "pitch", "torque", "aero_torque", "wind")
    channels = EnvSpec.info_channels()
    n = 3
    rng = np.random.default_rng(7)
    for label, series, steps, episode, mode in [
        ("steady 10.5 m/s", WindSeries.steady(10.5), 400, EPISODE, "zero"),
        ("step 9 -> 12 m/s at 2 s", WindSeries.step(9.0, 12.0, 2.0), 400, EPISODE, "zero"),
        # A lull to 1.5 m/s: tip-speed ratios past the surface's top (30), where the loads scale
        # as the rotor speed squared.
        ("lull 10 -> 1.5 m/s at 1 s", WindSeries.step(10.0, 1.5, 1.0), 400, EPISODE, "zero"),
        (
            "ramp 8 -> 13 m/s over 1..6 s, 300-step episodes",
            WindSeries.ramp(8.0, 13.0, 1.0, 6.0),
            700,
            300,
            "random",
        ),
    ]:
        wind = np.array([series.at(k * DT) for k in range(episode + 1)])
        spec = EnvSpec(case="A", wind=series, noise_sigma_m_s=0.0, episode_steps=episode, **PEER_MODEL)
        turbo_env = BatchEnv(spec, n, seed=0)
        turbo_env.reset(seed=0)
        peer = NumpyBatchEnv(n, 0, wind=wind, noise_sigma=0.0, episode_steps=episode)
        worst = dict.fromkeys((*exact, "wind_filtered", "reward"), 0.0)
        resets = 0
        for k in range(steps):
            if mode == "zero":
                a = np.zeros((n, 2))
            else:
                a = rng.uniform(-1.5, 1.5, (n, 2))
                if k % 97 == 5:
                    a[k % n, k % 2] = np.nan
            t_obs, t_rew, _, t_trunc, t_info = turbo_env.step(a)
            p_obs, p_rew, _, p_trunc, p_info = peer.step(a)
            if not np.array_equal(t_trunc, p_trunc):
                raise AssertionError(f"{label}: truncation differs at step {k}")
            resets += int(t_trunc[0])
            for name in worst:
                x = t_rew if name == "reward" else t_info[:, channels.index(name)]
                y = p_rew if name == "reward" else p_info[name]
                scale = np.maximum(np.abs(x), 1.0 if name == "reward" else 1e-300)
                worst[name] = max(worst[name], float(np.max(np.abs(x - y) / scale)))
            if not np.allclose(t_obs.astype(np.float32), p_obs, rtol=1e-6, atol=0.0):
                raise AssertionError(f"{label}: observations differ at step {k}")
        for name, d in worst.items():
            tol = 1e-12 if name in exact else 1e-9
            if not d <= tol:
                raise AssertionError(f"{label}: {name} differs by {d:.2e} (tolerance {tol:g})")
        others = max(worst[c] for c in exact if c != "rotor_speed")
        report.append(
            f"{label}, {steps} steps x {n} envs ({mode} actions, {resets} autoresets): "
            "max relative difference "
            f"rotor speed {worst['rotor_speed']:.1e}, power/tsr/thrust/pitch/torque {others:.1e}, "
            f"filtered wind {worst['wind_filtered']:.1e}, "
            f"reward {worst['reward']:.1e} (absolute, over max(|r|, 1))"
        )
    # Kaimal: random-phase synthesis with fixed amplitudes gives every record the same variance.
    peer = NumpyBatchEnv(8, 0, episode_steps=EPISODE)
    pv = peer._wind[:-1].var(axis=0)
    records = [
        WindSeries.kaimal(
            mean_m_s=10.5, turbulence_class="B", duration_s=EPISODE * DT, dt_s=DT, seed=s
        ).speed[:-1]
        for s in range(4)
    ]
    tv = np.array([u.var() for u in records])
    d = float(np.max(np.abs(pv - tv.mean()) / tv.mean()))
    means_ok = np.allclose(peer._wind[:-1].mean(axis=0), 10.5, atol=1e-12)
    if not (d < 1e-9 and np.ptp(tv) < 1e-9 * tv.mean() and means_ok):
        raise AssertionError(f"Kaimal record variance differs: peer {pv} vs turbo {tv}")
    report.append(
        f"Kaimal records: variance {tv.mean():.6f} (m/s)^2 in both, relative difference {d:.1e}; "
        "mean 10.5 m/s"
    )
    return report


# ----------------------------------------------------------------------------- timings


def peer_case(n: int) -> tuple[Callable[[], object], int]:
    env = NumpyBatchEnv(n, 0)
    env.reset(seed=0)
    zeros = np.zeros((n, 2), dtype=np.float32)
    calls = EPISODE + 1  # the episode's steps and its autoreset step

    def loop() -> None:
        for _ in range(calls):
            env.step(zeros)

    return loop, calls * n


def single_case(episodes: int) -> tuple[Callable[[], object], int]:
    import gymnasium as gym

    env = gym.make("turbo/NREL5MW-v0", case="A", **PEER_MODEL)
    env.reset(seed=0)
    zero = np.zeros(2, dtype=np.float32)

    def loop() -> None:
        for _ in range(episodes * EPISODE):
            _, _, term, trunc, _ = env.step(zero)
            if term or trunc:
                env.reset()

    return loop, episodes * EPISODE


def vec_case(n: int, **options: object) -> tuple[Callable[[], object], int]:
    import gymnasium as gym

    env = gym.make_vec("turbo/NREL5MW-v0", num_envs=n, case="A", **options, **PEER_MODEL)
    env.reset(seed=0)
    zeros = np.zeros((n, 2), dtype=np.float32)
    calls = EPISODE + 1

    def loop() -> None:
        for _ in range(calls):
            env.step(zeros)

    return loop, calls * n


def raw_case(n: int) -> tuple[Callable[[], object], int]:
    env = BatchEnv(EnvSpec(case="A", **PEER_MODEL), num_envs=n, seed=0)
    env.reset(seed=0)
    obs, rew = np.zeros((n, 2)), np.zeros(n)
    term, trunc = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    info = np.zeros((n, len(env.info_channels)))
    actions = np.zeros((n, 2))
    calls = EPISODE + 1

    def loop() -> None:
        for _ in range(calls):
            env.step_into(actions, obs, rew, term, trunc, info)

    return loop, calls * n


def main() -> None:
    import turbo  # noqa: F401  (registers turbo/NREL5MW-v0)

    t_start = time.perf_counter()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    turbo_tables()  # the shared surface, computed once (turbo's BEM), outside the timings
    print("same model (turbo BatchEnv vs numpy peer):")
    for line in check_same_model():
        print(f"  ok  {line}")

    # One group per env count; within a group the contenders' runs are interleaved.
    def group(n: int) -> list[tuple[str, tuple[Callable[[], object], int]]]:
        if n == 1:
            return [
                ("numpy peer, 1 env", peer_case(1)),
                ("gymnasium.make, one env (step + info dict)", single_case(3)),
            ]
        return [
            (f"numpy peer, {n} envs", peer_case(n)),
            (f"gymnasium.make_vec, {n} envs (autoreset, info)", vec_case(n)),
            (f"make_vec copy=False, info_channels=[], {n}", vec_case(n, copy=False, info_channels=[])),
            (f"turbo BatchEnv.step_into, {n} envs", raw_case(n)),
        ]

    rows: list[tuple[str, int, float, float, float]] = []
    for n in (1, 1024, 8192):
        cases = group(n)
        results = race([c for _, c in cases])
        peer = results[0][0]
        rows += [(name, n, r, cpu, r / peer) for (name, _), (r, cpu) in zip(cases, results)]
        del cases, results
        gc.collect()
    got = {name: r for name, _, r, _, _ in rows}
    single = got["gymnasium.make, one env (step + info dict)"]
    vec1024 = got["gymnasium.make_vec, 1024 envs (autoreset, info)"]
    fast1024 = got["make_vec copy=False, info_channels=[], 1024"]
    peer = {n: r for name, n, r, _, _ in rows if name.startswith("numpy peer")}

    print(
        f"\ncores: {CORES}; load average at start: {load:.2f}; episodes of {EPISODE} steps of {DT} s, "
        "whole episodes timed (resets included), best of 3, contenders interleaved"
    )
    print(f"{'case':50s} {'envs':>5s} {'steps/s':>14s} {'us/call':>9s} {'cores':>6s} {'x peer':>7s}")
    for name, n, r, cpu, ratio in rows:
        print(f"{name:50s} {n:5d} {r:14,.0f} {n / r * 1e6:9.1f} {cpu:6.2f} {ratio:6.2f}x")
    print("(cores: CPU seconds per wall second of the best run)")
    print("\ngoals:")
    for what, value, goal in [
        ("gymnasium.make_vec at 1024 envs", vec1024, GOAL_VEC_1024),
        ("make_vec copy=False, no info, 1024", fast1024, GOAL_VEC_1024),
        ("gymnasium.make single env", single, GOAL_SINGLE),
    ]:
        verdict = "met" if value >= goal else "NOT met"
        share = f"{value / goal:.2f} of goal"
        print(f"  {what:34s} {value:14,.0f} steps/s  goal >= {goal:,.0f}: {verdict} ({share})")
    for name, n, _, _, ratio in rows:
        if n > 1 and name.startswith(("gymnasium.make_vec", "make_vec")):
            verdict = "met" if ratio >= GOAL_RATIO else "NOT met"
            print(
                f"  {name:50s} {ratio:5.2f}x the peer ({peer[n]:,.0f} steps/s)  goal >= {GOAL_RATIO:g}x: {verdict}"
            )
    print(f"\nwall time {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
