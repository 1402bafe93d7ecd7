//! The 1-DOF turbine: rigid drivetrain referred to the low-speed shaft,
//! `J domega/dt = tau_aero - N tau_gen`, `J = J_rotor + N^2 J_gen`, with rate-limited pitch and
//! generator-torque actuators. Electrical power `P_g = eta tau_gen N omega`.

use crate::actuator::{Actuator, Saturation};
use crate::aero::{Aero, AeroLoads, AeroScratch, FieldAt};
use crate::error::{within, Result};
use crate::structure::{
    Dofs, StructuralLoads, StructuralProperties, StructuralState, Structure,
    FA_VELOCITY_CORNER_RAD_S, N_INPUT,
};
use crate::wind::FullField;
use std::sync::Arc;

/// Plant time steps, s: 0.1 ms (stiff drivetrains) to 1 s (coarse studies).
pub const DT_RANGE_S: (f64, f64) = (1e-4, 1.0);

/// Checks a plant time step against [`DT_RANGE_S`].
pub fn check_dt(dt_s: f64) -> Result<f64> {
    within("dt_s", dt_s, DT_RANGE_S.0, DT_RANGE_S.1, "1e-4 to 1 s")
}
use crate::params::TurbineParams;

/// Time integration of the drivetrain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit Euler, as in the seed.
    #[default]
    Euler,
    /// Classic fourth-order Runge-Kutta, wind linear over the step.
    Rk4,
}

impl std::str::FromStr for Integrator {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "euler" => Ok(Self::Euler),
            "rk4" => Ok(Self::Rk4),
            other => Err(format!(
                "integrator must be 'euler' or 'rk4', got {other:?}"
            )),
        }
    }
}

/// Everything fixed about a plant.
#[derive(Clone, Debug)]
pub struct PlantConfig {
    pub params: TurbineParams,
    pub aero: Aero,
    pub dt_s: f64,
    pub integrator: Integrator,
    /// Terminate when electrical power exceeds `overpower_factor * params.rated_power_w`.
    pub terminate_on_overpower: bool,
    pub overpower_factor: f64,
    /// The structural plant (tower and drivetrain DOFs); `None`: the rigid 1-DOF drivetrain.
    pub structure: Option<Arc<Structure>>,
    /// A full field the structural plant's BEM nodes meet, on the wind record's clock (the
    /// record's own `.bts`); `None`: every node meets the record's wind (and the shear).
    pub wind_field: Option<Arc<FullField>>,
}

impl PlantConfig {
    pub fn new(params: TurbineParams, aero: Aero, dt_s: f64) -> Result<Self> {
        params.validate()?;
        check_dt(dt_s)?;
        Ok(Self {
            params,
            aero,
            dt_s,
            integrator: Integrator::Euler,
            terminate_on_overpower: false,
            overpower_factor: 1.2,
            structure: None,
            wind_field: None,
        })
    }

    /// This plant on the structure of `props` (tower FA1 and SS1, drivetrain torsion, the
    /// generator free), with `substeps` structural sub-steps per plant step (1 to 64).
    pub fn with_structure(mut self, props: &StructuralProperties, substeps: usize) -> Result<Self> {
        within("structural_substeps", substeps as f64, 1.0, 64.0, "1 to 64")?;
        let h = self.dt_s / substeps as f64;
        self.structure = Some(Arc::new(Structure::new(
            props,
            &self.params,
            Dofs::default(),
            h,
        )?));
        Ok(self)
    }

    /// Sub-steps of the structural plant per plant step (aerodynamics evaluated at each).
    pub fn structural_substeps(&self) -> usize {
        self.structure
            .as_ref()
            .map_or(1, |s| (self.dt_s / s.substep_s()).round().max(1.0) as usize)
    }

    pub fn pitch_actuator(&self) -> Actuator {
        let p = &self.params;
        Actuator {
            min: p.min_pitch_rad,
            max: p.max_pitch_rad,
            rate_max: p.max_pitch_rate_rad_s,
        }
    }

    pub fn torque_actuator(&self) -> Actuator {
        let p = &self.params;
        Actuator {
            min: 0.0,
            max: p.max_generator_torque_nm,
            rate_max: p.max_generator_torque_rate_nm_s,
        }
    }
}

/// The evolving state of one plant.
#[derive(Clone, Debug, Default)]
pub struct PlantState {
    pub rotor_speed_rad_s: f64,
    pub pitch_rad: f64,
    pub generator_torque_nm: f64,
    /// Reference-blade azimuth, rad (0 = up).
    pub azimuth_rad: f64,
    /// Aerodynamic energy delivered to the rotor since reset, J.
    pub aero_energy_j: f64,
    /// Mechanical energy taken by the generator since reset, J (electrical = eta times this).
    pub generator_energy_j: f64,
    pub scratch: AeroScratch,
    /// The structural plant's coordinates and rates (unused on the rigid plant).
    pub structure: StructuralState,
    /// Time into the wind record at the start of the next step, s (the env sets it; the
    /// structural step advances it): where a full field is sampled.
    pub time_s: f64,
}

