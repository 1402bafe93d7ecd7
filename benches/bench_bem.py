"""Python benchmark of turbo's BEM against CCBlade, measured in the same process run.

    pip install . wisdem      # CCBlade comes with WISDEM; turbo never depends on it
    python benches/bench_bem.py

Prints median times and the ratio CCBlade / turbo for: one operating point (17 nodes, one
sector), the 675-point Cp surface, and one operating point with 8 sectors (precone 2.5 deg,
tilt 5 deg, shear 0.2). Without WISDEM it prints turbo's times alone.
"""

from __future__ import annotations

import csv
import os
import pathlib
import statistics
import time
from collections.abc import Callable

import numpy as np
from turbo.bem import Rotor

DATA = pathlib.Path(__file__).resolve().parents[1] / "crates" / "bem" / "data" / "nrel5mw"
U, OMEGA = 10.5, 7.55 * 10.5 / 63.0
TSR = np.arange(2, 14.01, 0.5)
PITCH = np.arange(-2, 24.01, 1.0)
ASYM = dict(precone=2.5, tilt=5.0, shearExp=0.2, nSector=8)


def median_time(f: Callable[[], object], *, min_time: float = 1.0, min_runs: int = 5) -> float:
    """Median seconds per call; calls are batched so that each sample lasts >= 5 ms."""
    f()
    t0 = time.perf_counter()
    f()
    once = max(time.perf_counter() - t0, 1e-9)
    batch = max(1, int(0.005 / once))
    samples: list[float] = []
    start = time.perf_counter()
    while len(samples) < min_runs or time.perf_counter() - start < min_time:
        t0 = time.perf_counter()
        for _ in range(batch):
            f()
        samples.append((time.perf_counter() - t0) / batch)
    return statistics.median(samples)


def ccblade_rotor(**opts: float) -> object | None:
    try:
        from wisdem.ccblade.ccblade import CCAirfoil, CCBlade
    except ImportError:
        return None
    with open(DATA / "blade.csv") as f:
        rows = list(csv.DictReader(f))
    cache: dict[str, object] = {}

    def foil(name: str) -> object:
        a, cl, cd, cm = np.loadtxt(
            DATA / "airfoils" / f"{name}.csv", delimiter=",", comments="#", skiprows=3
        ).T
        return CCAirfoil(a, [0.75e6], cl[:, None], cd[:, None], cm[:, None])

    afs = [cache.setdefault(r["airfoil"], foil(r["airfoil"])) for r in rows]
    kw = dict(precone=0.0, tilt=0.0, yaw=0.0, shearExp=0.0, nSector=1) | opts
    return CCBlade(
        [float(r["r_m"]) for r in rows],
        [float(r["chord_m"]) for r in rows],
        [float(r["twist_deg"]) for r in rows],
        afs,
        1.5,
        63.0,
        B=3,
        hubHt=90.0,
        **kw,
    )


def main() -> None:
    rotor = Rotor.nrel5mw()
    rotor8 = Rotor.nrel5mw(precone_deg=2.5, tilt_deg=5.0, shear_exp=0.2, n_sectors=8)
    cases: list[tuple[str, Callable[[], object], Callable[[], object] | None]] = []
    cc, cc8 = ccblade_rotor(), ccblade_rotor(**ASYM)
    rpm = OMEGA * 30 / np.pi
    grid_t, grid_p = np.meshgrid(TSR, PITCH, indexing="ij")
    grid_rpm = (grid_t * U / 63.0 * 30 / np.pi).ravel()
    cases.append(
        (
            "evaluate, 1 point (17 nodes, 1 sector)",
            lambda: rotor.evaluate(U, OMEGA, 0.0),
            (lambda: cc.evaluate([U], [rpm], [0.0], coefficients=True)) if cc else None,
        )
    )  # type: ignore[attr-defined]
    cases.append(
        (
            "surface, 675 points",
            lambda: rotor.surface(TSR, PITCH, wind_speed_m_s=U),
            (lambda: cc.evaluate(np.full(grid_rpm.size, U), grid_rpm, grid_p.ravel(), coefficients=True))
            if cc
            else None,
        )
    )  # type: ignore[attr-defined]
    cases.append(
        (
            "evaluate, 1 point, 8 sectors (precone 2.5, tilt 5, shear 0.2)",
            lambda: rotor8.evaluate(U, OMEGA, 0.0),
            (lambda: cc8.evaluate([U], [rpm], [0.0], coefficients=True)) if cc8 else None,
        )
    )  # type: ignore[attr-defined]
    print(f"cores: {os.cpu_count()}; CCBlade: {'present' if cc else 'not installed'}")
    print(f"{'case':64s} {'turbo':>12s} {'CCBlade':>12s} {'ratio':>9s}")
    for name, ours, peer in cases:
        t_ours = median_time(ours)
        t_peer = median_time(peer, min_time=2.0, min_runs=3) if peer else float("nan")
        ratio = t_peer / t_ours
        print(f"{name:64s} {t_ours * 1e6:10.1f}us {t_peer * 1e6:10.0f}us {ratio:8.0f}x")


if __name__ == "__main__":
    main()
