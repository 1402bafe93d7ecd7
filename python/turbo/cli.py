"""The `turbo` command line.

Exit codes: 0 on success, 2 on bad input (options, configs, files), 1 when a run fails.
"""

from __future__ import annotations

import pathlib
import sys
import time
from typing import NoReturn

import click
import numpy as np
import polars as pl

from turbo import __version__
from turbo.bem import Rotor
from turbo.errors import ConfigError, TurboError

# CCBlade's optimum on the same blade and polars (WISDEM 4.2.9, measured;
# tests/data/ccblade_nrel5mw_axisym_surface.csv).
CCBLADE_CP_MAX, CCBLADE_TSR = 0.4780, 7.5


@click.group()
@click.version_option(__version__, prog_name="turbo")
def main() -> None:
    """turbo: a wind-turbine control laboratory."""


@main.command()
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=pathlib.Path),
    default="out",
    show_default=True,
    help="Folder for the surface file (created if missing).",
)
@click.option(
    "--polar-fit",
    type=click.Choice(["smoothing", "cubic", "linear"]),
    default="smoothing",
    show_default=True,
    help="Airfoil polar fit; 'smoothing' reproduces CCBlade.",
)
@click.option(
    "--wind-speed", type=float, default=10.5, show_default=True, help="Wind speed of the surface, m/s."
)
@click.option(
    "--tsr-step", type=float, default=0.5, show_default=True, help="Tip-speed-ratio step over 2..14."
)
@click.option("--pitch-step", type=float, default=1.0, show_default=True, help="Pitch step over -2..24 deg.")
def surface(
    out_dir: pathlib.Path, polar_fit: str, wind_speed: float, tsr_step: float, pitch_step: float
) -> None:
    """Compute the NREL 5-MW Cp/Ct/Cq surface, print a summary and save it in ROSCO's format."""
    try:
        if tsr_step <= 0 or pitch_step <= 0:
            raise click.BadParameter("steps must be > 0")
        rotor = Rotor.nrel5mw(polar_fit=polar_fit)
        tsr = np.arange(2.0, 14.0 + 1e-9, tsr_step)
        pitch = np.arange(-2.0, 24.0 + 1e-9, pitch_step)
        t0 = time.perf_counter()
        surf = rotor.surface(tsr, pitch, wind_speed_m_s=wind_speed)
        elapsed = time.perf_counter() - t0
        out_dir.mkdir(parents=True, exist_ok=True)
        path = out_dir / "Cp_Ct_Cq.NREL5MW.txt"
        surf.save(path, turbine_name="NREL-5MW")
    except TurboError as e:
        click.echo(f"error: {e}", err=True)
        sys.exit(2)
    from turbo.analysis.tables import SEED_CP_MAX, SEED_LAMBDA_STAR

    cp_max, tsr_opt, pitch_opt = surf.cp_max
    click.echo(f"NREL 5-MW Cp/Ct/Cq surface ({polar_fit} polars, U = {wind_speed} m/s)")
    click.echo(
        f"  grid: {len(tsr)} tsr x {len(pitch)} pitch = {tsr.size * pitch.size} points in {elapsed * 1e3:.1f} ms"
    )
    click.echo(f"  Cp_max = {cp_max:.4f} at tsr = {tsr_opt:g}, pitch = {pitch_opt:g} deg")
    click.echo(f"  CCBlade (same blade, polars, options): {CCBLADE_CP_MAX:.4f} at tsr = {CCBLADE_TSR:g}")
    click.echo(f"  seed study (Schena et al. 2022):         {SEED_CP_MAX:.3f} at tsr = {SEED_LAMBDA_STAR:g}")
    click.echo(f"  Ct at Cp_max = {float(surf.ct_at(tsr_opt, pitch_opt)):.4f}")
    click.echo(f"  wrote {path}")


def _fail_on_input(e: Exception | str) -> NoReturn:
    click.echo(f"error: {e}", err=True)
    sys.exit(2)


