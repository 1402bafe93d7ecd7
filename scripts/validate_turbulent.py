"""ROSCO on the structural plant in the OpenFAST references' turbulent case (turb_10p5ms_seed1:
600 s, 10.5 m/s, class B, shear 0.2), against OpenFAST v5.0 with ROSCO 2.10.6: mean power and
the DELs of 30-600 s, counted as the references count them (pCrunch's 100 bins, T = 570 s).

    python scripts/validate_turbulent.py [REFS]    # REFS: the shared refs/openfast folder

Prints one markdown row per wind reduction (hub point, rotor-effective disc mean) and
aerodynamics; docs/structure.md has the table. It times each run.
"""

from __future__ import annotations

import pathlib
import sys
import time

import numpy as np
import polars as pl
from turbo.analysis.rainflow import channel_dels
from turbo.controllers import Rosco
from turbo.controllers_rosco import STRUCTURAL_OBSERVATION
from turbo.envs.evaluation import play
from turbo.plant import EnvSpec, WindSeries

RPM = np.pi / 30.0
CHANNELS = ("TwrBsMyt", "TwrBsMxt", "LSShftTq", "RootMyb1", "RootMxb1")


def spec(refs: pathlib.Path, aero: str, disc_radius_m: float | None) -> EnvSpec:
    """turbo's env for the case: the `.bts` (its disc mean, or the hub point, as the record; the
    full field at the BEM nodes), from OpenFAST's initial state."""
    first = pl.read_csv(refs / "turb_10p5ms_seed1.csv", infer_schema_length=None, n_rows=2)
    wind = WindSeries.from_turbsim(
        refs / "deck" / "Wind" / "turb_10p5ms_seed1.bts", disc_radius_m=disc_radius_m
    )
    return EnvSpec(
        plant="structural",
        aero=aero,
        wind=wind,
        episode_steps=24_000,
        dt_s=0.025,
        noise_sigma_m_s=0.0,
        trip=False,
        channels=["pitch", "torque", "wind_raw", *STRUCTURAL_OBSERVATION],
        initial="given",
        initial_conditions={
            "rotor_speed_rad_s": float(first["RotSpeed"][0]) * RPM,
            "pitch_deg": float(first["BldPitch1"][0]),
            "generator_torque_nm": float(first["GenTq"][0]) * 1e3,
        },
    )


def run(refs: pathlib.Path, aero: str, disc_radius_m: float | None) -> tuple[float, dict[str, float], float]:
    """turbo's run of the case: (mean power kW, DELs kN m, wall s), over 30-600 s."""
    openfast = pl.read_csv(refs / "turb_10p5ms_seed1.csv", infer_schema_length=None)
    env = spec(refs, aero, disc_radius_m)
    t0 = time.perf_counter()
    with Rosco(env) as rosco:
        log, _ = play(env, rosco.policy, [0], label="rosco")
    wall = time.perf_counter() - t0
    t = openfast["Time"].to_numpy()
    ours = {"Time": t, **{c: np.interp(t, log["time"].to_numpy(), log[c].to_numpy()) / 1e3 for c in CHANNELS}}
    power = np.interp(t, log["time"].to_numpy(), log["power"].to_numpy())[t >= 30.0].mean() / 1e3
    return float(power), channel_dels(pl.DataFrame(ours), 570.0, start_s=30.0), wall


def main() -> None:
    refs = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/refs/openfast")
    openfast = pl.read_csv(refs / "turb_10p5ms_seed1.csv", infer_schema_length=None)
    theirs = channel_dels(openfast.select("Time", *CHANNELS), 570.0, start_s=30.0)
    power_of = float(openfast.filter(pl.col("Time") >= 30.0)["GenPwr"].mean())  # type: ignore[arg-type]
    print(f"OpenFAST: {power_of:,.0f} kW, DELs " + ", ".join(f"{c} {theirs[c]:,.0f}" for c in CHANNELS))
    print(
        "| wind into turbo | aero | mean power | " + " | ".join(f"`{c}` DEL" for c in CHANNELS) + " | wall |"
    )
    print("|---|---|---|" + "---|" * (len(CHANNELS) + 1))
    for label, radius, aero in [
        ("hub point", None, "surface"),
        ("rotor-effective (disc mean)", 63.0, "surface"),
        ("rotor-effective (disc mean)", 63.0, "bem"),
    ]:
        power, ours, wall = run(refs, aero, radius)
        cells = " | ".join(f"{100 * (ours[c] / theirs[c] - 1):+.1f} %" for c in CHANNELS)
        print(
            f"| {label} | {aero} | {power:,.0f} kW ({100 * (power / power_of - 1):+.1f} %) | {cells} | {wall:.1f} s |"
        )


if __name__ == "__main__":
    main()
