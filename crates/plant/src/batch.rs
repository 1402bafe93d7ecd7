//! `n` environments in struct-of-arrays form, stepped in parallel over rayon.
//!
//! Sub-envs live in blocks of up to [`LANES`] lanes; within a block every quantity is an array
//! over lanes, and a step runs in two passes over the lanes (the plant; then measurement and
//! outputs), so that the lanes' independent dependency chains overlap. Blocks step in parallel,
//! and a one-block batch steps without the thread pool. Each lane does
//! exactly the floating-point operations of a single [`Env`](crate::env::Env), so the batch
//! equals single envs bit for bit (a test checks it).

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::aero::{AeroLoads, AeroScratch};
use crate::controller::{Controller, ResidualBase};
use crate::env::{
    action_rates, episode_start, noisy, pi_measurement, thrust_rate, write_obs, EnvConfig, Outcome,
    WindRecord, INFO_CHANNELS, MAX_BATCH_WIND_SAMPLES,
};
use crate::error::{PlantError, Result};
use crate::plant::{wrap_azimuth, Integrator, PlantState, StepInfo};
use crate::reward::{RewardContext, RewardInput};
use crate::structure::StructuralState;
use crate::summary::{wind_mean_and_ti, EpisodeStart};

/// Lanes per block.
pub const LANES: usize = 64;

/// How the info buffer of a step is laid out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InfoLayout {
    /// `n * INFO_CHANNELS.len()`: one row per sub-env.
    #[default]
    EnvMajor,
    /// `INFO_CHANNELS.len() * n`: one contiguous row per channel.
    ChannelMajor,
    /// No info: the step does not build it, and the info buffer may be empty.
    Skip,
}

/// An observation buffer's element: `f64`, or `f32` where Gymnasium's spaces ask for it (the
/// cast rounds to nearest, as numpy's `astype(np.float32)` does).
pub trait ObsValue: Copy + Send + Sync + 'static {
    fn from_f64(v: f64) -> Self;
}

impl ObsValue for f64 {
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
}

impl ObsValue for f32 {
    #[inline]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

/// The largest observation: wind and rotor speed, then pitch, torque, raw wind and tsr, and
/// the motion channels.
const MAX_OBS_DIM: usize = 6 + crate::env::MOTION_CHANNELS.len();

/// Where one block writes its info.
enum BlockInfo<'a> {
    /// This block's rows, `len * INFO_CHANNELS.len()`.
    Rows(&'a mut [f64]),
    /// This block's part of each channel's row, `len` values each.
    Channels(Vec<&'a mut [f64]>),
    Skip,
}

/// Where a sub-env's episode comes from and how it starts (what `reset` reports).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeInfo {
    /// The seed of the sub-env's sequence, and the episode's place in it (0: the first).
    pub env_seed: u64,
    pub episode: u64,
    /// Mean and turbulence intensity of the episode's true wind, over its steps.
    pub wind_mean_m_s: f64,
    pub wind_ti: f64,
    pub start: EpisodeStart,
}

/// Outputs of one batch step, preallocated by the caller.
pub struct BatchOutputs<'a, O: ObsValue = f64> {
    /// `n * obs_dim`.
    pub obs: &'a mut [O],
    pub rewards: &'a mut [f64],
    pub terminated: &'a mut [bool],
    pub truncated: &'a mut [bool],
    /// `n * INFO_CHANNELS.len()` (any length with [`InfoLayout::Skip`]).
    pub info: &'a mut [f64],
}

/// Owned output buffers sized for a batch, for Rust callers of [`BatchEnv::step`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchBuffers {
    pub obs: Vec<f64>,
    pub rewards: Vec<f64>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    /// `n * INFO_CHANNELS.len()`, in either [`InfoLayout`].
    pub info: Vec<f64>,
}

impl BatchBuffers {
    pub fn for_batch(env: &BatchEnv) -> Self {
        let n = env.len();
        Self {
            obs: vec![0.0; n * env.config().obs_dim()],
            rewards: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            info: vec![0.0; n * INFO_CHANNELS.len()],
        }
    }

