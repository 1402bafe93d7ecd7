"""The `turbo` command line: each command's happy path and a bad input (exit 2, one line that
names the option or file), the paths of a new user's first hour (a controller on their own
`.bts` file, the plot of that episode, BO on an edited config), verbosity and the help texts."""

from __future__ import annotations

import json
import pathlib
import re
import struct
import warnings

import click
import numpy as np
import polars as pl
import pytest
from click.testing import CliRunner, Result
from turbo import cli
from turbo.bem import CpSurface
from turbo.cli import main
from turbo.experiments.config import CONFIG_DIR

PNG = b"\x89PNG\r\n\x1a\n"


def run(*args: str) -> Result:
    return CliRunner().invoke(main, [str(a) for a in args])


def assert_input_error(result: Result, *names: str) -> None:
    """Exit 2, no traceback, one ``error:`` line naming each of ``names``."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    errors = [ln for ln in result.output.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, result.output
    for name in names:
        assert name in errors[0], (name, errors[0])


def write_bts(path: pathlib.Path, speeds: np.ndarray, dt_s: float = 0.05) -> pathlib.Path:
    """A TurbSim binary full field (format 7) on a 3 x 3 grid around a 90-m hub: every point
    carries ``speeds`` (m/s) but the top row, 1 m/s faster; v and w are zero."""
    nz, ny, ntwr, nt = 3, 3, 1, speeds.size
    slope, offset = 1000.0, -10_000.0
    head = struct.pack("<h4i", 7, nz, ny, ntwr, nt)
    head += struct.pack("<6f", 10.0, 10.0, dt_s, float(speeds.mean()), 90.0, 80.0)
    head += struct.pack("<6f", *([slope, offset] * 3))
    text = b"a user's own field"
    head += struct.pack("<i", len(text)) + text
    grid = np.zeros((nt, nz * ny + ntwr, 3))
    grid[:, : nz * ny, 0] = speeds[:, None]
    grid[:, 2 * ny : nz * ny, 0] += 1.0
    raw = np.round(grid * slope + offset).astype("<i2")
    path.write_bytes(head + raw.tobytes())
    return path


@pytest.fixture(scope="module")
def bts(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    t = np.arange(200) * 0.05
    return write_bts(tmp_path_factory.mktemp("wind") / "gust.bts", 9.0 + 1.5 * np.sin(0.6 * t))


def edited(tmp_path: pathlib.Path, shipped: str, **replace: str) -> pathlib.Path:
    """A copy of a shipped config with lines ``key = ...`` replaced, as a user edits one."""
    text = (CONFIG_DIR / f"{shipped}.toml").read_text()
    for key, value in replace.items():
        text, n = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, count=1, flags=re.M)
        assert n == 1, key
    path = tmp_path / f"my_{shipped}.toml"
    path.write_text(text)
    return path


# ----------------------------------------------------------------------------------------------
# surface


def test_surface_writes_a_rosco_file_and_its_plot(tmp_path: pathlib.Path) -> None:
    result = run("surface", "--out", tmp_path, "--plot", tmp_path / "fig" / "cp_ct.svg")
    assert result.exit_code == 0, result.output
    assert "Cp_max = 0.4780 at tsr = 7.5, pitch = 0 deg" in result.output
    surf = CpSurface.load(tmp_path / "Cp_Ct_Cq.NREL5MW.txt")
    assert surf.cp.shape == (25, 27)
    svg = (tmp_path / "fig" / "cp_ct.svg").read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--tsr-step", "nan"], ["--tsr-step", "nan"]),
        (["--wind-speed", "-1"], ["--wind-speed"]),
        (["--pitch-step", "0"], ["--pitch-step"]),
        (["--polar-fit", "akima"], ["--polar-fit"]),
    ],
)
def test_surface_bad_input(tmp_path: pathlib.Path, args: list[str], names: list[str]) -> None:
    assert_input_error(run("surface", "--out", tmp_path, *args), *names)
    assert not (tmp_path / "Cp_Ct_Cq.NREL5MW.txt").exists()


# ----------------------------------------------------------------------------------------------
# wind


def test_wind_synthesises_writes_csv_and_plot(tmp_path: pathlib.Path) -> None:
    csv = tmp_path / "new" / "w.csv"
    result = run("wind", "--seed", 3, "--duration", 20, "--csv", csv, "--plot", tmp_path / "w.png")
    assert result.exit_code == 0, result.output
    assert "TI" in result.output and "seed 3" in result.output
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (801, 2) and abs(data[:, 1].mean() - 10.5) < 0.5
    assert (tmp_path / "w.png").read_bytes()[:8] == PNG
    # The CSV reads back through --read.
    again = run("wind", "--read", csv)
    assert again.exit_code == 0 and "samples 801" in again.output


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--seed", "-1"], ["--seed", "-1"]),
        (["--seed", str(2**64)], ["--seed", str(2**64)]),
        (["--mean", "1e308"], ["--mean"]),
        (["--csv", "/proc/x/y.csv"], ["--csv", "/proc/x"]),
        (["--duration", "-1"], ["--duration"]),
        (["--duration", "0.01"], ["duration / dt"]),
    ],
)
def test_wind_bad_input(args: list[str], names: list[str]) -> None:
    assert_input_error(run("wind", *args), *names)


def test_wind_bad_files_name_the_file(tmp_path: pathlib.Path) -> None:
    broken = tmp_path / "broken.bts"
    broken.write_bytes(b"\x07\x00\x00")
    assert_input_error(run("wind", "--read", broken), str(broken))
    other = tmp_path / "wind.txt"
    other.write_text("0,10\n1,11\n")
    assert_input_error(run("wind", "--read", other), "--read", str(other), ".bts")


# ----------------------------------------------------------------------------------------------
# train: BO on an edited copy of a config


def test_train_bo_on_an_edited_config(tmp_path: pathlib.Path) -> None:
    config = edited(tmp_path, "case_a", episode_steps="200", episodes="3", n_initial="2", evaluate="[1000]")
    result = run("train", "bo", "--config", config, "--out", tmp_path / "out", "--seed", 4)
    assert result.exit_code == 0, result.output
    assert "bo on case_a, seed 4, 3 training episodes" in result.output
    folder = tmp_path / "out" / "case_a" / "bo" / "seed_4"
    history = pl.read_parquet(folder / "history.parquet")
    assert history.height == 3 and history["wind_seed"].to_list() == [104000, 104001, 104002]
    assert len(json.loads((folder / "best.json").read_text())["w"]) == 4
    # The edited episode length is the one played: 200 steps on the one held-out wind.
    log = pl.read_parquet(folder / "eval.parquet")
    assert log["eval_seed"].unique().to_list() == [1000] and log.height <= 200
    # A rerun resumes: nothing is trained again.
    stamp = (folder / "bo.json").stat().st_mtime_ns
    assert run("train", "bo", "--config", config, "--out", tmp_path / "out", "--seed", 4).exit_code == 0
    assert (folder / "bo.json").stat().st_mtime_ns == stamp


def test_train_ddpg_then_evaluate_its_checkpoint(tmp_path: pathlib.Path) -> None:
    config = edited(
        tmp_path,
        "case_a",
        episode_steps="120",
        evaluate="[1000]",
        total_episodes="2",
        num_envs="2",
        learning_starts="60",
    )
    result = run("train", "ddpg", "--config", config, "--out", tmp_path / "out")
    assert result.exit_code == 0, result.output
    assert "ddpg on case_a, seed 0, 2 training episodes" in result.output
    checkpoint = tmp_path / "out" / "case_a" / "ddpg" / "seed_0" / "checkpoint.pt"
    played = run("evaluate", "ddpg", "--config", config, "--checkpoint", checkpoint, "--seed", 1001)
    assert played.exit_code == 0, played.output
    assert "ddpg on case_a winds, 1 episode" in played.output and "1001" in played.output


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--seed", "-1"], ["--seed"]),
        (["--seed", str(2**64)], ["--seed"]),
        (["--episodes", "-5"], ["--episodes"]),
        (["--episodes", "0"], ["--episodes"]),
        (["--out", "/proc/x"], ["--out", "/proc/x"]),
        (["--config", "no_such_case"], ["--config", "no_such_case"]),
        (["--config", "case_a", "--case", "B"], ["--config", "--case"]),
    ],
)
def test_train_bad_input(args: list[str], names: list[str]) -> None:
    assert_input_error(run("train", "bo", *args), *names)


def test_train_bad_config_names_the_file(tmp_path: pathlib.Path) -> None:
    config = edited(tmp_path, "case_a", episode_steps='"many"')
    assert_input_error(run("train", "bo", "--config", config, "--out", tmp_path), str(config))


# ----------------------------------------------------------------------------------------------
# evaluate: any controller on a user's own wind file, then the plot of that episode


def test_evaluate_on_a_users_bts_file_and_plot_the_episode(tmp_path: pathlib.Path, bts: pathlib.Path) -> None:
    log = tmp_path / "logs" / "gust.parquet"
    result = run("evaluate", "pi", "--wind", bts, "--log", log)
    assert result.exit_code == 0, result.output
    # InflowWind's timing: the rotor starts at the middle of the 20-m-wide grid, which moves at
    # its mean hub speed, so the record is that much shorter than the file's 9.95 s.
    lead = 10.0 / float(np.float32((9.0 + 1.5 * np.sin(0.6 * np.arange(200) * 0.05)).mean()))
    steps = int(np.floor((9.95 - lead) / 0.025 + 1e-9))
    assert f"pi on {bts} ({steps} steps), 1 episode each" in result.output
    assert "total_reward" in result.output and "capture_fraction" in result.output
    frame = pl.read_parquet(log)
    assert frame.height == steps and frame["controller"].unique().to_list() == ["pi"]
    assert frame["wind_file"].unique().to_list() == [bts.name]  # labelled by the file, not a seed
    # The rotor-effective wind: the root mean square over the grid points within the rotor disc
    # (all nine here, the top row 1 m/s faster), met `lead` seconds early; a log row holds the
    # state after its step, at time + dt.
    t = frame["time"].to_numpy() + 0.025
    u = 9.0 + 1.5 * np.sin(0.6 * (t + lead))
    want = np.sqrt((2.0 * u**2 + (u + 1.0) ** 2) / 3.0)
    assert np.max(np.abs(frame["wind"].to_numpy() - want)) < 0.01
    # The linear law with given gains (as `turbo train bo` finds them) on the same file.
    law = run("evaluate", "bo", "--wind", bts, "--w", "0", "0", "0", "0", "-q")
    assert law.exit_code == 0 and "pi on" not in law.output and "total_reward" in law.output
    # The baseline on the same file, appended by a second log, then both drawn on one figure.
    log2 = tmp_path / "logs" / "gust_baseline.parquet"
    assert run("evaluate", "baseline", "--wind", bts, "--log", log2).exit_code == 0
    both = tmp_path / "both.parquet"
    pl.concat([frame, pl.read_parquet(log2)]).write_parquet(both)
    drawn = run("plot", "episode", both)
    assert drawn.exit_code == 0, drawn.output
    assert both.with_suffix(".png").read_bytes()[:8] == PNG
    pdf = tmp_path / "pi.pdf"
    assert run("plot", "episode", log, "--controller", "pi", "--out", pdf).exit_code == 0
    assert pdf.read_bytes()[:5] == b"%PDF-"
    # Several logs overlaid, as given.
    overlaid = tmp_path / "overlaid.png"
    assert run("plot", "episode", log, log2, "--out", overlaid).exit_code == 0
    assert overlaid.read_bytes()[:8] == PNG


def test_evaluate_compares_controllers_in_one_go_and_reads_bos_gains(
    tmp_path: pathlib.Path, bts: pathlib.Path
) -> None:
    best = tmp_path / "best.json"
    best.write_text('{"w": [0.0, 0.0, 0.0, 0.0], "predicted_return": 1.0}')
    log = tmp_path / "all.parquet"
    result = run("evaluate", "pi", "baseline", "bo", "--wind", bts, "--checkpoint", best, "--log", log)
    assert result.exit_code == 0, result.output
    assert "pi, baseline, bo on" in result.output
    frame = pl.read_parquet(log)
    assert frame["controller"].unique(maintain_order=True).to_list() == ["pi", "baseline", "bo"]
    alone = run("evaluate", "bo", "--wind", bts, "--w", "0", "0", "0", "0", "--log", tmp_path / "bo.parquet")
    assert alone.exit_code == 0
    np.testing.assert_array_equal(
        pl.read_parquet(tmp_path / "bo.parquet")["pitch"].to_numpy(),
        frame.filter(pl.col("controller") == "bo")["pitch"].to_numpy(),
    )
    best.write_text('{"w": [1.0]}')
    assert_input_error(
        run("evaluate", "bo", "--wind", bts, "--checkpoint", best), "--checkpoint", "4 finite gains"
    )
    assert run("evaluate", "bo", "--wind", bts).exit_code == 2  # no gains at all


def test_evaluate_on_the_structural_plant_prints_its_dels(tmp_path: pathlib.Path, bts: pathlib.Path) -> None:
    log = tmp_path / "structural.parquet"
    result = run("evaluate", "baseline", "--plant", "structural", "--wind", bts, "--log", log)
    assert result.exit_code == 0, result.output
    for column in ("tower_base_my_del_nm", "tower_base_mx_del_nm", "shaft_torque_del_nm"):
        assert column in result.output
    frame = pl.read_parquet(log)
    assert frame["TwrBsMyt"].min() > 1e6  # the tower carries the thrust; the rigid plant logs 0
    rigid = run("evaluate", "baseline", "--wind", bts)
    assert rigid.exit_code == 0 and "tower_base_my_del_nm" not in rigid.output
    assert run("evaluate", "baseline", "--plant", "flexible").exit_code != 0


def test_evaluate_a_deck_from_its_own_initial_state(tmp_path: pathlib.Path, bts: pathlib.Path) -> None:
    """`--turbine DECK --initial-state deck` starts from the deck's ElastoDyn initial conditions
    (the NREL 5-MW's: 12.1 rpm, pitch 0), as OpenFAST does; `--aero bem` on the structural plant
    plays the .bts field at every blade node."""
    pytest.importorskip("openfast_io", reason="reading decks needs the rosco extra (openfast_io)")
    log = tmp_path / "deck.parquet"
    args = ["evaluate", "baseline", "--turbine", "NREL-5MW", "--plant", "structural", "--aero", "bem"]
    result = run(*args, "--initial-state", "deck", "--wind", bts, "--log", log)
    assert result.exit_code == 0, result.output
    assert "flap_del_nm" in result.output and "tower_base_my_del_nm" in result.output
    frame = pl.read_parquet(log)
    assert frame["initial_rotor_speed"][0] == pytest.approx(12.1 * np.pi / 30)
    assert frame["initial_pitch"][0] == 0.0
    alone = run("evaluate", "baseline", "--initial-state", "deck")
    assert alone.exit_code != 0 and "give --turbine" in alone.output


def test_evaluate_case_b_prints_its_load_columns(tmp_path: pathlib.Path) -> None:
    config = edited(tmp_path, "case_b", episode_steps="80", evaluate="[1000]")
    result = run("evaluate", "baseline", "--config", config, "--wind-mean", 9, "--turbulence-class", "A")
    assert result.exit_code == 0, result.output
    # -v prints the env as run: the wind options over the config's.
    verbose = run(
        "evaluate", "baseline", "--config", config, "--wind-mean", 9, "--turbulence-class", "A", "-v"
    )
    assert "'wind_mean_m_s': 9.0" in verbose.output and "'turbulence_class': 'A'" in verbose.output
    header = next(ln for ln in result.output.splitlines() if "total_reward" in ln)
    for col in ("mean_abs_fx_n", "max_thrust_n", "flap_del_nm", "tripped"):
        assert col in header
    assert "mean_tsr" not in header
    assert cli.printed_columns("B", "blade", "bem")[4:7] == [
        "mean_abs_blade_fx_n",
        "mean_abs_blade_fy_n",
        "mean_abs_blade_fz_n",
    ]


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["pi", "--seed", "-1"], ["--seed"]),
        (["pi", "--seed", str(2**64)], ["--seed"]),
        (["pi", "--wind", "/no/such.bts"], ["--wind", "/no/such.bts"]),
        (["pi", "--wind-mean", "nan"], ["--wind-mean"]),
        (["pi", "--wind-mean", "1e308"], ["--wind-mean"]),
        (["pi", "--turbulence-class", "D"], ["--turbulence-class"]),
        (["pi", "--log", "/proc/x/log.parquet"], ["--log", "/proc/x"]),
        (["linear"], ["--w"]),
        (["linear", "--w", "1", "2", "nan", "4"], ["--w"]),
        (["ddpg"], ["--checkpoint"]),
    ],
)
def test_evaluate_bad_input(args: list[str], names: list[str]) -> None:
    assert_input_error(run("evaluate", *args), *names)


def test_evaluate_bad_wind_files(tmp_path: pathlib.Path, bts: pathlib.Path) -> None:
    assert_input_error(run("evaluate", "pi", "--wind", bts, "--wind-mean", 9), "--wind-mean", "--wind")
    short = tmp_path / "short.bts"
    short.write_bytes(bts.read_bytes()[:-7])
    assert_input_error(run("evaluate", "pi", "--wind", short), str(short), "ends early")


# ----------------------------------------------------------------------------------------------
# plot


def test_plot_surface_and_wind(tmp_path: pathlib.Path) -> None:
    svg = tmp_path / "s.svg"
    result = run("plot", "surface", "--tsr-step", 1, "--pitch-step", 2, "--format", "svg", "--out", svg)
    assert result.exit_code == 0, result.output
    assert "<svg" in svg.read_text()
    assert run("surface", "--out", tmp_path).exit_code == 0
    png = tmp_path / "read.png"
    assert run("plot", "surface", "--read", tmp_path / "Cp_Ct_Cq.NREL5MW.txt", "--out", png).exit_code == 0
    assert png.read_bytes()[:8] == PNG
    wind = tmp_path / "w"
    assert run("plot", "wind", "--duration", 60, "--out", wind, "--format", "pdf").exit_code == 0
    assert wind.read_bytes()[:5] == b"%PDF-"


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["surface", "--out", "x.png", "--format", "pdf"], ["--out", "x.png"]),
        (["surface", "--format", "jpg"], ["--format", "jpg"]),
        (["surface", "--read", "/no/such.txt"], ["--read", "/no/such.txt"]),
        (["wind", "--seed", "-1"], ["--seed"]),
        (["wind", "--dt", "inf"], ["--dt"]),
        (["episode", "/no/such.parquet"], ["LOG", "/no/such.parquet"]),
    ],
)
def test_plot_bad_input(args: list[str], names: list[str]) -> None:
    assert_input_error(run("plot", *args), *names)


def test_plot_episode_bad_logs(tmp_path: pathlib.Path, bts: pathlib.Path) -> None:
    not_parquet = tmp_path / "log.parquet"
    not_parquet.write_text("time,wind\n0,10\n")
    assert_input_error(run("plot", "episode", not_parquet), "LOG", str(not_parquet))
    log = tmp_path / "pi.parquet"
    assert run("evaluate", "pi", "--wind", bts, "--log", log).exit_code == 0
    assert_input_error(run("plot", "episode", log, "--controller", "mpc"), "mpc")
    assert_input_error(run("plot", "episode", log, "--seed", 7), "7")


# ----------------------------------------------------------------------------------------------
# reproduce, report (their happy paths: tests/test_experiments.py, end to end)


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--workers", "-1"], ["--workers"]),
        (["--workers", "0"], ["--workers"]),
        (["--seeds", "0"], ["--seeds"]),
        (["--config", "case_z"], ["--config", "case_z"]),
        (["--backend", "dask"], ["--backend"]),
    ],
)
def test_reproduce_bad_input(tmp_path: pathlib.Path, args: list[str], names: list[str]) -> None:
    assert_input_error(run("reproduce", "--out", tmp_path, *args), *names)


def test_a_failed_run_exits_1_and_ctrl_c_130(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from turbo.errors import ConvergenceError
    from turbo.experiments import reproduce

    def fail(*args: object, **kwargs: object) -> None:
        raise ConvergenceError("BEM found no root")

    monkeypatch.setattr(reproduce, "run_experiments", fail)
    result = run("reproduce", "--out", tmp_path, "--quick", "--config", "case_a")
    assert result.exit_code == 1 and "Traceback" not in result.output
    assert "error: a run failed: BEM found no root (finished runs are kept in" in result.output

    def interrupt(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_synthesised", interrupt)
    result = run("wind")
    assert result.exit_code == 130 and result.output.strip().endswith("error: interrupted")


def test_report_bad_input(tmp_path: pathlib.Path) -> None:
    assert_input_error(run("report", "--out", tmp_path / "nothing"), "--out")
    assert_input_error(run("report", "--out", tmp_path), "--out", str(tmp_path))


# ----------------------------------------------------------------------------------------------
# verbosity and warnings


def test_quiet_hides_status_and_verbose_conflicts(tmp_path: pathlib.Path) -> None:
    csv = tmp_path / "w.csv"
    loud = run("wind", "--duration", 5, "--csv", csv)
    assert "wrote" in loud.output
    for args in (["-q", "wind"], ["wind", "-q"]):
        quiet = run(*args, "--duration", 5, "--csv", csv)
        assert quiet.exit_code == 0 and "wrote" not in quiet.output and "TI" in quiet.output
    assert_input_error(run("-q", "wind", "-v"), "--quiet", "--verbose")


def test_library_warnings_only_with_verbose(capsys: pytest.CaptureFixture[str]) -> None:
    ours = str(cli.PACKAGE_DIR / "plant.py")
    for verbose, shown in ((0, ["from turbo"]), (1, ["from turbo", "from a library"])):
        with cli._warning_policy(cli.Output(verbose=verbose)):
            warnings.warn_explicit("from turbo", UserWarning, ours, 1)
            warnings.warn_explicit("from a library", DeprecationWarning, "/site-packages/lib.py", 1)
        err = capsys.readouterr().err
        assert [m for m in ("from turbo", "from a library") if m in err] == shown


def test_very_verbose_shows_the_traceback() -> None:
    assert "Traceback" not in run("wind", "--duration", "0.01").output
    result = run("-vv", "wind", "--duration", "0.01")
    assert result.exit_code == 2 and "Traceback" in result.output


# ----------------------------------------------------------------------------------------------
# help


def commands(group: click.Group, path: tuple[str, ...] = ()) -> list[tuple[tuple[str, ...], click.Command]]:
    """Every command of the tree with its path, groups included."""
    found: list[tuple[tuple[str, ...], click.Command]] = [(path, group)]
    for name, command in group.commands.items():
        if isinstance(command, click.Group):
            found += commands(command, (*path, name))
        else:
            found.append(((*path, name), command))
    return found


def test_every_command_has_help() -> None:
    tree = commands(main)
    assert {" ".join(p) for p, _ in tree} >= {
        "surface",
        "wind",
        "train",
        "evaluate",
        "reproduce",
        "report",
        "plot",
        "plot episode",
        "plot surface",
        "plot wind",
    }
    # A group without a command prints its help, unmangled.
    for group in ([], ["plot"]):
        bare = run(*group)
        assert bare.exit_code == 2 and "Commands:\n" in bare.output and "error:" not in bare.output
    for path, command in tree:
        result = run(*path, "--help")
        assert result.exit_code == 0, path
        assert (command.help or "").split("\n")[0][:30] in " ".join(result.output.split())
        for param in command.params:
            if isinstance(param, click.Option) and param.name != "help":
                assert param.help, (path, param.opts)


def help_clashes(group: click.Group) -> list[tuple[str, list[tuple[str, list[str]]]]]:
    """Help strings that several options share without being one shared option (one decorator,
    one meaning, e.g. --quiet): (help, [(command, flags)])."""
    by_help: dict[str, list[tuple[str, click.Option]]] = {}
    for path, command in commands(group):
        for param in command.params:
            if isinstance(param, click.Option) and param.help:
                by_help.setdefault(param.help, []).append((" ".join(path), param))
    return [
        (text, [(p, o.opts) for p, o in uses])
        for text, uses in by_help.items()
        if len(uses) > 1
        and not (
            all(isinstance(o, cli.SharedOption) for _, o in uses)
            and len({tuple(o.opts) for _, o in uses}) == 1
        )
    ]


def test_no_two_options_share_a_help_string() -> None:
    assert help_clashes(main) == []
    # The check itself: a help string copied onto another option is caught, as is a shared
    # option's help on a different option.
    copied = click.Group(
        "g",
        commands=[
            click.Command("a", params=[click.Option(["--out"], help="Output folder; a rerun resumes.")]),
            click.Command("b", params=[click.Option(["--out"], help="Output folder; a rerun resumes.")]),
            click.Command(
                "c", params=[cli.SharedOption(["--seed"], help="Seed."), click.Option(["--x"], help="Seed.")]
            ),
        ],
    )
    assert [text for text, _ in help_clashes(copied)] == ["Output folder; a rerun resumes.", "Seed."]
    # The report's --out is its own: it reads a finished folder, it creates and resumes nothing.
    report_out = next(p for p in cli.report.params if p.name == "out_dir")
    assert isinstance(report_out, click.Option) and report_out.help
    assert "resume" not in report_out.help and "created" not in report_out.help


# ----------------------------------------------------------------------------------------------
# docs/cli.md


def test_every_command_of_the_cli_page_runs(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Each `turbo` line of docs/cli.md's sh blocks, in order, in a fresh folder."""
    import shlex

    page = (pathlib.Path(__file__).parents[1] / "docs" / "cli.md").read_text()
    blocks = re.findall(r"^```sh\n(.*?)^```", page, flags=re.S | re.M)
    lines = [ln for b in blocks for ln in b.splitlines() if ln.startswith("turbo ")]
    assert len(lines) >= 8
    monkeypatch.chdir(tmp_path)
    for line in lines:
        words = shlex.split(line)
        target = None
        if ">" in words:
            words, target = words[: words.index(">")], words[words.index(">") + 1]
        result = CliRunner().invoke(main, words[1:])
        assert result.exit_code == 0, (line, result.output)
        if target is not None:
            pathlib.Path(target).write_text(result.output)
    for made in ("my_wind.png", "all.svg", "two.svg", "cp_ct.pdf", "my_wind_spectrum.png", "out/cp_ct.png"):
        assert (tmp_path / made).stat().st_size > 1000, made
    assert (tmp_path / "runs" / "case_a" / "bo" / "seed_0" / "best.json").is_file()


def test_config_prints_a_shipped_config(tmp_path: pathlib.Path) -> None:
    result = run("config", "case_b")
    assert result.exit_code == 0 and result.output == (CONFIG_DIR / "case_b.toml").read_text()
    assert_input_error(run("config", "case_z"), "case_z", "NAME")


# powercurve


def test_powercurve_writes_its_table_and_figure(tmp_path: pathlib.Path) -> None:
    out = tmp_path / "curve"
    result = run(
        "powercurve", "--wind-min", "8", "--wind-max", "16", "--wind-step", "4", "--duration", "20",
        "--average", "5", "--turbulence-class", "C", "--seed", "1", "--out", out, "--format", "svg",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    table = pl.read_parquet(out / "powercurve.parquet")
    csv = pl.read_csv(out / "powercurve.csv")
    assert csv.columns == table.columns and np.allclose(csv["power_w"], table["power_w"], rtol=1e-12)
    assert table.height == 6 and set(table["turbulence"]) == {"steady", "C"}
    steady = table.filter(pl.col("turbulence") == "steady")
    assert steady["wind_m_s"].to_list() == [8.0, 12.0, 16.0]
    assert abs(steady["power_w"][2] / 5e6 - 1.0) < 0.01 and not table["tripped"].any()
    assert (out / "powercurve.svg").stat().st_size > 10_000
    assert "power_mw" in result.output


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (("--wind-min", "10", "--wind-max", "5"), ("--wind-min",)),
        (("--turbine", "no_such_deck"), ("--turbine", "no_such_deck")),
        (("--average", "50", "--duration", "20"), ("--average",)),
        (("--wind-min", "2", "--wind-max", "2", "--turbulence-class", "B"), ("wind_mean_m_s",)),
        (("--wind-step", "0"), ("--wind-step",)),
    ],
)
def test_powercurve_bad_input(tmp_path: pathlib.Path, args: tuple[str, ...], names: tuple[str, ...]) -> None:
    assert_input_error(
        run("powercurve", "--duration", "20", "--average", "5", *args, "--out", tmp_path), *names
    )


