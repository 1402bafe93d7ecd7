"""Turbines from their OpenFAST decks: the rotor for BEM and the plant's parameters.

``Turbine.from_openfast("model.fst")`` reads the deck with NREL's ``openfast_io`` readers (the
``rosco`` extra: ``pip install 'turbo-wind[rosco]'``; ``decks`` is its older name) and returns turbo's own objects: a
`turbo.bem.Rotor` and a `turbo.plant.TurbineParams`, with the facts the plant has no field for
beside them. What is read, from where:

- ElastoDyn: blade count, tip and hub radius, precone, shaft tilt, overhang, hub height
  (``TowerHt + Twr2Shft + OverHang sin(ShftTilt)``), gearbox ratio and efficiency, hub and
  generator inertia, and the blades' inertia from the ElastoDyn blade file's mass density;
- AeroDyn 15: air density and viscosity, the BEM switches, the blade (``BlSpn``, ``BlChord``,
  ``BlTwist``, ``BlAFID``) and one polar table per airfoil (`polar_table`);
- ServoDyn: generator efficiency and the DISCON.IN it passes to the controller;
- DISCON.IN (read with ROSCO's ``read_DISCON``, the reader ``openfast_io`` itself uses): rated
  power and generator speed, torque and pitch limits and rates, the over-speed shutdown.

Each problem raises `turbo.errors.DeckError`, naming the file and the key.
"""

from __future__ import annotations

import dataclasses
import functools
import io
import math
import os
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from turbo._core import Airfoil, Rotor, TurbineParams
from turbo.errors import ConfigError, DeckError
from turbo.plant import EnvSpec, spec_from_keywords

__all__ = ["SHIPPED", "Turbine", "polar_table", "resolve_turbine", "shipped_deck", "spec_with_turbine"]

#: Built-in names: the decks the ``rosco`` wheel ships under ``Examples/Test_Cases/``.
SHIPPED: dict[str, str] = {
    "NREL-5MW": "NREL-5MW/NREL-5MW.fst",
    "IEA-15-240-RWT": "IEA-15-240-RWT/IEA-15-240-RWT-Monopile/IEA-15-240-RWT-Monopile.fst",
    "BAR_10": "BAR_10/BAR_10.fst",
    "NREL_2p8_127": "NREL_2p8_127/NREL-2p8-127.fst",
}

#: How to install what reading decks and running ROSCO need (the ``rosco`` extra; ``decks`` is
#: its older name, kept as an alias).
INSTALL_HINT = "pip install 'turbo-wind[rosco]'"


def shipped_deck(name: str) -> pathlib.Path:
    """The ``.fst`` of a built-in deck (`SHIPPED`), in the installed ``rosco`` wheel."""
    if name not in SHIPPED:
        raise DeckError(name, "name", f"is not a built-in deck; known: {', '.join(SHIPPED)}")
    try:
        import rosco
    except ImportError as e:
        raise DeckError(name, "name", f"built-in decks come with rosco: {INSTALL_HINT}") from e
    path = pathlib.Path(rosco.__file__).parents[1] / "Examples" / "Test_Cases" / SHIPPED[name]
    if not path.is_file():
        raise DeckError(path, "name", f"the installed rosco has no deck {name!r}")
    return path


def polar_table(tables: Sequence[Mapping[str, Any]], tab_mod: int, *, file: str) -> int:
    """Which of an airfoil file's tables steady BEM uses, as AeroDyn itself would.

    ``AFTabMod = 1`` uses the first table; ``AFTabMod = 3`` interpolates in ``UserProp``,
    which OpenFAST holds at 0 (it moves only with active flaps), so the table at
    ``UserProp = 0``. ``AFTabMod = 2`` (interpolation in Reynolds number) with tables at
    several Reynolds numbers has no single table and is refused.
    """
    if len(tables) == 1 or tab_mod == 1:
        return 0
    if tab_mod == 3:
        for i, t in enumerate(tables):
            if _number(t, "UserProp", file) == 0.0:
                return i
        raise DeckError(file, "UserProp", "AFTabMod = 3 needs a table at UserProp = 0")
    raise DeckError(
        file, "AFTabMod", f"= {tab_mod} interpolates {len(tables)} tables in Re; steady BEM needs one table"
    )