    /// The buffers as the outputs of one step.
    pub fn outputs(&mut self) -> BatchOutputs<'_> {
        BatchOutputs {
            obs: &mut self.obs,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            info: &mut self.info,
        }
    }
}

/// Up to [`LANES`] sub-envs, one array entry per lane.
#[derive(Clone, Debug)]
struct Block {
    len: usize,
    rotor_speed_rad_s: Vec<f64>,
    pitch_rad: Vec<f64>,
    torque_nm: Vec<f64>,
    azimuth_rad: Vec<f64>,
    aero_energy_j: Vec<f64>,
    generator_energy_j: Vec<f64>,
    scratch: Vec<AeroScratch>,
    /// Each lane's structural state (structural plants only).
    structure: Vec<StructuralState>,
    /// Filter delays, `sections` pairs per lane.
    filter: Vec<[f64; 2]>,
    /// The episodes' true wind, time-major: sample `k` of lane `i` at `k * len + i`, so that a
    /// step reads one contiguous row.
    wind: Vec<f64>,
    /// The record a reset cuts its episode from: one for the block, whose lanes take turns, or
    /// with several episodes per record one per lane, kept for the lane's next episodes.
    records: Vec<WindRecord>,
    /// Rotor thrust of each lane's last step, N (NaN at an episode's start).
    last_thrust_n: Vec<f64>,
    last_tower_my_nm: Vec<f64>,
    noise: Vec<ChaCha8Rng>,
    seeds: Vec<ChaCha8Rng>,
    /// The seed each lane's sequence was last seeded with, and its episode in that sequence.
    env_seed: Vec<u64>,
    episode: Vec<u64>,
    /// Each lane's state at its episode's start.
    start: Vec<EpisodeStart>,
    /// Each lane's residual base (the seed's PI or the NREL baseline), run for the residual actions.
    pi: Vec<ResidualBase>,
    /// Reward summed over the plant steps of the current env step.
    reward_sum: Vec<f64>,
    step_index: Vec<usize>,
    needs_reset: Vec<bool>,
    wind_raw: Vec<f64>,
    wind_filtered: Vec<f64>,
    /// Per-step results, kept between the passes of one step.
    outcome: Vec<Outcome>,
    /// This block's info rows (`len * INFO_CHANNELS.len()`), for [`InfoLayout::ChannelMajor`].
    info_rows: Vec<f64>,
}

impl Block {
    fn new(cfg: &EnvConfig, len: usize) -> Self {
        let z = vec![0.0; len];
        Self {
            len,
            rotor_speed_rad_s: z.clone(),
            pitch_rad: z.clone(),
            torque_nm: z.clone(),
            azimuth_rad: z.clone(),
            aero_energy_j: z.clone(),
            generator_energy_j: z.clone(),
            scratch: vec![AeroScratch::default(); len],
            structure: vec![StructuralState::default(); len],
            filter: vec![[0.0; 2]; len * cfg.filter.sections().len()],
            wind: vec![0.0; len * (cfg.episode_steps + 1)],
            records: vec![WindRecord::new(cfg); if cfg.episodes_per_record > 1 { len } else { 1 }],
            last_thrust_n: vec![f64::NAN; len],
            last_tower_my_nm: vec![f64::NAN; len],
            noise: vec![ChaCha8Rng::seed_from_u64(0); len],
            seeds: vec![ChaCha8Rng::seed_from_u64(0); len],
            env_seed: vec![0; len],
            episode: vec![0; len],
            start: vec![EpisodeStart::default(); len],
            pi: vec![ResidualBase::for_config(cfg); len],
            reward_sum: z.clone(),
            step_index: vec![0; len],
            needs_reset: vec![false; len],
            wind_raw: z.clone(),
            wind_filtered: z,
            outcome: vec![Outcome::default(); len],
            info_rows: vec![0.0; len * INFO_CHANNELS.len()],
        }
    }

