"""Experiment configurations: versioned TOML files that users copy and edit.

The shipped ones are ``case_a`` (TSR tracking, reward r1), ``case_b`` (power against the rotor's
thrust, reward r2) and ``case_b_fatigue`` (power against the thrust rate), with all of the
seed's settings: T = 100 s, dt = 0.025 s, turbulent wind with mean 10.5 m/s, noise 0.1 m/s, the
Butterworth filter, 40 training episodes; and the speed constraint that every controller meets.
The ``[env]`` table is checked when the file loads: a bad value raises `ConfigError` naming the
file and the key.

>>> from turbo.experiments.config import load_config
>>> cfg = load_config("case_a")
>>> cfg.env["case"], cfg.env["episode_steps"], cfg.bo.episodes, len(cfg.train_seeds)
('A', 4000, 40, 5)
>>> cfg.quick().bo.episodes
16
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import pathlib
import re
import sys
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar

from turbo.errors import ConfigError
from turbo.plant import RENAMED_KEYWORDS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

if TYPE_CHECKING:
    from turbo.plant import EnvSpec

__all__ = [
    "BOSettings",
    "ENV_KEYS",
    "ExperimentConfig",
    "QuickSettings",
    "SHIPPED",
    "env_kwargs",
    "env_spec",
    "load_config",
    "operating_point_m_s",
]

CONFIG_DIR = pathlib.Path(__file__).parent / "configs"
SHIPPED = ("case_a", "case_b", "case_b_fatigue")
VERSION = 1
#: Seeds are integers in [0, 2**32).
MAX_SEED = 2**32 - 1
#: The most training episodes of a run (config or `--episodes`): 2**64 trained for ever.
MAX_EPISODES = 100_000


# --- the schema ----------------------------------------------------------------------------
# A table is a frozen dataclass: each field's annotation is its type, its metadata its range
# (`_key`), and `__post_init__` checks every field against both.


@dataclass(frozen=True)
class _Range:
    low: float | None = None  # value >= low
    above: float | None = None  # value > above
    high: float | None = None  # value <= high
    unique: bool = False  # an array without repeats
    nonempty: bool = False  # an array with at least one entry


def _key(default: Any = dataclasses.MISSING, **limits: Any) -> Any:
    return field(default=default, metadata={"range": _Range(**limits)})


class _BadKey(ConfigError):
    """A bad value of one key; `load_config` adds the file and the line."""

    def __init__(self, table: str, key: str, problem: str) -> None:
        super().__init__(f"{_where(table, key)}: {problem}")
        self.table, self.key, self.problem = table, key, problem


def _where(table: str, key: str) -> str:
    return f"[{table}] {key}" if table else key


_TOML_TYPES = {bool: "a boolean", int: "an integer", float: "a float", str: "a string"}


def _kind(v: Any) -> str:
    name = _TOML_TYPES.get(type(v)) or ("an array" if isinstance(v, (list, tuple)) else None)
    return f"{v!r} ({name or ('a table' if isinstance(v, dict) else type(v).__name__)})"


def _num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e16 else f"{x:g}"


def _number(v: Any, r: _Range, integer: bool) -> str | None:
    """Why ``v`` is not a number of ``r`` (an integer if ``integer``); None if it is."""
    if isinstance(v, bool) or not isinstance(v, int if integer else (int, float)):
        return f"must be {'an integer' if integer else 'a number'}, got {_kind(v)}"
    if not math.isfinite(v):
        return f"must be finite, got {v}"
    if r.low is not None and not v >= r.low:
        return f"must be >= {_num(r.low)}, got {_num(v)}"
    if r.above is not None and not v > r.above:
        return f"must be > {_num(r.above)}, got {_num(v)}"
    if r.high is not None and not v <= r.high:
        return f"must be <= {_num(r.high)}, got {_num(v)}"
    return None


def _checked(tp: Any, v: Any, r: _Range) -> tuple[Any, str | None]:
    """``v`` as type ``tp`` (a list as a tuple), and why it does not fit ``tp`` and ``r``."""
    args = typing.get_args(tp)
    if type(None) in args:  # `X | None`: TOML has no null, so a value is an X
        if v is None:
            return None, None
        tp = next(a for a in args if a is not type(None))
    if tp is bool:
        return v, None if isinstance(v, bool) else f"must be true or false, got {_kind(v)}"
    if tp is str:
        return v, None if isinstance(v, str) else f"must be a string, got {_kind(v)}"
    if tp in (int, float):
        why = _number(v, r, tp is int)
        return (v if tp is int or why else float(v)), why
    if typing.get_origin(tp) is tuple:
        if not isinstance(v, (list, tuple)):
            return v, f"must be an array, got {_kind(v)}"
        items = []
        for i, item in enumerate(v):
            item, why = _checked(args[0], item, dataclasses.replace(r, unique=False, nonempty=False))
            if why:
                return v, f"entry {i} {why}"
            items.append(item)
        if r.nonempty and not items:
            return v, "must not be empty"
        repeated = sorted({x for x in items if items.count(x) > 1})
        if r.unique and repeated:
            return v, f"repeats {repeated}"
        return tuple(items), None
    if typing.get_origin(tp) is dict:
        if not isinstance(v, dict):
            return v, f"must be a table, got {_kind(v)}"
        for k, item in v.items():
            _, why = _checked(args[1], item, r)
            if why:
                return v, f"{k} {why}"
        return dict(v), None
    raise TypeError(f"no schema check for {tp!r}")  # pragma: no cover - a bug in a table


class _Table:
    """A config table: `__post_init__` checks every field against its annotation and range."""

    TABLE: ClassVar[str]

    def __post_init__(self) -> None:
        hints = typing.get_type_hints(type(self))
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value, why = _checked(hints[f.name], getattr(self, f.name), f.metadata.get("range", _Range()))
            if why:
                raise _BadKey(self.TABLE, f.name, why)
            object.__setattr__(self, f.name, value)


@dataclass(frozen=True)
class BOSettings(_Table):
    """GP-LCB over the linear law's four gains, each in ``[-bound, bound]``."""

    TABLE: ClassVar[str] = "bo"
    episodes: int = _key(40, low=1, high=MAX_EPISODES)
    bound: float = _key(5.0, above=0)
    kappa: float = _key(2.0, low=0)
    n_initial: int = _key(8, low=1)
    noise: float = _key(0.1, low=0)
    warp: float | None = _key(None, above=0)


