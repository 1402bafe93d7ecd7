//! The BEM solver's options, named after CCBlade's, and their checks.

use std::f64::consts::PI;

use crate::error::{finite, BemError, Result};

/// The most azimuthal sectors a solve may average over (CCBlade's default is 8; 360 is one per
/// degree).
pub const MAX_SECTORS: usize = 360;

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

/// The value of one option as the bindings and configs name it (angles in degrees).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OptionValue {
    Flag(bool),
    Number(f64),
    /// A count, or `None` for the automatic choice.
    Count(Option<usize>),
}

/// Option names of earlier releases and their current names.
pub const RENAMED_OPTIONS: [(&str, &str); 3] = [
    ("hub_height", "hub_height_m"),
    ("air_density", "air_density_kg_m3"),
    ("dynamic_viscosity", "dynamic_viscosity_pa_s"),
];

impl BemOptions {
    /// Every option by its keyword name, with its value (angles in degrees): the one schema the
    /// bindings read and write.
    pub fn fields(&self) -> [(&'static str, OptionValue); 12] {
        use OptionValue::{Count, Flag, Number};
        [
            ("tip_loss", Flag(self.tip_loss)),
            ("hub_loss", Flag(self.hub_loss)),
            ("wake_rotation", Flag(self.wake_rotation)),
            ("use_cd", Flag(self.use_cd)),
            ("precone_deg", Number(self.precone_rad.to_degrees())),
            ("tilt_deg", Number(self.tilt_rad.to_degrees())),
            ("yaw_deg", Number(self.yaw_rad.to_degrees())),
            ("shear_exp", Number(self.shear_exp)),
            ("hub_height_m", Number(self.hub_height_m)),
            ("n_sectors", Count(self.n_sectors)),
            ("air_density_kg_m3", Number(self.air_density_kg_m3)),
            (
                "dynamic_viscosity_pa_s",
                Number(self.dynamic_viscosity_pa_s),
            ),
        ]
    }

    /// Sets option `name` (a name of [`fields`](Self::fields)) to `value`, which must be of the
    /// kind `fields` gives for it. Returns `false`, changing nothing, for an unknown name or a
    /// value of the wrong kind.
    pub fn set_field(&mut self, name: &str, value: OptionValue) -> bool {
        use OptionValue::{Count, Flag, Number};
        match (name, value) {
            ("tip_loss", Flag(v)) => self.tip_loss = v,
            ("hub_loss", Flag(v)) => self.hub_loss = v,
            ("wake_rotation", Flag(v)) => self.wake_rotation = v,
            ("use_cd", Flag(v)) => self.use_cd = v,
            ("precone_deg", Number(v)) => self.precone_rad = v.to_radians(),
            ("tilt_deg", Number(v)) => self.tilt_rad = v.to_radians(),
            ("yaw_deg", Number(v)) => self.yaw_rad = v.to_radians(),
            ("shear_exp", Number(v)) => self.shear_exp = v,
            ("hub_height_m", Number(v)) => self.hub_height_m = v,
            ("n_sectors", Count(v)) => self.n_sectors = v,
            ("air_density_kg_m3", Number(v)) => self.air_density_kg_m3 = v,
            ("dynamic_viscosity_pa_s", Number(v)) => self.dynamic_viscosity_pa_s = v,
            _ => return false,
        }
        true
    }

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
        let shear = finite("shear_exp", self.shear_exp)?;
        if !(-1.0..=1.0).contains(&shear) {
            return Err(BemError::OutOfRange {
                name: "shear_exp",
                value: shear,
                expected: "-1 to 1",
            });
        }
        let h = finite("hub_height_m", self.hub_height_m)?;
        if !(h > 0.0 && h <= 1000.0) {
            return Err(BemError::OutOfRange {
                name: "hub_height_m",
                value: h,
                expected: "0 < hub_height_m <= 1000 m",
            });
        }
        if self.shear_exp != 0.0 && self.hub_height_m <= tip_radius_m {
            return Err(BemError::OutOfRange {
                name: "hub_height_m",
                value: self.hub_height_m,
                expected: "above the tip radius when shear is on (the lowest blade tip must stay above ground)",
            });
        }
        if let Some(n) = self.n_sectors {
            if !(1..=MAX_SECTORS).contains(&n) {
                return Err(BemError::OutOfRange {
                    name: "n_sectors",
                    value: n as f64,
                    expected: "1 to 360",
                });
            }
        }
        // The density's floor is the plant's (`TurbineParams::ranges`): a density of 5e-324
        // left every load 0 and Cp = 0 / 0.
        for (name, v, min, max, expected) in [
            (
                "air_density_kg_m3",
                self.air_density_kg_m3,
                0.1,
                10.0,
                "0.1 <= air_density_kg_m3 <= 10 kg/m^3",
            ),
            (
                "dynamic_viscosity_pa_s",
                self.dynamic_viscosity_pa_s,
                f64::MIN_POSITIVE,
                1.0,
                "0 < dynamic_viscosity_pa_s <= 1 Pa s",
            ),
        ] {
            if !(finite(name, v)? >= min && v <= max) {
                return Err(BemError::OutOfRange {
                    name,
                    value: v,
                    expected,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{BemOptions, OptionValue};

    #[test]
    fn every_field_sets_back_and_wrong_kinds_are_refused() {
        let mut o = BemOptions {
            tilt_rad: 0.1,
            n_sectors: Some(4),
            ..BemOptions::default()
        };
        let before = o;
        for (name, value) in before.fields() {
            assert!(o.set_field(name, value), "{name}");
        }
        assert_eq!(o.fields(), before.fields());
        assert!(!o.set_field("tip_loss", OptionValue::Number(1.0)));
        assert!(!o.set_field("no_such_option", OptionValue::Flag(true)));
        assert!(o.set_field("tilt_deg", OptionValue::Number(5.0)));
        assert!((o.tilt_rad - 5f64.to_radians()).abs() < 1e-15);
    }
}