@dataclasses.dataclass(frozen=True, eq=False)
class Turbine:
    """One turbine from its deck: the rotor, the plant's parameters, and what else the deck says.

    Angles in radians (ElastoDyn signs turned into turbo's: ``precone_rad`` and ``tilt_rad``
    are positive for an upwind rotor coned and tilted away from the tower).
    """

    name: str
    source: pathlib.Path
    rotor: Rotor
    params: TurbineParams
    hub_height_m: float
    precone_rad: float
    tilt_rad: float
    overhang_m: float
    hub_inertia_kg_m2: float
    blade_inertia_kg_m2: float
    #: Where the blades' inertia comes from (`_blade_inertia`).
    inertia_source: str
    gearbox_efficiency: float
    rated_generator_speed_rad_s: float
    min_generator_torque_nm: float
    max_prebend_m: float
    #: Per airfoil file: the index of the polar table the rotor uses (`polar_table`).
    polar_tables: tuple[int, ...]
    #: Per BEM station (``rotor.r``): the index of its airfoil in ``rotor.airfoils``.
    station_airfoils: tuple[int, ...]
    #: The torque schedule's lowest generator speed (DISCON.IN's ``VS_MinOMSpd``), rad/s; None
    #: where the deck gives none (the plant then takes the NREL 5-MW's proportion of rated).
    min_generator_speed_rad_s: float | None = None
    #: The pitch below rated (DISCON.IN's ``PC_FinePit``), rad; None: the minimum pitch.
    fine_pitch_rad: float | None = None
    #: Cut-in and cut-out wind speeds, m/s. An OpenFAST deck does not state them: None means
    #: the plant's defaults, 3 and 25 m/s (docs/plant.md); `from_openfast` takes them as keywords.
    cut_in_wind_m_s: float | None = None
    cut_out_wind_m_s: float | None = None
    #: The baseline's pitch loop, as `EnvSpec(turbine=...)` tunes it: natural frequency, rad/s,
    #: and damping ratio; None: Jonkman's 0.6 rad/s and 0.7 (docs/plant.md). A deck does not
    #: state them; ROSCO's tuning files do (``omega_pc``, ``zeta_pc``).
    pitch_natural_frequency_rad_s: float | None = None
    pitch_damping_ratio: float | None = None
    #: The DISCON.IN that the deck's ServoDyn passes to its controller (``DLL_InFile``): what
    #: `turbo.controllers.Rosco` runs on this turbine. None for a turbine not read from a deck.
    discon_path: pathlib.Path | None = None
    #: The structural plant's properties (`EnvSpec(plant="structural")`), from the deck's
    #: ElastoDyn tower, blade and main files (`_structure`); None: the rigid plant only.
    structure: Mapping[str, Any] | None = None
    #: The deck's ElastoDyn initial conditions as `EnvSpec(initial="given")`'s
    #: ``initial_conditions`` (rotor speed, pitch, tower-top deflections): what
    #: ``initial="deck"`` starts from (`spec_with_turbine`). None for a turbine not read from a deck.
    initial_conditions: Mapping[str, float] | None = None

    @property
    def n_blades(self) -> int:
        return self.rotor.n_blades

    @property
    def tip_radius_m(self) -> float:
        return self.rotor.tip_radius

    @property
    def hub_radius_m(self) -> float:
        return self.rotor.hub_radius

    @classmethod
    def shipped(cls, name: str, **kwargs: Any) -> Turbine:
        """A built-in deck by name (`SHIPPED`); keywords as `from_openfast`."""
        return cls.from_openfast(shipped_deck(name), name=name, **kwargs)

    @classmethod
    def from_openfast(
        cls,
        fst: str | pathlib.Path,
        *,
        name: str | None = None,
        polar_fit: str = "smoothing",
        cut_in_wind_m_s: float | None = None,
        cut_out_wind_m_s: float | None = None,
        **rotor_options: float | bool | int | None,
    ) -> Turbine:
        """Reads an OpenFAST deck from its ``.fst``.

        ``rotor_options`` override the BEM options taken from the deck (`turbo.bem.Rotor`'s:
        ``precone_deg``, ``tilt_deg``, ``tip_loss``, ``n_sectors``, ...). ``cut_in_wind_m_s``
        and ``cut_out_wind_m_s`` set the operating range, which no OpenFAST file states (None:
        the plant's 3 and 25 m/s).
        """
        deck = _read(pathlib.Path(fst))
        fields = _turbine_fields(deck, polar_fit, dict(rotor_options))
        return cls(
            name=name or pathlib.Path(fst).stem,
            source=pathlib.Path(fst),
            cut_in_wind_m_s=cut_in_wind_m_s,
            cut_out_wind_m_s=cut_out_wind_m_s,
            **fields,
        )


@functools.lru_cache(maxsize=8)
def _read_once(deck: str) -> Turbine:
    return Turbine.shipped(deck) if deck in SHIPPED else Turbine.from_openfast(deck)


def resolve_turbine(turbine: str | os.PathLike[str] | Turbine) -> Turbine:
    """``turbine`` itself, or the deck it names: a shipped name (`SHIPPED`) or a ``.fst`` path,
    each read once per process.

    Raises:
        ConfigError: ``turbine`` is of another type.
        DeckError: the deck cannot be read; the message names the file and the key.
    """
    if isinstance(turbine, Turbine):
        return turbine
    if isinstance(turbine, str | os.PathLike):
        return _read_once(os.fspath(turbine))
    raise ConfigError(
        f"turbine must be a shipped deck's name ({', '.join(SHIPPED)}), a .fst path or a Turbine, "
        f"got {type(turbine).__name__}"
    )


def spec_with_turbine(**kwargs: Any) -> EnvSpec:
    """`turbo.plant.spec_from_keywords`, with ``turbine`` also accepted as a deck's name or path
    (`resolve_turbine`): what the Gymnasium envs and the configs call, so that
    ``gym.make("turbo/Turbine-v0", turbine="IEA-15-240-RWT")`` keeps picklable keywords. With
    ``initial="deck"``, episodes start from the deck's ElastoDyn initial conditions
    (`Turbine.initial_conditions`)."""
    if kwargs.get("turbine") is not None:
        kwargs["turbine"] = resolve_turbine(kwargs["turbine"])
    if kwargs.get("initial") == "deck":
        # The deck's ElastoDyn initial state, as `EnvSpec(initial="given")` takes it.
        turbine = kwargs.get("turbine")
        conditions = getattr(turbine, "initial_conditions", None)
        if conditions is None:
            raise ConfigError(
                "initial='deck' starts from an OpenFAST deck's ElastoDyn initial conditions: give "
                "turbine= a deck (a .fst path or a shipped deck's name)"
            )
        if kwargs.get("initial_conditions") is not None:
            raise ConfigError(
                "initial='deck' takes the deck's initial conditions; give no initial_conditions"
            )
        kwargs["initial"], kwargs["initial_conditions"] = "given", dict(conditions)
    return spec_from_keywords(**kwargs)


