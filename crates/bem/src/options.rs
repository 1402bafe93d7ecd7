//! The BEM solver's options, named after CCBlade's, and their checks.

use std::f64::consts::PI;

use crate::error::{finite, BemError, Result};

/// Solver options, named after CCBlade's (AeroDyn's in parentheses where they differ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BemOptions {
    /// Prandtl tip loss (`TipLoss`).
    pub tip_loss: bool,
    /// Prandtl hub loss (`HubLoss`).
    pub hub_loss: bool,
    /// Tangential induction (`TanInd`).
    pub wake_rotation: bool,
    /// Drag in the induction equations (`usecd`; AeroDyn's `AIDrag`/`TIDrag`).
    pub use_cd: bool,
    /// Precone, positive tilting the blades upwind (CCBlade's sign), rad.
    pub precone_rad: f64,
    /// Shaft tilt, rad.
    pub tilt_rad: f64,
    /// Yaw misalignment, rad.
    pub yaw_rad: f64,
    /// Power-law shear exponent of the inflow about the hub height.
    pub shear_exp: f64,
    pub hub_height_m: f64,
    /// Azimuthal sectors to average over; `None` picks 1 for an axisymmetric case and 8 (CCBlade's
    /// default) otherwise. An explicit value is always used as given.
    pub n_sectors: Option<usize>,
    pub air_density_kg_m3: f64,
    pub dynamic_viscosity_pa_s: f64,
}

impl Default for BemOptions {
    fn default() -> Self {
        Self {
            tip_loss: true,
            hub_loss: true,
            wake_rotation: true,
            use_cd: true,
            precone_rad: 0.0,
            tilt_rad: 0.0,
            yaw_rad: 0.0,
            shear_exp: 0.0,
            hub_height_m: crate::nrel5mw::HUB_HEIGHT_M,
            n_sectors: None,
            air_density_kg_m3: 1.225,
            dynamic_viscosity_pa_s: 1.81206e-5,
        }
    }
}

impl BemOptions {
    /// True when nothing varies with azimuth (no tilt, yaw or shear).
    pub fn is_axisymmetric(&self) -> bool {
        self.tilt_rad == 0.0 && self.yaw_rad == 0.0 && self.shear_exp == 0.0
    }

    /// The sector count actually used.
    pub fn sectors(&self) -> usize {
        self.n_sectors
            .unwrap_or(if self.is_axisymmetric() { 1 } else { 8 })
    }

    pub(crate) fn validate(&self, tip_radius_m: f64) -> Result<()> {
        let quarter = PI / 2.0;
        for (name, v) in [
            ("precone", self.precone_rad),
            ("tilt", self.tilt_rad),
            ("yaw", self.yaw_rad),
        ] {
            finite(name, v)?;
            if v.abs() >= quarter {
                return Err(BemError::OutOfRange {
                    name,
                    value: v.to_degrees(),
                    expected: "strictly between -90 and 90 deg",
                });
            }
        }
        finite("shear_exp", self.shear_exp)?;
        finite("hub_height_m", self.hub_height_m)?;
        if self.shear_exp != 0.0 && self.hub_height_m <= tip_radius_m {
            return Err(BemError::OutOfRange {
                name: "hub_height_m",
                value: self.hub_height_m,
                expected: "above the tip radius when shear is on (the lowest blade tip must stay above ground)",
            });
        }
        if self.n_sectors == Some(0) {
            return Err(BemError::OutOfRange {
                name: "n_sectors",
                value: 0.0,
                expected: ">= 1",
            });
        }
        for (name, v) in [
            ("air_density_kg_m3", self.air_density_kg_m3),
            ("dynamic_viscosity_pa_s", self.dynamic_viscosity_pa_s),
        ] {
            if !(finite(name, v)? > 0.0) {
                return Err(BemError::OutOfRange {
                    name,
                    value: v,
                    expected: "> 0",
                });
            }
        }
        Ok(())
    }
}
