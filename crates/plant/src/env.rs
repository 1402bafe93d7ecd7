//! The control environment: one turbine in turbulent wind, observed through noise and a
//! Butterworth filter, stepped with normalised actuator-rate actions; and a batch of them.
//!
//! - Observation: `[u_filtered, omega]`, then the optional channels in the order pitch (rad),
//!   generator torque (N m), raw measured wind (m/s), tip-speed ratio (on the filtered wind).
//! - Action ([`ActionForm`]): `[pitch rate, torque rate]` in [-1, 1], scaled by the rate limits
//!   (the seed's; values outside are clipped), or offsets to the seed's PI setpoints. NaN counts
//!   as 0 and raises the `invalid_action` flag; it never reaches the state.
//! - One step of the env is `action_repeat` plant steps with the action held (a decision
//!   interval of `action_repeat * dt`): the reward is their sum, the observation and info are
//!   the last one's, and an episode that ends within the interval ends the step there.
//! - Episodes end by truncation after `episode_steps`, or by termination on over-speed or
//!   over-power where enabled. The batch resets finished sub-envs on their next step
//!   (Gymnasium's NEXT_STEP autoreset: that step ignores the action and returns the first
//!   observation of the new episode with zero reward).

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::controller::{
    optimal_torque_gain, Baseline, Controller, Measurement, ResidualBase, SeedPi,
};
use crate::error::{finite, within, PlantError, Result};
use crate::filter::Sos;
use crate::nrel5mw;
use crate::plant::{PlantConfig, PlantState, StepInfo};
use crate::reward::{Reward, RewardContext, RewardInput, SpeedConstraint};
use crate::structure::{StructuralState, FA, GEN, N_DOF, SS};
use crate::trim::baseline_trim;
use crate::wind::{Kaimal, MeanWind, TurbulenceClass, WindSeries};

/// Where each episode's wind comes from.
#[derive(Clone, Debug)]
pub enum WindSource {
    /// A new Kaimal record per episode (or per [`EnvConfig::episodes_per_record`] episodes),
    /// seeded by the episode seed (of the record's first episode); the episode is its first
    /// `episode_steps + 1` samples (the record may be longer than the episode), or the `j`-th
    /// such window for the record's episode `j`.
    Kaimal(Kaimal),
    /// The same record every episode (resampled at the plant's dt from t = 0).
    Series(Arc<WindSeries>),
}

impl WindSource {
    /// The rotor-effective wind of a rotor of `radius_m` instead of the hub point's: the Kaimal
    /// record averaged over the rotor disc ([`Kaimal::rotor_admittance`]). A plant driven by
    /// one wind speed sees the whole rotor's inflow; the hub point's fluctuations above about
    /// `V / (12 R)` Hz average out over a large rotor. Only synthesised (Kaimal) wind: a
    /// series is played as given (a TurbSim field reduces to its disc average when read).
    /// `None` leaves the source as it is.
    pub fn rotor_effective(self, radius_m: Option<f64>) -> Result<Self> {
        match (self, radius_m) {
            (source, None) => Ok(source),
            (Self::Kaimal(k), Some(r)) => Ok(Self::Kaimal(Kaimal {
                rotor_radius_m: Some(r),
                ..k
            })),
            (Self::Series(_), Some(_)) => Err(PlantError::Unsupported(
                "rotor_effective_wind averages synthesised Kaimal wind over the rotor; a given \
                 wind series is played as it is (read a TurbSim field with its disc radius)"
                    .to_owned(),
            )),
        }
    }
}

/// Where each episode starts.
#[derive(Clone, Debug)]
pub enum InitialState {
    /// The steady state of the baseline's schedule at the episode's first wind sample.
    Trim(Box<Baseline>),
    /// The rotor at `tsr_opt` in the first wind sample, pitch `initial_pitch_rad`, torque
    /// `region2_k (N omega)^2` (the behaviour before trim starts; it may start above rated).
    Optimum,
    /// A given state, as an OpenFAST deck's initial conditions give it: the structure at these
    /// tower-top deflections with no shaft twist, at rest but for the rotor.
    Given(GivenState),
}

/// The initial conditions of [`InitialState::Given`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GivenState {
    pub rotor_speed_rad_s: f64,
    pub pitch_rad: f64,
    pub generator_torque_nm: f64,
    pub tower_top_fa_m: f64,
    pub tower_top_ss_m: f64,
}

/// The residual action's generator-torque scale on the NREL 5-MW, N m (the seed-sized default
/// of [`ActionForm::default_residual_torque_nm`]).
pub const RESIDUAL_TORQUE_NREL5MW_NM: f64 = 4_000.0;

/// What an env's action means.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum ActionForm {
    /// `[pitch rate, torque rate]` as fractions of the rate limits (the seed's form).
    #[default]
    Rate,
    /// A residual around the seed's PI, run inside the env at every plant step: setpoints
    /// `pitch* = PI pitch + a0 pitch_rad` and `torque* = K (N omega)^2 + a1 torque_nm`, the
    /// actuators driven toward them through their rate limits, with `a` clipped to [-1, 1].
    /// `a = 0` is the PI itself, so the default action is a stable controller.
    PiResidual { pitch_rad: f64, torque_nm: f64 },
    /// The same residual around the NREL baseline (`cfg.baseline`), its pitch PI and torque law
    /// run inside the env: `a = 0` is the baseline, over the whole wind range. The torque's
    /// residual never lifts the demand above rated power at the measured speed (nor above the
    /// baseline's own demand where that is higher).
    BaselineResidual { pitch_rad: f64, torque_nm: f64 },
}

