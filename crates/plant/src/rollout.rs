//! Whole-episode rollouts of native controllers, in parallel, with per-episode summaries and,
//! on request, full step logs.

use std::sync::Arc;

use rayon::prelude::*;

use crate::controller::{Controller, Measurement, SeedPi};
use crate::env::{ActionForm, Env, EnvConfig, Outcome, INFO_CHANNELS};
use crate::error::{PlantError, Result};
use crate::plant::PlantState;
use crate::reward::{LoadReference, Reward};
use crate::TurbineParams;

/// Per-episode summary. Means are over the episode's steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeSummary {
    pub seed: u64,
    /// Index of the episode in its seed's sequence (0: the first).
    pub episode: u64,
    pub steps: usize,
    pub terminated: bool,
    /// Ended by the over-speed trip.
    pub tripped: bool,
    /// Mean and turbulence intensity (std / mean) of the episode's true wind.
    pub mean_wind_m_s: f64,
    pub wind_ti: f64,
    pub total_reward: f64,
    pub mean_power_w: f64,
    pub mean_tsr: f64,
    pub mean_rotor_speed_rad_s: f64,
    pub min_rotor_speed_rad_s: f64,
    pub max_rotor_speed_rad_s: f64,
    /// Time with the rotor above rated speed and above 1.1 x rated, s.
    pub time_above_rated_s: f64,
    pub time_above_1p1_rated_s: f64,
    pub mean_pitch_rad: f64,
    pub mean_torque_nm: f64,
    pub aero_energy_j: f64,
    pub electrical_energy_j: f64,
    /// Generator losses, `(1 - eta)` times the generator's mechanical energy, J.
    pub loss_energy_j: f64,
    /// Rotor kinetic energy at the end minus at the start, J.
    pub delta_kinetic_energy_j: f64,
    /// Episode mean of `eta rho A Cp_max u^3 / 2` on the true wind at the steps' ends: what no
    /// controller can beat without borrowing rotor energy, W.
    pub cp_max_bound_w: f64,
    /// `mean_power_w / cp_max_bound_w`.
    pub capture_fraction: f64,
    pub overspeed_steps: usize,
    pub overpower_steps: usize,
    pub pitch_saturated_steps: usize,
    pub torque_saturated_steps: usize,
    pub invalid_action_steps: usize,
    /// Sum of |pitch change|, rad, and |torque change|, N m.
    pub pitch_travel_rad: f64,
    pub torque_travel_nm: f64,
    pub mean_thrust_n: f64,
    pub max_thrust_n: f64,
    pub mean_flap_moment_nm: f64,
    pub std_flap_moment_nm: f64,
    pub max_flap_moment_nm: f64,
    /// Means of the rotor-total |Fx|, |Fy|, |Fz|, N (in-plane: BEM aerodynamics only).
    pub mean_abs_rotor_force_n: [f64; 3],
    /// Means of the rotor's |My|, |Mz| (tilt and yaw), N m (BEM aerodynamics only).
    pub mean_abs_rotor_moment_nm: [f64; 2],
    /// Means of the reference blade's hub-frame |Fx|, |Fy|, |Fz|, N (BEM aerodynamics only).
    pub mean_abs_blade_force_n: [f64; 3],
    /// Mean |dFx/dt| of the rotor thrust, N/s.
    pub mean_abs_fx_rate_n_s: f64,
}

impl EpisodeSummary {
    /// Adds one step's sums (means are divided out at the end of the episode).
    fn add_step(
        &mut self,
        o: &Outcome,
        st: &PlantState,
        before: (f64, f64),
        bound: f64,
        speeds: (f64, bool),
    ) {
        self.steps += 1;
        self.total_reward += o.reward;
        self.mean_power_w += o.info.electrical_power_w;
        self.mean_tsr += o.tsr;
        let w = st.rotor_speed_rad_s;
        self.mean_rotor_speed_rad_s += w;
        self.min_rotor_speed_rad_s = self.min_rotor_speed_rad_s.min(w);
        self.max_rotor_speed_rad_s = self.max_rotor_speed_rad_s.max(w);
        self.time_above_rated_s += f64::from(u8::from(w > speeds.0));
        self.time_above_1p1_rated_s += f64::from(u8::from(w > 1.1 * speeds.0));
        self.tripped |= speeds.1 && o.terminated && o.info.overspeed;
        self.mean_pitch_rad += st.pitch_rad;
        self.mean_torque_nm += st.generator_torque_nm;
        self.cp_max_bound_w += bound;
        self.overspeed_steps += usize::from(o.info.overspeed);
        self.overpower_steps += usize::from(o.info.overpower);
        self.pitch_saturated_steps +=
            usize::from(o.info.pitch_saturation.rate || o.info.pitch_saturation.range);
        self.torque_saturated_steps +=
            usize::from(o.info.torque_saturation.rate || o.info.torque_saturation.range);
        self.invalid_action_steps += usize::from(o.invalid_action);
        self.pitch_travel_rad += (st.pitch_rad - before.0).abs();
        self.torque_travel_nm += (st.generator_torque_nm - before.1).abs();
        let l = &o.info.loads;
        self.mean_thrust_n += l.thrust_n;
        self.max_thrust_n = self.max_thrust_n.max(l.thrust_n);
        self.mean_flap_moment_nm += l.flap_moment_nm;
        self.max_flap_moment_nm = self.max_flap_moment_nm.max(l.flap_moment_nm);
        for (acc, f) in self.mean_abs_rotor_force_n.iter_mut().zip(l.rotor_force_n) {
            *acc += f.abs();
        }
        for (acc, m) in self
            .mean_abs_rotor_moment_nm
            .iter_mut()
            .zip(l.rotor_moment_nm)
        {
            *acc += m.abs();
        }
        for (acc, f) in self.mean_abs_blade_force_n.iter_mut().zip(l.blade_force_n) {
            *acc += f.abs();
        }
        self.mean_abs_fx_rate_n_s += o.thrust_rate_n_s.abs();
    }
}

