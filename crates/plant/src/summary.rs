//! The episode summary: one definition for the native rollouts and for step logs of any
//! policy. Both feed the same [`Summariser`] one [`StepRecord`] per plant step; the rollout
//! takes its records from the env's outcomes, [`summarise_log`] from a step log's columns.
//! [`EpisodeSummary::columns`] names the summary's columns, units in the names.

use crate::env::{thrust_rate, EnvConfig, Outcome};
use crate::error::{PlantError, Result};
use crate::plant::PlantState;
use crate::reward::Reward;

/// Per-episode summary. Means are over the episode's steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeSummary {
    /// The wind seed (rollouts only; 0 for a step log's summary).
    pub seed: u64,
    /// Index of the episode in its seed's sequence (0: the first; rollouts only).
    pub episode: u64,
    pub steps: usize,
    /// Ended by a limit (the over-speed trip, or over-power where that terminates).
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
    /// The energies the plant integrates over its substeps (rollouts only: NaN in a step log's
    /// summary, whose powers are step means), J.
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
    /// Mean |dFx/dt| of the rotor thrust, N/s (0 on the first step, as in the env's reward).
    pub mean_abs_fx_rate_n_s: f64,
    /// Mean |dTwrBsMyt/dt| of the tower base, N m/s (0 on the rigid plant).
    pub mean_abs_tower_my_rate_nm_s: f64,
}

/// One value of a summary's column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SummaryValue {
    Count(usize),
    Flag(bool),
    Real(f64),
}

/// The summary's columns that only a rollout fills (a step log's summary has them NaN).
pub const ROLLOUT_ONLY_COLUMNS: [&str; 3] =
    ["aero_energy_j", "electrical_energy_j", "loss_energy_j"];

impl EpisodeSummary {
    /// The summary's columns, named as the summary frames name them, in their order; degrees
    /// at this edge (`_deg`). With `bem` false, the loads that surface aerodynamics do not
    /// compute are NaN, never 0. `seed` and `episode` are not among them (a rollout's row
    /// adds them).
    pub fn columns(&self, bem: bool) -> Vec<(&'static str, SummaryValue)> {
        use SummaryValue::{Count, Flag, Real};
        let b = |v: f64| Real(if bem { v } else { f64::NAN });
        vec![
            ("steps", Count(self.steps)),
            ("terminated", Flag(self.terminated)),
            ("tripped", Flag(self.tripped)),
            ("total_reward", Real(self.total_reward)),
            ("mean_power_w", Real(self.mean_power_w)),
            ("mean_wind_m_s", Real(self.mean_wind_m_s)),
            ("wind_ti", Real(self.wind_ti)),
            ("mean_tsr", Real(self.mean_tsr)),
            ("mean_rotor_speed_rad_s", Real(self.mean_rotor_speed_rad_s)),
            ("min_rotor_speed_rad_s", Real(self.min_rotor_speed_rad_s)),
            ("max_rotor_speed_rad_s", Real(self.max_rotor_speed_rad_s)),
            ("time_above_rated_s", Real(self.time_above_rated_s)),
            ("time_above_1p1_rated_s", Real(self.time_above_1p1_rated_s)),
            ("mean_pitch_deg", Real(self.mean_pitch_rad.to_degrees())),
            ("mean_torque_nm", Real(self.mean_torque_nm)),
            ("aero_energy_j", Real(self.aero_energy_j)),
            ("electrical_energy_j", Real(self.electrical_energy_j)),
            ("loss_energy_j", Real(self.loss_energy_j)),
            ("delta_kinetic_energy_j", Real(self.delta_kinetic_energy_j)),
            ("cp_max_bound_w", Real(self.cp_max_bound_w)),
            ("capture_fraction", Real(self.capture_fraction)),
            ("overspeed_steps", Count(self.overspeed_steps)),
            ("overpower_steps", Count(self.overpower_steps)),
            ("pitch_saturated_steps", Count(self.pitch_saturated_steps)),
            ("torque_saturated_steps", Count(self.torque_saturated_steps)),
            ("invalid_action_steps", Count(self.invalid_action_steps)),
            ("pitch_travel_deg", Real(self.pitch_travel_rad.to_degrees())),
            ("torque_travel_nm", Real(self.torque_travel_nm)),
            ("mean_thrust_n", Real(self.mean_thrust_n)),
            ("max_thrust_n", Real(self.max_thrust_n)),
            ("mean_flap_moment_nm", b(self.mean_flap_moment_nm)),
            ("std_flap_moment_nm", b(self.std_flap_moment_nm)),
            ("max_flap_moment_nm", b(self.max_flap_moment_nm)),
            ("mean_abs_fx_n", Real(self.mean_abs_rotor_force_n[0])),
            ("mean_abs_fy_n", b(self.mean_abs_rotor_force_n[1])),
            ("mean_abs_fz_n", b(self.mean_abs_rotor_force_n[2])),
            ("mean_abs_my_nm", b(self.mean_abs_rotor_moment_nm[0])),
            ("mean_abs_mz_nm", b(self.mean_abs_rotor_moment_nm[1])),
            ("mean_abs_blade_fx_n", b(self.mean_abs_blade_force_n[0])),
            ("mean_abs_blade_fy_n", b(self.mean_abs_blade_force_n[1])),
            ("mean_abs_blade_fz_n", b(self.mean_abs_blade_force_n[2])),
            ("mean_abs_fx_rate_n_s", Real(self.mean_abs_fx_rate_n_s)),
            (
                "mean_abs_tower_my_rate_nm_s",
                Real(self.mean_abs_tower_my_rate_nm_s),
            ),
        ]
    }
}