@dataclass(frozen=True)
class QuickSettings(_Table):
    """What ``--quick`` changes: fewer seeds and episodes."""

    TABLE: ClassVar[str] = "quick"
    train: tuple[int, ...] = _key((0, 1), low=0, high=MAX_SEED, unique=True, nonempty=True)
    evaluate: tuple[int, ...] = _key((1000, 1001), low=0, high=MAX_SEED, unique=True, nonempty=True)
    bo_episodes: int = _key(16, low=1, high=MAX_EPISODES)
    ddpg_episodes: int = _key(6, low=1, high=MAX_EPISODES)
    sweep_load_weight: tuple[float, ...] = _key((0.0, 0.1, 0.3, 1.0), low=0)


@dataclass(frozen=True)
class _Top(_Table):
    TABLE: ClassVar[str] = ""
    version: int = _key()
    name: str = _key("")
    title: str = _key("")


@dataclass(frozen=True)
class _Seeds(_Table):
    TABLE: ClassVar[str] = "seeds"
    train: tuple[int, ...] = _key(low=0, high=MAX_SEED, unique=True, nonempty=True)
    evaluate: tuple[int, ...] = _key(low=0, high=MAX_SEED, unique=True, nonempty=True)


@dataclass(frozen=True)
class _Sweep(_Table):
    TABLE: ClassVar[str] = "sweep"
    load_weight: tuple[float, ...] = _key((), low=0)
    seeds: int = _key(3, low=1)


