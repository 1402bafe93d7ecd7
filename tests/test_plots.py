"""Figures: what each draws (labels, series, no NaN in the plotted data), that it writes a readable
PNG, the Pareto mask and the steady power curve."""

from __future__ import annotations

import pathlib

import numpy as np
import polars as pl
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.image import imread
from matplotlib.lines import Line2D
from turbo import errors, plots
from turbo.analysis.steady_state import steady_state
from turbo.bem import CpSurface, Rotor
from turbo.plant import EnvSpec, rollout

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


RATED = 1.2671
TRIP = 1.2 * RATED


def assert_png(path: pathlib.Path) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 5_000
    image = imread(path)
    assert image.ndim == 3 and image.shape[2] in (3, 4)
    assert image.shape[0] > 200 and image.shape[1] > 200
    assert float(np.ptp(image[..., :3])) > 0.1  # not a blank canvas


def data_lines(ax: Axes) -> list[Line2D]:
    """The axes' lines that carry data (not the horizontal reference lines axhline draws)."""
    return [ln for ln in ax.get_lines() if not ln.get_label().startswith("_") and len(ln.get_xdata()) > 2]


def labels(ax: Axes) -> list[str]:
    return [str(ln.get_label()) for ln in ax.get_lines() if not str(ln.get_label()).startswith("_")]


def assert_all_finite(fig: Figure) -> None:
    """Nothing plotted is NaN or inf: lines, scatter offsets and bars."""
    for ax in fig.axes:
        for ln in ax.get_lines():
            xy = np.asarray(ln.get_xydata(), dtype=np.float64)
            assert np.all(np.isfinite(xy)), (
                f"non-finite data in line {ln.get_label()!r} of {ax.get_ylabel()!r}"
            )
        for c in ax.collections:
            off = np.asarray(c.get_offsets(), dtype=np.float64)
            assert np.all(np.isfinite(off)), f"non-finite offsets in {ax.get_ylabel()!r}"
        for patch in ax.patches:
            assert np.isfinite(patch.get_height()) if hasattr(patch, "get_height") else True


def synthetic_log(name: str, *, steps: int = 400, speed: float = 1.2, thrust: bool = True) -> pl.DataFrame:
    """One episode's step log with the evaluation logs' columns (no native module needed)."""
    t = np.arange(steps) * 0.025
    wind = 10.5 + np.sin(0.2 * t)
    return pl.DataFrame(
        {
            "controller": [name] * steps,
            "time": t,
            "wind": wind,
            "wind_filtered": 10.5 + 0.9 * np.sin(0.2 * t - 0.3),
            "rotor_speed": speed + 0.05 * np.sin(0.3 * t),
            "pitch": np.radians(2.0 + np.sin(0.1 * t)),
            "torque": 4.0e4 + 1e3 * np.cos(0.2 * t),
            "power": 4.0e6 + 2e5 * np.sin(0.2 * t),
            "thrust": 3.0e5 + 1e4 * np.sin(0.2 * t) if thrust else np.full(steps, np.nan),
            "pitch_rate": np.gradient(np.radians(2.0 + np.sin(0.1 * t)), 0.025),
            "torque_rate": np.gradient(4.0e4 + 1e3 * np.cos(0.2 * t), 0.025),
        }
    )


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
        curve = steady_state(source, u)
        assert curve["region"].to_list() == ["2", at_10_5, "2.5", "3", "3"]
        power = curve["power_w"].to_numpy()
        assert np.all(np.diff(power[:3]) > 0.0) and power[2] < 5e6
        assert power[3:] == pytest.approx([5e6, 5e6], rel=1e-6)
        assert power[1] == pytest.approx(0.944 * 4.23e6, rel=0.02)  # eta * P_aero at the seed's point
        pitch_deg = curve["pitch_deg"].to_numpy()
        assert pitch_deg[0] == 0.0 and 20.0 < pitch_deg[-1] < 26.0  # NREL 5-MW: 23.47 deg at 25 m/s
    # A surface that stops at 12 deg of pitch cannot hold rated power at 25 m/s: it says so.
    small = rotor.surface(tsr=np.arange(3.0, 12.01, 1.0), pitch_deg=np.arange(0.0, 12.01, 2.0))
    curve = steady_state(small, np.array([25.0]))
    assert curve["region"].to_list() == ["unresolved"] and np.isnan(curve["power_w"][0])