OUT_OPTION = click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=pathlib.Path),
    default="out",
    show_default=True,
    help="Output folder (created if missing). Finished work in it is reused: a rerun resumes.",
)
BACKEND_OPTION = click.option(
    "--backend",
    type=click.Choice(["process", "ray", "serial"]),
    default="process",
    show_default=True,
    help="Where independent runs go: a local process pool, Ray (local, or --ray-address), or this process.",
)


@main.command()
@click.option(
    "--quick",
    is_flag=True,
    help="Fewer seeds and episodes (each config's [quick] table): minutes, not half an hour.",
)
@click.option(
    "--seeds",
    "n_seeds",
    type=int,
    default=None,
    help="Training seeds per experiment [default: the config's, 5].",
)
@OUT_OPTION
@click.option(
    "--config",
    "configs",
    multiple=True,
    default=("case_a", "case_b"),
    show_default=True,
    help="Experiment config: a shipped name (case_a, case_b) or a TOML path. Repeat for several.",
)
@BACKEND_OPTION
@click.option("--workers", type=int, default=None, help="Process-pool size [default: the number of CPUs].")
@click.option(
    "--ray-address", default=None, help="Ray cluster address (backend ray); a local Ray by default."
)
def reproduce(
    quick: bool,
    n_seeds: int | None,
    out_dir: pathlib.Path,
    configs: tuple[str, ...],
    backend: str,
    workers: int | None,
    ray_address: str | None,
) -> None:
    """Reproduce the seed study: train BO and DDPG on test cases A and B, evaluate every controller
    on held-out winds, and write tables, figures and REPORT.md into --out."""
    from turbo.experiments.config import load_config
    from turbo.experiments.report import write_report
    from turbo.experiments.reproduce import run_experiments

    try:
        cfgs = [load_config(c) for c in configs]
        cfgs = [c.quick() if quick else c for c in cfgs]
        if n_seeds is not None:
            cfgs = [c.with_seeds(n_seeds) for c in cfgs]
    except TurboError as e:
        _fail_on_input(e)
    t0 = time.perf_counter()
    for cfg in cfgs:
        click.echo(
            f"{cfg.title}: {len(cfg.train_seeds)} training seeds, {len(cfg.eval_seeds)} held-out winds"
        )
    try:
        results = run_experiments(
            cfgs, out_dir, backend=backend, max_workers=workers, ray_address=ray_address
        )
    except ConfigError as e:
        _fail_on_input(e)
    except TurboError as e:
        click.echo(
            f"error: a run failed: {e} (finished runs are kept in {out_dir}; rerun to resume)", err=True
        )
        sys.exit(1)
    report = write_report(out_dir, cfgs, results, elapsed_s=time.perf_counter() - t0, quick=quick)
    click.echo(f"wrote {report} ({time.perf_counter() - t0:.0f} s)")


