//! The seed's two rewards, with their weights as parameters, and the speed constraint that every
//! controller meets under both.
//!
//! - Test case A (tracking): `r1 = -w_tsr |lambda - lambda*| / lambda* - w_p |P_g - P*| / P*`,
//!   with `P* = min(eta rho A Cp_max u^3 / 2, P_rated)` on the observed (filtered) wind; the
//!   seed leaves P* ambiguous and this is the reading the design notes take.
//! - Test case B (loads): `r2 = w_p P_g / P_rated - w_l sum_i |L_i| / <|L_i|>_PI` over the
//!   loads of a [`LoadSet`]. The default, [`LoadSet::Thrust`], is the rotor-total thrust alone:
//!   the rotor's in-plane forces cancel under uniform inflow, so the seed's `||F~||_1` reduces
//!   to `|Fx| / <|Fx|>_PI`. [`LoadSet::ThrustRate`] is the fatigue variant,
//!   `w_p P_g / <P_g>_PI - w_l |dFx/dt| / <|dFx/dt|>_PI`.
//! - Both carry `-w_os max(0, omega - omega_rated) / (omega_trip - omega_rated)`: 0 at rated
//!   speed, `w_os` at the trip. A trip ends the episode with `-trip_penalty` for every step left.

use crate::error::{PlantError, Result};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracking {
    pub weight_tsr: f64,
    pub weight_power: f64,
}

/// Which loads r2 weighs against power.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LoadSet {
    /// Rotor-total thrust `|Fx|`.
    #[default]
    Thrust,
    /// The reference blade's hub-frame `|Fx|, |Fy|, |Fz|` (an option only: their in-plane parts
    /// track the driving force).
    Blade,
    /// `|dFx/dt|`, the rotor thrust's rate, against power over the PI's mean power.
    ThrustRate,
    /// `|dTwrBsMyt/dt|`, the tower-base fore-aft moment's rate (the structural plant's), against
    /// power over the PI's mean power: the tower's fatigue, whose cycles it counts.
    TowerRate,
}

impl std::str::FromStr for LoadSet {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "thrust" => Ok(Self::Thrust),
            "blade" => Ok(Self::Blade),
            "thrust_rate" => Ok(Self::ThrustRate),
            "tower_rate" => Ok(Self::TowerRate),
            other => Err(format!(
                "loads must be 'thrust', 'blade', 'thrust_rate' or 'tower_rate', got {other:?}"
            )),
        }
    }
}

/// The PI controller's episode means that normalise r2 (all > 0 where used).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadReference {
    /// Mean electrical power, W.
    pub power_w: f64,
    /// Mean |Fx| of the rotor (thrust), N.
    pub fx_n: f64,
    /// Mean |Fx|, |Fy|, |Fz| of the reference blade in the hub frame, N.
    pub blade_force_n: [f64; 3],
    /// Mean |dFx/dt| of the rotor, N/s.
    pub fx_rate_n_s: f64,
    /// Mean |dTwrBsMyt/dt| of the tower base, N m/s (the structural plant's; 0 on the rigid).
    pub tower_my_rate_nm_s: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadMitigation {
    pub weight_power: f64,
    pub weight_loads: f64,
    pub loads: LoadSet,
    pub reference: LoadReference,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reward {
    Tracking(Tracking),
    LoadMitigation(LoadMitigation),
}

/// The speed limit that every controller meets: a penalty above rated speed and a trip at the
/// turbine's `max_rotor_speed_rad_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedConstraint {
    /// End the episode when the rotor exceeds the trip speed.
    pub trip: bool,
    /// Weight of the over-speed penalty (its value at the trip speed), >= 0.
    pub weight_overspeed: f64,
    /// Penalty per step left in the episode when it trips, >= 0.
    pub trip_penalty: f64,
}

impl Default for SpeedConstraint {
    /// Trip on, penalty weight 1, trip penalty 2 per step left (no step of r1 or r2 at the
    /// seed's operating point costs that much).
    fn default() -> Self {
        Self {
            trip: true,
            weight_overspeed: 1.0,
            trip_penalty: 2.0,
        }
    }
}

impl SpeedConstraint {
    pub fn validate(&self) -> Result<()> {
        non_negative("weight_overspeed", self.weight_overspeed)?;
        non_negative("trip_penalty", self.trip_penalty)
    }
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
    pub rated_rotor_speed_rad_s: f64,
    pub trip_rotor_speed_rad_s: f64,
    pub weight_overspeed: f64,
}