#: The types of the ``[env]`` keys (`turbo.plant.EnvSpec`'s keywords; ``wind`` and ``params``
#: take objects, so a config cannot set them; ``turbine`` is a shipped deck's name or a ``.fst``
#: path, relative to the config file). `turbo.plant.EnvSpec` checks their ranges.
ENV_KEYS: dict[str, Any] = {
    "turbine": str,
    "case": str,
    "aero": str,
    "integrator": str,
    "dt_s": float,
    "episode_steps": int,
    "noise_sigma_m_s": float,
    "wind_mean_m_s": float,
    "turbulence_class": str,
    "hub_height_m": float,
    "wind_record_s": float,
    "rotor_effective_wind": bool,
    "channels": tuple[str, ...],
    "weight_tsr": float,
    "weight_power": float,
    "weight_loads": float,
    "loads": str,
    "reference_loads": dict[str, float],
    "trip": bool,
    "trip_speed_rad_s": float,
    "weight_overspeed": float,
    "trip_penalty": float,
    "initial": str,
    "action": str,
    "residual_pitch_deg": float,
    "residual_torque_nm": float,
    "action_repeat": int,
    "terminate_on_overpower": bool,
    "wind_mean_distribution": str,
    "wind_mean_range_m_s": tuple[float, ...],
    "weibull_shape": float,
    "wind_mean_bins_m_s": tuple[float, ...],
    "wind_episodes_per_record": int,
    "plant": str,
    "structural_substeps": int,
}
_TABLES = ("env", "seeds", "bo", "ddpg", "sweep", "quick")
_DDPG_EXTRA = {"observe": tuple[str, ...]}


@dataclass(frozen=True)
class ExperimentConfig:
    """One experiment: the environment, the seeds, and the agents' budgets.

    Attributes:
        env: keyword arguments of `turbo.plant.EnvSpec` (``case`` included).
        train_seeds: one training run per seed.
        eval_seeds: held-out winds for evaluation; disjoint from the training seeds.
        ddpg: fields of `turbo.agents.ddpg.DDPGConfig`.
        sweep_load_weight: load weights of the Pareto sweep (case B), empty for none.
        sweep_seeds: training seeds per load weight (the first of ``train_seeds``).
    """

    name: str
    title: str
    env: dict[str, Any]
    train_seeds: tuple[int, ...]
    eval_seeds: tuple[int, ...]
    bo: BOSettings = field(default_factory=BOSettings)
    ddpg: dict[str, Any] = field(default_factory=dict)
    sweep_load_weight: tuple[float, ...] = ()
    sweep_seeds: int = 3
    quick_settings: QuickSettings = field(default_factory=QuickSettings)
    source: str = ""

    def __post_init__(self) -> None:
        if self.env.get("case") not in ("A", "B"):
            raise ConfigError(f"{self.source}: env.case must be 'A' or 'B', got {self.env.get('case')!r}")
        if not self.train_seeds or not self.eval_seeds:
            raise ConfigError(f"{self.source}: seeds.train and seeds.evaluate must not be empty")
        overlap = set(self.train_seeds) & set(self.eval_seeds)
        if overlap:
            raise ConfigError(f"{self.source}: evaluation seeds {sorted(overlap)} are also training seeds")
        if any(not (w >= 0) for w in self.sweep_load_weight):
            raise ConfigError(
                f"{self.source}: [sweep] load_weight must be >= 0, got {list(self.sweep_load_weight)}"
            )
        if self.sweep_seeds < 1:
            raise ConfigError(f"{self.source}: [sweep] seeds must be >= 1, got {self.sweep_seeds}")

    @property
    def case(self) -> str:
        return str(self.env["case"])

    def quick(self) -> ExperimentConfig:
        """The ``--quick`` variant: the ``[quick]`` table's seeds and budgets."""
        q = self.quick_settings
        return dataclasses.replace(
            self,
            train_seeds=q.train,
            eval_seeds=q.evaluate,
            bo=dataclasses.replace(
                self.bo, episodes=q.bo_episodes, n_initial=min(self.bo.n_initial, q.bo_episodes)
            ),
            ddpg={**self.ddpg, "total_episodes": q.ddpg_episodes},
            sweep_load_weight=q.sweep_load_weight if self.sweep_load_weight else (),
        )

    @property
    def turbine(self) -> str | None:
        """The ``[env]`` table's turbine (a shipped deck's name or a ``.fst`` path); None: the
        built-in NREL 5-MW."""
        t = self.env.get("turbine")
        return None if t is None else str(t)

    def with_turbine(self, turbine: str) -> ExperimentConfig:
        """The experiment on another turbine (a shipped deck's name or a ``.fst`` path): its
        ``[env]`` table with ``turbine`` and the wind of that turbine's region 2.5
        (`operating_point_m_s`) as the mean wind. Everything else that is sized for a turbine
        follows it in the core: the linear law's scales and the residual's torque
        (`turbo.plant.EnvSpec.size_ratios`), case B's reference loads (the PI's on it)."""
        env = {**self.env, "turbine": turbine, "wind_mean_m_s": operating_point_m_s(turbine)}
        return dataclasses.replace(self, env=env)

    def with_plant(self, plant: str) -> ExperimentConfig:
        """The experiment on another plant kind (``"rigid"`` or ``"structural"``, `EnvSpec`'s
        ``plant``): its ``[env]`` table with ``plant``."""
        if plant not in ("rigid", "structural"):
            raise ConfigError(f"plant must be 'rigid' or 'structural', got {plant!r}")
        return dataclasses.replace(self, env={**self.env, "plant": plant})

    def with_seeds(self, n: int) -> ExperimentConfig:
        """The first ``n`` training seeds (``n`` may exceed the file's list: it is extended)."""
        if n < 1:
            raise ConfigError(f"--seeds must be >= 1, got {n}")
        seeds = list(self.train_seeds)
        while len(seeds) < n:
            seeds.append(max(seeds) + 1)
        if set(seeds[:n]) & set(self.eval_seeds):
            raise ConfigError(
                f"training seeds {seeds[:n]} would overlap the evaluation seeds {list(self.eval_seeds)}"
            )
        return dataclasses.replace(self, train_seeds=tuple(seeds[:n]))


