"""Property tests: no NaN, no panic and physical bounds for any finite operating point."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from turbo.bem import Rotor

ROTORS = {
    "axisym": Rotor.nrel5mw(),
    "asym": Rotor.nrel5mw(precone_deg=2.5, tilt_deg=5.0, yaw_deg=20.0, shear_exp=0.2, n_sectors=4),
    "bare": Rotor.nrel5mw(tip_loss=False, hub_loss=False, wake_rotation=False, use_cd=False),
}
BETZ = 16.0 / 27.0

wind = st.floats(0.1, 60.0)
rotor_speed = st.floats(0.0, 5.0)
pitch = st.floats(-30.0, 95.0)


@settings(max_examples=300, deadline=None)
@given(name=st.sampled_from(sorted(ROTORS)), u=wind, w=rotor_speed, p=pitch)
def test_finite_and_below_betz(name: str, u: float, w: float, p: float) -> None:
    op = ROTORS[name].evaluate(u, w, p)
    for v in (
        op.aero_power_w,
        op.thrust_n,
        op.torque_nm,
        op.cp,
        op.ct,
        op.cq,
        op.flap_moment_nm,
        op.edge_moment_nm,
    ):
        assert math.isfinite(v)
    assert op.cp < BETZ
    nodes = op.nodes
    assert not any(nodes[c].is_nan().any() for c in nodes.columns if c != "converged")
    assert nodes["converged"].all()


@settings(max_examples=100, deadline=None)
@given(tsr=st.floats(0.0, 20.0), p=st.floats(-5.0, 30.0))
def test_cp_depends_on_tsr_only_without_reynolds_effects(tsr: float, p: float) -> None:
    # Single-Re polars: Cp(tsr, pitch) is the same at any wind speed.
    rotor = ROTORS["axisym"]
    a = rotor.evaluate(6.0, tsr * 6.0 / 63.0, p).cp
    b = rotor.evaluate(15.0, tsr * 15.0 / 63.0, p).cp
    assert abs(a - b) < 1e-9


@settings(max_examples=50, deadline=None)
@given(p=st.floats(-2.0, 20.0))
def test_cp_is_continuous_in_tsr(p: float) -> None:
    rotor = ROTORS["axisym"]
    tsr = np.linspace(2.0, 14.0, 241)
    cp = rotor.evaluate_many(np.full_like(tsr, 10.0), tsr * 10.0 / 63.0, np.full_like(tsr, p))["cp"]
    # A jump to another root would show as a spike in the second difference (smooth: ~1e-3).
    assert np.max(np.abs(np.diff(cp))) < 0.1
    assert np.max(np.abs(np.diff(cp, 2))) < 5e-3
