//! Whole-episode rollouts of native controllers, in parallel, with per-episode summaries and,
//! on request, full step logs.

use std::sync::Arc;

use rayon::prelude::*;

use crate::controller::{Controller, Measurement};
use crate::env::{Env, EnvConfig, Outcome, INFO_CHANNELS};
use crate::error::Result;
use crate::plant::PlantState;
use crate::reward::Reward;

/// Per-episode summary. Means are over the episode's steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeSummary {
    pub seed: u64,
    pub steps: usize,
    pub terminated: bool,
    pub total_reward: f64,
    pub mean_power_w: f64,
    pub mean_tsr: f64,
    pub mean_rotor_speed_rad_s: f64,
    pub mean_pitch_rad: f64,
    pub mean_torque_nm: f64,
    pub aero_energy_j: f64,
    pub electrical_energy_j: f64,
    /// Generator losses, `(1 - eta)` times the generator's mechanical energy, J.
    pub loss_energy_j: f64,
    /// Rotor kinetic energy at the end minus at the start, J.
    pub delta_kinetic_energy_j: f64,
    /// Episode mean of `eta rho A Cp_max u^3 / 2` on the true wind: what no controller can
    /// beat without borrowing rotor energy, W.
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
    /// Means of |Fx|, |Fy|, |Fz| of the reference blade, N (BEM aerodynamics only).
    pub mean_abs_hub_force_n: [f64; 3],
}

impl EpisodeSummary {
    /// Adds one step's sums (means are divided out at the end of the episode).
    fn add_step(&mut self, o: &Outcome, st: &PlantState, before: (f64, f64), bound: f64) {
        self.steps += 1;
        self.total_reward += o.reward;
        self.mean_power_w += o.info.electrical_power_w;
        self.mean_tsr += o.tsr;
        self.mean_rotor_speed_rad_s += st.rotor_speed_rad_s;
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
        for (acc, f) in self.mean_abs_hub_force_n.iter_mut().zip(l.hub_force_n) {
            *acc += f.abs();
        }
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

/// Runs one episode of `controller` from `seed`.
pub fn rollout(
    cfg: &Arc<EnvConfig>,
    controller: &mut dyn Controller,
    seed: u64,
    log: bool,
) -> Result<(EpisodeSummary, Option<StepLog>)> {
    let mut env = Env::new(Arc::clone(cfg), seed)?;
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
        ..EpisodeSummary::default()
    };
    let m = INFO_CHANNELS.len();
    let mut info = vec![0.0; m];
    let mut cols: Vec<Vec<f64>> = if log {
        vec![Vec::with_capacity(cfg.episode_steps); m + 4]
    } else {
        Vec::new()
    };
    let mut flap_sq = 0.0;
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
        let u0 = env.episode_wind()[k];
        let o = env.step(action, &mut obs)?;
        let st = env.state();
        let bound =
            Reward::target_power_w(cfg.cp_max, u0, ctx.eta, ctx.rho, ctx.area_m2, f64::INFINITY);
        s.add_step(&o, st, (pitch0, torque0), bound);
        flap_sq += o.info.loads.flap_moment_nm.powi(2);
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
    let n = s.steps as f64;
    for v in [
        &mut s.mean_power_w,
        &mut s.mean_tsr,
        &mut s.mean_rotor_speed_rad_s,
        &mut s.mean_pitch_rad,
        &mut s.mean_torque_nm,
        &mut s.cp_max_bound_w,
        &mut s.mean_thrust_n,
        &mut s.mean_flap_moment_nm,
    ] {
        *v /= n;
    }
    s.mean_abs_hub_force_n.iter_mut().for_each(|v| *v /= n);
    s.std_flap_moment_nm = (flap_sq / n - s.mean_flap_moment_nm.powi(2))
        .max(0.0)
        .sqrt();
    let st = env.state();
    s.aero_energy_j = st.aero_energy_j;
    s.electrical_energy_j = p.generator_efficiency * st.generator_energy_j;
    s.loss_energy_j = (1.0 - p.generator_efficiency) * st.generator_energy_j;
    s.delta_kinetic_energy_j = st.kinetic_energy_j(p) - ke0;
    s.capture_fraction = s.mean_power_w / s.cp_max_bound_w;
    Ok((s, log.then_some(StepLog { columns: cols })))
}

/// Runs one episode per `(controller, seed)` pair, in parallel.
pub fn rollouts(
    cfg: &Arc<EnvConfig>,
    jobs: Vec<(Box<dyn Controller>, u64)>,
    log: bool,
) -> Result<Vec<(EpisodeSummary, Option<StepLog>)>> {
    jobs.into_par_iter()
        .map(|(mut c, seed)| rollout(cfg, c.as_mut(), seed, log))
        .collect()
}
