"""Steady operating points of a variable-speed, variable-pitch turbine: the ideal power curve
(region 2 at the rotor's optimum, 2.5 where rated rotor speed caps it, 3 pitched to rated
power), from BEM solves of a `turbo.bem.Rotor` or lookups in a `turbo.bem.CpSurface`.

>>> import numpy as np
>>> from turbo.bem import Rotor
>>> from turbo.analysis.steady_state import steady_state
>>> curve = steady_state(Rotor.nrel5mw(), np.array([10.5, 18.0]))
>>> curve["region"].to_list()
['2.5', '3']
>>> round(curve["power_w"][1] / 1e6, 3)
5.0
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import polars as pl

from turbo._core import CpSurface, Rotor, TurbineParams
from turbo.errors import InputError, ShapeError

__all__ = ["steady_state", "turbine_constants"]

_F64 = npt.NDArray[np.float64]


def turbine_constants(params: TurbineParams) -> dict[str, float]:
    """Every field of ``params`` by name (SI units, radians)."""
    return params.as_dict()


def steady_state(
    source: Rotor | CpSurface,
    wind_speeds: npt.ArrayLike,
    *,
    params: TurbineParams | None = None,
    radius_m: float | None = None,
    limit_rotor_speed: bool = True,
) -> pl.DataFrame:
    """Ideal steady operating points of a variable-speed, variable-pitch turbine.

    Region 2: pitch at its minimum and the tip-speed ratio that maximises power, with the rotor
    speed capped at the rated rotor speed (region 2.5 where the cap binds, as it does for the
    NREL 5-MW just below rated wind). Region 3: the capped rotor speed and the smallest pitch at
    or above the minimum at which electrical power equals the rated power (coarse scan for the
    first crossing, then bisection). Electrical power is ``eta * P_aero``, the drivetrain's
    steady state (``N tau_gen = tau_aero``).

    The optimum is searched on a tip-speed-ratio grid of step 0.05 (over 2..14 for a rotor, over
    the surface's tsr axis for a surface, whose interpolant peaks at a grid node).
    With a ``Rotor`` each point is a BEM solve; with a ``CpSurface`` it is a lookup in its tables,
    kept inside the surface's tsr and pitch axes (no extrapolation), with the air density from
    ``params`` and the radius ``radius_m`` (default: the NREL 5-MW's). Points whose tip-speed
    ratio or pitch fall outside what the source covers have NaN power and region ``"unresolved"``.

    Args:
        source: a rotor or a Cp surface.
        wind_speeds: ``(n,)`` hub-height wind speeds, m/s, positive.
        params: turbine constants (rated power, efficiency, rated rotor speed, pitch range);
            default NREL 5-MW.
        radius_m: rotor radius for a surface, m; ignored for a rotor.
        limit_rotor_speed: cap the rotor speed at the rated rotor speed.

    Returns:
        One row per wind speed: ``wind_speed_m_s``, ``rotor_speed_rad_s``, ``tsr``,
        ``pitch_deg`` (degrees, as the sources take pitch), ``cp``, ``aero_power_w`` and
        ``power_w`` (electrical), ``region`` (``"2"``, ``"2.5"``, ``"3"`` or ``"unresolved"``).
    """
    u = np.atleast_1d(np.asarray(wind_speeds, dtype=np.float64))
    if u.ndim != 1 or u.size == 0:
        raise ShapeError(f"wind_speeds must be a non-empty 1-D array, got shape {u.shape}")
    if not np.all(np.isfinite(u)) or np.any(u <= 0.0):
        raise InputError("wind_speeds must be finite and positive")
    consts = turbine_constants(params if params is not None else TurbineParams.nrel5mw())
    eta = consts["generator_efficiency"]
    rated = consts["rated_power_w"]
    omega_max = consts["rated_rotor_speed_rad_s"] if limit_rotor_speed else np.inf
    pitch_lo = np.degrees(consts["min_pitch_rad"])
    pitch_hi = np.degrees(consts["max_pitch_rad"])

    if isinstance(source, Rotor):
        radius = source.radius
        tsr_lo, tsr_hi = 2.0, 14.0
        rho = float(source.options.get("air_density_kg_m3") or consts["air_density_kg_m3"])

        def aero(wind: _F64, omega: _F64, pitch_deg: _F64) -> _F64:
            shape = np.broadcast(wind, omega, pitch_deg).shape
            w, o, p = (
                np.ascontiguousarray(a, dtype=np.float64).ravel()
                for a in np.broadcast_arrays(wind, omega, pitch_deg)
            )
            return source.evaluate_many(w, o, p)["aero_power_w"].reshape(shape)

    else:
        radius = radius_m if radius_m is not None else Rotor.nrel5mw().radius
        tsr_axis, pitch_axis = source.tsr, source.pitch_deg
        tsr_lo, tsr_hi = float(tsr_axis.min()), float(tsr_axis.max())
        pitch_lo = max(pitch_lo, float(pitch_axis.min()))
        pitch_hi = min(pitch_hi, float(pitch_axis.max()))
        rho = consts["air_density_kg_m3"]

        def aero(wind: _F64, omega: _F64, pitch_deg: _F64) -> _F64:
            w, o, p = np.broadcast_arrays(wind, omega, pitch_deg)
            lam = o * radius / w
            inside = (lam >= tsr_lo) & (lam <= tsr_hi) & (p >= pitch_lo) & (p <= pitch_hi)
            flat_lam, flat_p = np.ascontiguousarray(lam.ravel()), np.ascontiguousarray(p.ravel())
            cp = source.cp_at(flat_lam, flat_p).reshape(lam.shape)
            power: _F64 = np.where(inside, 0.5 * rho * np.pi * radius**2 * cp * w**3, np.nan)
            return power

    if pitch_hi < pitch_lo:
        raise InputError(
            f"the source's pitch range does not meet the actuator's ({pitch_lo}..{pitch_hi} deg)"
        )

    # Region 2 / 2.5: best rotor speed at minimum pitch, capped.
    lam_grid = np.arange(tsr_lo, tsr_hi + 1e-9, 0.05)
    omega_c = np.minimum(lam_grid[None, :] * u[:, None] / radius, omega_max)
    p_c = aero(u[:, None], omega_c, np.full_like(omega_c, pitch_lo))
    p_c = np.where(np.isfinite(p_c), p_c, -np.inf)
    best = np.argmax(p_c, axis=1)
    rows = np.arange(u.size)
    omega = omega_c[rows, best]
    p_aero = p_c[rows, best]
    pitch = np.full(u.size, pitch_lo)
    region = np.where(omega >= omega_max * (1.0 - 1e-9), "2.5", "2").astype(object)
    region[~np.isfinite(p_aero)] = "unresolved"
    p_aero[~np.isfinite(p_aero)] = np.nan

    # Region 3: pitch to feather until eta * P_aero = rated.
    over = np.isfinite(p_aero) & (eta * p_aero > rated)
    if np.any(over):
        uo, oo = u[over], omega[over]
        target = rated / eta
        grid = np.linspace(pitch_lo, pitch_hi, max(2, int(np.ceil(pitch_hi - pitch_lo)) + 1))
        pg = aero(uo[:, None], oo[:, None], grid[None, :])
        below = np.isfinite(pg) & (pg <= target)
        found = below.any(axis=1)
        k = np.argmax(below, axis=1)
        lo = grid[np.maximum(k - 1, 0)]
        hi = grid[k]
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            pm = aero(uo, oo, mid)
            go_up = np.isfinite(pm) & (pm > target)
            lo = np.where(go_up, mid, lo)
            hi = np.where(go_up, hi, mid)
        p3 = aero(uo, oo, hi)
        ok = found & np.isfinite(p3)
        pitch_o = np.where(ok, hi, np.nan)
        p3 = np.where(ok, p3, np.nan)
        pitch[over] = pitch_o
        p_aero[over] = p3
        region[np.flatnonzero(over)] = np.where(ok, "3", "unresolved")

    cp = p_aero / (0.5 * rho * np.pi * radius**2 * u**3)
    return pl.DataFrame(
        {
            "wind_speed_m_s": u,
            "rotor_speed_rad_s": omega,
            "tsr": omega * radius / u,
            "pitch_deg": pitch,
            "cp": cp,
            "aero_power_w": p_aero,
            "power_w": eta * p_aero,
            "region": region.astype(str),
        }
    )