impl ActionForm {
    /// `"rate"`, or `"pi_residual"` with the given scales.
    pub fn from_name(
        name: &str,
        pitch_rad: f64,
        torque_nm: f64,
    ) -> std::result::Result<Self, String> {
        match name {
            "rate" => Ok(Self::Rate),
            "pi_residual" => Ok(Self::PiResidual {
                pitch_rad,
                torque_nm,
            }),
            "baseline_residual" => Ok(Self::BaselineResidual {
                pitch_rad,
                torque_nm,
            }),
            other => Err(format!(
                "action must be 'rate', 'pi_residual' or 'baseline_residual', got {other:?}"
            )),
        }
    }

    /// The residual's default torque scale on a turbine: [`RESIDUAL_TORQUE_NREL5MW_NM`] times
    /// its rated generator torque over the NREL 5-MW's ([`crate::TurbineParams::size_ratios`]), so
    /// exactly 4 kN m on the 5-MW.
    pub fn default_residual_torque_nm(params: &crate::TurbineParams) -> f64 {
        RESIDUAL_TORQUE_NREL5MW_NM * params.size_ratios().1
    }

    pub fn name(&self) -> &'static str {
        match self {
            Self::Rate => "rate",
            Self::PiResidual { .. } => "pi_residual",
            Self::BaselineResidual { .. } => "baseline_residual",
        }
    }

    /// The residual's scales `(pitch rad, torque N m)`; `None` for rate actions.
    pub fn residual_scales(&self) -> Option<(f64, f64)> {
        match *self {
            Self::Rate => None,
            Self::PiResidual {
                pitch_rad,
                torque_nm,
            }
            | Self::BaselineResidual {
                pitch_rad,
                torque_nm,
            } => Some((pitch_rad, torque_nm)),
        }
    }
}

/// The motion channels an observation may add (after the other optional ones, in this order),
/// with their units: the generator speed referred to the low-speed shaft, the rotor azimuth
/// (0 = blade 1 up), and the structural plant's tower-top deflections, velocities and
/// accelerations, nacelle pitch acceleration and blade-root out-of-plane moments (coned frame;
/// OpenFAST's names and signs; the accelerations and moments are the last step's, 0 before the
/// first; the moments' aerodynamics from BEM only), and `YawBrTVxp_est`, the fore-aft velocity
/// a controller estimates from the accelerometer
/// ([`crate::structure::StructuralState::fa_velocity_estimate_m_s`]).
pub const MOTION_CHANNELS: [(&str, &str); 13] = [
    ("generator_speed_lss", "rad/s"),
    ("azimuth", "rad"),
    ("TTDspFA", "m"),
    ("TTDspSS", "m"),
    ("YawBrTVxp", "m/s"),
    ("YawBrTVyp", "m/s"),
    ("YawBrTAxp", "m/s^2"),
    ("YawBrTAyp", "m/s^2"),
    ("NcIMURAys", "rad/s^2"),
    ("RootMyc1", "N m"),
    ("RootMyc2", "N m"),
    ("RootMyc3", "N m"),
    ("YawBrTVxp_est", "m/s"),
];
/// The motion channels that only the structural plant moves (all but the first two).
pub const STRUCTURAL_MOTION: usize = 2;

/// Optional observation channels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Channels {
    pub pitch: bool,
    pub torque: bool,
    pub wind_raw: bool,
    pub tsr: bool,
    /// One per [`MOTION_CHANNELS`] entry.
    pub motion: [bool; MOTION_CHANNELS.len()],
}

impl Channels {
    /// Channels by name: `pitch`, `torque`, `wind_raw`, `tsr` and [`MOTION_CHANNELS`].
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> std::result::Result<Self, String> {
        let mut c = Self::default();
        for name in names {
            match name.as_ref() {
                "pitch" => c.pitch = true,
                "torque" => c.torque = true,
                "wind_raw" => c.wind_raw = true,
                "tsr" => c.tsr = true,
                other => {
                    let Some(k) = MOTION_CHANNELS.iter().position(|(n, _)| *n == other) else {
                        let motion: Vec<&str> = MOTION_CHANNELS.iter().map(|(n, _)| *n).collect();
                        return Err(format!(
                            "unknown observation channel {other:?}; known: pitch, torque, \
                             wind_raw, tsr, {}",
                            motion.join(", ")
                        ));
                    };
                    c.motion[k] = true;
                }
            }
        }
        Ok(c)
    }

    /// The observation's column names, in order (the wind and rotor speed first).
    pub fn names(&self) -> Vec<&'static str> {
        let mut v = vec!["wind_filtered", "rotor_speed"];
        for (on, name) in [
            (self.pitch, "pitch"),
            (self.torque, "torque"),
            (self.wind_raw, "wind_raw"),
            (self.tsr, "tsr"),
        ] {
            if on {
                v.push(name);
            }
        }
        for (on, (name, _)) in self.motion.iter().zip(MOTION_CHANNELS) {
            if *on {
                v.push(name);
            }
        }
        v
    }
}

