//! The wind-turbine plant of turbo: NREL 5-MW drivetrain and actuators, aerodynamics from a
//! `turbo-bem` surface or full BEM, turbulent wind, measurement filters, rewards, and batched
//! environments. SI units, radians.

pub mod actuator;
pub mod aero;
pub mod batch;
pub mod controller;
pub mod env;
pub mod error;
pub mod field_synthesis;
pub mod filter;
pub mod nrel5mw;
pub mod params;
pub mod plant;
pub mod reward;
pub mod rollout;
pub mod structure;
pub mod summary;
pub mod trim;
pub mod turbine;
pub mod units;
pub mod wind;

pub use error::{PlantError, Result};
pub use params::TurbineParams;
