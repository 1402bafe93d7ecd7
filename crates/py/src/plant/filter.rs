//! The Butterworth low-pass filter (`turbo_plant::filter`): its sections and a causal filter.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use turbo_plant::filter::{Sos, SosState};

use crate::boundary::core;
use crate::errors::shape_error;

/// Butterworth low-pass second-order sections in SciPy's array layout `(n, 6)` (SciPy's transfer
/// function; the sections pair poles and zeros in another order):
/// `[b0, b1, b2, 1, a1, a2]`.
#[pyfunction]
#[pyo3(signature = (order = 5, cutoff_hz = 0.25, fs_hz = 40.0))]
pub fn butter_lowpass(
    py: Python<'_>,
    order: usize,
    cutoff_hz: f64,
    fs_hz: f64,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let sos = core(Sos::butter_lowpass(order, cutoff_hz, fs_hz))?;
    let flat: Vec<f64> = sos
        .sections()
        .iter()
        .flat_map(|s| [s[0], s[1], s[2], 1.0, s[3], s[4]])
        .collect();
    flat.into_pyarray(py).reshape([sos.sections().len(), 6])
}

/// Filters `x` causally with the Butterworth low-pass; `steady=True` starts from the steady
/// state of the first sample (SciPy's `sosfilt_zi * x[0]`), else from zero.
#[pyfunction]
#[pyo3(signature = (x, *, order = 5, cutoff_hz = 0.25, fs_hz = 40.0, steady = false))]
pub fn lowpass<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    order: usize,
    cutoff_hz: f64,
    fs_hz: f64,
    steady: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let sos = core(Sos::butter_lowpass(order, cutoff_hz, fs_hz))?;
    let x = x
        .as_slice()
        .map_err(|_| shape_error("x must be a contiguous 1-D float64 array"))?;
    let mut st = match (steady, x.first()) {
        (true, Some(&x0)) => SosState::steady(&sos, x0),
        _ => SosState::zeros(&sos),
    };
    Ok(x.iter()
        .map(|&v| st.step(&sos, v))
        .collect::<Vec<_>>()
        .into_pyarray(py))
}
