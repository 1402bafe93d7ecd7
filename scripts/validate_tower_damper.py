"""ROSCO's fore-aft tower damper, off and on, in OpenFAST and in turbo, on an above-rated turbulent
case: 600 s at 16 m/s (TurbSim, IEC NTM class B, shear 0.2, seed 2, the references' grid), the
NREL 5-MW with the references' DOFs, the same DISCON.IN but for the damper (`DAMPER`).

    python scripts/validate_tower_damper.py CASE [--openfast]

CASE is a folder (made if missing) holding a copy of the shared references' deck: TurbSim makes
the wind there from ``../shared/tools/openfast``; with ``--openfast`` OpenFAST runs both cases
too (about 90 s each), else its DELs are `OPENFAST_DELS` (from that run). Prints the tower-base
fore-aft DEL (30-600 s, pCrunch's count) of each run and the damper's change in each tool.
"""

from __future__ import annotations

import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import polars as pl
import validate_turbulent
from turbo.analysis.rainflow import channel_dels
from turbo.controllers import Rosco
from turbo.controllers_rosco import TOWER_DAMPER, discon_with_overrides, rosco_library
from turbo.envs.evaluation import play
from validate_turbulent import tools

ROOT = pathlib.Path(__file__).resolve().parents[1]
REFS = ROOT.parent / "shared" / "refs" / "openfast"
RPM = np.pi / 30.0
#: The case's start (OpenFAST's initial state, the references' 16 m/s one).
ROTOR_RPM, PITCH_DEG, RATED_TORQUE_NM = 12.1, 12.06, 43_093.55
#: The damper's gains (`turbo.controllers_rosco.TOWER_DAMPER`, where they are explained).
DAMPER = TOWER_DAMPER
#: OpenFAST v5.0's DELs of this case (kN m, 30-600 s), damper off and on (``--openfast``).
OPENFAST_DELS = {"off": 13688.4, "on": 12242.0}
WIND = "Wind/turb_16ms_seed2.bts"


def make_case(case: pathlib.Path) -> None:
    """The deck in ``case``, its 16-m/s wind (TurbSim), and the OpenFAST inputs of both runs."""
    if (case / WIND).is_file():
        return
    shutil.copytree(REFS / "deck", case, dirs_exist_ok=True, ignore=shutil.ignore_patterns("*.bts"))
    for p in case.rglob("*"):
        p.chmod(0o644 if p.is_file() else 0o755)
    inp = (case / "Wind" / "turb_10p5ms_seed1.inp").read_text()
    inp = re.sub(r"^1(\s+RandSeed1)", r"2\1", inp, flags=re.M)
    inp = re.sub(r"^10\.5(\s+URef)", r"16.0\1", inp, flags=re.M)
    (case / "Wind" / "turb_16ms_seed2.inp").write_text(inp)
    subprocess.run(
        [str(tools() / "turbsim"), "Wind/turb_16ms_seed2.inp"], cwd=case, check=True, capture_output=True
    )
    ifw = (case / "IfW_turb_10p5ms_seed1.dat").read_text().replace("Wind/turb_10p5ms_seed1.bts", WIND)
    (case / "IfW_turb_16ms.dat").write_text(ifw)
    ed = (case / "ED_turb_10p5ms_seed1.dat").read_text()
    ed = re.sub(r"^0\.0(\s+BlPitch\(\d\))", rf"{PITCH_DEG}\1", ed, flags=re.M)
    ed = re.sub(r"^11\.94(\s+RotSpeed)", rf"{ROTOR_RPM}\1", ed, flags=re.M)
    (case / "ED_turb_16ms.dat").write_text(ed)
    shutil.copy2(rosco_library(), case / "libdiscon.so")
    shutil.copy2(case / "DISCON.IN", case / "DISCON_off.IN")
    discon_with_overrides(case / "DISCON.IN", case / "DISCON_on.IN", DAMPER)
    for v in ("off", "on"):
        srvd = (case / "SrvD_turb_10p5ms_seed1.dat").read_text().replace('"DISCON.IN"', f'"DISCON_{v}.IN"')
        srvd = re.sub(r"^0\.0(\s+PitNeut\(\d\))", rf"{PITCH_DEG}\1", srvd, flags=re.M)
        (case / f"SrvD_turb_16ms_{v}.dat").write_text(srvd)
        fst = (case / "turb_10p5ms_seed1.fst").read_text()
        fst = fst.replace("ED_turb_10p5ms_seed1.dat", "ED_turb_16ms.dat").replace(
            "IfW_turb_10p5ms_seed1.dat", "IfW_turb_16ms.dat"
        )
        (case / f"turb_16ms_{v}.fst").write_text(
            fst.replace("SrvD_turb_10p5ms_seed1.dat", f"SrvD_turb_16ms_{v}.dat")
        )


def openfast_dels(case: pathlib.Path) -> dict[str, float]:
    """Runs OpenFAST on both cases; their `TwrBsMyt` DELs, kN m."""
    from openfast_io.FAST_output_reader import FASTOutputFile

    libs = pathlib.Path(rosco_library()).parents[2] / "rosco.libs"
    env = {**os.environ, "LD_LIBRARY_PATH": str(libs)}
    out = {}
    for v in ("off", "on"):
        subprocess.run(
            [str(tools() / "openfast"), f"turb_16ms_{v}.fst"],
            cwd=case,
            env=env,
            check=True,
            capture_output=True,
        )
        frame = FASTOutputFile(str(case / f"turb_16ms_{v}.out")).toDataFrame()
        frame.columns = [c.split("_[")[0] for c in frame.columns]
        out[v] = channel_dels(pl.from_pandas(frame).select("Time", "TwrBsMyt"), 570.0, start_s=30.0)[
            "TwrBsMyt"
        ]
    return out


def turbo_dels(case: pathlib.Path) -> dict[str, float]:
    """turbo's runs (structural plant, BEM on the full field, ROSCO on each DISCON.IN), from
    OpenFAST's initial state; their `TwrBsMyt` DELs, kN m."""
    # The full field at the BEM nodes; the hub point to ROSCO (record 27), as ServoDyn fills it.
    initial = {
        "rotor_speed_rad_s": ROTOR_RPM * RPM,
        "pitch_deg": PITCH_DEG,
        "generator_torque_nm": RATED_TORQUE_NM,
    }
    spec = validate_turbulent.spec(validate_turbulent.Case(case / WIND, initial), "bem", None)
    out = {}
    t = validate_turbulent.TIMES_S
    for v, overrides in (("off", {}), ("on", DAMPER)):
        with Rosco(spec, discon=case / "DISCON.IN", discon_overrides=overrides or None) as rosco:
            log, _ = play(spec, rosco.policy, [0], label="rosco")
        moment = np.interp(t, log["time"].to_numpy(), log["TwrBsMyt"].to_numpy()) / 1e3
        out[v] = channel_dels({"Time": t, "TwrBsMyt": moment}, 570.0, start_s=30.0)["TwrBsMyt"]
    return out


def main() -> None:
    case = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(tempfile.mkdtemp()) / "case"
    make_case(case)
    theirs = openfast_dels(case) if "--openfast" in sys.argv else OPENFAST_DELS
    ours = turbo_dels(case)
    print("| tool | TwrBsMyt DEL, damper off | on | change |")
    print("|---|---|---|---|")
    for name, d in (("OpenFAST", theirs), ("turbo", ours)):
        print(
            f"| {name} | {d['off']:,.0f} kN m | {d['on']:,.0f} kN m | {100 * (d['on'] / d['off'] - 1):+.1f} % |"
        )


if __name__ == "__main__":
    main()