/// The names of [`EpisodeSummary::columns`], in order.
pub fn summary_columns() -> Vec<&'static str> {
    EpisodeSummary::default()
        .columns(true)
        .into_iter()
        .map(|(n, _)| n)
        .collect()
}

/// What one plant step gives its episode's summary: the plant's state after the step and the
/// step's info channels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepRecord {
    pub reward: f64,
    /// Electrical power, the step's mean, W.
    pub power_w: f64,
    pub tsr: f64,
    pub rotor_speed_rad_s: f64,
    pub pitch_rad: f64,
    pub torque_nm: f64,
    pub thrust_n: f64,
    pub flap_moment_nm: f64,
    pub rotor_force_n: [f64; 3],
    pub rotor_moment_nm: [f64; 2],
    pub blade_force_n: [f64; 3],
    /// `TwrBsMyt`, the tower-base fore-aft moment, N m (0 on the rigid plant).
    pub tower_base_my_nm: f64,
    /// The true wind at the step's end, m/s.
    pub wind_m_s: f64,
    pub pitch_saturated: bool,
    pub torque_saturated: bool,
    pub overspeed: bool,
    pub overpower: bool,
    pub invalid_action: bool,
}

impl StepRecord {
    /// The record of a step with outcome `o`, leaving the plant in `st`.
    pub fn from_outcome(o: &Outcome, st: &PlantState) -> Self {
        let l = &o.info.loads;
        Self {
            reward: o.reward,
            power_w: o.info.electrical_power_w,
            tsr: o.tsr,
            rotor_speed_rad_s: st.rotor_speed_rad_s,
            pitch_rad: st.pitch_rad,
            torque_nm: st.generator_torque_nm,
            thrust_n: l.thrust_n,
            flap_moment_nm: l.flap_moment_nm,
            rotor_force_n: l.rotor_force_n,
            rotor_moment_nm: l.rotor_moment_nm,
            blade_force_n: l.blade_force_n,
            tower_base_my_nm: o.info.structure.tower_base_my_nm,
            wind_m_s: o.wind_m_s,
            pitch_saturated: o.info.pitch_saturation.rate || o.info.pitch_saturation.range,
            torque_saturated: o.info.torque_saturation.rate || o.info.torque_saturation.range,
            overspeed: o.info.overspeed,
            overpower: o.info.overpower,
            invalid_action: o.invalid_action,
        }
    }
}

/// Turbulence intensity `sigma / mean` from the mean wind and the mean of its square.
fn turbulence_intensity(mean_m_s: f64, mean_sq: f64) -> f64 {
    (mean_sq - mean_m_s.powi(2)).max(0.0).sqrt() / mean_m_s
}

/// The mean (m/s) and turbulence intensity of wind samples, as the summary computes them.
pub fn wind_mean_and_ti(wind_m_s: &[f64]) -> (f64, f64) {
    let n = wind_m_s.len() as f64;
    let mean = wind_m_s.iter().sum::<f64>() / n;
    let mean_sq = wind_m_s.iter().map(|u| u * u).sum::<f64>() / n;
    (mean, turbulence_intensity(mean, mean_sq))
}

/// The plant's state at an episode's start, as far as the summary needs it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EpisodeStart {
    pub rotor_speed_rad_s: f64,
    pub pitch_rad: f64,
    pub torque_nm: f64,
}

/// Sums of squares and of the wind over an episode, for its spreads.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    wind: f64,
    wind_sq: f64,
    flap_sq: f64,
}

/// Accumulates an episode's [`StepRecord`]s into its [`EpisodeSummary`].
#[derive(Clone, Debug)]
pub struct Summariser<'a> {
    cfg: &'a EnvConfig,
    s: EpisodeSummary,
    sums: Sums,
    /// Pitch, torque and thrust of the last step (the start's, NaN thrust, before the first).
    last: (f64, f64, f64),
    /// The last step's tower-base fore-aft moment (NaN before the first).
    last_tower_my_nm: f64,
    last_rotor_speed_rad_s: f64,
    ke0: f64,
    /// `eta`, `rho` and the rotor area of the Cp_max bound.
    bound: (f64, f64, f64),
}

