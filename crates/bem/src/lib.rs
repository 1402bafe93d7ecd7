//! Blade Element Momentum aerodynamics for wind-turbine rotors.
//!
//! - [`airfoil`]: polar tables, Viterna extrapolation, linear / cubic / FITPACK-smoothing fits;
//! - [`airfoil_io`]: AeroDyn 15, AeroDyn 13 and CSV polar readers, AeroDyn 15 blade files;
//! - [`rotor`]: Ning's guaranteed-convergence BEM with CCBlade's option set;
//! - [`surface`]: Cp/Ct/Cq surfaces, parallel over the grid, in ROSCO's text format;
//! - [`nrel5mw`]: the NREL 5-MW rotor, shipped with the crate.
//!
//! SI units throughout, angles in radians.

pub mod airfoil;
pub mod airfoil_io;
pub mod bspline;
pub mod error;
pub mod nrel5mw;
pub mod roots;
pub mod rotor;
pub mod surface;

pub use airfoil::{Airfoil, PolarFit, PolarTable, Viterna};
pub use error::{BemError, Result};
pub use rotor::{
    BemOptions, BladeIntegrals, BladeLoads, NodeState, OperatingPoint, Rotor, RotorTotals, Section,
};
pub use surface::CpSurface;