impl PlantState {
    /// `[rotor speed, pitch, generator torque]`, what a controller measures.
    pub fn measured(&self) -> [f64; 3] {
        [
            self.rotor_speed_rad_s,
            self.pitch_rad,
            self.generator_torque_nm,
        ]
    }

    pub fn new(rotor_speed_rad_s: f64, pitch_rad: f64, generator_torque_nm: f64) -> Self {
        Self {
            rotor_speed_rad_s,
            pitch_rad,
            generator_torque_nm,
            ..Self::default()
        }
    }

    /// Rotor kinetic energy `J omega^2 / 2`, J.
    pub fn kinetic_energy_j(&self, params: &TurbineParams) -> f64 {
        0.5 * params.total_inertia_kg_m2() * self.rotor_speed_rad_s.powi(2)
    }
}

/// What one step did. Powers are means over the step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepInfo {
    pub electrical_power_w: f64,
    pub aero_power_w: f64,
    /// Applied actuator rates after limiting, rad/s and N m/s.
    pub pitch_rate_rad_s: f64,
    pub torque_rate_nm_s: f64,
    pub pitch_saturation: Saturation,
    pub torque_saturation: Saturation,
    pub overspeed: bool,
    pub overpower: bool,
    /// Aerodynamics at the start of the step (after the actuators moved).
    pub loads: AeroLoads,
    /// Structural loads and motion at the end of the step (zero on the rigid plant).
    pub structure: StructuralLoads,
}

/// Actuator positions after one step's move, and what the move did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Actuated {
    pub pitch_rad: f64,
    pub torque_nm: f64,
    pub pitch_rate_rad_s: f64,
    pub torque_rate_nm_s: f64,
    pub pitch_saturation: Saturation,
    pub torque_saturation: Saturation,
}

/// What one drivetrain integration step produced.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Increment {
    pub rotor_speed_rad_s: f64,
    pub d_azimuth_rad: f64,
    pub aero_energy_j: f64,
    pub generator_energy_j: f64,
}

impl PlantConfig {
    /// Advances `state` by one `dt` under wind `u_now` (and `u_next` at the end of the step,
    /// used by RK4) with commanded actuator rates. The actuators move first; the drivetrain then
    /// integrates with pitch and generator torque held.
    pub fn step(
        &self,
        state: &mut PlantState,
        u_now: f64,
        u_next: f64,
        pitch_rate: f64,
        torque_rate: f64,
    ) -> Result<StepInfo> {
        if let Some(structure) = &self.structure {
            return self.step_structural(structure, state, u_now, u_next, pitch_rate, torque_rate);
        }
        let dt = self.dt_s;
        let p = &self.params;
        let act = self.actuate(
            state.pitch_rad,
            state.generator_torque_nm,
            pitch_rate,
            torque_rate,
        );
        state.pitch_rad = act.pitch_rad;
        state.generator_torque_nm = act.torque_nm;
        let pitch = act.pitch_rad;
        let j = p.total_inertia_kg_m2();
        let rho = p.air_density_kg_m3;
        let tau_gen_lss = p.gearbox_ratio * act.torque_nm;
        let w0 = state.rotor_speed_rad_s;
        let loads =
            self.aero
                .evaluate(u_now, w0, pitch, state.azimuth_rad, rho, &mut state.scratch)?;
        let inc = match self.integrator {
            Integrator::Euler => self.euler(w0, loads.torque_nm, act.torque_nm),
            Integrator::Rk4 => {
                let f = |w: f64, u: f64, psi: f64, s: &mut PlantState| -> Result<[f64; 4]> {
                    let tau_a = self
                        .aero
                        .evaluate(u, w.max(0.0), pitch, psi, rho, &mut s.scratch)?
                        .torque_nm;
                    Ok([(tau_a - tau_gen_lss) / j, w, tau_a * w, tau_gen_lss * w])
                };
                let u_mid = 0.5 * (u_now + u_next);
                let psi0 = state.azimuth_rad;
                let k1 = [
                    (loads.torque_nm - tau_gen_lss) / j,
                    w0,
                    loads.torque_nm * w0,
                    tau_gen_lss * w0,
                ];
                let k2 = f(w0 + 0.5 * dt * k1[0], u_mid, psi0 + 0.5 * dt * k1[1], state)?;
                let k3 = f(w0 + 0.5 * dt * k2[0], u_mid, psi0 + 0.5 * dt * k2[1], state)?;
                let k4 = f(w0 + dt * k3[0], u_next, psi0 + dt * k3[1], state)?;
                let comb = |i: usize| dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                Increment {
                    rotor_speed_rad_s: (w0 + comb(0)).max(0.0),
                    d_azimuth_rad: comb(1),
                    aero_energy_j: comb(2),
                    generator_energy_j: comb(3),
                }
            }
        };
        state.rotor_speed_rad_s = inc.rotor_speed_rad_s;
        state.azimuth_rad = wrap_azimuth(state.azimuth_rad + inc.d_azimuth_rad);
        state.aero_energy_j += inc.aero_energy_j;
        state.generator_energy_j += inc.generator_energy_j;
        Ok(self.step_info(&act, loads, &inc))
    }