impl RewardContext {
    /// `w_os max(0, omega - rated) / (trip - rated)`: 0 at rated speed, `w_os` at the trip.
    #[inline]
    pub fn overspeed_penalty(&self, rotor_speed_rad_s: f64) -> f64 {
        self.weight_overspeed * (rotor_speed_rad_s - self.rated_rotor_speed_rad_s).max(0.0)
            / (self.trip_rotor_speed_rad_s - self.rated_rotor_speed_rad_s)
    }
}

/// What a reward sees of one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardInput {
    pub tsr: f64,
    pub rotor_speed_rad_s: f64,
    pub electrical_power_w: f64,
    pub observed_wind_m_s: f64,
    /// Rotor-total thrust, N, and its rate over the last step, N/s.
    pub thrust_n: f64,
    pub thrust_rate_n_s: f64,
    /// The reference blade's hub-frame force, N.
    pub blade_force_n: [f64; 3],
    /// The tower-base fore-aft moment's rate over the last step, N m/s (0 on the rigid plant).
    pub tower_my_rate_nm_s: f64,
}

/// The largest reward weight or penalty: the terms they scale are of order 1, so a larger
/// weight only drowns the others (and near `f64::MAX` overflows the reward).
pub const MAX_WEIGHT: f64 = 1e6;

fn non_negative(name: &'static str, v: f64) -> Result<()> {
    if (0.0..=MAX_WEIGHT).contains(&v) {
        Ok(())
    } else {
        Err(PlantError::OutOfRange {
            name,
            value: v,
            expected: "0 to 1e6",
        })
    }
}

/// The largest reference load, N or N/s (a thousand times a 20-MW rotor's thrust).
pub const MAX_REFERENCE_LOAD: f64 = 1e12;

fn reference(name: &'static str, v: f64) -> Result<()> {
    if v > 0.0 && v <= MAX_REFERENCE_LOAD {
        Ok(())
    } else {
        Err(PlantError::OutOfRange {
            name,
            value: v,
            expected: "0 < value <= 1e12 (the PI's episode mean)",
        })
    }
}

impl Reward {
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Tracking(t) => {
                non_negative("weight_tsr", t.weight_tsr)?;
                non_negative("weight_power", t.weight_power)?;
            }
            Self::LoadMitigation(l) => {
                non_negative("weight_power", l.weight_power)?;
                non_negative("weight_loads", l.weight_loads)?;
                let r = &l.reference;
                match l.loads {
                    LoadSet::Thrust => reference("reference fx", r.fx_n)?,
                    LoadSet::Blade => {
                        for v in r.blade_force_n {
                            reference("reference blade force", v)?;
                        }
                    }
                    LoadSet::ThrustRate => {
                        reference("reference power", r.power_w)?;
                        reference("reference fx_rate", r.fx_rate_n_s)?;
                    }
                    LoadSet::TowerRate => {
                        reference("reference power", r.power_w)?;
                        reference("reference tower_my_rate", r.tower_my_rate_nm_s)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// Needs the BEM loads of the blades (only [`LoadSet::Blade`]: thrust comes with the
    /// surface lookup too).
    pub fn needs_blade_loads(&self) -> bool {
        matches!(
            self,
            Self::LoadMitigation(LoadMitigation {
                loads: LoadSet::Blade,
                ..
            })
        )
    }

    /// Needs the structural plant's tower (only [`LoadSet::TowerRate`]).
    pub fn needs_structure(&self) -> bool {
        matches!(
            self,
            Self::LoadMitigation(LoadMitigation {
                loads: LoadSet::TowerRate,
                ..
            })
        )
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
        let speed = c.overspeed_penalty(x.rotor_speed_rad_s);
        let r = match self {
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
                let r = &l.reference;
                match l.loads {
                    LoadSet::Thrust => {
                        l.weight_power * x.electrical_power_w / c.rated_w
                            - l.weight_loads * (x.thrust_n / r.fx_n).abs()
                    }
                    LoadSet::Blade => {
                        let f: f64 = x
                            .blade_force_n
                            .iter()
                            .zip(&r.blade_force_n)
                            .map(|(f, r)| (f / r).abs())
                            .sum();
                        l.weight_power * x.electrical_power_w / c.rated_w - l.weight_loads * f
                    }
                    LoadSet::ThrustRate => {
                        l.weight_power * x.electrical_power_w / r.power_w
                            - l.weight_loads * (x.thrust_rate_n_s / r.fx_rate_n_s).abs()
                    }
                    LoadSet::TowerRate => {
                        l.weight_power * x.electrical_power_w / r.power_w
                            - l.weight_loads * (x.tower_my_rate_nm_s / r.tower_my_rate_nm_s).abs()
                    }
                }
            }
        };
        r - speed
    }
}
