//! The results of a rotor solve: `OperatingPoint` (totals and the reference blade's nodes) and
//! `BladeLoads` (one blade at one azimuth), with their node frames.

use std::sync::Arc;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;
use turbo_bem as core_bem;
use turbo_bem::{NodeState, RotorTotals};

/// Node states as a polars DataFrame, one row per station at radii `radius`.
fn nodes_frame<'py>(
    py: Python<'py>,
    radius: &[f64],
    nodes: &[NodeState],
) -> PyResult<Bound<'py, PyAny>> {
    let col = |f: fn(&NodeState) -> f64| nodes.iter().map(f).collect::<Vec<f64>>().into_pyarray(py);
    let d = PyDict::new(py);
    d.set_item("r_m", radius.to_vec().into_pyarray(py))?;
    d.set_item("alpha_deg", col(|n| n.alpha_rad.to_degrees()))?;
    d.set_item("phi_deg", col(|n| n.phi_rad.to_degrees()))?;
    d.set_item("a", col(|n| n.a))?;
    d.set_item("ap", col(|n| n.ap))?;
    d.set_item("cl", col(|n| n.cl))?;
    d.set_item("cd", col(|n| n.cd))?;
    d.set_item("w_m_s", col(|n| n.w_m_s))?;
    d.set_item("re", col(|n| n.reynolds))?;
    d.set_item("np_n_m", col(|n| n.np_n_m))?;
    d.set_item("tp_n_m", col(|n| n.tp_n_m))?;
    d.set_item("loss_factor", col(|n| n.loss_factor))?;
    d.set_item(
        "converged",
        nodes.iter().map(|n| n.converged).collect::<Vec<bool>>(),
    )?;
    py.import("polars")?.getattr("DataFrame")?.call1((d,))
}

/// The solution at one operating point: rotor totals (averaged over azimuth sectors) and the
/// reference blade's nodes at azimuth 0.
#[pyclass(module = "turbo.bem", frozen)]
pub struct OperatingPoint {
    pub(super) rotor: Arc<core_bem::Rotor>,
    pub(super) totals: RotorTotals,
    pub(super) nodes: Vec<NodeState>,
    pub(super) frame: PyOnceLock<Py<PyAny>>,
}

#[pymethods]
impl OperatingPoint {
    /// Aerodynamic (rotor) power, W: torque times rotor speed, before drivetrain losses. The
    /// plant's `power_w` is electrical.
    #[getter]
    fn aero_power_w(&self) -> f64 {
        self.totals.power_w
    }
    /// Rotor thrust, N.
    #[getter]
    fn thrust_n(&self) -> f64 {
        self.totals.thrust_n
    }
    /// Aerodynamic torque, N m.
    #[getter]
    fn torque_nm(&self) -> f64 {
        self.totals.torque_nm
    }
    #[getter]
    fn cp(&self) -> f64 {
        self.totals.cp
    }
    #[getter]
    fn ct(&self) -> f64 {
        self.totals.ct
    }
    #[getter]
    fn cq(&self) -> f64 {
        self.totals.cq
    }
    /// Blade-root flapwise moment of one blade (sector mean), N m.
    #[getter]
    fn flap_moment_nm(&self) -> f64 {
        self.totals.flap_moment_nm
    }
    /// Blade-root edgewise moment of one blade (sector mean), N m.
    #[getter]
    fn edge_moment_nm(&self) -> f64 {
        self.totals.edge_moment_nm
    }
    /// Per-node state and loads of the reference blade at azimuth 0, as a polars DataFrame
    /// (built on first access): r_m, alpha_deg, phi_deg, a, ap, cl, cd, w_m_s (relative speed),
    /// re, np_n_m and tp_n_m (normal and tangential load per length), loss_factor, converged.
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let frame = self.frame.get_or_try_init(py, || {
            let r: Vec<f64> = self.rotor.sections().iter().map(|s| s.r_m).collect();
            nodes_frame(py, &r, &self.nodes).map(Bound::unbind)
        })?;
        Ok(frame.bind(py).clone())
    }

    fn __repr__(&self) -> String {
        format!(
            "OperatingPoint(aero_power_w={:.1}, thrust_n={:.1}, cp={:.5}, ct={:.5})",
            self.totals.power_w, self.totals.thrust_n, self.totals.cp, self.totals.ct
        )
    }
}

/// One blade's loads at one azimuth.
#[pyclass(module = "turbo.bem", frozen)]
pub struct BladeLoads {
    pub(super) rotor: Arc<core_bem::Rotor>,
    pub(super) inner: core_bem::BladeLoads,
}

#[pymethods]
impl BladeLoads {
    #[getter]
    fn azimuth_deg(&self) -> f64 {
        self.inner.azimuth_rad.to_degrees()
    }
    /// The blade's force in the hub frame `(Fx, Fy, Fz)`, N: x downwind along the shaft, z up at
    /// azimuth 0, y completing a right-handed frame.
    #[getter]
    fn hub_force_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.hub_force_n.to_vec().into_pyarray(py)
    }
    /// Torque of this blade about the shaft, N m.
    #[getter]
    fn torque_nm(&self) -> f64 {
        self.inner.integrals.torque_nm
    }
    /// Axial force of this blade, N.
    #[getter]
    fn thrust_n(&self) -> f64 {
        self.inner.integrals.axial_n
    }
    /// Blade-root flapwise moment of this blade, N m.
    #[getter]
    fn flap_moment_nm(&self) -> f64 {
        self.inner.integrals.flap_moment_nm
    }
    /// Blade-root edgewise moment of this blade, N m.
    #[getter]
    fn edge_moment_nm(&self) -> f64 {
        self.inner.integrals.edge_moment_nm
    }
    /// Per-node state and loads, as in `OperatingPoint.nodes`.
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let r: Vec<f64> = self.rotor.sections().iter().map(|s| s.r_m).collect();
        nodes_frame(py, &r, &self.inner.nodes)
    }
}
