//! Blade Element Momentum aerodynamics for wind-turbine rotors.
//!
//! - [`airfoil`]: polar tables, Viterna extrapolation, linear / cubic / FITPACK-smoothing fits;
//! - [`airfoil_io`]: AeroDyn 15, AeroDyn 13 and CSV polar readers, AeroDyn 15 blade files;
//! - [`options`]: the solver options, named after CCBlade's;
//! - [`rotor`]: rotors and their BEM solution (Ning's guaranteed-convergence node solve in
//!   `solve.rs`, rotors from AeroDyn files in `rotor_io.rs`);
//! - [`surface`]: Cp/Ct/Cq surfaces, parallel over the grid, in ROSCO's text format, and the
//!   rotor's Cp optimum;
//! - [`nrel5mw`]: the NREL 5-MW rotor, shipped with the crate.
//!
//! SI units throughout, angles in radians.

pub mod airfoil;
pub mod airfoil_io;
pub mod bspline;
pub mod error;
pub mod nrel5mw;
pub mod options;
pub mod roots;
pub mod rotor;
mod rotor_io;
mod solve;
pub mod surface;

pub use airfoil::{Airfoil, PolarFit, PolarTable, Viterna};
pub use error::{BemError, Result};
pub use options::BemOptions;
pub use rotor::{
    BladeIntegrals, BladeLoads, HubMotion, NodeState, OperatingPoint, Rotor, RotorTotals, Section,
};
pub use surface::CpSurface;