def test_power_curve_png(tmp_path: pathlib.Path, rotor: Rotor, surface: CpSurface) -> None:
    u = np.arange(3.0, 25.01, 1.0)
    path = tmp_path / "power_curve.png"
    fig = plots.power_curve(rotor, path, wind_speeds=u, mark_wind_m_s=10.5)
    assert_png(path)
    ax = fig.axes[0]
    assert "MW" in ax.get_ylabel() and "m/s" in ax.get_xlabel()
    assert "electrical power" in labels(ax) and "investigated" in labels(ax)
    assert_all_finite(fig)
    path = tmp_path / "sub" / "power_curve_surface.png"
    plots.power_curve(surface, path, wind_speeds=u, mark_wind_m_s=[8.0, 10.5])
    assert_png(path)


def test_cp_contour_png(tmp_path: pathlib.Path, surface: CpSurface) -> None:
    path = tmp_path / "cp.png"
    fig = plots.cp_contour(surface, path)
    assert_png(path)
    assert fig.axes[0].get_xlabel().startswith("tip-speed ratio")


def test_time_series_panels_and_lines(tmp_path: pathlib.Path) -> None:
    logs = {
        "NREL baseline": synthetic_log("baseline", speed=1.20),
        "PI": synthetic_log("pi", speed=1.22),
        "BO": synthetic_log("bo", speed=1.35, steps=250),  # tripped: a shorter episode
    }
    fig = plots.time_series(
        logs, tmp_path / "ts.png", rated_rotor_speed_rad_s=RATED, trip_rotor_speed_rad_s=TRIP, title="case A"
    )
    assert_png(tmp_path / "ts.png")
    axes = fig.axes
    assert [a.get_ylabel().split(" [")[0] for a in axes[:6]] == [
        "wind",
        "rotor speed $\\omega$",
        "pitch $\\beta$",
        "torque $\\tau_g$",
        "el. power $P_g$",
        "rotor thrust $F_x$",
    ]
    assert axes[5].get_xlabel() == "time $t$ [s]"
    assert labels(axes[0]) == ["true wind $u_\\infty$", "filtered $u_f$"]
    # Rotor speed: one line per controller, and the rated and trip speeds.
    assert labels(axes[1]) == ["NREL baseline", "PI", "BO", "rated", "trip (over-speed)"]
    by_label = {ln.get_label(): ln for ln in axes[1].get_lines()}
    assert by_label["rated"].get_ydata()[0] == pytest.approx(RATED)
    assert by_label["trip (over-speed)"].get_ydata()[0] == pytest.approx(TRIP)
    assert len(by_label["BO"].get_xdata()) == 250 and len(by_label["PI"].get_xdata()) == 400
    # Units: pitch in degrees, power in MW, thrust in kN.
    pitch = np.asarray(data_lines(axes[2])[0].get_ydata())
    assert 0.5 < pitch.min() and pitch.max() < 3.5
    assert 3.5 < np.asarray(data_lines(axes[4])[0].get_ydata()).mean() < 4.5
    assert 250 < np.asarray(data_lines(axes[5])[0].get_ydata()).mean() < 350
    assert_all_finite(fig)
    # A quantity that is not computed is left out, never drawn as 0.
    no_thrust = {k: v.with_columns(thrust=pl.lit(float("nan"))) for k, v in logs.items()}
    fig = plots.time_series(no_thrust, rated_rotor_speed_rad_s=RATED, trip_rotor_speed_rad_s=TRIP)
    assert data_lines(fig.axes[5]) == [] and fig.axes[5].texts[0].get_text() == "not computed"
    assert_all_finite(fig)
    with pytest.raises(errors.InputError):
        plots.time_series(
            {"x": logs["PI"].drop("thrust")}, rated_rotor_speed_rad_s=RATED, trip_rotor_speed_rad_s=TRIP
        )


