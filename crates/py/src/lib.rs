//! `turbo._core`: thin bindings over the turbo crates. Every body converts its arguments, calls
//! the core and converts the result back; batched calls release the GIL through [`run`].

mod bem;
mod errors;

use pyo3::prelude::*;

use crate::errors::CoreError;

/// Releases the GIL, runs the core closure and maps its error, in one call.
pub(crate) fn run<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> turbo_bem::Result<T> + Send,
) -> PyResult<T> {
    py.detach(f).map_err(|e| CoreError(e).into())
}

/// Maps a core result without releasing the GIL (for calls too short to be worth it).
pub(crate) fn core<T>(r: turbo_bem::Result<T>) -> PyResult<T> {
    r.map_err(|e| CoreError(e).into())
}

#[pymodule]
mod _core {
    #[pymodule_export]
    use crate::bem::{Airfoil, BladeLoads, CpSurface, OperatingPoint, Rotor};

    #[pymodule_init]
    fn init(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        use pyo3::types::PyModuleMethods;
        m.add("__version__", env!("CARGO_PKG_VERSION"))
    }
}
