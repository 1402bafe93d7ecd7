"""CCBlade reference surfaces for the OpenFAST decks under tests/data/decks (run once; commit the JSON).

Needs openfast_io, rosco and WISDEM (CCBlade) in the running environment:

    python scripts/deck_references.py --copy   # refresh tests/data/decks from the rosco wheel
    python scripts/deck_references.py          # write tests/data/deck_surfaces.json

For each deck it builds turbo's rotor (`turbo.turbines.Turbine`) and hands CCBlade the same
stations, polar tables (the ones turbo picked) and options, then evaluates both on one
(tsr, pitch) grid. It also records how turbo's surface differs from the Cp_Ct_Cq table ROSCO
ships with the deck, on that table's own grid.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import pathlib
import shutil

import numpy as np
import wisdem
from turbo.bem import CpSurface
from turbo.turbines import SHIPPED, Turbine, _read, shipped_deck
from wisdem.ccblade.ccblade import CCAirfoil, CCBlade

ROOT = pathlib.Path(__file__).resolve().parents[1]
DECKS = ROOT / "tests" / "data" / "decks"
OUT = ROOT / "tests" / "data" / "deck_surfaces.json"
TSR = np.arange(2.0, 14.01, 1.0)
PITCH_DEG = np.arange(-2.0, 20.01, 2.0)
WIND_M_S = 10.5
# Files a deck does not read but a test does: the 5-MW's BeamDyn blade, for the BeamDyn inertia.
EXTRA = {"NREL-5MW": ("NRELOffshrBsline5MW_BeamDyn.dat", "NRELOffshrBsline5MW_BeamDyn_Blade.dat")}
README = """# OpenFAST test decks

Unmodified copies of the files that `turbo.turbines.Turbine.from_openfast` reads from four decks
the `rosco` wheel {version} ships under `Examples/Test_Cases/` (NREL's ROSCO,
https://github.com/NREL/ROSCO, Apache-2.0, see LICENSE): NREL-5MW, IEA-15-240-RWT (monopile),
BAR_10 and NREL_2p8_127. Airfoil shapes, towers, wind and the other modules' files are left
out. `python scripts/deck_references.py --copy` makes them again.
"""  # turbo's surface default; coefficients depend on it through Re only


def copy_decks() -> None:
    """Copies the files each shipped deck reads (no airfoil shapes, towers or wind files)."""
    cases = shipped_deck("NREL-5MW").parents[1]
    if DECKS.exists():
        shutil.rmtree(DECKS)
    for name in SHIPPED:
        fst = shipped_deck(name)
        deck = _read(fst)
        ad = deck.vt["AeroDyn"]
        files = {fst, *map(pathlib.Path, deck.files.values()), *map(pathlib.Path, ad["AFNames"])}
        files.add(fst.parent / deck.vt["Fst"]["AeroFile_path"] / ad["ADBlFile1"])
        for extra in EXTRA.get(name, ()):
            files.add(fst.parent / extra)
        if "BeamDyn" in deck.files:
            files.add(pathlib.Path(deck.files["BeamDyn"]).parent / deck.vt["BeamDyn"]["BldFile"])
        for f in sorted(files):
            f = f.resolve()
            target = DECKS / f.relative_to(cases.resolve())
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, target)
    licence = next(f for f in importlib.metadata.files("rosco") or [] if f.name == "LICENSE")
    shutil.copy2(str(licence.locate()), DECKS / "LICENSE")
    (DECKS / "README.md").write_text(README.format(version=importlib.metadata.version("rosco")))
    size = sum(p.stat().st_size for p in DECKS.rglob("*") if p.is_file())
    print(
        f"{DECKS.relative_to(ROOT)}: {sum(1 for p in DECKS.rglob('*') if p.is_file())} files, {size / 1e6:.2f} MB"
    )


def deck_path(name: str) -> pathlib.Path:
    return DECKS / shipped_deck(name).relative_to(shipped_deck("NREL-5MW").parents[1])


def ccblade_rotor(turbine: Turbine) -> CCBlade:
    """CCBlade on turbo's stations, polar tables and options."""
    rotor, opts = turbine.rotor, turbine.rotor.options
    deck = _read(turbine.source)
    tables = [t[i] for t, i in zip(deck.vt["AeroDyn"]["af_data"], turbine.polar_tables, strict=True)]
    foils = [
        CCAirfoil(
            np.array(t["Alpha"]),
            [t["Re"]],
            np.array(t["Cl"])[:, None],
            np.array(t["Cd"])[:, None],
            np.array(t["Cm"])[:, None],
        )
        for t in tables
    ]
    station_foils = [foils[k] for k in turbine.station_airfoils]
    return CCBlade(
        rotor.r,
        rotor.chord,
        rotor.twist_deg,
        station_foils,
        rotor.hub_radius,
        rotor.tip_radius,
        B=rotor.n_blades,
        rho=opts["air_density_kg_m3"],
        mu=opts["dynamic_viscosity_pa_s"],
        precone=opts["precone_deg"],
        tilt=opts["tilt_deg"],
        yaw=0.0,
        shearExp=0.0,
        hubHt=opts["hub_height_m"],
        nSector=rotor.n_sectors,
        tiploss=opts["tip_loss"],
        hubloss=opts["hub_loss"],
        wakerotation=opts["wake_rotation"],
        usecd=opts["use_cd"],
    )


def ccblade_surface(cc: CCBlade, radius: float) -> dict[str, list[list[float]]]:
    tsr, pitch = np.meshgrid(TSR, PITCH_DEG, indexing="ij")
    u = np.full(tsr.size, WIND_M_S)
    rpm = tsr.ravel() * WIND_M_S / radius * 30.0 / np.pi
    out, _ = cc.evaluate(u, rpm, pitch.ravel(), coefficients=True)
    return {k: out[k.upper()].reshape(tsr.shape).tolist() for k in ("cp", "ct", "cq")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copy", action="store_true", help="refresh tests/data/decks from the rosco wheel")
    if parser.parse_args().copy:
        copy_decks()
        return
    result: dict[str, object] = {
        "source": f"CCBlade (WISDEM {wisdem.__version__}); scripts/deck_references.py",
        "tsr": TSR.tolist(),
        "pitch_deg": PITCH_DEG.tolist(),
        "wind_speed_m_s": WIND_M_S,
        "decks": {},
    }
    for name in SHIPPED:
        turbine = Turbine.from_openfast(deck_path(name), name=name)
        ours = turbine.rotor.surface(TSR, PITCH_DEG, wind_speed_m_s=WIND_M_S)
        cc = ccblade_rotor(turbine)
        ref = ccblade_surface(cc, turbine.rotor.radius)
        d = np.abs(ours.cp - np.array(ref["cp"]))
        entry: dict[str, object] = {"fst": str(deck_path(name).relative_to(ROOT)), "ccblade": ref}
        entry["turbo_minus_ccblade_max_abs_cp"] = float(np.max(d))
        entry["several_roots"] = several_roots(cc, turbine, d)
        entry["rosco_table"] = rosco_difference(turbine, name)
        result["decks"][name] = entry  # type: ignore[index]
        print(
            name,
            f"max |dCp| turbo - CCBlade = {entry['turbo_minus_ccblade_max_abs_cp']:.2e}",
            entry["rosco_table"],
        )
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)}")


