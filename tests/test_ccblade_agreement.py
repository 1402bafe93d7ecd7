"""Agreement with CCBlade (WISDEM 4.2.9) on the same blade, polars and options.

References: tests/data/ccblade_nrel5mw_axisym_surface.csv (shared refs) and the cases and
per-node loads that scripts/make_ccblade_refs.py produced.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import read_csv
from turbo.bem import Rotor

# CCBlade keyword options -> turbo keyword options, per reference case.
CASES = {
    "coned_tilted_sheared": dict(precone_deg=2.5, tilt_deg=5.0, shear_exp=0.2, n_sectors=8),
    "yawed": dict(precone_deg=2.5, tilt_deg=5.0, yaw_deg=15.0, shear_exp=0.14, n_sectors=4),
    "no_losses": dict(tip_loss=False, hub_loss=False),
    "no_swirl_no_drag": dict(wake_rotation=False, use_cd=False),
}


def test_axisymmetric_surface_matches_ccblade(rotor: Rotor, ccblade_surface: dict[str, np.ndarray]) -> None:
    tsr = np.arange(2, 14.01, 0.5)
    pitch = np.arange(-2, 24.01, 1.0)
    surf = rotor.surface(tsr=tsr, pitch_deg=pitch, wind_speed_m_s=10.5)
    ref = ccblade_surface
    assert np.allclose(ref["lambda"].reshape(25, 27)[:, 0], tsr)
    assert np.allclose(ref["beta"].reshape(25, 27)[0], pitch)
    cp_ref = ref["cp"].reshape(25, 27)
    positive = cp_ref > 0
    assert np.max(np.abs(surf.cp - cp_ref)[positive]) <= 0.002
    assert np.max(np.abs(surf.ct - ref["ct"].reshape(25, 27))) <= 0.002
    cp_max, tsr_opt, pitch_opt = surf.cp_max
    assert abs(cp_max - 0.4780) <= 0.001
    assert (tsr_opt, pitch_opt) == (7.5, 0.0)


def test_grid_point_of_the_seed(rotor: Rotor) -> None:
    # refs README: CCBlade at (7.55, 0): Cp = 0.4782, Ct = 0.7793, Cq = 0.06334.
    op = rotor.evaluate(wind_speed_m_s=10.5, rotor_speed_rad_s=7.55 * 10.5 / 63.0, pitch_deg=0.0)
    assert op.cp == pytest.approx(0.4782, abs=1e-4)
    assert op.ct == pytest.approx(0.7793, abs=1e-4)
    assert op.cq == pytest.approx(0.06334, abs=1e-5)


@pytest.mark.parametrize("case", list(CASES))
def test_rotor_totals_match_ccblade(case: str) -> None:
    ref = read_csv("ccblade_nrel5mw_cases.csv")
    rows = ref["case"] == case
    rotor = Rotor.nrel5mw(**CASES[case])  # type: ignore[arg-type]
    got = rotor.evaluate_many(ref["wind_speed"][rows], ref["rotor_speed"][rows], ref["pitch_deg"][rows])
    ours = {"power": "aero_power_w", "thrust": "thrust_n", "torque": "torque_nm"}
    for key in ("power", "thrust", "torque", "cp", "ct", "cq"):
        want = ref[key][rows]
        scale = np.max(np.abs(want))
        big = np.abs(want) > 0.05 * scale
        rel = np.abs(got[ours.get(key, key)] - want)[big] / np.abs(want[big])
        assert np.max(rel) <= 0.01, f"{case} {key}: worst relative error {np.max(rel):.2e}"


@pytest.mark.parametrize("case", ["coned_tilted_sheared", "yawed"])
def test_node_loads_match_ccblade(case: str) -> None:
    ref = read_csv("ccblade_nrel5mw_nodes.csv")
    rotor = Rotor.nrel5mw(**CASES[case])  # type: ignore[arg-type]
    sel = ref["case"] == case
    keys = sorted(
        {
            (u, w, p, az)
            for u, w, p, az in zip(
                ref["wind_speed"][sel],
                ref["rotor_speed"][sel],
                ref["pitch_deg"][sel],
                ref["azimuth_deg"][sel],
            )
        }
    )
    assert len(keys) == 8
    for u, w, p, az in keys:
        rows = (
            sel
            & (ref["wind_speed"] == u)
            & (ref["rotor_speed"] == w)
            & (ref["pitch_deg"] == p)
            & (ref["azimuth_deg"] == az)
        )
        nodes = rotor.blade_loads(u, w, p, az).nodes
        ours = {"np": "np_n_m", "tp": "tp_n_m", "w": "w_m_s"}
        for col in ("np", "tp", "w", "cl", "cd", "a", "ap"):
            want = ref[col][rows]
            got = nodes[ours.get(col, col)].to_numpy()
            big = np.abs(want) > 0.05 * np.max(np.abs(want))
            rel = np.abs(got - want)[big] / np.abs(want[big])
            assert np.max(rel) <= 0.01, f"{case} U={u} az={az} {col}: {np.max(rel):.2e}"
        alpha = nodes["alpha_deg"].to_numpy()
        assert np.max(np.abs(alpha - ref["alpha_deg"][rows])) < 0.01


def test_flap_moment_relates_to_ccblade_mb() -> None:
    # CCBlade's Mb is taken about the rotor centre; turbo's flap_moment about the blade root
    # (r = hub radius). Without precone they differ by hub_radius * (thrust of one blade).
    ref = read_csv("ccblade_nrel5mw_cases.csv")
    rows = ref["case"] == "no_losses"
    rotor = Rotor.nrel5mw(tip_loss=False, hub_loss=False)
    got = rotor.evaluate_many(ref["wind_speed"][rows], ref["rotor_speed"][rows], ref["pitch_deg"][rows])
    about_centre = got["flap_moment_nm"] + rotor.hub_radius * got["thrust_n"] / rotor.n_blades
    assert np.allclose(about_centre, ref["flap_moment"][rows], rtol=1e-4)
