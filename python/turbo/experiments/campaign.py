"""An IEC 61400-1 DLC 1.2 power-production campaign: energy against lifetime fatigue.

Wind bins from cut-in to cut-out, several turbulent seeds per bin, every controller on the same
winds and the same structural plant; each bin weighted by a Weibull distribution of the mean
wind. `run_campaign` plays them (one task per controller and bin, on `turbo.experiments.sweep`'s
backends) and `combine` reduces the runs:

- each bin's probability is the difference of the Weibull CDF at its edges, with no
  renormalisation; there is no power outside cut-in to cut-out;
- ``AEP = availability * 8760 h * sum_j p_j * mean power_j`` (the mean over the bin's seeds);
- each channel's lifetime DEL is Miner-consistent,
  ``DEL_life = (availability * sum_j p_j * mean over seeds of DEL_j^m)^(1/m)``, with each run's
  DEL a 1-Hz equivalent over its counted window, so ``DEL_life`` is the 1-Hz equivalent over the
  whole life: ``N_ref = lifetime_years * 365 * 24 * 3600`` cycles (6.3e8 in 20 years).

>>> from turbo.experiments.campaign import CampaignSettings, bin_probabilities
>>> s = CampaignSettings()
>>> [float(v) for v in s.bin_centres_m_s()][:3], len(s.bin_centres_m_s())
([4.0, 6.0, 8.0], 11)
>>> round(float(bin_probabilities(s).sum()), 4)  # class I: Weibull mean 10 m/s, k = 2
0.9207
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import pathlib
import time
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import polars as pl

from turbo.analysis.rainflow import CHANNEL_WOHLER_M, channel_dels
from turbo.atomic_io import write_parquet_atomic, write_text_atomic
from turbo.errors import ConfigError, OutOfRangeError
from turbo.plant import WindSeries
from turbo.summary import CAMPAIGN_DELS

__all__ = [
    "CAMPAIGN_CONTROLLERS",
    "HOURS_PER_YEAR",
    "TURBULENCE_CATEGORIES",
    "WIND_CLASSES",
    "CampaignSettings",
    "bin_probabilities",
    "box_name",
    "combine",
    "goal_counts",
    "goal_share",
    "make_turbsim_box",
    "render",
    "run_bin",
    "bin_runs",
    "run_campaign",
    "seed_sets",
    "turbsim_input",
    "weibull_cdf",
]

#: IEC 61400-1 (ed. 3) turbulence categories: the reference intensity ``I_ref``.
TURBULENCE_CATEGORIES: dict[str, float] = {"A": 0.16, "B": 0.14, "C": 0.12}
#: IEC 61400-1 wind classes: the annual mean wind at hub height, m/s.
WIND_CLASSES: dict[str, float] = {"I": 10.0, "II": 8.5, "III": 7.5}
#: Hours in a year (IEC 61400-12-1's N_h).
HOURS_PER_YEAR = 8760.0
#: The controllers a campaign plays: `turbo.experiments.reproduce.play_controller`'s, and ROSCO
#: with its fore-aft tower damper on (`turbo.controllers_rosco.TOWER_DAMPER`).
CAMPAIGN_CONTROLLERS = ("pi", "baseline", "rosco", "rosco-damper", "bo", "tower-feedback", "ddpg", "td3")
#: What each trained controller is played with, one of each a campaign: its gains or its checkpoint.
TRAINED_WITH = {"bo": "gains", "tower-feedback": "gains", "ddpg": "checkpoint", "td3": "checkpoint"}


@functools.lru_cache(maxsize=8)
def _turbine_spec(turbine: str | None) -> Any:
    """The `EnvSpec` of a campaign's turbine, built once a process: its operating range, hub
    height and radius are read for every bin and seed, and a deck takes seconds to read."""
    from turbo.turbines import spec_with_turbine

    return spec_with_turbine(turbine=turbine)


@dataclasses.dataclass(frozen=True)
class CampaignSettings:
    """A DLC 1.2 campaign's settings (every one of them a `turbo campaign` option).

    Attributes:
        turbine: a shipped deck's name or a ``.fst`` path; None: the built-in NREL 5-MW.
        bin_width_m_s: the wind bins' width; bins are centred from cut-in plus half a width up
            to cut-out (4, 6, ..., 24 m/s for the NREL 5-MW).
        seeds_per_bin: turbulent seeds per bin.
        duration_s: each record's length.
        transient_s: the start left out of every statistic (the plant settles from its trim).
        turbulence_category: IEC ``"A"``, ``"B"`` or ``"C"`` (I_ref 0.16, 0.14, 0.12), the
            normal turbulence model's sigma1 = I_ref (0.75 V + 5.6 m/s).
        wind_class: IEC ``"I"``, ``"II"`` or ``"III"`` (annual mean 10, 8.5, 7.5 m/s).
        weibull_scale_m_s, weibull_shape: the mean wind's Weibull ``A`` and ``k``; without
            ``A``, the class's mean with ``k`` (2: Rayleigh).
        aero: ``"surface"`` (the Cp/Ct surface on the rotor-effective wind) or ``"bem"`` (every
            blade solved; on a full field, every node where it is).
        wind_dir: a folder of TurbSim full fields, ``turb_{centre:g}ms_seed{k}.bts`` for
            ``k = 1 .. seeds_per_bin``; None: turbo's own winds, its IEC full fields
            (`turbo.plant.WindSeries.iec_field`) with ``aero="bem"`` and its rotor-effective
            Kaimal records on the surface (see `wind_model`).
        first_seed: the first synthesised wind's seed (held out from training's seeds), and the
            first TurbSim box's `RandSeed1` (`turbsim_input`).
        shear_exp: the power-law shear of the TurbSim boxes (IEC's 0.2).
        lifetime_years, availability: the life the lifetime DELs are for, and the fraction of
            it in production.
        dt_s: the control step.
    """

    turbine: str | None = None
    bin_width_m_s: float = 2.0
    seeds_per_bin: int = 6
    duration_s: float = 600.0
    transient_s: float = 30.0
    turbulence_category: str = "B"
    wind_class: str = "I"
    weibull_scale_m_s: float | None = None
    weibull_shape: float = 2.0
    aero: str = "surface"
    wind_dir: str | None = None
    first_seed: int = 50_000
    shear_exp: float = 0.2
    lifetime_years: float = 20.0
    availability: float = 1.0
    dt_s: float = 0.025

    def __post_init__(self) -> None:
        def positive(name: str, value: float) -> None:
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise OutOfRangeError(f"{name} must be a positive number, got {value!r}")

        for name in ("bin_width_m_s", "duration_s", "weibull_shape", "lifetime_years", "dt_s"):
            positive(name, getattr(self, name))
        if self.weibull_scale_m_s is not None:
            positive("weibull_scale_m_s", self.weibull_scale_m_s)
        if not (isinstance(self.shear_exp, int | float) and 0.0 <= self.shear_exp <= 1.0):
            raise OutOfRangeError(f"shear_exp must be in 0..1, got {self.shear_exp!r}")
        if not (isinstance(self.seeds_per_bin, int) and 1 <= self.seeds_per_bin <= 1000):
            raise OutOfRangeError(f"seeds_per_bin must be an integer in 1..1000, got {self.seeds_per_bin!r}")
        if not 0.0 <= self.transient_s < self.duration_s:
            raise OutOfRangeError(
                f"transient_s must be in 0..duration_s ({self.duration_s:g} s), got {self.transient_s!r}"
            )
        if not 0.0 < self.availability <= 1.0:
            raise OutOfRangeError(f"availability must be in (0, 1], got {self.availability!r}")
        if self.turbulence_category not in TURBULENCE_CATEGORIES:
            raise ConfigError(
                f"turbulence_category must be one of {', '.join(TURBULENCE_CATEGORIES)}, "
                f"got {self.turbulence_category!r}"
            )
        if self.wind_class not in WIND_CLASSES:
            raise ConfigError(f"wind_class must be one of {', '.join(WIND_CLASSES)}, got {self.wind_class!r}")
        if self.aero not in ("surface", "bem"):
            raise ConfigError(f"aero must be 'surface' or 'bem', got {self.aero!r}")
        steps = self.duration_s / self.dt_s
        if abs(steps - round(steps)) > 1e-6:
            raise OutOfRangeError(
                f"duration_s ({self.duration_s:g}) must be a whole number of dt_s ({self.dt_s:g})"
            )

    @property
    def weibull_scale(self) -> float:
        """The Weibull ``A``, m/s: given, or the class's mean over ``Gamma(1 + 1/k)``."""
        if self.weibull_scale_m_s is not None:
            return self.weibull_scale_m_s
        return WIND_CLASSES[self.wind_class] / math.gamma(1.0 + 1.0 / self.weibull_shape)

    def operating_range_m_s(self) -> tuple[float, float]:
        """The turbine's cut-in and cut-out winds, m/s."""
        lo, hi = _turbine_spec(self.turbine).operating_range_m_s
        return float(lo), float(hi)

    def bin_centres_m_s(self) -> npt.NDArray[np.float64]:
        """The bins' centres, m/s: from cut-in plus half a width, a width apart, to the last whose
        upper edge is within cut-out."""
        lo, hi = self.operating_range_m_s()
        n = math.floor((hi - lo) / self.bin_width_m_s + 1e-9)
        if n < 1:
            raise OutOfRangeError(
                f"bin_width_m_s = {self.bin_width_m_s:g} is wider than the operating range {lo:g}..{hi:g} m/s"
            )
        return lo + self.bin_width_m_s * (np.arange(n) + 0.5)

    def seeds(self, bin_index: int) -> list[int]:
        """The synthesised winds' seeds of one bin: consecutive, a bin's apart."""
        return [self.first_seed + 1000 * bin_index + k for k in range(self.seeds_per_bin)]

    def wind_model(self) -> str:
        """What the winds are, and the DELs they bias: named in the report."""
        if self.wind_dir is not None:
            where = "at every blade node" if self.aero == "bem" else "reduced to the rotor-effective wind"
            return f"TurbSim full fields, {where}"
        if self.aero == "bem":
            return "turbo's IEC full fields (Kaimal u, v, w; IEC coherence on u), at every blade node"
        return (
            "turbo's rotor-effective Kaimal records (one wind for the whole rotor: no shear or "
            "rotational sampling, so the blade-root and side-side DELs are biased low)"
        )


def weibull_cdf(v_m_s: npt.ArrayLike, scale_m_s: float, shape: float) -> npt.NDArray[np.float64]:
    """``F(v) = 1 - exp(-(v / A)^k)``."""
    v = np.asarray(v_m_s, dtype=np.float64)
    return 1.0 - np.exp(-((np.maximum(v, 0.0) / scale_m_s) ** shape))


def bin_probabilities(settings: CampaignSettings) -> npt.NDArray[np.float64]:
    """Each bin's probability: the Weibull CDF's difference at its edges (not renormalised)."""
    centres = settings.bin_centres_m_s()
    half = 0.5 * settings.bin_width_m_s
    a, k = settings.weibull_scale, settings.weibull_shape
    return weibull_cdf(centres + half, a, k) - weibull_cdf(centres - half, a, k)


def _grid(settings: CampaignSettings) -> tuple[float, float]:
    """The full fields' hub height and square grid's side, m: 1.15 rotor diameters."""
    spec = _turbine_spec(settings.turbine)
    return float(spec.turbine_hub_height_m), round(2.3 * float(spec.radius_m), 1)


def box_name(centre_m_s: float, k: int) -> str:
    """The TurbSim box of bin ``centre_m_s`` and seed ``k`` (1-based) in a ``wind_dir``."""
    return f"turb_{centre_m_s:g}ms_seed{k}.bts"


def turbsim_input(settings: CampaignSettings, centre_m_s: float, k: int) -> str:
    """A TurbSim input for bin ``centre_m_s``'s seed ``k``: IEC 61400-1 ed. 3 NTM (Kaimal) of the
    settings' category, the bin's mean at hub height, the settings' shear, a 13 x 13 grid 1.15
    rotor diameters wide at 20 Hz, the record's length usable, `RandSeed1` from `first_seed`."""
    hub, grid = _grid(settings)
    seed = settings.first_seed + 1000 * int(np.searchsorted(settings.bin_centres_m_s(), centre_m_s)) + k
    lines = [
        "---------TurbSim v2 input (turbo campaign)---------",
        f"DLC 1.2 bin {centre_m_s:g} m/s, seed {k}: IEC NTM {settings.turbulence_category}",
        "---------Runtime Options---------",
        "False Echo",
        f"{seed} RandSeed1",
        '"RanLux" RandSeed2',
        "False WrBHHTP",
        "False WrFHHTP",
        "False WrADHH",
        "True WrADFF",
        "False WrBLFF",
        "False WrADTWR",
        "False WrHAWCFF",
        "False WrFMTFF",
        "False WrACT",
        "0 ScaleIEC",
        "",
        "---------Turbine/Model Specifications---------",
        "13 NumGrid_Z",
        "13 NumGrid_Y",
        "0.05 TimeStep",
        f"{settings.duration_s + 30.0:g} AnalysisTime",
        f"{settings.duration_s:g} UsableTime",
        f"{hub:g} HubHt",
        f"{grid:g} GridHeight",
        f"{grid:g} GridWidth",
        "0 VFlowAng",
        "0 HFlowAng",
        "",
        "---------Meteorological Boundary Conditions---------",
        '"IECKAI" TurbModel',
        '"unused.spectra", "unused.timeSeriesInput" UserFile',
        '"1-ED3" IECstandard',
        f'"{settings.turbulence_category}" IECturbc',
        '"NTM" IEC_WindType',
        '"default" ETMc',
        '"PL" WindProfileType',
        '"unused" ProfileFile',
        f"{hub:g} RefHt",
        f"{centre_m_s:g} URef",
        "350 ZJetMax",
        f"{settings.shear_exp:g} PLExp",
        '"default" Z0',
        "",
        "---------Non-IEC Meteorological Boundary Conditions---------",
        '"default" Latitude',
        "0.05 RICH_NO",
        '"default" UStar',
        '"default" ZI',
        '"default" PC_UW',
        '"default" PC_UV',
        '"default" PC_VW',
        "",
        "---------Spatial Coherence Parameters---------",
        *[
            f'"default" {k}'
            for k in ("SCMod1", "SCMod2", "SCMod3", "InCDec1", "InCDec2", "InCDec3", "CohExp")
        ],
        "",
        "---------Coherent Turbulence Scaling Parameters---------",
        '"." CTEventPath',
        '"les" CTEventFile',
        "true Randomize",
        "1 DistScl",
        "0.5 CTLy",
        "0.5 CTLz",
        "10 CTStartTime",
        "",
        "=====",
        "! Do not add or remove any lines in this file.",
        "=====",
    ]
    if grid / 2.0 >= hub:
        raise ConfigError(f"the TurbSim grid ({grid:g} m) reaches below the ground (hub height {hub:g} m)")
    return "\n".join(lines) + "\n"


def make_turbsim_box(settings: Mapping[str, Any], bin_index: int, k: int, turbsim: str) -> str:
    """Runs ``turbsim`` on `turbsim_input` in the settings' ``wind_dir`` unless the box is there
    (a `turbo.experiments.sweep.Task`); returns its path."""
    import subprocess

    s = CampaignSettings(**settings)
    if s.wind_dir is None:
        raise ConfigError("make_turbsim_box needs the settings' wind_dir")
    centre = float(s.bin_centres_m_s()[bin_index])
    bts = pathlib.Path(s.wind_dir) / box_name(centre, k)
    if not bts.is_file():
        inp = bts.with_suffix(".inp")
        write_text_atomic(inp, turbsim_input(s, centre, k))
        done = subprocess.run([turbsim, inp.name], cwd=bts.parent, capture_output=True, text=True)
        if done.returncode != 0 or not bts.is_file():
            tail = (done.stdout + done.stderr).strip().splitlines()[-3:]
            raise ConfigError(f"turbsim failed on {inp}: {' / '.join(tail)}")
    return str(bts)


def _env(settings: CampaignSettings, centre_m_s: float) -> dict[str, Any]:
    """The ``[env]`` table of one bin: the structural plant on the bin's turbulent winds."""
    env: dict[str, Any] = {
        "plant": "structural",
        "aero": settings.aero,
        "dt_s": settings.dt_s,
        "episode_steps": round(settings.duration_s / settings.dt_s),
        "wind_mean_m_s": float(centre_m_s),
        "turbulence_class": settings.turbulence_category,
        # Without a full field, both aerodynamics play the rotor-effective record (a hub point's
        # turbulence would drive the whole rotor: about three times the tower's fore-aft DEL).
        "rotor_effective_wind": True,
        "trip": False,
    }
    if settings.turbine is not None:
        env["turbine"] = settings.turbine
    return env


def _run_metrics(log: pl.DataFrame, settings: CampaignSettings) -> pl.DataFrame:
    """One row per episode of a step log: mean power (W), maximum rotor speed (rad/s), pitch
    travel (rad) and the DELs of `CAMPAIGN_DELS` (N m), over the record after its transient."""
    rows = []
    window = settings.duration_s - settings.transient_s
    for (seed,), episode in log.sort("eval_seed", "step").group_by(["eval_seed"], maintain_order=True):
        kept = episode.filter(pl.col("time") >= settings.transient_s - 1e-9)
        if kept.height < 2:
            raise ConfigError(f"seed {seed}: the episode ended within its transient ({episode.height} steps)")
        pitch = kept["pitch"].to_numpy()
        dels = channel_dels(
            {"Time": kept["time"].to_numpy(), **{c: kept[c].to_numpy() for c in CAMPAIGN_DELS.values()}},
            min(window, float(kept["time"][-1] - kept["time"][0]) + settings.dt_s),
            start_s=settings.transient_s - 1e-9,
        )
        rows.append(
            {
                "eval_seed": int(seed),
                "steps": episode.height,
                "mean_power_w": float(kept["power"].mean()),  # type: ignore[arg-type]
                "max_rotor_speed_rad_s": float(kept["rotor_speed"].max()),  # type: ignore[arg-type]
                "pitch_travel_rad": float(np.abs(np.diff(pitch)).sum()),
                **{name: dels[channel] for name, channel in CAMPAIGN_DELS.items()},
            }
        )
    return pl.DataFrame(rows)


def run_bin(
    settings: Mapping[str, Any],
    controller: str,
    bin_index: int,
    out_path: str,
    gains: Sequence[float] | None = None,
    checkpoint: str | None = None,
) -> pl.DataFrame:
    """One controller on one bin's seeds (a `turbo.experiments.sweep.Task`): `bin_runs`, written
    to ``out_path`` (parquet) and reused when it is there."""
    path = pathlib.Path(out_path)
    if path.exists():
        return pl.read_parquet(path)
    runs = bin_runs(CampaignSettings(**settings), controller, bin_index, gains=gains, checkpoint=checkpoint)
    write_parquet_atomic(runs, path)
    return runs


def bin_runs(
    s: CampaignSettings,
    controller: str,
    bin_index: int,
    *,
    gains: Sequence[float] | None = None,
    checkpoint: str | None = None,
) -> pl.DataFrame:
    """One controller (`CAMPAIGN_CONTROLLERS`) on one bin's seeds: one row per run (`_run_metrics`)."""
    from turbo.controllers_rosco import TOWER_DAMPER
    from turbo.experiments.reproduce import play_controller

    centre = float(s.bin_centres_m_s()[bin_index])
    env = _env(s, centre)
    name, overrides = {
        "rosco-damper": ("rosco", TOWER_DAMPER),
        "tower-feedback": ("tower_feedback", None),
    }.get(controller, (controller, None))
    kwargs: dict[str, Any] = {"gains": gains, "checkpoint": checkpoint, "discon_overrides": overrides}
    if s.wind_dir is None and s.aero == "surface":
        logs, _ = play_controller(env, name, s.seeds(bin_index), **kwargs)
        frames = [_run_metrics(logs, s)]
    else:
        # One full field a seed: turbo's own, or the folder's TurbSim boxes.
        fields = _own_fields(s, bin_index) if s.wind_dir is None else _turbsim_fields(s, bin_index)
        frames = []
        for seed, wind in fields:
            played = {**env, "wind": wind, "rotor_effective_wind": False}
            logs, _ = play_controller(played, name, [seed], **kwargs)
            frames.append(_run_metrics(logs, s))
    runs = pl.concat(frames).with_columns(
        pl.lit(controller).alias("controller"),
        pl.lit(bin_index).alias("bin"),
        pl.lit(centre).alias("wind_bin_m_s"),
    )
    return runs.select(
        "controller",
        "bin",
        "wind_bin_m_s",
        *[c for c in runs.columns if c not in ("controller", "bin", "wind_bin_m_s")],
    )


def _own_fields(s: CampaignSettings, bin_index: int) -> Iterator[tuple[int, WindSeries]]:
    """turbo's IEC full fields of one bin, on the TurbSim boxes' grid: (seed, field)."""
    hub_m, width_m = _grid(s)
    for seed in s.seeds(bin_index):
        yield (
            seed,
            WindSeries.iec_field(
                mean_m_s=float(s.bin_centres_m_s()[bin_index]),
                turbulence_class=s.turbulence_category,
                hub_height_m=hub_m,
                width_m=width_m,
                duration_s=s.duration_s,
                shear_exp=s.shear_exp,
                seed=seed,
            ),
        )


def _turbsim_fields(s: CampaignSettings, bin_index: int) -> Iterator[tuple[int, WindSeries]]:
    """The ``wind_dir`` boxes of one bin, checked against it: (k, field), k = 1 .. seeds. The BEM
    nodes meet the field; the record is the hub point there (ServoDyn's hub wind) and the
    rotor-effective wind on the surface path."""
    assert s.wind_dir is not None
    centre = float(s.bin_centres_m_s()[bin_index])
    radius = None if s.aero == "bem" else float(_turbine_spec(s.turbine).radius_m)
    for k in range(1, s.seeds_per_bin + 1):
        bts = pathlib.Path(s.wind_dir) / box_name(centre, k)
        if not bts.is_file():
            raise ConfigError(f"wind_dir: no {bts.name} in {s.wind_dir} (bin {centre:g} m/s, seed {k})")
        wind = WindSeries.from_turbsim(bts, disc_radius_m=radius)
        mean_m_s = float(np.mean(wind.speed))
        if abs(mean_m_s - centre) > 0.5 * s.bin_width_m_s:
            raise ConfigError(
                f"wind_dir: {bts} has a mean of {mean_m_s:.2f} m/s, outside its bin "
                f"{centre - 0.5 * s.bin_width_m_s:g}..{centre + 0.5 * s.bin_width_m_s:g} m/s"
            )
        lasts_s = float(wind.time[-1])
        if lasts_s < s.duration_s - 1e-9:
            raise ConfigError(
                f"wind_dir: {bts} lasts {lasts_s:g} s as InflowWind plays it, shorter than the "
                f"records' {s.duration_s:g} s (duration_s); make it with a longer UsableTime"
            )
        yield k, wind


def combine(runs: pl.DataFrame, settings: CampaignSettings) -> tuple[pl.DataFrame, dict[str, Any]]:
    """The campaign's per-bin table and its summary from every run (`run_bin`'s rows).

    Returns:
        The table: one row per controller and bin, with the bin's probability, the seeds' mean
        power, the maximum rotor speed, the mean pitch travel and the bin's DELs (each the
        seeds' Miner mean, ``(mean DEL^m)^(1/m)``); and the summary: per controller, ``aep_mwh``
        and each channel's ``lifetime_*_del_nm`` (module docstring), with the settings.
    """
    p = bin_probabilities(settings)
    names = list(CAMPAIGN_DELS)
    m = {name: CHANNEL_WOHLER_M[CAMPAIGN_DELS[name]] for name in names}
    table = (
        runs.group_by("controller", "bin", "wind_bin_m_s")
        .agg(
            pl.len().alias("seeds"),
            pl.col("mean_power_w").mean(),
            pl.col("max_rotor_speed_rad_s").max(),
            pl.col("pitch_travel_rad").mean(),
            *[(pl.col(n) ** m[n]).mean().pow(1.0 / m[n]).alias(n) for n in names],
        )
        .with_columns(
            pl.col("bin").map_elements(lambda j: float(p[j]), return_dtype=pl.Float64).alias("probability")
        )
        .sort("controller", "bin")
    )
    summary: dict[str, Any] = {
        "settings": dataclasses.asdict(settings),
        "bins_m_s": [float(v) for v in settings.bin_centres_m_s()],
        "bin_probabilities": [float(x) for x in p],
        "wind_model": settings.wind_model(),
        "reference_cycles_1hz": settings.lifetime_years * 365.0 * 24.0 * 3600.0,
        "controllers": {},
    }
    for (controller,), rows in table.group_by(["controller"], maintain_order=True):
        if rows.height != len(p):
            missing = sorted(set(range(len(p))) - set(rows["bin"].to_list()))
            raise ConfigError(f"{controller}: no runs for bins {missing}")
        pj = rows["probability"].to_numpy()
        power = rows["mean_power_w"].to_numpy()
        entry: dict[str, Any] = {
            "aep_mwh": float(settings.availability * HOURS_PER_YEAR * np.dot(pj, power) / 1e6),
            "max_rotor_speed_rad_s": float(rows["max_rotor_speed_rad_s"].max()),  # type: ignore[arg-type]
        }
        for n in names:
            mean_m = rows[n].to_numpy() ** m[n]
            entry[f"lifetime_{n}"] = float((settings.availability * np.dot(pj, mean_m)) ** (1.0 / m[n]))
        summary["controllers"][str(controller)] = entry
    return table, summary


#: The issue's goal for a controller against the reference: AEP within this fraction below it...
GOAL_AEP_LOSS = 0.005
#: ...and the lifetime tower-base fore-aft DEL lower by at least this fraction.
GOAL_DEL_CUT = 0.05


def seed_sets(runs: pl.DataFrame, settings: CampaignSettings) -> pl.DataFrame:
    """The campaign cut into its seeds: set ``k`` is every bin's ``k``-th wind, one realisation
    of the turbine's life. One row per controller and set: ``aep_mwh`` and the lifetime
    tower-base fore-aft DEL, combined as `combine` does over the bins."""
    ranked = runs.with_columns(
        pl.col("eval_seed").rank("ordinal").over("controller", "bin").cast(pl.Int64).alias("seed_set")
    )
    rows = []
    for (k,), part in ranked.group_by(["seed_set"], maintain_order=True):
        _, summary = combine(part, settings)
        for c, entry in summary["controllers"].items():
            rows.append(
                {
                    "controller": c,
                    "seed_set": int(k),
                    "aep_mwh": entry["aep_mwh"],
                    "lifetime_tower_base_my_del_nm": entry["lifetime_tower_base_my_del_nm"],
                }
            )
    return pl.DataFrame(rows).sort("controller", "seed_set")


def goal_counts(sets: pl.DataFrame, reference: str) -> pl.DataFrame:
    """Each controller against ``reference`` on the same seed sets (`seed_sets`): in how many
    its AEP is within `GOAL_AEP_LOSS` of the reference's and its lifetime fore-aft DEL at least
    `GOAL_DEL_CUT` lower, with the 95 % Clopper-Pearson interval of that share, and the mean
    changes."""
    ref = sets.filter(pl.col("controller") == reference).select(
        "seed_set",
        pl.col("aep_mwh").alias("ref_aep"),
        pl.col("lifetime_tower_base_my_del_nm").alias("ref_del"),
    )
    paired = sets.join(ref, on="seed_set").with_columns(
        (pl.col("aep_mwh") / pl.col("ref_aep") - 1).alias("d_aep"),
        (pl.col("lifetime_tower_base_my_del_nm") / pl.col("ref_del") - 1).alias("d_del"),
    )
    rows = []
    for (c,), part in paired.group_by(["controller"], maintain_order=True):
        if c == reference:
            continue
        share = goal_share(part)
        rows.append({"controller": c, "seed_sets": share.pop("n"), **share})
    return pl.DataFrame(rows)


def goal_share(changes: pl.DataFrame) -> dict[str, Any]:
    """Against the goal, over the rows of ``changes`` (relative changes ``d_aep`` and
    ``d_del`` against the reference, one row per seed set or training seed): ``n``, how many
    meet it (``goal_met``: AEP within `GOAL_AEP_LOSS`, fore-aft DEL at least `GOAL_DEL_CUT`
    lower), the 95 % Clopper-Pearson interval of that share and the mean changes."""
    from scipy.stats import binomtest

    met = changes.filter((pl.col("d_aep") >= -GOAL_AEP_LOSS) & (pl.col("d_del") <= -GOAL_DEL_CUT)).height
    ci = binomtest(met, changes.height).proportion_ci(confidence_level=0.95, method="exact")
    return {
        "n": changes.height,
        "goal_met": met,
        "goal_ci_low": float(ci.low),
        "goal_ci_high": float(ci.high),
        "mean_aep_change": float(changes["d_aep"].mean()),  # type: ignore[arg-type]
        "mean_del_change": float(changes["d_del"].mean()),  # type: ignore[arg-type]
    }


#: The controller the others are measured against, the first of these that a campaign plays
#: (the strongest classical baseline first).
REFERENCE_ORDER = ("rosco-damper", "rosco", "baseline", "pi")


def render(summary: Mapping[str, Any], goals: pl.DataFrame | None = None) -> str:
    """`combine`'s summary as markdown: each controller's AEP and lifetime DELs, and each one's
    change against the reference (`REFERENCE_ORDER`), and with ``goals`` (`goal_counts`) where
    each stands against the goal, computed from the summary and the counts alone."""
    controllers: Mapping[str, Mapping[str, float]] = summary["controllers"]
    reference = next((c for c in REFERENCE_ORDER if c in controllers), next(iter(controllers)))
    ref = controllers[reference]
    keys = [f"lifetime_{n}" for n in CAMPAIGN_DELS]
    head = ["controller", "AEP, MWh", *[f"`{c}` DEL, MN m" for c in CAMPAIGN_DELS.values()]]
    lines = [
        f"DLC 1.2: {len(summary['bins_m_s'])} bins ({summary['bins_m_s'][0]:g}..{summary['bins_m_s'][-1]:g} m/s), "
        f"{summary['settings']['seeds_per_bin']} seeds x {summary['settings']['duration_s']:g} s each; "
        f"wind: {summary['wind_model']}. Lifetime DELs are 1-Hz equivalents over "
        f"{summary['settings']['lifetime_years']:g} years; changes are against {reference}.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for name, entry in controllers.items():
        cells = [name, f"{entry['aep_mwh']:,.0f} ({100 * (entry['aep_mwh'] / ref['aep_mwh'] - 1):+.2f} %)"]
        cells += [f"{entry[k] / 1e6:.3f} ({100 * (entry[k] / ref[k] - 1):+.1f} %)" for k in keys]
        lines.append("| " + " | ".join(cells) + " |")
    if goals is not None and goals.height:
        lines += [
            "",
            f"The goal: AEP within {100 * GOAL_AEP_LOSS:g} % of {reference}'s and the lifetime "
            f"`TwrBsMyt` DEL at least {100 * GOAL_DEL_CUT:g} % lower, on each seed set (every "
            "bin's k-th wind):",
            "",
            "| controller | seed sets meeting the goal | 95 % Clopper-Pearson | mean AEP change | mean `TwrBsMyt` DEL change |",
            "|---|---|---|---|---|",
        ]
        for row in goals.iter_rows(named=True):
            lines.append(
                f"| {row['controller']} | {row['goal_met']} of {row['seed_sets']} | "
                f"{row['goal_ci_low']:.2f}-{row['goal_ci_high']:.2f} | {100 * row['mean_aep_change']:+.2f} % | "
                f"{100 * row['mean_del_change']:+.1f} % |"
            )
        if goals["goal_met"].sum() == 0:
            lines += ["", f"No controller meets the goal against {reference} on any seed set."]
    return "\n".join(lines) + "\n"


def _claim_runs(
    path: pathlib.Path,
    settings: CampaignSettings,
    controllers: Sequence[str],
    gains: Sequence[float] | None,
    checkpoint: str | None,
) -> None:
    """Records what the runs in ``path``'s folder were played with, or refuses a campaign that
    differs from a recorded one: a finished run is reused only for the campaign that made it."""
    given = {"gains": None if gains is None else list(gains), "checkpoint": checkpoint}
    claim = {
        "settings": dataclasses.asdict(settings),
        "controllers": {c: {k: given[k]} if (k := TRAINED_WITH.get(c)) else {} for c in controllers},
    }
    if path.is_file():
        before = json.loads(path.read_text())
        changed = [k for k, v in claim["settings"].items() if before["settings"].get(k) != v]
        changed += [
            c
            for c, v in claim["controllers"].items()
            if c in before["controllers"] and before["controllers"][c] != v
        ]
        if changed:
            raise ConfigError(
                f"{path.parent} holds the runs of a campaign with other {', '.join(changed)}: give another "
                "out folder, or remove it to start again"
            )
        claim["controllers"] = {**before["controllers"], **claim["controllers"]}
    write_text_atomic(path, json.dumps(claim, indent=2) + "\n")


def run_campaign(
    settings: CampaignSettings,
    controllers: Sequence[str],
    out: str | pathlib.Path,
    *,
    backend: str = "process",
    workers: int | None = None,
    ray_address: str | None = None,
    gains: Sequence[float] | None = None,
    checkpoint: str | None = None,
    turbsim: str | None = None,
    progress: bool = True,
    figures: bool = True,
) -> tuple[pl.DataFrame, dict[str, Any]]:
    """Plays every controller on every bin (`run_bin`, one task each, kept in ``out/runs``, so a
    rerun redoes only what is missing), first making the settings' ``wind_dir`` boxes with the
    TurbSim executable ``turbsim`` where given (`make_turbsim_box`), then writes ``out/runs.parquet`` (every run),
    ``out/bins.parquet`` (`combine`'s table), ``out/summary.json``, ``out/campaign.md``
    (`render`) and, with ``figures``, ``out/campaign.png``.

    Returns:
        `combine`'s table and summary, the summary with the runs' wall time (``wall_s``) and,
        where TurbSim made boxes, its own (``turbsim_wall_s``).
    """
    from turbo.experiments.sweep import Task, run_tasks

    controllers = list(dict.fromkeys(controllers))  # once each: a task per controller and bin
    unknown = [c for c in controllers if c not in CAMPAIGN_CONTROLLERS]
    if unknown or not controllers:
        raise ConfigError(f"unknown controller(s) {unknown} ({', '.join(CAMPAIGN_CONTROLLERS)})")
    for what, plural, value, option in (
        ("gains", "gains", gains, "--w"),
        ("checkpoint", "checkpoints", checkpoint, "--checkpoint"),
    ):
        users = [c for c in controllers if TRAINED_WITH.get(c) == what]
        if users and value is None:
            raise ConfigError(f"{users[0]} needs its {what} ({what}=, `turbo campaign {option}`)")
        if len(users) > 1:
            raise ConfigError(f"{' and '.join(users)} take different {plural}: run them in two campaigns")
    folder = pathlib.Path(out)
    (folder / "runs").mkdir(parents=True, exist_ok=True)
    _claim_runs(folder / "runs" / "campaign.json", settings, controllers, gains, checkpoint)
    t0 = time.perf_counter()
    summary_extra: dict[str, float] = {}
    n_bins = len(settings.bin_centres_m_s())
    tasks = [
        Task(
            "turbo.experiments.campaign:run_bin",
            {
                "settings": dataclasses.asdict(settings),
                "controller": c,
                "bin_index": j,
                "out_path": str(folder / "runs" / f"{c}_bin{j:02d}.parquet"),
                "gains": None if gains is None else list(gains),
                "checkpoint": checkpoint,
            },
            label=f"{c} {float(settings.bin_centres_m_s()[j]):g} m/s",
        )
        for c in controllers
        for j in range(n_bins)
    ]
    if turbsim is not None:
        if settings.wind_dir is None:
            raise ConfigError("turbsim makes the boxes of wind_dir: give the settings a wind_dir")
        pathlib.Path(settings.wind_dir).mkdir(parents=True, exist_ok=True)
        boxes = [
            Task(
                "turbo.experiments.campaign:make_turbsim_box",
                {"settings": dataclasses.asdict(settings), "bin_index": j, "k": k, "turbsim": turbsim},
            )
            for j in range(n_bins)
            for k in range(1, settings.seeds_per_bin + 1)
        ]
        t_boxes = time.perf_counter()
        run_tasks(
            boxes,
            backend=backend,
            max_workers=workers,
            ray_address=ray_address,
            progress=progress,
            description="TurbSim",
        )
        summary_extra["turbsim_wall_s"] = time.perf_counter() - t_boxes
        t0 = time.perf_counter()
    frames = run_tasks(
        tasks,
        backend=backend,
        max_workers=workers,
        ray_address=ray_address,
        progress=progress,
        description="campaign",
    )
    runs = pl.concat(frames)
    table, summary = combine(runs, settings)
    summary["wall_s"] = time.perf_counter() - t0
    summary.update(summary_extra)
    write_parquet_atomic(runs, folder / "runs.parquet")
    write_parquet_atomic(table, folder / "bins.parquet")
    write_text_atomic(folder / "summary.json", json.dumps(summary, indent=2) + "\n")
    reference = next((c for c in REFERENCE_ORDER if c in summary["controllers"]), controllers[0])
    goals = goal_counts(seed_sets(runs, settings), reference)
    write_parquet_atomic(goals, folder / "goals.parquet")
    write_text_atomic(folder / "campaign.md", render(summary, goals))
    if figures:
        from turbo.plots import campaign as plot_campaign

        plot_campaign(table, summary, folder / "campaign.png")
    return table, summary