# --- reading ------------------------------------------------------------------------------


@dataclasses.dataclass
class _Deck:
    fst: pathlib.Path
    vt: dict[str, Any]
    files: dict[str, str]  # module -> path
    unread_blade: str  # why openfast_io could not read the BeamDyn blade, if it could not


def _reader_class() -> Any:
    try:
        from openfast_io.FAST_reader import InputReader_OpenFAST
    except ImportError as e:
        raise DeckError(
            "openfast_io", "import", f"reading OpenFAST decks needs openfast_io: {INSTALL_HINT}"
        ) from e

    class _Reader(InputReader_OpenFAST):  # type: ignore[misc]
        def read_AeroDynCoord(self) -> None:  # noqa: N802
            """Airfoil shapes: BEM needs none, so their files need not exist."""

    return _Reader


def _exists(path: str | pathlib.Path, referrer: str | pathlib.Path, key: str) -> str:
    if not pathlib.Path(path).is_file():
        raise DeckError(referrer, key, f"names {path}, which does not exist")
    return str(path)


def _run(file: str | pathlib.Path, step: Any) -> None:
    """One openfast_io reader; its failures become a DeckError that names the file."""
    try:
        step()
    except (ValueError, IndexError, KeyError, TypeError, OSError) as e:
        tb = e.__traceback__
        while tb is not None:  # the readers open files without `with`
            for v in tb.tb_frame.f_locals.values():
                if isinstance(v, io.IOBase):
                    v.close()
            tb = tb.tb_next
        raise DeckError(file, "(layout)", f"openfast_io could not read it: {type(e).__name__}: {e}") from e


def _read(fst: pathlib.Path) -> _Deck:
    reader = _reader_class()()
    reader.FAST_InputFile = fst.name
    reader.FAST_directory = str(fst.parent)
    _exists(fst, fst, "fst")
    _run(fst, reader.read_MainInput)
    vt: dict[str, Any] = reader.fst_vt
    main = vt["Fst"]
    for key, want, meaning in (
        ("CompAero", 2, "AeroDyn (2)"),
        ("CompServo", 1, "ServoDyn (1)"),
    ):
        if main.get(key) != want:
            raise DeckError(fst, key, f"= {main.get(key)}; turbo needs {meaning}")
    if main.get("CompElast") not in (1, 2):
        raise DeckError(fst, "CompElast", f"= {main.get('CompElast')}; turbo reads ElastoDyn (1 or 2)")
    if main.get("MHK", 0) not in (0, "0"):
        raise DeckError(fst, "MHK", "marine turbines are not supported")
    files: dict[str, str] = {}
    unread = ""
    files["ElastoDyn"] = _exists(fst.parent / main["EDFile"], fst, "EDFile")
    _run(files["ElastoDyn"], lambda: reader.read_ElastoDyn(files["ElastoDyn"]))
    ed = vt["ElastoDyn"]
    n_blades = _integer(ed, "NumBl", files["ElastoDyn"])
    if main["CompElast"] == 1:
        blade = {ed.get(f"BldFile{k}") for k in (1, 2, 3)[:n_blades]}
        if len(blade) > 1:
            raise DeckError(
                files["ElastoDyn"], "BldFile(2)", "blades differ; turbo's rotor has identical blades"
            )
        files["ElastoDynBlade"] = _exists(
            pathlib.Path(files["ElastoDyn"]).parent / str(blade.pop()), files["ElastoDyn"], "BldFile(1)"
        )
        _run(files["ElastoDynBlade"], lambda: reader.read_ElastoDynBlade(files["ElastoDynBlade"]))
    else:
        blade = {main.get(f"BDBldFile({k})") for k in (1, 2, 3)[:n_blades]}
        if len(blade) > 1:
            raise DeckError(fst, "BDBldFile(2)", "blades differ; turbo's rotor has identical blades")
        files["BeamDyn"] = _exists(fst.parent / str(blade.pop()), fst, "BDBldFile(1)")
        try:
            _run(files["BeamDyn"], lambda: reader.read_BeamDyn(files["BeamDyn"]))
            files["BeamDynBlade"] = str(
                pathlib.Path(files["BeamDyn"]).parent / str(vt["BeamDyn"][0].get("BldFile"))
            )
        except DeckError as e:
            if isinstance(e.__cause__, FileNotFoundError):
                raise DeckError(
                    files["BeamDyn"], "BldFile", f"names {e.__cause__.filename}, which does not exist"
                ) from e
            unread = str(e)
        # ElastoDyn still names a blade file; where it is there, its mass is the structural
        # plant's when BeamDyn's blade is unread (`_structure`).
        named = pathlib.Path(files["ElastoDyn"]).parent / str(ed.get("BldFile1", ""))
        if unread and ed.get("BldFile1") and named.is_file():
            files["ElastoDynBlade"] = str(named)
            _run(files["ElastoDynBlade"], lambda: reader.read_ElastoDynBlade(files["ElastoDynBlade"]))
    for key in ("ElastoDynBlade", "BeamDyn", "BeamDynBlade"):
        if isinstance(vt[key], list):
            vt[key] = vt[key][0]
    tower = pathlib.Path(files["ElastoDyn"]).parent / str(ed.get("TwrFile", ""))
    if ed.get("TwrFile") and tower.is_file():
        files["ElastoDynTower"] = str(tower)
        _run(files["ElastoDynTower"], lambda: reader.read_ElastoDynTower(files["ElastoDynTower"]))

    files["AeroDyn"] = _exists(fst.parent / main["AeroFile"], fst, "AeroFile")
    _check_aerodyn_references(reader, files["AeroDyn"])
    _run(files["AeroDyn"], reader.read_AeroDyn)
    files["ServoDyn"] = _exists(fst.parent / main["ServoFile"], fst, "ServoFile")
    _run(files["ServoDyn"], reader.read_ServoDyn)
    sd = vt["ServoDyn"]
    for key in ("PCMode", "VSContrl"):
        if sd.get(key) != 5:
            raise DeckError(
                files["ServoDyn"], key, f"= {sd.get(key)}; turbo reads limits from a DISCON controller (5)"
            )
    files["DISCON"] = _exists(sd["DLL_InFile"], files["ServoDyn"], "DLL_InFile")
    try:
        from rosco.toolbox.utilities import read_DISCON
    except ImportError as e:
        raise DeckError(files["DISCON"], "import", f"reading DISCON.IN needs rosco: {INSTALL_HINT}") from e
    _run(files["DISCON"], lambda: vt.__setitem__("DISCON_in", read_DISCON(files["DISCON"])))
    return _Deck(fst=fst, vt=vt, files=files, unread_blade=unread)


