//! The control environment: one turbine in turbulent wind, observed through noise and a
//! Butterworth filter, stepped with normalised actuator-rate actions; and a batch of them.
//!
//! - Observation: `[u_filtered, omega]`, then the optional channels in the order pitch (rad),
//!   generator torque (N m), raw measured wind (m/s), tip-speed ratio (on the filtered wind).
//! - Action: `[pitch rate, torque rate]` in [-1, 1], scaled by the rate limits. Values outside
//!   are clipped; NaN counts as 0 and raises the `invalid_action` flag. Neither reaches the state.
//! - Episodes end by truncation after `episode_steps`, or by termination on over-speed or
//!   over-power where enabled. The batch resets finished sub-envs on their next step
//!   (Gymnasium's NEXT_STEP autoreset: that step ignores the action and returns the first
//!   observation of the new episode with zero reward).

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::error::{finite, PlantError, Result};
use crate::filter::{Sos, SosState};
use crate::plant::{PlantConfig, PlantState, StepInfo};
use crate::reward::{Reward, RewardContext, RewardInput};
use crate::wind::{Kaimal, TurbulenceClass, WindSeries};

/// Where each episode's wind comes from.
#[derive(Clone, Debug)]
pub enum WindSource {
    /// A new Kaimal record per episode, seeded by the episode seed.
    Kaimal(Kaimal),
    /// The same record every episode (resampled at the plant's dt from t = 0).
    Series(Arc<WindSeries>),
}

/// Optional observation channels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Channels {
    pub pitch: bool,
    pub torque: bool,
    pub wind_raw: bool,
    pub tsr: bool,
}

/// Everything fixed about an environment.
#[derive(Clone, Debug)]
pub struct EnvConfig {
    pub plant: PlantConfig,
    pub wind: WindSource,
    pub noise_sigma_m_s: f64,
    pub filter: Sos,
    pub episode_steps: usize,
    pub reward: Reward,
    pub channels: Channels,
    /// The rotor's optimum, used by the reward, the initial state and the Cp_max bound.
    pub tsr_opt: f64,
    pub cp_max: f64,
    /// Initial pitch, rad; the initial rotor speed puts the rotor at `tsr_opt` in the first
    /// wind sample, and the initial torque is `region2_k (N omega)^2` (`region2_k` generator
    /// side, N m / (rad/s)^2).
    pub initial_pitch_rad: f64,
    pub region2_k: f64,
}

/// The longest episode, in steps.
pub const MAX_EPISODE_STEPS: usize = 50_000_000;
/// The most wind samples a batch may hold (8 bytes each).
const MAX_BATCH_WIND_SAMPLES: usize = 1 << 28;

/// Per-step info channels, in the order of [`INFO_CHANNELS`].
pub const INFO_CHANNELS: [&str; 20] = [
    "power",
    "aero_power",
    "tsr",
    "rotor_speed",
    "pitch",
    "torque",
    "thrust",
    "aero_torque",
    "flap_moment",
    "edge_moment",
    "fx",
    "fy",
    "fz",
    "wind",
    "wind_filtered",
    "pitch_saturated",
    "torque_saturated",
    "overspeed",
    "overpower",
    "invalid_action",
];

impl EnvConfig {
    /// The seed's setup around `plant`: measurement noise 0.1 m/s, the 5th-order Butterworth at
    /// 0.25 Hz, 100-s episodes, no extra channels, initial pitch 0, and the initial torque from
    /// the optimal-torque gain `K = rho pi R^5 Cp_max / (2 tsr_opt^3 N^3)` (generator side).
    pub fn seed_setup(
        plant: PlantConfig,
        wind: WindSource,
        reward: Reward,
        tsr_opt: f64,
        cp_max: f64,
    ) -> Result<Self> {
        let dt = plant.dt_s;
        let p = &plant.params;
        let r = plant.aero.radius_m();
        let region2_k = 0.5 * p.air_density_kg_m3 * std::f64::consts::PI * r.powi(5) * cp_max
            / tsr_opt.powi(3)
            / p.gearbox_ratio.powi(3);
        Ok(Self {
            filter: Sos::butter_lowpass(5, 0.25, 1.0 / dt)?,
            episode_steps: (100.0 / dt).round() as usize,
            plant,
            wind,
            noise_sigma_m_s: 0.1,
            reward,
            channels: Channels::default(),
            tsr_opt,
            cp_max,
            initial_pitch_rad: 0.0,
            region2_k,
        })
    }

    /// Kaimal turbulence spanning `episode_steps` of `dt_s`.
    pub fn kaimal_wind(
        mean_m_s: f64,
        class: TurbulenceClass,
        hub_height_m: f64,
        episode_steps: usize,
        dt_s: f64,
    ) -> WindSource {
        WindSource::Kaimal(Kaimal {
            mean_m_s,
            class,
            hub_height_m,
            duration_s: episode_steps as f64 * dt_s,
            dt_s,
        })
    }

