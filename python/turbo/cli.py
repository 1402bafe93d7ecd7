"""The `turbo` command line (reference: docs/cli.md).

Exit codes: 0 on success; 2 on bad input (an option, a config, a file), with a one-line
``error:`` message that names it; 1 when a run fails; 130 on Ctrl-C. ``-q`` hides progress bars
and status lines, ``-v`` also shows the warnings of the libraries turbo uses, ``-vv`` the
traceback of an error.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import os
import pathlib
import sys
import tempfile
import time
import traceback
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, NoReturn, TypeVar, cast

import click
import numpy as np
import polars as pl

from turbo import __version__
from turbo.atomic_io import output_folder, write_atomic, write_path_atomic
from turbo.errors import ConfigError, ShortWindWarning, TurboError
from turbo.experiments.config import MAX_EPISODES, SHIPPED

if TYPE_CHECKING:
    from turbo.experiments.config import ExperimentConfig
    from turbo.plant import WindSeries

# CCBlade's optimum on the same blade and polars (WISDEM 4.2.9, measured;
# tests/data/ccblade_nrel5mw_axisym_surface.csv).
CCBLADE_CP_MAX, CCBLADE_TSR = 0.4780, 7.5

F = TypeVar("F", bound=Callable[..., Any])
PACKAGE_DIR = pathlib.Path(__file__).resolve().parent

# ----------------------------------------------------------------------------------------------
# parameter types


#: Seeds: what every seed of the CLI accepts.
SEED = click.IntRange(0, 2**32 - 1)
#: The most pool workers `reproduce` starts (a larger --workers is a usage error, not an
#: OverflowError from the pool).
MAX_WORKERS = 1024
#: The largest wind speed the CLI accepts, m/s (above any turbine's survival speed).
MAX_WIND_M_S = 70.0


class FiniteFloat(click.FloatRange):
    """A float in a range that is neither NaN nor infinite."""

    name = "finite float"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{rv} is not a finite number.", param, ctx)
        return rv

    def _describe_range(self) -> str:
        return "finite" if self.min is None and self.max is None else super()._describe_range()


WIND_SPEED = FiniteFloat(0.0, MAX_WIND_M_S, min_open=True)


class OutDir(click.Path):
    """A folder to write into; `TurboCommand` creates it (with its parents) when the command's
    options have all parsed."""

    def __init__(self) -> None:
        super().__init__(file_okay=False, path_type=pathlib.Path)

    def folder(self, value: pathlib.Path) -> pathlib.Path:
        return value


class OutFile(OutDir):
    """A file to write; `TurboCommand` creates its folder."""

    def __init__(self) -> None:
        click.Path.__init__(self, dir_okay=False, path_type=pathlib.Path)

    def folder(self, value: pathlib.Path) -> pathlib.Path:
        return value.parent


def _create(folder: pathlib.Path, param: click.Parameter, ctx: click.Context) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise click.BadParameter(
            f"cannot create the folder {str(folder)!r}: {e.strerror or e}", ctx, param
        ) from e
    if not os.access(folder, os.W_OK):
        raise click.BadParameter(f"the folder {str(folder)!r} is not writable", ctx, param)


IN_FILE = click.Path(exists=True, dir_okay=False, path_type=pathlib.Path)


class SharedOption(click.Option):
    """An option that means the same in every command that takes it: its help is written once,
    in one decorator (the help test allows a help string on several options only for these)."""


def shared_option(*decls: str, **attrs: Any) -> Callable[[F], F]:
    return click.option(*decls, cls=SharedOption, **attrs)


# ----------------------------------------------------------------------------------------------
# output, verbosity and errors


@dataclasses.dataclass
class Output:
    """What a command prints: ``quiet`` hides progress and status, ``verbose`` adds detail."""

    quiet: bool = False
    verbose: int = 0

    def status(self, message: str) -> None:
        if not self.quiet:
            click.echo(message)

    def detail(self, message: str) -> None:
        if self.verbose:
            click.echo(message, err=True)

    @property
    def progress(self) -> bool:
        """Progress bars: on a terminal, unless quiet."""
        return not self.quiet and sys.stderr.isatty()


def output(ctx: click.Context | None = None) -> Output:
    root = (ctx or click.get_current_context()).find_root()
    if not isinstance(root.obj, Output):
        root.obj = Output()
    return root.obj


def _set_quiet(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    out = output(ctx)
    out.quiet |= value
    if out.quiet and out.verbose:
        raise click.BadParameter("--quiet and --verbose exclude each other", ctx, param)


def _set_verbose(ctx: click.Context, param: click.Parameter, value: int) -> None:
    out = output(ctx)
    out.verbose += value
    if out.quiet and out.verbose:
        raise click.BadParameter("--quiet and --verbose exclude each other", ctx, param)


def verbosity(f: F) -> F:
    """``-q/--quiet`` and ``-v/--verbose``, accepted before or after the command's name."""
    f = shared_option(
        "-v",
        "--verbose",
        count=True,
        expose_value=False,
        callback=_set_verbose,
        help="More detail: -v shows library warnings and the settings as run, -vv error tracebacks.",
    )(f)
    return shared_option(
        "-q",
        "--quiet",
        is_flag=True,
        expose_value=False,
        callback=_set_quiet,
        help="No progress bars or status lines: only results and errors.",
    )(f)


@contextlib.contextmanager
def _warning_policy(out: Output) -> Iterator[None]:
    """Warnings from turbo print as one ``warning:`` line; those of other libraries, which a user
    cannot act on, only with ``-v``."""

    def show(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: Any = None,
        line: str | None = None,
    ) -> None:
        ours = category.__module__.startswith("turbo") or pathlib.Path(filename).resolve().is_relative_to(
            PACKAGE_DIR
        )
        if ours:
            click.echo(f"warning: {message}", err=True)
        elif out.verbose:
            click.echo(f"warning: {category.__name__}: {message} ({filename}:{lineno})", err=True)

    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = show
        yield


class RunFailed(click.ClickException):
    """A run that started and failed (exit 1): not an input error."""

    exit_code = 1


def _one_line(text: str) -> str:
    return " ".join(text.split())


class TurboCommand(click.Command):
    """A command that creates the folders of its output options (`OutDir`, `OutFile`) once all
    its options have parsed, so that a bad option leaves nothing behind."""

    def invoke(self, ctx: click.Context) -> Any:
        for param in self.params:
            value = ctx.params.get(param.name or "")
            if isinstance(param.type, OutDir) and value is not None:
                _create(param.type.folder(pathlib.Path(value)), param, ctx)
        return super().invoke(ctx)


# click >= 8.2 raises it for a group called without a command: its message is the help.
_NO_ARGS_IS_HELP: Any = getattr(click.exceptions, "NoArgsIsHelpError", ())


