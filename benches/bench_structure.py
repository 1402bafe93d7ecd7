"""The structural plant's cost per step against the rigid plant of the same aerodynamics, in the
same run: native baseline rollouts of class-B episodes at 10.5 m/s (600 s on the surface, 100 s
with BEM), on one core; and with ``--bts FILE`` (default: the shared references' turbulent
case, where present), BEM on that full field (every node sampled) against the rigid plant's BEM
on the same record.

    RAYON_NUM_THREADS=1 python benches/bench_structure.py [--episodes 4] [--bts FILE]
"""

from __future__ import annotations

import argparse
import pathlib
import time

from turbo.plant import EnvSpec, WindSeries, rollout

SHARED_BTS = (
    pathlib.Path(__file__).resolve().parents[2] / "shared/refs/openfast/deck/Wind/turb_10p5ms_seed1.bts"
)


def steps_per_s(spec: EnvSpec, episodes: int) -> float:
    rollout(spec, "baseline", seeds=[0])  # warm: surfaces, reference caches
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        rollout(spec, "baseline", seeds=list(range(episodes)))
        best = max(best, episodes * spec.episode_steps / (time.perf_counter() - t0))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--episodes", type=int, default=4)
    ap.add_argument("--bts", type=pathlib.Path, default=SHARED_BTS if SHARED_BTS.is_file() else None)
    args = ap.parse_args()
    print("| aero | rigid steps/s | structural steps/s | structural / rigid cost |")
    print("|---|---|---|---|")
    for aero, steps in [("surface", 24_000), ("bem", 4_000)]:
        rigid = steps_per_s(EnvSpec(aero=aero, episode_steps=steps), args.episodes)
        structural = steps_per_s(EnvSpec(aero=aero, episode_steps=steps, plant="structural"), args.episodes)
        print(f"| {aero} | {rigid:,.0f} | {structural:,.0f} | {rigid / structural:.2f} |")
    if args.bts is not None:
        field = WindSeries.from_turbsim(args.bts, disc_radius_m=63.0)
        kw = {"aero": "bem", "episode_steps": 4_000, "wind": field, "noise_sigma_m_s": 0.0}
        rigid = steps_per_s(EnvSpec(**kw), args.episodes)
        structural = steps_per_s(EnvSpec(**kw, plant="structural"), args.episodes)
        print(f"| bem, full field | {rigid:,.0f} | {structural:,.0f} | {rigid / structural:.2f} |")


if __name__ == "__main__":
    main()
