//! The crossing between Python and the core, shared by every binding: [`run`] releases the GIL
//! around a core call and maps its error, [`core`] maps a short call's error, [`guard`] turns a
//! panic into `turbo.errors.InternalError`, [`matrix`] reads a 2-D array as a slice.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::prelude::*;

use crate::errors::{self, CoreError};

/// Releases the GIL, runs the core closure and maps its error, in one call.
pub(crate) fn run<T: Send, E: Into<CoreError> + Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, E> + Send,
) -> PyResult<T> {
    py.detach(|| guard(f))?.map_err(|e| e.into().into())
}

/// Maps a core result without releasing the GIL (for calls too short to be worth it).
pub(crate) fn core<T, E: Into<CoreError>>(r: Result<T, E>) -> PyResult<T> {
    r.map_err(|e| e.into().into())
}

/// Runs `f`, turning a panic (a bug: the core validates its inputs) into `InternalError`
/// rather than pyo3's `PanicException`. The state `f` touched is dropped or left as it was;
/// nothing observes it half-updated, since the error ends the call.
pub(crate) fn guard<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| errors::internal_error(p.as_ref()))
}

/// A C-contiguous float64 array of shape `(rows, cols)`, read as a slice; errors name `what`.
pub(crate) fn matrix<'a>(
    what: &str,
    a: &'a numpy::PyReadonlyArray2<'_, f64>,
    rows: usize,
    cols: usize,
) -> PyResult<&'a [f64]> {
    use numpy::PyUntypedArrayMethods;
    if a.shape() != [rows, cols] {
        return Err(errors::shape_error(format!(
            "{what} must have shape ({rows}, {cols}), got {:?}",
            a.shape()
        )));
    }
    a.as_slice()
        .map_err(|_| errors::shape_error(format!("{what} must be a C-contiguous float64 array")))
}
