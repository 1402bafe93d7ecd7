//! Maps the core errors (`turbo-bem`, `turbo-plant`) onto the Python exception classes of
//! `turbo.errors`, one class per failure.
//!
//! The classes are defined in Python, so that each can also subclass the matching builtin
//! (`ValueError`, `OSError`, `ArithmeticError`); `import_exception!` binds them here.

use pyo3::{import_exception, PyErr};
use turbo_bem::BemError;
use turbo_plant::PlantError;

import_exception!(turbo.errors, TurboError);
import_exception!(turbo.errors, NonFiniteError);
import_exception!(turbo.errors, OutOfRangeError);
import_exception!(turbo.errors, ShapeError);
import_exception!(turbo.errors, GeometryError);
import_exception!(turbo.errors, PolarError);
import_exception!(turbo.errors, ParseError);
import_exception!(turbo.errors, TurboFileError);
import_exception!(turbo.errors, ConvergenceError);
import_exception!(turbo.errors, ConfigError);
import_exception!(turbo.errors, WindFileError);
import_exception!(turbo.errors, InternalError);
import_exception!(turbo.errors, ArgumentError);

/// A core error on its way to Python.
pub enum CoreError {
    Bem(BemError),
    Plant(PlantError),
}

impl From<BemError> for CoreError {
    fn from(e: BemError) -> Self {
        Self::Bem(e)
    }
}

impl From<PlantError> for CoreError {
    fn from(e: PlantError) -> Self {
        match e {
            PlantError::Bem(b) => Self::Bem(b),
            other => Self::Plant(other),
        }
    }
}

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> Self {
        match e {
            CoreError::Bem(b) => bem_error(b),
            CoreError::Plant(p) => plant_error(p),
        }
    }
}

fn plant_error(e: PlantError) -> PyErr {
    let msg = e.to_string();
    plant_class(&e, msg)
}

/// The class of `e` with message `msg`; a located error takes its source's class.
fn plant_class(e: &PlantError, msg: String) -> PyErr {
    match e {
        PlantError::NonFinite { .. } => NonFiniteError::new_err(msg),
        PlantError::OutOfRange { .. } => OutOfRangeError::new_err(msg),
        PlantError::ShapeMismatch { .. } => ShapeError::new_err(msg),
        PlantError::Config { .. } | PlantError::Unsupported(_) => ConfigError::new_err(msg),
        PlantError::WindFile { .. } => WindFileError::new_err(msg),
        PlantError::Io { .. } => TurboFileError::new_err(msg),
        PlantError::InFile { source, .. } => plant_class(source, msg),
        PlantError::Bem(b) => bem_class(b, msg),
        #[allow(unreachable_patterns)]
        _ => TurboError::new_err(msg),
    }
}

fn bem_error(e: BemError) -> PyErr {
    let msg = e.to_string();
    bem_class(&e, msg)
}

fn bem_class(e: &BemError, msg: String) -> PyErr {
    match e {
        BemError::NonFinite { .. } => NonFiniteError::new_err(msg),
        BemError::OutOfRange { .. } => OutOfRangeError::new_err(msg),
        BemError::ShapeMismatch { .. } => ShapeError::new_err(msg),
        BemError::Geometry(_) => GeometryError::new_err(msg),
        BemError::PolarTooShort { .. }
        | BemError::PolarOutOfRange { .. }
        | BemError::PolarUnsorted { .. }
        | BemError::PolarNonFinite { .. }
        | BemError::PolarFit { .. } => PolarError::new_err(msg),
        BemError::Parse { .. } => ParseError::new_err(msg),
        BemError::Io { .. } => TurboFileError::new_err(msg),
        BemError::Convergence { .. } => ConvergenceError::new_err(msg),
        BemError::InFile { source, .. } => bem_class(source, msg),
        // `BemError` is non-exhaustive: a variant added later still reaches Python as a TurboError.
        #[allow(unreachable_patterns)]
        _ => TurboError::new_err(msg),
    }
}

/// An error raised for bad arguments that never reach the core (unknown option names, ...).
pub fn config_error(msg: impl Into<String>) -> PyErr {
    ConfigError::new_err(msg.into())
}

/// Arrays that cannot be read as they are (non-contiguous views, ...).
pub fn shape_error(msg: impl Into<String>) -> PyErr {
    ShapeError::new_err(msg.into())
}

/// Inputs from Python that hold NaN or infinity where a finite value is needed.
pub fn non_finite_error(msg: impl Into<String>) -> PyErr {
    NonFiniteError::new_err(msg.into())
}

/// A panic in the core: a bug in turbo, reported with its message.
pub fn internal_error(payload: &(dyn std::any::Any + Send)) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".to_owned());
    InternalError::new_err(format!(
        "internal error (a bug in turbo, please report it): {what}"
    ))
}

/// An argument of the wrong type or dtype (`turbo.errors.ArgumentError`).
pub fn argument_error(msg: impl Into<String>) -> PyErr {
    ArgumentError::new_err(msg.into())
}

/// An argument outside its range, found while it is converted (a negative count, ...).
pub fn out_of_range_error(msg: impl Into<String>) -> PyErr {
    OutOfRangeError::new_err(msg.into())
}
