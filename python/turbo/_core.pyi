# Hand-written stub of the native module; `python -m mypy.stubtest turbo._core` checks it.
from collections.abc import Sequence
from os import PathLike
from typing import Any, final

import numpy as np
import numpy.typing as npt
import polars as pl

__version__: str
__all__ = [
    "Airfoil",
    "BatchEnv",
    "BladeLoads",
    "CpSurface",
    "EnvSpec",
    "NativePolicy",
    "OperatingPoint",
    "Rotor",
    "TurbineParams",
    "WindSeries",
    "__version__",
    "butter_lowpass",
    "lowpass",
    "rollout",
]

_F64 = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike
_Path = str | PathLike[str]

@final
class Airfoil:
    @staticmethod
    def from_file(path: _Path, *, polar_fit: str = "smoothing", cd_max: float = 1.29) -> Airfoil: ...
    @staticmethod
    def from_table(
        alpha_deg: _F64,
        cl: _F64,
        cd: _F64,
        cm: _F64 | None = None,
        *,
        reynolds: float | None = None,
        name: str = "airfoil",
        polar_fit: str = "smoothing",
        cd_max: float = 1.29,
    ) -> Airfoil: ...
    @property
    def name(self) -> str: ...
    @property
    def polar_fit(self) -> str: ...
    def evaluate(self, alpha_deg: _ArrayLike, reynolds: float = 1.0e6) -> tuple[_F64, _F64, _F64]: ...
    def tables(self) -> list[dict[str, Any]]: ...

@final
class Rotor:
    def __new__(
        cls,
        r: _F64,
        chord: _F64,
        twist_deg: _F64,
        airfoils: list[Airfoil],
        airfoil_index: list[int],
        *,
        hub_radius: float,
        tip_radius: float,
        n_blades: int = 3,
        **options: float | bool | int | None,
    ) -> Rotor: ...
    @staticmethod
    def nrel5mw(*, polar_fit: str = "smoothing", **options: float | bool | int | None) -> Rotor: ...
    @staticmethod
    def from_aerodyn(
        blade_file: _Path,
        airfoil_files: list[_Path],
        *,
        hub_radius: float,
        n_blades: int = 3,
        polar_fit: str = "smoothing",
        cd_max: float = 1.29,
        **options: float | bool | int | None,
    ) -> Rotor: ...
    def with_options(self, **options: float | bool | int | None) -> Rotor: ...
    @property
    def options(self) -> dict[str, float | bool | int | None]: ...
    @property
    def radius(self) -> float: ...
    @property
    def hub_radius(self) -> float: ...
    @property
    def tip_radius(self) -> float: ...
    @property
    def n_blades(self) -> int: ...
    @property
    def n_sectors(self) -> int: ...
    @property
    def r(self) -> _F64: ...
    @property
    def chord(self) -> _F64: ...
    @property
    def twist_deg(self) -> _F64: ...
    @property
    def airfoils(self) -> list[Airfoil]: ...
    def evaluate(self, wind_speed: float, rotor_speed: float, pitch_deg: float = 0.0) -> OperatingPoint: ...
    def evaluate_many(self, wind_speed: _F64, rotor_speed: _F64, pitch_deg: _F64) -> dict[str, _F64]: ...
    def blade_loads(
        self, wind_speed: float, rotor_speed: float, pitch_deg: float = 0.0, azimuth_deg: float = 0.0
    ) -> BladeLoads: ...
    def surface(self, tsr: _F64, pitch_deg: _F64, *, wind_speed: float = 10.5) -> CpSurface: ...

@final
class OperatingPoint:
    @property
    def power(self) -> float: ...
    @property
    def thrust(self) -> float: ...
    @property
    def torque(self) -> float: ...
    @property
    def cp(self) -> float: ...
    @property
    def ct(self) -> float: ...
    @property
    def cq(self) -> float: ...
    @property
    def flap_moment(self) -> float: ...
    @property
    def edge_moment(self) -> float: ...
    @property
    def nodes(self) -> pl.DataFrame: ...

@final
class BladeLoads:
    @property
    def azimuth_deg(self) -> float: ...
    @property
    def hub_force(self) -> _F64: ...
    @property
    def torque(self) -> float: ...
    @property
    def thrust(self) -> float: ...
    @property
    def flap_moment(self) -> float: ...
    @property
    def edge_moment(self) -> float: ...
    @property
    def nodes(self) -> pl.DataFrame: ...

@final
class CpSurface:
    def __new__(
        cls, tsr: _F64, pitch_deg: _F64, cp: _F64, ct: _F64, cq: _F64, *, wind_speed: float = 10.5
    ) -> CpSurface: ...
    @staticmethod
    def load(path: _Path) -> CpSurface: ...
    def save(self, path: _Path, *, turbine_name: str = "NREL-5MW") -> None: ...
    @property
    def tsr(self) -> _F64: ...
    @property
    def pitch_deg(self) -> _F64: ...
    @property
    def wind_speed(self) -> float: ...
    @property
    def cp(self) -> _F64: ...
    @property
    def ct(self) -> _F64: ...
    @property
    def cq(self) -> _F64: ...
    @property
    def notes(self) -> list[str]: ...
    @property
    def cp_max(self) -> tuple[float, float, float]: ...
    def lookup(self, tsr: _ArrayLike, pitch_deg: _ArrayLike) -> tuple[_F64, _F64, _F64]: ...
    def cp_at(self, tsr: _ArrayLike, pitch_deg: _ArrayLike) -> _F64: ...
    def ct_at(self, tsr: _ArrayLike, pitch_deg: _ArrayLike) -> _F64: ...
    def cq_at(self, tsr: _ArrayLike, pitch_deg: _ArrayLike) -> _F64: ...

