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
use crate::structure::{NacelleRotorProperties, StructuralProperties, TowerProperties};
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

/// The NREL 5-MW's tower, nacelle, hub, blades and drivetrain for the structural plant, from
/// its OpenFAST land deck (ElastoDyn's main, tower and blade files of NREL/ROSCO's
/// `Examples/Test_Cases/NREL-5MW`; `AdjBlMs = 1.04536` applied to the blade mass).
#[allow(clippy::unreadable_literal)] // the deck's numbers, as written there
pub fn structural_properties() -> StructuralProperties {
    const BLADE_FRACTION: [f64; 49] = [
        0.0, 0.00325, 0.01951, 0.03577, 0.05203, 0.06829, 0.08455, 0.10081, 0.11707, 0.13335,
        0.14959, 0.16585, 0.18211, 0.19837, 0.21465, 0.23089, 0.24715, 0.26341, 0.29595, 0.32846,
        0.36098, 0.3935, 0.42602, 0.45855, 0.49106, 0.52358, 0.5561, 0.58862, 0.62115, 0.65366,
        0.68618, 0.7187, 0.75122, 0.78376, 0.81626, 0.84878, 0.8813, 0.89756, 0.91382, 0.93008,
        0.93821, 0.94636, 0.95447, 0.9626, 0.97073, 0.97886, 0.98699, 0.99512, 1.0,
    ];
    const BLADE_MASS_KG_M: [f64; 49] = [
        678.935, 678.935, 773.363, 740.55, 740.042, 592.496, 450.275, 424.054, 400.638, 382.062,
        399.655, 426.321, 416.82, 406.186, 381.42, 352.822, 349.477, 346.538, 339.333, 330.004,
        321.99, 313.82, 294.734, 287.12, 263.343, 253.207, 241.666, 220.638, 200.293, 179.404,
        165.094, 154.411, 138.935, 129.555, 107.264, 98.776, 90.248, 83.001, 72.906, 68.772,
        66.264, 59.34, 55.914, 52.484, 49.114, 45.818, 41.669, 11.453, 10.319,
    ];
    const ADJ_BL_MS: f64 = 1.04536;
    const TOWER_STIFFNESS_N_M2: [f64; 11] = [
        6.143430e+11,
        5.348210e+11,
        4.632670e+11,
        3.991310e+11,
        3.418830e+11,
        2.910110e+11,
        2.460270e+11,
        2.064570e+11,
        1.718510e+11,
        1.417760e+11,
        1.158200e+11,
    ];
    const BLADE_LENGTH_M: f64 = 63.0 - 1.5;
    StructuralProperties {
        tower: TowerProperties {
            height_m: 87.6,
            station_fraction: vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0],
            mass_density_kg_m: vec![
                5590.87, 5232.43, 4885.76, 4550.87, 4227.75, 3916.41, 3616.83, 3329.03, 3053.01,
                2788.75, 2536.27,
            ],
            // The deck's fore-aft and side-side stiffness are the same table.
            fa_stiffness_n_m2: TOWER_STIFFNESS_N_M2.to_vec(),
            ss_stiffness_n_m2: TOWER_STIFFNESS_N_M2.to_vec(),
            fa_mode_shape: [0.7004, 2.1963, -5.6202, 6.2275, -2.504],
            ss_mode_shape: [1.385, -1.7684, 3.0871, -2.2395, 0.5357],
            fa_damping_ratio: 0.01,
            ss_damping_ratio: 0.01,
        },
        nacelle_rotor: NacelleRotorProperties {
            tower_top_to_shaft_m: 1.96256,
            overhang_m: -5.0191,
            shaft_tilt_rad: (-5.0_f64).to_radians(),
            precone_rad: (-2.5_f64).to_radians(),
            hub_radius_m: 1.5,
            hub_mass_kg: 56_780.0,
            hub_cm_m: 0.0,
            nacelle_mass_kg: 240_000.0,
            nacelle_cm_m: [1.9, 0.0, 1.75],
            yaw_bearing_mass_kg: 0.0,
            n_blades: 3,
            blade_station_m: BLADE_FRACTION.iter().map(|f| f * BLADE_LENGTH_M).collect(),
            blade_mass_density_kg_m: BLADE_MASS_KG_M.iter().map(|m| m * ADJ_BL_MS).collect(),
        },
        drivetrain_stiffness_nm_rad: 8.67637e8,
        drivetrain_damping_nm_s_rad: 6.215e6,
        gravity_m_s2: 9.80665,
    }
}
