"""Convert the NREL 5-MW AeroDyn 15 airfoil files into turbo's own CSV data files.

The source files ship with the `rosco` package on PyPI (Apache-2.0), under
`Examples/Test_Cases/NREL-5MW/Airfoils/`. Run once, with rosco installed:

    python scripts/convert_nrel5mw_polars.py
"""

from __future__ import annotations

import importlib.util
import pathlib

NAMES = ["Cylinder1", "Cylinder2", "DU40_A17", "DU35_A17", "DU30_A17", "DU25_A17", "DU21_A17", "NACA64_A17"]
OUT = pathlib.Path(__file__).resolve().parents[1] / "crates" / "bem" / "data" / "nrel5mw" / "airfoils"


def rosco_airfoil_dir() -> pathlib.Path:
    spec = importlib.util.find_spec("rosco")
    if spec is None or spec.origin is None:
        raise SystemExit("rosco is not installed: pip install rosco")
    site = pathlib.Path(spec.origin).parents[1]
    return site / "Examples" / "Test_Cases" / "NREL-5MW" / "Airfoils"


def read_table(path: pathlib.Path) -> tuple[float, list[list[float]]]:
    lines = path.read_text().splitlines()
    re_m = next(float(ln.split()[0]) for ln in lines if ln.split()[1:2] == ["Re"])
    i = next(k for k, ln in enumerate(lines) if ln.split()[1:2] == ["NumAlf"])
    n = int(lines[i].split()[0])
    rows = [
        [float(x) for x in ln.split()[:4]]
        for ln in lines[i + 1 :]
        if ln.strip() and not ln.lstrip().startswith("!")
    ]
    return re_m, rows[:n]


def main() -> None:
    src = rosco_airfoil_dir()
    OUT.mkdir(parents=True, exist_ok=True)
    for name in NAMES:
        re_m, rows = read_table(src / f"{name}.dat")
        with open(OUT / f"{name}.csv", "w") as f:
            f.write(
                f"# {name}: NREL 5-MW reference turbine polar (Jonkman et al. 2009, NREL/TP-500-38060),\n"
            )
            f.write(
                f"# converted from the AeroDyn 15 file shipped with NREL's ROSCO toolbox (Apache-2.0). Re = {re_m}e6.\n"
            )
            f.write("alpha_deg,cl,cd,cm\n")
            for a, cl, cd, cm in rows:
                f.write(f"{a:g},{cl:g},{cd:g},{cm:g}\n")
        print(f"{name}: {len(rows)} rows")


if __name__ == "__main__":
    main()