@main.command()
@click.argument("agent", type=click.Choice(["bo", "ddpg"]))
@click.option(
    "--case",
    type=click.Choice(["A", "B"]),
    default="A",
    show_default=True,
    help="Test case (reward r1 or r2).",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Training seed.")
@click.option("--episodes", type=int, default=None, help="Training episodes [default: the config's, 40].")
@OUT_OPTION
def train(agent: str, case: str, seed: int, episodes: int | None, out_dir: pathlib.Path) -> None:
    """Train one agent on one test case; results go to --out/<case>/<agent>/seed_<seed> (resumable)."""
    from turbo.experiments.config import load_config
    from turbo.experiments.train import resolved_env, train_bo, train_ddpg

    try:
        cfg = load_config("case_a" if case == "A" else "case_b")
        env = resolved_env(cfg)
        folder = out_dir / cfg.name / agent / f"seed_{seed}"
        if agent == "bo":
            hist = train_bo(
                env,
                train_seed=seed,
                episodes=episodes or cfg.bo.episodes,
                bound=cfg.bo.bound,
                kappa=cfg.bo.kappa,
                n_initial=cfg.bo.n_initial,
                noise=cfg.bo.noise,
                warp=cfg.bo.warp,
                out_dir=folder,
            )
        else:
            ddpg = {**cfg.ddpg, **({"total_episodes": episodes} if episodes else {})}
            hist = train_ddpg(env, ddpg, train_seed=seed, out_dir=folder, progress=True)
        # The final policy on the held-out winds, beside the PI on the same winds.
        from turbo.experiments.reproduce import evaluate_task
        from turbo.experiments.train import bo_gains

        winds = list(cfg.eval_seeds)
        kept = (
            evaluate_task(
                env, "bo", winds, str(folder / "eval.parquet"), train_seed=seed, gains=bo_gains(folder)
            )
            if agent == "bo"
            else evaluate_task(
                env,
                "ddpg",
                winds,
                str(folder / "eval.parquet"),
                train_seed=seed,
                checkpoint=str(folder / "checkpoint.pt"),
            )
        )
        pi = evaluate_task(env, "pi", winds, str(folder / "eval_pi.parquet"))
    except TurboError as e:
        _fail_on_input(e)
    ret, pi_ret = float(kept["total_reward"].mean()), float(pi["total_reward"].mean())  # type: ignore[arg-type]
    click.echo(
        f"{agent} on case {case}, seed {seed}, {hist.height} training episodes: held-out return {ret:.1f} "
        f"against the PI's {pi_ret:.1f} (means over winds {winds[0]}..{winds[-1]}), mean power "
        f"{float(kept['mean_power_w'].mean()) / 1e6:.2f} MW, {int(kept['tripped'].sum())} of {len(winds)} "  # type: ignore[arg-type]
        f"episodes tripped; wrote {folder}"
    )


@main.command()
@click.argument("controller", type=click.Choice(["none", "baseline", "pi", "linear", "ddpg"]))
@click.option(
    "--case",
    type=click.Choice(["A", "B"]),
    default="A",
    show_default=True,
    help="Test case (reward r1 or r2).",
)
@click.option(
    "--w", "gains", type=float, nargs=4, default=None, help="Linear-law gains, row-major (controller linear)."
)
@click.option(
    "--checkpoint",
    type=click.Path(dir_okay=False, exists=True, path_type=pathlib.Path),
    default=None,
    help="DDPG checkpoint (controller ddpg).",
)
@click.option(
    "--seed",
    "seeds",
    type=int,
    multiple=True,
    default=(1000, 1001, 1002, 1003),
    show_default=True,
    help="Wind seeds to evaluate on; repeat for several.",
)
@OUT_OPTION
def evaluate(
    controller: str,
    case: str,
    gains: tuple[float, ...] | None,
    checkpoint: pathlib.Path | None,
    seeds: tuple[int, ...],
    out_dir: pathlib.Path,
) -> None:
    """Evaluate one controller on given winds: step logs to parquet, a summary table on stdout."""
    from turbo.experiments.config import load_config
    from turbo.experiments.reproduce import evaluate_task
    from turbo.experiments.train import resolved_env

    label = {"none": "no control", "baseline": "baseline", "pi": "pi", "linear": "bo", "ddpg": "ddpg"}[
        controller
    ]
    try:
        if controller == "linear" and gains is None:
            raise click.BadParameter("controller linear needs --w (4 gains)")
        if controller == "ddpg" and checkpoint is None:
            raise click.BadParameter("controller ddpg needs --checkpoint")
        cfg = load_config("case_a" if case == "A" else "case_b")
        env = resolved_env(cfg)
        path = out_dir / f"evaluate_{cfg.name}_{controller}.parquet"
        path.unlink(missing_ok=True)
        summary = evaluate_task(
            env,
            label,
            list(seeds),
            str(path),
            gains=gains,
            checkpoint=None if checkpoint is None else str(checkpoint),
        )
    except TurboError as e:
        _fail_on_input(e)
    loads = ["mean_abs_fx_n"] if case == "B" else []
    cols = ["eval_seed", "total_reward", "mean_power_w", "mean_tsr", "capture_fraction", *loads]
    with pl.Config(tbl_cols=-1, tbl_width_chars=200):
        click.echo(summary.select(*cols, "max_rotor_speed_rad_s", "time_above_rated_s", "tripped"))
    click.echo(f"wrote {path}")


@main.command()
@click.option("--mean", "mean_m_s", type=float, default=10.5, show_default=True, help="Mean wind speed, m/s.")
@click.option(
    "--class",
    "turbulence_class",
    type=click.Choice(["A", "B", "C"]),
    default="B",
    show_default=True,
    help="IEC 61400-1 turbulence class.",
)
@click.option("--duration", type=float, default=100.0, show_default=True, help="Record length, s.")
@click.option("--dt", type=float, default=0.025, show_default=True, help="Time step, s.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the record.")
@click.option(
    "--read",
    "read_path",
    type=click.Path(dir_okay=False, exists=True, path_type=pathlib.Path),
    default=None,
    help="Summarise this wind file (.bts hub point, .hh/.wnd, .csv) instead of synthesising one.",
)
@click.option(
    "--csv",
    "csv_path",
    type=click.Path(dir_okay=False, path_type=pathlib.Path),
    default=None,
    help="Write the record as CSV (time_s, wind_speed_m_s).",
)
def wind(
    mean_m_s: float,
    turbulence_class: str,
    duration: float,
    dt: float,
    seed: int,
    read_path: pathlib.Path | None,
    csv_path: pathlib.Path | None,
) -> None:
    """Synthesise a seeded Kaimal record (or read a wind file) and print its statistics."""
    from turbo.plant import WindSeries

    try:
        if read_path is not None:
            suffix = read_path.suffix.lower()
            readers = {
                ".bts": WindSeries.from_turbsim,
                ".hh": WindSeries.from_uniform_wind,
                ".wnd": WindSeries.from_uniform_wind,
                ".csv": WindSeries.from_csv,
            }
            if suffix not in readers:
                raise click.BadParameter(f"unknown wind file type {suffix!r} (.bts, .hh, .wnd, .csv)")
            series = readers[suffix](read_path)
            what = str(read_path)
        else:
            series = WindSeries.kaimal(
                mean_m_s=mean_m_s, turbulence_class=turbulence_class, duration_s=duration, dt_s=dt, seed=seed
            )
            what = f"Kaimal class {turbulence_class}, {mean_m_s} m/s, {duration} s, seed {seed}"
    except TurboError as e:
        _fail_on_input(e)
    u = np.asarray(series.speed)
    click.echo(what)
    click.echo(
        f"  samples {u.size}, mean {u.mean():.3f} m/s, std {u.std():.3f} m/s, TI {u.std() / u.mean():.3f}"
    )
    click.echo(f"  min {u.min():.2f} m/s, max {u.max():.2f} m/s")
    if csv_path is not None:
        t = np.asarray(series.time)
        np.savetxt(
            csv_path, np.column_stack([t, u]), delimiter=",", header="time_s,wind_speed_m_s", comments=""
        )
        click.echo(f"  wrote {csv_path}")


@main.command()
@OUT_OPTION
def report(out_dir: pathlib.Path) -> None:
    """Rebuild tables, figures and REPORT.md from a finished `turbo reproduce` folder."""
    from turbo.experiments.report import load_results, write_report

    try:
        cfgs, results = load_results(out_dir)
        path = write_report(out_dir, cfgs, results)
    except (TurboError, FileNotFoundError) as e:
        _fail_on_input(
            f"{e} (a folder written before the summary columns took their units: run `turbo "
            f"reproduce --out {out_dir}` on it again, which reuses its step logs)"
            if "summaries lack columns" in str(e)
            else e
        )
    click.echo(f"wrote {path}")


if __name__ == "__main__":
    main()