def operating_point_m_s(turbine: Any) -> float:
    """The reproduction's mean wind on ``turbine`` (a shipped deck's name, a ``.fst`` path or a
    `turbo.turbines.Turbine`): the wind of its region 2.5, where the rotor at its optimal
    tip-speed ratio reaches rated speed (`turbo.plant.EnvSpec.region25_wind_m_s`, defined in
    the core). The seed's 10.5 m/s on the NREL 5-MW lies near it (10.36 m/s on the built-in
    5-MW's rotor)."""
    from turbo.turbines import spec_with_turbine

    return float(spec_with_turbine(turbine=turbine).region25_wind_m_s)


def env_kwargs(env: Mapping[str, Any], **overrides: Any) -> dict[str, Any]:
    """Keyword arguments of `turbo.plant.EnvSpec` (and the Gymnasium envs) from an ``[env]`` table
    with ``overrides``."""
    return {**env, **overrides}


def env_spec(env: Mapping[str, Any], **overrides: Any) -> EnvSpec:
    """The `turbo.plant.EnvSpec` of an ``[env]`` table with ``overrides``: the one place a config
    becomes an env."""
    from turbo.turbines import spec_with_turbine

    return spec_with_turbine(**env_kwargs(env, **overrides))


def _key_line(text: str, table: str, key: str) -> int | None:
    """The line of ``key`` in ``[table]`` of a TOML text (``table`` "" for the top level)."""
    current = ""
    header = re.compile(r"^\s*\[\s*([^\]\s]+)\s*\]")
    wanted = re.compile(rf"^\s*[\"']?{re.escape(key)}[\"']?\s*=")
    for n, line in enumerate(text.splitlines(), start=1):
        m = header.match(line)
        if m:
            current = m.group(1)
            if not table and current == key:  # a table, named at the top level
                return n
        elif current == table and wanted.match(line):
            return n
    return None