@pytest.mark.parametrize("colour_by", ["actions", "positions"])
def test_state_plane_draws_trajectories_in_time_order(
    tmp_path: pathlib.Path, logs: dict[str, pl.DataFrame], colour_by: str
) -> None:
    path = tmp_path / f"state_{colour_by}.png"
    fig = plots.state_plane(logs, path, every=10, colour_by=colour_by)  # type: ignore[arg-type]
    assert_png(path)
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == 4  # two rows, baseline and PI
    for ax, name in zip(panels, ["baseline", "pi", "baseline", "pi"]):
        line = next(ln for ln in ax.get_lines() if ln.get_label() == "trajectory (time order)")
        log = logs[name]
        assert np.array_equal(line.get_xdata(), log["wind_filtered"].to_numpy())  # every step, in time order
        assert np.array_equal(line.get_ydata(), log["rotor_speed"].to_numpy())
        assert len(ax.collections[0].get_offsets()) == len(range(0, log.height, 10))
    assert panels[0].get_title() == "baseline" and panels[2].get_xlabel().startswith("filtered wind")
    assert_all_finite(fig)
    with pytest.raises(errors.InputError):
        plots.state_plane({"x": logs["baseline"].drop("pitch_rate", "pitch")}, path)


@pytest.mark.parametrize("style", ["line", "bar"])
def test_loads_per_node(tmp_path: pathlib.Path, rotor: Rotor, style: str) -> None:
    nodes = {
        "no control": rotor.evaluate(10.5, 1.6, 0.0).nodes,
        "PI": rotor.evaluate(10.5, 1.25, 0.0).nodes,
        "BO": rotor.evaluate(10.5, 1.0, 4.0).nodes,
        "DDPG": rotor.evaluate(10.5, 1.1, 2.0).nodes,
    }
    path = tmp_path / f"loads_{style}.png"
    fig = plots.loads_per_node(nodes, path, style=style)  # type: ignore[arg-type]
    assert_png(path)
    top, bottom = fig.axes
    assert top.get_ylabel() == "normal load $F_N$ [kN/m]" and "tangential" in bottom.get_ylabel()
    if style == "line":
        assert labels(top) == list(nodes)
        assert len(top.get_lines()[0].get_xdata()) == nodes["PI"].height
    else:
        assert len(top.patches) == 4 * nodes["PI"].height
    assert_all_finite(fig)


def test_learning_curves_best_so_far_and_references(tmp_path: pathlib.Path) -> None:
    rng = np.random.default_rng(0)
    rows = [
        {"agent": agent, "train_seed": seed, "episode": ep, "return": k - 100.0 / (ep + 1) + rng.normal(0, 3)}
        for k, agent in enumerate(["bo", "ddpg"])
        for seed in range(3)
        for ep in range(40)
    ]
    history = pl.DataFrame(rows)
    path = tmp_path / "learning.png"
    refs = {"PI (held-out mean)": -5.0, "NREL baseline (held-out mean)": -4.0}
    fig = plots.learning_curves(history, path, references=refs, labels={"bo": "BO", "ddpg": "DDPG"})
    assert_png(path)
    ax = fig.axes[0]
    assert labels(ax) == [
        "BO evaluations",
        "BO best so far (3 seeds)",
        "DDPG return (3 seeds)",
        "PI (held-out mean)",
        "NREL baseline (held-out mean)",
    ]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert len(lines["BO evaluations"].get_xdata()) == 120  # every raw evaluation
    best = np.asarray(lines["BO best so far (3 seeds)"].get_ydata())
    assert best.size == 40 and np.all(np.diff(best) >= 0.0)  # best-so-far never falls
    seed_best = history.filter(pl.col("agent") == "bo").group_by("train_seed").agg(pl.col("return").max())
    assert best[-1] == pytest.approx(seed_best["return"].mean())
    assert lines["PI (held-out mean)"].get_ydata()[0] == -5.0
    assert ax.get_xlabel() == "training episode [-]" and ax.get_ylabel() == "episode return [-]"
    assert_all_finite(fig)
    # NaN returns are left out.
    nan = history.with_columns(
        pl.when(pl.col("episode") == 3).then(float("nan")).otherwise(pl.col("return")).alias("return")
    )
    assert_all_finite(plots.learning_curves(nan))


