"""turbo's own full fields (`WindSeries.iec_field`, crates/plant/src/field_synthesis.rs): IEC
61400-1 normal turbulence as TurbSim's IECKAI makes it, checked against IEC's targets and
against the OpenFAST references' TurbSim field of the same inputs (10.5 m/s, class B, shear 0.2,
13 x 13 points over 145 m, 20 Hz)."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest
from scipy.signal import csd, welch
from turbo.errors import OutOfRangeError
from turbo.plant import WindSeries

TIMES = np.arange(0.0, 600.0, 0.05)
BTS = (
    pathlib.Path(__file__).parents[2]
    / "shared"
    / "refs"
    / "openfast"
    / "deck"
    / "Wind"
    / "turb_10p5ms_seed1.bts"
)
SIGMA1 = 0.14 * (0.75 * 10.5 + 5.6)


def _series(w: WindSeries, y: float, h: float) -> np.ndarray:
    return np.array([w.field_at(t, y, h) for t in TIMES])


@pytest.fixture(scope="module")
def fields() -> list[WindSeries]:
    return [WindSeries.iec_field(mean_m_s=10.5, duration_s=600.0, seed=s) for s in range(1, 5)]


def test_a_seed_gives_one_field() -> None:
    a, b = (WindSeries.iec_field(mean_m_s=8.0, duration_s=60.0, seed=3) for _ in range(2))
    c = WindSeries.iec_field(mean_m_s=8.0, duration_s=60.0, seed=4)
    assert a.has_field and a.field_at(12.3, 20.0, -10.0) == b.field_at(12.3, 20.0, -10.0)
    assert a.field_at(12.3, 20.0, -10.0) != c.field_at(12.3, 20.0, -10.0)
    # The record is the hub point, timed as InflowWind plays a TurbSim file, at least as long.
    assert a.time[-1] >= 60.0 and a.speed[100] == pytest.approx(
        a.field_at(a.time[100], 0.0, 0.0)[0], abs=1e-3
    )
    assert WindSeries.steady(8.0).field_at(0.0, 0.0, 0.0) is None


def test_the_components_have_iecs_spreads(fields: list[WindSeries]) -> None:
    hub = np.array([_series(w, 0.0, 0.0).std(axis=0) for w in fields]).mean(axis=0)
    # A 600-s record misses the spectrum below 1/600 Hz, so sigma_u is about 8 % under sigma_1,
    # as TurbSim's is; v and w keep IEC's ratios 0.8 and 0.5 to u.
    assert hub[0] == pytest.approx(0.92 * SIGMA1, rel=0.06)
    assert hub[1] / hub[0] == pytest.approx(0.8, rel=0.1)
    assert hub[2] / hub[0] == pytest.approx(0.5, rel=0.1)


def test_the_mean_follows_the_shear(fields: list[WindSeries]) -> None:
    for h in (-60.0, 60.0):
        mean = np.mean([_series(w, 0.0, h)[:, 0].mean() for w in fields])
        assert mean == pytest.approx(10.5 * ((90.0 + h) / 90.0) ** 0.2, rel=0.02)


def test_u_follows_iecs_coherence(fields: list[WindSeries]) -> None:
    spacing = 145.0 / 12.0
    num = den = 0.0
    for w in fields:
        a, b = _series(w, 0.0, 0.0)[:, 0], _series(w, spacing, 0.0)[:, 0]
        f, sab = csd(a - a.mean(), b - b.mean(), fs=20.0, nperseg=2048)
        _, saa = welch(a - a.mean(), fs=20.0, nperseg=2048)
        _, sbb = welch(b - b.mean(), fs=20.0, nperseg=2048)
        band = (f >= 0.01) & (f < 0.05)
        num += sab[band].real.sum()
        den += np.sqrt(saa[band] * sbb[band]).sum()
    iec = np.exp(-12.0 * np.hypot(0.03 * spacing / 10.5, 0.12 * spacing / (8.1 * 42.0)))
    assert num / den == pytest.approx(iec, abs=0.08)


@pytest.mark.skipif(not BTS.is_file(), reason="needs the shared OpenFAST references' TurbSim field")
def test_against_turbsims_field_of_the_same_inputs(fields: list[WindSeries]) -> None:
    theirs = WindSeries.from_turbsim(BTS)
    ref = _series(theirs, 0.0, 0.0).std(axis=0)
    ours = np.array([_series(w, 0.0, 0.0).std(axis=0) for w in fields]).mean(axis=0)
    # One TurbSim seed against four of turbo's: within a record's sampling spread.
    np.testing.assert_allclose(ours, ref, rtol=0.08)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"points": 12}, "points"),
        ({"points": 41}, "points"),
        ({"points": 25, "duration_s": 36_000.0}, "grid values"),
        ({"width_m": 200.0}, "width_m"),
        ({"mean_m_s": float("nan")}, "mean_m_s"),
        ({"shear_exp": 2.0}, "shear_exp"),
    ],
)
def test_bad_fields_name_the_argument(kwargs: dict[str, float], name: str) -> None:
    with pytest.raises(OutOfRangeError, match=name):
        WindSeries.iec_field(**{"mean_m_s": 10.0, "duration_s": 60.0, **kwargs})  # type: ignore[arg-type]