@final
class TurbineParams:
    @staticmethod
    def nrel5mw() -> TurbineParams: ...
    @staticmethod
    def load(path: _Path) -> TurbineParams: ...
    def to_toml(self) -> str: ...
    @property
    def total_inertia(self) -> float: ...
    @property
    def gearbox_ratio(self) -> float: ...
    @property
    def generator_efficiency(self) -> float: ...
    @property
    def rated_power(self) -> float: ...

@final
class WindSeries:
    def __new__(cls, time: _F64, speed: _F64) -> WindSeries: ...
    @staticmethod
    def kaimal(
        *,
        mean: float = 10.5,
        turbulence_class: str = "B",
        hub_height: float = 90.0,
        duration: float = 100.0,
        dt: float = 0.025,
        seed: int = 0,
    ) -> WindSeries: ...
    @staticmethod
    def steady(speed: float) -> WindSeries: ...
    @staticmethod
    def step(before: float, after: float, at: float) -> WindSeries: ...
    @staticmethod
    def ramp(start_speed: float, end_speed: float, start: float, end: float) -> WindSeries: ...
    @staticmethod
    def from_csv(path: _Path) -> WindSeries: ...
    @staticmethod
    def from_uniform_wind(path: _Path) -> WindSeries: ...
    @staticmethod
    def from_turbsim(path: _Path, *, disc_radius: float | None = None) -> WindSeries: ...
    @property
    def time(self) -> _F64: ...
    @property
    def speed(self) -> _F64: ...
    def at(self, t: float) -> float: ...

def butter_lowpass(order: int = 5, cutoff: float = 0.25, fs: float = 40.0) -> _F64: ...
def lowpass(
    x: _F64, *, order: int = 5, cutoff: float = 0.25, fs: float = 40.0, steady: bool = False
) -> _F64: ...

@final
class EnvSpec:
    def __new__(
        cls,
        *,
        case: str = "A",
        aero: str = "surface",
        integrator: str = "euler",
        dt: float = 0.025,
        episode_steps: int = 4000,
        noise_sigma: float = 0.1,
        wind: WindSeries | None = None,
        wind_mean: float = 10.5,
        turbulence_class: str = "B",
        hub_height: float = 90.0,
        channels: list[str] = ...,
        tsr_weight: float = 1.0,
        power_weight: float = 1.0,
        load_weight: float = 1.0,
        reference_forces: tuple[float, float, float] | None = None,
        terminate_on_overspeed: bool = False,
        terminate_on_overpower: bool = False,
        params: TurbineParams | None = None,
    ) -> EnvSpec: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def episode_steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def case(self) -> str: ...
    @property
    def optimum(self) -> tuple[float, float]: ...
    @property
    def max_rates(self) -> tuple[float, float]: ...
    @property
    def observation_channels(self) -> list[str]: ...
    @property
    def max_torque(self) -> float: ...
    def linear_scales(self) -> list[tuple[str, tuple[float, float]]]: ...
    @staticmethod
    def info_channels() -> list[str]: ...

@final
class BatchEnv:
    def __new__(cls, spec: EnvSpec, num_envs: int, *, seed: int = 0) -> BatchEnv: ...
    @property
    def num_envs(self) -> int: ...
    def reset(self, seed: int | None = None) -> _F64: ...
    def step_into(
        self,
        actions: _F64,
        obs: _F64,
        rewards: _F64,
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
        info: _F64,
        *,
        info_layout: str = "env",
    ) -> None: ...

def rollout(
    spec: EnvSpec,
    controller: str,
    seeds: list[int],
    *,
    w: Sequence[float] | None = None,
    state_offset: Sequence[float] | None = None,
    state_scale: Sequence[float] | None = None,
    setpoint_offset: Sequence[float] | None = None,
    setpoint_scale: Sequence[float] | None = None,
    log: bool = False,
) -> tuple[pl.DataFrame, list[pl.DataFrame] | None]: ...

@final
class NativePolicy:
    def __new__(
        cls,
        spec: EnvSpec,
        controller: str,
        num_envs: int,
        *,
        w: Sequence[float] | None = None,
        state_offset: Sequence[float] | None = None,
        state_scale: Sequence[float] | None = None,
        setpoint_offset: Sequence[float] | None = None,
        setpoint_scale: Sequence[float] | None = None,
    ) -> NativePolicy: ...
    @property
    def name(self) -> str: ...
    @property
    def num_envs(self) -> int: ...
    def reset(self, obs: npt.NDArray[np.float64], mask: Sequence[bool] | None = None) -> None: ...
    def act(self, obs: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