    /// Starts lane `i`'s next episode; `Some(seed)` reseeds its episode sequence.
    fn reset_lane(&mut self, cfg: &EnvConfig, i: usize, seed: Option<u64>) -> Result<()> {
        if let Some(s) = seed {
            self.seeds[i] = ChaCha8Rng::seed_from_u64(s);
            self.env_seed[i] = s;
            self.episode[i] = 0;
        } else {
            self.episode[i] += 1;
        }
        let ns = cfg.filter.sections().len();
        let slot = i.min(self.records.len() - 1);
        let record = &mut self.records[slot];
        let start = episode_start(
            cfg,
            &mut self.seeds[i],
            record,
            &mut self.filter[i * ns..(i + 1) * ns],
        )?;
        let episode = &record.samples[start.offset..=start.offset + cfg.episode_steps];
        for (row, &u) in self.wind.chunks_exact_mut(self.len).zip(episode) {
            row[i] = u;
        }
        self.noise[i] = start.noise;
        self.rotor_speed_rad_s[i] = start.state.rotor_speed_rad_s;
        self.pitch_rad[i] = start.state.pitch_rad;
        self.torque_nm[i] = start.state.generator_torque_nm;
        self.start[i] = EpisodeStart {
            rotor_speed_rad_s: start.state.rotor_speed_rad_s,
            pitch_rad: start.state.pitch_rad,
            torque_nm: start.state.generator_torque_nm,
        };
        self.azimuth_rad[i] = 0.0;
        self.aero_energy_j[i] = 0.0;
        self.generator_energy_j[i] = 0.0;
        self.scratch[i].reset();
        self.structure[i] = start.state.structure;
        self.last_thrust_n[i] = f64::NAN;
        self.last_tower_my_nm[i] = f64::NAN;
        self.wind_raw[i] = start.wind_raw;
        self.wind_filtered[i] = start.wind_raw;
        self.step_index[i] = 0;
        self.needs_reset[i] = false;
        self.pi[i].reset(&pi_measurement(
            cfg,
            start.state.measured(),
            start.wind_raw,
            &start.state.structure,
        ));
        Ok(())
    }

    fn observe<O: ObsValue>(&self, cfg: &EnvConfig, i: usize, out: &mut [O]) {
        let mut row = [0.0; MAX_OBS_DIM];
        let state = PlantState {
            rotor_speed_rad_s: self.rotor_speed_rad_s[i],
            pitch_rad: self.pitch_rad[i],
            generator_torque_nm: self.torque_nm[i],
            azimuth_rad: self.azimuth_rad[i],
            structure: self.structure[i],
            ..PlantState::default()
        };
        write_obs(
            cfg,
            self.wind_filtered[i],
            &state,
            self.wind_raw[i],
            &mut row,
        );
        for (o, &v) in out.iter_mut().zip(&row) {
            *o = O::from_f64(v);
        }
    }

    /// Lane `i`'s plant step, the operations of [`PlantConfig::step`](crate::plant::PlantConfig::step).
    #[inline]
    fn plant_step(&mut self, cfg: &EnvConfig, i: usize, rates: [f64; 2]) -> Result<StepInfo> {
        let plant = &cfg.plant;
        let p = &plant.params;
        let (k, len) = (self.step_index[i], self.len);
        let (u_now, u_next) = (self.wind[k * len + i], self.wind[(k + 1) * len + i]);
        if plant.integrator == Integrator::Rk4 || plant.structure.is_some() {
            // The general path: the lane's state through the scalar step.
            let mut st = PlantState {
                rotor_speed_rad_s: self.rotor_speed_rad_s[i],
                pitch_rad: self.pitch_rad[i],
                generator_torque_nm: self.torque_nm[i],
                azimuth_rad: self.azimuth_rad[i],
                aero_energy_j: self.aero_energy_j[i],
                generator_energy_j: self.generator_energy_j[i],
                scratch: std::mem::take(&mut self.scratch[i]),
                structure: self.structure[i],
                time_s: k as f64 * plant.dt_s,
            };
            let info = plant.step(&mut st, u_now, u_next, rates[0], rates[1]);
            self.rotor_speed_rad_s[i] = st.rotor_speed_rad_s;
            self.pitch_rad[i] = st.pitch_rad;
            self.torque_nm[i] = st.generator_torque_nm;
            self.azimuth_rad[i] = st.azimuth_rad;
            self.aero_energy_j[i] = st.aero_energy_j;
            self.generator_energy_j[i] = st.generator_energy_j;
            self.scratch[i] = st.scratch;
            self.structure[i] = st.structure;
            return info;
        }
        let act = plant.actuate(self.pitch_rad[i], self.torque_nm[i], rates[0], rates[1]);
        self.pitch_rad[i] = act.pitch_rad;
        self.torque_nm[i] = act.torque_nm;
        let w0 = self.rotor_speed_rad_s[i];
        let loads: AeroLoads = plant.aero.evaluate(
            u_now,
            w0,
            act.pitch_rad,
            self.azimuth_rad[i],
            p.air_density_kg_m3,
            &mut self.scratch[i],
        )?;
        let inc = plant.euler(w0, loads.torque_nm, act.torque_nm);
        self.rotor_speed_rad_s[i] = inc.rotor_speed_rad_s;
        self.azimuth_rad[i] = wrap_azimuth(self.azimuth_rad[i] + inc.d_azimuth_rad);
        self.aero_energy_j[i] += inc.aero_energy_j;
        self.generator_energy_j[i] += inc.generator_energy_j;
        Ok(plant.step_info(&act, loads, &inc))
    }

