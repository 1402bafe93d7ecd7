"""The power curve of a turbine under the NREL baseline, played in the plant: steady winds (and
optionally turbulent classes) across the operating range, one row per wind (and seed).

Each point is a native rollout of the ``baseline`` controller on ``EnvSpec(turbine=...)``, started
at the baseline's trim, and averaged over its last ``average_s`` seconds. Where
`turbo.analysis.steady_state` gives the *ideal* curve (the rotor at its optimum, no controller),
this is the curve the controller actually holds; `turbo.plots.operating_curve` draws it.

>>> from turbo.experiments.power_curve import power_curve
>>> curve = power_curve(winds_m_s=[8.0, 16.0], duration_s=20.0, average_s=5.0)
>>> [round(p / 1e6, 2) for p in curve["power_w"]]
[1.77, 5.0]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import polars as pl

from turbo.errors import ConfigError
from turbo.plant import EnvSpec, WindSeries, rollout

__all__ = ["COLUMNS", "cut_in_rad_s", "power_curve", "wind_grid"]

#: The table's columns: where the point was taken, then its means (SI units; pitch in deg at the
#: edge), its worst rotor speed, the share of its averaged steps in region 1 (the rotor below the
#: baseline's cut-in speed, no generator torque) and whether it tripped.
COLUMNS = (
    "turbulence",
    "wind_m_s",
    "seed",
    "power_w",
    "aero_power_w",
    "rotor_speed_rad_s",
    "pitch_deg",
    "torque_nm",
    "thrust_n",
    "tsr",
    "cp",
    "ct",
    "max_rotor_speed_rad_s",
    "region1_fraction",
    "tripped",
)


def wind_grid(start_m_s: float = 3.0, stop_m_s: float = 25.0, step_m_s: float = 0.5) -> list[float]:
    """``start`` to ``stop`` (inclusive) in steps of ``step``, m/s."""
    if not (math.isfinite(step_m_s) and step_m_s > 0):
        raise ConfigError(f"step_m_s must be > 0, got {step_m_s}")
    if not (math.isfinite(start_m_s) and math.isfinite(stop_m_s) and 0 < start_m_s <= stop_m_s):
        raise ConfigError(f"the wind range must satisfy 0 < start <= stop, got {start_m_s}..{stop_m_s}")
    n = int(math.floor((stop_m_s - start_m_s) / step_m_s + 1e-9))
    return [round(start_m_s + k * step_m_s, 10) for k in range(n + 1)]


def cut_in_rad_s(spec: EnvSpec) -> float:
    """The rotor speed below which the baseline holds no generator torque (region 1), rad/s."""
    return float(dict(spec.baseline_gains())["cut_in_speed_rad_s"]) / spec.params.gearbox_ratio


def _point(spec: EnvSpec, seed: int, wind_m_s: float, average_steps: int, label: str) -> dict[str, Any]:
    summary, logs = rollout(spec, "baseline", [seed], log=True)
    assert logs is not None
    log = logs[0]
    tail = log.tail(min(average_steps, log.height))
    u = tail["wind"].to_numpy()
    area = math.pi * spec.radius_m**2
    q = 0.5 * spec.air_density_kg_m3 * area
    aero = float(tail["aero_power"].mean())  # type: ignore[arg-type]
    thrust = float(tail["thrust"].mean())  # type: ignore[arg-type]
    return {
        "turbulence": label,
        "wind_m_s": wind_m_s,
        "seed": seed,
        "power_w": float(tail["power"].mean()),  # type: ignore[arg-type]
        "aero_power_w": aero,
        "rotor_speed_rad_s": float(tail["rotor_speed"].mean()),  # type: ignore[arg-type]
        "pitch_deg": math.degrees(float(tail["pitch"].mean())),  # type: ignore[arg-type]
        "torque_nm": float(tail["torque"].mean()),  # type: ignore[arg-type]
        "thrust_n": thrust,
        "tsr": float(tail["tsr"].mean()),  # type: ignore[arg-type]
        # Power and thrust coefficients of the means, on the wind's cube and square means.
        "cp": aero / (q * float(np.mean(u**3))),
        "ct": thrust / (q * float(np.mean(u**2))),
        "max_rotor_speed_rad_s": float(log["rotor_speed"].max()),  # type: ignore[arg-type]
        "region1_fraction": float(np.mean(tail["rotor_speed"].to_numpy() < cut_in_rad_s(spec))),
        "tripped": bool(summary["tripped"][0]),
    }


def power_curve(
    turbine: Any = None,
    *,
    winds_m_s: Sequence[float] | None = None,
    turbulence_classes: Sequence[str] = (),
    seeds: Sequence[int] = (0,),
    duration_s: float = 120.0,
    average_s: float = 30.0,
    dt_s: float = 0.025,
    progress: Callable[[int], None] | None = None,
) -> pl.DataFrame:
    """The baseline's power curve on ``turbine`` (a `turbo.turbines.Turbine`; None: the built-in
    NREL 5-MW).

    Args:
        turbine: the turbine, as `EnvSpec(turbine=...)` takes it.
        winds_m_s: ``(n,)`` wind speeds, m/s; None: 3 to 25 m/s in 0.5 m/s steps (`wind_grid`).
        turbulence_classes: IEC classes ("A", "B", "C") to play beside the steady winds, as
            Kaimal turbulence of each mean wind (which must lie in cut-in..cut-out), once per seed.
        seeds: the turbulent episodes' seeds.
        duration_s: each episode's length, s.
        average_s: the averaged tail of each episode, s (at most ``duration_s``).
        dt_s: the plant's step, s.
        progress: called with the number of points done after each point.

    Returns:
        One row per point, `COLUMNS`; the steady rows have ``turbulence = "steady"`` and seed 0.
    """
    winds = list(wind_grid() if winds_m_s is None else winds_m_s)
    if not winds:
        raise ConfigError("winds_m_s is empty")
    if not (0 < average_s <= duration_s):
        raise ConfigError(f"average_s must lie in (0, duration_s = {duration_s}], got {average_s}")
    steps = int(round(duration_s / dt_s))
    average_steps = max(1, int(round(average_s / dt_s)))
    common: dict[str, Any] = {"turbine": turbine, "dt_s": dt_s, "episode_steps": steps}
    rows: list[dict[str, Any]] = []
    for u in winds:
        spec = EnvSpec(wind=WindSeries.steady(u), noise_sigma_m_s=0.0, **common)
        rows.append(_point(spec, 0, u, average_steps, "steady"))
        if progress is not None:
            progress(len(rows))
    for cls in turbulence_classes:
        for u in winds:
            spec = EnvSpec(wind_mean_m_s=u, turbulence_class=cls, **common)
            for seed in seeds:
                rows.append(_point(spec, seed, u, average_steps, cls))
                if progress is not None:
                    progress(len(rows))
    return pl.DataFrame(rows).select(COLUMNS)
