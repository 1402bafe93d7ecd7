"""The figures and the wall-time table of docs/validation.md: turbo's structural plant over
OpenFAST v5.0 on `fixed_vs_8ms`, ROSCO's 8 -> 13 m/s step, and (with the shared references
beside the project) the turbulent case.

    python scripts/plot_validation.py

Writes docs/img/validation_*.png and prints the markdown wall-time table.
"""

from __future__ import annotations

import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "scripts"))
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import polars as pl  # noqa: E402
from test_structure import RPM, play_fixed_vs  # noqa: E402
from test_structure_rosco import CASES, play_rosco  # noqa: E402

DATA = ROOT / "tests" / "data" / "openfast"
IMG = ROOT / "docs" / "img"
REFS = ROOT.parent / "shared" / "refs" / "openfast"
#: OpenFAST's wall time per case, s (the references' README; a shared 2-core machine).
OPENFAST_WALL_S = {
    "fixed_vs_8ms": 28.73,
    "steady_6ms": 26.49,
    "steady_8ms": 47.06,
    "steady_10p5ms": 22.65,
    "steady_13ms": 23.45,
    "steady_18ms": 24.55,
    "step_8to13ms": 22.06,
    "turb_10p5ms_seed1": 96.38,
}
BEM = "turbo, plant='structural', aero='bem'"


def figure(
    title: str,
    panels: list[tuple[str, str, float, str]],
    ref: pl.DataFrame,
    ours: pl.DataFrame,
    path: pathlib.Path,
) -> None:
    """OpenFAST's channel over turbo's, one panel per `(OpenFAST name, turbo column, scale, unit)`."""
    fig, ax = plt.subplots(len(panels), 1, figsize=(8, 2.3 * len(panels)), sharex=True)
    for a, (name, col, scale, unit) in zip(ax, panels, strict=True):
        a.plot(ref["Time"], ref[name], "k", lw=1.2, label="OpenFAST v5.0")
        a.plot(ours["time"], ours[col] / scale, "C1--", lw=1.0, label=BEM)
        a.set_ylabel(f"{name} ({unit})")
    ax[0].legend(loc="lower right")
    ax[-1].set_xlabel("time (s)")
    ax[0].set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main() -> None:
    wall: dict[str, float] = {}
    t0 = time.perf_counter()
    ours = play_fixed_vs("bem")
    wall["fixed_vs_8ms"] = time.perf_counter() - t0
    figure(
        "fixed_vs_8ms: 8 m/s, simple torque law, pitch 0, OpenFAST's initial state",
        [
            ("TwrBsMyt", "TwrBsMyt", 1e3, "kN m"),
            ("TTDspFA", "TTDspFA", 1.0, "m"),
            ("RotSpeed", "rotor_speed", RPM, "rpm"),
        ],
        pl.read_csv(DATA / "fixed_vs_8ms.csv"),
        ours,
        IMG / "validation_fixed_vs_8ms.png",
    )
    for case in CASES:
        ref = pl.read_csv(DATA / f"{case}.csv")
        t0 = time.perf_counter()
        ours = play_rosco(case, "bem", ref)
        wall[case] = time.perf_counter() - t0
        if case == "step_8to13ms":
            figure(
                "step_8to13ms: ROSCO 2.10.6, 8 -> 13 m/s at 40 s, OpenFAST's initial state",
                [
                    ("TwrBsMyt", "TwrBsMyt", 1e3, "kN m"),
                    ("BldPitch1", "pitch", np.pi / 180, "deg"),
                    ("RotSpeed", "rotor_speed", RPM, "rpm"),
                    ("RootMyb1", "RootMyb1", 1e3, "kN m"),
                ],
                ref,
                ours,
                IMG / "validation_step_8to13ms.png",
            )
    if (REFS / "deck" / "Wind" / "turb_10p5ms_seed1.bts").is_file():
        import validate_turbulent as vt
        from turbo.controllers import Rosco
        from turbo.envs.evaluation import play

        ref = pl.read_csv(REFS / "turb_10p5ms_seed1.csv", infer_schema_length=None)
        t0 = time.perf_counter()
        _, _, _ = vt.run(REFS, "bem", 63.0)
        wall["turb_10p5ms_seed1"] = time.perf_counter() - t0
        # The same run again, for its log (vt.run keeps DELs only).
        spec = vt.spec(REFS, "bem", 63.0)
        with Rosco(spec) as rosco:
            log, _ = play(spec, rosco.policy, [0], label="rosco")
        window = (ref["Time"] >= 200.0) & (ref["Time"] <= 300.0)
        figure(
            "turb_10p5ms_seed1, 200-300 s: ROSCO, the full field at every blade node",
            [
                ("TwrBsMyt", "TwrBsMyt", 1e3, "kN m"),
                ("TwrBsMxt", "TwrBsMxt", 1e3, "kN m"),
                ("RootMyb1", "RootMyb1", 1e3, "kN m"),
                ("GenPwr", "power", 1e3, "kW"),
            ],
            ref.filter(window),
            log.filter((pl.col("time") >= 200.0) & (pl.col("time") <= 300.0)),
            IMG / "validation_turbulent.png",
        )
    print("| case | simulated | OpenFAST wall | turbo wall | ratio |")
    print("|---|---|---|---|---|")
    for case, seconds in wall.items():
        length = 600.0 if case.startswith("turb") else (120.0 if case.startswith("step") else 150.0)
        of = OPENFAST_WALL_S[case]
        print(f"| {case} | {length:.0f} s | {of:.1f} s | {seconds:.2f} s | {of / seconds:.0f}x |")


if __name__ == "__main__":
    main()
