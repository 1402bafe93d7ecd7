"""ROSCO in the loop: NREL's compiled controller (``libdiscon``, from the ``rosco`` wheel) as a
turbo controller, through its standard DISCON interface (the Bladed-style ``avrSWAP`` array).

`Rosco` holds one libdiscon per sub-env. libdiscon keeps its state in module variables, one set
per loaded library, so each sub-env loads its own copy of the library from a private folder,
which is also where ROSCO writes its files (``rosco.RO.dbg``, ...); a new episode loads the copy
afresh (ROSCO refuses a second start in a loaded library). ``close()`` (or the ``with`` block)
unloads every copy and removes the folders. ROSCO's console output goes to a log in that
folder (`Rosco.messages`), not to the user's.

Each step, a sub-env's observation (rotor speed, pitch, torque and the wind: ``wind_raw`` where
the env observes it, else the filtered wind; the generator's speed, the tower-top accelerations,
the azimuth and the nacelle's pitch acceleration where it observes them, `MOTION_INPUTS`) goes
into ``avrSWAP``; ROSCO's demanded collective
pitch and generator torque come back and are turned into the env's rate actions by
`turbo.controllers.setpoint_actions` (the actuators reach the demands wherever the rate limits
allow). The env needs ``channels=["pitch", "torque"]`` and rate actions. See docs/rosco.md.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import pathlib
import re
import shutil
import sys
import tempfile
import warnings
import weakref
from collections.abc import Iterator, Mapping, Sequence

import numpy as np
import numpy.typing as npt

from turbo._core import setpoint_actions
from turbo.errors import ConfigError, DeckError, NonFiniteError, OutOfRangeError, ShapeError
from turbo.plant import EnvSpec
from turbo.turbines import INSTALL_HINT, shipped_deck

__all__ = [
    "MOTION_INPUTS",
    "PLANT_LIMITS",
    "STRUCTURAL_OBSERVATION",
    "TOWER_DAMPER",
    "Rosco",
    "default_discon",
    "discon_with_overrides",
    "plant_overrides",
    "rosco_library",
    "turbine_discon",
]

#: The swap array's length: ROSCO reads entries up to 1018 (platform signals).
_SWAP_SIZE = 3000
_MSG_SIZE = 1000
#: ROSCO keeps paths in 1024-character strings.
_MAX_PATH = 1000
# avrSWAP entries, as 0-based indices (the DISCON interface numbers them from 1).
_STATUS, _TIME, _DT, _PITCH1 = 0, 1, 2, 3
_SHAFT_POWER, _ELECTRICAL_POWER = 13, 14
_GEN_SPEED, _ROTOR_SPEED, _GEN_TORQUE, _WIND = 19, 20, 22, 26
_PITCH_MODE, _PITCH2, _PITCH3 = 27, 32, 33
_MSG_LEN, _INFILE_LEN, _OUTNAME_LEN, _CHAR_BUFFER = 48, 49, 50, 51
_N_BLADES = 60
_PITCH_DEMAND, _TORQUE_DEMAND = 44, 46
_TOWER_ACC_FA, _TOWER_ACC_SS, _AZIMUTH, _NACELLE_PITCH_ACC = 52, 53, 59, 82
_ROOT_MOOP = (29, 30, 31)
#: The motion channels of an observation (`turbo.plant.EnvSpec`'s ``channels``) that ROSCO
#: reads where the env observes them, with their avrSWAP entries (records 30-32, 53, 54, 60 and
#: 83: blade-root out-of-plane moments, tower-top fore-aft and side-side accelerations, rotor
#: azimuth, nacelle pitch acceleration).
MOTION_INPUTS: dict[str, int] = {
    "RootMyc1": _ROOT_MOOP[0],
    "RootMyc2": _ROOT_MOOP[1],
    "RootMyc3": _ROOT_MOOP[2],
    "YawBrTAxp": _TOWER_ACC_FA,
    "YawBrTAyp": _TOWER_ACC_SS,
    "azimuth": _AZIMUTH,
    "NcIMURAys": _NACELLE_PITCH_ACC,
}
#: The observation channels that give ROSCO the structural plant's signals: the generator's
#: speed (the drivetrain twists) and `MOTION_INPUTS`; add them to ``pitch``, ``torque``.
STRUCTURAL_OBSERVATION: tuple[str, ...] = ("generator_speed_lss", *MOTION_INPUTS)
#: ROSCO's fore-aft tower damper switched on, for the NREL 5-MW DISCON.IN (whose FA_KI,
#: FA_HPFCornerFreq and FA_IntSat are 0): pitch = FA_KI times the high-passed, integrated
#: tower-top acceleration (the top's velocity), FA_KI sized for about 3 % of added damping on
#: FA1 (its modal mass 4.4e5 kg at 2.05 rad/s, the thrust's pitch sensitivity about 2.9e6 N/rad
#: at 16 m/s), the high-pass at 0.1 rad/s (well below FA1's 2.05), the pitch it adds held within
#: 5 deg. Checked against OpenFAST in docs/validation.md (scripts/validate_tower_damper.py).
TOWER_DAMPER: dict[str, float] = {"TD_Mode": 1, "FA_KI": 0.03, "FA_HPFCornerFreq": 0.1, "FA_IntSat": 0.0873}
_INPUTS = np.array(
    [
        _STATUS,
        _TIME,
        _PITCH1,
        _PITCH2,
        _PITCH3,
        _SHAFT_POWER,
        _ELECTRICAL_POWER,
        _GEN_SPEED,
        _ROTOR_SPEED,
        _GEN_TORQUE,
        _WIND,
    ]
)


def rosco_library() -> pathlib.Path:
    """The ``libdiscon`` shared library of the installed ``rosco`` wheel."""
    try:
        import rosco
    except ImportError as e:
        raise DeckError("libdiscon", "import", f"ROSCO in the loop needs rosco: {INSTALL_HINT}") from e
    lib_dir = pathlib.Path(rosco.__file__).parent / "lib"
    found = sorted(lib_dir.glob("libdiscon*")) if lib_dir.is_dir() else []
    if not found:
        raise DeckError(
            lib_dir, "libdiscon", f"the installed rosco has no compiled controller; {INSTALL_HINT}"
        )
    return found[0]


def default_discon() -> pathlib.Path:
    """The DISCON.IN of the NREL 5-MW deck that the ``rosco`` wheel ships."""
    path = shipped_deck("NREL-5MW").with_name("DISCON.IN")
    if not path.is_file():
        raise DeckError(path, "DISCON.IN", "the installed rosco's NREL-5MW deck has no DISCON.IN")
    return path


def turbine_discon(turbine: object | None) -> pathlib.Path:
    """The DISCON.IN ROSCO runs on a turbine: `default_discon()` for the built-in NREL 5-MW
    (``None``, what `EnvSpec.turbine` is without ``turbine=``), else the one its deck's
    ServoDyn names (`turbo.turbines.Turbine.discon_path`).

    Raises:
        ConfigError: the turbine has no known DISCON.IN (it was not read from a deck); the
            message names ``discon``, the argument that gives one.
        DeckError: the built-in 5-MW's DISCON.IN is missing from the installed rosco.
    """
    if turbine is None:
        return default_discon()
    path = getattr(turbine, "discon_path", None)
    if path is None:
        name = getattr(turbine, "name", type(turbine).__name__)
        raise ConfigError(
            f"discon: no DISCON.IN is known for the turbine {name!r} (only a turbine read from an "
            "OpenFAST deck has one, in Turbine.discon_path); pass Rosco(spec, discon=PATH)"
        )
    return pathlib.Path(path)


#: DISCON.IN modes that need what turbo's plant does not have, and what each would need.
PLANT_LIMITS = {
    "Flp_Mode": "flap control needs flaps, which turbo's plant has none of",
    "IPC_ControlMode": "individual pitch control needs three pitch actuators; turbo's plant has one",
}


def _read_discon(path: pathlib.Path, shown: pathlib.Path) -> dict[str, object]:
    try:
        # Its import pulls in wisdem, whose own imports raise other packages' deprecations.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            from rosco.toolbox.utilities import read_DISCON
    except ImportError as e:
        raise DeckError(shown, "import", f"ROSCO in the loop needs rosco: {INSTALL_HINT}") from e
    try:
        with contextlib.redirect_stdout(None):
            params: dict[str, object] = read_DISCON(str(path))
    except Exception as e:  # the reader raises whatever its parsing meets
        raise DeckError(shown, "(layout)", f"ROSCO's read_DISCON cannot read it: {e}") from e
    return params


def plant_overrides(discon: str | os.PathLike[str]) -> dict[str, int]:
    """The ``discon_overrides`` that switch off, in a DISCON.IN, the modes of `PLANT_LIMITS`
    that it turns on: ``{}`` for the NREL-5MW and IEA-15-240-RWT decks, ``{"Flp_Mode": 0}`` for
    the BAR_10's, ``{"IPC_ControlMode": 0}`` for the NREL_2p8_127's. `turbo reproduce` and
    `turbo evaluate rosco` run ROSCO with them (and the report says so)."""
    path = pathlib.Path(discon)
    if not path.is_file():
        raise DeckError(path, "DISCON.IN", "no such file")
    params = _read_discon(path, path)
    return {key: 0 for key in PLANT_LIMITS if params.get(key, 0) not in (0, 0.0)}


def _check_discon(path: pathlib.Path, shown: pathlib.Path) -> None:
    """Refuses what would stop libdiscon's process rather than return an error, naming
    ``shown`` (the DISCON.IN the caller gave): a missing DISCON.IN, a missing performance file
    (``PerfFileName``, read where ``WE_Mode > 0``), paths longer than ROSCO's strings, or a mode
    of `PLANT_LIMITS` (flap control crashed the process with the BAR 10's DISCON.IN,
    ``Flp_Mode = 2``; ROSCO stops with individual pitch control on a collective plant)."""
    if not path.is_file():
        raise DeckError(shown, "DISCON.IN", "no such file")
    if len(str(path)) > _MAX_PATH:
        raise DeckError(shown, "DISCON.IN", f"the path is longer than ROSCO reads ({_MAX_PATH} characters)")
    params = _read_discon(path, shown)
    for key, why in PLANT_LIMITS.items():
        value = params.get(key, 0)
        if not isinstance(value, int | float) or isinstance(value, bool) or value != 0:
            raise DeckError(
                shown,
                key,
                f"= {value!r}: {why}; set {key} to 0, or pass Rosco(..., discon_overrides={{{key!r}: 0}})",
            )
    for key, value in params.items():
        values = value if isinstance(value, list) else [value]
        for v in values:
            if isinstance(v, float) and not math.isfinite(v):
                # ROSCO runs on it without a word: mean power moved from 2.53 MW to 0.41 or 4.2.
                raise DeckError(shown, key, f"= {value!r}; ROSCO needs finite numbers")
    if params.get("Ext_Mode", 0) not in (0, 0.0):
        raise DeckError(
            shown,
            "Ext_Mode",
            f"= {params.get('Ext_Mode')!r}: the external-library mode needs a second controller library "
            "that turbo's host does not load (ROSCO crashes the process without one); set Ext_Mode to 0",
        )
    ol_mode = params.get("OL_Mode", 0)
    if ol_mode not in (0, 0.0):
        _check_open_loop(params, path, shown)
    mode = params.get("WE_Mode")
    if not isinstance(mode, int | float) or isinstance(mode, bool):
        raise DeckError(shown, "WE_Mode", f"= {mode!r}; an integer is needed")
    if mode > 0:
        for key in ("WE_BladeRadius", "WE_GearboxRatio", "WE_Jtot", "WE_RhoAir"):
            v = params.get(key)
            if isinstance(v, bool) or not isinstance(v, int | float) or not v > 0:
                raise DeckError(shown, key, f"= {v!r}; the wind-speed estimator needs it > 0")
        perf = params.get("PerfFileName")
        if not isinstance(perf, str) or not perf:
            raise DeckError(shown, "PerfFileName", "is needed where WE_Mode > 0")
        perf_path = pathlib.Path(perf)
        if not perf_path.is_absolute():
            perf_path = path.parent / perf_path
        if not perf_path.is_file():
            raise DeckError(shown, "PerfFileName", f"names {perf_path}, which does not exist")
        if len(str(perf_path)) > _MAX_PATH:
            raise DeckError(shown, "PerfFileName", f"the path is longer than ROSCO reads ({_MAX_PATH})")
        _check_performance_table(perf_path, shown)


def _check_performance_table(perf_path: pathlib.Path, shown: pathlib.Path) -> None:
    """The Cp/Ct/Cq table ROSCO reads where ``WE_Mode > 0``, read first by turbo's reader of its
    format: an empty or header-only table made ROSCO's Fortran runtime end the process."""
    from turbo._core import CpSurface
    from turbo.errors import TurboError

    try:
        surface = CpSurface.load(perf_path)
    except TurboError as e:
        raise DeckError(shown, "PerfFileName", f"names {perf_path}, which ROSCO cannot read: {e}") from e
    if min(len(surface.tsr), len(surface.pitch_deg)) < 2:
        raise DeckError(
            shown, "PerfFileName", f"names {perf_path}, whose table has fewer than 2 rows or columns"
        )


