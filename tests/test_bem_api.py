"""The Python face of the BEM core: shapes, consistency between entry points, file formats."""

from __future__ import annotations

import pathlib

import numpy as np
import polars as pl
import pytest
from conftest import DATA
from turbo.bem import Airfoil, CpSurface, Rotor

OMEGA_OPT = 7.55 * 10.5 / 63.0


def test_issue_api_shape(rotor: Rotor, tmp_path: pathlib.Path) -> None:
    op = rotor.evaluate(wind_speed_m_s=10.5, rotor_speed_rad_s=1.2583, pitch_deg=0.0)
    assert op.aero_power_w == pytest.approx(op.torque_nm * 1.2583)
    assert op.cp == pytest.approx(op.aero_power_w / (0.5 * 1.225 * np.pi * 63.0**2 * 10.5**3))
    assert op.cp == pytest.approx(op.cq * 1.2583 * 63.0 / 10.5)
    assert isinstance(op.nodes, pl.DataFrame)
    assert op.nodes.columns[:3] == ["r_m", "alpha_deg", "phi_deg"]
    assert op.nodes is op.nodes  # built once
    surf = rotor.surface(tsr=np.arange(2, 14.01, 0.5), pitch_deg=np.arange(-2, 24.01, 1.0))
    assert surf.cp.shape == surf.ct.shape == surf.cq.shape == (25, 27)
    path = tmp_path / "cp.txt"
    surf.save(path)
    back = CpSurface.load(path)
    assert np.allclose(back.cp, surf.cp, atol=1e-8) and np.allclose(back.cq, surf.cq, atol=1e-8)
    assert np.allclose(back.tsr, surf.tsr) and np.allclose(back.pitch_deg, surf.pitch_deg)
    assert back.notes and "tip_loss=true" in back.notes[0]
    t = np.array([2.0, 7.5, 14.0])
    p = np.array([-2.0, 0.0, 24.0])
    assert np.allclose(surf.cp_at(t, p), [surf.cp[0, 0], surf.cp[11, 2], surf.cp[-1, -1]])


def test_nodes_integrate_to_rotor_totals(rotor: Rotor) -> None:
    op = rotor.evaluate(10.5, OMEGA_OPT, 0.0)
    n = op.nodes
    r = np.concatenate([[rotor.hub_radius], n["r_m"].to_numpy(), [rotor.tip_radius]])
    np_ = np.concatenate([[0.0], n["np_n_m"].to_numpy(), [0.0]])
    tp = np.concatenate([[0.0], n["tp_n_m"].to_numpy(), [0.0]])
    assert 3 * np.trapezoid(np_, r) == pytest.approx(op.thrust_n, rel=1e-12)
    assert 3 * np.trapezoid(tp * r, r) == pytest.approx(op.torque_nm, rel=1e-12)
    assert np.trapezoid(np_ * (r - rotor.hub_radius), r) == pytest.approx(op.flap_moment_nm, rel=1e-12)


def test_evaluate_many_equals_evaluate(rotor: Rotor) -> None:
    u = np.array([5.0, 10.5, 17.0])
    w = np.array([0.6, 1.2, 1.26])
    p = np.array([0.0, 2.0, 14.0])
    many = rotor.evaluate_many(u, w, p)
    for i in range(3):
        op = rotor.evaluate(u[i], w[i], p[i])
        assert (
            many["aero_power_w"][i] == op.aero_power_w
            and many["thrust_n"][i] == op.thrust_n
            and many["cq"][i] == op.cq
        )


def test_surface_equals_pointwise_evaluation(rotor: Rotor) -> None:
    surf = rotor.surface(np.array([4.0, 9.0]), np.array([0.0, 5.0]), wind_speed_m_s=8.0)
    for i, tsr in enumerate([4.0, 9.0]):
        for j, pitch in enumerate([0.0, 5.0]):
            op = rotor.evaluate(8.0, tsr * 8.0 / rotor.radius, pitch)
            assert surf.cp[i, j] == op.cp and surf.ct[i, j] == op.ct


