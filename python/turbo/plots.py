"""Figures: power curve, Cp contour, time series, state-plane trajectories, loads per node,
learning curves, Pareto front.

Every function takes data (polars DataFrames, numpy arrays, turbo objects), draws on its own
``matplotlib.figure.Figure`` (the object API: no pyplot, no global state, so it is safe headless
and in threads) and returns it; given a ``path`` it also writes a PNG there (parent folders are
created; `save` does the same for a figure in hand). Data stay in SI units and radians; degrees,
MW and kN appear only in the axis labels. Non-finite samples (a quantity the aerodynamics mode
does not compute) are left out of the plotted data, never drawn as 0.

The figures of Schena et al. (ECCOMAS 2022) map as follows: Fig. 1 :func:`power_curve`,
Fig. 2b :func:`cp_contour`, Fig. 3a-d :func:`state_plane`, Fig. 4 :func:`loads_per_node`;
:func:`time_series`, :func:`learning_curves` and :func:`pareto_front` go past the paper (its
Sec. 5.2 suggests the Pareto sweep).

>>> import numpy as np
>>> from turbo.bem import Rotor
>>> from turbo.plots import nondominated
>>> nondominated([1.0, 2.0, 1.5], [1.0, 2.0, 2.5]).tolist()
[True, True, False]
"""

from __future__ import annotations

import math
import os
import pathlib
from collections.abc import Mapping, Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt
import polars as pl
from matplotlib.axes import Axes
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from turbo._core import CpSurface, Rotor, TurbineParams
from turbo.analysis.steady_state import steady_state, turbine_constants
from turbo.atomic_io import write_atomic
from turbo.errors import InputError, ShapeError

__all__ = [
    "campaign",
    "case_c",
    "FORMATS",
    "LOAD_PANELS",
    "cp_contour",
    "cp_ct_contours",
    "episode",
    "learning_curves",
    "loads_per_node",
    "nondominated",
    "operating_curve",
    "pareto_front",
    "power_curve",
    "save",
    "state_plane",
    "time_series",
    "wind_psd",
    "wind_record",
]

_F64 = npt.NDArray[np.float64]
_Path = str | os.PathLike[str]
_DPI = 120
#: The formats `save` writes.
FORMATS = ("png", "svg", "pdf")
Format = Literal["png", "svg", "pdf"]


# ----------------------------------------------------------------------------------------------
# helpers