def _check_open_loop(params: Mapping[str, object], path: pathlib.Path, shown: pathlib.Path) -> None:
    """ROSCO's open-loop input (``OL_Mode > 0``): an empty or missing ``OL_Filename`` made it
    never return."""
    name = params.get("OL_Filename")
    if not isinstance(name, str) or not name or name == "unused":
        raise DeckError(shown, "OL_Filename", f"= {name!r}; OL_Mode > 0 needs an open-loop input file")
    ol = pathlib.Path(name) if pathlib.Path(name).is_absolute() else path.parent / name
    if not ol.is_file():
        raise DeckError(shown, "OL_Filename", f"names {ol}, which does not exist")
    rows = 0
    try:
        for line in ol.read_text().splitlines():
            fields = line.split()
            if fields and not fields[0].startswith(("!", "#")):
                try:
                    [float(f) for f in fields]
                except ValueError:
                    continue  # a header
                rows += 1
    except (OSError, UnicodeDecodeError) as e:
        raise DeckError(shown, "OL_Filename", f"names {ol}, which cannot be read: {e}") from e
    if rows < 2:
        raise DeckError(
            shown, "OL_Filename", f"names {ol}, which holds {rows} rows of numbers; ROSCO needs 2 or more"
        )


def discon_with_overrides(
    source: str | os.PathLike[str],
    target: str | os.PathLike[str],
    overrides: Mapping[str, object],
    *,
    bundle: str | os.PathLike[str] | None = None,
) -> None:
    """Writes the DISCON.IN ``source`` to ``target`` (which may be ``source``) with each key of
    ``overrides`` given its value, and every quoted file name that resolves beside ``source``
    made absolute (the copy may live elsewhere); with ``bundle``, a folder, each such file is
    copied there and the copy named instead.

    Raises:
        ConfigError: a key that is not a name or has no line, a value that is not a finite
            number (the message starts ``discon_overrides:``).
        DeckError: ``source`` cannot be read.
    """
    source, target = pathlib.Path(source), pathlib.Path(target)
    try:
        text = source.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise DeckError(source, "DISCON.IN", f"cannot be read: {e}") from e
    for key, value in overrides.items():
        if not isinstance(key, str) or not re.fullmatch(r"\w+", key):
            raise ConfigError(f"discon_overrides: keys are DISCON.IN names, got {key!r}")
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            raise ConfigError(f"discon_overrides: {key} must be a finite number, got {value!r}")
        line = re.compile(rf"^[^!\n]*?(\s+!\s*{key}(?:\s.*)?)$", flags=re.M)
        text, found = line.subn(rf"{value!r:<19}\g<1>", text)
        if found != 1:
            raise ConfigError(f"discon_overrides: {source} has no line for {key!r}")

    def absolute(m: re.Match[str]) -> str:
        name = m.group(1)
        found = pathlib.Path(name) if pathlib.Path(name).is_absolute() else source.parent / name
        if not name or not found.is_file():
            return m.group(0)
        if bundle is None:
            return f'"{found.resolve()}"' if not pathlib.Path(name).is_absolute() else m.group(0)
        folder = pathlib.Path(bundle)
        folder.mkdir(parents=True, exist_ok=True)
        copy = folder / f"{len(list(folder.iterdir()))}_{found.name}"
        shutil.copy2(found, copy)
        return f'"{copy.resolve()}"'

    text = re.sub(r'^"([^"\n]*)"(?=\s+!)', absolute, text, flags=re.M)
    target.write_text(text)