impl<'a> Summariser<'a> {
    /// An episode of `cfg` starting from `start`.
    pub fn new(cfg: &'a EnvConfig, start: EpisodeStart) -> Self {
        let ke0 = Self::kinetic_energy_j(cfg, start.rotor_speed_rad_s);
        Self {
            cfg,
            s: EpisodeSummary {
                min_rotor_speed_rad_s: f64::INFINITY,
                max_rotor_speed_rad_s: f64::NEG_INFINITY,
                ..EpisodeSummary::default()
            },
            sums: Sums::default(),
            last: (start.pitch_rad, start.torque_nm, f64::NAN),
            last_tower_my_nm: f64::NAN,
            last_rotor_speed_rad_s: start.rotor_speed_rad_s,
            ke0,
            bound: {
                let c = cfg.reward_context();
                (c.eta, c.rho, c.area_m2)
            },
        }
    }

    fn kinetic_energy_j(cfg: &EnvConfig, w: f64) -> f64 {
        PlantState::new(w, 0.0, 0.0).kinetic_energy_j(&cfg.plant.params)
    }

    /// Adds one step's sums (means are divided out at the end of the episode).
    pub fn add(&mut self, r: &StepRecord) {
        let cfg = self.cfg;
        let p = &cfg.plant.params;
        let (eta, rho, area_m2) = self.bound;
        let s = &mut self.s;
        s.steps += 1;
        s.total_reward += r.reward;
        s.mean_power_w += r.power_w;
        s.mean_tsr += r.tsr;
        let w = r.rotor_speed_rad_s;
        let rated = p.rated_rotor_speed_rad_s;
        s.mean_rotor_speed_rad_s += w;
        s.min_rotor_speed_rad_s = s.min_rotor_speed_rad_s.min(w);
        s.max_rotor_speed_rad_s = s.max_rotor_speed_rad_s.max(w);
        s.time_above_rated_s += f64::from(u8::from(w > rated));
        s.time_above_1p1_rated_s += f64::from(u8::from(w > 1.1 * rated));
        // As the env ends an episode (`EnvConfig::end_step`).
        let tripped = cfg.speed.trip && r.overspeed;
        s.tripped |= tripped;
        s.terminated = tripped || (cfg.plant.terminate_on_overpower && r.overpower);
        s.mean_pitch_rad += r.pitch_rad;
        s.mean_torque_nm += r.torque_nm;
        s.cp_max_bound_w +=
            Reward::target_power_w(cfg.cp_max, r.wind_m_s, eta, rho, area_m2, f64::INFINITY);
        s.overspeed_steps += usize::from(r.overspeed);
        s.overpower_steps += usize::from(r.overpower);
        s.pitch_saturated_steps += usize::from(r.pitch_saturated);
        s.torque_saturated_steps += usize::from(r.torque_saturated);
        s.invalid_action_steps += usize::from(r.invalid_action);
        let (pitch0, torque0, thrust0) = self.last;
        s.pitch_travel_rad += (r.pitch_rad - pitch0).abs();
        s.torque_travel_nm += (r.torque_nm - torque0).abs();
        s.mean_thrust_n += r.thrust_n;
        s.max_thrust_n = s.max_thrust_n.max(r.thrust_n);
        s.mean_flap_moment_nm += r.flap_moment_nm;
        s.max_flap_moment_nm = s.max_flap_moment_nm.max(r.flap_moment_nm);
        for (acc, f) in s.mean_abs_rotor_force_n.iter_mut().zip(r.rotor_force_n) {
            *acc += f.abs();
        }
        for (acc, m) in s.mean_abs_rotor_moment_nm.iter_mut().zip(r.rotor_moment_nm) {
            *acc += m.abs();
        }
        for (acc, f) in s.mean_abs_blade_force_n.iter_mut().zip(r.blade_force_n) {
            *acc += f.abs();
        }
        // The env's thrust rate: 0 on the first step.
        s.mean_abs_fx_rate_n_s += thrust_rate(thrust0, r.thrust_n, cfg.plant.dt_s).abs();
        s.mean_abs_tower_my_rate_nm_s +=
            thrust_rate(self.last_tower_my_nm, r.tower_base_my_nm, cfg.plant.dt_s).abs();
        self.last_tower_my_nm = r.tower_base_my_nm;
        self.sums.wind += r.wind_m_s;
        self.sums.wind_sq += r.wind_m_s * r.wind_m_s;
        self.sums.flap_sq += r.flap_moment_nm.powi(2);
        self.last = (r.pitch_rad, r.torque_nm, r.thrust_n);
        self.last_rotor_speed_rad_s = w;
    }