def _check_aerodyn_references(reader: Any, ad_file: str) -> None:
    """Reads the AeroDyn file alone first, so that a missing blade or polar file is named."""
    probe = _reader_class()()
    probe.FAST_directory = reader.FAST_directory
    probe.fst_vt["Fst"] = reader.fst_vt["Fst"]
    probe.fst_vt["ElastoDyn"] = reader.fst_vt["ElastoDyn"]
    probe.read_AeroDynBlade = lambda *a, **k: None
    probe.read_AeroDynPolar = lambda *a, **k: None
    _run(ad_file, probe.read_AeroDyn)
    ad = probe.fst_vt["AeroDyn"]
    base = pathlib.Path(reader.FAST_directory) / reader.fst_vt["Fst"]["AeroFile_path"]
    names = {ad.get(f"ADBlFile{k}") for k in (1, 2, 3)[: reader.fst_vt["ElastoDyn"]["NumBl"]]}
    if len(names) > 1:
        raise DeckError(ad_file, "ADBlFile(2)", "blades differ; turbo's rotor has identical blades")
    _exists(base / str(ad["ADBlFile1"]), ad_file, "ADBlFile(1)")
    for i, af in enumerate(ad["AFNames"]):
        _exists(af, ad_file, f"AFNames({i + 1})")
        _check_polar(af)


#: The largest polar file read, bytes: a real one is tens of kB.
MAX_POLAR_BYTES = 10_000_000


def _check_polar(path: str) -> None:
    """A polar file read by turbo's own reader before openfast_io reads it: that reader loops
    for ever on an empty file or on fewer rows than `NumAlf` says, so a file it would hang on is
    refused here, naming the file and the line."""
    from turbo.errors import ParseError, PolarError

    size = pathlib.Path(path).stat().st_size
    if size > MAX_POLAR_BYTES:
        raise DeckError(path, "(size)", f"is {size:,} bytes; a polar file is at most {MAX_POLAR_BYTES:,}")
    try:
        Airfoil.from_file(path)
    except PolarError:
        pass  # read, but not fitted as a lone polar: the deck's reading handles its tables
    except ParseError as e:
        msg = str(e).removeprefix(f"{path}:")
        raise DeckError(path, "(polar)", f"line {msg}" if msg[:1].isdigit() else msg.strip()) from e


# --- values -------------------------------------------------------------------------------


def _number(section: Mapping[str, Any], key: str, file: str | pathlib.Path) -> float:
    v = section.get(key)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise DeckError(file, key, f"= {v!r}; a finite number is needed")
    return float(v)


def _integer(section: Mapping[str, Any], key: str, file: str | pathlib.Path) -> int:
    v = _number(section, key, file)
    if v != int(v) or v < 1:
        raise DeckError(file, key, f"= {v}; a positive integer is needed")
    return int(v)


def _flag(section: Mapping[str, Any], key: str, file: str | pathlib.Path) -> bool:
    v = section.get(key)
    if not isinstance(v, bool):
        raise DeckError(file, key, f"= {v!r}; True or False is needed")
    return v


def _positive(section: Mapping[str, Any], key: str, file: str | pathlib.Path) -> float:
    v = _number(section, key, file)
    if not v > 0.0:
        raise DeckError(file, key, f"= {v}; must be > 0")
    return v