class _Library:
    """One loaded copy of libdiscon in its own folder, with its swap array."""

    def __init__(
        self,
        source: pathlib.Path,
        folder: pathlib.Path,
        infile: pathlib.Path,
        dt_s: float,
        shown: pathlib.Path,
        inputs: npt.NDArray[np.int64],
    ) -> None:
        self.folder = folder
        self.inputs = inputs
        self.copy = folder / source.name
        shutil.copy2(source, self.copy)
        self.discon = shown  # what errors name: the DISCON.IN the caller gave
        self.infile = str(infile).encode()
        self.outname = str(folder / "rosco").encode()
        self.swap = np.zeros(_SWAP_SIZE, dtype=np.float32)
        self.swap[_DT] = dt_s
        self.swap[_N_BLADES] = 3
        self.swap[_PITCH_MODE] = 0  # collective pitch: turbo's plant has one pitch
        self.swap[_MSG_LEN] = _MSG_SIZE
        self.swap[_INFILE_LEN] = len(self.infile)
        self.swap[_OUTNAME_LEN] = len(self.outname)
        self.swap[_CHAR_BUFFER] = _MSG_SIZE
        self.fail = ctypes.c_int32(0)
        self._fail_ref = ctypes.byref(self.fail)
        self.msg = ctypes.create_string_buffer(_MSG_SIZE)
        self._swap_ptr = self.swap.ctypes.data_as(ctypes.POINTER(ctypes.c_float))
        self.handle: ctypes.CDLL | None = None
        self.started = False

    def load(self) -> None:
        """Loads the copy afresh: ROSCO's module variables start again."""
        self.unload()
        try:
            lib = ctypes.CDLL(str(self.copy))
        except OSError as e:
            raise DeckError(self.copy, "libdiscon", f"cannot be loaded ({e}); {INSTALL_HINT}") from e
        try:
            fn = lib.DISCON
        except AttributeError as e:
            raise DeckError(self.copy, "DISCON", "the library has no DISCON entry point") from e
        fn.argtypes = [
            ctypes.POINTER(ctypes.c_float),
            ctypes.POINTER(ctypes.c_int32),
            ctypes.c_char_p,
            ctypes.c_char_p,
            ctypes.c_char_p,
        ]
        fn.restype = None
        self.handle, self._fn = lib, fn
        self.started = False

    def call(self, values: npt.NDArray[np.float64]) -> tuple[float, float]:
        """One DISCON call with ``values`` in the entries ``inputs`` (`_INPUTS`, then the
        motion's); ROSCO's (pitch rad, torque N m) demands."""
        self.swap[self.inputs] = values
        self.fail.value = 0
        self._fn(self._swap_ptr, self._fail_ref, self.infile, self.outname, self.msg)
        self.started = True
        if self.fail.value < 0:
            text = " ".join(self.msg.value.decode(errors="replace").split())
            self.started = False  # a failed ROSCO takes no last call
            raise DeckError(self.discon, "ROSCO", f"libdiscon stopped (aviFAIL = {self.fail.value}): {text}")
        if self.fail.value > 0:  # a warning: ROSCO's message, into the log (fd 1 here)
            os.write(1, b"ROSCO warning: " + self.msg.value.strip() + b"\n")
        return float(self.swap[_PITCH_DEMAND]), float(self.swap[_TORQUE_DEMAND])

    def finish(self, time_s: float) -> None:
        """The last call (``iStatus = -1``): ROSCO closes its files."""
        if self.handle is not None and self.started:
            self.swap[_STATUS], self.swap[_TIME] = -1, time_s
            self._fn(self._swap_ptr, ctypes.byref(self.fail), self.infile, self.outname, self.msg)
            self.started = False

    def unload(self) -> None:
        if self.handle is not None:
            _dlclose(self.handle)
            self.handle = None