def test_a_wind_csv_is_read_by_its_header_and_a_short_one_warns(tmp_path: pathlib.Path) -> None:
    headed = tmp_path / "tu.csv"
    headed.write_text("t,u\n0,9\n10,11\n")
    assert_input_error(run("evaluate", "pi", "--wind", headed), "tu.csv", "line 1", "time_s, wind_speed_m_s")
    short = tmp_path / "short.csv"
    short.write_text("time_s,wind_speed_m_s\n0,9\n0.1,9\n0.2,9\n")
    result = run("evaluate", "pi", "--wind", short)
    assert result.exit_code == 0, result.output
    assert (
        "warning: " in result.output and "less than the 6.9 s the measurement filter takes" in result.output
    )


def test_a_step_log_as_openfast_output_reads_in_pcrunch_and_openfast_io(
    tmp_path: pathlib.Path, bts: pathlib.Path
) -> None:
    """Issue 27: the field's tools read turbo's logs as they read OpenFAST's."""
    pytest.importorskip("pCrunch")
    from openfast_io.FAST_output_reader import load_ascii_output
    from pCrunch import load_FAST_out
    from turbo.openfast_out import OPENFAST_CHANNELS

    out = tmp_path / "run.out"
    parquet = tmp_path / "run.parquet"
    args = ["evaluate", "baseline", "--plant", "structural", "--wind", bts]
    assert run(*args, "--log", out).exit_code == 0
    assert run(*args, "--log", parquet).exit_code == 0
    log = pl.read_parquet(parquet)
    data, info = load_ascii_output(out)
    names = info["attribute_names"]
    assert data.shape[0] == log.height
    for column, (name, unit, factor) in OPENFAST_CHANNELS.items():
        if column in log.columns and column != "generator_speed_lss":
            k = names.index(name)
            assert info["attribute_units"][k] == unit
            np.testing.assert_allclose(data[:, k], log[column].to_numpy() * factor, rtol=1e-8, atol=1e-9)
    (fast,) = load_FAST_out([str(out)])
    np.testing.assert_allclose(fast["TwrBsMyt"], log["TwrBsMyt"].to_numpy() / 1e3, rtol=1e-8)
    two = run(
        "evaluate", "pi", "baseline", "--plant", "structural", "--wind", bts, "--log", tmp_path / "both.out"
    )
    assert two.exit_code == 0 and (tmp_path / "both_pi_1000.out").is_file()
