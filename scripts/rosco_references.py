"""Reference series of ROSCO's own simulator (`rosco.toolbox.sim.Sim`, with ROSCO's compiled
controller) for turbo's ROSCO-in-the-loop comparison (run once; commit the JSON).

    python scripts/rosco_references.py                    # every deck of DECKS
    python scripts/rosco_references.py --deck NREL-5MW    # one (the others' entries kept)

writes tests/data/rosco_sim_references.json. Per deck, both loops run the turbine with the
DISCON.IN of its deck (tests/data/decks), on the same wind, from the same initial state, and share
turbo's plant: ROSCO's sim gets turbo's own Cp/Ct/Cq surface (`EnvSpec.surface` on the
tip-speed ratios of ROSCO's own tables, `ROSCO_TSR_SPAN`, written with `CpSurface.save` in
ROSCO's format, also as the DISCON.IN's `PerfFileName`, so that ROSCO's wind-speed estimator
sees the same rotor) and turbo's total inertia, gearbox ratio, generator
efficiency, radius and air density. Two cases each: steady steps across the operating range and
a turbulent series. For each it stores ROSCO's sim every `EVERY` samples, the agreement of
turbo's closed loop with it (RMS difference over the series' range), and the same with the wind
the sim sees moved one sample earlier (`integration`, below).

This module is also the comparison's set-up for `tests/test_rosco.py` (`DECKS`, `wind`, `spec`,
`comparison_deck`, `turbo_loop`, `agreement`), which runs turbo's closed loop again and compares
it with the stored series; the test needs libdiscon only, not ROSCO's sim.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.metadata
import io
import json
import pathlib
import re
import sys
import tempfile
from dataclasses import dataclass
from typing import Any

import numpy as np
from turbo.bem import CpSurface
from turbo.controllers import Rosco
from turbo.controllers_rosco import discon_with_overrides, plant_overrides
from turbo.envs.evaluation import play
from turbo.plant import EnvSpec, TurbineParams, WindSeries
from turbo.turbines import Turbine, resolve_turbine, shipped_deck

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
OUT = DATA / "rosco_sim_references.json"
DT_S = 0.025
#: Stored samples: every EVERY-th control step (0.5 s), to 6 significant digits.
EVERY = 20
SIGNALS = ("rotor_speed_rad_s", "pitch_rad", "torque_nm", "power_w")


def _steps(speeds: list[float], hold_s: float) -> dict[str, Any]:
    return {"kind": "steps", "speeds_m_s": speeds, "hold_s": hold_s}


def _turbulent(hub_height_m: float, duration_s: float) -> dict[str, Any]:
    return {
        "kind": "kaimal",
        "mean_m_s": 13.0,
        "turbulence_class": "B",
        "hub_height_m": hub_height_m,
        "duration_s": duration_s,
        "seed": 3,
    }


@dataclass(frozen=True)
class Deck:
    """One deck of the comparison: its DISCON.IN (under tests/data/decks), the plant turbo runs
    it on, and the wind cases."""

    discon: str
    #: ``"params"``: the built-in NREL 5-MW rotor with the deck's `TurbineParams`; ``"turbine"``:
    #: the deck's own rotor and parameters (`EnvSpec(turbine=...)`).
    plant: str
    cases: dict[str, dict[str, Any]]

    @property
    def discon_path(self) -> pathlib.Path:
        return DATA / "decks" / self.discon


DECKS: dict[str, Deck] = {
    "NREL-5MW": Deck(
        "NREL-5MW/DISCON.IN",
        "params",
        {"steps": _steps([6.0, 9.0, 11.0, 13.0, 16.0, 22.0], 40.0), "turbulent": _turbulent(90.0, 240.0)},
    ),
    "IEA-15-240-RWT": Deck(
        "IEA-15-240-RWT/IEA-15-240-RWT-Monopile/IEA-15-240-RWT-Monopile_DISCON.IN",
        "turbine",
        # Shorter than the 5-MW's: ROSCO's sim fits its spline to turbo's 251 x 85 table at
        # every step (about 30 steps/s).
        {"steps": _steps([6.0, 9.0, 11.0, 13.0, 16.0, 22.0], 20.0), "turbulent": _turbulent(150.0, 120.0)},
    ),
    # These two run with a mode turbo's plant has no signals for switched off
    # (`plant_overrides`: the BAR 10's flaps, the NREL 2.8-127's individual pitch), in both loops.
    "BAR_10": Deck(
        "BAR_10/BAR_10_DISCON.IN",
        "turbine",
        {"steps": _steps([5.0, 7.0, 9.0, 11.0, 14.0, 20.0], 20.0), "turbulent": _turbulent(140.0, 120.0)},
    ),
    "NREL_2p8_127": Deck(
        "NREL_2p8_127/NREL-2p8-127_DISCON.IN",
        "turbine",
        {"steps": _steps([5.0, 7.0, 9.0, 11.0, 14.0, 20.0], 20.0), "turbulent": _turbulent(90.0, 120.0)},
    ),
}


def wind(case: dict[str, Any]) -> WindSeries:
    """The case's wind, sampled at every control step."""
    if case["kind"] == "steps":
        speeds, hold = case["speeds_m_s"], case["hold_s"]
        n = round(len(speeds) * hold / DT_S) + 1
        t = np.arange(n) * DT_S
        u = np.asarray(speeds)[np.minimum((t / hold + 1e-9).astype(int), len(speeds) - 1)]
        return WindSeries(t, u)
    return WindSeries.kaimal(
        mean_m_s=case["mean_m_s"],
        turbulence_class=case["turbulence_class"],
        hub_height_m=case.get("hub_height_m", 90.0),
        duration_s=case["duration_s"],
        dt_s=DT_S,
        seed=case["seed"],
    )


