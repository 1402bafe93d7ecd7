"""The `turbo` command line."""

from __future__ import annotations

import pathlib
import sys
import time

import click
import numpy as np

from turbo import __version__
from turbo.bem import Rotor
from turbo.errors import TurboError

# The seed study's anchor (Schena et al. 2022, Table 1) and CCBlade's value on the same
# blade and polars (WISDEM 4.2.9, measured; tests/data/ccblade_nrel5mw_axisym_surface.csv).
SEED_CP_MAX, SEED_TSR = 0.482, 7.55
CCBLADE_CP_MAX, CCBLADE_TSR = 0.4780, 7.5


@click.group()
@click.version_option(__version__, prog_name="turbo")
def main() -> None:
    """turbo: a wind-turbine control laboratory."""


@main.command()
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=pathlib.Path), default="out",
              show_default=True, help="Folder for the surface file (created if missing).")
@click.option("--polar-fit", type=click.Choice(["smoothing", "cubic", "linear"]), default="smoothing",
              show_default=True, help="Airfoil polar fit; 'smoothing' reproduces CCBlade.")
@click.option("--wind-speed", type=float, default=10.5, show_default=True, help="Wind speed of the surface, m/s.")
@click.option("--tsr-step", type=float, default=0.5, show_default=True, help="Tip-speed-ratio step over 2..14.")
@click.option("--pitch-step", type=float, default=1.0, show_default=True, help="Pitch step over -2..24 deg.")
def surface(out_dir: pathlib.Path, polar_fit: str, wind_speed: float, tsr_step: float, pitch_step: float) -> None:
    """Compute the NREL 5-MW Cp/Ct/Cq surface, print a summary and save it in ROSCO's format."""
    try:
        if tsr_step <= 0 or pitch_step <= 0:
            raise click.BadParameter("steps must be > 0")
        rotor = Rotor.nrel5mw(polar_fit=polar_fit)
        tsr = np.arange(2.0, 14.0 + 1e-9, tsr_step)
        pitch = np.arange(-2.0, 24.0 + 1e-9, pitch_step)
        t0 = time.perf_counter()
        surf = rotor.surface(tsr, pitch, wind_speed=wind_speed)
        elapsed = time.perf_counter() - t0
        out_dir.mkdir(parents=True, exist_ok=True)
        path = out_dir / "Cp_Ct_Cq.NREL5MW.txt"
        surf.save(path, turbine_name="NREL-5MW")
    except TurboError as e:
        click.echo(f"error: {e}", err=True)
        sys.exit(2)
    cp_max, tsr_opt, pitch_opt = surf.cp_max
    click.echo(f"NREL 5-MW Cp/Ct/Cq surface ({polar_fit} polars, U = {wind_speed} m/s)")
    click.echo(f"  grid: {len(tsr)} tsr x {len(pitch)} pitch = {tsr.size * pitch.size} points in {elapsed * 1e3:.1f} ms")
    click.echo(f"  Cp_max = {cp_max:.4f} at tsr = {tsr_opt:g}, pitch = {pitch_opt:g} deg")
    click.echo(f"  CCBlade (same blade, polars, options): {CCBLADE_CP_MAX:.4f} at tsr = {CCBLADE_TSR:g}")
    click.echo(f"  seed study (Schena et al. 2022):         {SEED_CP_MAX:.3f} at tsr = {SEED_TSR:g}")
    click.echo(f"  Ct at Cp_max = {float(surf.ct_at(tsr_opt, pitch_opt)):.4f}")
    click.echo(f"  wrote {path}")


if __name__ == "__main__":
    main()