impl std::str::FromStr for InitialState {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "trim" => Ok(Self::Trim(Box::new(Baseline::nrel5mw()))),
            "optimum" => Ok(Self::Optimum),
            "given" => Ok(Self::Given(GivenState::default())),
            other => Err(format!(
                "initial must be 'trim', 'optimum' or 'given', got {other:?}"
            )),
        }
    }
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
    pub speed: SpeedConstraint,
    pub initial: InitialState,
    pub channels: Channels,
    /// The rotor's optimum, used by the reward, the initial state and the Cp_max bound.
    pub tsr_opt: f64,
    pub cp_max: f64,
    /// Initial pitch of [`InitialState::Optimum`], rad.
    pub initial_pitch_rad: f64,
    /// The optimal-torque gain on the generator side, N m / (rad/s)^2, from `tsr_opt` and
    /// `cp_max`: the seed's PI's torque law, the linear law's operating point and
    /// [`InitialState::Optimum`]'s torque.
    pub region2_k: f64,
    pub action: ActionForm,
    /// Plant steps per env step, >= 1.
    pub action_repeat: usize,
    /// The NREL baseline on this turbine: the native "baseline" controller.
    pub baseline: Baseline,
    /// The seed's PI's gains `(Kp s, Ki)` on generator speed ([`SeedPi::for_config`]).
    pub pi_gains: (f64, f64),
    /// How each episode's Kaimal mean is chosen (Kaimal wind only).
    pub mean_wind: MeanWind,
    /// Consecutive episodes cut from one Kaimal record, >= 1 (1: each episode its own record,
    /// the default). With `k`, episodes `r k .. r k + k - 1` of a sequence play the windows
    /// `[j E, (j + 1) E]` (`E = episode_steps`, `j` the episode's place in the record) of the
    /// record seeded by episode `r k`'s seed, whose mean the distribution draws; each episode
    /// keeps its own measurement noise. The record must hold `k E` steps.
    pub episodes_per_record: usize,
}

/// The longest episode, in steps.
pub const MAX_EPISODE_STEPS: usize = 50_000_000;

/// The largest measurement-noise standard deviation, m/s.
pub const MAX_NOISE_SIGMA_M_S: f64 = 10.0;

/// The most episodes cut from one wind record.
pub const MAX_EPISODES_PER_RECORD: usize = 100_000;

/// The most controllers a `NativePolicy` holds.
pub const MAX_NUM_ENVS: usize = 100_000;

/// Checks a controller-batch size against `1..=MAX_NUM_ENVS`.
pub fn check_num_envs(num_envs: usize) -> Result<usize> {
    if (1..=MAX_NUM_ENVS).contains(&num_envs) {
        Ok(num_envs)
    } else {
        Err(PlantError::OutOfRange {
            name: "num_envs",
            value: num_envs as f64,
            expected: "1 to 100,000",
        })
    }
}
/// The most wind samples a batch may hold (8 bytes each).
pub(crate) const MAX_BATCH_WIND_SAMPLES: usize = 1 << 28;

/// Per-step info channels, in the order of [`INFO_CHANNELS`].
pub const INFO_CHANNELS: [&str; 36] = [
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
    "my",
    "mz",
    "blade_fx",
    "blade_fy",
    "blade_fz",
    "wind",
    "wind_filtered",
    "pitch_saturated",
    "torque_saturated",
    "overspeed",
    "overpower",
    "invalid_action",
    // The structural plant's channels, OpenFAST's names and signs in SI units (0 when rigid).
    "TwrBsMyt",
    "TwrBsMxt",
    "LSShftTq",
    "TTDspFA",
    "TTDspSS",
    "YawBrTAxp",
    "YawBrTAyp",
    "Q_DrTr",
    "generator_speed_lss",
    "RootMxb1",
    "RootMyb1",
];

/// Where the structural plant's channels start in [`INFO_CHANNELS`] (they run to its end).
pub const STRUCTURAL_INFO_START: usize = 25;

impl EnvConfig {
    /// The seed's setup around `plant`: measurement noise 0.1 m/s, the 5th-order Butterworth at
    /// 0.25 Hz, 100-s episodes, no extra channels, the default speed constraint, episodes from
    /// the baseline's trim, and the optimal-torque gain `K = rho pi R^5 Cp_max / (2 tsr_opt^3
    /// N^3)` (generator side).
    pub fn seed_setup(
        plant: PlantConfig,
        wind: WindSource,
        reward: Reward,
        tsr_opt: f64,
        cp_max: f64,
    ) -> Result<Self> {
        let dt = plant.dt_s;
        let region2_k = optimal_torque_gain(&plant.params, plant.aero.radius_m(), tsr_opt, cp_max);
        let mut plant = plant;
        if let WindSource::Series(s) = &wind {
            plant.wind_field = s.field().cloned();
        }
        let pi = SeedPi::nrel5mw();
        Ok(Self {
            filter: Sos::butter_lowpass(
                nrel5mw::FILTER_ORDER,
                nrel5mw::FILTER_CUTOFF_HZ,
                1.0 / dt,
            )?,
            episode_steps: (nrel5mw::EPISODE_S / dt).round() as usize,
            plant,
            wind,
            noise_sigma_m_s: nrel5mw::NOISE_SIGMA_M_S,
            reward,
            speed: SpeedConstraint::default(),
            initial: InitialState::Trim(Box::new(Baseline::nrel5mw())),
            channels: Channels::default(),
            tsr_opt,
            cp_max,
            initial_pitch_rad: 0.0,
            region2_k,
            action: ActionForm::Rate,
            action_repeat: 1,
            baseline: Baseline::nrel5mw(),
            pi_gains: (pi.kp_s, pi.ki),
            mean_wind: MeanWind::Fixed,
            episodes_per_record: 1,
        })
    }

