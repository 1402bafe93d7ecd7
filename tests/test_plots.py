"""Figures: each writes a readable PNG from small inputs; the Pareto mask and the steady power curve."""

from __future__ import annotations

import pathlib

import numpy as np
import polars as pl
import pytest
from matplotlib.image import imread

from turbo import errors, plots
from turbo.bem import CpSurface, Rotor
from turbo.plant import EnvSpec, rollout

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_png(path: pathlib.Path, written: pathlib.Path) -> None:
    assert written == path
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 5_000
    image = imread(path)
    assert image.ndim == 3 and image.shape[2] in (3, 4)
    assert image.shape[0] > 200 and image.shape[1] > 200
    assert float(np.ptp(image[..., :3])) > 0.1  # not a blank canvas


@pytest.fixture(scope="module")
def surface(rotor: Rotor) -> CpSurface:
    return rotor.surface(tsr=np.arange(2.0, 14.01, 0.5), pitch_deg=np.arange(0.0, 26.01, 1.0))


@pytest.fixture(scope="module")
def logs() -> dict[str, pl.DataFrame]:
    spec = EnvSpec(case="A", episode_steps=300)
    out: dict[str, pl.DataFrame] = {}
    for name in ("baseline", "pi"):
        _, frames = rollout(spec, name, [0], log=True)
        assert frames is not None
        out[name] = frames[0]
    return out


def test_nondominated_hand_made() -> None:
    power = [1.0, 2.0, 3.0, 2.0, 0.5, 1.5, 3.0, np.nan, 2.5]
    load = [1.0, 2.0, 3.0, 3.0, 0.5, 2.5, 3.0, 0.1, np.inf]
    # (2, 3) loses to (2, 2) on load alone; (1.5, 2.5) to (2, 2) on both; the two (3, 3) are
    # duplicates and both stay; NaN and inf coordinates are never on the front.
    expected = [True, True, True, False, True, False, True, False, False]
    assert plots.nondominated(power, load).tolist() == expected
    assert plots.nondominated([], []).tolist() == []
    assert plots.nondominated([5.0], [5.0]).tolist() == [True]
    with pytest.raises(errors.ShapeError):
        plots.nondominated([1.0, 2.0], [1.0])


def test_steady_state_regions(rotor: Rotor, surface: CpSurface) -> None:
    u = np.array([5.0, 10.5, 11.0, 15.0, 25.0])
    # 10.5 m/s: the rotor's optimum (tsr 7.7) asks for more than rated rotor speed (region 2.5);
    # the surface's grid optimum (tsr 7.5) does not.
    for source, at_10_5 in ((rotor, "2.5"), (surface, "2")):
        curve = plots.steady_state(source, u)
        assert curve["region"].to_list() == ["2", at_10_5, "2.5", "3", "3"]
        power = curve["power"].to_numpy()
        assert np.all(np.diff(power[:3]) > 0.0) and power[2] < 5e6
        assert power[3:] == pytest.approx([5e6, 5e6], rel=1e-6)
        assert power[1] == pytest.approx(0.944 * 4.23e6, rel=0.02)  # eta * P_aero at the seed's point
        pitch_deg = np.degrees(curve["pitch"].to_numpy())
        assert pitch_deg[0] == 0.0 and 20.0 < pitch_deg[-1] < 26.0  # NREL 5-MW: 23.47 deg at 25 m/s
    # A surface that stops at 12 deg of pitch cannot hold rated power at 25 m/s: it says so.
    small = rotor.surface(tsr=np.arange(3.0, 12.01, 1.0), pitch_deg=np.arange(0.0, 12.01, 2.0))
    curve = plots.steady_state(small, np.array([25.0]))
    assert curve["region"].to_list() == ["unresolved"] and np.isnan(curve["power"][0])


def test_power_curve_png(tmp_path: pathlib.Path, rotor: Rotor, surface: CpSurface) -> None:
    u = np.arange(3.0, 25.01, 1.0)
    path = tmp_path / "power_curve.png"
    assert_png(path, plots.power_curve(rotor, path, wind_speeds=u, mark_wind_m_s=10.5))
    path = tmp_path / "sub" / "power_curve_surface.png"
    assert_png(path, plots.power_curve(surface, path, wind_speeds=u, mark_wind_m_s=[8.0, 10.5]))


def test_cp_contour_png(tmp_path: pathlib.Path, surface: CpSurface) -> None:
    path = tmp_path / "cp.png"
    assert_png(path, plots.cp_contour(surface, path))


@pytest.mark.parametrize("colour_by", ["actions", "positions"])
def test_state_plane_png(tmp_path: pathlib.Path, logs: dict[str, pl.DataFrame], colour_by: str) -> None:
    path = tmp_path / f"state_{colour_by}.png"
    assert_png(path, plots.state_plane(logs, path, every=10, colour_by=colour_by))  # type: ignore[arg-type]
    with pytest.raises(errors.InputError):
        plots.state_plane({"x": logs["baseline"].drop("pitch_rate", "pitch")}, path)


@pytest.mark.parametrize("style", ["line", "bar"])
def test_loads_per_node_png(tmp_path: pathlib.Path, rotor: Rotor, style: str) -> None:
    nodes = {
        "no control": rotor.evaluate(10.5, 1.6, 0.0).nodes,
        "PI": rotor.evaluate(10.5, 1.25, 0.0).nodes,
        "BO": rotor.evaluate(10.5, 1.0, 4.0).nodes,
        "DDPG": rotor.evaluate(10.5, 1.1, 2.0).nodes,
    }
    path = tmp_path / f"loads_{style}.png"
    assert_png(path, plots.loads_per_node(nodes, path, style=style))  # type: ignore[arg-type]


@pytest.mark.parametrize("band", ["minmax", "std"])
def test_learning_curves_png(tmp_path: pathlib.Path, band: str) -> None:
    rng = np.random.default_rng(0)
    rows = [
        {"agent": agent, "train_seed": seed, "episode": ep, "return": k - 100.0 / (ep + 1) + rng.normal(0, 3)}
        for k, agent in enumerate(["bo", "ddpg"])
        for seed in range(3)
        for ep in range(40)
    ]
    path = tmp_path / f"learning_{band}.png"
    assert_png(path, plots.learning_curves(pl.DataFrame(rows), path, band=band))  # type: ignore[arg-type]


def test_pareto_front_png(tmp_path: pathlib.Path) -> None:
    weights = [0.0, 0.25, 0.5, 1.0, 2.0]
    points = pl.DataFrame(
        {
            "controller": ["bo"] * 5 + ["ddpg"] * 5,
            "weight_loads": weights * 2,
            "mean_power": [4.2e6, 3.9e6, 3.5e6, 3.6e6, 2.8e6, 4.1e6, 3.7e6, 3.6e6, 3.0e6, 2.9e6],
            "load": [1.0, 0.8, 0.6, 0.7, 0.3, 1.0, 0.9, 0.7, 0.5, 0.6],
        }
    )
    path = tmp_path / "pareto.png"
    assert_png(path, plots.pareto_front(points, path, load_label="normalised loads $\\|\\tilde F\\|_1$ [-]"))
    with pytest.raises(errors.InputError):
        plots.pareto_front(points.drop("load"), path)
