//! Bindings of `turbo-bem`, one file per core module: the solver options (`options`), `Airfoil`
//! (`airfoil`), `Rotor` (`rotor`), the results `OperatingPoint` and `BladeLoads` (`results`),
//! and `CpSurface` (`surface`).

use numpy::PyReadonlyArray1;
use pyo3::prelude::*;

use crate::errors::shape_error;

mod airfoil;
mod options;
mod results;
mod rotor;
mod surface;

pub use airfoil::Airfoil;
pub use results::{BladeLoads, OperatingPoint};
pub use rotor::Rotor;
pub use surface::CpSurface;

/// A contiguous 1-D float64 array, read as a slice; errors name `name`.
fn slice<'a>(name: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    a.as_slice().map_err(|_| {
        shape_error(format!(
            "{name} must be a contiguous 1-D float64 array (np.ascontiguousarray makes one)"
        ))
    })
}