def test_blades_around_the_rotor_sum_to_the_rotor() -> None:
    rotor = Rotor.nrel5mw(tilt_deg=5.0, shear_exp=0.2, n_sectors=3)
    op = rotor.evaluate(10.5, OMEGA_OPT, 0.0)
    blades = [rotor.blade_loads(10.5, OMEGA_OPT, 0.0, az) for az in (0.0, 120.0, 240.0)]
    # evaluate() starts each sector's root search from the previous sector; blade_loads() starts
    # cold. The roots agree to the solver tolerance (2e-12 rad), the loads to about 1e-9.
    assert sum(b.thrust_n for b in blades) == pytest.approx(op.thrust_n, rel=1e-8)
    assert sum(b.torque_nm for b in blades) == pytest.approx(op.torque_nm, rel=1e-8)
    # With shear the blade pointing up sees more wind and drives harder: a net in-plane force.
    f = np.array([b.hub_force_n for b in blades])
    assert np.linalg.norm(f[0, 1:]) > 1.2 * np.linalg.norm(f[1, 1:])
    assert abs(f[:, 1].sum()) > 0.1 * abs(f[0, 1])


def test_in_plane_forces_cancel_in_uniform_inflow(rotor: Rotor) -> None:
    # The seed's rotor-total Fy, Fz are ~0 for this reason; one blade's swing at 1P.
    f = np.array([rotor.blade_loads(10.5, OMEGA_OPT, 0.0, az).hub_force_n for az in (30.0, 150.0, 270.0)])
    assert abs(f[:, 1:].sum(axis=0)).max() < 1e-9 * abs(f[:, 1:]).max()
    assert abs(f[:, 1:]).max() > 0.1 * f[0, 0]


def test_hub_frame_of_one_blade() -> None:
    rotor = Rotor.nrel5mw()
    up = rotor.blade_loads(10.5, OMEGA_OPT, 0.0, 0.0)
    side = rotor.blade_loads(10.5, OMEGA_OPT, 0.0, 90.0)
    fx, fy, fz = up.hub_force_n
    assert fx == pytest.approx(up.thrust_n)
    # Pointing up, the blade moves along -y: its driving force is along -y.
    assert fy < 0 and abs(fz) < 1e-9 * abs(fy)
    # A quarter turn later it points along -y and moves along -z.
    assert side.hub_force_n[2] == pytest.approx(fy, rel=1e-12)
    assert np.allclose(up.nodes["np_n_m"].to_numpy(), side.nodes["np_n_m"].to_numpy())


def test_options_round_trip() -> None:
    rotor = Rotor.nrel5mw(precone_deg=2.5, n_sectors=4)
    assert rotor.options["precone_deg"] == pytest.approx(2.5)
    assert rotor.radius == pytest.approx(63.0 * np.cos(np.radians(2.5)))
    assert rotor.n_sectors == 4
    assert Rotor.nrel5mw(tilt_deg=5.0).n_sectors == 8  # CCBlade's default when not axisymmetric
    other = rotor.with_options(tip_loss=False)
    assert other.options["tip_loss"] is False and other.options["precone_deg"] == pytest.approx(2.5)
    assert rotor.evaluate(10.5, 1.2, 0.0).cp != other.evaluate(10.5, 1.2, 0.0).cp


def test_polar_fit_modes_differ_as_documented() -> None:
    # refs README: an interpolating fit moves Cp_max from 0.478 to about 0.485.
    tsr, pitch = np.arange(6.0, 9.01, 0.5), np.array([-1.0, 0.0, 1.0])
    smooth = Rotor.nrel5mw().surface(tsr, pitch).cp_max[0]
    cubic = Rotor.nrel5mw(polar_fit="cubic").surface(tsr, pitch).cp_max[0]
    assert smooth == pytest.approx(0.478, abs=5e-4)
    assert cubic == pytest.approx(0.485, abs=3e-3)