def test_pareto_front_axes_points_and_labels(tmp_path: pathlib.Path) -> None:
    weights = [0.0, 0.03, 0.1, 0.3, 1.0, 3.0]
    rows = []
    for k, w in enumerate(weights):
        for seed in range(3):
            for ev in range(2):
                rows.append(
                    {
                        "controller": "bo",
                        "weight_loads": w,
                        "train_seed": seed,
                        "eval_seed": 1000 + ev,
                        "mean_power_w": (4.1 - 0.3 * k + 0.05 * seed) * 1e6,
                        "mean_abs_fx_n": (300.0 - 35.0 * k + 2.0 * seed) * 1e3,
                    }
                )
    points = pl.DataFrame(rows)
    refs = [
        ("PI", 295e3, 4.05e6),
        ("NREL baseline", 300e3, 4.1e6),
        ("seed's BO (2.8 MW, 81.8 kN)", 81.82e3, 2.8e6),
        ("seed's PI (4.05 MW, 295.2 kN)", 295.162e3, 4.05e6),
    ]
    path = tmp_path / "pareto.png"
    fig = plots.pareto_front(points, path, references=refs)
    assert_png(path)
    ax = fig.axes[0]
    assert "kN" in ax.get_xlabel() and "MW" in ax.get_ylabel()
    joined = next(ln for ln in ax.get_lines() if ln.get_label() == "BO, joined in weight order")
    x, y = np.asarray(joined.get_xdata()), np.asarray(joined.get_ydata())
    assert x.size == 6 and np.all(np.diff(x) < 0) and np.all(np.diff(y) < 0)  # weight order: 0 first
    assert x[0] == pytest.approx(302.0) and y[0] == pytest.approx(4.15)  # kN and MW, means over 3 seeds
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert [t for t in texts if t.startswith("BO, w =")] == [f"BO, w = {w:g} (3 seeds)" for w in weights]
    assert all(label in texts for label, _, _ in refs)
    seed_bo = next(ln for ln in ax.get_lines() if ln.get_label() == "seed's BO (2.8 MW, 81.8 kN)")
    assert (seed_bo.get_xdata()[0], seed_bo.get_ydata()[0]) == (pytest.approx(81.82), pytest.approx(2.8))
    # No annotation sits on the axes: every label is in the legend, which is outside the axes.
    assert len(ax.texts) == 0
    fig.canvas.draw()
    legend_box = ax.get_legend().get_window_extent()
    assert legend_box.x0 >= ax.get_window_extent().x1
    assert_all_finite(fig)
    with pytest.raises(errors.InputError):
        plots.pareto_front(points.drop("mean_abs_fx_n"), path)


def test_cp_ct_contours_draw_both_coefficients(tmp_path: pathlib.Path, surface: CpSurface) -> None:
    fig = plots.cp_ct_contours(surface, tmp_path / "cp_ct.png")
    assert_png(tmp_path / "cp_ct.png")
    ax_cp, ax_ct = fig.axes[:2]
    assert "pitch" in ax_cp.get_ylabel() and all("tip-speed ratio" in a.get_xlabel() for a in (ax_cp, ax_ct))
    colourbars = [a.get_ylabel() for a in fig.axes[2:]]
    assert colourbars == ["power coefficient $C_p$ [-]", "thrust coefficient $C_t$ [-]"]
    # The Cp optimum is marked on both panels, at the grid optimum.
    cp_max, tsr_opt, pitch_opt = surface.cp_max
    for ax in (ax_cp, ax_ct):
        (star,) = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
        assert star.get_xydata().tolist() == [[tsr_opt, pitch_opt]]
    # The Ct contour spans the surface's Ct: its filled levels cover the finite values.
    levels = ax_ct.collections[0].levels  # type: ignore[attr-defined]
    assert levels.min() <= np.nanmin(surface.ct) and levels.max() >= np.nanmax(surface.ct) - 1e-9
    assert_all_finite(fig)


def test_save_picks_the_format(tmp_path: pathlib.Path, surface: CpSurface) -> None:
    fig = plots.cp_contour(surface)
    assert plots.save(fig, tmp_path / "a.svg").read_text().count("<svg") == 1
    assert plots.save(fig, tmp_path / "b.pdf").read_bytes()[:5] == b"%PDF-"
    assert plots.save(fig, tmp_path / "c", format="pdf").read_bytes()[:5] == b"%PDF-"
    assert_png(plots.save(fig, tmp_path / "d.figure"))
    with pytest.raises(errors.InputError, match="jpg"):
        plots.save(fig, tmp_path / "e", format="jpg")  # type: ignore[arg-type]


