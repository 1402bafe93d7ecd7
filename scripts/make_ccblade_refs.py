"""Produce CCBlade reference numbers for turbo's tests (run once; commit the CSV files).

Needs WISDEM (CCBlade) in the running environment, which turbo itself never depends on:

    python -m venv /tmp/refenv && /tmp/refenv/bin/pip install wisdem
    /tmp/refenv/bin/python scripts/make_ccblade_refs.py

It uses turbo's own copies of the NREL 5-MW blade and polars (crates/bem/data/nrel5mw), so
both solvers see the same inputs. Writes tests/data/ccblade_nrel5mw_cases.csv (rotor totals)
and tests/data/ccblade_nrel5mw_nodes.csv (per-node loads at several azimuths).
"""

from __future__ import annotations

import csv
import itertools
import pathlib

import numpy as np
import wisdem
from wisdem.ccblade.ccblade import CCAirfoil, CCBlade

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT / "crates" / "bem" / "data" / "nrel5mw"
OUT = ROOT / "tests" / "data"

# name -> CCBlade keyword options (turbo names in the tests map onto these)
CASES: dict[str, dict[str, float | bool | int]] = {
    "coned_tilted_sheared": dict(precone=2.5, tilt=5.0, yaw=0.0, shearExp=0.2, nSector=8),
    "yawed": dict(precone=2.5, tilt=5.0, yaw=15.0, shearExp=0.14, nSector=4),
    "no_losses": dict(precone=0.0, tilt=0.0, yaw=0.0, shearExp=0.0, nSector=1, tiploss=False, hubloss=False),
    "no_swirl_no_drag": dict(
        precone=0.0, tilt=0.0, yaw=0.0, shearExp=0.0, nSector=1, wakerotation=False, usecd=False
    ),
}
WIND = [6.0, 10.5, 14.0]
TSR = [4.0, 7.5, 11.0]
PITCH = [0.0, 4.0, 12.0]
NODE_CASES = ["coned_tilted_sheared", "yawed"]
NODE_OPS = [(10.5, 7.5, 0.0), (14.0, 4.0, 12.0)]
AZIMUTHS = [0.0, 90.0, 180.0, 270.0]


def airfoil(name: str) -> CCAirfoil:
    rows = np.loadtxt(DATA / "airfoils" / f"{name}.csv", delimiter=",", comments="#", skiprows=3)
    alpha, cl, cd, cm = rows.T
    re = [0.75e6]
    return CCAirfoil(alpha, re, cl[:, None], cd[:, None], cm[:, None])


def blade() -> tuple[np.ndarray, np.ndarray, np.ndarray, list[CCAirfoil]]:
    with open(DATA / "blade.csv") as f:
        rows = list(csv.DictReader(f))
    cache: dict[str, CCAirfoil] = {}
    afs = [cache.setdefault(r["airfoil"], airfoil(r["airfoil"])) for r in rows]
    r = np.array([float(x["r_m"]) for x in rows])
    chord = np.array([float(x["chord_m"]) for x in rows])
    twist = np.array([float(x["twist_deg"]) for x in rows])
    return r, chord, twist, afs


def main() -> None:
    r, chord, twist, afs = blade()
    totals, nodes = [], []
    for name, opts in CASES.items():
        rotor = CCBlade(r, chord, twist, afs, 1.5, 63.0, B=3, rho=1.225, mu=1.81206e-5, hubHt=90.0, **opts)
        for u, tsr, pitch in itertools.product(WIND, TSR, PITCH):
            omega = tsr * u / rotor.rotorR
            rpm = omega * 30.0 / np.pi
            out, _ = rotor.evaluate([u], [rpm], [pitch], coefficients=True)
            totals.append(
                dict(
                    case=name,
                    wind_speed_m_s=u,
                    tsr=tsr,
                    rotor_speed_rad_s=omega,
                    pitch_deg=pitch,
                    power=out["P"][0],
                    thrust=out["T"][0],
                    torque=out["Q"][0],
                    flap_moment=out["Mb"][0],
                    cp=out["CP"][0],
                    ct=out["CT"][0],
                    cq=out["CQ"][0],
                )
            )
        if name in NODE_CASES:
            for (u, tsr, pitch), az in itertools.product(NODE_OPS, AZIMUTHS):
                omega = tsr * u / rotor.rotorR
                loads, _ = rotor.distributedAeroLoads(u, omega * 30.0 / np.pi, pitch, az)
                for i in range(len(r)):
                    nodes.append(
                        dict(
                            case=name,
                            wind_speed_m_s=u,
                            rotor_speed_rad_s=omega,
                            pitch_deg=pitch,
                            azimuth_deg=az,
                            node=i,
                            r=r[i],
                            np=loads["Np"][i],
                            tp=loads["Tp"][i],
                            a=loads["a"][i],
                            ap=loads["ap"][i],
                            alpha_deg=loads["alpha"][i],
                            cl=loads["Cl"][i],
                            cd=loads["Cd"][i],
                            w=loads["W"][i],
                        )
                    )
    header = f"# CCBlade (WISDEM {wisdem.__version__}) on turbo's NREL 5-MW blade and polars; scripts/make_ccblade_refs.py\n"
    for fname, rows in [("ccblade_nrel5mw_cases.csv", totals), ("ccblade_nrel5mw_nodes.csv", nodes)]:
        with open(OUT / fname, "w", newline="") as f:
            f.write(header)
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            for row in rows:
                w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()})
        print(f"{fname}: {len(rows)} rows")


if __name__ == "__main__":
    main()
