//! `TurbineParams`: the turbine's parameters (`turbo_plant::params`).

use std::path::PathBuf;

use pyo3::prelude::*;
use turbo_plant::TurbineParams as CoreParams;

use crate::boundary::run;

/// Turbine parameters (drivetrain, generator, actuators, limits), SI units.
#[pyclass(module = "turbo.plant", frozen)]
#[derive(Clone)]
pub struct TurbineParams {
    pub(super) inner: CoreParams,
}

#[pymethods]
impl TurbineParams {
    /// The NREL 5-MW reference turbine (Jonkman et al. 2009).
    #[staticmethod]
    fn nrel5mw() -> Self {
        Self {
            inner: CoreParams::nrel5mw(),
        }
    }

    /// Loads a `.toml` or `.json` file with every field.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: run(py, || CoreParams::load(&path))?,
        })
    }

    /// The parameters as TOML text (what `load` reads).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// Inertia referred to the low-speed shaft, `J_rotor + N^2 J_gen`, kg m^2.
    #[getter]
    fn total_inertia(&self) -> f64 {
        self.inner.total_inertia_kg_m2()
    }

    #[getter]
    fn gearbox_ratio(&self) -> f64 {
        self.inner.gearbox_ratio
    }

    #[getter]
    fn generator_efficiency(&self) -> f64 {
        self.inner.generator_efficiency
    }

    #[getter]
    fn rated_power(&self) -> f64 {
        self.inner.rated_power_w
    }
}