def test_wind_psd_recovers_a_sinusoid_and_kaimal() -> None:
    dt, n = 0.05, 4096
    t = np.arange(n) * dt
    f0 = 64 / (n * dt)  # on the frequency grid
    f, p = plots.wind_psd(10.0 + 2.0 * np.sin(2 * np.pi * f0 * t), dt)
    assert f[0] > 0 and f[-1] < 0.5 / dt
    assert f[np.argmax(p)] == pytest.approx(f0)
    # Parseval: the density integrates to the variance, 2^2 / 2.
    assert np.sum(p) * (f[1] - f[0]) == pytest.approx(2.0, rel=1e-6)
    with pytest.raises(errors.InputError):
        plots.wind_psd([1.0, np.nan, 2.0, 3.0], dt)


def test_wind_record_draws_the_series_and_both_spectra(tmp_path: pathlib.Path) -> None:
    from turbo.plant import WindSeries

    series = WindSeries.kaimal(duration_s=300.0, seed=4)
    t, u = np.asarray(series.time), np.asarray(series.speed)
    reference = plots.wind_psd(u[:-1], 0.025)
    fig = plots.wind_record(t, u, tmp_path / "wind.png", reference=reference, title="seed 4")
    assert_png(tmp_path / "wind.png")
    ax_t, ax_f = fig.axes
    assert ax_t.get_ylabel() == "wind speed $u$ [m/s]" and ax_t.get_xlabel() == "time $t$ [s]"
    assert ax_f.get_xscale() == "log" and ax_f.get_yscale() == "log" and "Hz" in ax_f.get_xlabel()
    assert labels(ax_f) == ["record (Welch)", "Kaimal (IEC 61400-1)"]
    assert len(data_lines(ax_t)[0].get_xdata()) == t.size
    # The record's Welch estimate follows the reference within a factor 3 over 0.02..2 Hz.
    rec, ref = (np.asarray(ln.get_xydata()) for ln in data_lines(ax_f))
    band = (rec[:, 0] > 0.02) & (rec[:, 0] < 2.0)
    ratio = rec[band, 1] / np.interp(rec[band, 0], ref[:, 0], ref[:, 1])
    assert 1 / 3 < np.median(ratio) < 3
    assert_all_finite(fig)
    # Unevenly sampled records are resampled for the spectrum; bad shapes are refused.
    uneven = np.sort(np.random.default_rng(0).uniform(0, 60, 600))
    assert_all_finite(plots.wind_record(uneven, 10 + np.sin(uneven)))
    with pytest.raises(errors.ShapeError):
        plots.wind_record(t[:10], u[:9])


def test_episode_selects_one_wind_and_adds_the_flap_moment() -> None:
    # A surface-aerodynamics log's blade loads are zeros (NaN where a frame lacks them).
    a = synthetic_log("pi").with_columns(eval_seed=pl.lit(7), flap_moment=pl.lit(0.0))
    b = synthetic_log("bo", speed=1.3).with_columns(eval_seed=pl.lit(7), flap_moment=pl.lit(float("nan")))
    other = synthetic_log("pi").with_columns(eval_seed=pl.lit(8), flap_moment=pl.lit(0.0))
    log = pl.concat([a, b, other])
    fig = plots.episode(log, rated_rotor_speed_rad_s=RATED, trip_rotor_speed_rad_s=TRIP)
    # Surface aerodynamics compute no flap moment: six panels, thrust the only load.
    assert len(fig.axes) == 6 and fig.axes[5].get_ylabel().startswith("rotor thrust")
    assert labels(fig.axes[1])[:2] == ["pi", "bo"] and fig.texts[0].get_text() == "wind seed 7"
    assert_all_finite(fig)
    bem = log.with_columns(flap_moment=pl.Series(np.linspace(5e6, 6e6, log.height)))
    fig = plots.episode(
        bem, rated_rotor_speed_rad_s=RATED, trip_rotor_speed_rad_s=TRIP, controllers=["pi"], eval_seed=8
    )
    assert len(fig.axes) == 7 and "flap moment" in fig.axes[6].get_ylabel()
    assert labels(fig.axes[1])[0] == "pi" and len(data_lines(fig.axes[1])) == 1
    assert 5e3 < np.asarray(data_lines(fig.axes[6])[0].get_ydata()).mean() < 6e3  # kN m
    assert_all_finite(fig)
    for bad in ({"controllers": ["mpc"]}, {"eval_seed": 9}):
        with pytest.raises(errors.InputError):
            plots.episode(log, rated_rotor_speed_rad_s=RATED, trip_rotor_speed_rad_s=TRIP, **bad)  # type: ignore[arg-type]
