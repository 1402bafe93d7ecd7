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
import pathlib
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from turbo.errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

if TYPE_CHECKING:
    from turbo.plant import EnvSpec

__all__ = ["BOSettings", "ExperimentConfig", "SHIPPED", "env_kwargs", "env_spec", "load_config"]

CONFIG_DIR = pathlib.Path(__file__).parent / "configs"
SHIPPED = ("case_a", "case_b", "case_b_fatigue")
VERSION = 1


@dataclass(frozen=True)
class BOSettings:
    """GP-LCB over the linear law's four gains, each in ``[-bound, bound]``."""

    episodes: int = 40
    bound: float = 5.0
    kappa: float = 2.0
    n_initial: int = 8
    noise: float = 0.1
    warp: float | None = None


@dataclass(frozen=True)
class QuickSettings:
    """What ``--quick`` changes: fewer seeds and episodes."""

    train: tuple[int, ...] = (0, 1)
    evaluate: tuple[int, ...] = (1000, 1001)
    bo_episodes: int = 16
    ddpg_episodes: int = 6
    sweep_load_weight: tuple[float, ...] = (0.0, 0.1, 0.3, 1.0)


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
        if self.bo.episodes < 1 or self.bo.n_initial < 1 or not self.bo.bound > 0 or not self.bo.noise >= 0:
            raise ConfigError(
                f"{self.source}: bo needs episodes >= 1, n_initial >= 1, bound > 0 and noise >= 0"
            )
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


def env_kwargs(env: Mapping[str, Any], **overrides: Any) -> dict[str, Any]:
    """Keyword arguments of `turbo.plant.EnvSpec` (and the Gymnasium envs) from an ``[env]`` table
    with ``overrides``."""
    return {**env, **overrides}


def env_spec(env: Mapping[str, Any], **overrides: Any) -> EnvSpec:
    """The `turbo.plant.EnvSpec` of an ``[env]`` table with ``overrides``: the one place a config
    becomes an env."""
    from turbo.plant import spec_from_keywords

    return spec_from_keywords(**env_kwargs(env, **overrides))


def check_env(env: Mapping[str, Any], source: str) -> None:
    """Builds the `turbo.plant.EnvSpec` of an ``[env]`` table; a bad key or value raises
    `ConfigError` that names ``source`` and the key."""
    from turbo.errors import TurboError

    try:
        env_spec(env)
    except TypeError as e:
        raise ConfigError(f"{source}: [env]: {e}") from e
    except TurboError as e:
        raise ConfigError(f"{source}: [env]: {e}") from e


def _table(d: dict[str, Any], key: str, source: str) -> dict[str, Any]:
    v = d.get(key, {})
    if not isinstance(v, dict):
        raise ConfigError(f"{source}: [{key}] must be a table")
    return v


def _settings(cls: type[Any], values: dict[str, Any], source: str, section: str) -> Any:
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(values) - names
    if unknown:
        raise ConfigError(f"{source}: unknown keys in [{section}]: {sorted(unknown)}")
    converted = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    try:
        return cls(**converted)
    except TypeError as e:
        raise ConfigError(f"{source}: [{section}]: {e}") from e


def load_config(name_or_path: str | pathlib.Path) -> ExperimentConfig:
    """Reads a shipped config by name (``"case_a"``, ``"case_b"``) or a TOML file by path."""
    path = pathlib.Path(name_or_path)
    if str(name_or_path) in SHIPPED:
        path = CONFIG_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        raise ConfigError(
            f"no experiment config {str(name_or_path)!r} (shipped: {', '.join(SHIPPED)}, or a .toml path)"
        )
    source = str(path)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{source}: {e}") from e
    if raw.get("version") != VERSION:
        raise ConfigError(f"{source}: version must be {VERSION}, got {raw.get('version')!r}")
    unknown = set(raw) - {"version", "name", "title", "env", "seeds", "bo", "ddpg", "sweep", "quick"}
    if unknown:
        raise ConfigError(f"{source}: unknown top-level keys {sorted(unknown)}")
    seeds = _table(raw, "seeds", source)
    sweep = _table(raw, "sweep", source)
    unknown_sweep = set(sweep) - {"load_weight", "seeds"}
    if unknown_sweep:
        raise ConfigError(f"{source}: unknown keys in [sweep]: {sorted(unknown_sweep)}")
    env = dict(_table(raw, "env", source))
    check_env(env, source)
    try:
        train = tuple(int(s) for s in seeds["train"])
        evaluate = tuple(int(s) for s in seeds["evaluate"])
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"{source}: [seeds] needs integer lists 'train' and 'evaluate' ({e})") from e
    return ExperimentConfig(
        name=str(raw.get("name", path.stem)),
        title=str(raw.get("title", path.stem)),
        env=env,
        train_seeds=train,
        eval_seeds=evaluate,
        bo=_settings(BOSettings, _table(raw, "bo", source), source, "bo"),
        ddpg=dict(_table(raw, "ddpg", source)),
        sweep_load_weight=tuple(float(w) for w in sweep.get("load_weight", ())),
        sweep_seeds=int(sweep.get("seeds", 3)),
        quick_settings=_settings(QuickSettings, _table(raw, "quick", source), source, "quick"),
        source=source,
    )