def spec(deck: str, series: WindSeries) -> EnvSpec:
    """turbo's plant for the comparison on ``deck``: explicit Euler, the true wind to ROSCO (no
    noise), no trip."""
    plant: dict[str, Any]
    if DECKS[deck].plant == "params":
        plant = {"params": Turbine.shipped(deck).params}
    else:
        plant = {"turbine": resolve_turbine(deck)}
    return EnvSpec(
        wind=series,
        episode_steps=series.speed.size - 1,
        dt_s=DT_S,
        noise_sigma_m_s=0.0,
        channels=["pitch", "torque", "wind_raw"],
        trip=False,
        **plant,
    )


#: The DISCON.IN line that names the rotor's performance table.
_PERF_FILE = re.compile(r'^"[^"]*"(\s+! PerfFileName)', flags=re.M)


#: The tip-speed ratios of the performance table ROSCO gets: the span of the tables its toolbox
#: writes for the shipped decks (`Cp_Ct_Cq.*.txt`: 2 to 14.5). ROSCO's wind-speed estimator does
#: not behave the same on a table that reaches past Cp = 0 (turbo's surfaces go to 30): with the
#: 5-MW's whole 0.5..30 surface, turbo's loop moved by 5.6 % (steps) and 17 % (turbulent) RMS of
#: the rotor speed's range against the same loop on the 2..14 rows.
ROSCO_TSR_SPAN = (2.0, 14.5)


def comparison_deck(folder: pathlib.Path, deck: str, env: EnvSpec) -> pathlib.Path:
    """The deck's DISCON.IN in ``folder``, its ``PerfFileName`` turbo's surface beside it, on the
    rows of `ROSCO_TSR_SPAN`, and the modes turbo's plant cannot run switched off
    (`plant_overrides`)."""
    text = DECKS[deck].discon_path.read_text()
    text, found = _PERF_FILE.subn(r'"Cp_Ct_Cq.turbo.txt"\1', text)
    assert found == 1, f"{deck}: no PerfFileName line"
    discon = folder / "DISCON.IN"
    discon.write_text(text)
    overrides = plant_overrides(discon)
    if overrides:
        discon_with_overrides(discon, discon, overrides)
    surface = env.surface
    assert surface is not None
    tsr = np.asarray(surface.tsr)
    rows = (tsr >= ROSCO_TSR_SPAN[0] - 1e-9) & (tsr <= ROSCO_TSR_SPAN[1] + 1e-9)
    table = CpSurface(
        tsr[rows],
        np.asarray(surface.pitch_deg),
        np.asarray(surface.cp)[rows],
        np.asarray(surface.ct)[rows],
        np.asarray(surface.cq)[rows],
        wind_speed_m_s=surface.wind_speed_m_s,
    )
    table.save(folder / "Cp_Ct_Cq.turbo.txt")
    return discon


