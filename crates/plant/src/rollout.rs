//! Whole-episode rollouts of native controllers, in parallel, with per-episode summaries and,
//! on request, full step logs.

use std::sync::Arc;

use rayon::prelude::*;

use crate::controller::{normalised_action, Controller, Measurement, SeedPi};
use crate::env::{ActionForm, Env, EnvConfig, INFO_CHANNELS};
use crate::error::Result;
use crate::reward::{LoadReference, Reward};
pub use crate::summary::EpisodeSummary;
use crate::summary::{EpisodeStart, StepRecord, Summariser};

/// A step log: one column per [`LOG_COLUMNS`] entry, one row per step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepLog {
    pub columns: Vec<Vec<f64>>,
}

/// `time`, `reward`, `pitch_rate`, `torque_rate`, the [`INFO_CHANNELS`], then the episode's
/// start (`initial_rotor_speed`, `initial_pitch`, `initial_torque`, constant columns): what
/// [`crate::summary::summarise_log`] reads, as in the evaluations' step logs.
pub fn log_columns() -> Vec<&'static str> {
    let mut c = vec!["time", "reward", "pitch_rate", "torque_rate"];
    c.extend_from_slice(&INFO_CHANNELS);
    c.extend_from_slice(&LOG_START_COLUMNS);
    c
}

/// The step log's columns of the episode's start, after the info channels.
pub const LOG_START_COLUMNS: [&str; 3] = ["initial_rotor_speed", "initial_pitch", "initial_torque"];

/// Runs episode `episode` (0: the first) of `seed`'s sequence with `controller`.
pub fn rollout(
    cfg: &Arc<EnvConfig>,
    controller: &mut dyn Controller,
    seed: u64,
    episode: u64,
    log: bool,
) -> Result<(EpisodeSummary, Option<StepLog>)> {
    cfg.check_rate_actions()?;
    let mut env = Env::new_at(Arc::clone(cfg), seed, episode)?;
    play(&mut env, controller, seed, episode, log)
}

/// Plays `env`'s current episode (episode `episode` of `seed`'s sequence) to its end.
fn play(
    env: &mut Env,
    controller: &mut dyn Controller,
    seed: u64,
    episode: u64,
    log: bool,
) -> Result<(EpisodeSummary, Option<StepLog>)> {
    let cfg = Arc::clone(env.config());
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
            tower_top_fa_acc_m_s2: crate::env::tower_top_fa_acc_m_s2(&cfg, &s.structure),
            dt_s: dt,
        }
    };
    controller.reset(&measure(env, &obs));
    let st0 = env.state();
    let start = EpisodeStart {
        rotor_speed_rad_s: st0.rotor_speed_rad_s,
        pitch_rad: st0.pitch_rad,
        torque_nm: st0.generator_torque_nm,
    };
    let mut acc = Summariser::new(cfg.as_ref(), start);
    let m = INFO_CHANNELS.len();
    let mut info = vec![0.0; m];
    let mut cols: Vec<Vec<f64>> = if log {
        vec![Vec::with_capacity(cfg.episode_steps); m + 4 + LOG_START_COLUMNS.len()]
    } else {
        Vec::new()
    };
    loop {
        let meas = measure(env, &obs);
        let action = normalised_action(p, controller.act(&meas));
        let k = env.step_index();
        let o = env.step(action, &mut obs)?;
        let st = env.state();
        acc.add(&StepRecord::from_outcome(&o, st));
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
            let tail = [start.rotor_speed_rad_s, start.pitch_rad, start.torque_nm];
            for (c, v) in cols
                .iter_mut()
                .zip(head.iter().chain(info.iter()).chain(tail.iter()))
            {
                c.push(*v);
            }
        }
        if o.terminated || o.truncated {
            break;
        }
    }
    let end = env.state();
    let mut s = acc.finish(Some((end.aero_energy_j, end.generator_energy_j)));
    (s.seed, s.episode) = (seed, episode);
    Ok((s, log.then_some(StepLog { columns: cols })))
}

/// One rollout job: a controller, the seed of an episode sequence and the episode in it.
pub type Job = (Box<dyn Controller>, u64, u64);

/// Runs one episode per `(controller, seed, episode)` job, in parallel. Consecutive jobs whose
/// episodes are cut from one wind record ([`EnvConfig::episodes_per_record`]) run on one env,
/// in order, so that the record is made once; the results do not depend on that grouping.
pub fn rollouts(
    cfg: &Arc<EnvConfig>,
    jobs: Vec<Job>,
    log: bool,
) -> Result<Vec<(EpisodeSummary, Option<StepLog>)>> {
    cfg.check_rate_actions()?;
    let per_record = cfg.episodes_per_record.max(1) as u64;
    let mut groups: Vec<Vec<Job>> = Vec::new();
    for job in jobs {
        let record = |j: &Job| (j.1, j.2 / per_record);
        match groups.last_mut() {
            Some(g) if per_record > 1 && g.last().map(record) == Some(record(&job)) => g.push(job),
            _ => groups.push(vec![job]),
        }
    }
    let runs: Vec<Vec<_>> = groups
        .into_par_iter()
        .map(|group| {
            let mut env: Option<Env> = None;
            group
                .into_iter()
                .map(|(mut c, seed, episode)| {
                    let env = match env.as_mut() {
                        Some(e) => {
                            e.reset_at(seed, episode)?;
                            e
                        }
                        None => env.insert(Env::new_at(Arc::clone(cfg), seed, episode)?),
                    };
                    play(env, c.as_mut(), seed, episode, log)
                })
                .collect::<Result<Vec<_>>>()
        })
        .collect::<Result<_>>()?;
    Ok(runs.into_iter().flatten().collect())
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
        tower_my_rate_nm_s: mean(&|s| s.mean_abs_tower_my_rate_nm_s),
    })
}