def several_roots(cc: CCBlade, turbine: Turbine, d: np.ndarray) -> list[dict[str, float]]:
    """Grid points where turbo and CCBlade differ by more than 0.0005 in Cp and some station,
    at some sector's azimuth, has more than one root of Ning's residual in (0, pi/2): two
    correct solvers may land on different ones there."""
    found = []
    phi = np.linspace(1e-6, np.pi / 2, 800)
    for i, j in zip(*np.nonzero(d > 5e-4), strict=True):
        omega_rpm = TSR[i] * WIND_M_S / turbine.rotor.radius * 30.0 / np.pi
        where = []
        for az in np.arange(cc.nSector) * 360.0 / cc.nSector:
            vx, vy = cc._CCBlade__windComponents(WIND_M_S, omega_rpm, az)[:2]
            cc.pitch = np.radians(PITCH_DEG[j])  # runBEM reads the pitch from the rotor
            for k in range(len(cc.r)):
                f = [
                    cc._CCBlade__runBEM(p, cc.r[k], cc.chord[k], cc.theta[k], cc.af[k], vx[k], vy[k])[0]
                    for p in phi
                ]
                n = int(np.sum(np.sign(f[1:]) != np.sign(f[:-1])))
                if n > 1:
                    where.append((float(az), float(cc.r[k]), n))
        found.append(
            {
                "tsr": float(TSR[i]),
                "pitch_deg": float(PITCH_DEG[j]),
                "abs_dcp": float(d[i, j]),
                "stations": sorted({w[1] for w in where}),
            }
        )
    return found


def rosco_difference(turbine: Turbine, name: str) -> dict[str, object]:
    """turbo's surface against ROSCO's shipped Cp_Ct_Cq table, on that table's grid."""
    fst = shipped_deck(name)
    deck = _read(fst)
    table = pathlib.Path(deck.files["DISCON"]).parent / deck.vt["DISCON_in"]["PerfFileName"]
    theirs = CpSurface.load(table)
    mask = theirs.cp > 0
    out: dict[str, object] = {"file": table.name, "rosco_cp_max": list(theirs.cp_max)}
    # ROSCO's toolbox runs CCBlade with its defaults for drag (usecd) and shear (0.2).
    for label, rotor in (
        ("turbo", turbine.rotor),
        ("turbo_with_rosco_options", turbine.rotor.with_options(use_cd=True, shear_exp=0.2)),
    ):
        ours = rotor.surface(theirs.tsr, theirs.pitch_deg, wind_speed_m_s=WIND_M_S)
        d = ours.cp - theirs.cp
        out[label] = {
            "cp_max": list(ours.cp_max),
            "max_abs_cp_where_positive": float(np.max(np.abs(d[mask]))),
            "rms_cp_where_positive": float(np.sqrt(np.mean(d[mask] ** 2))),
        }
    return out


if __name__ == "__main__":
    main()