    pub fn obs_dim(&self) -> usize {
        let c = &self.channels;
        2 + usize::from(c.pitch)
            + usize::from(c.torque)
            + usize::from(c.wind_raw)
            + usize::from(c.tsr)
    }

    pub fn validate(&self) -> Result<()> {
        self.plant.params.validate()?;
        self.reward.validate()?;
        if self.reward.needs_loads() && !self.plant.aero.is_bem() {
            return Err(PlantError::OutOfRange {
                name: "reward",
                value: 0.0,
                expected: "the load reward needs BEM aerodynamics (hub-frame forces)",
            });
        }
        if !(self.noise_sigma_m_s.is_finite() && self.noise_sigma_m_s >= 0.0) {
            return Err(PlantError::OutOfRange {
                name: "noise sigma",
                value: self.noise_sigma_m_s,
                expected: "finite and >= 0",
            });
        }
        if !(1..=MAX_EPISODE_STEPS).contains(&self.episode_steps) {
            return Err(PlantError::OutOfRange {
                name: "episode_steps",
                value: self.episode_steps as f64,
                expected: "1 to 50,000,000",
            });
        }
        finite("initial pitch", self.initial_pitch_rad)?;
        for (name, v) in [("tsr_opt", self.tsr_opt), ("cp_max", self.cp_max)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlantError::OutOfRange {
                    name,
                    value: v,
                    expected: "finite and > 0",
                });
            }
        }
        if let WindSource::Kaimal(k) = &self.wind {
            let need = self.episode_steps as f64 * self.plant.dt_s;
            if (k.dt_s - self.plant.dt_s).abs() > 1e-12 || (k.duration_s - need).abs() > 1e-9 {
                return Err(PlantError::OutOfRange {
                    name: "Kaimal record",
                    value: k.duration_s,
                    expected: "dt and duration equal to the episode's",
                });
            }
        }
        Ok(())
    }

    pub fn reward_context(&self) -> RewardContext {
        let p = &self.plant.params;
        let r = self.plant.aero.radius_m();
        RewardContext {
            tsr_opt: self.tsr_opt,
            cp_max: self.cp_max,
            eta: p.generator_efficiency,
            rho: p.air_density_kg_m3,
            area_m2: std::f64::consts::PI * r * r,
            rated_w: p.rated_power_w,
        }
    }
}

/// Result of one step besides the observation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    /// This step was an autoreset: the action was ignored.
    pub reset: bool,
    pub info: StepInfo,
    pub tsr: f64,
    pub wind_m_s: f64,
    pub wind_filtered_m_s: f64,
    pub invalid_action: bool,
}

/// One environment.
#[derive(Clone, Debug)]
pub struct Env {
    cfg: Arc<EnvConfig>,
    state: PlantState,
    filter: SosState,
    wind: Vec<f64>,
    noise: ChaCha8Rng,
    seeds: ChaCha8Rng,
    step_index: usize,
    needs_reset: bool,
    wind_raw: f64,
    wind_filtered: f64,
}

impl Env {
    /// A new environment, reset with `seed`.
    pub fn new(cfg: Arc<EnvConfig>, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let mut env = Self {
            state: PlantState::default(),
            filter: SosState::zeros(&cfg.filter),
            wind: Vec::new(),
            noise: ChaCha8Rng::seed_from_u64(0),
            seeds: ChaCha8Rng::seed_from_u64(seed),
            step_index: 0,
            needs_reset: false,
            wind_raw: 0.0,
            wind_filtered: 0.0,
            cfg,
        };
        env.reset(Some(seed))?;
        Ok(env)
    }

    pub fn config(&self) -> &Arc<EnvConfig> {
        &self.cfg
    }

    pub fn state(&self) -> &PlantState {
        &self.state
    }

    pub fn step_index(&self) -> usize {
        self.step_index
    }

    /// The true wind of the current episode, one sample per step boundary.
    pub fn episode_wind(&self) -> &[f64] {
        &self.wind
    }