def _dlclose(lib: ctypes.CDLL) -> None:
    """Unloads a library that ctypes loaded (ctypes itself never does)."""
    close = getattr(ctypes.CDLL(None), "dlclose", None)
    if close is not None:
        close.argtypes = [ctypes.c_void_p]
        close(lib._handle)


def _load_dependencies(source: pathlib.Path) -> None:
    """Loads the runtime libraries a wheel's libdiscon links (auditwheel keeps them in
    ``<package>.libs`` beside the package, found through the library's relative run path, which
    a private copy does not have), so that the copies find them in the process. The wheel's own
    libdiscon is not loaded: ROSCO's toolbox loads and unloads that one itself."""
    if source in _DEPENDENCIES:
        return
    package = source.parent.parent
    libs = package.parent / f"{package.name}.libs"
    loaded = []
    if libs.is_dir():
        pending = sorted(p for p in libs.iterdir() if ".so" in p.name)
        # Each loads once the ones it needs are in: retry until no progress.
        while pending:
            failed = []
            for p in pending:
                try:
                    loaded.append(ctypes.CDLL(str(p)))
                except OSError:
                    failed.append(p)
            if len(failed) == len(pending):
                break
            pending = failed
    _DEPENDENCIES[source] = loaded


_DEPENDENCIES: dict[pathlib.Path, list[ctypes.CDLL]] = {}


