"""The `turbo` command line."""

from __future__ import annotations

import pathlib

from click.testing import CliRunner
from turbo.bem import CpSurface
from turbo.cli import main


def test_surface_command_writes_a_rosco_file(tmp_path: pathlib.Path) -> None:
    result = CliRunner().invoke(main, ["surface", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "Cp_max = 0.4780 at tsr = 7.5, pitch = 0 deg" in result.output
    surf = CpSurface.load(tmp_path / "Cp_Ct_Cq.NREL5MW.txt")
    assert surf.cp.shape == (25, 27)


def test_bad_arguments_exit_nonzero(tmp_path: pathlib.Path) -> None:
    result = CliRunner().invoke(main, ["surface", "--out", str(tmp_path), "--wind-speed", "-1"])
    assert result.exit_code == 2
    assert "wind_speed" in result.output
    result = CliRunner().invoke(main, ["surface", "--polar-fit", "akima"])
    assert result.exit_code == 2


def test_help_explains_options() -> None:
    result = CliRunner().invoke(main, ["surface", "--help"])
    assert result.exit_code == 0 and "--polar-fit" in result.output and "CCBlade" in result.output
