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

use crate::error::{finite, PlantError, Result};
use crate::filter::Sos;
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
pub(crate) const MAX_BATCH_WIND_SAMPLES: usize = 1 << 28;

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

    /// The mean of the episodes' wind: the Kaimal mean, or the series' sample mean.
    pub fn mean_wind_m_s(&self) -> f64 {
        match &self.wind {
            WindSource::Kaimal(k) => k.mean_m_s,
            WindSource::Series(s) => {
                let u = s.speeds();
                u.iter().sum::<f64>() / u.len() as f64
            }
        }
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
    ctx: RewardContext,
    state: PlantState,
    /// Filter delays, one pair per section.
    filter: Vec<[f64; 2]>,
    wind: Vec<f64>,
    noise: ChaCha8Rng,
    seeds: ChaCha8Rng,
    step_index: usize,
    needs_reset: bool,
    wind_raw: f64,
    wind_filtered: f64,
}

/// The start of an episode: its noise stream, initial plant state and first measured wind.
pub(crate) struct EpisodeStart {
    pub noise: ChaCha8Rng,
    pub state: PlantState,
    pub wind_raw: f64,
}

/// Draws the next episode from `seeds`: writes its true wind into `wind`
/// (`episode_steps + 1` samples) and the filter's steady state into `filter`.
pub(crate) fn episode_start(
    cfg: &EnvConfig,
    seeds: &mut ChaCha8Rng,
    wind: &mut [f64],
    filter: &mut [[f64; 2]],
) -> Result<EpisodeStart> {
    let episode_seed = seeds.next_u64();
    let n = cfg.episode_steps + 1;
    if wind.len() != n {
        return Err(PlantError::ShapeMismatch {
            what: "episode wind samples",
            expected: n,
            got: wind.len(),
        });
    }
    match &cfg.wind {
        WindSource::Kaimal(k) => k.generate_into(episode_seed, wind)?,
        WindSource::Series(s) => s.resample_into(0.0, cfg.plant.dt_s, wind),
    }
    let mut noise = ChaCha8Rng::seed_from_u64(episode_seed);
    noise.set_stream(1);
    let r = cfg.plant.aero.radius_m();
    let omega0 = (cfg.tsr_opt * wind[0] / r).max(0.0);
    let p = &cfg.plant.params;
    let tau0 =
        (cfg.region2_k * (p.gearbox_ratio * omega0).powi(2)).clamp(0.0, p.max_generator_torque_nm);
    let pitch0 = cfg
        .initial_pitch_rad
        .clamp(p.min_pitch_rad, p.max_pitch_rad);
    let wind_raw = noisy(&mut noise, wind[0], cfg.noise_sigma_m_s);
    cfg.filter.set_steady(filter, wind_raw);
    Ok(EpisodeStart {
        noise,
        state: PlantState::new(omega0, pitch0, tau0),
        wind_raw,
    })
}

/// Writes an observation (length [`EnvConfig::obs_dim`]) from a plant's measured quantities.
#[inline]
pub(crate) fn write_obs(
    cfg: &EnvConfig,
    wind_filtered: f64,
    rotor_speed_rad_s: f64,
    pitch_rad: f64,
    torque_nm: f64,
    wind_raw: f64,
    out: &mut [f64],
) {
    let c = &cfg.channels;
    out[0] = wind_filtered;
    out[1] = rotor_speed_rad_s;
    let mut i = 2;
    let mut push = |v: f64| {
        out[i] = v;
        i += 1;
    };
    if c.pitch {
        push(pitch_rad);
    }
    if c.torque {
        push(torque_nm);
    }
    if c.wind_raw {
        push(wind_raw);
    }
    if c.tsr {
        push(rotor_speed_rad_s * cfg.plant.aero.radius_m() / wind_filtered.max(0.1));
    }
}

impl Env {
    /// A new environment, reset with `seed`.
    pub fn new(cfg: Arc<EnvConfig>, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let mut env = Self {
            ctx: cfg.reward_context(),
            state: PlantState::default(),
            filter: vec![[0.0; 2]; cfg.filter.sections().len()],
            wind: vec![0.0; cfg.episode_steps + 1],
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
        let start = episode_start(&self.cfg, &mut self.seeds, &mut self.wind, &mut self.filter)?;
        self.noise = start.noise;
        self.state = start.state;
        self.wind_raw = start.wind_raw;
        self.wind_filtered = start.wind_raw;
        self.step_index = 0;
        self.needs_reset = false;
        Ok(())
    }

    /// Writes the current observation into `out` (length [`EnvConfig::obs_dim`]).
    pub fn observe(&self, out: &mut [f64]) {
        let s = &self.state;
        write_obs(
            &self.cfg,
            self.wind_filtered,
            s.rotor_speed_rad_s,
            s.pitch_rad,
            s.generator_torque_nm,
            self.wind_raw,
            out,
        );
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
        self.wind_filtered = cfg.filter.step_delays(&mut self.filter, self.wind_raw);
        let u = self.wind[k + 1];
        let tsr = self.state.rotor_speed_rad_s * (cfg.plant.aero.radius_m() / u.max(0.1));
        let reward = cfg.reward.evaluate(
            &RewardInput {
                tsr,
                electrical_power_w: info.electrical_power_w,
                observed_wind_m_s: self.wind_filtered,
                hub_force_n: info.loads.hub_force_n,
            },
            &self.ctx,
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
pub(crate) fn noisy(rng: &mut ChaCha8Rng, u: f64, sigma: f64) -> f64 {
    let n: f64 = StandardNormal.sample(rng);
    u + sigma * n
}

impl Outcome {
    /// Writes this step's info channels (the order of [`INFO_CHANNELS`]), with the plant's
    /// state after the step.
    pub fn write_info(
        &self,
        rotor_speed_rad_s: f64,
        pitch_rad: f64,
        torque_nm: f64,
        out: &mut [f64],
    ) {
        let l = &self.info.loads;
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let i = &self.info;
        let vals = [
            i.electrical_power_w,
            i.aero_power_w,
            self.tsr,
            rotor_speed_rad_s,
            pitch_rad,
            torque_nm,
            l.thrust_n,
            l.torque_nm,
            l.flap_moment_nm,
            l.edge_moment_nm,
            l.hub_force_n[0],
            l.hub_force_n[1],
            l.hub_force_n[2],
            self.wind_m_s,
            self.wind_filtered_m_s,
            flag(i.pitch_saturation.rate || i.pitch_saturation.range),
            flag(i.torque_saturation.rate || i.torque_saturation.range),
            flag(i.overspeed),
            flag(i.overpower),
            flag(self.invalid_action),
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }
}