    /// Kaimal turbulence for episodes of `episode_steps` of `dt_s`: each episode the start of a
    /// `record_s` record whose variance is IEC's sigma1^2 (600 s, IEC's averaging period, is the
    /// default), or with `None` a periodic record of the episode's length, unscaled (the
    /// behaviour before long records: every record has the same mean and intensity).
    pub fn kaimal_wind(
        mean_m_s: f64,
        class: TurbulenceClass,
        hub_height_m: f64,
        record_s: Option<f64>,
        episode_steps: usize,
        dt_s: f64,
    ) -> WindSource {
        WindSource::Kaimal(Kaimal {
            mean_m_s,
            class,
            hub_height_m,
            duration_s: record_s.unwrap_or(episode_steps as f64 * dt_s),
            dt_s,
            match_sigma: record_s.is_some(),
            rotor_radius_m: None,
        })
    }

    /// Samples of one episode's wind record (at least `episode_steps + 1`).
    pub fn record_samples(&self) -> usize {
        match &self.wind {
            WindSource::Kaimal(k) => {
                ((k.duration_s / k.dt_s).round() as usize + 1).max(self.episode_steps + 1)
            }
            WindSource::Series(_) => self.episode_steps + 1,
        }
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
            + c.motion.iter().filter(|on| **on).count()
    }

    /// The tower-top deflections of `initial="given"`: only on the structural plant, and within
    /// a tenth of its tower's height.
    fn validate_given_state(&self) -> Result<()> {
        if let InitialState::Given(g) = &self.initial {
            if self.plant.structure.is_none()
                && (g.tower_top_fa_m != 0.0 || g.tower_top_ss_m != 0.0)
            {
                return Err(PlantError::Unsupported(
                    "initial_conditions: tower-top deflections need plant='structural' (the rigid \
                     plant has no tower)"
                        .to_owned(),
                ));
            }
            if let Some(structure) = &self.plant.structure {
                // The first modes are linear: a tenth of the tower's height is far past them.
                let h = 0.1 * structure.properties().tower.height_m;
                let expected = "within a tenth of the tower's height of 0";
                within(
                    "initial_conditions.tower_top_fa_m",
                    g.tower_top_fa_m,
                    -h,
                    h,
                    expected,
                )?;
                within(
                    "initial_conditions.tower_top_ss_m",
                    g.tower_top_ss_m,
                    -h,
                    h,
                    expected,
                )?;
            }
        }
        Ok(())
    }

