from __future__ import annotations

import pathlib

import numpy as np
import pytest
from turbo.bem import Rotor

DATA = pathlib.Path(__file__).parent / "data"


def read_csv(name: str) -> dict[str, np.ndarray]:
    """A CSV of tests/data as columns (numeric where possible); `#` lines are comments."""
    lines = [ln for ln in (DATA / name).read_text().splitlines() if ln and not ln.startswith("#")]
    header = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:]]
    cols: dict[str, np.ndarray] = {}
    for j, h in enumerate(header):
        raw = [r[j] for r in rows]
        try:
            cols[h] = np.array([float(x) for x in raw])
        except ValueError:
            cols[h] = np.array(raw)
    return cols


@pytest.fixture(scope="session")
def rotor() -> Rotor:
    return Rotor.nrel5mw()


@pytest.fixture(scope="session")
def ccblade_surface() -> dict[str, np.ndarray]:
    return read_csv("ccblade_nrel5mw_axisym_surface.csv")
