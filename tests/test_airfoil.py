"""Airfoil fits against scipy (the FITPACK oracle) and the polar file readers."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from conftest import DATA
from scipy.interpolate import splev, splrep
from turbo.bem import Airfoil
from turbo.errors import ParseError, PolarError, TurboError

NREL_AIRFOILS = pathlib.Path(__file__).parents[1] / "crates" / "bem" / "data" / "nrel5mw" / "airfoils"


def load(name: str) -> np.ndarray:
    return np.loadtxt(NREL_AIRFOILS / f"{name}.csv", delimiter=",", comments="#", skiprows=3)


@pytest.mark.parametrize("name", ["DU21_A17", "DU30_A17", "NACA64_A17", "DU40_A17"])
def test_smoothing_fit_equals_scipy_splrep(name: str) -> None:
    alpha, cl, cd, _ = load(name).T
    af = Airfoil.from_file(NREL_AIRFOILS / f"{name}.csv")
    a_rad = np.radians(alpha)
    query = np.linspace(-180, 180, 2001)
    got_cl, got_cd, _ = af.evaluate(query)
    want_cl = splev(np.radians(query), splrep(a_rad, cl, k=3, s=0.005))
    want_cd = splev(np.radians(query), splrep(a_rad, cd, k=3, s=0.0005))
    assert np.max(np.abs(got_cl - want_cl)) < 1e-9
    assert np.max(np.abs(got_cd - want_cd)) < 1e-9


def test_interpolating_fits_pass_through_points() -> None:
    alpha, cl, cd, _ = load("DU25_A17").T
    cubic = Airfoil.from_file(NREL_AIRFOILS / "DU25_A17.csv", polar_fit="cubic")
    linear = Airfoil.from_file(NREL_AIRFOILS / "DU25_A17.csv", polar_fit="linear")
    for af in (cubic, linear):
        got_cl, got_cd, _ = af.evaluate(alpha)
        assert np.allclose(got_cl, cl, atol=1e-10) and np.allclose(got_cd, cd, atol=1e-10)
    mid = 0.5 * (alpha[1:] + alpha[:-1])
    assert np.allclose(linear.evaluate(mid)[0], np.interp(mid, alpha, cl), atol=1e-12)
    want = splev(np.radians(mid), splrep(np.radians(alpha), cl, k=3, s=0))
    assert np.allclose(cubic.evaluate(mid)[0], want, atol=1e-9)


def test_evaluate_keeps_shape_and_wraps_angles() -> None:
    af = Airfoil.from_file(NREL_AIRFOILS / "DU21_A17.csv")
    cl, cd, cm = af.evaluate(np.zeros((3, 4)))
    assert cl.shape == cd.shape == cm.shape == (3, 4)
    assert np.allclose(af.evaluate(370.0)[0], af.evaluate(10.0)[0])


def test_viterna_extends_a_short_table() -> None:
    alpha = np.arange(-10.0, 16.0)
    cl = 0.11 * alpha + 0.2
    cd = 0.008 + 0.0002 * alpha**2
    af = Airfoil.from_table(alpha, cl, cd, polar_fit="linear", cd_max=1.3)
    (table,) = af.tables()
    assert table["alpha_deg"][0] == pytest.approx(-180) and table["alpha_deg"][-1] == pytest.approx(180)
    _, cd90, _ = af.evaluate(90.0)
    assert float(cd90) == pytest.approx(1.3, abs=1e-9)
    inside = np.linspace(-10, 15, 51)
    assert np.allclose(af.evaluate(inside)[0], np.interp(inside, alpha, cl))
    assert np.all(af.evaluate(np.linspace(-180, 180, 721))[1] > 0)


AD15_TWO_TABLES = """! ------------ AirfoilInfo v1.01.x Input File ----------------------------------
! test airfoil with two Reynolds numbers
"DEFAULT"     InterpOrd         ! interpolation order
          1   NonDimArea        ! area
          0   NumCoords         ! coordinates
          2   NumTabs           ! Number of airfoil tables in this file.
! table 1
        0.5   Re                ! Reynolds number in millions
          0   UserProp          ! control setting
False         InclUAdata        ! no UA data
          4   NumAlf            ! Number of data lines in the following table
!    Alpha      Cl      Cd        Cm
   -180.00    0.000   0.0200   0.0000
      0.00    0.200   0.0100   -0.05
     10.00    1.100   0.0200   -0.05
    180.00    0.000   0.0200   0.0000
! table 2
        2.0   Re                ! Reynolds number in millions
          0   UserProp          ! control setting