    /// Starts a new episode. `Some(seed)` reseeds the episode sequence; `None` continues it.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        if let Some(s) = seed {
            self.seeds = ChaCha8Rng::seed_from_u64(s);
        }
        let episode_seed = self.seeds.next_u64();
        let cfg = Arc::clone(&self.cfg);
        let n = cfg.episode_steps + 1;
        match &cfg.wind {
            WindSource::Kaimal(k) => k.generate_into(episode_seed, &mut self.wind)?,
            WindSource::Series(s) => self.wind = s.resample(0.0, cfg.plant.dt_s, n),
        }
        if self.wind.len() != n {
            return Err(PlantError::ShapeMismatch {
                what: "episode wind samples",
                expected: n,
                got: self.wind.len(),
            });
        }
        self.noise = ChaCha8Rng::seed_from_u64(episode_seed);
        self.noise.set_stream(1);
        let r = cfg.plant.aero.radius_m();
        let omega0 = (cfg.tsr_opt * self.wind[0] / r).max(0.0);
        let n_gb = cfg.plant.params.gearbox_ratio;
        let tau0 = (cfg.region2_k * (n_gb * omega0).powi(2))
            .clamp(0.0, cfg.plant.params.max_generator_torque_nm);
        let pitch0 = cfg.initial_pitch_rad.clamp(
            cfg.plant.params.min_pitch_rad,
            cfg.plant.params.max_pitch_rad,
        );
        self.state = PlantState::new(omega0, pitch0, tau0);
        self.wind_raw = self.measure(0);
        self.filter = SosState::steady(&cfg.filter, self.wind_raw);
        self.wind_filtered = self.wind_raw;
        self.step_index = 0;
        self.needs_reset = false;
        Ok(())
    }

    fn measure(&mut self, k: usize) -> f64 {
        noisy(&mut self.noise, self.wind[k], self.cfg.noise_sigma_m_s)
    }

    /// Writes the current observation into `out` (length [`EnvConfig::obs_dim`]).
    pub fn observe(&self, out: &mut [f64]) {
        let c = &self.cfg.channels;
        out[0] = self.wind_filtered;
        out[1] = self.state.rotor_speed_rad_s;
        let mut i = 2;
        let mut push = |v: f64| {
            out[i] = v;
            i += 1;
        };
        if c.pitch {
            push(self.state.pitch_rad);
        }
        if c.torque {
            push(self.state.generator_torque_nm);
        }
        if c.wind_raw {
            push(self.wind_raw);
        }
        if c.tsr {
            push(
                self.state.rotor_speed_rad_s * self.cfg.plant.aero.radius_m()
                    / self.wind_filtered.max(0.1),
            );
        }
    }

    /// One step with a normalised action; writes the next observation into `obs`.
    pub fn step(&mut self, action: [f64; 2], obs: &mut [f64]) -> Result<Outcome> {
        if self.needs_reset {
            self.reset(None)?;
            self.observe(obs);
            return Ok(Outcome {
                reset: true,
                wind_m_s: self.wind[0],
                wind_filtered_m_s: self.wind_filtered,
                ..Outcome::default()
            });
        }
        let invalid_action = action.iter().any(|a| a.is_nan());
        // Out-of-range actions reach the actuators, which clip them and flag the saturation.
        let a = action.map(|v| if v.is_nan() { 0.0 } else { v });
        let cfg: &EnvConfig = &self.cfg;
        let p = &cfg.plant.params;
        let (rate_pitch, rate_torque) = (
            a[0] * p.max_pitch_rate_rad_s,
            a[1] * p.max_generator_torque_rate_nm_s,
        );
        let k = self.step_index;
        let info = cfg.plant.step(
            &mut self.state,
            self.wind[k],
            self.wind[k + 1],
            rate_pitch,
            rate_torque,
        )?;
        self.step_index += 1;
        self.wind_raw = noisy(&mut self.noise, self.wind[k + 1], cfg.noise_sigma_m_s);
        self.wind_filtered = self.filter.step(&cfg.filter, self.wind_raw);
        let u = self.wind[k + 1];
        let tsr = self.state.rotor_speed_rad_s * (cfg.plant.aero.radius_m() / u.max(0.1));
        let reward = cfg.reward.evaluate(
            &RewardInput {
                tsr,
                electrical_power_w: info.electrical_power_w,
                observed_wind_m_s: self.wind_filtered,
                hub_force_n: info.loads.hub_force_n,
            },
            &cfg.reward_context(),
        );
        let terminated = (cfg.plant.terminate_on_overspeed && info.overspeed)
            || (cfg.plant.terminate_on_overpower && info.overpower);
        let truncated = !terminated && self.step_index >= cfg.episode_steps;
        self.needs_reset = terminated || truncated;
        self.observe(obs);
        Ok(Outcome {
            reward,
            terminated,
            truncated,
            reset: false,
            info,
            tsr,
            wind_m_s: u,
            wind_filtered_m_s: self.wind_filtered,
            invalid_action,
        })
    }
}

/// `u` plus white noise of standard deviation `sigma`.
#[inline]
fn noisy(rng: &mut ChaCha8Rng, u: f64, sigma: f64) -> f64 {
    let n: f64 = StandardNormal.sample(rng);
    u + sigma * n
}