    /// The summary: the per-step sums turned into means and spreads. `energies`: the plant's
    /// integrated aerodynamic and generator (mechanical) energies over the episode, J, where
    /// known (a rollout); else the energy columns are NaN.
    pub fn finish(self, energies: Option<(f64, f64)>) -> EpisodeSummary {
        let Self {
            cfg,
            mut s,
            sums,
            last_rotor_speed_rad_s,
            ke0,
            ..
        } = self;
        let p = &cfg.plant.params;
        let dt = cfg.plant.dt_s;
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
            &mut s.mean_abs_fx_rate_n_s,
            &mut s.mean_abs_tower_my_rate_nm_s,
        ] {
            *v /= n;
        }
        s.time_above_rated_s *= dt;
        s.time_above_1p1_rated_s *= dt;
        s.mean_abs_rotor_force_n.iter_mut().for_each(|v| *v /= n);
        s.mean_abs_rotor_moment_nm.iter_mut().for_each(|v| *v /= n);
        s.mean_abs_blade_force_n.iter_mut().for_each(|v| *v /= n);
        s.mean_wind_m_s = sums.wind / n;
        s.wind_ti = turbulence_intensity(s.mean_wind_m_s, sums.wind_sq / n);
        s.std_flap_moment_nm = (sums.flap_sq / n - s.mean_flap_moment_nm.powi(2))
            .max(0.0)
            .sqrt();
        let (aero, generator) = energies.unwrap_or((f64::NAN, f64::NAN));
        s.aero_energy_j = aero;
        s.electrical_energy_j = p.generator_efficiency * generator;
        s.loss_energy_j = (1.0 - p.generator_efficiency) * generator;
        s.delta_kinetic_energy_j = Self::kinetic_energy_j(cfg, last_rotor_speed_rad_s) - ke0;
        s.capture_fraction = s.mean_power_w / s.cp_max_bound_w;
        s
    }
}

/// The step-log columns a summary reads ([`summarise_log`]'s `columns`, in this order): the
/// reward and info channels.
pub const SUMMARY_INPUTS: [&str; 23] = [
    "reward",
    "power",
    "tsr",
    "rotor_speed",
    "pitch",
    "torque",
    "thrust",
    "flap_moment",
    "fx",
    "fy",
    "fz",
    "my",
    "mz",
    "blade_fx",
    "blade_fy",
    "blade_fz",
    "wind",
    "pitch_saturated",
    "torque_saturated",
    "overspeed",
    "overpower",
    "invalid_action",
    "TwrBsMyt",
];

/// The summary of one episode's step log on `cfg` (one row per plant step, from `start`):
/// `columns` are [`SUMMARY_INPUTS`], in that order; flags are 1.0 or 0.0. The energies the
/// plant integrates are NaN ([`ROLLOUT_ONLY_COLUMNS`]); all else equals the rollout's summary
/// of the same steps bit for bit.
pub fn summarise_log(
    cfg: &EnvConfig,
    columns: &[&[f64]],
    start: EpisodeStart,
) -> Result<EpisodeSummary> {
    if columns.len() != SUMMARY_INPUTS.len() {
        return Err(PlantError::OutOfRange {
            name: "columns",
            value: columns.len() as f64,
            expected: "one per summary input",
        });
    }
    let n = columns[0].len();
    if n == 0 || columns.iter().any(|c| c.len() != n) {
        return Err(PlantError::OutOfRange {
            name: "steps",
            value: n as f64,
            expected: "at least one step, every column as long",
        });
    }
    let mut acc = Summariser::new(cfg, start);
    let flag = |v: f64| v > 0.5;
    // Row k of every column (the columns are the outer index).
    (0..n).for_each(|k| {
        let c = |i: usize| columns[i][k];
        acc.add(&StepRecord {
            reward: c(0),
            power_w: c(1),
            tsr: c(2),
            rotor_speed_rad_s: c(3),
            pitch_rad: c(4),
            torque_nm: c(5),
            thrust_n: c(6),
            flap_moment_nm: c(7),
            rotor_force_n: [c(8), c(9), c(10)],
            rotor_moment_nm: [c(11), c(12)],
            blade_force_n: [c(13), c(14), c(15)],
            wind_m_s: c(16),
            pitch_saturated: flag(c(17)),
            torque_saturated: flag(c(18)),
            overspeed: flag(c(19)),
            overpower: flag(c(20)),
            invalid_action: flag(c(21)),
            tower_base_my_nm: c(22),
        });
    });
    Ok(acc.finish(None))
}