    pub fn validate(&self) -> Result<()> {
        self.plant.params.validate()?;
        crate::plant::check_dt(self.plant.dt_s)?;
        if self.reward.needs_structure() && self.plant.structure.is_none() {
            return Err(PlantError::OutOfRange {
                name: "loads",
                value: 0.0,
                expected: "the tower's loads ('tower_rate') need plant='structural'",
            });
        }
        if self.reward.needs_blade_loads() && !self.plant.aero.is_bem() {
            return Err(PlantError::OutOfRange {
                name: "loads",
                value: 0.0,
                expected: "the reference blade's loads need BEM aerodynamics",
            });
        }
        self.reward.validate()?;
        self.speed.validate()?;
        if self.plant.structure.is_none() {
            let moving = self.channels.motion[STRUCTURAL_MOTION..].iter();
            if let Some((_, (name, _))) = moving
                .zip(&MOTION_CHANNELS[STRUCTURAL_MOTION..])
                .find(|(on, _)| **on)
            {
                return Err(PlantError::Unsupported(format!(
                    "observation channel {name:?} needs plant='structural' (the rigid plant's \
                     tower does not move)"
                )));
            }
        }
        self.validate_given_state()?;
        within(
            "noise_sigma_m_s",
            self.noise_sigma_m_s,
            0.0,
            MAX_NOISE_SIGMA_M_S,
            "0 to 10 m/s",
        )?;
        if !(1..=MAX_EPISODE_STEPS).contains(&self.episode_steps) {
            return Err(PlantError::OutOfRange {
                name: "episode_steps",
                value: self.episode_steps as f64,
                expected: "1 to 50,000,000",
            });
        }
        finite("initial pitch", self.initial_pitch_rad)?;
        if !(1..=100_000).contains(&self.action_repeat) {
            return Err(PlantError::OutOfRange {
                name: "action_repeat",
                value: self.action_repeat as f64,
                expected: "1 to 100,000 plant steps",
            });
        }
        if let Some((pitch_rad, torque_nm)) = self.action.residual_scales() {
            for (name, v) in [
                ("residual_pitch", pitch_rad),
                ("residual_torque", torque_nm),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(PlantError::OutOfRange {
                        name,
                        value: v,
                        expected: "finite and >= 0",
                    });
                }
            }
        }
        for (name, v) in [("tsr_opt", self.tsr_opt), ("cp_max", self.cp_max)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(PlantError::OutOfRange {
                    name,
                    value: v,
                    expected: "finite and > 0",
                });
            }
        }
        self.validate_wind()
    }

    /// The wind's part of [`validate`](Self::validate): the mean-wind distribution, the record
    /// against the episode, and the episodes cut from one record.
    fn validate_wind(&self) -> Result<()> {
        self.mean_wind.validate()?;
        if self.mean_wind != MeanWind::Fixed && !matches!(self.wind, WindSource::Kaimal(_)) {
            return Err(PlantError::Unsupported(format!(
                "wind_mean_distribution = {:?} draws the mean of synthesised Kaimal wind; a \
                 recorded wind (wind=...) has its own",
                self.mean_wind.name()
            )));
        }
        if !(1..=MAX_EPISODES_PER_RECORD).contains(&self.episodes_per_record) {
            return Err(PlantError::OutOfRange {
                name: "wind_episodes_per_record",
                value: self.episodes_per_record as f64,
                expected: "1 to 100,000 episodes",
            });
        }
        if self.episodes_per_record > 1 && !matches!(self.wind, WindSource::Kaimal(_)) {
            return Err(PlantError::Unsupported(
                "wind_episodes_per_record > 1 cuts episodes from synthesised Kaimal wind; a \
                 recorded wind (wind=...) is replayed from its start every episode"
                    .to_owned(),
            ));
        }
        if let WindSource::Kaimal(k) = &self.wind {
            // Checked before any record is allocated.
            let samples = k.duration_s / k.dt_s;
            if !(samples.is_finite() && samples <= MAX_EPISODE_STEPS as f64) {
                return Err(PlantError::OutOfRange {
                    name: "wind record duration / dt",
                    value: samples,
                    expected: "at most 50,000,000 samples",
                });
            }
            k.validate()?;
            let need = self.episode_steps as f64 * self.plant.dt_s;
            if (k.dt_s - self.plant.dt_s).abs() > 1e-12 || k.duration_s < need - 1e-9 {
                return Err(PlantError::OutOfRange {
                    name: "wind record duration",
                    value: k.duration_s,
                    expected: "dt equal to the episode's and at least the episode's duration",
                });
            }
            let steps = (k.duration_s / k.dt_s).round();
            if self.episodes_per_record as f64 * self.episode_steps as f64 > steps {
                return Err(PlantError::OutOfRange {
                    name: "wind_episodes_per_record",
                    value: self.episodes_per_record as f64,
                    expected: "at most wind_record_s / the episode's duration episodes per record",
                });
            }
        }
        Ok(())
    }

    /// Ok when every plant step takes a rate action: what native controllers command.
    pub fn check_rate_actions(&self) -> Result<()> {
        if self.action_repeat != 1 {
            return Err(PlantError::OutOfRange {
                name: "action_repeat",
                value: self.action_repeat as f64,
                expected: "1 for native controllers, which command rates at every step",
            });
        }
        if self.action != ActionForm::Rate {
            return Err(PlantError::Unsupported(format!(
                "action = {:?}: native controllers command rates at every step; make the EnvSpec \
                 with action=\"rate\" and action_repeat=1",
                self.action.name()
            )));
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
            rated_rotor_speed_rad_s: p.rated_rotor_speed_rad_s,
            trip_rotor_speed_rad_s: p.max_rotor_speed_rad_s,
            weight_overspeed: self.speed.weight_overspeed,
        }
    }

    /// The reward and the episode's end after a step (shared by [`Env`] and the batch).
    /// `step_index` counts the steps done, this one included; a trip costs
    /// `trip_penalty` for every step left.
    #[inline]
    pub(crate) fn end_step(
        &self,
        ctx: &RewardContext,
        info: &StepInfo,
        x: &RewardInput,
        step_index: usize,
    ) -> (f64, bool, bool) {
        let mut reward = self.reward.evaluate(x, ctx);
        let tripped = self.speed.trip && info.overspeed;
        let terminated = tripped || (self.plant.terminate_on_overpower && info.overpower);
        if tripped {
            reward -=
                self.speed.trip_penalty * self.episode_steps.saturating_sub(step_index) as f64;
        }
        let truncated = !terminated && step_index >= self.episode_steps;
        (reward, terminated, truncated)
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
    /// Rate of the rotor thrust over the step, N/s (0 on an episode's first step).
    pub thrust_rate_n_s: f64,
}

/// One environment.
#[derive(Clone, Debug)]
pub struct Env {
    cfg: Arc<EnvConfig>,
    ctx: RewardContext,
    state: PlantState,
    /// Filter delays, one pair per section.
    filter: Vec<[f64; 2]>,
    /// The episode's wind record; the episode reads `episode_steps + 1` samples from `offset`.
    record: WindRecord,
    offset: usize,
    noise: ChaCha8Rng,
    seeds: ChaCha8Rng,
    step_index: usize,
    needs_reset: bool,
    wind_raw: f64,
    wind_filtered: f64,
    /// Rotor thrust of the last step, N (NaN at an episode's start).
    last_thrust_n: f64,
    /// The last step's tower-base fore-aft moment, N m (NaN before the first).
    last_tower_my_nm: f64,
    /// The residual actions' base controller ([`ResidualBase`]).
    pi: ResidualBase,
}

/// The start of an episode: its noise stream, initial plant state, first measured wind, and
/// where its wind starts in the record.
pub(crate) struct EpisodeStart {
    pub noise: ChaCha8Rng,
    pub state: PlantState,
    pub wind_raw: f64,
    /// The episode's first sample in [`WindRecord::samples`].
    pub offset: usize,
}

/// A wind record ([`EnvConfig::record_samples`] samples) and which one it is, so that the
/// episodes cut from one record ([`EnvConfig::episodes_per_record`]) synthesise it once.
#[derive(Clone, Debug)]
pub(crate) struct WindRecord {
    pub samples: Vec<f64>,
    /// The seed and stream of the episode sequence, and the sequence's episode that starts the
    /// record held (`None`: nothing held that a later episode may reuse).
    id: Option<([u8; 32], u64, u128)>,
}

impl WindRecord {
    pub fn new(cfg: &EnvConfig) -> Self {
        Self {
            samples: vec![0.0; cfg.record_samples()],
            id: None,
        }
    }
}