def turbo_loop(env: EnvSpec, discon: pathlib.Path) -> dict[str, np.ndarray]:
    """turbo's closed loop with ROSCO: per control step k, the rotor speed at the step's end and
    the pitch, torque and electrical power over the step (ROSCO's demands at its start)."""
    with Rosco(env, discon=discon) as rosco:
        log, _ = play(env, rosco.policy, [0], label="rosco")
    return {
        "rotor_speed_rad_s": log["rotor_speed"].to_numpy(),
        "pitch_rad": log["pitch"].to_numpy(),
        "torque_nm": log["torque"].to_numpy(),
        "power_w": log["power"].to_numpy(),
        "wind_m_s": log["wind"].to_numpy(),
        "initial": np.array(
            [log["initial_rotor_speed"][0], log["initial_pitch"][0], log["initial_torque"][0]]
        ),
    }


def _toolbox_params(params: TurbineParams) -> dict[str, float]:
    """The toolbox `Turbine`'s constructor input. Its sim reads none of these (only the inertia,
    gearbox ratio, efficiencies, air density, radius and the Cp/Cq tables, set below); they are
    turbo's values where turbo has them."""
    return {
        "rotor_inertia": params.total_inertia_kg_m2,
        "rated_rotor_speed": params.rated_rotor_speed_rad_s,
        "v_min": 3.0,
        "v_rated": 11.4,
        "v_max": 25.0,
        "rated_power": params.rated_power_w,
        "bld_edgewise_freq": 6.2831853,
        "bld_flapwise_freq": 0.0,
        "TSR_operational": 0.0,
        # Which polar table the toolbox's CCBlade rotor takes on a multi-table airfoil (0: the
        # middle one); its sim reads the Cp table set below, not that rotor.
        "reynolds_ref": 0.0,
    }


def rosco_sim(
    deck: str, env: EnvSpec, discon: pathlib.Path, wind_m_s: np.ndarray, initial: np.ndarray
) -> dict[str, np.ndarray]:
    """ROSCO's `Sim.sim_ws_series` on turbo's surface and drivetrain, on the wind samples
    ``wind_m_s`` (one per control step, from t = 0), aligned with `turbo_loop`'s steps."""
    from rosco import discon_lib_path
    from rosco.toolbox import sim, turbine
    from rosco.toolbox.control_interface import ControllerInterface

    omega0, pitch0, torque0 = (float(v) for v in initial)
    params = env.params
    ratio = params.gearbox_ratio

    class StartedInterface(ControllerInterface):  # type: ignore[misc]
        """ROSCO's interface, with its first call (iStatus = 0) at the initial state rather
        than its fixed 1 rad/s, 10 m/s and zero torque, as turbo's `Rosco` starts ROSCO."""

        def call_discon(self) -> None:
            if self.avrSWAP[0] == 0:
                s = self.avrSWAP
                s[1], s[3], s[32], s[33] = 0.0, pitch0, pitch0, pitch0
                s[19], s[20], s[22], s[26] = ratio * omega0, omega0, torque0, wind_m_s[0]
                s[13] = ratio * omega0 * torque0
                s[14] = params.generator_efficiency * s[13]
            super().call_discon()

    fst = shipped_deck(deck)
    d = params.as_dict()
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        t = turbine.Turbine(
            {
                **_toolbox_params(params),
                "max_pitch_rate": d["max_pitch_rate_rad_s"],
                "max_torque_rate": d["max_generator_torque_rate_nm_s"],
            }
        )
        surface_file = discon.with_name("Cp_Ct_Cq.turbo.txt")
        t.load_from_fast(fst.name, str(fst.parent), rot_source="txt", txt_filename=str(surface_file))
        # turbo's drivetrain and air, so that the comparison isolates the controller.
        t.J = params.total_inertia_kg_m2
        t.Ng = ratio
        t.GenEff = 100.0 * params.generator_efficiency
        t.GBoxEff = 100.0
        t.rho = env.air_density_kg_m3
        t.rotor_radius = env.radius_m
        ci = StartedInterface(
            discon_lib_path,
            param_filename=str(discon),
            DT=DT_S,
            sim_name=str(pathlib.Path(tmp) / "rosco_sim"),
            pitch=np.degrees(pitch0),
        )
        times = np.arange(wind_m_s.size) * DT_S
        s = sim.Sim(t, ci)
        s.sim_ws_series(
            times,
            wind_m_s,
            rotor_rpm_init=omega0 * 30.0 / np.pi,
            init_pitch=np.degrees(pitch0),
            make_plots=False,
        )
    # Sim's sample i: the speed at t_i, then the demands made there (held over the next step).
    return {
        "rotor_speed_rad_s": np.asarray(s.rot_speed[1:]),
        "pitch_rad": np.asarray(s.bld_pitch[:-1]),
        "torque_nm": np.asarray(s.gen_torque[:-1]),
        "power_w": np.asarray(s.gen_power[:-1]),
    }