def _array(section: Mapping[str, Any], key: str, file: str | pathlib.Path) -> npt.NDArray[np.float64]:
    try:
        a = np.asarray(section.get(key), dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise DeckError(file, key, "has entries that are not numbers") from e
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise DeckError(file, key, "must be a non-empty column of finite numbers")
    return a


def _default(value: Any, fallback: Any) -> Any:
    """AeroDyn's ``"default"`` entries take the main file's value."""
    return fallback if isinstance(value, str) and "default" in value.lower() else value


def _blade_inertia(deck: _Deck) -> tuple[float, str]:
    """All blades' inertia about the shaft, kg m^2, as ElastoDyn computes it (its ``RotIner``
    less ``HubIner``): each blade's second moment of mass about the rotor apex, times
    cos^2(precone). The mass is ElastoDyn's (``BldNodes`` equal elements at their mid-points,
    ``BMassDen * AdjBlMs`` interpolated linearly, plus ``TipMass``) or, where BeamDyn models
    the blades, BeamDyn's (the mass per length of each station's mass matrix, along the
    reference axis). Where openfast_io cannot read the BeamDyn blade, the blades' inertia is
    what the controller assumes: DISCON's ``WE_Jtot`` less the generator and the hub."""
    ed, files = deck.vt["ElastoDyn"], deck.files
    ed_file = files["ElastoDyn"]
    if deck.unread_blade:
        jtot = _positive(deck.vt["DISCON_in"], "WE_Jtot", files["DISCON"])
        ratio, gen = _positive(ed, "GBRatio", ed_file), _number(ed, "GenIner", ed_file)
        blades = jtot - ratio**2 * gen - _number(ed, "HubIner", ed_file)
        if not blades > 0:
            raise DeckError(files["DISCON"], "WE_Jtot", "is below the hub and generator inertia")
        return blades, f"DISCON.IN WE_Jtot; BeamDyn's blade is unread ({deck.unread_blade})"
    n_blades = _integer(ed, "NumBl", ed_file)
    hub_r, tip_r = _number(ed, "HubRad", ed_file), _number(ed, "TipRad", ed_file)
    length, eta, density, tip_mass, source = _blade_mass(deck)
    n_el = _integer(ed, "BldNodes", ed_file)
    node = (np.arange(n_el) + 0.5) * (length / n_el)
    mass = np.interp(node / length, eta, density) * (length / n_el)
    second = float(np.sum(mass * (node + hub_r) ** 2))
    total = 0.0
    for k in range(1, n_blades + 1):
        cone = math.radians(_number(ed, f"PreCone({k})", ed_file))
        total += (second + tip_mass[k - 1] * tip_r**2) * math.cos(cone) ** 2
    return total, source


def _blade_mass(deck: _Deck) -> tuple[float, np.ndarray, np.ndarray, list[float], str]:
    """One blade's length, m, its stations as fractions of it, the mass per length there, kg/m
    (ElastoDyn's ``BMassDen * AdjBlMs``, or BeamDyn's along its reference axis), the blades' tip
    masses, kg, and which file they come from."""
    ed, files = deck.vt["ElastoDyn"], deck.files
    ed_file = files["ElastoDyn"]
    n_blades = _integer(ed, "NumBl", ed_file)
    hub_r, tip_r = _number(ed, "HubRad", ed_file), _number(ed, "TipRad", ed_file)
    if "BeamDynBlade" in files:
        bd_file, bl_file = files["BeamDyn"], files["BeamDynBlade"]
        kp = np.concatenate(
            [np.column_stack([m["kp_xr"], m["kp_yr"], m["kp_zr"]]) for m in deck.vt["BeamDyn"]["members"]]
        )
        length = float(np.sum(np.linalg.norm(np.diff(kp, axis=0), axis=1)))
        if not length > 0:
            raise DeckError(bd_file, "kp_zr", "the reference axis has no length")
        blade = deck.vt["BeamDynBlade"]
        eta = _array(blade, "radial_stations", bl_file)
        density = np.asarray(blade["beam_inertia"], dtype=np.float64)[:, 0, 0]
        tip_mass = [0.0] * n_blades
        source = "BeamDyn blade"
    else:
        bl_file = files["ElastoDynBlade"]
        blade = deck.vt["ElastoDynBlade"]
        length = tip_r - hub_r
        eta = _array(blade, "BlFract", bl_file)
        density = _blade_column(bl_file, "BMassDen", _array(blade, "BMassDen", bl_file))
        density = density * _positive(blade, "AdjBlMs", bl_file)
        tip_mass = [_number(ed, f"TipMass({k})", ed_file) for k in range(1, n_blades + 1)]
        source = "ElastoDyn blade"
    if eta.size != density.size or np.any(np.diff(eta) < 0):
        raise DeckError(bl_file, "BlFract", "stations must not decrease, with one mass density at each")
    if not np.all(density >= 0):
        raise DeckError(bl_file, "BMassDen", "must be >= 0")
    return length, eta, density, tip_mass, source


def _initial_conditions(deck: _Deck) -> dict[str, float]:
    """ElastoDyn's initial conditions (``RotSpeed``, ``BlPitch(1)``, ``TTDspFA``, ``TTDspSS``) in
    `EnvSpec`'s ``initial_conditions`` keys; the tower-top ones only where they are not zero
    (the rigid plant refuses them)."""
    ed, ed_file = deck.vt["ElastoDyn"], deck.files["ElastoDyn"]
    out = {
        "rotor_speed_rad_s": _number(ed, "RotSpeed", ed_file) * math.pi / 30.0,
        "pitch_deg": _number(ed, "BlPitch1", ed_file),
    }
    for key, name in (("tower_top_fa_m", "TTDspFA"), ("tower_top_ss_m", "TTDspSS")):
        value = _number(ed, name, ed_file)
        if value != 0.0:
            out[key] = value
    return out


def _blade_column(file: str, name: str, read: np.ndarray) -> np.ndarray:
    """Column ``name`` of an ElastoDyn blade file's distributed properties. openfast_io reads
    the v5 layout (``BlFract StrcTwst BMassDen ...``); a file in the older layout, with a
    ``PitchAxis`` column second, is read here by its header (``read``: openfast_io's column)."""
    lines = pathlib.Path(file).read_text(errors="replace").splitlines()
    for i, line in enumerate(lines):
        names = line.split()
        if names[:1] == ["BlFract"] and "PitchAxis" in names and name in names:
            k = names.index(name)
            rows = [ln.split() for ln in lines[i + 2 : i + 2 + read.size]]
            try:
                return np.array([float(r[k]) for r in rows])
            except (IndexError, ValueError) as e:
                raise DeckError(
                    file, name, f"the table under line {i + 1} has no number in column {k + 1}"
                ) from e
    return read


def _structure(deck: _Deck) -> dict[str, Any] | None:
    """The structural plant's properties from the deck's ElastoDyn files (the tower file with
    its adjustment factors applied, the nacelle, hub and yaw-bearing masses, the blades' mass
    from `_blade_mass`, the drivetrain's spring and damper), in the core's layout
    (`StructuralProperties`, docs/structure.md). The tower is the flexible length above
    ``TowerBsHt``: a substructure below it (a monopile's) is rigid. Where BeamDyn's blade is
    unread, the ElastoDyn blade file the deck names gives the mass. None where the deck has no
    tower file, or no blade mass at all."""
    if "ElastoDynTower" not in deck.files or (deck.unread_blade and "ElastoDynBlade" not in deck.files):
        return None
    vt, files = deck.vt, deck.files
    ed, ed_file = vt["ElastoDyn"], files["ElastoDyn"]
    tw, tw_file = vt["ElastoDynTower"], files["ElastoDynTower"]
    length, eta, density, _, _ = _blade_mass(deck)
    cone = {_number(ed, f"PreCone({k})", ed_file) for k in range(1, _integer(ed, "NumBl", ed_file) + 1)}
    if len(cone) > 1:
        raise DeckError(ed_file, "PreCone(2)", "blades coned differently; turbo's rotor has one cone")

    def shape(key: str) -> list[float]:
        coefficients = _array(tw, key, tw_file)
        if coefficients.size != 5:
            raise DeckError(tw_file, key, f"has {coefficients.size} coefficients; x^2 to x^6 are 5")
        return [float(c) for c in coefficients]

    fa_tune, ss_tune = _positive(tw, "FAStTunr1", tw_file), _positive(tw, "SSStTunr1", tw_file)
    height = _number(ed, "TowerHt", ed_file) - _number(ed, "TowerBsHt", ed_file)
    if not height > 0:
        raise DeckError(ed_file, "TowerHt", "must be above TowerBsHt")
    return {
        "tower": {
            "height_m": height,
            "station_fraction": _array(tw, "HtFract", tw_file).tolist(),
            "mass_density_kg_m": (
                _array(tw, "TMassDen", tw_file) * _positive(tw, "AdjTwMa", tw_file)
            ).tolist(),
            "fa_stiffness_n_m2": (
                _array(tw, "TwFAStif", tw_file) * _positive(tw, "AdjFASt", tw_file) * fa_tune
            ).tolist(),
            "ss_stiffness_n_m2": (
                _array(tw, "TwSSStif", tw_file) * _positive(tw, "AdjSSSt", tw_file) * ss_tune
            ).tolist(),
            "fa_mode_shape": shape("TwFAM1Sh"),
            "ss_mode_shape": shape("TwSSM1Sh"),
            "fa_damping_ratio": _number(tw, "TwrFADmp1", tw_file) / 100.0,
            "ss_damping_ratio": _number(tw, "TwrSSDmp1", tw_file) / 100.0,
        },
        "nacelle_rotor": {
            "tower_top_to_shaft_m": _number(ed, "Twr2Shft", ed_file),
            "overhang_m": _number(ed, "OverHang", ed_file),
            "shaft_tilt_rad": math.radians(_number(ed, "ShftTilt", ed_file)),
            "precone_rad": math.radians(cone.pop()),
            "hub_radius_m": _number(ed, "HubRad", ed_file),
            "hub_mass_kg": _number(ed, "HubMass", ed_file),
            "hub_cm_m": _number(ed, "HubCM", ed_file),
            "nacelle_mass_kg": _number(ed, "NacMass", ed_file),
            "nacelle_cm_m": [_number(ed, f"NacCM{a}n", ed_file) for a in "xyz"],
            "yaw_bearing_mass_kg": _number(ed, "YawBrMass", ed_file),
            "n_blades": _integer(ed, "NumBl", ed_file),
            "blade_station_m": (np.asarray(eta) * length).tolist(),
            "blade_mass_density_kg_m": np.asarray(density).tolist(),
        },
        "drivetrain_stiffness_nm_rad": _positive(ed, "DTTorSpr", ed_file),
        "drivetrain_damping_nm_s_rad": _number(ed, "DTTorDmp", ed_file),
        "gravity_m_s2": _positive(vt["Fst"], "Gravity", str(deck.fst)),
    }


def _rotor(
    deck: _Deck, polar_fit: str, overrides: dict[str, Any]
) -> tuple[Rotor, tuple[int, ...], tuple[int, ...], float]:
    vt, files = deck.vt, deck.files
    ed, ad, main = vt["ElastoDyn"], vt["AeroDyn"], vt["Fst"]
    ed_file, ad_file = files["ElastoDyn"], files["AeroDyn"]
    bl_file = str(pathlib.Path(deck.fst.parent) / main["AeroFile_path"] / ad["ADBlFile1"])
    wake = ad.get("Wake_Mod", ad.get("WakeMod"))
    if wake not in (1, 2):
        raise DeckError(ad_file, "Wake_Mod", f"= {wake}; turbo's rotor is BEM (1) or its steady DBEMT (2)")
    if _flag(ad, "AIDrag", ad_file) != _flag(ad, "TIDrag", ad_file):
        raise DeckError(ad_file, "TIDrag", "differs from AIDrag; turbo has one switch (use_cd) for both")
    hub_r, tip_r = _positive(ed, "HubRad", ed_file), _positive(ed, "TipRad", ed_file)
    if not tip_r > hub_r:
        raise DeckError(ed_file, "TipRad", f"= {tip_r} must exceed HubRad = {hub_r}")
    n_blades = _integer(ed, "NumBl", ed_file)
    cones = {_number(ed, f"PreCone({k})", ed_file) for k in range(1, n_blades + 1)}
    if len(cones) > 1:
        raise DeckError(ed_file, "PreCone(2)", "blades are coned differently; turbo's rotor has one precone")

    blade = vt["AeroDynBlade"]
    span = _array(blade, "BlSpn", bl_file)
    chord, twist = _array(blade, "BlChord", bl_file), _array(blade, "BlTwist", bl_file)
    ids = _array(blade, "BlAFID", bl_file)
    if not span.size == chord.size == twist.size == ids.size or np.any(np.diff(span) <= 0):
        raise DeckError(bl_file, "BlSpn", "must increase, with one chord, twist and airfoil per node")
    n_af = len(ad["AFNames"])
    if np.any(ids != np.round(ids)) or ids.min() < 1 or ids.max() > n_af:
        raise DeckError(bl_file, "BlAFID", f"must name airfoils 1..{n_af} (NumAFfiles)")
    if np.any(chord <= 0):
        raise DeckError(bl_file, "BlChord", "must be > 0")

    tab_mod = _integer(ad, "AFTabMod", ad_file)
    if any(_integer(ad, k, ad_file) != i for i, k in enumerate(("InCol_Alfa", "InCol_Cl", "InCol_Cd"), 1)):
        raise DeckError(ad_file, "InCol_Alfa", "turbo reads polars with columns alpha, cl, cd (1, 2, 3)")
    has_cm = ad.get("InCol_Cm") == 4
    airfoils, chosen = [], []
    for af_file, tables in zip(ad["AFNames"], ad["af_data"], strict=True):
        i = polar_table(tables, tab_mod, file=af_file)
        t = tables[i]
        try:
            airfoils.append(
                Airfoil.from_table(
                    _array(t, "Alpha", af_file),
                    _array(t, "Cl", af_file),
                    _array(t, "Cd", af_file),
                    _array(t, "Cm", af_file) if has_cm else None,
                    reynolds=_positive(t, "Re", af_file),
                    name=pathlib.Path(af_file).stem,
                    polar_fit=polar_fit,
                )
            )
        except ValueError as e:
            if isinstance(e, DeckError):
                raise
            raise DeckError(af_file, "Alpha", str(e)) from e
        chosen.append(i)

    r = hub_r + span
    inside = (r > hub_r) & (r < tip_r)
    rho = _positive({"AirDens": _default(ad.get("AirDens"), main.get("AirDens"))}, "AirDens", ad_file)
    nu = _positive({"KinVisc": _default(ad.get("KinVisc"), main.get("KinVisc"))}, "KinVisc", ad_file)
    options: dict[str, Any] = {
        "tip_loss": _flag(ad, "TipLoss", ad_file),
        "hub_loss": _flag(ad, "HubLoss", ad_file),
        "wake_rotation": _flag(ad, "TanInd", ad_file),
        "use_cd": _flag(ad, "AIDrag", ad_file),
        "precone_deg": -cones.pop(),
        "tilt_deg": -_number(ed, "ShftTilt", ed_file),
        "hub_height_m": _hub_height(ed, ed_file),
        "air_density_kg_m3": rho,
        "dynamic_viscosity_pa_s": rho * nu,
    }
    options.update(overrides)
    stations = tuple(int(k) - 1 for k in ids[inside])
    try:
        rotor = Rotor(
            np.ascontiguousarray(r[inside]),
            np.ascontiguousarray(chord[inside]),
            np.ascontiguousarray(twist[inside]),
            airfoils,
            list(stations),
            hub_radius=hub_r,
            tip_radius=tip_r,
            n_blades=n_blades,
            **options,
        )
    except ValueError as e:
        raise DeckError(bl_file, "BlSpn", str(e)) from e
    prebend = float(np.max(np.abs(_array(blade, "BlCrvAC", bl_file))))
    return rotor, tuple(chosen), stations, prebend


def _hub_height(ed: Mapping[str, Any], ed_file: str) -> float:
    tilt = math.radians(_number(ed, "ShftTilt", ed_file))
    return (
        _number(ed, "TowerHt", ed_file)
        + _number(ed, "Twr2Shft", ed_file)
        + _number(ed, "OverHang", ed_file) * math.sin(tilt)
    )


def _params(deck: _Deck, rotor_inertia: float, air_density: float) -> tuple[TurbineParams, dict[str, float]]:
    vt, files = deck.vt, deck.files
    ed, sd, dc = vt["ElastoDyn"], vt["ServoDyn"], vt["DISCON_in"]
    ed_file, sd_file, dc_file = files["ElastoDyn"], files["ServoDyn"], files["DISCON"]
    ratio = _positive(ed, "GBRatio", ed_file)
    gen_eff = _positive(sd, "GenEff", sd_file) / 100.0
    if gen_eff > 1.0:
        raise DeckError(sd_file, "GenEff", f"= {gen_eff * 100} %; must be <= 100")
    rated_gen = _positive(dc, "PC_RefSpd", dc_file)
    fields = {
        "rotor_inertia_kg_m2": rotor_inertia,
        "generator_inertia_kg_m2": _number(ed, "GenIner", ed_file),
        "gearbox_ratio": ratio,
        "generator_efficiency": gen_eff,
        "rated_power_w": _positive(dc, "VS_RtPwr", dc_file),
        "rated_rotor_speed_rad_s": rated_gen / ratio,
        "rated_generator_torque_nm": _positive(dc, "VS_RtTq", dc_file),
        "max_generator_torque_nm": _positive(dc, "VS_MaxTq", dc_file),
        "max_generator_torque_rate_nm_s": _positive(dc, "VS_MaxRat", dc_file),
        "min_pitch_rad": _number(dc, "PC_MinPit", dc_file),
        "max_pitch_rad": _number(dc, "PC_MaxPit", dc_file),
        "max_pitch_rate_rad_s": _positive(dc, "PC_MaxRat", dc_file),
        "air_density_kg_m3": air_density,
        "max_rotor_speed_rad_s": _positive(dc, "SD_MaxGenSpd", dc_file) / ratio,
    }
    checks = (
        ("VS_MaxTq", fields["max_generator_torque_nm"] >= fields["rated_generator_torque_nm"], ">= VS_RtTq"),
        ("PC_MaxPit", fields["max_pitch_rad"] > fields["min_pitch_rad"], "> PC_MinPit"),
        ("SD_MaxGenSpd", fields["max_rotor_speed_rad_s"] > fields["rated_rotor_speed_rad_s"], "> PC_RefSpd"),
    )
    for key, ok, want in checks:
        if not ok:
            raise DeckError(dc_file, key, f"must be {want}")
    try:
        params = TurbineParams.nrel5mw().replace(**fields)  # every field replaced
    except ValueError as e:
        raise DeckError(dc_file, "(parameters)", str(e)) from e
    if set(params.as_dict()) != set(fields):
        raise DeckError(dc_file, "(parameters)", f"TurbineParams has fields {sorted(params.as_dict())}")
    extra = {
        "rated_generator_speed_rad_s": rated_gen,
        "min_generator_torque_nm": _number(dc, "VS_MinTq", dc_file),
        "gearbox_efficiency": _positive(ed, "GBoxEff", ed_file) / 100.0,
    }
    return params, extra


def _turbine_fields(deck: _Deck, polar_fit: str, overrides: dict[str, Any]) -> dict[str, Any]:
    ed, ed_file = deck.vt["ElastoDyn"], deck.files["ElastoDyn"]
    rotor, chosen, stations, prebend = _rotor(deck, polar_fit, overrides)
    hub_inertia = _number(ed, "HubIner", ed_file)
    if hub_inertia < 0:
        raise DeckError(ed_file, "HubIner", "must be >= 0")
    blades, inertia_source = _blade_inertia(deck)
    air_density = float(rotor.options["air_density_kg_m3"] or 0.0)
    params, extra = _params(deck, hub_inertia + blades, air_density)
    if extra["gearbox_efficiency"] > 1.0:
        raise DeckError(ed_file, "GBoxEff", "must be <= 100 %")
    return {
        "rotor": rotor,
        "params": params,
        "hub_height_m": _hub_height(ed, ed_file),
        "precone_rad": -math.radians(_number(ed, "PreCone(1)", ed_file)),
        "tilt_rad": -math.radians(_number(ed, "ShftTilt", ed_file)),
        "overhang_m": _number(ed, "OverHang", ed_file),
        "hub_inertia_kg_m2": hub_inertia,
        "blade_inertia_kg_m2": blades,
        "inertia_source": inertia_source,
        "max_prebend_m": prebend,
        "polar_tables": chosen,
        "station_airfoils": stations,
        "min_generator_speed_rad_s": _min_generator_speed(deck),
        "fine_pitch_rad": _fine_pitch(deck),
        "discon_path": pathlib.Path(deck.files["DISCON"]),
        "structure": _structure(deck),
        "initial_conditions": _initial_conditions(deck),
        **extra,
    }


def _fine_pitch(deck: _Deck) -> float | None:
    """DISCON.IN's ``PC_FinePit`` (rad), None where it is absent."""
    dc, dc_file = deck.vt["DISCON_in"], deck.files["DISCON"]
    if dc.get("PC_FinePit") is None:
        return None
    return _number(dc, "PC_FinePit", dc_file)


def _min_generator_speed(deck: _Deck) -> float | None:
    """DISCON.IN's ``VS_MinOMSpd`` (rad/s of generator speed), None where it is absent or 0."""
    dc, dc_file = deck.vt["DISCON_in"], deck.files["DISCON"]
    if dc.get("VS_MinOMSpd") is None:
        return None
    speed = _number(dc, "VS_MinOMSpd", dc_file)
    if speed < 0:
        raise DeckError(dc_file, "VS_MinOMSpd", "must be >= 0")
    return speed or None
