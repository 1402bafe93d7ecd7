//! `turbo._core`: thin bindings over the turbo crates. Every body converts its arguments, calls
//! the core and converts the result back; batched calls release the GIL through
//! [`boundary::run`].

mod bem;
mod boundary;
mod controllers;
mod errors;
mod plant;

use pyo3::prelude::*;

#[pymodule]
mod _core {
    #[pymodule_export]
    use crate::bem::{Airfoil, BladeLoads, CpSurface, OperatingPoint, Rotor};
    #[pymodule_export]
    use crate::controllers::NativePolicy;
    #[pymodule_export]
    use crate::plant::{
        butter_lowpass, lowpass, rollout, summarise_episode, BatchEnv, EnvSpec, TurbineParams,
        WindSeries,
    };

    #[pymodule_init]
    fn init(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        use pyo3::types::PyModuleMethods;
        m.add("__version__", env!("CARGO_PKG_VERSION"))
    }
}