    /// Pass 1 of a plant step: the actions and the plant, for the `active` lanes.
    fn plant_pass(
        &mut self,
        cfg: &EnvConfig,
        actions: &[f64],
        active: &[bool; LANES],
    ) -> Result<()> {
        for (i, &on) in active.iter().enumerate().take(self.len) {
            if !on {
                continue;
            }
            let (a0, a1) = (actions[2 * i], actions[2 * i + 1]);
            let invalid_action = a0.is_nan() || a1.is_nan();
            let clean = |v: f64| if v.is_nan() { 0.0 } else { v };
            let x = [
                self.rotor_speed_rad_s[i],
                self.pitch_rad[i],
                self.torque_nm[i],
            ];
            let m = pi_measurement(cfg, x, self.wind_filtered[i], &self.structure[i]);
            let rates = action_rates(cfg, &mut self.pi[i], [clean(a0), clean(a1)], &m);
            let info = self.plant_step(cfg, i, rates)?;
            self.step_index[i] += 1;
            self.outcome[i] = Outcome {
                info,
                invalid_action,
                ..Outcome::default()
            };
        }
        Ok(())
    }

    /// Pass 2 of a plant step: the measured and filtered wind, rewards and episode ends of the
    /// `active` lanes; a lane whose episode ends leaves `active`.
    fn measure_pass(&mut self, cfg: &EnvConfig, ctx: &RewardContext, active: &mut [bool; LANES]) {
        let ns = cfg.filter.sections().len();
        let r = cfg.plant.aero.radius_m();
        for (i, on) in active.iter_mut().enumerate().take(self.len) {
            if !*on {
                continue;
            }
            let o = &mut self.outcome[i];
            let u = self.wind[self.step_index[i] * self.len + i];
            self.wind_raw[i] = noisy(&mut self.noise[i], u, cfg.noise_sigma_m_s);
            self.wind_filtered[i] = cfg
                .filter
                .step_delays(&mut self.filter[i * ns..(i + 1) * ns], self.wind_raw[i]);
            let tsr = self.rotor_speed_rad_s[i] * (r / u.max(0.1));
            let thrust = o.info.loads.thrust_n;
            o.thrust_rate_n_s = thrust_rate(self.last_thrust_n[i], thrust, cfg.plant.dt_s);
            self.last_thrust_n[i] = thrust;
            let tower = o.info.structure.tower_base_my_nm;
            let tower_my_rate_nm_s = thrust_rate(self.last_tower_my_nm[i], tower, cfg.plant.dt_s);
            self.last_tower_my_nm[i] = tower;
            (o.reward, o.terminated, o.truncated) = cfg.end_step(
                ctx,
                &o.info,
                &RewardInput {
                    tsr,
                    rotor_speed_rad_s: self.rotor_speed_rad_s[i],
                    electrical_power_w: o.info.electrical_power_w,
                    observed_wind_m_s: self.wind_filtered[i],
                    thrust_n: thrust,
                    thrust_rate_n_s: o.thrust_rate_n_s,
                    blade_force_n: o.info.loads.blade_force_n,
                    tower_my_rate_nm_s,
                },
                self.step_index[i],
            );
            o.tsr = tsr;
            o.wind_m_s = u;
            o.wind_filtered_m_s = self.wind_filtered[i];
            self.reward_sum[i] += o.reward;
            if o.terminated || o.truncated {
                self.needs_reset[i] = true;
                *on = false;
            }
        }
    }