def _fortran_flush(libraries: Sequence[_Library]) -> None:
    """Flushes the Fortran runtime's standard output (unit 6), through the first loaded library
    that links one."""
    for lib in libraries:
        flush = getattr(lib.handle, "_gfortran_flush_i4", None) if lib.handle is not None else None
        if flush is not None:
            flush(ctypes.byref(ctypes.c_int32(6)))
            return


@contextlib.contextmanager
def _output_to(log_fd: int, libraries: Sequence[_Library]) -> Iterator[None]:
    """Points the process's standard output (fd 1) at ``log_fd`` for the block, flushing
    Python's buffer before and the Fortran runtime's after, so ROSCO's console output lands in
    the log. (Redirection at the descriptor is what catches a compiled library's output; it is
    process-wide while the block runs.)"""
    if sys.stdout is not None:
        sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(log_fd, 1)
    try:
        yield
    finally:
        _fortran_flush(libraries)
        os.dup2(saved, 1)
        os.close(saved)


def _cleanup(root: pathlib.Path, libraries: list[_Library], log_fd: list[int], owner: int) -> None:
    if os.getpid() != owner:
        return  # a forked child's copy: the folders are the parent's
    for lib in libraries:
        with contextlib.suppress(Exception):
            lib.unload()
    if log_fd:
        with contextlib.suppress(OSError):
            os.close(log_fd.pop())
    shutil.rmtree(root, ignore_errors=True)


