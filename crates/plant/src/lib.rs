//! The wind-turbine plant of turbo: NREL 5-MW drivetrain and actuators, aerodynamics from a
//! `turbo-bem` surface or full BEM, turbulent wind, measurement filters, rewards, and batched
//! environments. SI units, radians.

pub mod actuator;
pub mod error;
pub mod filter;
pub mod params;
pub mod wind;

pub use error::{PlantError, Result};
pub use params::TurbineParams;
