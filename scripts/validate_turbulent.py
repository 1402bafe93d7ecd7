"""ROSCO on the structural plant in the OpenFAST references' turbulent case (turb_10p5ms_seed1:
600 s, 10.5 m/s, class B, shear 0.2), against OpenFAST v5.0 with ROSCO 2.10.6: mean power and
the DELs of 30-600 s, counted as the references count them (pCrunch's 100 bins, T = 570 s).

    python scripts/validate_turbulent.py [REFS] [--seeds CASE [--pin]]

REFS is the shared refs/openfast folder. Prints one markdown row per wind reduction (hub point,
rotor-effective), aerodynamics and control: ROSCO in the loop, and a replay of the pitch and
generator torque that OpenFAST applied (open loop, so that the plant is compared without the
controller's own divergence). With ``--seeds CASE`` it also runs the same case on TurbSim seeds
`SEEDS` in OpenFAST (made in the folder CASE, about 100 s a seed; reused when there) and in
turbo, and prints each seed's ratios; ``--pin`` writes OpenFAST's results of those seeds, with
each `.bts`'s SHA-256, to `PINNED` (what tests/test_structure_rosco.py compares with).
docs/validation.md has the tables.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass

import numpy as np
import polars as pl
from turbo.analysis.rainflow import CHANNEL_WOHLER_M, channel_dels
from turbo.controllers import Rosco
from turbo.controllers_rosco import STRUCTURAL_OBSERVATION, rosco_library, setpoint_actions
from turbo.envs.evaluation import Policy, play
from turbo.plant import EnvSpec, WindSeries

RPM = np.pi / 30.0
CHANNELS = ("TwrBsMyt", "TwrBsMxt", "LSShftTq", "RootMyb1", "RootMxb1")
#: The NREL 5-MW's rotor radius, m: the disc of the rotor-effective wind.
RADIUS_M = 63.0
#: The BEM path's wind: the full field at the nodes, and the hub point as the record (what
#: ROSCO reads as its hub wind, record 27, as ServoDyn fills it).
FIELD = "full field (hub point to ROSCO)"
#: The further TurbSim seeds of ``--seeds`` (the references' case is seed 1).
SEEDS = (2, 3, 4, 5, 6, 7)
#: OpenFAST's results on `SEEDS` (``--pin``): seed, the `.bts`'s SHA-256, mean power (kW) and
#: the DELs of `CHANNELS` (kN m), over 30-600 s.
PINNED = pathlib.Path(__file__).resolve().parents[1] / "tests" / "data" / "openfast" / "turb_10p5ms_seeds.csv"


#: The shared OpenFAST and TurbSim executables' install script.
TOOLS = pathlib.Path(__file__).resolve().parents[2] / "shared" / "tools" / "openfast"


def tools() -> pathlib.Path:
    """The folder holding ``turbsim`` and ``openfast``: installed once (the shared install
    script) into ``~/.cache/turbo/openfast``, then reused."""
    folder = pathlib.Path.home() / ".cache" / "turbo" / "openfast"
    if not ((folder / "turbsim").is_file() and (folder / "openfast").is_file()):
        subprocess.run([str(TOOLS / "install"), str(folder)], check=True, capture_output=True)
    return folder


#: OpenFAST's output times of these cases, s (20 Hz over 600 s): where the DELs are counted.
TIMES_S = np.arange(12_001) * 0.05


@dataclass(frozen=True)
class Case:
    """One turbulent case: its `.bts`, OpenFAST's initial state (`EnvSpec`'s
    ``initial_conditions``), and, where run, OpenFAST's record of it (``Time``, `CHANNELS`,
    ``GenPwr``, ``BldPitch1``, ``GenTq``, ``RotSpeed``, in OpenFAST's units)."""

    bts: pathlib.Path
    initial: dict[str, float]
    openfast: pl.DataFrame | None = None


def first_row(frame: pl.DataFrame) -> dict[str, float]:
    """The initial state of an OpenFAST record (rpm, deg, kN m) as `EnvSpec` takes it."""
    return {
        "rotor_speed_rad_s": float(frame["RotSpeed"][0]) * RPM,
        "pitch_deg": float(frame["BldPitch1"][0]),
        "generator_torque_nm": float(frame["GenTq"][0]) * 1e3,
    }


def reference_case(refs: pathlib.Path) -> Case:
    """The references' own case, seed 1."""
    frame = pl.read_csv(refs / "turb_10p5ms_seed1.csv", infer_schema_length=None)
    return Case(refs / "deck" / "Wind" / "turb_10p5ms_seed1.bts", first_row(frame), frame)


def pinned_case(refs: pathlib.Path, folder: pathlib.Path, seed: int) -> Case:
    """The case on TurbSim seed ``seed`` (its wind made in ``folder``) without OpenFAST's
    record: `PINNED` holds OpenFAST's results. Every seed starts from the references' state."""
    return Case(make_wind(refs, folder, seed), reference_case(refs).initial)