class Rosco:
    """ROSCO's compiled controller, one instance per sub-env, acting on a batch of observations.

    Args:
        spec: the env's `EnvSpec`: rate actions, one plant step per step, with
            ``channels=["pitch", "torque"]`` (and ``"wind_raw"`` to give ROSCO the raw
            measured wind rather than the filtered one).
        num_envs: how many sub-envs (one libdiscon each).
        discon: the DISCON.IN; default `turbine_discon(spec.turbine)`: the deck's own for a
            turbine read from an OpenFAST deck, the NREL 5-MW deck's for the built-in 5-MW.
            Its relative ``PerfFileName`` is read beside it.
        library: the libdiscon to copy; default `rosco_library()`, the ``rosco`` wheel's.
        discon_overrides: DISCON.IN keys and the values ROSCO reads instead, in a private copy
            (its relative file names made absolute), e.g. ``{"Flp_Mode": 0}`` to run the BAR 10's
            DISCON.IN without its flap control (`plant_overrides` gives what a DISCON.IN needs).

    Raises:
        DeckError: a missing library or DISCON.IN, a DISCON.IN that ROSCO cannot use, or
            ROSCO's own abort (``aviFAIL < 0``) with its message, naming the DISCON.IN.
        ConfigError: an env without the pitch and torque channels or with other actions, or
            no ``discon`` on a turbine whose DISCON.IN is not known (`turbine_discon`).
    """

    name = "rosco"

    def __init__(
        self,
        spec: EnvSpec,
        num_envs: int = 1,
        *,
        discon: str | os.PathLike[str] | None = None,
        library: str | os.PathLike[str] | None = None,
        discon_overrides: Mapping[str, float] | None = None,
    ) -> None:
        channels = spec.observation_channels
        if "pitch" not in channels or "torque" not in channels:
            raise ConfigError(
                'Rosco reads pitch and torque: make the EnvSpec with channels=["pitch", "torque"]'
            )
        if spec.action != "rate" or spec.action_repeat != 1:
            raise ConfigError(
                f"Rosco acts at every plant step on rate actions, not action={spec.action!r} "
                f"with action_repeat={spec.action_repeat}"
            )
        if isinstance(num_envs, bool) or not isinstance(num_envs, int):
            raise ConfigError(f"num_envs must be an integer, got {num_envs!r}")
        if not 1 <= num_envs <= 10_000:
            raise OutOfRangeError(f"num_envs must be in 1..10000 (one libdiscon each), got {num_envs}")
        self.spec = spec
        self.num_envs = num_envs
        source = pathlib.Path(library).resolve() if library is not None else rosco_library()
        if not source.is_file():
            raise DeckError(source, "libdiscon", f"no such file; {INSTALL_HINT}")
        self.discon = (pathlib.Path(discon) if discon is not None else turbine_discon(spec.turbine)).resolve()
        if discon_overrides is not None and not isinstance(discon_overrides, Mapping):
            raise ConfigError(f"discon_overrides must be a mapping, got {type(discon_overrides).__name__}")
        #: The DISCON.IN keys given other values in the copy that ROSCO reads.
        self.discon_overrides = dict(discon_overrides or {})
        if not self.discon_overrides:
            _check_discon(self.discon, self.discon)  # before any library is copied
        _load_dependencies(source)
        self._dt_s = spec.dt_s
        ratio, efficiency = spec.params.gearbox_ratio, spec.generator_efficiency
        wind_column = channels.index("wind_raw") if "wind_raw" in channels else 0
        # The generator's speed where the env observes it (the structural plant's drivetrain
        # twists), else the rotor's.
        generator = channels.index("generator_speed_lss") if "generator_speed_lss" in channels else 1
        motion = [(MOTION_INPUTS[c], channels.index(c)) for c in channels if c in MOTION_INPUTS]
        # The avrSWAP entries ROSCO reads, the observation columns (wind, rotor speed, pitch,
        # torque, ...) that fill them, and the factors that make them ROSCO's inputs (`act`).
        self._inputs = np.concatenate([_INPUTS, np.array([m[0] for m in motion], dtype=np.int64)])
        self._gather = np.array(
            [0, 0, 2, 2, 2, generator, generator, generator, 1, 3, wind_column, *(m[1] for m in motion)]
        )
        self._scale = np.array(
            [0, 0, 1, 1, 1, ratio, ratio * efficiency, ratio, 1, 1, 1, *(1 for _ in motion)], dtype=np.float64
        )
        #: The avrSWAP records (1-based) that this env fills beyond the drivetrain's and the wind.
        self.motion_records = tuple(int(m[0]) + 1 for m in motion)
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._started = np.zeros(num_envs, dtype=bool)
        #: The last demands, ``(num_envs, 2)``: pitch (rad) and generator torque (N m).
        self.demands = np.zeros((num_envs, 2))
        self._root = pathlib.Path(tempfile.mkdtemp(prefix="turbo-rosco-"))
        self._libraries: list[_Library] = []
        self._log_fd: list[int] = []
        self._finalizer = weakref.finalize(
            self, _cleanup, self._root, self._libraries, self._log_fd, os.getpid()
        )
        try:
            # ROSCO reads its files at every episode start: it reads private copies, so that the
            # user's DISCON.IN or Cp table removed or edited later cannot stop the process.
            if not self.discon.is_file():
                raise DeckError(self.discon, "DISCON.IN", "no such file")
            infile = self._root / "DISCON.IN"
            discon_with_overrides(self.discon, infile, self.discon_overrides)
            if self.discon_overrides:  # the user's file was checked above; this copy differs
                _check_discon(infile, self.discon)
            # Checked while it names the user's files; then it names private copies of them.
            discon_with_overrides(infile, infile, {}, bundle=self._root / "files")
            self._log_path = self._root / "rosco.log"
            self._log_fd.append(os.open(self._log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600))
            for i in range(num_envs):
                folder = self._root / f"env_{i}"
                folder.mkdir()
                self._libraries.append(
                    _Library(source, folder, infile, self._dt_s, self.discon, self._inputs)
                )
        except BaseException:
            self.close()
            raise

    # --- the controller protocol -----------------------------------------------------------

    def reset(self, obs: npt.NDArray[np.float64], mask: Sequence[bool] | None = None) -> None:
        """Starts episodes for the sub-envs in ``mask`` (all if None): each loads its library
        afresh; its next `act` is ROSCO's first call (``iStatus = 0``) on that observation."""
        self._check_open()
        on = np.ones(self.num_envs, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        if on.shape != (self.num_envs,):
            raise ShapeError(f"mask must have {self.num_envs} entries, got shape {on.shape}")
        with self._quiet():
            for i in np.flatnonzero(on):
                lib = self._libraries[i]
                lib.finish(float(self._steps[i]) * self._dt_s)
                lib.load()
                self._steps[i] = 0
                self._started[i] = True

    def act(self, obs: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """Normalised rate actions ``(n, 2)`` toward ROSCO's demands for observations
        ``(n, obs_dim)``; sub-envs never reset start on their first call here."""
        self._check_open()
        o = np.ascontiguousarray(obs, dtype=np.float64)
        if o.shape != (self.num_envs, self.spec.obs_dim):
            raise ShapeError(f"obs must have shape ({self.num_envs}, {self.spec.obs_dim}), got {o.shape}")
        if not np.isfinite(o).all():
            raise NonFiniteError("obs has a non-finite value; ROSCO is not called with it")
        # Every check of the observation before ROSCO sees it: a refused one leaves its state as it was.
        setpoint_actions(self.spec, o, o[:, 2:4])
        if not self._started.all():
            self.reset(o, mask=list(~self._started))
        # The `_INPUTS` per sub-env: status, time, pitch x 3, shaft power N omega_g tau_g,
        # electrical power (eta times it), generator speed N omega_g, omega, torque, wind; then
        # the motion channels the env observes.
        values = o[:, self._gather]
        values *= self._scale
        values[:, 5:7] *= o[:, 3:4]
        values[:, 0] = self._steps > 0
        values[:, 1] = self._steps * self._dt_s
        with self._quiet():
            for i, lib in enumerate(self._libraries):
                self.demands[i] = lib.call(values[i])
        self._steps += 1
        return setpoint_actions(self.spec, o, self.demands)

    def policy(self, obs: npt.NDArray[np.float64], first: bool) -> npt.NDArray[np.float64]:
        """A `turbo.envs.evaluation.Policy`: `reset` at episode starts, then `act`."""
        if first:
            self.reset(obs)
        return self.act(obs)

    # --- lifetime ------------------------------------------------------------------------

    @property
    def workdirs(self) -> list[pathlib.Path]:
        """Each sub-env's private folder: its library copy and the files ROSCO writes."""
        return [lib.folder for lib in self._libraries]

    def messages(self) -> str:
        """What ROSCO has printed so far (its banner, warnings and status lines)."""
        self._check_open()
        return self._log_path.read_text(errors="replace")

    def close(self) -> None:
        """Ends every instance (ROSCO's last call), unloads the copies, removes the folders."""
        if not self._finalizer.alive:
            return
        if self._log_fd:
            with contextlib.suppress(Exception), self._quiet():
                for i, lib in enumerate(self._libraries):
                    lib.finish(float(self._steps[i]) * self._dt_s)
        self._finalizer()

    @property
    def closed(self) -> bool:
        return not self._finalizer.alive

    def __enter__(self) -> Rosco:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_open(self) -> None:
        if self.closed:
            raise ConfigError("this Rosco is closed")

    def _quiet(self) -> contextlib.AbstractContextManager[None]:
        return _output_to(self._log_fd[0], self._libraries)