    /// [`step`](Self::step) on the structural plant: the actuators move, then each sub-step
    /// evaluates the aerodynamics on the moving hub (each blade node meets the wind less its
    /// own velocity) at the rotor's spin, and advances the structure with those loads and the generator torque held.
    fn step_structural(
        &self,
        structure: &Structure,
        state: &mut PlantState,
        u_now: f64,
        u_next: f64,
        pitch_rate: f64,
        torque_rate: f64,
    ) -> Result<StepInfo> {
        let p = &self.params;
        let act = self.actuate(
            state.pitch_rad,
            state.generator_torque_nm,
            pitch_rate,
            torque_rate,
        );
        state.pitch_rad = act.pitch_rad;
        state.generator_torque_nm = act.torque_nm;
        let n = self.structural_substeps();
        let h = self.dt_s / n as f64;
        let tau_gen_lss = p.gearbox_ratio * act.torque_nm;
        let mut first = None;
        let mut last = None;
        let mut inputs = [0.0; N_INPUT];
        let mut inc = Increment::default();
        // The rotor stands upwind of the tower (the overhang): the frozen field reaches it
        // that much earlier than the tower's line, where the record is timed.
        let upwind_s = self.wind_field.as_deref().map_or(0.0, |f| {
            (-structure.apex_m()[0]).max(0.0) / f.mean_speed_m_s()
        });
        for k in 0..n {
            let u = u_now + (u_next - u_now) * (k as f64 / n as f64);
            let s = &mut state.structure;
            let w_aero = structure.aero_rotor_speed_rad_s(s);
            let field = self.wind_field.as_deref().map(|field| FieldAt {
                field,
                time_s: state.time_s + k as f64 * h + upwind_s,
            });
            let loads = self.aero.evaluate_moving(
                u,
                w_aero.max(0.0),
                act.pitch_rad,
                state.azimuth_rad,
                p.air_density_kg_m3,
                &structure.hub_motion(s),
                field,
                &mut state.scratch,
            )?;
            inputs = structural_inputs(&loads, tau_gen_lss);
            last = Some(loads);
            let (w_mean, wg_mean) = structure.advance(s, &inputs);
            inc.aero_energy_j += h * loads.torque_nm * w_mean;
            inc.generator_energy_j += h * tau_gen_lss * wg_mean;
            state.azimuth_rad = (state.azimuth_rad + h * w_mean).rem_euclid(std::f64::consts::TAU);
            first.get_or_insert(loads);
        }
        let loads = first.unwrap_or_default();
        state.time_s += self.dt_s;
        state.rotor_speed_rad_s = state.structure.rotor_speed_rad_s();
        state.aero_energy_j += inc.aero_energy_j;
        state.generator_energy_j += inc.generator_energy_j;
        inc.rotor_speed_rad_s = state.rotor_speed_rad_s;
        let mut info = self.step_info(&act, loads, &inc);
        // The accelerations once: the load channels and the accelerometers both read them.
        state.structure.qdd = structure.accelerations(&state.structure, &inputs);
        state.structure.fa_velocity_estimate_m_s = crate::filter::leaky_integral(
            state.structure.fa_velocity_estimate_m_s,
            state.structure.qdd[crate::structure::FA],
            FA_VELOCITY_CORNER_RAD_S,
            self.dt_s,
        );
        info.structure = structure.loads_at(&state.structure, &inputs, state.structure.qdd);
        let last = last.unwrap_or_default();
        let (pitched, coned) = structure.blade_root(
            &state.structure,
            &last.blade_root_nm,
            state.azimuth_rad,
            state.pitch_rad,
        );
        [info.structure.root_mxb1_nm, info.structure.root_myb1_nm] = pitched;
        info.structure.root_myc_nm = coned;
        state.structure.root_myc_nm = coned;
        Ok(info)
    }