def seed_case(refs: pathlib.Path, folder: pathlib.Path, seed: int) -> Case:
    """The references' case on TurbSim seed ``seed``, run in OpenFAST in ``folder`` (a copy of
    the references' deck; the wind and the run are reused when there)."""
    from openfast_io.FAST_output_reader import FASTOutputFile

    name = f"turb_10p5ms_seed{seed}"
    if not (folder / "DISCON.IN").is_file():
        shutil.copytree(refs / "deck", folder, dirs_exist_ok=True, ignore=shutil.ignore_patterns("*.bts"))
        for p in folder.rglob("*"):
            p.chmod(0o644 if p.is_file() else 0o755)
        shutil.copy2(rosco_library(), folder / "libdiscon.so")
    bts = make_wind(refs, folder, seed)
    out = folder / f"{name}.out"
    if not out.is_file():
        ifw = (folder / "IfW_turb_10p5ms_seed1.dat").read_text().replace("turb_10p5ms_seed1.bts", bts.name)
        (folder / f"IfW_{name}.dat").write_text(ifw)
        fst = (
            (folder / "turb_10p5ms_seed1.fst")
            .read_text()
            .replace("IfW_turb_10p5ms_seed1.dat", f"IfW_{name}.dat")
        )
        (folder / f"{name}.fst").write_text(fst)
        libs = pathlib.Path(rosco_library()).parents[2] / "rosco.libs"
        env = {**os.environ, "LD_LIBRARY_PATH": str(libs)}
        subprocess.run(
            [str(tools() / "openfast"), f"{name}.fst"], cwd=folder, env=env, check=True, capture_output=True
        )
    frame = FASTOutputFile(str(out)).toDataFrame()
    frame.columns = [c.split("_[")[0] for c in frame.columns]
    return Case(bts, first_row(pl.from_pandas(frame)), pl.from_pandas(frame))


def make_wind(refs: pathlib.Path, folder: pathlib.Path, seed: int) -> pathlib.Path:
    """The references' TurbSim input on seed ``seed``, run in ``folder``'s ``Wind``: its `.bts`
    (reused when there)."""
    name = f"turb_10p5ms_seed{seed}"
    wind = folder / "Wind"
    wind.mkdir(parents=True, exist_ok=True)
    bts = wind / f"{name}.bts"
    if not bts.is_file():
        inp = (refs / "deck" / "Wind" / "turb_10p5ms_seed1.inp").read_text()
        (wind / f"{name}.inp").write_text(re.sub(r"^1(\s+RandSeed1)", rf"{seed}\1", inp, flags=re.M))
        subprocess.run([str(tools() / "turbsim"), f"{name}.inp"], cwd=wind, check=True, capture_output=True)
    return bts


def sha256(path: pathlib.Path) -> str:
    """A `.bts`'s SHA-256 without its description (TurbSim writes the time of the run there):
    the grid's header and its velocities."""
    data = path.read_bytes()
    header = 70  # the id, the grid, the scales, and the description's length (TurbSim's layout)
    text = int.from_bytes(data[header - 4 : header], "little", signed=True)
    return hashlib.sha256(data[: header - 4] + data[header + text :]).hexdigest()


def spec(case: Case, aero: str, disc_radius_m: float | None) -> EnvSpec:
    """turbo's env for the case: the `.bts` (the hub point, or with ``disc_radius_m`` the
    rotor-effective wind, as the record; the full field at the BEM nodes), from OpenFAST's
    initial state."""
    return EnvSpec(
        plant="structural",
        aero=aero,
        wind=WindSeries.from_turbsim(case.bts, disc_radius_m=disc_radius_m),
        episode_steps=24_000,
        dt_s=0.025,
        noise_sigma_m_s=0.0,
        trip=False,
        channels=["pitch", "torque", "wind_raw", *STRUCTURAL_OBSERVATION],
        initial="given",
        initial_conditions=case.initial,
    )


def replay(env: EnvSpec, openfast: pl.DataFrame) -> Policy:
    """A policy that demands, at each step's end, the pitch and generator torque that OpenFAST
    applied then (its 20-Hz record, interpolated)."""
    t = openfast["Time"].to_numpy()
    pitch = np.deg2rad(openfast["BldPitch1"].to_numpy())
    torque = openfast["GenTq"].to_numpy() * 1e3
    step = [0]

    def policy(obs: np.ndarray, first: bool) -> np.ndarray:
        step[0] = 1 if first else step[0] + 1
        end = step[0] * env.dt_s
        demand = np.array([[np.interp(end, t, pitch), np.interp(end, t, torque)]])
        return setpoint_actions(env, obs, demand)

    return policy