def test_custom_rotor_from_arrays() -> None:
    af = Airfoil.from_table(
        np.array([-180.0, -10, 0, 10, 180]),
        np.array([0.0, -0.9, 0.2, 1.2, 0.0]),
        np.array([0.02, 0.02, 0.01, 0.02, 0.02]),
        polar_fit="linear",
    )
    r = np.linspace(2.0, 19.0, 12)
    rotor = Rotor(
        r, np.full(12, 1.0), np.linspace(10, 0, 12), [af], [0] * 12, hub_radius=1.0, tip_radius=20.0
    )
    op = rotor.evaluate(8.0, 7.0 * 8.0 / 20.0, 0.0)
    assert 0 < op.cp < 16 / 27


def test_aerodyn_blade_file_reproduces_shipped_rotor() -> None:
    names = [
        "Cylinder1",
        "Cylinder1",
        "Cylinder2",
        "DU40_A17",
        "DU35_A17",
        "DU30_A17",
        "DU25_A17",
        "DU21_A17",
        "NACA64_A17",
    ]
    airfoil_dir = pathlib.Path(__file__).parents[1] / "crates" / "bem" / "data" / "nrel5mw" / "airfoils"
    files = [airfoil_dir / f"{n}.csv" for n in names[1:]]
    rotor = Rotor.from_aerodyn(DATA / "NRELOffshrBsline5MW_AeroDyn_blade.dat", files, hub_radius=1.5)
    # AeroDyn 15 nodes are element ends, not centres: the rotor is a different discretisation.
    # The file's last node is at BlSpn = 61.4999 m; the nodes on the hub and tip are dropped.
    assert rotor.tip_radius == pytest.approx(63.0, abs=1e-3) and len(rotor.r) == 17
    op = rotor.evaluate(10.5, OMEGA_OPT, 0.0)
    assert op.cp == pytest.approx(0.478, abs=0.01)


def test_reads_rosco_performance_file() -> None:
    surf = CpSurface.load(DATA / "rosco_Cp_Ct_Cq.NREL5MW.txt")
    assert surf.cp.shape == (26, 36)
    assert surf.pitch_deg[0] == -5.0 and surf.tsr[-1] == 14.5 and surf.wind_speed_m_s == 11.4
    lines = (DATA / "rosco_Cp_Ct_Cq.NREL5MW.txt").read_text().splitlines()
    first_cp_row = np.array(lines[lines.index("# Power coefficient") + 2].split(), dtype=float)
    assert np.array_equal(surf.cp[0], first_cp_row)
    cq_rows = lines[lines.index("# Torque coefficient") + 2 :][:26]
    assert np.array_equal(surf.cq, np.array([r.split() for r in cq_rows], dtype=float))


def rosco_style_load(path: pathlib.Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The keyword scan of rosco.toolbox.utilities.load_from_txt (re-stated for the test)."""
    pitch = tsr = cp = None
    with open(path) as f:
        for line in f:
            if "Pitch angle" in line:
                pitch = np.array(f.readline().split(), dtype=float)
            if "TSR" in line:
                tsr = np.array(f.readline().split(), dtype=float)
            if "Power" in line:
                f.readline()
                assert tsr is not None
                cp = np.array([f.readline().split() for _ in tsr], dtype=float)
    assert pitch is not None and tsr is not None and cp is not None
    return pitch, tsr, cp


def test_saved_surface_reads_like_rosco(rotor: Rotor, tmp_path: pathlib.Path) -> None:
    surf = rotor.surface(np.arange(3.0, 12.0, 1.0), np.arange(0.0, 10.0, 2.0))
    path = tmp_path / "Cp_Ct_Cq.test.txt"
    surf.save(path)
    pitch, tsr, cp = rosco_style_load(path)
    assert np.allclose(pitch, surf.pitch_deg) and np.allclose(tsr, surf.tsr)
    assert np.allclose(cp, surf.cp, atol=1e-8)