class TurboGroup(click.Group):
    """The ``turbo`` group: every error ends in one ``error:`` line (no traceback unless -vv),
    exit 2 for input errors (click's usage errors and every `TurboError`), 1 for a failed run."""

    command_class = TurboCommand
    group_class = type

    def main(
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        out = extra.setdefault("obj", Output())
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except _NO_ARGS_IS_HELP as e:
            click.echo(e.format_message(), err=True)
            sys.exit(e.exit_code)
        except click.UsageError as e:
            hint = f" (see '{e.ctx.command_path} --help')" if e.ctx is not None else ""
            _fail(e, f"{e.format_message()}{hint}", e.exit_code, out)
        except click.ClickException as e:
            _fail(e, e.format_message(), e.exit_code, out)
        except TurboError as e:
            _fail(e, str(e), 2, out)
        except click.Abort as e:
            _fail(e, "interrupted", 130, out)
        sys.exit(rv if isinstance(rv, int) else 0)


def _fail(e: BaseException, message: str, code: int, out: Any) -> NoReturn:
    if isinstance(out, Output) and out.verbose >= 2:
        traceback.print_exception(e)
    click.echo(f"error: {_one_line(message)}", err=True)
    sys.exit(code)


def _holds_out(command: F) -> F:
    """Runs ``command`` holding its ``--out`` folder (`turbo.atomic_io.output_folder`): a second
    process on the same folder fails with `OutputLockedError` (exit 2), and stale temporary files
    of an earlier killed run are removed."""

    @functools.wraps(command)
    def run(*args: Any, out_dir: pathlib.Path, **kwargs: Any) -> Any:
        with output_folder(out_dir):
            return command(*args, out_dir=out_dir, **kwargs)

    return cast(F, run)


@click.group(cls=TurboGroup)
@click.version_option(__version__, prog_name="turbo")
@verbosity
@click.pass_context
def main(ctx: click.Context) -> None:
    """turbo: a wind-turbine control laboratory."""
    ctx.with_resource(_warning_policy(output(ctx)))


# ----------------------------------------------------------------------------------------------
# options shared by several commands

QUICK_OPTION = shared_option(
    "--quick",
    is_flag=True,
    help="Use the config's [quick] table: fewer seeds and episodes (minutes, not half an hour).",
)
CONFIG_OPTION = shared_option(
    "--config",
    "config",
    default=None,
    help=f"Experiment config: a shipped name ({', '.join(SHIPPED)}) or the path of an edited copy "
    "(TOML; `turbo config case_a` prints one) [default: case_a].",
)
CASE_OPTION = shared_option(
    "--case",
    type=click.Choice(["A", "B"]),
    default=None,
    help="Shortcut for the shipped configs: A is --config case_a, B is --config case_b.",
)
AERO_OPTION = shared_option(
    "--aero",
    type=click.Choice(["surface", "bem"]),
    default=None,
    help="The aerodynamics: surface (the Cp/Ct lookup) or bem (every blade at its azimuth; on the "
    "structural plant with a .bts, every node in the full field) [default: the config's].",
)
INITIAL_STATE_OPTION = shared_option(
    "--initial-state",
    "initial_state",
    type=click.Choice(["trim", "deck"]),
    default=None,
    help="Where episodes start: trim (the baseline's steady state at the episode's first wind) "
    "or deck (the --turbine deck's ElastoDyn initial conditions: rotor speed, pitch, tower-top "
    "deflections, as OpenFAST starts) [default: the config's, trim].",
)
PLANT_OPTION = shared_option(
    "--plant",
    type=click.Choice(["rigid", "structural"]),
    default=None,
    help="The plant: rigid (the 1-DOF drivetrain, the seed's) or structural (tower fore-aft and "
    "side-side modes and drivetrain torsion, with their loads; docs/structure.md) [default: the "
    "config's, rigid].",
)


def BACKEND_OPTIONS(command: F) -> F:  # noqa: N802 - a decorator, named like the options above
    """``--backend``, ``--workers`` and ``--ray-address``: where a command's independent runs go."""
    for option in reversed(
        [
            shared_option(
                "--backend",
                type=click.Choice(["process", "ray", "serial"]),
                default="process",
                show_default=True,
                help="Where independent runs go: a local process pool, Ray (local, or --ray-address), or "
                "this process.",
            ),
            shared_option(
                "--workers",
                type=click.IntRange(min=1, max=MAX_WORKERS),
                default=None,
                help=f"Process-pool size, 1 to {MAX_WORKERS} [default: the number of CPUs].",
            ),
            shared_option(
                "--ray-address",
                default=None,
                help="Ray cluster address (backend ray); a local Ray by default.",
            ),
        ]
    ):
        command = option(command)
    return command


RESUMABLE_OUT = shared_option(
    "--out",
    "out_dir",
    type=OutDir(),
    default="out",
    show_default=True,
    help="Results folder (created if missing). Finished work in it is reused: a rerun resumes.",
)
FORMAT_OPTION = shared_option(
    "--format",
    "fmt",
    type=click.Choice(["png", "svg", "pdf"]),
    default=None,
    help="Figure format [default: the suffix of --out, else png].",
)
POLAR_FIT_OPTION = shared_option(
    "--polar-fit",
    type=click.Choice(["smoothing", "cubic", "linear"]),
    default="smoothing",
    show_default=True,
    help="Airfoil polar fit; 'smoothing' reproduces CCBlade.",
)
SURFACE_WIND_OPTION = shared_option(
    "--wind-speed",
    "wind_speed_m_s",
    type=WIND_SPEED,
    default=10.5,
    show_default=True,
    help="Wind speed of the surface, m/s.",
)
TSR_STEP_OPTION = shared_option(
    "--tsr-step",
    type=FiniteFloat(0.05, 12.0),
    default=0.5,
    show_default=True,
    help="Tip-speed-ratio step over 2..14.",
)
PITCH_STEP_OPTION = shared_option(
    "--pitch-step",
    "pitch_step_deg",
    type=FiniteFloat(0.05, 26.0),
    default=1.0,
    show_default=True,
    help="Pitch step over -2..24 deg, in deg.",
)


def surface_grid(f: F) -> F:
    for option in (PITCH_STEP_OPTION, TSR_STEP_OPTION, SURFACE_WIND_OPTION, POLAR_FIT_OPTION):
        f = option(f)
    return f


WIND_MEAN_OPTION = shared_option(
    "--mean",
    "--wind-mean",
    "mean_m_s",
    type=WIND_SPEED,
    default=10.5,
    show_default=True,
    help="Mean wind speed of the synthesised record, m/s.",
)
CLASS_OPTION = shared_option(
    "--class",
    "--turbulence-class",
    "turbulence_class",
    type=click.Choice(["A", "B", "C"]),
    default="B",
    show_default=True,
    help="IEC 61400-1 turbulence class (reference intensity 0.16, 0.14, 0.12); with --read, "
    "that of the Kaimal spectrum drawn for comparison.",
)
DURATION_OPTION = shared_option(
    "--duration",
    "duration_s",
    type=FiniteFloat(0.0, min_open=True),
    default=100.0,
    show_default=True,
    help="Length of the synthesised record, s.",
)
DT_OPTION = shared_option(
    "--dt",
    "dt_s",
    type=FiniteFloat(0.0, min_open=True),
    default=0.025,
    show_default=True,
    help="Time step of the synthesised record, s.",
)
WIND_SEED_OPTION = shared_option(
    "--seed", type=SEED, default=0, show_default=True, help="Seed of the synthesised record."
)
READ_WIND_OPTION = shared_option(
    "--read",
    "read_path",
    type=IN_FILE,
    default=None,
    help="Read this wind file (.bts: its hub point, timed as OpenFAST's InflowWind plays it; .hh/.wnd, "
    ".csv) instead of synthesising a record.",
)


def wind_source(f: F) -> F:
    for option in (
        READ_WIND_OPTION,
        WIND_SEED_OPTION,
        DT_OPTION,
        DURATION_OPTION,
        CLASS_OPTION,
        WIND_MEAN_OPTION,
    ):
        f = option(f)
    return f


# ----------------------------------------------------------------------------------------------
# helpers


def _config(config: str | None, case: str | None, quick: bool) -> ExperimentConfig:
    """The experiment config of ``--config`` / ``--case`` (``--quick`` applied)."""
    from turbo.experiments.config import load_config

    if config is not None and case is not None:
        raise click.UsageError("give --config or --case, not both")
    name = config if config is not None else f"case_{(case or 'A').lower()}"
    try:
        cfg = load_config(name)
    except TurboError as e:
        raise click.BadParameter(str(e), param_hint="'--config'") from e
    return cfg.quick() if quick else cfg


#: Wind-file readers by suffix.
WIND_SUFFIXES = (".bts", ".hh", ".wnd", ".csv")


def measurement_settling_s(dt_s: float) -> float:
    """The 2 % settling time of the envs' wind filter (`turbo.plant.lowpass`'s, the seed's
    Butterworth) at step ``dt_s``, from its step response, s."""
    from turbo.plant import lowpass

    step = lowpass(np.ones(round(60.0 / dt_s)), fs_hz=1.0 / dt_s)
    off = np.nonzero(np.abs(step - 1.0) > 0.02)[0]
    return float((off[-1] + 1) * dt_s) if off.size else 0.0


def read_wind(path: pathlib.Path, option: str, *, rotor_radius_m: float | None = None) -> WindSeries:
    """A wind file by its suffix (`WIND_SUFFIXES`); a bad suffix names ``option``. A ``.bts``
    full field is timed as InflowWind plays it and, with ``rotor_radius_m``, reduced to the
    rotor-effective wind (the root mean square over its grid points within the rotor disc),
    else to the hub point."""
    from turbo.plant import WindSeries

    readers = {
        ".bts": lambda p: WindSeries.from_turbsim(p, disc_radius_m=rotor_radius_m),
        ".hh": WindSeries.from_uniform_wind,
        ".wnd": WindSeries.from_uniform_wind,
        ".csv": WindSeries.from_csv,
    }
    suffix = path.suffix.lower()
    if suffix not in readers:
        raise click.BadParameter(
            f"unknown wind file type {suffix!r} of {str(path)!r} ({', '.join(WIND_SUFFIXES)})",
            param_hint=f"'{option}'",
        )
    return readers[suffix](path)


def _synthesised(
    mean_m_s: float, turbulence_class: str, duration_s: float, dt_s: float, seed: int
) -> WindSeries:
    from turbo.plant import WindSeries

    return WindSeries.kaimal(
        mean_m_s=mean_m_s, turbulence_class=turbulence_class, duration_s=duration_s, dt_s=dt_s, seed=seed
    )


def _figure_path(
    out: pathlib.Path | None, default: pathlib.Path, fmt: str | None
) -> tuple[pathlib.Path, str]:
    """Where a figure goes and in which format: ``--format``, else ``--out``'s suffix, else png."""
    from turbo.plots import FORMATS

    if out is None:
        fmt = fmt or "png"
        return default.with_suffix(f".{fmt}"), fmt
    suffix = out.suffix.lower().lstrip(".")
    if fmt is not None and suffix in FORMATS and suffix != fmt:
        raise click.BadParameter(
            f"--out {str(out)!r} does not end in .{fmt} (--format {fmt})", param_hint="'--out'"
        )
    return out, fmt or (suffix if suffix in FORMATS else "png")


def _save(fig: Any, path: pathlib.Path, fmt: str | None = None) -> pathlib.Path:
    from turbo.plots import save

    return save(fig, path, format=cast(Any, fmt))


def _surface(polar_fit: str, wind_speed_m_s: float, tsr_step: float, pitch_step_deg: float) -> Any:
    from turbo.bem import Rotor

    rotor = Rotor.nrel5mw(polar_fit=polar_fit)
    tsr = np.arange(2.0, 14.0 + 1e-9, tsr_step)
    pitch = np.arange(-2.0, 24.0 + 1e-9, pitch_step_deg)
    return rotor.surface(tsr, pitch, wind_speed_m_s=wind_speed_m_s)


def _wind_figure(series: WindSeries, turbulence_class: str, title: str) -> Any:
    """The record and its spectrum against IEC 61400-1's Kaimal spectrum of the same mean and
    class (at the built-in hub height)."""
    from turbo import plots
    from turbo.plant import kaimal_psd

    t, u = np.asarray(series.time), np.asarray(series.speed)
    if t.size < 4:
        raise click.BadParameter(f"the record has {t.size} samples; a spectrum needs at least 4")
    dt = float(np.median(np.diff(t)))
    f, _ = plots.wind_psd(u, dt)
    psd = kaimal_psd(f, mean_m_s=float(np.mean(u)), turbulence_class=turbulence_class)
    return plots.wind_record(
        t, u, reference=(f, psd), reference_label=f"Kaimal, IEC class {turbulence_class}", title=title
    )


# ----------------------------------------------------------------------------------------------
# surface


@main.command()
@click.option(
    "--out",
    "out_dir",
    type=OutDir(),
    default="out",
    show_default=True,
    help="Folder for the table Cp_Ct_Cq.NREL5MW.txt (created if missing; the table is replaced).",
)
@surface_grid
@click.option(
    "--plot",
    "plot_path",
    type=OutFile(),
    default=None,
    help="Also draw the Cp and Ct contours (as `turbo plot surface`) to this file; its suffix "
    "(.png, .svg, .pdf) picks the format.",
)
@_holds_out
@verbosity
def surface(
    out_dir: pathlib.Path,
    polar_fit: str,
    wind_speed_m_s: float,
    tsr_step: float,
    pitch_step_deg: float,
    plot_path: pathlib.Path | None,
) -> None:
    """Compute the NREL 5-MW Cp/Ct/Cq surface, print a summary and save it in ROSCO's format."""
    from turbo.analysis.tables import SEED_CP_MAX, SEED_LAMBDA_STAR

    out = output()
    t0 = time.perf_counter()
    surf = _surface(polar_fit, wind_speed_m_s, tsr_step, pitch_step_deg)
    elapsed = time.perf_counter() - t0
    path = out_dir / "Cp_Ct_Cq.NREL5MW.txt"
    write_path_atomic(path, lambda tmp: surf.save(tmp, turbine_name="NREL-5MW"))
    tsr, pitch = surf.tsr, surf.pitch_deg
    cp_max, tsr_opt, pitch_opt = surf.cp_max
    click.echo(f"NREL 5-MW Cp/Ct/Cq surface ({polar_fit} polars, U = {wind_speed_m_s} m/s)")
    click.echo(
        f"  grid: {len(tsr)} tsr x {len(pitch)} pitch = {tsr.size * pitch.size} points in {elapsed * 1e3:.1f} ms"
    )
    click.echo(f"  Cp_max = {cp_max:.4f} at tsr = {tsr_opt:g}, pitch = {pitch_opt:g} deg")
    click.echo(f"  CCBlade (same blade, polars, options): {CCBLADE_CP_MAX:.4f} at tsr = {CCBLADE_TSR:g}")
    click.echo(f"  seed study (Schena et al. 2022):         {SEED_CP_MAX:.3f} at tsr = {SEED_LAMBDA_STAR:g}")
    click.echo(f"  Ct at Cp_max = {float(surf.ct_at(tsr_opt, pitch_opt)):.4f}")
    out.status(f"  wrote {path}")
    if plot_path is not None:
        from turbo.plots import cp_ct_contours

        out.status(f"  wrote {_save(cp_ct_contours(surf), plot_path)}")


# ----------------------------------------------------------------------------------------------
# reproduce, train, evaluate


@main.command()
@QUICK_OPTION
@click.option(
    "--seeds",
    "n_seeds",
    type=click.IntRange(min=1),
    default=None,
    help="Number of training seeds per experiment, >= 1 [default: the config's, 5].",
)
@RESUMABLE_OUT
@click.option(
    "--config",
    "configs",
    multiple=True,
    default=("case_a", "case_b"),
    show_default=True,
    help="The experiments to run: shipped config names or TOML paths; repeat for several.",
)
@BACKEND_OPTIONS
@click.option(
    "--turbine",
    "turbine_name",
    default=None,
    metavar="DECK_OR_NAME",
    help="Run the cases on this turbine: an OpenFAST deck's .fst or a built-in deck's name "
    "(NREL-5MW, IEA-15-240-RWT, BAR_10, NREL_2p8_127; the rosco extra), at the wind of its region "
    "2.5; results go to --out/<turbine> unless --out is given [default: each config's turbine, "
    "the built-in NREL 5-MW].",
)
@click.option(
    "--case-c/--no-case-c",
    "case_c",
    default=True,
    show_default=True,
    help="Also run case C (energy against lifetime fatigue: docs/campaign.md), on the built-in NREL 5-MW.",
)
@PLANT_OPTION
@verbosity
def reproduce(
    case_c: bool,
    quick: bool,
    n_seeds: int | None,
    out_dir: pathlib.Path,
    configs: tuple[str, ...],
    backend: str,
    workers: int | None,
    ray_address: str | None,
    turbine_name: str | None,
    plant: str | None,
) -> None:
    """Reproduce the seed study: train BO and DDPG on test cases A and B, evaluate every controller
    (ROSCO beside the PI where the rosco extra is installed) on held-out winds, run case C (energy
    against lifetime fatigue on a held-out DLC 1.2 campaign), and write tables, figures and
    REPORT.md into --out."""
    from turbo.experiments.report import write_report
    from turbo.experiments.reproduce import run_experiments

    out = output()
    cfgs = [_config(c, None, quick) for c in configs]
    if turbine_name is not None:
        turbine = _turbine_key(turbine_name)
        cfgs = [c.with_turbine(turbine) for c in cfgs]
    if n_seeds is not None:
        try:
            cfgs = [c.with_seeds(n_seeds) for c in cfgs]
        except ConfigError as e:
            raise click.BadParameter(str(e), param_hint="'--seeds'") from e
    if plant is not None:
        cfgs = [c.with_plant(plant) for c in cfgs]
    source = click.get_current_context().get_parameter_source("out_dir")
    turbines = sorted({_turbine_label(c.turbine) for c in cfgs if c.turbine is not None})
    if turbines and source is click.core.ParameterSource.DEFAULT:
        out_dir = out_dir / "+".join(turbines)  # never mixed with the 5-MW study in out/
    if plant == "structural" and source is click.core.ParameterSource.DEFAULT:
        out_dir = out_dir / "structural"  # nor with the rigid plant's
    with output_folder(out_dir):
        t0 = time.perf_counter()
        for cfg in cfgs:
            where = f" on {cfg.turbine}, mean wind {cfg.env['wind_mean_m_s']:.2f} m/s" if cfg.turbine else ""
            out.status(
                f"{cfg.title}{where}: {len(cfg.train_seeds)} training seeds, "
                f"{len(cfg.eval_seeds)} held-out winds"
            )
        with _runs_kept_in(out_dir):
            results = run_experiments(
                cfgs,
                out_dir,
                backend=backend,
                max_workers=workers,
                ray_address=ray_address,
                progress=out.progress,
            )
            sections: list[str] = []
            if case_c and turbine_name is not None:
                out.status("Case C left out: the structural plant it needs is the built-in NREL 5-MW's only")
            elif case_c:
                from turbo.experiments.case_c import CaseCSettings

                settings = CaseCSettings().quick() if quick else CaseCSettings()
                sections = _run_case_c(settings, out_dir / "case_c", backend, workers, ray_address)
        report = write_report(
            out_dir, cfgs, results, elapsed_s=time.perf_counter() - t0, quick=quick, sections=sections
        )
    out.status(f"wrote {report} ({time.perf_counter() - t0:.0f} s)")


@contextlib.contextmanager
def _runs_kept_in(out_dir: pathlib.Path) -> Iterator[None]:
    """A run that fails after it started is a `RunFailed` (exit 1) saying its finished runs are
    kept in ``out_dir``; a `ConfigError` stays an input error (exit 2)."""
    try:
        yield
    except ConfigError:
        raise
    except TurboError as e:
        raise RunFailed(f"a run failed: {e} (finished runs are kept in {out_dir}; rerun to resume)") from e


def _run_case_c(
    settings: Any, out_dir: pathlib.Path, backend: str, workers: int | None, ray_address: str | None
) -> list[str]:
    """Case C into ``out_dir``, stating its budget first: its report section."""
    from turbo.experiments.case_c import run_case_c
    from turbo.experiments.reproduce import rosco_installed

    out = output()
    c = settings.campaign
    out.status(
        f"Case C: {len(settings.train_seeds)} training seeds, load weights "
        f"{', '.join(f'{w:g}' for w in settings.load_weights)}, a held-out campaign of "
        f"{len(c.bin_centres_m_s())} bins x {c.seeds_per_bin} seeds x {c.duration_s:g} s ({c.aero})"
    )
    section: list[str] = run_case_c(
        settings,
        out_dir,
        rosco=rosco_installed(),
        backend=backend,
        workers=workers,
        ray_address=ray_address,
        progress=out.progress,
    )[3]
    return section


@main.command("case-c")
@click.option(
    "--quick", is_flag=True, help="Case C's quick variant: 2 training seeds, one load weight, short records."
)
@RESUMABLE_OUT
@click.option(
    "--train-seeds",
    type=click.IntRange(1, 1000),
    default=None,
    help="Training seeds per learned controller (0 .. N-1) [default: 10; --quick: 2].",
)
@click.option(
    "--load-weight",
    "load_weights",
    type=FiniteFloat(min=0.0),
    multiple=True,
    help="The tower-feedback law's weight on the fore-aft DEL against AEP, one Pareto point each "
    "(repeat) [default: 0.1, 0.3, 1; --quick: 0.3].",
)
@click.option(
    "--bo-evaluations",
    type=click.IntRange(2, 10_000),
    default=None,
    help="GP-LCB's budget per run [default: 20].",
)
@click.option(
    "--seeds-per-bin", type=click.IntRange(1, 1000), default=None, help="Held-out seeds per bin [default: 6]."
)
@click.option(
    "--agent",
    "agents",
    type=click.Choice(["ddpg", "td3"]),
    multiple=True,
    help="The RL agents to train (repeat) [default: both].",
)
@click.option(
    "--rl-episodes",
    type=click.IntRange(1, 100_000),
    default=None,
    help="Training episodes of 100 s per agent [default: 40].",
)
@BACKEND_OPTIONS
@_holds_out
@verbosity
def case_c_command(
    quick: bool,
    out_dir: pathlib.Path,
    train_seeds: int | None,
    load_weights: tuple[float, ...],
    bo_evaluations: int | None,
    seeds_per_bin: int | None,
    agents: tuple[str, ...],
    rl_episodes: int | None,
    backend: str,
    workers: int | None,
    ray_address: str | None,
) -> None:
    """Case C alone: the tower-feedback law tuned by BO, DDPG and TD3 trained on a fore-aft damage
    reward, the NREL baseline and ROSCO with its damper off and on, all judged on one held-out DLC
    1.2 campaign (AEP against lifetime DELs); writes case_c.md, case_c.png, points.parquet,
    goals.parquet and summary.json into --out."""
    from turbo.experiments.case_c import CaseCSettings

    base = CaseCSettings().quick() if quick else CaseCSettings()
    changes: dict[str, Any] = {}
    if train_seeds is not None:
        changes["train_seeds"] = tuple(range(train_seeds))
    if load_weights:
        changes["load_weights"] = tuple(load_weights)
    if bo_evaluations is not None:
        changes["bo_evaluations"] = bo_evaluations
        changes["bo_initial"] = min(base.bo_initial, bo_evaluations)
    if seeds_per_bin is not None:
        changes["campaign"] = dataclasses.replace(base.campaign, seeds_per_bin=seeds_per_bin)
    if agents:
        changes["agents"] = tuple(dict.fromkeys(agents))
    if rl_episodes is not None:
        changes["rl_episodes"] = rl_episodes
    t0 = time.perf_counter()
    with _runs_kept_in(out_dir):
        _run_case_c(dataclasses.replace(base, **changes), out_dir, backend, workers, ray_address)
    output().status(f"wrote {out_dir / 'case_c.md'} ({time.perf_counter() - t0:.0f} s)")


def _turbine_key(value: str) -> str:
    """``--turbine`` as a config's ``[env] turbine``: a built-in deck's name, or the absolute
    path of a ``.fst`` (checked by reading the deck once)."""
    from turbo.turbines import SHIPPED as DECKS

    _turbine(value)
    return value if value in DECKS else str(pathlib.Path(value).resolve())


def _turbine_label(turbine: str) -> str:
    """The folder name of a turbine: a built-in deck's name, or a ``.fst``'s stem."""
    from turbo.turbines import SHIPPED as DECKS

    return turbine if turbine in DECKS else pathlib.Path(turbine).stem


@main.command("config")
@click.argument("name", metavar="NAME", type=click.Choice(SHIPPED))
@verbosity
def config_command(name: str) -> None:
    """Print a shipped experiment config (TOML) to copy and edit:
    `turbo config case_a > my_case.toml`, then `turbo train bo --config my_case.toml`."""
    from turbo.experiments.config import CONFIG_DIR

    click.echo((CONFIG_DIR / f"{name}.toml").read_text(), nl=False)


@main.command()
@click.argument("agent", type=click.Choice(["bo", "ddpg"]))
@CONFIG_OPTION
@CASE_OPTION
@QUICK_OPTION
@click.option(
    "--seed",
    type=SEED,
    default=0,
    show_default=True,
    help="Training seed: picks the stream of training winds and the agent's random draws.",
)
@click.option(
    "--episodes",
    type=click.IntRange(min=1, max=MAX_EPISODES),
    default=None,
    help=f"Training episodes, 1 to {MAX_EPISODES} [default: the config's [bo] or [ddpg] budget].",
)
@RESUMABLE_OUT
@click.option(
    "--turbine",
    "turbine_name",
    default=None,
    metavar="DECK_OR_NAME",
    help="Train on this turbine (a deck's .fst or a built-in deck's name; the rosco extra), at the "
    "wind of its region 2.5, as `turbo reproduce --turbine` does; results go to "
    "--out/<turbine>/<name>/... unless --out is given [default: the config's turbine].",
)
@PLANT_OPTION
@_holds_out
@verbosity
def train(
    agent: str,
    config: str | None,
    case: str | None,
    quick: bool,
    seed: int,
    episodes: int | None,
    out_dir: pathlib.Path,
    turbine_name: str | None,
    plant: str | None,
) -> None:
    """Train one agent on one experiment config; results go to --out/<name>/<agent>/seed_<seed>
    (resumable), then the trained policy and the PI play the config's held-out winds."""
    from turbo.experiments.reproduce import evaluate_task
    from turbo.experiments.train import bo_gains, resolved_env, train_bo, train_ddpg

    out = output()
    cfg = _config(config, case, quick)
    if turbine_name is not None:
        cfg = cfg.with_turbine(_turbine_key(turbine_name))
        if click.get_current_context().get_parameter_source("out_dir") is click.core.ParameterSource.DEFAULT:
            out_dir = out_dir / _turbine_label(cfg.turbine or turbine_name)  # as reproduce lays it out
    if plant is not None:
        cfg = cfg.with_plant(plant)
        if plant == "structural" and click.get_current_context().get_parameter_source("out_dir") is (
            click.core.ParameterSource.DEFAULT
        ):
            out_dir = out_dir / "structural"
    env = resolved_env(cfg)
    out.detail(f"config {cfg.source}: [env] {env}")
    folder = out_dir / cfg.name / agent / f"seed_{seed}"
    if agent == "bo":
        n = episodes or cfg.bo.episodes
        hist = train_bo(
            env,
            train_seed=seed,
            episodes=n,
            bound=cfg.bo.bound,
            kappa=cfg.bo.kappa,
            n_initial=min(cfg.bo.n_initial, n),
            noise=cfg.bo.noise,
            warp=cfg.bo.warp,
            out_dir=folder,
            progress=out.progress,
        )
    else:
        try:
            import torch  # noqa: F401
        except ImportError as e:
            raise click.UsageError("ddpg needs torch: pip install 'turbo-wind[rl]'") from e
        ddpg = {**cfg.ddpg, **({"total_episodes": episodes} if episodes else {})}
        hist = train_ddpg(env, ddpg, train_seed=seed, out_dir=folder, progress=out.progress)
    winds = list(cfg.eval_seeds)
    if agent == "bo":
        kept = evaluate_task(
            env, "bo", winds, str(folder / "eval.parquet"), train_seed=seed, gains=bo_gains(folder)
        )
    else:
        kept = evaluate_task(
            env,
            "ddpg",
            winds,
            str(folder / "eval.parquet"),
            train_seed=seed,
            checkpoint=str(folder / "checkpoint.pt"),
        )
    pi = evaluate_task(env, "pi", winds, str(folder / "eval_pi.parquet"))
    ret, pi_ret = float(kept["total_reward"].mean()), float(pi["total_reward"].mean())  # type: ignore[arg-type]
    click.echo(
        f"{agent} on {cfg.name}, seed {seed}, {hist.height} training episodes: held-out return {ret:.1f} "
        f"against the PI's {pi_ret:.1f} (means over winds {winds[0]}..{winds[-1]}), mean power "
        f"{float(kept['mean_power_w'].mean()) / 1e6:.2f} MW, {int(kept['tripped'].sum())} of {len(winds)} "  # type: ignore[arg-type]
        f"episodes tripped"
    )
    out.status(f"wrote {folder}")


def _bo_gains(path: pathlib.Path) -> tuple[float, ...]:
    """The linear law's 4 gains from BO's ``best.json``, ``--checkpoint``'s error if it is not one."""
    from turbo.experiments.train import read_gains

    try:
        return tuple(read_gains(path, 4))
    except ConfigError as e:
        raise click.BadParameter(str(e), param_hint="'--checkpoint'") from e


#: `turbo evaluate`'s controllers -> the experiments' labels (``linear`` is ``bo``: the linear law).
CONTROLLERS = {
    "none": "none",
    "baseline": "baseline",
    "pi": "pi",
    "rosco": "rosco",
    "bo": "bo",
    "linear": "bo",
    "ddpg": "ddpg",
}
#: Summary columns that `turbo evaluate` prints, per case, between the return and the speed.
CASE_COLUMNS = {
    "A": ("mean_power_w", "mean_tsr", "capture_fraction"),
    "B": ("mean_power_w", "capture_fraction"),
}
#: Case B's load columns, per load set of r2 (`EnvSpec(loads=...)`).
LOAD_COLUMNS = {
    "thrust": ("mean_abs_fx_n", "max_thrust_n"),
    "blade": ("mean_abs_blade_fx_n", "mean_abs_blade_fy_n", "mean_abs_blade_fz_n"),
    "thrust_rate": ("mean_abs_fx_rate_n_s", "mean_abs_fx_n"),
    "tower_rate": ("mean_abs_tower_my_rate_nm_s",),
}
SPEED_COLUMNS = ("max_rotor_speed_rad_s", "time_above_rated_s", "tripped")


def printed_columns(case: str, loads: str, aero: str, plant: str = "rigid") -> list[str]:
    """The summary columns `turbo evaluate` prints for a case: its reward's terms (case B's loads
    included), the flapwise DEL with BEM aerodynamics, the tower-base and shaft DELs on the
    structural plant, and the speed constraint's."""
    from turbo.summary import STRUCTURAL_DELS

    cols = ["eval_seed", "total_reward", *CASE_COLUMNS[case]]
    if case == "B":
        cols += LOAD_COLUMNS[loads]
    if aero == "bem":
        cols.append("flap_del_nm")
    if plant == "structural":
        cols += STRUCTURAL_DELS
    return [*cols, *SPEED_COLUMNS]


@main.command()
@click.argument(
    "controllers", metavar="CONTROLLER...", nargs=-1, required=True, type=click.Choice(list(CONTROLLERS))
)
@CONFIG_OPTION
@CASE_OPTION
@QUICK_OPTION
@click.option(
    "--w",
    "gains",
    type=FiniteFloat(),
    nargs=4,
    default=None,
    help="Gains of the linear law, row-major (controller bo or linear; `turbo train bo` writes "
    "them to best.json).",
)
@click.option(
    "--checkpoint",
    "checkpoints",
    type=IN_FILE,
    multiple=True,
    help="A trained controller's file, by its suffix: DDPG's checkpoint.pt (controller ddpg), or "
    "BO's best.json (controller bo: its gains, instead of --w), as `turbo train` writes them; "
    "repeat for both.",
)
@click.option(
    "--seed",
    "seeds",
    type=SEED,
    multiple=True,
    help="Wind seed of an episode; repeat for several [default: the config's held-out winds]. "
    "With --wind, the seed of the measurement noise [default: the first held-out wind].",
)
@click.option(
    "--wind",
    "wind_path",
    type=IN_FILE,
    default=None,
    help="Play this wind file (.bts: timed as OpenFAST's InflowWind plays it; the structural plant's "
    "BEM meets the full field at its nodes, elsewhere the rotor-effective wind, the field's root mean "
    "square over the rotor disc, is played; .hh/.wnd, .csv) instead of turbulent winds; "
    "the episode lasts as long as the record.",
)
@click.option(
    "--wind-mean",
    "wind_mean_m_s",
    type=WIND_SPEED,
    default=None,
    help="Mean of the turbulent winds, m/s [default: the config's].",
)
@click.option(
    "--turbulence-class",
    type=click.Choice(["A", "B", "C"]),
    default=None,
    help="IEC 61400-1 class of the turbulent winds [default: the config's].",
)
@click.option(
    "--log",
    "log_path",
    type=OutFile(),
    default=None,
    help="Write the step log of every episode to this parquet file (replaced if present; "
    "`turbo plot episode` draws it), or with a .out suffix as OpenFAST ASCII outputs that pCrunch "
    "and openfast_io read (one file per episode: FILE_<controller>_<seed>.out for several).",
)
@click.option(
    "--turbine",
    "turbine_name",
    default=None,
    metavar="DECK_OR_NAME",
    help="Play on this turbine (a deck's .fst or a built-in deck's name; the rosco extra), at the "
    "wind of its region 2.5 unless --wind-mean is given [default: the config's].",
)
@PLANT_OPTION
@AERO_OPTION
@INITIAL_STATE_OPTION
@verbosity
def evaluate(
    controllers: tuple[str, ...],
    config: str | None,
    case: str | None,
    quick: bool,
    gains: tuple[float, ...] | None,
    checkpoints: tuple[pathlib.Path, ...],
    seeds: tuple[int, ...],
    wind_path: pathlib.Path | None,
    wind_mean_m_s: float | None,
    turbulence_class: str | None,
    log_path: pathlib.Path | None,
    turbine_name: str | None,
    plant: str | None,
    aero: str | None,
    initial_state: str | None,
) -> None:
    """Play controllers on an experiment's winds, or on a wind file, and print one summary row
    per controller and episode: the columns of the config's case (case B's loads included), all
    on the same winds. ``rosco`` is ROSCO's compiled controller on the turbine's DISCON.IN (the
    NREL-5MW deck's for the built-in 5-MW; the rosco extra)."""
    from turbo.atomic_io import write_parquet_atomic
    from turbo.experiments.config import env_spec
    from turbo.experiments.reproduce import evaluate_task
    from turbo.experiments.train import resolved_env

    out = output()
    controllers = tuple(dict.fromkeys(controllers))
    checkpoint = next((c for c in checkpoints if c.suffix != ".json"), None)
    for c in checkpoints:
        if c.suffix == ".json":
            gains = _bo_gains(c)
    if any(CONTROLLERS[c] == "bo" for c in controllers) and gains is None:
        raise click.UsageError("controller bo needs --w (the linear law's 4 gains) or --checkpoint best.json")
    if "ddpg" in controllers and checkpoint is None:
        raise click.UsageError("controller ddpg needs --checkpoint (its checkpoint.pt)")
    if wind_path is not None and (wind_mean_m_s is not None or turbulence_class is not None):
        raise click.UsageError("--wind-mean and --turbulence-class shape turbulent winds, not --wind")
    cfg = _config(config, case, quick)
    if turbine_name is not None:
        cfg = cfg.with_turbine(_turbine_key(turbine_name))
    if plant is not None:
        cfg = cfg.with_plant(plant)
    if initial_state == "deck" and turbine_name is None:
        raise click.UsageError("--initial-state deck starts from a deck's initial conditions: give --turbine")
    # Case B's reference loads come from the config's own winds, so that returns stay
    # comparable whatever wind is played.
    env = resolved_env(cfg)
    dt_s = env_spec(env).dt_s
    if wind_mean_m_s is not None:
        env["wind_mean_m_s"] = wind_mean_m_s
    if turbulence_class is not None:
        env["turbulence_class"] = turbulence_class
    if initial_state is not None:
        env["initial"] = initial_state
    if aero is not None:
        env["aero"] = aero
    what = f"{cfg.name} winds"
    if wind_path is not None:
        played = env_spec(env)
        # The structural plant's BEM meets the full field at its nodes; the record is then what
        # a hub anemometer reads (ServoDyn's record 27). Elsewhere the record is the rotor's wind.
        field_driven = played.plant == "structural" and played.aero == "bem"
        series = read_wind(wind_path, "--wind", rotor_radius_m=None if field_driven else played.radius_m)
        t = np.asarray(series.time)
        steps = int(math.floor(float(t[-1]) / dt_s + 1e-9))
        if steps < 1:
            raise click.BadParameter(
                f"{str(wind_path)!r} lasts {t[-1]:g} s, less than one step", param_hint="'--wind'"
            )
        env.update(wind=series, episode_steps=steps)
        what = f"{wind_path} ({steps} steps)"
        settling_s = measurement_settling_s(dt_s)
        if steps * dt_s < settling_s:
            warnings.warn(
                f"{wind_path} lasts {steps * dt_s:g} s ({steps} steps), less than the {settling_s:.1f} s "
                "the measurement filter takes to settle (2 %): its summary says little",
                ShortWindWarning,
                stacklevel=1,
            )
        seeds = seeds or (cfg.eval_seeds[0],)
    seeds = seeds or cfg.eval_seeds
    out.detail(f"config {cfg.source}: [env] {env}")
    spec = env_spec(env)
    # A file's episodes are labelled with its name: its `eval_seed` is the noise's seed only.
    label = [] if wind_path is None else [pl.lit(wind_path.name).alias("wind_file")]
    summaries, logs = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for controller in controllers:
            raw = pathlib.Path(tmp) / f"{controller}.parquet"
            summaries.append(
                evaluate_task(
                    env,
                    CONTROLLERS[controller],
                    list(seeds),
                    str(raw),
                    gains=gains,
                    checkpoint=None if checkpoint is None else str(checkpoint),
                ).with_columns(*label)
            )
            if log_path is not None:
                logs.append(pl.read_parquet(raw).with_columns(*label))
        if log_path is not None and log_path.suffix.lower() == ".out":
            written = _write_openfast_outs(
                pl.concat(logs, how="diagonal_relaxed"), log_path, spec.params.gearbox_ratio
            )
        elif log_path is not None:
            write_parquet_atomic(pl.concat(logs, how="diagonal_relaxed"), log_path)
            written = [log_path]
    summary = pl.concat(summaries, how="diagonal_relaxed")
    cols = summary.columns if out.verbose else printed_columns(cfg.case, spec.loads, spec.aero, spec.plant)
    if len(controllers) > 1 or wind_path is not None:
        lead = [*(["controller"] if len(controllers) > 1 else []), *(["wind_file"] if label else [])]
        cols = list(dict.fromkeys([*lead, *cols]))
    out.status(
        f"{', '.join(controllers)} on {what}, {len(seeds)} episode{'s' if len(seeds) != 1 else ''} each:"
    )
    with pl.Config(tbl_cols=-1, tbl_width_chars=250, tbl_hide_dataframe_shape=True):
        click.echo(summary.select(cols))
    if log_path is not None:
        out.status(f"wrote {', '.join(map(str, written))}")


def _write_openfast_outs(log: pl.DataFrame, path: pathlib.Path, gearbox_ratio: float) -> list[pathlib.Path]:
    """Each episode of ``log`` as an OpenFAST ASCII output: ``path`` for one episode, else
    ``<stem>_<controller>_<eval_seed>.out`` beside it."""
    from turbo.openfast_out import write_out

    episodes = list(log.group_by(["controller", "eval_seed"], maintain_order=True))
    if len(episodes) == 1:
        return [write_out(log, path, gearbox_ratio=gearbox_ratio)]
    return [
        write_out(ep, path.with_name(f"{path.stem}_{c}_{seed}.out"), gearbox_ratio=gearbox_ratio)
        for (c, seed), ep in episodes
    ]


# ----------------------------------------------------------------------------------------------
# campaign


@main.command()
@click.option(
    "--controller",
    "controllers",
    type=click.Choice(["pi", "baseline", "rosco", "rosco-damper", "bo", "tower-feedback", "ddpg", "td3"]),
    multiple=True,
    required=True,
    help="A controller to play (repeat for several): the seed's PI, the NREL baseline, ROSCO with "
    "its tower damper off or on (the rosco extra), the linear law or the tower-feedback law with "
    "--w, DDPG or TD3 with --checkpoint.",
)
@click.option(
    "--turbine",
    "turbine_name",
    default=None,
    metavar="DECK_OR_NAME",
    help="The turbine (a deck's .fst or a built-in deck's name; the rosco extra) [default: the "
    "built-in NREL 5-MW].",
)
@RESUMABLE_OUT
@click.option(
    "--aero",
    type=click.Choice(["surface", "bem"]),
    default="surface",
    show_default=True,
    help="The aerodynamics: the Cp/Ct surface on the rotor-effective wind, or BEM (every blade; on "
    "--wind-dir's full fields, every node where it is).",
)
@click.option(
    "--wind-dir",
    type=click.Path(file_okay=False, path_type=pathlib.Path),
    default=None,
    help="Play TurbSim full fields from this folder, turb_<bin>ms_seed<k>.bts (k = 1 .. "
    "--seeds-per-bin) [default: turbo's own Kaimal records; with --turbsim, --out/wind].",
)
@click.option(
    "--turbsim",
    type=IN_FILE,
    default=None,
    help="The TurbSim executable: make the --wind-dir boxes that are missing with it first (IEC "
    "NTM, shear 0.2, 13 x 13 points over 1.15 rotor diameters, 20 Hz).",
)
@click.option(
    "--seeds-per-bin",
    type=click.IntRange(1, 1000),
    default=6,
    show_default=True,
    help="Turbulent seeds per wind bin.",
)
@click.option(
    "--bin-width",
    "bin_width_m_s",
    type=FiniteFloat(min=0.1, max=30.0),
    default=2.0,
    show_default=True,
    help="The wind bins' width, m/s: bins centred from cut-in plus half a width to cut-out.",
)
@click.option(
    "--duration",
    "duration_s",
    type=FiniteFloat(min=1.0, max=36_000.0),
    default=600.0,
    show_default=True,
    help="Each record, s.",
)
@click.option(
    "--transient",
    "transient_s",
    type=FiniteFloat(min=0.0, max=3600.0),
    default=30.0,
    show_default=True,
    help="The start each statistic leaves out, s.",
)
@click.option(
    "--turbulence-category",
    type=click.Choice(["A", "B", "C"]),
    default="B",
    show_default=True,
    help="IEC turbulence category (I_ref 0.16, 0.14, 0.12).",
)
@click.option(
    "--wind-class",
    type=click.Choice(["I", "II", "III"]),
    default="I",
    show_default=True,
    help="IEC wind class (annual mean 10, 8.5, 7.5 m/s): the Weibull's mean.",
)
@click.option(
    "--weibull-scale",
    "weibull_scale_m_s",
    type=FiniteFloat(min=0.1, max=MAX_WIND_M_S),
    default=None,
    help="Weibull A, m/s [default: from the wind class's mean].",
)
@click.option(
    "--weibull-shape", type=FiniteFloat(min=0.1, max=20.0), default=2.0, show_default=True, help="Weibull k."
)
@click.option(
    "--lifetime",
    "lifetime_years",
    type=FiniteFloat(min=0.01, max=1000.0),
    default=20.0,
    show_default=True,
    help="The life the lifetime DELs are for, years.",
)
@click.option(
    "--availability",
    type=FiniteFloat(min=0.001, max=1.0),
    default=1.0,
    show_default=True,
    help="The fraction of the life in production.",
)
@click.option(
    "--w",
    "gains",
    type=FiniteFloat(),
    nargs=4,
    default=None,
    help="Gains of the linear law (controller bo), or the tower-feedback law's k_v, k_a, corner "
    "rad/s and limit rad (controller tower-feedback).",
)
@click.option(
    "--checkpoint",
    type=click.Path(exists=True, path_type=pathlib.Path),
    default=None,
    help="DDPG's checkpoint.pt (controller ddpg) or a TD3 run's folder (controller td3).",
)
@BACKEND_OPTIONS
@click.option("--quick", is_flag=True, help="2 seeds of 120 s per bin: a check of the set-up.")
@_holds_out
@verbosity
def campaign(
    controllers: tuple[str, ...],
    turbine_name: str | None,
    out_dir: pathlib.Path,
    aero: str,
    wind_dir: pathlib.Path | None,
    turbsim: pathlib.Path | None,
    seeds_per_bin: int,
    bin_width_m_s: float,
    duration_s: float,
    transient_s: float,
    turbulence_category: str,
    wind_class: str,
    weibull_scale_m_s: float | None,
    weibull_shape: float,
    lifetime_years: float,
    availability: float,
    gains: tuple[float, ...] | None,
    checkpoint: pathlib.Path | None,
    backend: str,
    workers: int | None,
    ray_address: str | None,
    quick: bool,
) -> None:
    """An IEC 61400-1 DLC 1.2 campaign on the structural plant: AEP against lifetime DELs.

    Every controller plays the same turbulent winds, in bins from cut-in to cut-out, several seeds
    each, weighted by a Weibull distribution (docs/campaign.md). Writes runs.parquet, bins.parquet,
    summary.json and campaign.png to --out; --quick plays 2 seeds of 120 s per bin.
    """
    from turbo.experiments.campaign import CampaignSettings, run_campaign

    out = output()
    if quick:
        seeds_per_bin, duration_s, transient_s = 2, 120.0, min(transient_s, 20.0)
    if turbsim is not None and wind_dir is None:
        wind_dir = out_dir / "wind"
    if wind_dir is not None and turbsim is None and not wind_dir.is_dir():
        raise click.BadParameter(f"no such folder {str(wind_dir)!r}", param_hint="'--wind-dir'")
    settings = CampaignSettings(
        turbine=None if turbine_name is None else _turbine_key(turbine_name),
        bin_width_m_s=bin_width_m_s,
        seeds_per_bin=seeds_per_bin,
        duration_s=duration_s,
        transient_s=transient_s,
        turbulence_category=turbulence_category,
        wind_class=wind_class,
        weibull_scale_m_s=weibull_scale_m_s,
        weibull_shape=weibull_shape,
        aero=aero,
        wind_dir=None if wind_dir is None else str(wind_dir.resolve()),
        lifetime_years=lifetime_years,
        availability=availability,
    )
    table, summary = run_campaign(
        settings,
        list(controllers),
        out_dir,
        backend=backend,
        workers=workers,
        ray_address=ray_address,
        gains=None if gains is None else list(gains),
        checkpoint=None if checkpoint is None else str(checkpoint),
        turbsim=None if turbsim is None else str(turbsim.resolve()),
        progress=out.progress,
    )
    bins = summary["bins_m_s"]
    runs = len(controllers) * len(bins) * settings.seeds_per_bin
    out.status(
        f"DLC 1.2: {len(bins)} bins ({bins[0]:g}..{bins[-1]:g} m/s) x {settings.seeds_per_bin} seeds x "
        f"{settings.duration_s:g} s, {len(controllers)} controller(s): {runs} runs in {summary['wall_s']:.1f} s"
    )
    if "turbsim_wall_s" in summary:
        out.status(f"TurbSim made the missing boxes in {summary['turbsim_wall_s']:.1f} s (not counted above)")
    out.status(f"wind: {summary['wind_model']}")
    with pl.Config(tbl_cols=-1, tbl_rows=-1, tbl_width_chars=250, tbl_hide_dataframe_shape=True):
        click.echo(pl.DataFrame([{"controller": c, **v} for c, v in summary["controllers"].items()]))
        if out.verbose:
            click.echo(table)
    out.status(f"wrote {out_dir / 'summary.json'}, bins.parquet, runs.parquet, campaign.png")


# ----------------------------------------------------------------------------------------------
# powercurve


def _turbine(value: str | None) -> Any:
    """``--turbine``: None (the built-in NREL 5-MW), a deck's ``.fst`` or a built-in deck's name."""
    if value is None:
        return None
    from turbo.errors import DeckError
    from turbo.turbines import SHIPPED as DECKS
    from turbo.turbines import resolve_turbine

    try:
        if pathlib.Path(value).is_file() or value in DECKS:
            return resolve_turbine(value)
    except (DeckError, ImportError) as e:
        raise click.BadParameter(str(e), param_hint="'--turbine'") from e
    raise click.BadParameter(
        f"{value!r} is neither a file nor a built-in deck ({', '.join(DECKS)})", param_hint="'--turbine'"
    )


@main.command()
@click.option(
    "--turbine",
    "turbine_name",
    default=None,
    metavar="DECK_OR_NAME",
    help="An OpenFAST deck's .fst, or a built-in deck's name (NREL-5MW, IEA-15-240-RWT, BAR_10, "
    "NREL_2p8_127; the rosco extra) [default: the built-in NREL 5-MW].",
)
@click.option(
    "--wind-min",
    "wind_min_m_s",
    type=WIND_SPEED,
    default=3.0,
    show_default=True,
    help="First wind speed, m/s.",
)
@click.option(
    "--wind-max",
    "wind_max_m_s",
    type=WIND_SPEED,
    default=25.0,
    show_default=True,
    help="Last wind speed, m/s.",
)
@click.option(
    "--wind-step",
    "wind_step_m_s",
    type=FiniteFloat(0.01, 20.0),
    default=0.5,
    show_default=True,
    help="Wind speed step, m/s.",
)
@click.option(
    "--turbulence-class",
    "turbulence_classes",
    type=click.Choice(["A", "B", "C"]),
    multiple=True,
    help="Also play Kaimal turbulence of this IEC class at each wind (repeat for several); its "
    "mean winds must lie within the turbine's cut-in..cut-out.",
)
@click.option(
    "--seed",
    "seeds",
    type=SEED,
    multiple=True,
    default=(0,),
    show_default=True,
    help="Seeds of the turbulent episodes (repeat for several).",
)
@click.option(
    "--duration",
    "duration_s",
    type=FiniteFloat(1.0, 3600.0),
    default=120.0,
    show_default=True,
    help="Length of each episode, s.",
)
@click.option(
    "--average",
    "average_s",
    type=FiniteFloat(0.0, 3600.0, min_open=True),
    default=30.0,
    show_default=True,
    help="The averaged tail of each episode, s.",
)
@click.option(
    "--out",
    "out_dir",
    type=OutDir(),
    default="out",
    show_default=True,
    help="Folder for powercurve.parquet, powercurve.csv and the figure (created if missing).",
)
@FORMAT_OPTION
@_holds_out
@verbosity
def powercurve(
    turbine_name: str | None,
    wind_min_m_s: float,
    wind_max_m_s: float,
    wind_step_m_s: float,
    turbulence_classes: tuple[str, ...],
    seeds: tuple[int, ...],
    duration_s: float,
    average_s: float,
    out_dir: pathlib.Path,
    fmt: str | None,
) -> None:
    """The baseline's power curve in steady wind (and turbulent classes) across the operating
    range: a table (parquet, CSV) and a figure of power, rotor speed, pitch, torque, thrust, Cp
    and Ct against wind speed."""
    from turbo.analysis.steady_state import steady_state
    from turbo.atomic_io import write_parquet_atomic
    from turbo.experiments.power_curve import power_curve, wind_grid
    from turbo.plots import operating_curve

    out = output()
    if wind_min_m_s > wind_max_m_s:
        raise click.BadParameter(
            f"{wind_min_m_s:g} m/s is above --wind-max {wind_max_m_s:g} m/s", param_hint="'--wind-min'"
        )
    if average_s > duration_s:
        raise click.BadParameter(
            f"{average_s:g} s is longer than --duration {duration_s:g} s", param_hint="'--average'"
        )
    turbine = _turbine(turbine_name)
    name = "NREL 5-MW (built in)" if turbine is None else turbine.name
    winds = wind_grid(wind_min_m_s, wind_max_m_s, wind_step_m_s)
    total = len(winds) * (1 + len(turbulence_classes) * len(seeds))
    out.status(
        f"{name}: {len(winds)} winds {winds[0]:g}..{winds[-1]:g} m/s, {total} episodes of {duration_s:g} s"
    )
    with contextlib.ExitStack() as stack:
        advance = None
        if out.progress:
            bar = stack.enter_context(click.progressbar(length=total, label="powercurve", file=sys.stderr))
            advance = lambda _done: bar.update(1)  # noqa: E731
        curve = power_curve(
            turbine,
            winds_m_s=winds,
            turbulence_classes=turbulence_classes,
            seeds=seeds,
            duration_s=duration_s,
            average_s=average_s,
            progress=advance,
        )
    parquet, csv = out_dir / "powercurve.parquet", out_dir / "powercurve.csv"
    write_parquet_atomic(curve, parquet)
    write_atomic(csv, lambda f: curve.write_csv(f))
    if turbine is None:
        from turbo.bem import Rotor

        ideal = steady_state(Rotor.nrel5mw(), np.array(winds))
    else:
        ideal = steady_state(turbine.rotor, np.array(winds), params=turbine.params)
    figure, fmt = _figure_path(None, out_dir / "powercurve", fmt)
    _save(
        operating_curve(curve, title=f"{name}: power curve under the NREL baseline", ideal=ideal), figure, fmt
    )
    steady = curve.filter(pl.col("turbulence") == "steady")
    shown = steady.select(
        pl.col("wind_m_s"),
        (pl.col("power_w") / 1e6).round(3).alias("power_mw"),
        (pl.col("rotor_speed_rad_s") * 30 / math.pi).round(2).alias("rotor_rpm"),
        pl.col("pitch_deg").round(2),
        pl.col("cp").round(3),
        pl.col("ct").round(3),
        pl.col("tripped"),
    )
    with pl.Config(tbl_rows=-1, tbl_cols=-1, tbl_hide_dataframe_shape=True):
        click.echo(shown)
    for path in (parquet, csv, figure):
        out.status(f"wrote {path}")


# ----------------------------------------------------------------------------------------------
# wind, report


@main.command()
@wind_source
@click.option(
    "--csv",
    "csv_path",
    type=OutFile(),
    default=None,
    help="Write the record as CSV (time_s, wind_speed_m_s) to this file.",
)
@click.option(
    "--plot",
    "plot_path",
    type=OutFile(),
    default=None,
    help="Also draw the record and its spectrum (as `turbo plot wind`) to this file; its suffix "
    "(.png, .svg, .pdf) picks the format.",
)
@verbosity
def wind(
    mean_m_s: float,
    turbulence_class: str,
    duration_s: float,
    dt_s: float,
    seed: int,
    read_path: pathlib.Path | None,
    csv_path: pathlib.Path | None,
    plot_path: pathlib.Path | None,
) -> None:
    """Synthesise a seeded Kaimal record (or read a wind file) and print its statistics."""
    out = output()
    series, what = _wind_series(mean_m_s, turbulence_class, duration_s, dt_s, seed, read_path)
    u = np.asarray(series.speed)
    click.echo(what)
    click.echo(
        f"  samples {u.size}, mean {u.mean():.3f} m/s, std {u.std():.3f} m/s, TI {u.std() / u.mean():.3f}"
    )
    click.echo(f"  min {u.min():.2f} m/s, max {u.max():.2f} m/s")
    if csv_path is not None:
        t = np.asarray(series.time)
        table = np.column_stack([t, u])
        write_atomic(
            csv_path,
            lambda f: np.savetxt(f, table, delimiter=",", header="time_s,wind_speed_m_s", comments=""),
        )
        out.status(f"  wrote {csv_path}")
    if plot_path is not None:
        out.status(f"  wrote {_save(_wind_figure(series, turbulence_class, what), plot_path)}")


def _wind_series(
    mean_m_s: float,
    turbulence_class: str,
    duration_s: float,
    dt_s: float,
    seed: int,
    read_path: pathlib.Path | None,
) -> tuple[WindSeries, str]:
    if read_path is not None:
        return read_wind(read_path, "--read"), str(read_path)
    series = _synthesised(mean_m_s, turbulence_class, duration_s, dt_s, seed)
    return series, f"Kaimal class {turbulence_class}, {mean_m_s:g} m/s, {duration_s:g} s, seed {seed}"


@main.command()
@click.option(
    "--out",
    "out_dir",
    type=click.Path(exists=True, file_okay=False, path_type=pathlib.Path),
    default="out",
    show_default=True,
    help="A `turbo reproduce` folder (it must exist): its tables, figures and REPORT.md are rewritten "
    "from the results in it.",
)
@_holds_out
@verbosity
def report(out_dir: pathlib.Path) -> None:
    """Rebuild tables, figures and REPORT.md from a finished `turbo reproduce` folder."""
    from turbo.experiments.report import load_results, write_report

    try:
        cfgs, results = load_results(out_dir)
    except FileNotFoundError as e:
        raise click.BadParameter(f"{out_dir} holds no finished run ({e})", param_hint="'--out'") from e
    except TurboError as e:
        if "summaries lack columns" not in str(e):
            raise
        raise click.BadParameter(
            f"{e} (a folder written before the summary columns took their units: run `turbo "
            f"reproduce --out {out_dir}` on it again, which reuses its step logs)",
            param_hint="'--out'",
        ) from e
    path = write_report(out_dir, cfgs, results)
    output().status(f"wrote {path}")


# ----------------------------------------------------------------------------------------------
# plot


@main.group()
def plot() -> None:
    """Draw the standard figures: one episode, a Cp/Ct surface, a wind record."""


@plot.command("episode")
@click.argument("log_paths", metavar="LOG...", nargs=-1, required=True, type=IN_FILE)
@click.option(
    "--controller",
    "controllers",
    multiple=True,
    help="Controller of the logs to draw (their `controller` column); repeat for several "
    "[default: every controller in the logs].",
)
@click.option(
    "--seed",
    type=SEED,
    default=None,
    help="Wind seed of the episode to draw (the log's `eval_seed`) [default: the log's first].",
)
@click.option(
    "--out",
    "out_path",
    type=OutFile(),
    default=None,
    help="Figure file [default: beside LOG, with its name and the format's suffix].",
)
@FORMAT_OPTION
@verbosity
def plot_episode(
    log_paths: tuple[pathlib.Path, ...],
    controllers: tuple[str, ...],
    seed: int | None,
    out_path: pathlib.Path | None,
    fmt: str | None,
) -> None:
    """The controls figure of one episode from step logs (`turbo evaluate --log`): wind, rotor
    speed, pitch, torque, electrical power and loads against time, one line per controller, the
    logs' controllers overlaid."""
    from turbo.plant import EnvSpec
    from turbo.plots import episode

    log_path = log_paths[0]
    path, fmt = _figure_path(out_path, log_path, fmt)
    frames = []
    for p in log_paths:
        try:
            frames.append(pl.read_parquet(p))
        except (pl.exceptions.PolarsError, OSError) as e:
            raise click.BadParameter(f"{str(p)!r} is not a parquet step log ({e})", param_hint="'LOG'") from e
    try:
        log = pl.concat(frames, how="diagonal_relaxed")
    except pl.exceptions.PolarsError as e:
        raise click.BadParameter(f"the logs do not fit together: {e}", param_hint="'LOG'") from e
    spec = EnvSpec()
    try:
        fig = episode(
            log,
            rated_rotor_speed_rad_s=spec.rated_rotor_speed_rad_s,
            trip_rotor_speed_rad_s=spec.trip_rotor_speed_rad_s,
            controllers=controllers,
            eval_seed=seed,
        )
    except TurboError as e:
        raise click.BadParameter(f"{', '.join(map(str, log_paths))}: {e}", param_hint="'LOG'") from e
    output().status(f"wrote {_save(fig, path, fmt)}")


@plot.command("surface")
@click.option(
    "--read",
    "read_path",
    type=IN_FILE,
    default=None,
    help="Draw this Cp/Ct/Cq table (ROSCO's format, as `turbo surface` writes it) instead of "
    "computing the NREL 5-MW surface.",
)
@surface_grid
@click.option(
    "--out",
    "out_path",
    type=OutFile(),
    default=None,
    help="Figure file [default: Cp_Ct.NREL5MW with the format's suffix, in this folder].",
)
@FORMAT_OPTION
@verbosity
def plot_surface(
    read_path: pathlib.Path | None,
    polar_fit: str,
    wind_speed_m_s: float,
    tsr_step: float,
    pitch_step_deg: float,
    out_path: pathlib.Path | None,
    fmt: str | None,
) -> None:
    """Cp and Ct contours over tip-speed ratio and pitch, the Cp optimum marked."""
    from turbo.bem import CpSurface
    from turbo.plots import cp_ct_contours

    path, fmt = _figure_path(out_path, pathlib.Path("Cp_Ct.NREL5MW"), fmt)
    surf = (
        CpSurface.load(read_path)
        if read_path is not None
        else _surface(polar_fit, wind_speed_m_s, tsr_step, pitch_step_deg)
    )
    output().status(f"wrote {_save(cp_ct_contours(surf), path, fmt)}")


@plot.command("wind")
@wind_source
@click.option(
    "--out",
    "out_path",
    type=OutFile(),
    default=None,
    help="Figure file [default: wind with the format's suffix, in this folder].",
)
@FORMAT_OPTION
@verbosity
def plot_wind(
    mean_m_s: float,
    turbulence_class: str,
    duration_s: float,
    dt_s: float,
    seed: int,
    read_path: pathlib.Path | None,
    out_path: pathlib.Path | None,
    fmt: str | None,
) -> None:
    """A wind record (synthesised, or read with --read) and its spectrum against Kaimal's."""
    path, fmt = _figure_path(out_path, pathlib.Path("wind"), fmt)
    series, what = _wind_series(mean_m_s, turbulence_class, duration_s, dt_s, seed, read_path)
    output().status(f"wrote {_save(_wind_figure(series, turbulence_class, what), path, fmt)}")


if __name__ == "__main__":
    main()