/// Writes one step's info channels (the order of [`INFO_CHANNELS`]).
pub fn write_info(o: &Outcome, s: &PlantState, out: &mut [f64]) {
    let l = &o.info.loads;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    let i = &o.info;
    let vals = [
        i.electrical_power_w,
        i.aero_power_w,
        o.tsr,
        s.rotor_speed_rad_s,
        s.pitch_rad,
        s.generator_torque_nm,
        l.thrust_n,
        l.torque_nm,
        l.flap_moment_nm,
        l.edge_moment_nm,
        l.hub_force_n[0],
        l.hub_force_n[1],
        l.hub_force_n[2],
        o.wind_m_s,
        o.wind_filtered_m_s,
        flag(i.pitch_saturation.rate || i.pitch_saturation.range),
        flag(i.torque_saturation.rate || i.torque_saturation.range),
        flag(i.overspeed),
        flag(i.overpower),
        flag(o.invalid_action),
    ];
    out[..vals.len()].copy_from_slice(&vals);
}

/// Outputs of one batch step, preallocated by the caller.
pub struct BatchOutputs<'a> {
    /// `n * obs_dim`.
    pub obs: &'a mut [f64],
    pub rewards: &'a mut [f64],
    pub terminated: &'a mut [bool],
    pub truncated: &'a mut [bool],
    /// `n * INFO_CHANNELS.len()`.
    pub info: &'a mut [f64],
}

/// `n` environments stepped in parallel (rayon), one seed each.
#[derive(Clone, Debug)]
pub struct BatchEnv {
    cfg: Arc<EnvConfig>,
    envs: Vec<Env>,
}

impl BatchEnv {
    /// Sub-env `i` is seeded with `seed + i`.
    pub fn new(cfg: Arc<EnvConfig>, n: usize, seed: u64) -> Result<Self> {
        // Each sub-env holds its episode's wind: bound the memory before allocating it.
        let samples = n.checked_mul(cfg.episode_steps + 1);
        if n == 0 || samples.is_none_or(|s| s > MAX_BATCH_WIND_SAMPLES) {
            return Err(PlantError::OutOfRange {
                name: "num_envs",
                value: n as f64,
                expected: ">= 1, with num_envs * (episode_steps + 1) <= 2^28 wind samples (2 GiB)",
            });
        }
        let envs = (0..n as u64)
            .into_par_iter()
            .map(|i| Env::new(Arc::clone(&cfg), seed.wrapping_add(i)))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { cfg, envs })
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    pub fn config(&self) -> &Arc<EnvConfig> {
        &self.cfg
    }

    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Resets every sub-env (`Some(seed)`: sub-env `i` gets `seed + i`) and writes the
    /// observations into `obs` (`n * obs_dim`).
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> Result<()> {
        let d = self.cfg.obs_dim();
        expect_len("observation buffer", self.envs.len() * d, obs.len())?;
        self.envs
            .par_iter_mut()
            .zip(obs.par_chunks_mut(d))
            .enumerate()
            .try_for_each(|(i, (env, o))| {
                env.reset(seed.map(|s| s.wrapping_add(i as u64)))?;
                env.observe(o);
                Ok(())
            })
    }

    /// Steps every sub-env with its row of `actions` (`n * 2`).
    pub fn step(&mut self, actions: &[f64], out: &mut BatchOutputs<'_>) -> Result<()> {
        let n = self.envs.len();
        let d = self.cfg.obs_dim();
        let m = INFO_CHANNELS.len();
        expect_len("actions (num_envs x 2)", n * 2, actions.len())?;
        expect_len("observation buffer", n * d, out.obs.len())?;
        expect_len("reward buffer", n, out.rewards.len())?;
        expect_len("terminated buffer", n, out.terminated.len())?;
        expect_len("truncated buffer", n, out.truncated.len())?;
        expect_len("info buffer", n * m, out.info.len())?;
        let chunk = (n / (4 * rayon::current_num_threads())).max(64);
        self.envs
            .par_chunks_mut(chunk)
            .zip(actions.par_chunks(2 * chunk))
            .zip(out.obs.par_chunks_mut(d * chunk))
            .zip(out.rewards.par_chunks_mut(chunk))
            .zip(out.terminated.par_chunks_mut(chunk))
            .zip(out.truncated.par_chunks_mut(chunk))
            .zip(out.info.par_chunks_mut(m * chunk))
            .try_for_each(|((((((envs, act), obs), rew), term), trunc), info)| {
                for (k, env) in envs.iter_mut().enumerate() {
                    let o = env.step([act[2 * k], act[2 * k + 1]], &mut obs[d * k..d * (k + 1)])?;
                    rew[k] = o.reward;
                    term[k] = o.terminated;
                    trunc[k] = o.truncated;
                    write_info(&o, env.state(), &mut info[m * k..m * (k + 1)]);
                }
                Ok(())
            })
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