def agreement(turbo: dict[str, np.ndarray], ref: dict[str, np.ndarray]) -> dict[str, float]:
    """RMS of turbo minus the reference over the reference's range (over its mean magnitude where
    it is constant: the NREL 2.8-127 holds rated torque through its turbulent case), per signal,
    from the second step on (ROSCO's sim holds its own initial pitch and a 1-N-m torque over the
    first)."""
    out = {}
    for k in SIGNALS:
        a, b = turbo[k][1:], ref[k][1:]
        out[k] = float(np.sqrt(np.mean((a - b) ** 2)) / scale_of(b))
    return out


def scale_of(series: np.ndarray) -> float:
    """What `agreement` divides by: the series' range, or its mean magnitude where it has none."""
    span = float(np.ptp(series))
    return span if span > 0 else float(np.abs(series).mean())


def references(deck: str) -> dict[str, Any]:
    """The deck's entry: per case, ROSCO's sim's series and turbo's agreement with it."""
    entry: dict[str, Any] = {"discon": str(DECKS[deck].discon_path.relative_to(ROOT)), "cases": {}}
    for name, case in DECKS[deck].cases.items():
        series = wind(case)
        env = spec(deck, series)
        with tempfile.TemporaryDirectory() as tmp:
            discon = comparison_deck(pathlib.Path(tmp), deck, env)
            mine = turbo_loop(env, discon)
            u = series.speed
            # ROSCO's sim integrates over (t_{i-1}, t_i) with the wind at t_i; turbo's Euler
            # with the wind at t_{i-1}. `shifted` gives the sim the wind one sample earlier.
            ref = rosco_sim(deck, env, discon, u, mine["initial"])
            shifted = rosco_sim(deck, env, discon, np.concatenate([u[:1], u[:-1]]), mine["initial"])
        rows = {k: [float(f"{v:.6g}") for v in ref[k][::EVERY]] for k in SIGNALS}
        entry["cases"][name] = {
            "wind": case,
            "steps": int(u.size - 1),
            "initial": mine["initial"].tolist(),
            "sim": rows,
            "agreement": agreement(mine, ref),
            "agreement_wind_shifted": agreement(mine, shifted),
        }
        print(deck, name, entry["cases"][name]["agreement"], entry["cases"][name]["agreement_wind_shifted"])
    return entry


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--deck", choices=sorted(DECKS), action="append", help="only these decks")
    args = parser.parse_args()
    old = json.loads(OUT.read_text()) if OUT.exists() else {}
    refs: dict[str, Any] = {
        "source": "scripts/rosco_references.py",
        "rosco": importlib.metadata.version("rosco"),
        "dt_s": DT_S,
        "every": EVERY,
        "decks": {k: v for k, v in old.get("decks", {}).items() if k in DECKS},
    }
    for deck in args.deck or list(DECKS):
        refs["decks"][deck] = references(deck)
    refs["decks"] = {k: refs["decks"][k] for k in DECKS if k in refs["decks"]}
    OUT.write_text(json.dumps(refs, indent=1) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)}", file=sys.stderr)


if __name__ == "__main__":
    main()