/// Draws the next episode from `seeds`: makes its true wind record in `record` (unless it holds
/// it already) and writes the filter's steady state into `filter`.
pub(crate) fn episode_start(
    cfg: &EnvConfig,
    seeds: &mut ChaCha8Rng,
    record: &mut WindRecord,
    filter: &mut [[f64; 2]],
) -> Result<EpisodeStart> {
    // Each episode draws one u64 (two words) from the sequence.
    let episode = seeds.get_word_pos() / 2;
    let per_record = cfg.episodes_per_record.max(1) as u128;
    let first = episode - episode % per_record;
    let episode_seed = seeds.next_u64();
    let n = cfg.record_samples();
    if record.samples.len() != n {
        return Err(PlantError::ShapeMismatch {
            what: "episode wind samples",
            expected: n,
            got: record.samples.len(),
        });
    }
    let wind = &mut record.samples;
    match &cfg.wind {
        WindSource::Kaimal(k) => {
            let id = Some((seeds.get_seed(), seeds.get_stream(), first));
            if record.id != id {
                let record_seed = if first == episode {
                    episode_seed
                } else {
                    let mut s = seeds.clone();
                    s.set_word_pos(2 * first);
                    s.next_u64()
                };
                record.id = None;
                match cfg.mean_wind.draw(record_seed) {
                    Some(mean_m_s) => Kaimal { mean_m_s, ..*k }.generate_into(record_seed, wind)?,
                    None => k.generate_into(record_seed, wind)?,
                }
                record.id = id;
            }
        }
        WindSource::Series(s) => {
            s.resample_into(0.0, cfg.plant.dt_s, wind);
            record.id = None;
        }
    }
    // `first <= episode < first + per_record <= MAX_EPISODES_PER_RECORD`, and validation
    // bounds `per_record * episode_steps` by the record's samples.
    let offset = (episode - first) as usize * cfg.episode_steps;
    let u0 = wind[offset];
    let mut noise = ChaCha8Rng::seed_from_u64(episode_seed);
    noise.set_stream(1);
    let state = initial_state(cfg, u0)?;
    let wind_raw = noisy(&mut noise, u0, cfg.noise_sigma_m_s);
    cfg.filter.set_steady(filter, wind_raw);
    Ok(EpisodeStart {
        noise,
        state,
        wind_raw,
        offset,
    })
}

/// The plant's state at an episode's start in wind `u0`.
fn initial_state(cfg: &EnvConfig, u0: f64) -> Result<PlantState> {
    let p = &cfg.plant.params;
    let mut state = match &cfg.initial {
        InitialState::Trim(baseline) => {
            let t = baseline_trim(&cfg.plant, baseline, u0)?;
            PlantState::new(
                t.rotor_speed_rad_s,
                t.pitch_rad.clamp(p.min_pitch_rad, p.max_pitch_rad),
                t.generator_torque_nm.clamp(0.0, p.max_generator_torque_nm),
            )
        }
        InitialState::Optimum => {
            let r = cfg.plant.aero.radius_m();
            let omega0 = (cfg.tsr_opt * u0 / r).max(0.0);
            let tau0 = (cfg.region2_k * (p.gearbox_ratio * omega0).powi(2))
                .clamp(0.0, p.max_generator_torque_nm);
            let pitch0 = cfg
                .initial_pitch_rad
                .clamp(p.min_pitch_rad, p.max_pitch_rad);
            PlantState::new(omega0, pitch0, tau0)
        }
        InitialState::Given(g) => {
            let mut s = PlantState::new(
                g.rotor_speed_rad_s,
                g.pitch_rad.clamp(p.min_pitch_rad, p.max_pitch_rad),
                g.generator_torque_nm.clamp(0.0, p.max_generator_torque_nm),
            );
            s.structure = crate::structure::StructuralState::spinning(g.rotor_speed_rad_s);
            s.structure.x[crate::structure::FA] = g.tower_top_fa_m;
            s.structure.x[crate::structure::SS] = g.tower_top_ss_m;
            return Ok(s);
        }
    };
    cfg.plant.settle_structure(&mut state, u0)?;
    Ok(state)
}

/// Thrust rate over one step from the last step's thrust (NaN at an episode's start: 0).
#[inline]
pub(crate) fn thrust_rate(last_thrust_n: f64, thrust_n: f64, dt_s: f64) -> f64 {
    if last_thrust_n.is_nan() {
        0.0
    } else {
        (thrust_n - last_thrust_n) / dt_s
    }
}

/// What the env's PI measures: the plant's state and the filtered wind.
#[inline]
pub(crate) fn pi_measurement(
    cfg: &EnvConfig,
    [rotor_speed_rad_s, pitch_rad, generator_torque_nm]: [f64; 3],
    wind_filtered: f64,
    structure: &StructuralState,
) -> Measurement {
    Measurement {
        rotor_speed_rad_s,
        pitch_rad,
        generator_torque_nm,
        wind_m_s: wind_filtered,
        tower_top_fa_acc_m_s2: tower_top_fa_acc_m_s2(cfg, structure),
        dt_s: cfg.plant.dt_s,
    }
}

/// The tower-top fore-aft acceleration a controller measures (`YawBrTAxp`, the last step's),
/// m/s^2; 0 on the rigid plant.
#[inline]
pub fn tower_top_fa_acc_m_s2(cfg: &EnvConfig, structure: &StructuralState) -> f64 {
    if cfg.plant.structure.is_some() {
        structure.qdd[FA]
    } else {
        0.0
    }
}

