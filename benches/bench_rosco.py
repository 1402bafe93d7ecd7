"""turbo with ROSCO in the loop against ROSCO's own simulator, in the same run.

    pip install '.[rosco]'
    python benches/bench_rosco.py

Both run ROSCO's compiled controller (the rosco wheel's libdiscon) on the NREL 5-MW deck's
DISCON.IN, on one 100-s class-B Kaimal record at 13 m/s, dt = 0.025 s, set up as
scripts/rosco_references.py sets up its comparison (turbo's surface and drivetrain in ROSCO's
sim). The peer is `rosco.toolbox.sim.Sim.sim_ws_series`, twice: on turbo's surface on the 2..14.5
tip-speed ratios of ROSCO's tables (the comparison's, 251 x 61) and on the 26 x 36 Cp table ROSCO ships with the deck (its usual set-up; the sim
fits a spline to the table at every step, so a finer table costs it more). turbo's side is
`Rosco` on `BatchEnv`: one sub-env, and 16 sub-envs (one libdiscon each). Prints steps per
second (control steps, summed over sub-envs) and the ratios.
"""

from __future__ import annotations

import pathlib
import sys
import tempfile
import time
from collections.abc import Callable

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "scripts"))
import rosco_references as refs  # noqa: E402
from turbo.controllers import Rosco  # noqa: E402
from turbo.plant import BatchEnv, EnvSpec  # noqa: E402

DECK = "NREL-5MW"
CASE = {"kind": "kaimal", "mean_m_s": 13.0, "turbulence_class": "B", "duration_s": 100.0, "seed": 3}


def best_time(f: Callable[[], None], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t0)
    return best


def turbo_run(spec: EnvSpec, rosco: Rosco) -> Callable[[], None]:
    """One episode of `rosco.num_envs` sub-envs with ROSCO in the loop (libraries loaded per
    episode)."""
    n = rosco.num_envs
    env = BatchEnv(spec, num_envs=n, seed=0)
    obs, rew = np.zeros((n, spec.obs_dim)), np.zeros(n)
    term, trunc = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    info = np.zeros((n, len(env.info_channels)))

    def run() -> None:
        o = env.reset(seed=0)
        rosco.reset(o)
        obs[:] = o
        for _ in range(spec.episode_steps):
            env.step_into(rosco.act(obs), obs, rew, term, trunc, info)

    return run


def discon_rate(spec: EnvSpec, rosco: Rosco, steps: int) -> float:
    """Calls per second of one sub-env's libdiscon alone, on a fixed rated-wind input: the
    controller's own share of a step."""
    obs = BatchEnv(spec, num_envs=1, seed=0).reset(seed=0)
    rosco.reset(obs)
    rosco.act(obs)  # ROSCO's first call
    lib = rosco._libraries[0]
    values = np.array([1, 0, 0.1, 0.1, 0.1, 5.3e6, 5.0e6, 122.9, 1.267, 43093, 13.0], dtype=np.float32)

    def run() -> None:
        for k in range(steps):
            values[1] = (k + 1) * spec.dt_s
            lib.call(values)

    return steps / best_time(run, 2)


def main() -> None:
    series = refs.wind(CASE)
    spec = refs.spec(DECK, series)
    steps = spec.episode_steps
    u = series.speed
    rows: list[tuple[str, float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        discon = refs.comparison_deck(folder, DECK, spec)
        initial = refs.turbo_loop(spec, discon)["initial"]
        rosco_own = folder / "own"
        rosco_own.mkdir()
        own_discon = rosco_own / "DISCON.IN"
        own_discon.write_bytes(discon.read_bytes())
        # ROSCO's own table under the name both the sim's plant and the DISCON.IN read.
        (rosco_own / "Cp_Ct_Cq.turbo.txt").write_bytes(
            (refs.ROOT / "tests" / "data" / "rosco_Cp_Ct_Cq.NREL5MW.txt").read_bytes()
        )

        def peer(d: pathlib.Path) -> Callable[[], None]:
            return lambda: refs.rosco_sim(DECK, spec, d, u, initial)

        sim_turbo_surface = steps / best_time(peer(discon), 1)
        sim_own_table = steps / best_time(peer(own_discon), 2)
        rows.append(("ROSCO sim, turbo's 251 x 61 surface", sim_turbo_surface))
        rows.append(("ROSCO sim, ROSCO's 26 x 36 table", sim_own_table))
        for n in (1, 16):
            with Rosco(spec, num_envs=n, discon=discon) as rosco:
                rate = n * steps / best_time(turbo_run(spec, rosco), 3)
            rows.append((f"turbo BatchEnv + Rosco, {n} sub-env{'s' if n > 1 else ''}", rate))
        with Rosco(spec, discon=discon) as rosco:
            rows.append(
                ("libdiscon's DISCON call alone (through Rosco's swap)", discon_rate(spec, rosco, steps))
            )
    print(f"{'case':48s} {'steps/s':>10s} {'x sim (turbo surface)':>22s} {'x sim (ROSCO table)':>20s}")
    for name, r in rows:
        print(f"{name:48s} {r:10.0f} {r / sim_turbo_surface:22.1f} {r / sim_own_table:20.1f}")


if __name__ == "__main__":
    main()