def save(fig: Figure, path: _Path, *, format: Format | None = None) -> pathlib.Path:
    """Writes ``fig`` to ``path`` atomically (parent folders created); returns the path.

    The format is ``format`` if given, else the suffix of ``path`` when it is one of `FORMATS`,
    else PNG.
    """
    out = pathlib.Path(path)
    suffix = out.suffix.lower().lstrip(".")
    fmt = format or (suffix if suffix in FORMATS else "png")
    if fmt not in FORMATS:
        raise InputError(f"figure format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    write_atomic(out, lambda f: fig.savefig(f, dpi=_DPI, format=fmt))
    return out


def _done(fig: Figure, path: _Path | None) -> Figure:
    if path is not None:
        save(fig, path)
    return fig


def _finite_xy(x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[_F64, _F64]:
    """``x`` and ``y`` where both are finite."""
    xa = np.asarray(x, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    keep = np.isfinite(xa) & np.isfinite(ya)
    return xa[keep], ya[keep]


def _require(frame: pl.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise InputError(f"{what} lacks columns {missing} (has {frame.columns})")


def _nonempty(mapping: Mapping[str, pl.DataFrame], what: str) -> None:
    if not mapping:
        raise InputError(f"{what}: need at least one entry")


def power_curve(
    rotor_or_surface: Rotor | CpSurface,
    path: _Path | None = None,
    *,
    wind_speeds: npt.ArrayLike | None = None,
    params: TurbineParams | None = None,
    radius_m: float | None = None,
    limit_rotor_speed: bool = True,
    mark_wind_m_s: float | Sequence[float] | None = 10.5,
) -> Figure:
    """Steady electrical power (and the pitch that holds it) vs wind speed; the seed's Fig. 1.

    Computed by `turbo.analysis.steady_state.steady_state` (see there for the regions and what
    is assumed); the
    investigated wind speeds are marked with round markers. Wind speeds the source cannot
    resolve (pitch or tsr outside a surface's axes) are left as gaps and named in the title.

    Args:
        rotor_or_surface: a ``Rotor`` (BEM solves) or a ``CpSurface`` (table lookups).
        path: the PNG to write, or None.
        wind_speeds: ``(n,)`` m/s; default 3 to 25 m/s every 0.25 m/s.
        params, radius_m, limit_rotor_speed: passed to `steady_state`.
        mark_wind_m_s: wind speed(s) to mark, m/s, or None.
    """
    if wind_speeds is None:
        u = np.arange(3.0, 25.0 + 1e-9, 0.25)
    else:
        u = np.asarray(wind_speeds, dtype=np.float64)
    marks = [] if mark_wind_m_s is None else list(np.atleast_1d(np.asarray(mark_wind_m_s, dtype=np.float64)))

    def solve(winds: _F64) -> pl.DataFrame:
        return steady_state(
            rotor_or_surface, winds, params=params, radius_m=radius_m, limit_rotor_speed=limit_rotor_speed
        )

    curve = solve(u)
    rated_w = turbine_constants(params if params is not None else TurbineParams.nrel5mw())["rated_power_w"]

    fig = Figure(figsize=(7.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(curve["wind_speed_m_s"], curve["power_w"] / 1e6, color="C0", label="electrical power")
    ax.axhline(rated_w / 1e6, color="0.6", lw=0.8, ls=":", label="rated power")
    ax.set_xlabel("wind speed $u_\\infty$ [m/s]")
    ax.set_ylabel("electrical power $P_g$ [MW]")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(curve["wind_speed_m_s"], curve["pitch_deg"], color="C1", ls="--", label="pitch")
    ax2.set_ylabel("pitch $\\beta$ [deg]", color="C1")
    if marks:
        mark_curve = solve(np.array(marks))
        mark_u, mark_p = mark_curve["wind_speed_m_s"], mark_curve["power_w"] / 1e6
        ax.plot(mark_u, mark_p, "o", color="C3", ms=7, zorder=5, label="investigated")
        for w, p in zip(mark_curve["wind_speed_m_s"], mark_curve["power_w"]):
            if np.isfinite(p):
                label = f"{w:g} m/s, {p / 1e6:.2f} MW"
                ax.annotate(label, (w, p / 1e6), xytext=(8, -14), textcoords="offset points", fontsize=8)
    kind = "BEM rotor" if isinstance(rotor_or_surface, Rotor) else "Cp surface"
    cap = "capped at rated" if limit_rotor_speed else "uncapped"
    title = f"Steady power curve ({kind}; rotor speed {cap})"
    bad = curve.filter(pl.col("region") == "unresolved")["wind_speed_m_s"].to_numpy()
    if bad.size:
        title += f"\nunresolved (outside the source's tsr/pitch range): {bad.min():g}-{bad.max():g} m/s"
    ax.set_title(title, fontsize=10)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="center right", fontsize=8)
    return _done(fig, path)


#: The panels of `operating_curve`: (column, scale, axis label).
OPERATING_PANELS = (
    ("power_w", 1e-6, "electrical power [MW]"),
    ("rotor_speed_rad_s", 30.0 / math.pi, "rotor speed [rpm]"),
    ("pitch_deg", 1.0, "pitch [deg]"),
    ("torque_nm", 1e-3, "generator torque [kN m]"),
    ("thrust_n", 1e-3, "rotor thrust [kN]"),
    ("cp", 1.0, "power coefficient $C_p$"),
    ("ct", 1.0, "thrust coefficient $C_t$"),
    ("region1_fraction", 100.0, "time in region 1 [%]"),
)


def operating_curve(
    curve: pl.DataFrame,
    path: _Path | None = None,
    *,
    title: str | None = None,
    ideal: pl.DataFrame | None = None,
) -> Figure:
    """The baseline's operating curve against wind speed: power, rotor speed, pitch, generator
    torque, thrust, Cp, Ct and the time in region 1, one panel each.

    Args:
        curve: `turbo.experiments.power_curve.power_curve`'s table; the steady rows are drawn as
            lines, each turbulence class as the mean over its seeds with markers.
        path: the figure to write, or None.
        title: the figure's title.
        ideal: `turbo.analysis.steady_state.steady_state`'s ideal curve, drawn dashed on the
            power panel, or None.
    """
    _require(curve, ["turbulence", "wind_m_s", *(c for c, _, _ in OPERATING_PANELS)], "curve")
    if curve.height == 0:
        raise InputError("curve has no rows")
    fig = Figure(figsize=(10.0, 9.0), layout="constrained")
    axes = fig.subplots(4, 2, sharex=True).ravel()
    groups = curve.group_by(["turbulence", "wind_m_s"], maintain_order=True).agg(
        [pl.col(c).mean() for c, _, _ in OPERATING_PANELS]
    )
    labels = list(dict.fromkeys(groups["turbulence"].to_list()))
    for ax, (column, scale, label) in zip(axes, OPERATING_PANELS):
        for i, kind in enumerate(labels):
            part = groups.filter(pl.col("turbulence") == kind).sort("wind_m_s")
            x, y = _finite_xy(part["wind_m_s"], part[column].to_numpy() * scale)
            if kind == "steady":
                ax.plot(x, y, color="C0", label="steady wind")
            else:
                ax.plot(x, y, "o-", ms=3, lw=0.8, color=f"C{i + 1}", label=f"IEC class {kind}")
        if column == "power_w" and ideal is not None:
            x, y = _finite_xy(ideal["wind_speed_m_s"], ideal["power_w"].to_numpy() * scale)
            ax.plot(x, y, color="0.4", ls="--", lw=0.9, label="ideal (steady_state)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    for ax in axes[-2:]:
        ax.set_xlabel("wind speed [m/s]")
    fig.suptitle(title or "Power curve under the NREL baseline", fontsize=11)
    return _done(fig, path)


# ----------------------------------------------------------------------------------------------
# Cp contour


def cp_contour(surface: CpSurface, path: _Path | None = None, *, levels: int = 12) -> Figure:
    """Filled contour of ``Cp(lambda, beta)`` with beta in degrees and the grid optimum marked.

    Negative Cp (the windmill brakes) shares the lowest colour (``extend="min"``).

    Args:
        surface: a Cp surface; ``cp`` is ``(n_tsr, n_pitch)``.
        path: the PNG to write.
        levels: about how many filled levels (rounded values) between 0 and Cp_max.
    """
    _check_surface(surface)
    fig = Figure(figsize=(6.4, 4.6), layout="constrained")
    ax = fig.add_subplot()
    _draw_cp(fig, ax, surface, levels)
    ax.set_title(f"$C_p(\\lambda, \\beta)$ at {surface.wind_speed_m_s:g} m/s", fontsize=10)
    return _done(fig, path)


def cp_ct_contours(surface: CpSurface, path: _Path | None = None, *, levels: int = 12) -> Figure:
    """The power and thrust coefficients side by side: filled contours of ``Cp(lambda, beta)``
    (as `cp_contour`) and ``Ct(lambda, beta)``, beta in degrees, the Cp optimum marked on both.

    Args:
        surface: a Cp surface; ``cp`` and ``ct`` are ``(n_tsr, n_pitch)``.
        path: the figure to write (its suffix picks the format, see `save`), or None.
        levels: about how many filled levels (rounded values) per panel.
    """
    _check_surface(surface)
    fig = Figure(figsize=(11.0, 4.6), layout="constrained")
    ax_cp, ax_ct = fig.subplots(1, 2, sharey=True)
    cp_max, tsr_opt, pitch_opt = _draw_cp(fig, ax_cp, surface, levels)
    ct = np.asarray(surface.ct, dtype=np.float64)
    finite = ct[np.isfinite(ct)]
    if finite.size == 0:
        raise InputError("the surface's Ct table has no finite value")
    lo, hi = min(0.0, float(finite.min())), float(finite.max())
    bounds = np.asarray(MaxNLocator(max(levels, 2)).tick_values(lo, hi), dtype=np.float64)
    _contour(
        fig, ax_ct, surface, ct, bounds, cmap="magma", extend="both", label="thrust coefficient $C_t$ [-]"
    )
    ct_opt = float(surface.ct_at(tsr_opt, pitch_opt))
    _mark(ax_ct, tsr_opt, pitch_opt, f"$C_t$ = {ct_opt:.3f} at $C_{{p,max}}$", color="C0", offset=(12, 24))
    ax_ct.set_xlabel("tip-speed ratio $\\lambda$ [-]")
    ax_cp.set_title("power coefficient $C_p$", fontsize=10)
    ax_ct.set_title("thrust coefficient $C_t$", fontsize=10)
    fig.suptitle(f"Rotor coefficients at {surface.wind_speed_m_s:g} m/s", fontsize=11)
    return _done(fig, path)


def _check_surface(surface: CpSurface) -> None:
    tsr, pitch, cp = surface.tsr, surface.pitch_deg, surface.cp
    if cp.shape != (tsr.size, pitch.size) or tsr.size < 2 or pitch.size < 2:
        raise ShapeError(f"cp is {cp.shape}, axes are ({tsr.size}, {pitch.size}); need at least 2 x 2")


def _contour(
    fig: Figure,
    ax: Axes,
    surface: CpSurface,
    values: _F64,
    bounds: _F64,
    *,
    cmap: str,
    extend: str,
    label: str,
) -> None:
    """Filled contours of ``values`` (``(n_tsr, n_pitch)``) over the surface's axes, with every
    other level drawn as a labelled line, and a colour bar."""
    filled = ax.contourf(surface.tsr, surface.pitch_deg, values.T, levels=bounds, cmap=cmap, extend=extend)
    lines = ax.contour(
        surface.tsr, surface.pitch_deg, values.T, levels=bounds[1::2], colors="k", linewidths=0.4
    )
    ax.clabel(lines, fmt="%.2f", fontsize=7)
    fig.colorbar(filled, ax=ax, label=label)


def _mark(ax: Axes, tsr: float, pitch: float, text: str, *, color: str, offset: tuple[int, int]) -> None:
    """A star at ``(tsr, pitch)`` with a boxed note."""
    ax.plot([tsr], [pitch], marker="*", color=color, ms=14, mec="w", ls="none")
    ax.annotate(
        text,
        (tsr, pitch),
        xytext=offset,
        textcoords="offset points",
        fontsize=8,
        bbox={"boxstyle": "round", "fc": "w", "alpha": 0.8, "lw": 0},
    )


def _draw_cp(fig: Figure, ax: Axes, surface: CpSurface, levels: int) -> tuple[float, float, float]:
    """Draws the Cp contour and its optimum on ``ax``; returns ``surface.cp_max``."""
    cp = np.asarray(surface.cp, dtype=np.float64)
    cp_max, tsr_opt, pitch_opt = surface.cp_max
    ticks = np.asarray(MaxNLocator(max(levels, 2)).tick_values(0.0, cp_max), dtype=np.float64)
    bounds = ticks[ticks >= 0.0]
    _contour(fig, ax, surface, cp, bounds, cmap="viridis", extend="min", label="power coefficient $C_p$ [-]")
    note = f"$C_{{p,max}}$ = {cp_max:.3f}\n$\\lambda$ = {tsr_opt:g}, $\\beta$ = {pitch_opt:g} deg"
    _mark(ax, tsr_opt, pitch_opt, note, color="C3", offset=(10, 10))
    ax.set_xlabel("tip-speed ratio $\\lambda$ [-]")
    ax.set_ylabel("pitch $\\beta$ [deg]")
    return cp_max, tsr_opt, pitch_opt


# ----------------------------------------------------------------------------------------------
# time series on one wind

#: Load channels of a step log that `time_series` can draw: column -> (scale, axis label).
LOAD_PANELS: dict[str, tuple[float, str]] = {
    "thrust": (1e-3, "rotor thrust $F_x$ [kN]"),
    "flap_moment": (1e-3, "blade-root flap moment [kN m]"),
    "edge_moment": (1e-3, "blade-root edge moment [kN m]"),
    "blade_fx": (1e-3, "blade $F_x$ [kN]"),
    "blade_fy": (1e-3, "blade $F_y$ [kN]"),
    "blade_fz": (1e-3, "blade $F_z$ [kN]"),
}


def time_series(
    logs: Mapping[str, pl.DataFrame],
    path: _Path | None = None,
    *,
    rated_rotor_speed_rad_s: float,
    trip_rotor_speed_rad_s: float,
    title: str | None = None,
    loads: Sequence[str] = ("thrust",),
) -> Figure:
    """Every controller on one wind against time: wind, rotor speed, pitch, torque, power, loads.

    Panels sharing the time axis: the true and the filtered (observed) wind of the first
    log (the wind is the controllers' common input); the rotor speed with the rated and the
    trip speed as horizontal lines; pitch (deg); generator torque (kN m); electrical power (MW);
    then one panel per entry of ``loads`` (`LOAD_PANELS`: rotor thrust in kN by default). A controller whose episode tripped has a shorter line. Non-finite samples
    are left out; a panel with no finite sample says so.

    Args:
        logs: controller name -> one episode's step log, with ``time`` (s), ``wind``,
            ``wind_filtered`` (m/s), ``rotor_speed`` (rad/s), ``pitch`` (rad), ``torque``
            (N m), ``power`` (W) and the ``loads`` columns (N or N m).
        path: the PNG to write, or None.
        rated_rotor_speed_rad_s: drawn as a dotted line, rad/s.
        trip_rotor_speed_rad_s: the over-speed trip, drawn as a dashed line, rad/s.
        title: the figure's title.
        loads: the load channels to draw, keys of `LOAD_PANELS` (the step log's info channels).
    """
    _nonempty(logs, "time_series")
    unknown = [c for c in loads if c not in LOAD_PANELS]
    if unknown:
        raise InputError(f"unknown load channels {unknown} (known: {sorted(LOAD_PANELS)})")
    cols = ["time", "wind", "wind_filtered", "rotor_speed", "pitch", "torque", "power", *loads]
    for name, frame in logs.items():
        _require(frame, cols, f"log {name!r}")
    n = 5 + len(loads)
    fig = Figure(figsize=(8.0, 1.85 * n), layout="constrained")
    axes = fig.subplots(n, 1, sharex=True)
    first = next(iter(logs.values()))
    for col, label, style in (
        ("wind", "true wind $u_\\infty$", "-"),
        ("wind_filtered", "filtered $u_f$", "--"),
    ):
        x, y = _finite_xy(first["time"], first[col])
        axes[0].plot(x, y, style, lw=1.0, label=label)
    axes[0].set_ylabel("wind [m/s]")
    panels = (
        (axes[1], "rotor_speed", 1.0, "rotor speed $\\omega$ [rad/s]"),
        (axes[2], "pitch", np.degrees(1.0), "pitch $\\beta$ [deg]"),
        (axes[3], "torque", 1e-3, "torque $\\tau_g$ [kN m]"),
        (axes[4], "power", 1e-6, "el. power $P_g$ [MW]"),
        *((ax, c, *LOAD_PANELS[c]) for ax, c in zip(axes[5:], loads)),
    )
    for ax, col, scale, label in panels:
        drawn = 0
        for i, (name, frame) in enumerate(logs.items()):
            x, y = _finite_xy(frame["time"], frame[col])
            if x.size:
                ax.plot(x, y * scale, color=f"C{i}", lw=0.9, label=name)
                drawn += 1
        if not drawn:
            ax.text(0.5, 0.5, "not computed", transform=ax.transAxes, ha="center", va="center", color="0.4")
        ax.set_ylabel(label)
    axes[1].axhline(rated_rotor_speed_rad_s, color="k", ls=":", lw=0.9, label="rated")
    axes[1].axhline(trip_rotor_speed_rad_s, color="C3", ls="--", lw=0.9, label="trip (over-speed)")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    axes[-1].set_xlabel("time $t$ [s]")
    if title:
        fig.suptitle(title, fontsize=10)
    return _done(fig, path)


def episode(
    log: pl.DataFrame,
    path: _Path | None = None,
    *,
    rated_rotor_speed_rad_s: float,
    trip_rotor_speed_rad_s: float,
    controllers: Sequence[str] = (),
    eval_seed: int | None = None,
    title: str | None = None,
) -> Figure:
    """The controls figure of one episode of a step log (`time_series` of each controller on one
    wind), with the load panels the log computes: rotor thrust, and the blade-root flap moment
    where it is finite (BEM aerodynamics).

    Args:
        log: a step log of `turbo.envs.evaluation.play` (``turbo evaluate --log``): columns
            ``controller``, ``eval_seed`` and those `time_series` draws; any number of
            controllers and winds.
        path: the figure to write (its suffix picks the format, see `save`), or None.
        rated_rotor_speed_rad_s, trip_rotor_speed_rad_s: as in `time_series`, rad/s.
        controllers: the controllers to draw; every one in the log by default.
        eval_seed: the wind to draw; the log's first by default.
        title: the figure's title; by default it names the wind.

    Raises:
        InputError: a controller or wind not in the log, or missing columns.
    """
    _require(log, ["controller", "eval_seed", "time"], "step log")
    present = log["controller"].unique(maintain_order=True).to_list()
    unknown = [c for c in controllers if c not in present]
    if unknown:
        raise InputError(f"controllers {unknown} are not in the log (it has {present})")
    seeds = log["eval_seed"].unique(maintain_order=True).to_list()
    if not seeds:
        raise InputError("the step log is empty")
    if eval_seed is not None and eval_seed not in seeds:
        raise InputError(f"wind {eval_seed} is not in the log (it has {seeds})")
    seed = seeds[0] if eval_seed is None else eval_seed
    one = log.filter(pl.col("eval_seed") == seed)
    logs = {c: one.filter(pl.col("controller") == c) for c in (controllers or present)}
    logs = {c: frame for c, frame in logs.items() if frame.height}
    if not logs:
        raise InputError(f"no episode of {list(controllers)} on wind {seed}")
    loads = ["thrust"] + [
        c
        for c in ("flap_moment",)
        # Surface aerodynamics log no blade loads (zeros): a BEM log has them.
        if any(c in f.columns and bool((f[c].is_finite() & (f[c] != 0.0)).any()) for f in logs.values())
    ]
    return time_series(
        logs,
        path,
        rated_rotor_speed_rad_s=rated_rotor_speed_rad_s,
        trip_rotor_speed_rad_s=trip_rotor_speed_rad_s,
        title=title or _wind_title(one, seed),
        loads=loads,
    )


# ----------------------------------------------------------------------------------------------
# state-plane trajectories (seed Fig. 3)


def state_plane(
    logs: Mapping[str, pl.DataFrame],
    path: _Path | None = None,
    *,
    every: int = 50,
    colour_by: Literal["actions", "positions"] = "actions",
    wind: Literal["wind_filtered", "wind"] = "wind_filtered",
) -> Figure:
    """Trajectories in the state plane ``(u, omega)``: a line in time order, with markers
    coloured by the controller's actions.

    One column per controller (pass the baseline too). The trajectory is drawn as a thin line
    through every step in time order, its start marked; on it one marker every ``every`` steps
    (the seed plots one in fifty) is coloured: top row by pitch, bottom row by generator torque.
    With ``colour_by="actions"`` (the seed's choice) the colours are the rates actually applied,
    ``pitch_rate`` (deg/s) and ``torque_rate`` (kN m/s), on a symmetric diverging scale; with
    ``"positions"`` they are the actuator positions ``pitch`` (deg) and ``torque`` (kN m). Each
    row shares one colour scale and one colour bar, so the controllers compare directly.

    Args:
        logs: controller name -> one episode's step log, in time order, with columns
            ``rotor_speed``, ``wind`` or ``wind_filtered``, and the colour columns.
        path: the PNG to write, or None.
        every: colour one step in ``every``.
        colour_by: ``"actions"`` (rates) or ``"positions"``.
        wind: the wind on the x axis: the observed, filtered one (the agent's state) or the true one.
    """
    _nonempty(logs, "state_plane")
    if every < 1:
        raise InputError(f"every must be >= 1, got {every}")
    if colour_by == "actions":
        chans = [
            ("pitch_rate", np.degrees(1.0), "pitch rate $d\\beta/dt$ [deg/s]"),
            ("torque_rate", 1e-3, "torque rate $d\\tau_g/dt$ [kN m/s]"),
        ]
    elif colour_by == "positions":
        chans = [
            ("pitch", np.degrees(1.0), "pitch $\\beta$ [deg]"),
            ("torque", 1e-3, "generator torque $\\tau_g$ [kN m]"),
        ]
    else:
        raise InputError(f"colour_by must be 'actions' or 'positions', got {colour_by!r}")
    for name, frame in logs.items():
        _require(frame, [wind, "rotor_speed", chans[0][0], chans[1][0]], f"log {name!r}")
    n = len(logs)
    fig = Figure(figsize=(3.6 * n + 1.2, 6.4), layout="constrained")
    axes = fig.subplots(2, n, squeeze=False, sharex=True, sharey=True)
    for row, (col, scale, label) in enumerate(chans):
        thinned = {k: f.gather_every(every) for k, f in logs.items()}
        values = [f[col].to_numpy().astype(np.float64) * scale for f in thinned.values()]
        finite = np.concatenate([v[np.isfinite(v)] for v in values])
        if colour_by == "actions":
            vmax = float(np.max(np.abs(finite))) if finite.size else 1.0
            vmax = vmax if vmax > 0.0 else 1.0
            norm, cmap = Normalize(-vmax, vmax), "coolwarm"
        else:
            lo = float(finite.min()) if finite.size else 0.0
            hi = float(finite.max()) if finite.size else 1.0
            norm, cmap = Normalize(lo, hi if hi > lo else lo + 1.0), "viridis"
        mappable = None
        for j, ((name, frame), c) in enumerate(zip(logs.items(), values)):
            ax: Axes = axes[row, j]
            x, y = _finite_xy(frame[wind], frame["rotor_speed"])
            ax.plot(x, y, color="0.35", lw=0.6, zorder=1, label="trajectory (time order)")
            if x.size:
                ax.plot(x[:1], y[:1], marker="s", color="k", ms=5, ls="none", zorder=3, label="start")
            tx, ty = thinned[name][wind].to_numpy(), thinned[name]["rotor_speed"].to_numpy()
            keep = np.isfinite(tx) & np.isfinite(ty) & np.isfinite(c)
            mappable = ax.scatter(
                tx[keep],
                ty[keep],
                c=c[keep],
                cmap=cmap,
                norm=norm,
                s=22,
                edgecolors="k",
                linewidths=0.3,
                zorder=2,
            )
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(name, fontsize=10)
            if row == 1:
                xlabel = "filtered wind $u_f$" if wind == "wind_filtered" else "wind $u_\\infty$"
                ax.set_xlabel(xlabel + " [m/s]")
            if j == 0:
                ax.set_ylabel("rotor speed $\\omega$ [rad/s]")
        assert mappable is not None
        fig.colorbar(mappable, ax=list(axes[row, :]), label=label)
    if colour_by == "actions":
        what = "actions (pitch rate, torque rate)"
    else:
        what = "actuator positions (pitch, torque)"
    title = f"State-plane trajectories (lines in time order, start ■), every {every}th step coloured by the {what}"
    fig.suptitle(title, fontsize=10)
    return _done(fig, path)


# ----------------------------------------------------------------------------------------------
# loads per blade node (seed Fig. 4)


def loads_per_node(
    nodes: Mapping[str, pl.DataFrame],
    path: _Path | None = None,
    *,
    style: Literal["line", "bar"] = "line",
    radius: str = "r_m",
    normal: str = "np_n_m",
    tangential: str = "tp_n_m",
    title: str = "Loads per unit length at each blade node",
) -> Figure:
    """Normal and tangential load per unit length along the blade, one series per controller.

    The seed's Fig. 4 ("no control", "PI", "BO", "DDPG"; whatever keys are given, in their order).
    The frames are per-node tables such as ``OperatingPoint.nodes`` / ``BladeLoads.nodes``, or
    their episode means: radius (m) and the loads normal to and tangential to the rotor plane
    (N/m, shown in kN/m).

    Args:
        nodes: controller name -> per-node frame.
        path: the PNG to write, or None.
        style: ``"line"`` (markers joined along r) or ``"bar"`` (grouped bars at each node, as the seed).
        radius, normal, tangential: column names.
        title: the axes' title.
    """
    _nonempty(nodes, "loads_per_node")
    if style not in ("line", "bar"):
        raise InputError(f"style must be 'line' or 'bar', got {style!r}")
    for name, frame in nodes.items():
        _require(frame, [radius, normal, tangential], f"nodes {name!r}")
    fig = Figure(figsize=(7.5, 6.0), layout="constrained")
    axes = fig.subplots(2, 1, sharex=True)
    n = len(nodes)
    gaps = [float(np.min(np.diff(np.sort(f[radius].to_numpy())))) for f in nodes.values() if f.height > 1]
    spacing = min(gaps, default=1.0)
    width = 0.8 * spacing / n
    panels = (
        (axes[0], normal, "normal load $F_N$ [kN/m]"),
        (axes[1], tangential, "tangential load $F_T$ [kN/m]"),
    )
    for ax, col, label in panels:
        for i, (name, frame) in enumerate(nodes.items()):
            r, f = _finite_xy(frame[radius], frame[col])
            f = f / 1e3
            if style == "line":
                ax.plot(r, f, marker="o", ms=4, color=f"C{i}", label=name)
            else:
                ax.bar(r + (i - (n - 1) / 2) * width, f, width=width, color=f"C{i}", label=name)
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel("blade radius $r$ [m] (hub to tip)")
    axes[0].set_title(title, fontsize=10)
    return _done(fig, path)


# ----------------------------------------------------------------------------------------------
# learning curves


def learning_curves(
    history: pl.DataFrame,
    path: _Path | None = None,
    *,
    references: Mapping[str, float] | None = None,
    best_so_far: Sequence[str] = ("bo",),
    labels: Mapping[str, str] | None = None,
) -> Figure:
    """Training returns per episode, with reference returns as horizontal lines.

    For an optimiser (the agents in ``best_so_far``, BO by default) each raw evaluation is a
    faint marker and the best return so far is a line (the mean over training seeds, with its
    min-max band): what the optimiser would deploy. For the other agents (DDPG) the line is the
    mean return over training seeds with its min-max band.

    Args:
        history: columns ``agent``, ``train_seed``, ``episode``, ``return``; one row per
            (agent, seed, episode).
        path: the PNG to write, or None.
        references: label -> return, drawn as horizontal lines (e.g. the PI's and the
            baseline's held-out mean returns).
        best_so_far: agents drawn as best-so-far beside their raw evaluations.
        labels: agent -> display name.
    """
    _require(history, ["agent", "train_seed", "episode", "return"], "history")
    if history.height == 0:
        raise InputError("history is empty")
    names = labels or {}
    fig = Figure(figsize=(7.6, 4.4), layout="constrained")
    ax = fig.add_subplot()
    hist = history.filter(pl.col("return").is_not_null() & pl.col("return").is_not_nan())
    for i, agent in enumerate(history["agent"].unique(maintain_order=True).to_list()):
        mine = hist.filter(pl.col("agent") == agent).sort("train_seed", "episode")
        if mine.height == 0:
            continue
        shown = names.get(agent, agent)
        seeds = mine["train_seed"].n_unique()
        colour = f"C{i}"
        y = pl.col("return")
        if agent in best_so_far:
            x, r = _finite_xy(mine["episode"], mine["return"])
            ax.plot(x, r, ls="none", marker=".", ms=4, alpha=0.35, color=colour, label=f"{shown} evaluations")
            mine = mine.with_columns(y.cum_max().over("train_seed").alias("return"))
            what = "best so far"
        else:
            what = "return"
        stats = (
            mine.group_by("episode")
            .agg(y.mean().alias("mean"), y.min().alias("min"), y.max().alias("max"))
            .sort("episode")
        )
        x = stats["episode"].to_numpy().astype(np.float64)
        ax.plot(
            x,
            stats["mean"].to_numpy(),
            color=colour,
            lw=1.6,
            label=f"{shown} {what} ({seeds} seed{'s' if seeds != 1 else ''})",
        )
        if seeds > 1:
            ax.fill_between(
                x, stats["min"].to_numpy(), stats["max"].to_numpy(), color=colour, alpha=0.15, lw=0
            )
    for j, (label, value) in enumerate((references or {}).items()):
        if math.isfinite(value):
            ax.axhline(value, color=f"C{j + 5}", ls="--", lw=1.0, label=label)
    ax.set_xlabel("training episode [-]")
    ax.set_ylabel("episode return [-]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title("Learning curves: mean over training seeds, band min-max", fontsize=10)
    return _done(fig, path)


# ----------------------------------------------------------------------------------------------
# Pareto front


def nondominated(power: npt.ArrayLike, load: npt.ArrayLike) -> npt.NDArray[np.bool_]:
    """Mask of the points no other point dominates (maximise power, minimise load).

    Point ``j`` dominates ``i`` when ``power[j] >= power[i]`` and ``load[j] <= load[i]`` with at
    least one strict. Duplicates do not dominate each other (both are kept). Points with a
    non-finite coordinate are never on the front and dominate nothing.

    Args:
        power: ``(n,)`` values to maximise.
        load: ``(n,)`` values to minimise.

    Returns:
        ``(n,)`` bool.
    """
    p = np.asarray(power, dtype=np.float64)
    q = np.asarray(load, dtype=np.float64)
    if p.ndim != 1 or p.shape != q.shape:
        raise ShapeError(f"power and load must be 1-D of one length, got {p.shape} and {q.shape}")
    finite = np.isfinite(p) & np.isfinite(q)
    # [i, j]: j compared to i
    ge = p[None, :] >= p[:, None]
    le = q[None, :] <= q[:, None]
    strict = (p[None, :] > p[:, None]) | (q[None, :] < q[:, None])
    dominated = (ge & le & strict & finite[None, :]).any(axis=1)
    mask: npt.NDArray[np.bool_] = finite & ~dominated
    return mask


def pareto_front(
    points: pl.DataFrame,
    path: _Path | None = None,
    *,
    references: Sequence[tuple[str, float, float]] = (),
    load: str = "mean_abs_fx_n",
    load_label: str = "mean rotor thrust $\\langle |F_x| \\rangle$ [kN]",
    load_scale: float = 1e-3,
) -> Figure:
    """Mean power vs mean load for a sweep of the load weight, with reference controllers.

    Each training seed's point (its mean over the evaluation episodes) is a small dot; the mean
    over seeds at each weight is a large marker with std error bars on both axes (none with one
    seed), and the means are joined in weight order. Non-dominated means (:func:`nondominated`)
    are filled, dominated ones hollow. Weights and references are told apart by colour and
    marker in the legend, outside the axes, so no label covers another or a point.

    Args:
        points: one row per evaluation episode (or per seed) with ``weight_loads``,
            ``train_seed``, ``mean_power_w`` (W) and the ``load`` column.
        path: the PNG to write, or None.
        references: ``(label, load, power)`` triples in the units of ``points`` (N, W), e.g. the
            PI, the baseline and the seed's own points.
        load: the load column; ``load_scale`` converts it to the axis unit.
        load_label: x-axis label, with the unit.
    """
    _require(points, ["weight_loads", "train_seed", "mean_power_w", load], "points")
    if points.height == 0:
        raise InputError("points is empty")
    per_seed = (
        points.group_by("weight_loads", "train_seed")
        .agg(pl.col("mean_power_w").cast(pl.Float64).mean(), pl.col(load).cast(pl.Float64).mean())
        .filter(pl.col("mean_power_w").is_finite() & pl.col(load).is_finite())
        .sort("weight_loads", "train_seed")
    )
    means = (
        per_seed.group_by("weight_loads")
        .agg(
            pl.col("mean_power_w").mean().alias("p"),
            pl.col("mean_power_w").std(ddof=1).fill_null(0.0).alias("p_std"),
            pl.col(load).mean().alias("f"),
            pl.col(load).std(ddof=1).fill_null(0.0).alias("f_std"),
            pl.len().alias("n"),
        )
        .sort("weight_loads")
    )
    fig = Figure(figsize=(8.6, 4.8), layout="constrained")
    ax = fig.add_subplot()
    f, p = means["f"].to_numpy() * load_scale, means["p"].to_numpy() / 1e6
    ax.plot(f, p, "-", color="0.5", lw=1.0, zorder=1, label="BO, joined in weight order")
    front = nondominated(p, f)
    cmap = _weight_colours(means.height)
    for k, row in enumerate(means.iter_rows(named=True)):
        colour = cmap[k]
        seeds = per_seed.filter(pl.col("weight_loads") == row["weight_loads"])
        ax.plot(
            seeds[load].to_numpy() * load_scale,
            seeds["mean_power_w"].to_numpy() / 1e6,
            ls="none",
            marker=".",
            ms=5,
            color=colour,
            alpha=0.6,
            zorder=2,
        )
        ax.errorbar(
            f[k],
            p[k],
            xerr=row["f_std"] * load_scale,
            yerr=row["p_std"] / 1e6,
            fmt="o",
            ms=8,
            color=colour,
            mfc=colour if front[k] else "white",
            capsize=3,
            zorder=3,
            label=f"BO, w = {row['weight_loads']:g} ({row['n']} seed{'s' if row['n'] != 1 else ''})",
        )
    for j, (label, x, y) in enumerate(references):
        if math.isfinite(x) and math.isfinite(y):
            ax.plot(
                [x * load_scale],
                [y / 1e6],
                ls="none",
                marker=_REF_MARKERS[j % len(_REF_MARKERS)],
                ms=10,
                color=f"C{j}",
                mec="k",
                zorder=4,
                label=label,
            )
    ax.margins(0.08)
    ax.set_xlabel(load_label)
    ax.set_ylabel("mean electrical power $\\langle P_g \\rangle$ [MW]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title("Power vs thrust over a sweep of the load weight w (filled: non-dominated)", fontsize=10)
    return _done(fig, path)


_REF_MARKERS = ("s", "D", "*", "P", "X", "^", "v")


def _weight_colours(n: int) -> list[tuple[float, float, float, float]]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.05, 0.9, max(n, 1))]


# ----------------------------------------------------------------------------------------------
# a wind record and its spectrum


def wind_psd(speed_m_s: npt.ArrayLike, dt_s: float, *, segment_s: float | None = None) -> tuple[_F64, _F64]:
    """One-sided power spectral density of a uniformly sampled wind record, mean removed.

    With ``segment_s`` it is Welch's estimate over Hann-windowed segments of that length (half
    overlapping), which smooths a measured record; without, the plain periodogram, which is
    exact for a record synthesised on the same frequency grid.

    Returns:
        Frequencies ``(m,)`` in Hz and the density ``(m,)`` in (m/s)^2/Hz, without the zero and
        the Nyquist frequency.
    """
    from scipy import signal

    u = np.asarray(speed_m_s, dtype=np.float64)
    if u.ndim != 1 or u.size < 4 or not np.all(np.isfinite(u)):
        raise InputError(f"wind record needs at least 4 finite samples, got shape {u.shape}")
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise InputError(f"dt_s must be finite and > 0, got {dt_s}")
    if segment_s is None:
        f, p = signal.periodogram(u, fs=1.0 / dt_s, detrend="constant")
    else:
        nperseg = int(min(u.size, max(8, round(segment_s / dt_s))))
        f, p = signal.welch(u, fs=1.0 / dt_s, nperseg=nperseg, detrend="constant")
    keep = (f > 0) & (f < 0.5 / dt_s)
    return np.asarray(f[keep], dtype=np.float64), np.asarray(p[keep], dtype=np.float64)


def wind_record(
    time_s: npt.ArrayLike,
    speed_m_s: npt.ArrayLike,
    path: _Path | None = None,
    *,
    reference: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
    reference_label: str = "Kaimal (IEC 61400-1)",
    segment_s: float = 60.0,
    title: str | None = None,
) -> Figure:
    """A hub-height wind record and its spectrum against a reference spectrum.

    Top: the speed against time with its mean. Bottom, log-log: the record's PSD (`wind_psd`,
    Welch over ``segment_s`` segments, the record resampled at its median step when the steps
    vary) and ``reference``, e.g. the Kaimal spectrum of the same mean, class and sampling.

    Args:
        time_s, speed_m_s: ``(n,)`` samples, s and m/s; times increasing.
        path: the figure to write (its suffix picks the format, see `save`), or None.
        reference: ``(frequency_hz, psd)`` arrays, Hz and (m/s)^2/Hz, or None.
        reference_label: the reference's legend entry.
        segment_s: Welch segment length, s (the whole record when it is shorter).
        title: the figure's title.
    """
    t = np.asarray(time_s, dtype=np.float64)
    u = np.asarray(speed_m_s, dtype=np.float64)
    if t.shape != u.shape or t.ndim != 1 or t.size < 4:
        raise ShapeError(f"time_s {t.shape} and speed_m_s {u.shape} must be equal 1-d arrays of >= 4 samples")
    steps = np.diff(t)
    if not (np.all(np.isfinite(t)) and np.all(steps > 0)):
        raise InputError("time_s must be finite and strictly increasing")
    dt = float(np.median(steps))
    uniform = t[0] + dt * np.arange(int(math.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
    fig = Figure(figsize=(8.0, 6.4), layout="constrained")
    ax_t, ax_f = fig.subplots(2, 1)
    x, y = _finite_xy(t, u)
    ax_t.plot(x, y, lw=0.8, color="C0", label="wind speed")
    mean = float(np.mean(y)) if y.size else float("nan")
    if math.isfinite(mean):
        ax_t.axhline(mean, color="k", ls=":", lw=0.9, label=f"mean {mean:.2f} m/s")
    ax_t.set_xlabel("time $t$ [s]")
    ax_t.set_ylabel("wind speed $u$ [m/s]")
    ax_t.legend(fontsize=8, loc="upper right")
    f, p = wind_psd(np.interp(uniform, t, u), dt, segment_s=segment_s)
    keep = p > 0
    ax_f.loglog(f[keep], p[keep], lw=0.9, color="C0", label="record (Welch)")
    if reference is not None:
        fr, pr = _finite_xy(*reference)
        pos = (fr > 0) & (pr > 0)
        ax_f.loglog(fr[pos], pr[pos], lw=1.4, color="C3", label=reference_label)
    ax_f.set_xlabel("frequency $f$ [Hz]")
    ax_f.set_ylabel("PSD $S_u$ [(m/s)$^2$/Hz]")
    ax_f.legend(fontsize=8, loc="lower left")
    for ax in (ax_t, ax_f):
        ax.grid(alpha=0.3, which="both")
    if title:
        fig.suptitle(title, fontsize=10)
    return _done(fig, path)


def campaign(table: pl.DataFrame, summary: Mapping[str, object], path: _Path | None = None) -> Figure:
    """A DLC 1.2 campaign (`turbo.experiments.campaign.combine`'s table and summary): mean power
    and the tower-base fore-aft and shaft DELs per wind bin for each controller, and AEP against
    lifetime tower-base fore-aft DEL."""
    _require(
        table,
        ["controller", "wind_bin_m_s", "mean_power_w", "tower_base_my_del_nm", "shaft_torque_del_nm"],
        "table",
    )
    controllers = summary.get("controllers")
    if not isinstance(controllers, Mapping) or not controllers:
        raise InputError("summary has no controllers")
    fig = Figure(figsize=(13.0, 3.6), layout="constrained")
    axes = fig.subplots(1, 4)
    panels = [
        ("mean_power_w", 1e-6, "mean power [MW]"),
        ("tower_base_my_del_nm", 1e-6, "tower-base fore-aft DEL [MN m]"),
        ("shaft_torque_del_nm", 1e-6, "shaft torque DEL [MN m]"),
    ]
    for (controller,), rows in table.sort("wind_bin_m_s").group_by(["controller"], maintain_order=True):
        for ax, (column, scale, label) in zip(axes[:3], panels, strict=True):
            ax.plot(
                rows["wind_bin_m_s"].to_numpy(),
                rows[column].to_numpy() * scale,
                marker="o",
                label=str(controller),
            )
            ax.set_xlabel("wind bin [m/s]")
            ax.set_ylabel(label)
    for name, entry in controllers.items():
        if isinstance(entry, Mapping):
            axes[3].scatter(
                [float(entry["lifetime_tower_base_my_del_nm"]) * 1e-6], [float(entry["aep_mwh"]) * 1e-3]
            )
            axes[3].annotate(
                str(name),
                (float(entry["lifetime_tower_base_my_del_nm"]) * 1e-6, float(entry["aep_mwh"]) * 1e-3),
            )
    axes[3].set_xlabel("lifetime tower-base fore-aft DEL [MN m]")
    axes[3].set_ylabel("AEP [GWh]")
    axes[0].legend(fontsize="small")
    for ax in axes:
        ax.grid(alpha=0.3)
    return _done(fig, path)


def _wind_title(log: pl.DataFrame, seed: int) -> str:
    """An episode's wind as a title: the file it came from (``wind_file``), or its seed."""
    if "wind_file" in log.columns and log["wind_file"].null_count() < log.height:
        return f"wind {log['wind_file'].drop_nulls()[0]}"
    return f"wind seed {seed}"


def case_c(points: pl.DataFrame, reference: str, path: _Path | None = None) -> Figure:
    """Case C's Pareto plot (`turbo.experiments.case_c`'s points): AEP against the lifetime
    tower-base fore-aft DEL and against the shaft DEL, one point per controller and training
    seed, each controller's mean ringed, and the non-dominated means (more AEP, less fore-aft
    DEL) joined; ``reference`` dashed."""
    _require(
        points,
        [
            "label",
            "kind",
            "weight",
            "aep_mwh",
            "lifetime_tower_base_my_del_nm",
            "lifetime_shaft_torque_del_nm",
        ],
        "points",
    )
    if points.filter(pl.col("label") == reference).height != 1:
        raise InputError(f"points hold no single row labelled {reference!r}")
    fig = Figure(figsize=(11.0, 4.2), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    panels = [
        ("lifetime_tower_base_my_del_nm", "lifetime tower-base fore-aft DEL [MN m]"),
        ("lifetime_shaft_torque_del_nm", "lifetime shaft torque DEL [MN m]"),
    ]
    means = points.group_by("kind", "weight", maintain_order=True).agg(
        pl.col("aep_mwh", "lifetime_tower_base_my_del_nm", "lifetime_shaft_torque_del_nm").mean()
    )
    ref = points.filter(pl.col("label") == reference).row(0, named=True)
    for ax, (column, label) in zip(axes, panels, strict=True):
        for i, r in enumerate(means.iter_rows(named=True)):
            name = r["kind"] if r["weight"] is None else f"{r['kind']} λ={r['weight']:g}"
            weight = pl.col("weight").is_null() if r["weight"] is None else pl.col("weight") == r["weight"]
            seeds = points.filter((pl.col("kind") == r["kind"]) & weight)
            colour = f"C{i % 10}"
            ax.scatter(
                seeds[column].to_numpy() * 1e-6,
                seeds["aep_mwh"].to_numpy() * 1e-3,
                s=12,
                color=colour,
                alpha=0.5,
            )
            ax.scatter(
                [r[column] * 1e-6],
                [r["aep_mwh"] * 1e-3],
                s=60,
                facecolors="none",
                edgecolors=colour,
                label=name,
            )
        ax.axvline(ref[column] * 1e-6, color="0.4", ls="--", lw=0.8)
        ax.axhline(ref["aep_mwh"] * 1e-3, color="0.4", ls="--", lw=0.8)
        ax.set_xlabel(label)
        ax.grid(alpha=0.3)
    front = means.filter(
        pl.Series(
            nondominated(means["aep_mwh"].to_numpy(), means["lifetime_tower_base_my_del_nm"].to_numpy())
        )
    ).sort("lifetime_tower_base_my_del_nm")
    axes[0].plot(
        front["lifetime_tower_base_my_del_nm"].to_numpy() * 1e-6,
        front["aep_mwh"].to_numpy() * 1e-3,
        color="k",
        lw=0.8,
        label="non-dominated",
    )
    axes[0].set_ylabel("AEP [GWh]")
    axes[0].legend(fontsize="small")
    return _done(fig, path)