    /// Puts the structure of `state` in static equilibrium with the aerodynamics at wind `u_m_s`
    /// and its rotor speed, pitch and generator torque (tower deflected, shaft twisted); does
    /// nothing on the rigid plant.
    pub fn settle_structure(&self, state: &mut PlantState, u_m_s: f64) -> Result<()> {
        let Some(structure) = &self.structure else {
            return Ok(());
        };
        let p = &self.params;
        let w = state.rotor_speed_rad_s;
        let loads = self.aero.evaluate(
            u_m_s,
            w.max(0.0),
            state.pitch_rad,
            state.azimuth_rad,
            p.air_density_kg_m3,
            &mut state.scratch,
        )?;
        let inputs = structural_inputs(&loads, p.gearbox_ratio * state.generator_torque_nm);
        state.structure = structure.static_state(&inputs, w);
        state.scratch.reset();
        Ok(())
    }

    /// Moves both actuators by their commanded rates.
    #[inline]
    pub(crate) fn actuate(
        &self,
        pitch_rad: f64,
        torque_nm: f64,
        pitch_rate: f64,
        torque_rate: f64,
    ) -> Actuated {
        let dt = self.dt_s;
        let (pitch_rad, pitch_rate_rad_s, pitch_saturation) =
            self.pitch_actuator().step(pitch_rad, pitch_rate, dt);
        let (torque_nm, torque_rate_nm_s, torque_saturation) =
            self.torque_actuator().step(torque_nm, torque_rate, dt);
        Actuated {
            pitch_rad,
            torque_nm,
            pitch_rate_rad_s,
            torque_rate_nm_s,
            pitch_saturation,
            torque_saturation,
        }
    }

    /// One explicit Euler step of the drivetrain from `w0` under aerodynamic torque `tau_aero`
    /// and generator torque `torque_nm` (generator side).
    #[inline]
    pub(crate) fn euler(&self, w0: f64, tau_aero: f64, torque_nm: f64) -> Increment {
        let dt = self.dt_s;
        let p = &self.params;
        let tau_gen_lss = p.gearbox_ratio * torque_nm;
        // dt / J does not depend on the state: it stays off the step's dependency chain.
        let w1 = (w0 + dt / p.total_inertia_kg_m2() * (tau_aero - tau_gen_lss)).max(0.0);
        let mean = 0.5 * (w0 + w1);
        // With Euler, J (w1^2 - w0^2) / 2 = dt (tau_a - N tau_g) (w0 + w1) / 2 exactly.
        Increment {
            rotor_speed_rad_s: w1,
            d_azimuth_rad: dt * mean,
            aero_energy_j: dt * tau_aero * mean,
            generator_energy_j: dt * tau_gen_lss * mean,
        }
    }

    #[inline]
    pub(crate) fn step_info(&self, act: &Actuated, loads: AeroLoads, inc: &Increment) -> StepInfo {
        let p = &self.params;
        let dt = self.dt_s;
        let electrical_power_w = p.generator_efficiency * inc.generator_energy_j / dt;
        StepInfo {
            electrical_power_w,
            aero_power_w: inc.aero_energy_j / dt,
            pitch_rate_rad_s: act.pitch_rate_rad_s,
            torque_rate_nm_s: act.torque_rate_nm_s,
            pitch_saturation: act.pitch_saturation,
            torque_saturation: act.torque_saturation,
            overspeed: inc.rotor_speed_rad_s > p.max_rotor_speed_rad_s,
            overpower: electrical_power_w > self.overpower_factor * p.rated_power_w,
            loads,
            // The rigid drivetrain's generator turns with the rotor.
            structure: StructuralLoads {
                generator_speed_lss_rad_s: inc.rotor_speed_rad_s,
                ..StructuralLoads::default()
            },
        }
    }
}

/// The structure's inputs (see [`N_INPUT`]): the aerodynamic forces and moments at the apex,
/// the generator torque referred to the low-speed shaft, and 1 for gravity.
#[inline]
fn structural_inputs(loads: &AeroLoads, tau_gen_lss: f64) -> [f64; N_INPUT] {
    let f = loads.rotor_force_n;
    let m = loads.rotor_moment_nm;
    [
        f[0],
        f[1],
        f[2],
        loads.torque_nm,
        m[0],
        m[1],
        tau_gen_lss,
        1.0,
    ]
}

/// `psi` modulo 2 pi for `psi >= 0`. One revolution or less per step (always, at any physical
/// speed) is a subtraction, exact by Sterbenz's lemma and equal to `%`.
#[inline]
pub(crate) fn wrap_azimuth(psi: f64) -> f64 {
    use std::f64::consts::TAU;
    if psi < TAU {
        psi
    } else if psi < 2.0 * TAU {
        psi - TAU
    } else {
        psi % TAU
    }
}
