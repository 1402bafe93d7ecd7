//! Steady states of the turbine under a controller's schedule: the operating point where the
//! aerodynamic torque balances the generator's, the controller's integrators at rest.

use crate::aero::AeroScratch;
use crate::controller::Baseline;
use crate::error::{positive, PlantError, Result};
use crate::plant::PlantConfig;
use turbo_bem::roots::brentq;

/// A steady operating point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Trim {
    pub rotor_speed_rad_s: f64,
    pub pitch_rad: f64,
    /// Generator torque, N m (generator side).
    pub generator_torque_nm: f64,
}

/// The steady state of the NREL baseline's schedule in steady wind `u_m_s`.
///
/// Below rated wind the pitch is fine and the rotor settles where the aerodynamic torque meets
/// the five-region torque law (the stable root: the one at the highest speed below the pitch
/// controller's reference). Above it the rotor turns at the pitch controller's reference speed,
/// the torque law gives rated power, and the pitch balances the torques.
pub fn baseline_trim(plant: &PlantConfig, baseline: &Baseline, u_m_s: f64) -> Result<Trim> {
    positive("wind speed", u_m_s)?;
    let p = &plant.params;
    let n = p.gearbox_ratio;
    let rho = p.air_density_kg_m3;
    let fine = p.min_pitch_rad.max(baseline.min_pitch_rad);
    let mut scratch = AeroScratch::default();
    let mut failure: Option<PlantError> = None;
    let mut aero = |omega: f64, pitch: f64| -> f64 {
        match plant
            .aero
            .evaluate(u_m_s, omega, pitch, 0.0, rho, &mut scratch)
        {
            Ok(l) => l.torque_nm,
            Err(e) => {
                failure.get_or_insert(e);
                f64::NAN
            }
        }
    };
    let omega_ref = baseline.pitch_ref_speed_rad_s / n;
    let law = |omega: f64| {
        baseline
            .torque_law(n * omega, fine)
            .min(p.max_generator_torque_nm)
    };
    let residual_ref = aero(omega_ref, fine) - n * law(omega_ref);
    let no_root = |what: &'static str| PlantError::OutOfRange {
        name: what,
        value: u_m_s,
        expected: "a wind speed where the baseline's schedule has a steady state",
    };
    let trim = if residual_ref >= 0.0 {
        // Region 3: rated speed, rated power, pitch to feather.
        let torque = law(omega_ref);
        let hi = p.max_pitch_rad.min(45f64.to_radians());
        let mut g = |pitch: f64| aero(omega_ref, pitch) - n * torque;
        let (g_lo, g_hi) = (g(fine), g(hi));
        let root = brentq(&mut g, fine, hi, g_lo, g_hi, 1e-12, 1e-12, 200)
            .ok_or_else(|| no_root("trim wind speed (region 3)"))?;
        Trim {
            rotor_speed_rad_s: omega_ref,
            pitch_rad: root.x,
            generator_torque_nm: torque,
        }
    } else {
        let mut f = |omega: f64| aero(omega, fine) - n * law(omega);
        // Walk down from the reference speed to the first speed that still accelerates.
        let (mut hi, mut f_hi) = (omega_ref, residual_ref);
        let mut bracket = None;
        for k in 1..=40 {
            let lo = omega_ref * (1.0 - 0.025 * f64::from(k));
            let f_lo = f(lo);
            if f_lo > 0.0 {
                bracket = Some((lo, f_lo));
                break;
            }
            (hi, f_hi) = (lo, f_lo);
        }
        let (lo, f_lo) = bracket.ok_or_else(|| no_root("trim wind speed (region 2)"))?;
        let root = brentq(&mut f, lo, hi, f_lo, f_hi, 1e-12, 1e-12, 200)
            .ok_or_else(|| no_root("trim wind speed (region 2)"))?;
        Trim {
            rotor_speed_rad_s: root.x,
            pitch_rad: fine,
            generator_torque_nm: law(root.x),
        }
    };
    if let Some(e) = failure {
        return Err(e);
    }
    Ok(trim)
}