/// The actuator rates (rad/s, N m/s) of a NaN-free action under `cfg.action`; the residual's
/// base controller runs one step only for the residual forms.
#[inline]
pub(crate) fn action_rates(
    cfg: &EnvConfig,
    pi: &mut ResidualBase,
    a: [f64; 2],
    m: &Measurement,
) -> [f64; 2] {
    let p = &cfg.plant.params;
    match cfg.action {
        ActionForm::Rate => [
            a[0] * p.max_pitch_rate_rad_s,
            a[1] * p.max_generator_torque_rate_nm_s,
        ],
        ActionForm::PiResidual {
            pitch_rad,
            torque_nm,
        }
        | ActionForm::BaselineResidual {
            pitch_rad,
            torque_nm,
        } => {
            let (rate_pitch, rate_torque) = pi.act(m);
            let inv_dt = 1.0 / m.dt_s;
            let mut extra_torque = a[1].clamp(-1.0, 1.0) * torque_nm;
            if let ResidualBase::Baseline(b) = pi {
                // No more torque than rated power at the measured speed needs, unless the
                // baseline itself demands it: the residual cannot buy energy by overloading
                // the generator.
                let base = m.generator_torque_nm + rate_torque * m.dt_s;
                let rated = b.rated_power_w
                    / (m.rotor_speed_rad_s * b.gearbox_ratio).max(f64::MIN_POSITIVE);
                extra_torque = extra_torque.min((rated - base).max(0.0));
            }
            [
                rate_pitch + a[0].clamp(-1.0, 1.0) * pitch_rad * inv_dt,
                rate_torque + extra_torque * inv_dt,
            ]
        }
    }
}

/// Writes an observation (length [`EnvConfig::obs_dim`]) from a plant's measured quantities.
#[inline]
pub(crate) fn write_obs(
    cfg: &EnvConfig,
    wind_filtered: f64,
    state: &PlantState,
    wind_raw: f64,
    out: &mut [f64],
) {
    let c = &cfg.channels;
    out[0] = wind_filtered;
    out[1] = state.rotor_speed_rad_s;
    let mut i = 2;
    let mut push = |v: f64| {
        out[i] = v;
        i += 1;
    };
    if c.pitch {
        push(state.pitch_rad);
    }
    if c.torque {
        push(state.generator_torque_nm);
    }
    if c.wind_raw {
        push(wind_raw);
    }
    if c.tsr {
        push(state.rotor_speed_rad_s * cfg.plant.aero.radius_m() / wind_filtered.max(0.1));
    }
    if c.motion.iter().any(|on| *on) {
        let values = motion_values(cfg, state);
        for (on, v) in c.motion.iter().zip(values) {
            if *on {
                push(v);
            }
        }
    }
}

/// The [`MOTION_CHANNELS`] of `state`.
fn motion_values(cfg: &EnvConfig, state: &PlantState) -> [f64; MOTION_CHANNELS.len()] {
    let Some(structure) = &cfg.plant.structure else {
        let mut v = [0.0; MOTION_CHANNELS.len()];
        v[0] = state.rotor_speed_rad_s;
        v[1] = state.azimuth_rad;
        return v;
    };
    let s = &state.structure;
    [
        s.x[N_DOF + GEN],
        state.azimuth_rad,
        s.x[FA],
        s.x[SS],
        s.x[N_DOF + FA],
        s.x[N_DOF + SS],
        s.qdd[FA],
        s.qdd[SS],
        structure.nacelle_pitch_acc_rad_s2(s),
        s.root_myc_nm[0],
        s.root_myc_nm[1],
        s.root_myc_nm[2],
        s.fa_velocity_estimate_m_s,
    ]
}

impl Env {
    /// A new environment, reset with `seed`.
    pub fn new(cfg: Arc<EnvConfig>, seed: u64) -> Result<Self> {
        Self::new_at(cfg, seed, 0)
    }

    /// A new environment at episode `index` of `seed`'s sequence
    /// ([`reset_at`](Self::reset_at)), with no record made for the episodes before it.
    pub fn new_at(cfg: Arc<EnvConfig>, seed: u64, index: u64) -> Result<Self> {
        cfg.validate()?;
        let mut env = Self {
            ctx: cfg.reward_context(),
            state: PlantState::default(),
            filter: vec![[0.0; 2]; cfg.filter.sections().len()],
            record: WindRecord::new(&cfg),
            offset: 0,
            noise: ChaCha8Rng::seed_from_u64(0),
            seeds: ChaCha8Rng::seed_from_u64(seed),
            step_index: 0,
            needs_reset: false,
            wind_raw: 0.0,
            wind_filtered: 0.0,
            last_thrust_n: f64::NAN,
            last_tower_my_nm: f64::NAN,
            pi: ResidualBase::for_config(&cfg),
            cfg,
        };
        env.reset_at(seed, index)?;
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
        &self.record.samples[self.offset..=self.offset + self.cfg.episode_steps]
    }