class _Source:
    """A config file and its text: errors that name the file, the table, the key and its line."""

    def __init__(self, path: pathlib.Path, text: str) -> None:
        self.path, self.text = str(path), text

    def error(self, table: str, key: str, problem: str) -> ConfigError:
        line = _key_line(self.text, table, key)
        at = f"{self.path}:{line}" if line is not None else self.path
        return ConfigError(f"{at}: {_where(table, key)}: {problem}")

    def table(self, raw: Mapping[str, Any], name: str) -> dict[str, Any]:
        v = raw.get(name, {})
        if not isinstance(v, dict):
            raise self.error("", name, f"must be a table [{name}], got {_kind(v)}")
        return v

    def unknown(self, table: str, values: Mapping[str, Any], known: set[str] | dict[str, Any]) -> None:
        for key in values:
            if key not in known:
                close = difflib.get_close_matches(key, list(known), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                where = f"[{table}]" if table else "the top level"
                raise self.error(table, key, f"unknown key in {where}{hint}")

    def settings(self, cls: type[Any], values: Mapping[str, Any]) -> Any:
        """``cls(**values)``, each key checked against ``cls``'s schema."""
        self.unknown(cls.TABLE, values, {f.name for f in dataclasses.fields(cls)})
        try:
            return cls(**values)
        except _BadKey as e:
            raise self.error(e.table, e.key, e.problem) from None
        except TypeError as e:  # a required key is missing
            missing = re.findall(r"'(\w+)'", str(e))
            raise self.error(cls.TABLE, missing[0] if missing else "?", "is required") from None

    def types(self, table: str, values: Mapping[str, Any], types: Mapping[str, Any]) -> dict[str, Any]:
        """``values`` checked against ``types`` (key -> type); unknown keys are errors."""
        for key in values:
            if key in RENAMED_KEYWORDS and table in ("env", "ddpg"):
                new = RENAMED_KEYWORDS[key]
                raise self.error(table, key, f"renamed with their units: {key} -> {new}")
        self.unknown(table, values, dict(types))
        out = {}
        for key, v in values.items():
            out[key], why = _checked(types[key], v, _Range())
            if why:
                raise self.error(table, key, why)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in out.items()}

    def turbine(self, turbine: str, *, has_wind: bool) -> dict[str, Any]:
        """``[env] turbine``, a shipped deck's name or a ``.fst`` path relative to the file,
        read once; with the region-2.5 wind as ``wind_mean_m_s`` unless the table sets one."""
        from turbo.errors import TurboError
        from turbo.turbines import SHIPPED as DECKS

        value = turbine
        if turbine not in DECKS:
            deck = pathlib.Path(turbine).expanduser()
            value = str(deck if deck.is_absolute() else (pathlib.Path(self.path).parent / deck).resolve())
            if not pathlib.Path(value).is_file():
                raise self.error(
                    "env", "turbine", f"{turbine!r} is neither a shipped deck ({', '.join(DECKS)}) nor a file"
                )
        try:
            wind = operating_point_m_s(value)
        except (TurboError, ImportError) as e:
            raise self.error("env", "turbine", str(e).replace("\n", "; ")) from e
        return {"turbine": value} | ({} if has_wind else {"wind_mean_m_s": wind})

    def env(self, table: str, env: Mapping[str, Any], keys: Mapping[str, Any]) -> None:
        """Builds the env's `turbo.plant.EnvSpec`: a bad value raises `ConfigError` that names
        the file, ``table`` and the key of ``keys`` the message starts with (or, for a keyword
        of `EnvSpec` that ``keys`` names another way, that key)."""
        from turbo.errors import TurboError

        try:
            env_spec(env)
        except (TypeError, TurboError) as e:
            msg = str(e).replace("\n", "; ")
            names = {"observation channel": "channels", **{k: k for k in keys}}
            named = (k for k in names if re.match(rf"\W*(unknown )?{re.escape(k)}\b", msg))
            key = next((names[k] for k in named), None)
            key = next((k for k, v in keys.items() if v == key), None)
            if key is not None:
                raise self.error(table, key, msg) from e
            raise ConfigError(f"{self.path}: [{table}]: {msg}") from e


def check_env(env: Mapping[str, Any], source: str) -> None:
    """Checks an ``[env]`` table: the types of its keys, then `turbo.plant.EnvSpec` of it.

    Raises:
        ConfigError: a bad key or value, naming ``source`` and the key.
    """
    src = _Source(pathlib.Path(source), "")
    checked = src.types("env", env, ENV_KEYS)
    src.env("env", checked, {k: k for k in checked})


