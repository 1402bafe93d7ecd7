//! The seed's two rewards, with their weights as parameters.
//!
//! - Test case A (tracking): `r1 = -w_tsr |lambda - lambda*| / lambda* - w_p |P_g - P*| / P*`,
//!   with `P* = min(eta rho A Cp_max u^3 / 2, P_rated)` on the observed (filtered) wind; the
//!   seed leaves P* ambiguous and this is the reading DESIGN.md takes.
//! - Test case B (loads): `r2 = w_p P_g / P_rated - w_f ||F~||_1`, with `F~` the reference
//!   blade's hub-frame forces, each divided by a caller-supplied reference (the PI controller's
//!   episode mean of its absolute value).

use crate::error::{PlantError, Result};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracking {
    pub weight_tsr: f64,
    pub weight_power: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadMitigation {
    pub weight_power: f64,
    pub weight_loads: f64,
    /// Normalising forces `(Fx, Fy, Fz)`, N, all > 0.
    pub reference_forces_n: [f64; 3],
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reward {
    Tracking(Tracking),
    LoadMitigation(LoadMitigation),
}

/// The turbine constants a reward needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardContext {
    pub tsr_opt: f64,
    pub cp_max: f64,
    pub eta: f64,
    pub rho: f64,
    pub area_m2: f64,
    pub rated_w: f64,
}

/// What a reward sees of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardInput {
    pub tsr: f64,
    pub electrical_power_w: f64,
    pub observed_wind_m_s: f64,
    pub hub_force_n: [f64; 3],
}

impl Reward {
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Tracking(t) => {
                for v in [t.weight_tsr, t.weight_power] {
                    if !v.is_finite() {
                        return Err(PlantError::NonFinite {
                            name: "reward weight",
                            value: v,
                        });
                    }
                }
            }
            Self::LoadMitigation(l) => {
                for v in l.reference_forces_n {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(PlantError::OutOfRange {
                            name: "reference force",
                            value: v,
                            expected: "finite and > 0 N",
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Needs hub-frame forces (only the BEM aerodynamics give them).
    pub fn needs_loads(&self) -> bool {
        matches!(self, Self::LoadMitigation(_))
    }

    /// `eta rho A Cp_max u^3 / 2`, capped at rated: the power a perfect controller could hold.
    pub fn target_power_w(
        cp_max: f64,
        u_m_s: f64,
        eta: f64,
        rho: f64,
        area_m2: f64,
        rated_w: f64,
    ) -> f64 {
        (eta * 0.5 * rho * area_m2 * cp_max * u_m_s.max(0.0).powi(3)).min(rated_w)
    }

    pub fn evaluate(&self, x: &RewardInput, c: &RewardContext) -> f64 {
        match self {
            Self::Tracking(t) => {
                let p_star = Self::target_power_w(
                    c.cp_max,
                    x.observed_wind_m_s,
                    c.eta,
                    c.rho,
                    c.area_m2,
                    c.rated_w,
                )
                .max(1.0);
                -t.weight_tsr * (x.tsr - c.tsr_opt).abs() / c.tsr_opt
                    - t.weight_power * (x.electrical_power_w - p_star).abs() / p_star
            }
            Self::LoadMitigation(l) => {
                let f: f64 = x
                    .hub_force_n
                    .iter()
                    .zip(&l.reference_forces_n)
                    .map(|(f, r)| (f / r).abs())
                    .sum();
                l.weight_power * x.electrical_power_w / c.rated_w - l.weight_loads * f
            }
        }
    }
}