    /// Starts a new episode. `Some(seed)` reseeds the episode sequence; `None` continues it.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        if let Some(s) = seed {
            self.seeds = ChaCha8Rng::seed_from_u64(s);
        }
        let start = episode_start(
            &self.cfg,
            &mut self.seeds,
            &mut self.record,
            &mut self.filter,
        )?;
        self.offset = start.offset;
        self.noise = start.noise;
        self.state = start.state;
        self.wind_raw = start.wind_raw;
        self.wind_filtered = start.wind_raw;
        self.step_index = 0;
        self.needs_reset = false;
        self.last_thrust_n = f64::NAN;
        self.last_tower_my_nm = f64::NAN;
        self.pi.reset(&pi_measurement(
            &self.cfg,
            self.state.measured(),
            self.wind_filtered,
            &self.state.structure,
        ));
        Ok(())
    }

    /// Starts episode `index` (0-based) of the sequence that `Env::new(cfg, env_seed)` plays:
    /// what `index` resets after it would start, without synthesising the ones skipped.
    pub fn reset_at(&mut self, env_seed: u64, index: u64) -> Result<()> {
        self.seeds = ChaCha8Rng::seed_from_u64(env_seed);
        // Each episode draws one u64 (two words) from the sequence.
        self.seeds.set_word_pos(2 * u128::from(index));
        self.reset(None)
    }

    /// Writes the current observation into `out` (length [`EnvConfig::obs_dim`]).
    pub fn observe(&self, out: &mut [f64]) {
        write_obs(
            &self.cfg,
            self.wind_filtered,
            &self.state,
            self.wind_raw,
            out,
        );
    }

    /// One env step (`action_repeat` plant steps) with a normalised action; writes the next
    /// observation into `obs`. Inlined, so that its `Outcome` is built where the caller keeps
    /// it rather than copied out.
    #[inline]
    pub fn step(&mut self, action: [f64; 2], obs: &mut [f64]) -> Result<Outcome> {
        if self.needs_reset {
            self.reset(None)?;
            self.observe(obs);
            return Ok(Outcome {
                reset: true,
                wind_m_s: self.record.samples[self.offset],
                wind_filtered_m_s: self.wind_filtered,
                ..Outcome::default()
            });
        }
        let invalid_action = action.iter().any(|a| a.is_nan());
        let a = action.map(|v| if v.is_nan() { 0.0 } else { v });
        let mut total = 0.0;
        let mut o = Outcome::default();
        for _ in 0..self.cfg.action_repeat {
            o = self.plant_step(a)?;
            total += o.reward;
            if o.terminated || o.truncated {
                break;
            }
        }
        o.reward = total;
        o.invalid_action = invalid_action;
        self.needs_reset = o.terminated || o.truncated;
        self.observe(obs);
        Ok(o)
    }

    /// One plant step with a NaN-free action.
    fn plant_step(&mut self, a: [f64; 2]) -> Result<Outcome> {
        let cfg: &EnvConfig = &self.cfg;
        // Out-of-range rate actions reach the actuators, which clip them and flag the saturation.
        let m = pi_measurement(
            cfg,
            self.state.measured(),
            self.wind_filtered,
            &self.state.structure,
        );
        let [rate_pitch, rate_torque] = action_rates(cfg, &mut self.pi, a, &m);
        let k = self.offset + self.step_index;
        let (u_now, u) = (self.record.samples[k], self.record.samples[k + 1]);
        self.state.time_s = k as f64 * cfg.plant.dt_s;
        let info = cfg
            .plant
            .step(&mut self.state, u_now, u, rate_pitch, rate_torque)?;
        self.step_index += 1;
        self.wind_raw = noisy(&mut self.noise, u, cfg.noise_sigma_m_s);
        self.wind_filtered = cfg.filter.step_delays(&mut self.filter, self.wind_raw);
        let tsr = self.state.rotor_speed_rad_s * (cfg.plant.aero.radius_m() / u.max(0.1));
        let thrust_rate_n_s = thrust_rate(self.last_thrust_n, info.loads.thrust_n, cfg.plant.dt_s);
        self.last_thrust_n = info.loads.thrust_n;
        let tower = info.structure.tower_base_my_nm;
        let tower_my_rate_nm_s = thrust_rate(self.last_tower_my_nm, tower, cfg.plant.dt_s);
        self.last_tower_my_nm = tower;
        let (reward, terminated, truncated) = cfg.end_step(
            &self.ctx,
            &info,
            &RewardInput {
                tsr,
                rotor_speed_rad_s: self.state.rotor_speed_rad_s,
                electrical_power_w: info.electrical_power_w,
                observed_wind_m_s: self.wind_filtered,
                thrust_n: info.loads.thrust_n,
                thrust_rate_n_s,
                blade_force_n: info.loads.blade_force_n,
                tower_my_rate_nm_s,
            },
            self.step_index,
        );
        Ok(Outcome {
            reward,
            terminated,
            truncated,
            reset: false,
            info,
            tsr,
            wind_m_s: u,
            wind_filtered_m_s: self.wind_filtered,
            invalid_action: false,
            thrust_rate_n_s,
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
        let st = &self.info.structure;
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
            l.rotor_force_n[0],
            l.rotor_force_n[1],
            l.rotor_force_n[2],
            l.rotor_moment_nm[0],
            l.rotor_moment_nm[1],
            l.blade_force_n[0],
            l.blade_force_n[1],
            l.blade_force_n[2],
            self.wind_m_s,
            self.wind_filtered_m_s,
            flag(i.pitch_saturation.rate || i.pitch_saturation.range),
            flag(i.torque_saturation.rate || i.torque_saturation.range),
            flag(i.overspeed),
            flag(i.overpower),
            flag(self.invalid_action),
            st.tower_base_my_nm,
            st.tower_base_mx_nm,
            st.shaft_torque_nm,
            st.tower_top_fa_m,
            st.tower_top_ss_m,
            st.tower_top_fa_acc_m_s2,
            st.tower_top_ss_acc_m_s2,
            st.twist_rad,
            st.generator_speed_lss_rad_s,
            st.root_mxb1_nm,
            st.root_myb1_nm,
        ];
        out[..vals.len()].copy_from_slice(&vals);
    }
}
