"""Bad input raises a turbo exception that names the problem; nothing panics."""

from __future__ import annotations

import numpy as np
import pytest
from turbo import errors
from turbo.bem import Airfoil, CpSurface, Rotor


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        (
            dict(wind_speed_m_s=0.0, rotor_speed_rad_s=1.0),
            errors.OutOfRangeError,
            "wind_speed_m_s = 0 is out of range",
        ),
        (dict(wind_speed_m_s=-3.0, rotor_speed_rad_s=1.0), errors.OutOfRangeError, "wind_speed"),
        (
            dict(wind_speed_m_s=float("nan"), rotor_speed_rad_s=1.0),
            errors.NonFiniteError,
            "wind_speed_m_s must be finite",
        ),
        (
            dict(wind_speed_m_s=10.0, rotor_speed_rad_s=float("inf")),
            errors.NonFiniteError,
            "rotor_speed_rad_s must be finite",
        ),
        (dict(wind_speed_m_s=10.0, rotor_speed_rad_s=-1.0), errors.OutOfRangeError, "rotor_speed"),
        (
            dict(wind_speed_m_s=10.0, rotor_speed_rad_s=1.0, pitch_deg=float("nan")),
            errors.NonFiniteError,
            "pitch",
        ),
    ],
)
def test_bad_operating_points(
    rotor: Rotor, kwargs: dict[str, float], exc: type[Exception], match: str
) -> None:
    with pytest.raises(exc, match=match):
        rotor.evaluate(**kwargs)
    assert issubclass(exc, errors.TurboError) and issubclass(exc, ValueError)


def test_bad_batch(rotor: Rotor) -> None:
    with pytest.raises(errors.ShapeError, match="rotor_speed_rad_s length vs wind_speed_m_s"):
        rotor.evaluate_many(np.ones(3) * 10, np.ones(2), np.zeros(3))
    with pytest.raises(errors.NonFiniteError):
        rotor.evaluate_many(np.array([10.0, np.nan]), np.ones(2), np.zeros(2))
    # Views and other real dtypes are copied to contiguous float64 (issue 13); complex is refused.
    want = rotor.evaluate_many(np.full(3, 10.0), np.ones(3), np.zeros(3))
    for u in (np.full(6, 10.0)[::2], np.full(3, 10, dtype=np.int32), np.full(3, 10.0, dtype=np.float32)):
        got = rotor.evaluate_many(u, np.ones(3), np.zeros(3))  # type: ignore[arg-type]
        np.testing.assert_array_equal(got["cp"], want["cp"])
    with pytest.raises(errors.ArgumentError, match="^wind_speed_m_s: .*complex") as caught:
        rotor.evaluate_many(np.ones(3, dtype=complex), np.ones(3), np.zeros(3))  # type: ignore[arg-type]
    assert isinstance(caught.value, TypeError)


def test_bad_surfaces(rotor: Rotor) -> None:
    with pytest.raises(errors.OutOfRangeError, match="strictly increasing"):
        rotor.surface(np.array([3.0, 2.0]), np.array([0.0, 1.0]))
    with pytest.raises(errors.ShapeError, match="at least 2"):
        rotor.surface(np.array([3.0]), np.array([0.0, 1.0]))
    with pytest.raises(errors.OutOfRangeError, match="wind_speed"):
        rotor.surface(np.array([2.0, 3.0]), np.array([0.0, 1.0]), wind_speed_m_s=0.0)
    surf = rotor.surface(np.array([2.0, 3.0]), np.array([0.0, 1.0]))
    with pytest.raises(errors.ShapeError, match="shapes must match"):
        surf.cp_at(np.ones(3), np.ones(2))
    with pytest.raises(errors.NonFiniteError):
        surf.cp_at(np.nan, 0.0)
    with pytest.raises(errors.ShapeError, match="cp rows"):
        CpSurface(
            np.array([1.0, 2.0]), np.array([0.0, 1.0]), np.zeros((3, 2)), np.zeros((2, 2)), np.zeros((2, 2))
        )