/// Sums of squares and of the wind over an episode, for its spreads.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    wind: f64,
    wind_sq: f64,
    flap_sq: f64,
}

impl EpisodeSummary {
    /// Turns the per-step sums into means and spreads at the episode's end.
    fn finish(&mut self, sums: &Sums, dt: f64, end: &PlantState, p: &TurbineParams, ke0: f64) {
        let n = self.steps as f64;
        for v in [
            &mut self.mean_power_w,
            &mut self.mean_tsr,
            &mut self.mean_rotor_speed_rad_s,
            &mut self.mean_pitch_rad,
            &mut self.mean_torque_nm,
            &mut self.cp_max_bound_w,
            &mut self.mean_thrust_n,
            &mut self.mean_flap_moment_nm,
            &mut self.mean_abs_fx_rate_n_s,
        ] {
            *v /= n;
        }
        self.time_above_rated_s *= dt;
        self.time_above_1p1_rated_s *= dt;
        self.mean_abs_rotor_force_n.iter_mut().for_each(|v| *v /= n);
        self.mean_abs_rotor_moment_nm
            .iter_mut()
            .for_each(|v| *v /= n);
        self.mean_abs_blade_force_n.iter_mut().for_each(|v| *v /= n);
        self.mean_wind_m_s = sums.wind / n;
        self.wind_ti = (sums.wind_sq / n - self.mean_wind_m_s.powi(2))
            .max(0.0)
            .sqrt()
            / self.mean_wind_m_s;
        self.std_flap_moment_nm = (sums.flap_sq / n - self.mean_flap_moment_nm.powi(2))
            .max(0.0)
            .sqrt();
        self.aero_energy_j = end.aero_energy_j;
        self.electrical_energy_j = p.generator_efficiency * end.generator_energy_j;
        self.loss_energy_j = (1.0 - p.generator_efficiency) * end.generator_energy_j;
        self.delta_kinetic_energy_j = end.kinetic_energy_j(p) - ke0;
        self.capture_fraction = self.mean_power_w / self.cp_max_bound_w;
    }
}

/// A step log: one column per [`LOG_COLUMNS`] entry, one row per step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepLog {
    pub columns: Vec<Vec<f64>>,
}

/// `time`, `reward`, `pitch_rate`, `torque_rate`, then the [`INFO_CHANNELS`].
pub fn log_columns() -> Vec<&'static str> {
    let mut c = vec!["time", "reward", "pitch_rate", "torque_rate"];
    c.extend_from_slice(&INFO_CHANNELS);
    c
}