False         InclUAdata        ! no UA data
          4   NumAlf            ! Number of data lines in the following table
   -180.00    0.000   0.0200   0.0000
      0.00    0.400   0.0080   -0.05
     10.00    1.300   0.0150   -0.05
    180.00    0.000   0.0200   0.0000
"""


def test_aerodyn15_two_tables_interpolate_in_reynolds(tmp_path: pathlib.Path) -> None:
    path = tmp_path / "two.dat"
    path.write_text(AD15_TWO_TABLES)
    af = Airfoil.from_file(path, polar_fit="linear")
    assert [t["reynolds"] for t in af.tables()] == [0.5e6, 2.0e6]
    assert float(af.evaluate(0.0, reynolds=0.5e6)[0]) == pytest.approx(0.2)
    assert float(af.evaluate(0.0, reynolds=2.0e6)[0]) == pytest.approx(0.4)
    assert float(af.evaluate(0.0, reynolds=1.0e6)[0]) == pytest.approx(0.3)  # halfway in ln(Re)
    assert float(af.evaluate(0.0, reynolds=1e9)[0]) == pytest.approx(0.4)


def test_aerodyn13_file(tmp_path: pathlib.Path) -> None:
    lines = ["title one", "title two", "   1        Number of airfoil tables in this file"]
    lines += ["   0.0      header"] * 11
    lines += ["-180.0  0.0  0.02  0.0", "0.0  0.25  0.01  -0.05", "180.0  0.0  0.02  0.0", "EOT"]
    path = tmp_path / "ad13.dat"
    path.write_text("\n".join(lines) + "\n")
    af = Airfoil.from_file(path, polar_fit="linear")
    assert float(af.evaluate(0.0)[0]) == pytest.approx(0.25)


def test_rosco_ad15_file_matches_converted_csv() -> None:
    # The shipped CSV data were converted from these AeroDyn 15 files; both readers agree.
    ad15 = DATA / "DU25_A17.ad15.dat"
    a = Airfoil.from_file(ad15)
    b = Airfoil.from_file(NREL_AIRFOILS / "DU25_A17.csv")
    q = np.linspace(-180, 180, 361)
    assert np.allclose(a.evaluate(q)[0], b.evaluate(q)[0], atol=1e-12)
    assert a.tables()[0]["reynolds"] == 0.75e6


@pytest.mark.parametrize(
    ("text", "suffix", "match"),
    [
        ("alpha_deg,cl,cd\n0,0.1,0.01\n1,zz,0.01\n", ".csv", r"bad\.csv:3:"),
        ("alpha_deg,cl,cd\n0,0.1,0.01\n-1,0.2,0.01\n", ".csv", r"bad\.csv:3: alpha must increase"),
        ("alpha_deg,cl,cd\n0,0.1\n", ".csv", r"bad\.csv:2: expected alpha_deg, cl, cd"),
        (
            "1 NumTabs\n0.75 Re\n5 NumAlf\n-180 0 0.5 0\n180 0 0.5 0\n",
            ".dat",
            r"bad\.dat:\d+: table 1: NumAlf = 5",
        ),
        ("nothing here\nat all\n", ".dat", r"bad\.dat:3:"),
    ],
)
def test_malformed_files_name_file_and_line(
    tmp_path: pathlib.Path, text: str, suffix: str, match: str
) -> None:
    path = tmp_path / f"bad{suffix}"
    path.write_text(text)
    with pytest.raises(ParseError, match=match):
        Airfoil.from_file(path)


def test_bad_tables_raise_polar_error() -> None:
    with pytest.raises(PolarError, match="at least 2"):
        Airfoil.from_table(np.array([0.0]), np.array([0.1]), np.array([0.01]))
    with pytest.raises(PolarError, match="not strictly increasing at row 3"):
        Airfoil.from_table(np.array([0.0, 2.0, 1.0]), np.zeros(3), np.full(3, 0.01))
    with pytest.raises(PolarError, match="non-finite cl at row 2"):
        Airfoil.from_table(np.array([0.0, 1.0]), np.array([0.0, np.nan]), np.full(2, 0.01))
    with pytest.raises(TurboError):
        Airfoil.from_table(np.array([0.0, 1.0]), np.zeros(3), np.full(2, 0.01))


def test_missing_file_is_an_os_error(tmp_path: pathlib.Path) -> None:
    with pytest.raises(OSError, match="nope.dat"):
        Airfoil.from_file(tmp_path / "nope.dat")