    /// One step of every lane; `actions` is `len * 2`, the outputs are this block's rows.
    fn step<O: ObsValue>(
        &mut self,
        cfg: &EnvConfig,
        ctx: &RewardContext,
        actions: &[f64],
        out: BatchOutputs<'_, O>,
        info: BlockInfo<'_>,
    ) -> Result<()> {
        let d = cfg.obs_dim();
        // Autoresets; the other lanes step `action_repeat` plant steps or to their episode's end.
        let mut active = [false; LANES];
        for (i, on) in active.iter_mut().enumerate().take(self.len) {
            self.reward_sum[i] = 0.0;
            if self.needs_reset[i] {
                self.reset_lane(cfg, i, None)?;
                self.outcome[i] = Outcome {
                    reset: true,
                    wind_m_s: self.wind[i],
                    wind_filtered_m_s: self.wind_filtered[i],
                    ..Outcome::default()
                };
            } else {
                *on = true;
            }
        }
        for _ in 0..cfg.action_repeat {
            if !active[..self.len].iter().any(|&a| a) {
                break;
            }
            self.plant_pass(cfg, actions, &active)?;
            self.measure_pass(cfg, ctx, &mut active);
        }
        for i in 0..self.len {
            let o = &self.outcome[i];
            out.rewards[i] = self.reward_sum[i];
            out.terminated[i] = o.terminated;
            out.truncated[i] = o.truncated;
        }
        let m = INFO_CHANNELS.len();
        let state = |i: usize| {
            (
                self.rotor_speed_rad_s[i],
                self.pitch_rad[i],
                self.torque_nm[i],
            )
        };
        match info {
            BlockInfo::Rows(rows) => {
                for (i, row) in rows.chunks_exact_mut(m).enumerate().take(self.len) {
                    let (w, p, t) = state(i);
                    self.outcome[i].write_info(w, p, t, row);
                }
            }
            BlockInfo::Channels(mut channels) => {
                // Rows into the block's scratch, then one contiguous pass per channel.
                let rows = &mut self.info_rows;
                for (i, row) in rows.chunks_exact_mut(m).enumerate().take(self.len) {
                    let (w, p, t) = state(i);
                    self.outcome[i].write_info(w, p, t, row);
                }
                for (k, channel) in channels.iter_mut().enumerate() {
                    for (dst, row) in channel.iter_mut().zip(rows.chunks_exact(m)) {
                        *dst = row[k];
                    }
                }
            }
            BlockInfo::Skip => {}
        }
        for (i, obs) in out.obs.chunks_exact_mut(d).enumerate().take(self.len) {
            self.observe(cfg, i, obs);
        }
        Ok(())
    }
}

/// `n` environments stepped in parallel (rayon), one seed each, in struct-of-arrays blocks.
#[derive(Clone, Debug)]
pub struct BatchEnv {
    cfg: Arc<EnvConfig>,
    ctx: RewardContext,
    n: usize,
    blocks: Vec<Block>,
}

