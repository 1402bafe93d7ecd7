"""Turbines from OpenFAST decks: the four rosco decks load, their surfaces match CCBlade, bad decks
raise DeckError naming the file and the key.

The decks are copies under tests/data/decks; the CCBlade numbers are in
tests/data/deck_surfaces.json (scripts/deck_references.py), so WISDEM is not needed here.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import re
import shutil
from collections.abc import Callable

import numpy as np
import pytest
from turbo import errors

pytest.importorskip("openfast_io", reason="the rosco extra (openfast_io) is not installed")
pytest.importorskip("rosco.toolbox.utilities", reason="the rosco extra (rosco) is not installed")

from turbo.turbines import SHIPPED, Turbine, polar_table, shipped_deck  # noqa: E402

DATA = pathlib.Path(__file__).parent / "data"
DECKS = DATA / "decks"
REFS = json.loads((DATA / "deck_surfaces.json").read_text())
FST = {name: DATA.parent.parent / entry["fst"] for name, entry in REFS["decks"].items()}
RPM = math.pi / 30.0


@pytest.fixture(scope="module")
def turbines() -> dict[str, Turbine]:
    return {name: Turbine.from_openfast(path, name=name) for name, path in FST.items()}


def test_the_four_decks_are_the_shipped_names() -> None:
    assert set(FST) == set(SHIPPED)
    assert all(p.is_file() for p in FST.values())


def test_nrel5mw_deck(turbines: dict[str, Turbine]) -> None:
    t = turbines["NREL-5MW"]
    p = t.params
    # Jonkman et al. 2009, NREL/TP-500-38060, Table 1-1: 90 m hub, 63 m tip, 1.5 m hub radius,
    # 2.5 deg precone, 5 deg tilt, 97:1 gearbox, 12.1 rpm rated, 5 MW.
    assert abs(t.hub_height_m - 90.0) < 1e-4
    assert (t.n_blades, t.tip_radius_m, t.hub_radius_m) == (3, 63.0, 1.5)
    assert math.isclose(t.precone_rad, math.radians(2.5)) and math.isclose(t.tilt_rad, math.radians(5.0))
    assert t.overhang_m == -5.0191
    assert (p.gearbox_ratio, p.rated_power_w) == (97.0, 5e6)
    assert abs(p.generator_efficiency - 0.944) < 1e-12
    assert abs(t.rated_generator_speed_rad_s / 97.0 - 12.1 * RPM) < 1e-5
    assert t.rotor.options["precone_deg"] == 2.5 and t.rotor.options["use_cd"] is False
    # The DISCON.IN's WE_Jtot (rotor + N^2 generator) is ElastoDyn's own number for this deck.
    assert abs(p.total_inertia_kg_m2 / 43702538.057 - 1.0) < 1e-9
    assert t.inertia_source == "ElastoDyn blade"


@pytest.mark.parametrize(
    ("name", "tip_m", "hub_height_m", "rated_w"),
    [
        ("IEA-15-240-RWT", 120.97, 150.0, 15e6),
        ("BAR_10", 102.9962678084084, 140.825, 5e6),
        ("NREL_2p8_127", 63.45678601946693, 88.053, 2.8e6),
    ],
)
def test_other_decks(
    turbines: dict[str, Turbine], name: str, tip_m: float, hub_height_m: float, rated_w: float
) -> None:
    t = turbines[name]
    assert t.n_blades == 3 and t.tip_radius_m == tip_m
    assert abs(t.hub_height_m - hub_height_m) < 1e-3
    assert t.params.rated_power_w == rated_w
    assert t.params.rated_power_w > 0 and t.params.total_inertia_kg_m2 > t.hub_inertia_kg_m2
    assert len(t.station_airfoils) == t.rotor.r.size
    assert all(0 <= k < len(t.rotor.airfoils) for k in t.station_airfoils)


def test_polar_table_choice() -> None:
    flaps = [{"UserProp": -10.0}, {"UserProp": 0.0}, {"UserProp": 10.0}]
    assert polar_table(flaps, 3, file="af.dat") == 1
    assert polar_table(flaps, 1, file="af.dat") == 0  # AeroDyn reads the first table only
    assert polar_table(flaps[:1], 2, file="af.dat") == 0
    with pytest.raises(errors.DeckError, match="af.dat: UserProp: "):
        polar_table([{"UserProp": -10.0}, {"UserProp": 10.0}], 3, file="af.dat")
    with pytest.raises(errors.DeckError, match="af.dat: AFTabMod: = 2 interpolates 3 tables"):
        polar_table(flaps, 2, file="af.dat")


def test_aerodyn_defaults_come_from_the_fst(turbines: dict[str, Turbine]) -> None:
    """The IEA 15-MW's AeroDyn says "default" for AirDens and KinVisc: the .fst's 1.225, 1.464e-5."""
    opts = turbines["IEA-15-240-RWT"].rotor.options
    assert opts["air_density_kg_m3"] == 1.225
    assert abs(float(opts["dynamic_viscosity_pa_s"] or 0.0) - 1.225 * 1.464e-5) < 1e-15
    assert turbines["IEA-15-240-RWT"].params.as_dict()["air_density_kg_m3"] == 1.225


def test_nrel_2p8_inertia_matches_its_discon(turbines: dict[str, Turbine]) -> None:
    assert abs(turbines["NREL_2p8_127"].params.total_inertia_kg_m2 / 66347470.49793 - 1.0) < 1e-6


def test_bar10_flap_tables_and_beamdyn_fallback(turbines: dict[str, Turbine]) -> None:
    t = turbines["BAR_10"]
    # Airfoils 21-24 carry three tables (UserProp -10, 0, 10, AFTabMod = 3): the one at 0.
    assert [i for i, k in enumerate(t.polar_tables) if k] == [20, 21, 22, 23]
    assert set(t.polar_tables) == {0, 1}
    # openfast_io cannot read this BeamDyn blade file (no modal-damping block): WE_Jtot.
    assert t.inertia_source.startswith("DISCON.IN WE_Jtot")
    assert abs(t.params.total_inertia_kg_m2 / 311169343.31448 - 1.0) < 1e-9
    assert t.gearbox_efficiency == 0.95


def test_beamdyn_blade_inertia(tmp_path: pathlib.Path, turbines: dict[str, Turbine]) -> None:
    """The 5 MW with BeamDyn blades: its mass from BeamDyn's matrices. ElastoDyn's blade file
    scales its mass by AdjBlMs = 1.04536, so the two agree to that factor."""
    fst = _copy("NREL-5MW", tmp_path)
    _set(fst, "CompElast", "2")
    t = Turbine.from_openfast(fst)
    assert t.inertia_source == "BeamDyn blade"
    ratio = turbines["NREL-5MW"].blade_inertia_kg_m2 / t.blade_inertia_kg_m2
    assert abs(ratio / 1.04536 - 1.0) < 0.01


@pytest.mark.parametrize("name", list(REFS["decks"]))
def test_surface_matches_ccblade(turbines: dict[str, Turbine], name: str) -> None:
    """+-0.002 in Cp on the whole grid, except where some station has several BEM roots
    (the reference lists them): there the two solvers may settle on different ones."""
    entry = REFS["decks"][name]
    tsr, pitch = np.array(REFS["tsr"]), np.array(REFS["pitch_deg"])
    ours = turbines[name].rotor.surface(tsr, pitch, wind_speed_m_s=REFS["wind_speed_m_s"])
    several = np.zeros(ours.cp.shape, dtype=bool)
    for point in entry["several_roots"]:
        if point["stations"]:
            several[np.searchsorted(tsr, point["tsr"]), np.searchsorted(pitch, point["pitch_deg"])] = True
    dcp = np.abs(ours.cp - np.array(entry["ccblade"]["cp"]))
    assert np.max(dcp[~several]) <= 0.002, np.argwhere(dcp > 0.002)
    assert np.max(dcp) <= 0.005
    assert np.max(np.abs(ours.ct - np.array(entry["ccblade"]["ct"]))[~several]) <= 0.005
    assert np.max(np.abs(ours.cq - np.array(entry["ccblade"]["cq"]))[~several]) <= 0.002 / 4
    assert several.sum() <= 0.05 * several.size


def test_shipped_names_resolve() -> None:
    try:
        path = shipped_deck("NREL-5MW")
    except errors.DeckError:
        pytest.skip("the installed rosco has no Examples/Test_Cases")
    a, b = Turbine.shipped("NREL-5MW"), Turbine.from_openfast(FST["NREL-5MW"])
    assert path.name == "NREL-5MW.fst" and a.params.to_toml() == b.params.to_toml()
    assert a.name == "NREL-5MW"
    with pytest.raises(errors.DeckError, match="not a built-in deck"):
        shipped_deck("NREL-6MW")


def test_rotor_options_override(turbines: dict[str, Turbine]) -> None:
    t = Turbine.from_openfast(FST["NREL-5MW"], tilt_deg=0.0, precone_deg=0.0)
    assert t.rotor.options["tilt_deg"] == 0.0 and t.rotor.n_sectors == 1
    assert t.tilt_rad == turbines["NREL-5MW"].tilt_rad  # the deck's geometry is kept


# --- malformed and unsupported decks ------------------------------------------------------


def _copy(name: str, tmp: pathlib.Path) -> pathlib.Path:
    """A copy of one test deck (with its siblings, for decks that reach up a folder)."""
    top = FST[name].relative_to(DECKS).parts[0]
    shutil.copytree(DECKS / top, tmp / top)
    return tmp / FST[name].relative_to(DECKS)


def _set(path: pathlib.Path, key: str, value: str) -> None:
    """Sets the value of the line whose key is ``key`` (``value key`` or ``value ! key``)."""
    text = path.read_text()
    pattern = re.compile(rf"^(\s*)(\S+)(\s+(?:!\s*)?{re.escape(key)}(?=\s))", flags=re.M)
    new, n = pattern.subn(lambda m: f"{m.group(1)}{value}{m.group(3)}", text, count=1)
    assert n == 1, f"{path.name} has no line for {key}"
    path.write_text(new)


def _blade_id(path: pathlib.Path) -> None:
    lines = path.read_text().splitlines()
    cols = lines[6].split()
    cols[6] = "99"
    lines[6] = "  ".join(cols)
    path.write_text("\n".join(lines) + "\n")


ED = "NRELOffshrBsline5MW_Onshore_ElastoDyn.dat"
AD = "NRELOffshrBsline5MW_Onshore_AeroDyn15.dat"
SD = "NRELOffshrBsline5MW_Onshore_ServoDyn.dat"
BLADE = "NRELOffshrBsline5MW_AeroDyn_blade.dat"
EDIT = Callable[[pathlib.Path], None]

VARIANTS: list[tuple[str, str, EDIT, str, str]] = [
    # (id, deck, edit of the deck's folder, file named, key named)
    ("aerodisk", "NREL-5MW", lambda d: _set(d / "NREL-5MW.fst", "CompAero", "1"), "NREL-5MW.fst", "CompAero"),
    (
        "simple-elastodyn",
        "NREL-5MW",
        lambda d: _set(d / "NREL-5MW.fst", "CompElast", "3"),
        "NREL-5MW.fst",
        "CompElast",
    ),
    (
        "beamdyn-only-blade-missing",
        "NREL-5MW",
        lambda d: (
            _set(d / "NREL-5MW.fst", "CompElast", "2"),
            (d / "NRELOffshrBsline5MW_BeamDyn.dat").unlink(),
        ),
        "NREL-5MW.fst",
        "BDBldFile(1)",
    ),
    (
        "no-servodyn",
        "NREL-5MW",
        lambda d: _set(d / "NREL-5MW.fst", "CompServo", "0"),
        "NREL-5MW.fst",
        "CompServo",
    ),
    ("missing-elastodyn", "NREL-5MW", lambda d: (d / ED).unlink(), "NREL-5MW.fst", "EDFile"),
    ("missing-aerodyn", "NREL-5MW", lambda d: (d / AD).unlink(), "NREL-5MW.fst", "AeroFile"),
    ("missing-ad-blade", "NREL-5MW", lambda d: (d / BLADE).unlink(), AD, "ADBlFile(1)"),
    ("missing-polar", "NREL-5MW", lambda d: (d / "Airfoils" / "DU21_A17.dat").unlink(), AD, "AFNames(7)"),
    (
        "missing-ed-blade",
        "NREL-5MW",
        lambda d: (d / "NRELOffshrBsline5MW_Blade.dat").unlink(),
        ED,
        "BldFile(1)",
    ),
    ("missing-discon", "NREL-5MW", lambda d: (d / "DISCON.IN").unlink(), SD, "DLL_InFile"),
    ("olaf-wake", "NREL-5MW", lambda d: _set(d / AD, "Wake_Mod", "3"), AD, "Wake_Mod"),
    ("drag-in-one-induction", "NREL-5MW", lambda d: _set(d / AD, "TIDrag", "True"), AD, "TIDrag"),
    ("airfoil-id-out-of-range", "NREL-5MW", lambda d: _blade_id(d / BLADE), BLADE, "BlAFID"),
    ("gearbox-not-a-number", "NREL-5MW", lambda d: _set(d / ED, "GBRatio", "abc"), ED, "GBRatio"),
    ("tip-inside-hub", "NREL-5MW", lambda d: _set(d / ED, "TipRad", "1.0"), ED, "TipRad"),
    ("uneven-precone", "NREL-5MW", lambda d: _set(d / ED, "PreCone(2)", "-3.0"), ED, "PreCone(2)"),
    ("generator-efficiency", "NREL-5MW", lambda d: _set(d / SD, "GenEff", "120"), SD, "GenEff"),
    ("simple-pitch-control", "NREL-5MW", lambda d: _set(d / SD, "PCMode", "0"), SD, "PCMode"),
    (
        "negative-rated-power",
        "NREL-5MW",
        lambda d: _set(d / "DISCON.IN", "VS_RtPwr", "-5e6"),
        "DISCON.IN",
        "VS_RtPwr",
    ),
    (
        "trip-below-rated",
        "NREL-5MW",
        lambda d: _set(d / "DISCON.IN", "SD_MaxGenSpd", "100.0"),
        "DISCON.IN",
        "SD_MaxGenSpd",
    ),
    (
        "re-interpolated-flap-tables",
        "BAR_10",
        lambda d: _set(d / "BAR_10_AeroDyn15.dat", "AFTabMod", "2"),
        "BAR_10_AeroDyn15_Polar_20.dat",
        "AFTabMod",
    ),
    (
        "beamdyn-blade-file-missing",
        "BAR_10",
        lambda d: (d / "BAR_10_BeamDyn_Blade.dat").unlink(),
        "BAR_10_BeamDyn.dat",
        "BldFile",
    ),
]


@pytest.mark.parametrize(("case", "deck", "edit", "file", "key"), VARIANTS, ids=[v[0] for v in VARIANTS])
def test_bad_deck_names_file_and_key(
    tmp_path: pathlib.Path, case: str, deck: str, edit: EDIT, file: str, key: str
) -> None:
    fst = _copy(deck, tmp_path)
    edit(fst.parent)
    with pytest.raises(errors.DeckError) as info:
        Turbine.from_openfast(fst)
    e = info.value
    assert (pathlib.Path(e.path).name, e.key) == (file, key), str(e)
    assert str(e).startswith(f"{e.path}: {key}: ")
    assert isinstance(e, errors.TurboError) and isinstance(e, ValueError)


def test_deck_error_pickles() -> None:
    import pickle

    e = errors.DeckError("a.fst", "CompAero", "= 1")
    back = pickle.loads(pickle.dumps(e))
    assert (back.path, back.key, str(back)) == ("a.fst", "CompAero", "a.fst: CompAero: = 1")


@pytest.mark.parametrize(
    ("edit", "names"),
    [
        (lambda p: p.write_text(""), "unexpected end of file"),
        (lambda p: _set(p, "NumAlf", "192"), "NumAlf = 192 but only"),
        (lambda p: os.truncate(p, 20_000_000), "20,000,000 bytes"),
    ],
    ids=["empty", "numalf-beyond-the-rows", "oversized"],
)
def test_a_polar_file_openfast_io_would_hang_on_is_refused(
    tmp_path: pathlib.Path, edit: Callable[[pathlib.Path], None], names: str
) -> None:
    """Issue 27's fuzz pass: openfast_io's reader loops for ever on these; turbo's reader names
    the file first."""
    fst = _copy("NREL-5MW", tmp_path)
    polar = fst.parent / "Airfoils" / "DU21_A17.dat"
    edit(polar)
    with pytest.raises(errors.DeckError, match=names) as e:
        Turbine.from_openfast(fst)
    assert str(e.value).startswith(str(polar))
