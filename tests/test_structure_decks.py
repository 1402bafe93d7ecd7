"""The structural plant on every shipped deck, its properties read from the deck's ElastoDyn
files (`turbo.turbines.Turbine.structure`)."""

from __future__ import annotations

import numpy as np
import pytest
from turbo.plant import EnvSpec, rollout

pytest.importorskip("openfast_io", reason="the rosco extra (openfast_io) is not installed")
pytest.importorskip("rosco.toolbox.utilities", reason="the rosco extra (rosco) is not installed")

from test_structure import STRUCTURAL  # noqa: E402
from turbo.turbines import SHIPPED, Turbine  # noqa: E402


def test_the_5mw_read_from_its_deck_is_the_built_in_one() -> None:
    """The NREL 5-MW's structure read from its ElastoDyn files (turbo.turbines.Turbine) has the
    built-in's modes: the same tower and blade tables, masses and drivetrain."""
    built_in = EnvSpec(plant="structural").structural_modes()
    read = EnvSpec(turbine=Turbine.shipped("NREL-5MW"), plant="structural").structural_modes()
    assert len(read) == len(built_in) == 3
    for a, b in zip(read, built_in, strict=True):
        assert a["frequency_hz"] == pytest.approx(b["frequency_hz"], rel=2e-4)
        assert a["damping_ratio"] == pytest.approx(b["damping_ratio"], rel=2e-3)


@pytest.mark.parametrize("deck", ["NREL-5MW", "IEA-15-240-RWT", "BAR_10", "NREL_2p8_127"])
def test_every_shipped_deck_runs_the_structural_plant(deck: str) -> None:
    """Each deck's structure comes from its own ElastoDyn files: two tower modes near its first
    bending frequency, a drivetrain mode above them, and a baseline episode whose loads are
    finite, with the tower bent downwind."""
    assert deck in SHIPPED
    turbine = Turbine.shipped(deck)
    assert turbine.structure is not None
    for aero in ("surface", "bem"):
        spec = EnvSpec(turbine=turbine, plant="structural", aero=aero, episode_steps=400)
        modes = spec.structural_modes()
        assert len(modes) == 3
        tower, drivetrain = modes[:2], modes[2]
        assert all(0.1 < m["frequency_hz"] < 0.5 and 0.002 < m["damping_ratio"] < 0.01 for m in tower)
        assert drivetrain["frequency_hz"] > tower[1]["frequency_hz"]
        summaries, logs = rollout(spec, "baseline", seeds=[0], log=True)
        assert logs is not None and not summaries["tripped"][0]
        log = logs[0]
        for name in STRUCTURAL:
            assert np.isfinite(log[name].to_numpy()).all(), name
        assert log["TTDspFA"].mean() > 0.05 and log["TwrBsMyt"].mean() > 0.0