def openfast_result(case: Case) -> tuple[float, dict[str, float]]:
    """OpenFAST's mean power (kW) and DELs (kN m) over 30-600 s."""
    frame = case.openfast
    assert frame is not None, "the case was not run in OpenFAST"
    power = float(frame.filter(pl.col("Time") >= 30.0)["GenPwr"].mean())  # type: ignore[arg-type]
    return power, channel_dels(frame.select("Time", *CHANNELS), 570.0, start_s=30.0)


def run(
    case: Case, aero: str, disc_radius_m: float | None, control: str = "rosco"
) -> tuple[float, dict[str, float], float]:
    """turbo's run of the case, with ROSCO in the loop or OpenFAST's controls replayed:
    (mean power kW, DELs kN m, wall s), over 30-600 s."""
    env = spec(case, aero, disc_radius_m)
    t0 = time.perf_counter()
    if control == "replay":
        assert case.openfast is not None, "a replay needs OpenFAST's record"
        log, _ = play(env, replay(env, case.openfast), [0], label="replay")
    else:
        with Rosco(env) as rosco:
            log, _ = play(env, rosco.policy, [0], label="rosco")
    wall = time.perf_counter() - t0
    t = TIMES_S
    ours = {"Time": t, **{c: np.interp(t, log["time"].to_numpy(), log[c].to_numpy()) / 1e3 for c in CHANNELS}}
    power = np.interp(t, log["time"].to_numpy(), log["power"].to_numpy())[t >= 30.0].mean() / 1e3
    return float(power), channel_dels(pl.DataFrame(ours), 570.0, start_s=30.0), wall


def main() -> None:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    refs = pathlib.Path(args[0] if args else "../shared/refs/openfast")
    case = reference_case(refs)
    power_of, theirs = openfast_result(case)
    print(f"OpenFAST: {power_of:,.0f} kW, DELs " + ", ".join(f"{c} {theirs[c]:,.0f}" for c in CHANNELS))
    print(
        "| wind into turbo | aero | control | mean power | "
        + " | ".join(f"`{c}` DEL" for c in CHANNELS)
        + " | wall |"
    )
    print("|---|---|---|---|" + "---|" * (len(CHANNELS) + 1))
    for label, radius, aero, control in [
        ("hub point", None, "surface", "rosco"),
        ("rotor-effective", RADIUS_M, "surface", "rosco"),
        (FIELD, None, "bem", "rosco"),
        ("rotor-effective", RADIUS_M, "surface", "replay"),
        (FIELD, None, "bem", "replay"),
    ]:
        power, ours, wall = run(case, aero, radius, control)
        cells = " | ".join(f"{100 * (ours[c] / theirs[c] - 1):+.1f} %" for c in CHANNELS)
        print(
            f"| {label} | {aero} | {control} | {power:,.0f} kW ({100 * (power / power_of - 1):+.1f} %) "
            f"| {cells} | {wall:.1f} s |"
        )
    if "--seeds" in sys.argv:
        folder = pathlib.Path(sys.argv[sys.argv.index("--seeds") + 1])
        print("\n| seed | aero | control | mean power | " + " | ".join(f"`{c}` DEL" for c in CHANNELS) + " |")
        print("|---|---|---|---|" + "---|" * len(CHANNELS))
        pinned = []
        runs = (("bem", None, "rosco"), ("bem", None, "replay"), ("surface", RADIUS_M, "rosco"))
        dels: dict[tuple[str, str], list[tuple[float, float]]] = {}
        for seed in (1, *SEEDS):
            each = case if seed == 1 else seed_case(refs, folder, seed)
            power_of, theirs = openfast_result(each)
            pinned.append({"seed": seed, "bts_sha256": sha256(each.bts), "mean_power_kw": power_of, **theirs})
            for aero, radius, control in runs:
                power, ours, _ = run(each, aero, radius, control)
                for c in CHANNELS:
                    dels.setdefault((f"{aero}, {control}", c), []).append((ours[c], theirs[c]))
                cells = " | ".join(f"{100 * (ours[c] / theirs[c] - 1):+.1f} %" for c in CHANNELS)
                print(
                    f"| {seed} | {aero} | {control} | {100 * (power / power_of - 1):+.1f} % | {cells} |",
                    flush=True,
                )
        print("\n| run | channel | seeds within 10 % | Miner-pooled DEL, (mean DEL^m)^(1/m) |")
        print("|---|---|---|---|")
        for (label, c), pairs in dels.items():
            m = CHANNEL_WOHLER_M[c]
            k = sum(abs(o / t - 1.0) <= 0.10 for o, t in pairs)
            pooled = (np.mean([o**m for o, _ in pairs]) / np.mean([t**m for _, t in pairs])) ** (1 / m)
            print(f"| {label} | `{c}` | {k} of {len(pairs)} | {100 * (pooled - 1):+.1f} % |")
        if "--pin" in sys.argv:
            pl.DataFrame(pinned).filter(pl.col("seed") > 1).write_csv(PINNED, float_precision=3)


if __name__ == "__main__":
    main()