def test_bad_geometry() -> None:
    af = Airfoil.from_table(np.array([-180.0, 0.0, 180.0]), np.zeros(3), np.full(3, 0.01))
    r = np.array([2.0, 5.0, 9.0])
    ones = np.ones(3)
    with pytest.raises(errors.GeometryError, match="station 2 at r = 9 m lies outside"):
        Rotor(r, ones, ones, [af], [0, 0, 0], hub_radius=1.0, tip_radius=8.0)
    with pytest.raises(errors.GeometryError, match="station 0 at r = 0.5 m"):
        Rotor(np.array([0.5, 5.0, 7.0]), ones, ones, [af], [0, 0, 0], hub_radius=1.0, tip_radius=8.0)
    with pytest.raises(errors.GeometryError, match="must increase"):
        Rotor(np.array([2.0, 5.0, 4.0]), ones, ones, [af], [0, 0, 0], hub_radius=1.0, tip_radius=8.0)
    with pytest.raises(errors.GeometryError, match="uses airfoil 3"):
        Rotor(r[:2], ones[:2], ones[:2], [af], [0, 3], hub_radius=1.0, tip_radius=10.0)
    with pytest.raises(errors.ShapeError, match="chord length vs r"):
        Rotor(r, ones[:2], ones, [af], [0, 0, 0], hub_radius=1.0, tip_radius=10.0)
    with pytest.raises(errors.OutOfRangeError, match="tip_radius"):
        Rotor(r, ones, ones, [af], [0, 0, 0], hub_radius=1.0, tip_radius=0.5)
    with pytest.raises(errors.GeometryError, match="chords must be > 0"):
        Rotor(r, np.array([1.0, 0.0, 1.0]), ones, [af], [0, 0, 0], hub_radius=1.0, tip_radius=10.0)


def test_bad_options() -> None:
    with pytest.raises(errors.ConfigError, match='unknown BEM option "tiploss"'):
        Rotor.nrel5mw(tiploss=False)
    with pytest.raises(errors.ConfigError, match="polar_fit"):
        Rotor.nrel5mw(polar_fit="akima")
    with pytest.raises(errors.ConfigError, match="tip_loss must be True or False"):
        Rotor.nrel5mw(tip_loss="yes")
    with pytest.raises(errors.OutOfRangeError, match="precone"):
        Rotor.nrel5mw(precone_deg=90.0)
    with pytest.raises(errors.OutOfRangeError, match="n_sectors"):
        Rotor.nrel5mw(n_sectors=0)
    with pytest.raises(errors.ConfigError, match="n_sectors must be >= 1"):
        Rotor.nrel5mw(n_sectors=-2)
    with pytest.raises(errors.OutOfRangeError, match="hub_height_m"):
        Rotor.nrel5mw(shear_exp=0.2, hub_height_m=40.0)
    with pytest.raises(errors.NonFiniteError, match="yaw"):
        Rotor.nrel5mw(yaw_deg=float("nan"))
    with pytest.raises(errors.OutOfRangeError, match="air_density_kg_m3"):
        Rotor.nrel5mw(air_density_kg_m3=-1.0)


def test_malformed_surface_file(tmp_path: pytest.TempPathFactory) -> None:
    path = tmp_path / "cp.txt"  # type: ignore[operator]
    path.write_text(
        "# Pitch angle vector\n0 1\n# TSR vector\n2 3\n# Wind speed vector\n10\n# Power coefficient\n\n0.1 0.2\n0.3\n"
    )
    with pytest.raises(errors.ParseError, match=r"cp\.txt:10: Power row has 1 values"):
        CpSurface.load(path)
    with pytest.raises(errors.TurboFileError):
        CpSurface.load(tmp_path / "missing.txt")  # type: ignore[operator]


def test_every_error_is_a_turbo_error() -> None:
    names = [n for n in errors.__all__ if not issubclass(getattr(errors, n), Warning)]
    assert names != errors.__all__ and "StaleLockWarning" not in names
    for name in names:
        assert issubclass(getattr(errors, name), errors.TurboError), name