/// Runs episode `episode` (0: the first) of `seed`'s sequence with `controller`.
pub fn rollout(
    cfg: &Arc<EnvConfig>,
    controller: &mut dyn Controller,
    seed: u64,
    episode: u64,
    log: bool,
) -> Result<(EpisodeSummary, Option<StepLog>)> {
    if cfg.action != ActionForm::Rate || cfg.action_repeat != 1 {
        return Err(PlantError::OutOfRange {
            name: "action_repeat",
            value: cfg.action_repeat as f64,
            expected: "1, with action 'rate': native controllers command rates at every step",
        });
    }
    let mut env = Env::new(Arc::clone(cfg), seed)?;
    if episode > 0 {
        env.reset_at(seed, episode)?;
    }
    let p = &cfg.plant.params;
    let dt = cfg.plant.dt_s;
    let d = cfg.obs_dim();
    let mut obs = vec![0.0; d];
    env.observe(&mut obs);
    let measure = |env: &Env, obs: &[f64]| {
        let s = env.state();
        Measurement {
            rotor_speed_rad_s: s.rotor_speed_rad_s,
            pitch_rad: s.pitch_rad,
            generator_torque_nm: s.generator_torque_nm,
            wind_m_s: obs[0],
            dt_s: dt,
        }
    };
    controller.reset(&measure(&env, &obs));
    let ke0 = env.state().kinetic_energy_j(p);
    let ctx = cfg.reward_context();
    let mut s = EpisodeSummary {
        seed,
        episode,
        min_rotor_speed_rad_s: f64::INFINITY,
        max_rotor_speed_rad_s: f64::NEG_INFINITY,
        ..EpisodeSummary::default()
    };
    let speeds = (p.rated_rotor_speed_rad_s, cfg.speed.trip);
    let mut sums = Sums::default();
    let m = INFO_CHANNELS.len();
    let mut info = vec![0.0; m];
    let mut cols: Vec<Vec<f64>> = if log {
        vec![Vec::with_capacity(cfg.episode_steps); m + 4]
    } else {
        Vec::new()
    };
    let inv_rate = [
        1.0 / p.max_pitch_rate_rad_s,
        1.0 / p.max_generator_torque_rate_nm_s,
    ];
    loop {
        let meas = measure(&env, &obs);
        let (rate_pitch, rate_torque) = controller.act(&meas);
        let action = [rate_pitch * inv_rate[0], rate_torque * inv_rate[1]];
        let (pitch0, torque0) = (env.state().pitch_rad, env.state().generator_torque_nm);
        let k = env.step_index();
        let o = env.step(action, &mut obs)?;
        let st = env.state();
        let bound = Reward::target_power_w(
            cfg.cp_max,
            o.wind_m_s,
            ctx.eta,
            ctx.rho,
            ctx.area_m2,
            f64::INFINITY,
        );
        s.add_step(&o, st, (pitch0, torque0), bound, speeds);
        sums.wind += o.wind_m_s;
        sums.wind_sq += o.wind_m_s * o.wind_m_s;
        sums.flap_sq += o.info.loads.flap_moment_nm.powi(2);
        if log {
            o.write_info(
                st.rotor_speed_rad_s,
                st.pitch_rad,
                st.generator_torque_nm,
                &mut info,
            );
            let head = [
                k as f64 * dt,
                o.reward,
                o.info.pitch_rate_rad_s,
                o.info.torque_rate_nm_s,
            ];
            for (c, v) in cols.iter_mut().zip(head.iter().chain(info.iter())) {
                c.push(*v);
            }
        }
        if o.terminated || o.truncated {
            s.terminated = o.terminated;
            break;
        }
    }
    s.finish(&sums, dt, env.state(), p, ke0);
    Ok((s, log.then_some(StepLog { columns: cols })))
}

/// Runs one episode per `(controller, seed, episode)` job, in parallel.
pub fn rollouts(
    cfg: &Arc<EnvConfig>,
    jobs: Vec<(Box<dyn Controller>, u64, u64)>,
    log: bool,
) -> Result<Vec<(EpisodeSummary, Option<StepLog>)>> {
    jobs.into_par_iter()
        .map(|(mut c, seed, episode)| rollout(cfg, c.as_mut(), seed, episode, log))
        .collect()
}

/// The seeds (first episodes) on which [`pi_reference`] measures the PI.
pub const REFERENCE_SEEDS: std::ops::Range<u64> = 0..8;

/// The seed's PI's episode means on `cfg`'s own winds ([`REFERENCE_SEEDS`]), under the
/// tracking reward (the PI does not see the reward): r2's normalisation. Needs BEM
/// aerodynamics for the blade forces (else they are 0).
pub fn pi_reference(cfg: &EnvConfig) -> Result<LoadReference> {
    let mut c = cfg.clone();
    (c.action, c.action_repeat) = (ActionForm::Rate, 1);
    c.reward = Reward::Tracking(crate::reward::Tracking {
        weight_tsr: 1.0,
        weight_power: 1.0,
    });
    let c = Arc::new(c);
    let jobs = REFERENCE_SEEDS
        .map(|s| {
            (
                Box::new(SeedPi::for_config(&c)) as Box<dyn Controller>,
                s,
                0,
            )
        })
        .collect();
    let runs = rollouts(&c, jobs, false)?;
    let mean = |f: &dyn Fn(&EpisodeSummary) -> f64| {
        runs.iter().map(|(s, _)| f(s)).sum::<f64>() / runs.len() as f64
    };
    Ok(LoadReference {
        power_w: mean(&|s| s.mean_power_w),
        fx_n: mean(&|s| s.mean_abs_rotor_force_n[0]),
        blade_force_n: [0, 1, 2].map(|k| mean(&|s| s.mean_abs_blade_force_n[k])),
        fx_rate_n_s: mean(&|s| s.mean_abs_fx_rate_n_s),
    })
}