impl BatchEnv {
    /// Sub-env `i` is seeded with `seed + i`.
    pub fn new(cfg: Arc<EnvConfig>, n: usize, seed: u64) -> Result<Self> {
        cfg.validate()?;
        // Each sub-env holds its episode's wind (and with several episodes per record, the
        // record): bound the memory before allocating it.
        let per_env = if cfg.episodes_per_record > 1 {
            cfg.episode_steps + 1 + cfg.record_samples()
        } else {
            cfg.episode_steps + 1
        };
        let samples = n.checked_mul(per_env);
        if n == 0 || samples.is_none_or(|s| s > MAX_BATCH_WIND_SAMPLES) {
            return Err(PlantError::OutOfRange {
                name: "num_envs",
                value: n as f64,
                expected:
                    ">= 1, with num_envs * (episode_steps + 1) <= 2^28 wind samples (2 GiB), \
                           and with several episodes per record also each env's record",
            });
        }
        let blocks = (0..n.div_ceil(LANES))
            .map(|b| Block::new(&cfg, LANES.min(n - b * LANES)))
            .collect();
        let mut env = Self {
            ctx: cfg.reward_context(),
            cfg,
            n,
            blocks,
        };
        env.reset_all(Some(seed), None)?;
        Ok(env)
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    pub fn config(&self) -> &Arc<EnvConfig> {
        &self.cfg
    }

    /// The true wind of sub-env `i`'s current episode, one sample per step boundary.
    pub fn episode_wind(&self, i: usize) -> Option<Vec<f64>> {
        let b = self.blocks.get(i / LANES)?;
        let l = i % LANES;
        (l < b.len).then(|| b.wind.iter().skip(l).step_by(b.len).copied().collect())
    }

    /// Where sub-env `i`'s current episode comes from and how it starts.
    pub fn episode_info(&self, i: usize) -> Option<EpisodeInfo> {
        let b = self.blocks.get(i / LANES)?;
        let l = i % LANES;
        let wind = self.episode_wind(i)?;
        // The wind at each step's end, as the episode's summary takes it.
        let (wind_mean_m_s, wind_ti) = wind_mean_and_ti(wind.get(1..).unwrap_or_default());
        Some(EpisodeInfo {
            env_seed: b.env_seed[l],
            episode: b.episode[l],
            wind_mean_m_s,
            wind_ti,
            start: b.start[l],
        })
    }

    fn reset_all(&mut self, seed: Option<u64>, obs: Option<&mut [f64]>) -> Result<()> {
        if let Some(s) = seed {
            // Sub-env i gets seed + i: past 2^64 the seeds would wrap onto those of seed 0.
            if s.checked_add(self.n as u64 - 1).is_none() {
                return Err(PlantError::OutOfRange {
                    name: "seed",
                    value: s as f64,
                    expected: "0 to 2^64 - num_envs (sub-env i gets seed + i, which must not wrap)",
                });
            }
        }
        let cfg = &*self.cfg;
        let d = cfg.obs_dim();
        let reset_block = |(b, block): (usize, &mut Block), obs: Option<&mut [f64]>| {
            for i in 0..block.len {
                let lane_seed = seed.map(|s| s + (b * LANES + i) as u64);
                block.reset_lane(cfg, i, lane_seed)?;
            }
            if let Some(o) = obs {
                for i in 0..block.len {
                    block.observe(cfg, i, &mut o[d * i..d * (i + 1)]);
                }
            }
            Ok(())
        };
        match obs {
            Some(obs) => self
                .blocks
                .par_iter_mut()
                .enumerate()
                .zip(obs.par_chunks_mut(d * LANES))
                .try_for_each(|(bb, o)| reset_block(bb, Some(o))),
            None => self
                .blocks
                .par_iter_mut()
                .enumerate()
                .try_for_each(|bb| reset_block(bb, None)),
        }
    }

    /// Resets every sub-env (`Some(seed)`: sub-env `i` gets `seed + i`) and writes the
    /// observations into `obs` (`n * obs_dim`).
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> Result<()> {
        expect_len("observation buffer", self.n * self.cfg.obs_dim(), obs.len())?;
        self.reset_all(seed, Some(obs))
    }

    /// Starts the next episode of each sub-env whose `mask` entry is set (continuing its
    /// sequence, as its autoreset would) and writes its observation row into `obs`
    /// (`n * obs_dim`); the other rows are left as they are. For same-step autoreset on top of
    /// the batch: a sub-env reset here has no pending autoreset.
    pub fn reset_lanes(&mut self, mask: &[bool], obs: &mut [f64]) -> Result<()> {
        let d = self.cfg.obs_dim();
        expect_len("reset mask (num_envs)", self.n, mask.len())?;
        expect_len("observation buffer", self.n * d, obs.len())?;
        let cfg = &*self.cfg;
        for (b, block) in self.blocks.iter_mut().enumerate() {
            for i in 0..block.len {
                let lane = b * LANES + i;
                if mask[lane] {
                    block.reset_lane(cfg, i, None)?;
                    block.observe(cfg, i, &mut obs[d * lane..d * (lane + 1)]);
                }
            }
        }
        Ok(())
    }

    /// Steps every sub-env with its row of `actions` (`n * 2`); the info is env-major.
    pub fn step(&mut self, actions: &[f64], out: &mut BatchOutputs<'_>) -> Result<()> {
        self.step_with(actions, out, InfoLayout::EnvMajor)
    }

    /// [`step`](Self::step) with the info buffer in the given layout, and observations of
    /// either float type.
    pub fn step_with<O: ObsValue>(
        &mut self,
        actions: &[f64],
        out: &mut BatchOutputs<'_, O>,
        layout: InfoLayout,
    ) -> Result<()> {
        let n = self.n;
        let d = self.cfg.obs_dim();
        let m = INFO_CHANNELS.len();
        expect_len("actions (num_envs x 2)", n * 2, actions.len())?;
        expect_len("observation buffer", n * d, out.obs.len())?;
        expect_len("reward buffer", n, out.rewards.len())?;
        expect_len("terminated buffer", n, out.terminated.len())?;
        expect_len("truncated buffer", n, out.truncated.len())?;
        if layout != InfoLayout::Skip {
            expect_len("info buffer", n * m, out.info.len())?;
        }
        let (cfg, ctx) = (&*self.cfg, &self.ctx);
        // Each block's share of the info buffer: its rows, or its part of every channel's row.
        let mut infos: Vec<BlockInfo<'_>> = match layout {
            InfoLayout::EnvMajor => out
                .info
                .chunks_mut(m * LANES)
                .map(BlockInfo::Rows)
                .collect(),
            InfoLayout::ChannelMajor => {
                let mut per_block: Vec<Vec<&mut [f64]>> =
                    self.blocks.iter().map(|_| Vec::with_capacity(m)).collect();
                for channel in out.info.chunks_mut(n) {
                    for (dst, part) in per_block.iter_mut().zip(channel.chunks_mut(LANES)) {
                        dst.push(part);
                    }
                }
                per_block.into_iter().map(BlockInfo::Channels).collect()
            }
            InfoLayout::Skip => self.blocks.iter().map(|_| BlockInfo::Skip).collect(),
        };
        if let ([block], [_]) = (self.blocks.as_mut_slice(), infos.as_slice()) {
            // One block: no work to share, and no hand-off to the thread pool.
            let info = infos.pop().unwrap_or(BlockInfo::Skip);
            return block.step(
                cfg,
                ctx,
                actions,
                BatchOutputs {
                    obs: &mut *out.obs,
                    rewards: &mut *out.rewards,
                    terminated: &mut *out.terminated,
                    truncated: &mut *out.truncated,
                    info: &mut [],
                },
                info,
            );
        }
        self.blocks
            .par_iter_mut()
            .zip(actions.par_chunks(2 * LANES))
            .zip(out.obs.par_chunks_mut(d * LANES))
            .zip(out.rewards.par_chunks_mut(LANES))
            .zip(out.terminated.par_chunks_mut(LANES))
            .zip(out.truncated.par_chunks_mut(LANES))
            .zip(infos)
            .try_for_each(
                |((((((block, act), obs), rewards), terminated), truncated), info)| {
                    block.step(
                        cfg,
                        ctx,
                        act,
                        BatchOutputs {
                            obs,
                            rewards,
                            terminated,
                            truncated,
                            info: &mut [],
                        },
                        info,
                    )
                },
            )
    }
}

fn expect_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(PlantError::ShapeMismatch {
            what,
            expected,
            got,
        })
    }
}