def _check_ddpg(src: _Source, ddpg: Mapping[str, Any], env: Mapping[str, Any]) -> dict[str, Any]:
    """The ``[ddpg]`` table checked: `turbo.agents.ddpg.DDPGConfig`'s fields, ``observe`` (extra
    observation channels) and the env's action keys, with the env they make."""
    from turbo.agents.ddpg_config import ACTION_KEYS, DDPGConfig

    fields = {f.name: f for f in dataclasses.fields(DDPGConfig)}
    if "seed" in ddpg:
        raise src.error("ddpg", "seed", "is set per training seed (training_wind(t, 0)); remove it")
    types = {**{k: ENV_KEYS[k] for k in ACTION_KEYS}, **_DDPG_EXTRA}
    src.unknown("ddpg", ddpg, {**types, **{k: f for k, f in fields.items() if k != "seed"}})
    env_part = src.types("ddpg", {k: v for k, v in ddpg.items() if k in types}, types)
    agent = {k: v for k, v in ddpg.items() if k not in types}
    try:
        DDPGConfig(**agent)
    except ConfigError as e:
        key = next((k for k in agent if re.match(rf"{re.escape(k)}\b", str(e))), None)
        if key is None:
            raise ConfigError(f"{src.path}: [ddpg]: {e}") from None
        raise src.error("ddpg", key, str(e)) from None
    if env_part:
        channels = env_part.pop("observe", [])
        keys = {k: k for k in env_part} | ({"observe": "channels"} if "observe" in ddpg else {})
        src.env("ddpg", env_kwargs(env, channels=channels, **env_part), keys)
    return dict(ddpg)


def load_config(name_or_path: str | pathlib.Path) -> ExperimentConfig:
    """Reads a shipped config by name (``"case_a"``, ``"case_b"``) or a TOML file by path.

    Every key of every table is checked against its type and range (the dataclasses above,
    `ENV_KEYS` with `turbo.plant.EnvSpec`, and `turbo.agents.ddpg.DDPGConfig`).

    Raises:
        ConfigError: no such config, or a bad key or value; the message names the file, the
            table, the key and its line.
    """
    path = pathlib.Path(name_or_path)
    if str(name_or_path) in SHIPPED:
        path = CONFIG_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        raise ConfigError(
            f"no experiment config {str(name_or_path)!r} (shipped: {', '.join(SHIPPED)}, or a .toml path)"
        )
    try:
        text = path.read_bytes().decode()
        raw = tomllib.loads(text)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise ConfigError(f"{path}: not a readable TOML file: {e}") from e
    except RecursionError as e:  # the parser recurses once per nested array or table
        raise ConfigError(f"{path}: not a readable TOML file: its values nest too deeply") from e
    src = _Source(path, text)
    src.unknown("", raw, {f.name for f in dataclasses.fields(_Top)} | set(_TABLES))
    top = src.settings(_Top, {k: v for k, v in raw.items() if k not in _TABLES})
    if top.version != VERSION:
        raise src.error("", "version", f"must be {VERSION}, got {top.version}")
    name = top.name or path.stem
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}", name):
        raise src.error(
            "", "name", f"must be a folder name of letters, digits, '_', '.' and '-', got {name!r}"
        )
    tables = {t: src.table(raw, t) for t in _TABLES}
    env = src.types("env", tables["env"], ENV_KEYS)
    if env.get("case") not in ("A", "B"):
        raise src.error("env", "case", f"must be 'A' or 'B', got {env.get('case')!r}")
    if "turbine" in env:
        env.update(src.turbine(env["turbine"], has_wind="wind_mean_m_s" in env))
    src.env("env", env, {k: k for k in env})
    seeds = src.settings(_Seeds, tables["seeds"])
    quick = src.settings(QuickSettings, tables["quick"])
    for table, s in (("seeds", seeds), ("quick", quick)):
        overlap = sorted(set(s.train) & set(s.evaluate))
        if overlap:
            raise src.error(table, "evaluate", f"evaluation seeds {overlap} are also training seeds")
    sweep = src.settings(_Sweep, tables["sweep"])
    try:
        cfg = ExperimentConfig(
            name=name,
            title=top.title or path.stem,
            env=env,
            train_seeds=seeds.train,
            eval_seeds=seeds.evaluate,
            bo=src.settings(BOSettings, tables["bo"]),
            ddpg=_check_ddpg(src, tables["ddpg"], env),
            sweep_load_weight=sweep.load_weight,
            sweep_seeds=sweep.seeds,
            quick_settings=quick,
            source=str(path),
        )
    except _BadKey as e:
        raise src.error(e.table, e.key, e.problem) from None
    return cfg
