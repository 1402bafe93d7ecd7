//! The NREL 5-MW in the seed's setup, assembled once: its rotor, the lookup surface, the
//! rotor's pitch-0 optimum, and environment configurations around them.

use std::sync::{Arc, OnceLock};

use turbo_bem::nrel5mw::{default_options, lookup_grid};
use turbo_bem::{CpSurface, PolarFit, Rotor};

use crate::aero::Aero;
use crate::env::EnvConfig;
use crate::error::Result;
use crate::plant::PlantConfig;
use crate::reward::{Reward, Tracking};
use crate::wind::TurbulenceClass;
use crate::TurbineParams;

/// The seed's mean wind, m/s (region 2.5).
pub const WIND_MEAN_M_S: f64 = 10.5;
/// Hub height, m.
pub const HUB_HEIGHT_M: f64 = turbo_bem::nrel5mw::HUB_HEIGHT_M;
/// Wind records are cut from syntheses this long, s (IEC's averaging period).
pub const WIND_RECORD_S: f64 = 600.0;
/// The seed's control and integration step, s.
pub const DT_S: f64 = 0.025;
/// The seed's episode length, s.
pub const EPISODE_S: f64 = 100.0;
/// The seed's white measurement noise on the wind, m/s.
pub const NOISE_SIGMA_M_S: f64 = 0.1;
/// The seed's wind filter: a Butterworth low-pass of this order and cutoff, Hz.
pub const FILTER_ORDER: usize = 5;
pub const FILTER_CUTOFF_HZ: f64 = 0.25;

/// The rotor and what is derived from it.
#[derive(Clone, Debug)]
pub struct Nrel5mw {
    pub rotor: Arc<Rotor>,
    /// Cp/Ct/Cq on [`lookup_grid`] at 10.5 m/s.
    pub surface: Arc<CpSurface>,
    /// The rotor's own pitch-0 optimum: lambda* and Cp_max.
    pub tsr_opt: f64,
    pub cp_max: f64,
}

impl Nrel5mw {
    /// Computes the rotor, its surface and its optimum.
    pub fn build() -> Result<Self> {
        let rotor = Arc::new(Rotor::nrel5mw(default_options(), PolarFit::CCBLADE)?);
        let (tsr, pitch) = lookup_grid();
        let surface = Arc::new(CpSurface::compute(&rotor, &tsr, &pitch, WIND_MEAN_M_S)?);
        let (tsr_opt, cp_max) = rotor.cp_optimum(0.0, 4.0, 11.0)?;
        Ok(Self {
            rotor,
            surface,
            tsr_opt,
            cp_max,
        })
    }

    /// [`build`](Self::build), once per process.
    pub fn shared() -> Result<&'static Self> {
        static CELL: OnceLock<Nrel5mw> = OnceLock::new();
        if let Some(a) = CELL.get() {
            return Ok(a);
        }
        let built = Self::build()?;
        // A concurrent first call may have won the race; both built the same thing.
        Ok(CELL.get_or_init(|| built))
    }

    /// Surface lookup aerodynamics.
    pub fn surface_aero(&self) -> Aero {
        Aero::lookup(&self.surface, &self.rotor)
    }

    /// Full BEM aerodynamics.
    pub fn bem_aero(&self) -> Aero {
        Aero::bem(&self.rotor)
    }

    /// The seed's environment around `aero`: Kaimal class-B wind at 10.5 m/s cut from
    /// 600-s records, dt 0.025 s, `episode_steps` steps, tracking reward r1.
    pub fn env_config(&self, aero: Aero, episode_steps: usize) -> Result<EnvConfig> {
        let dt = DT_S;
        let plant = PlantConfig::new(TurbineParams::nrel5mw(), aero, dt)?;
        let wind = EnvConfig::kaimal_wind(
            WIND_MEAN_M_S,
            TurbulenceClass::B,
            HUB_HEIGHT_M,
            Some(WIND_RECORD_S.max(episode_steps as f64 * dt)),
            episode_steps,
            dt,
        );
        let reward = Reward::Tracking(Tracking {
            weight_tsr: 1.0,
            weight_power: 1.0,
        });
        let mut cfg = EnvConfig::seed_setup(plant, wind, reward, self.tsr_opt, self.cp_max)?;
        cfg.episode_steps = episode_steps;
        cfg.validate()?;
        Ok(cfg)
    }
}
