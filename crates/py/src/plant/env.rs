//! `EnvSpec`: the environment's settings (`turbo_plant::env`), with the per-process cache of
//! case B's reference loads.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use pyo3::prelude::*;
use turbo_plant::controller::{Linear, LinearScales, NativeController};
use turbo_plant::env::{ActionForm, Channels, EnvConfig, InitialState, WindSource, INFO_CHANNELS};
use turbo_plant::nrel5mw::Nrel5mw;
use turbo_plant::plant::{Integrator, PlantConfig};
use turbo_plant::reward::{
    LoadMitigation, LoadReference, LoadSet, Reward, SpeedConstraint, Tracking,
};
use turbo_plant::rollout::{pi_reference, LOG_START_COLUMNS};
use turbo_plant::summary::{summary_columns, ROLLOUT_ONLY_COLUMNS, SUMMARY_INPUTS};
use turbo_plant::{PlantError, TurbineParams as CoreParams};

use super::{parse, TurbineParams, WindSeries};
use crate::args::count_usize;
use crate::boundary::{core, run};
use crate::errors::config_error;

/// Process-wide cache of the PI's reference loads, keyed by everything that sets them.
fn reference_cache() -> &'static Mutex<HashMap<String, LoadReference>> {
    static CELL: OnceLock<Mutex<HashMap<String, LoadReference>>> = OnceLock::new();
    CELL.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The PI's reference loads for `cfg` (`key` names its aerodynamics and integrator), computed
/// once per process.
fn cached_reference(cfg: &EnvConfig, key: &str) -> Result<LoadReference, PlantError> {
    let wind = match &cfg.wind {
        WindSource::Kaimal(k) => format!("{k:?}"),
        WindSource::Series(w) => {
            let bits: Vec<u64> = w
                .speeds()
                .iter()
                .chain(w.times())
                .map(|v| v.to_bits())
                .collect();
            format!("series {bits:?}")
        }
    };
    let key = format!(
        "{key}|{wind}|{:?}|{}|{}|{}|{:?}|{}",
        cfg.plant.params,
        cfg.plant.dt_s,
        cfg.episode_steps,
        cfg.noise_sigma_m_s,
        cfg.speed,
        matches!(cfg.initial, InitialState::Trim(_)),
    );
    if let Some(r) = reference_cache()
        .lock()
        .ok()
        .and_then(|m| m.get(&key).copied())
    {
        return Ok(r);
    }
    let r = pi_reference(cfg)?;
    if let Ok(mut m) = reference_cache().lock() {
        m.insert(key, r);
    }
    Ok(r)
}

const REFERENCE_KEYS: [&str; 6] = ["power", "fx", "blade_fx", "blade_fy", "blade_fz", "fx_rate"];

fn reference_from_dict(d: &HashMap<String, f64>) -> PyResult<LoadReference> {
    if let Some(k) = d.keys().find(|k| !REFERENCE_KEYS.contains(&k.as_str())) {
        return Err(config_error(format!(
            "reference_loads: unknown key {k:?}; known: {}",
            REFERENCE_KEYS.join(", ")
        )));
    }
    let get = |k: &str| d.get(k).copied().unwrap_or(f64::NAN);
    Ok(LoadReference {
        power_w: get("power"),
        fx_n: get("fx"),
        blade_force_n: [get("blade_fx"), get("blade_fy"), get("blade_fz")],
        fx_rate_n_s: get("fx_rate"),
    })
}

/// The settings of an environment: the NREL 5-MW turbine in the seed's region-2.5 setup.
///
/// Every argument is keyword-only; SI units, with the unit in the name where it has one.
///
/// Args:
///     case (default `"A"`): `"A"`: reward r1; `"B"`: reward r2.
///     aero (default `"surface"`): `"surface"` (Cp/Cq lookup) or `"bem"` (every blade at its
///         azimuth).
///     integrator (default `"euler"`): `"euler"` (as in the seed) or `"rk4"`.
///     dt_s (default 0.025): control and integration step, s.
///     episode_steps (default 4000): steps per episode (T = 100 s).
///     noise_sigma_m_s (default 0.1): white noise on the measured wind, m/s.
///     wind (default `None`): a `WindSeries` played every episode; `None`: Kaimal turbulence
///         per episode.
///     wind_mean_m_s (default 10.5): Kaimal mean wind, m/s.
///     turbulence_class (default `"B"`): IEC class `"A"`, `"B"` or `"C"`.
///     hub_height_m (default 90.0): m (sets the Kaimal length scale).
///     wind_record_s (default 600.0): s: each episode is the first `episode_steps` of its own
///         record of this length, scaled to sigma1 exactly; `None`: a periodic record of the
///         episode's length, not scaled.
///     channels (default `[]`): extra observations, in the order `pitch` (rad), `torque` (N m),
///         `wind_raw` (m/s), `tsr`.
///     weight_tsr (default 1.0): r1's weight on the tip-speed-ratio error.
///     weight_power (default 1.0): r1's and r2's weight on power.
///     weight_loads (default 1.0): r2's weight on the loads.
///     loads (default `"thrust"`): r2's loads: `"thrust"` (rotor |Fx|), `"blade"` (reference
///         blade |Fx|, |Fy|, |Fz|; BEM only), `"thrust_rate"` (|dFx/dt| against power over the
///         PI's mean power).
///     reference_loads (default `None`): r2's normalisation, a dict with keys `power`, `fx`,
///         `blade_fx`, `blade_fy`, `blade_fz`, `fx_rate`; `None`: the PI's means on 8 reference
///         winds of the spec (env seeds 0..7), once per process.
///     trip (default `True`): end the episode when the rotor exceeds `trip_speed_rad_s`.
///     trip_speed_rad_s (default `None`): rad/s; `None`: the turbine's, 1.2 x rated = 1.521
///         rad/s.
///     weight_overspeed (default 1.0): the over-speed penalty at the trip (it rises linearly
///         from 0 at rated speed).
///     trip_penalty (default 2.0): penalty per step left when a trip ends the episode.
///     initial (default `"trim"`): `"trim"`: the NREL baseline's steady state at the first wind
///         sample; `"optimum"`: at λ*.
///     action (default `"rate"`): `"rate"`: pitch and torque rates as fractions of the rate
///         limits (the seed's); `"pi_residual"`: offsets to the seed's PI, run inside the env
///         at every plant step (0 is the PI).
///     residual_pitch_deg (default 2.0): `"pi_residual"`: the pitch offset at an action of ±1,
///         deg.
///     residual_torque_nm (default 4000.0): `"pi_residual"`: the generator-torque offset at an
///         action of ±1, N m.
///     action_repeat (default 1): plant steps per env step, the action held and the rewards
///         summed (a decision interval of `action_repeat * dt_s`); native rollouts need 1.
///     terminate_on_overpower (default `False`): end the episode when electrical power exceeds
///         1.2 x rated.
///     params (default `None`): a `TurbineParams`; `None`: the NREL 5-MW.
///
/// Raises `ConfigError` or `OutOfRangeError` naming a bad value.
///
/// Example:
///     >>> from turbo.plant import EnvSpec
///     >>> spec = EnvSpec(case="B", wind_mean_m_s=9.0, channels=["pitch", "torque"])
///     >>> spec.obs_dim, spec.dt_s
///     (4, 0.025)
#[pyclass(module = "turbo.plant", frozen)]
pub struct EnvSpec {
    pub(crate) inner: Arc<EnvConfig>,
    case: String,
    aero: String,
    loads: String,
}

#[pymethods]
impl EnvSpec {
    /// `case="A"`: tracking reward r1; `case="B"`: power against loads, r2, with the loads of
    /// `loads` ("thrust": the rotor's |Fx|; "blade": the reference blade's hub-frame forces,
    /// BEM only; "thrust_rate": |dFx/dt| against power) over the PI's episode means
    /// (`reference_loads`, computed once per process on the spec's own winds when not given).
    /// Every case trips at `trip_speed` (default 1.2 x rated) and penalises speed above rated.
    #[new]
    #[pyo3(signature = (*, case = "A", aero = "surface", integrator = "euler", dt_s = 0.025, episode_steps = 4000,
        noise_sigma_m_s = 0.1, wind = None, wind_mean_m_s = 10.5, turbulence_class = "B", hub_height_m = 90.0,
        wind_record_s = Some(600.0), channels = Vec::new(), weight_tsr = 1.0, weight_power = 1.0, weight_loads = 1.0,
        loads = "thrust", reference_loads = None, trip = true, trip_speed_rad_s = None, weight_overspeed = 1.0,
        trip_penalty = 2.0, initial = "trim", action = "rate", residual_pitch_deg = 2.0,
        residual_torque_nm = 4000.0, action_repeat = 1, terminate_on_overpower = false, params = None))]
    fn new(
        py: Python<'_>,
        case: &str,
        aero: &str,
        integrator: &str,
        dt_s: f64,
        #[pyo3(from_py_with = count_usize)] episode_steps: usize,
        noise_sigma_m_s: f64,
        wind: Option<PyRef<'_, WindSeries>>,
        wind_mean_m_s: f64,
        turbulence_class: &str,
        hub_height_m: f64,
        wind_record_s: Option<f64>,
        channels: Vec<String>,
        weight_tsr: f64,
        weight_power: f64,
        weight_loads: f64,
        loads: &str,
        reference_loads: Option<HashMap<String, f64>>,
        trip: bool,
        trip_speed_rad_s: Option<f64>,
        weight_overspeed: f64,
        trip_penalty: f64,
        initial: &str,
        action: &str,
        residual_pitch_deg: f64,
        residual_torque_nm: f64,
        #[pyo3(from_py_with = count_usize)] action_repeat: usize,
        terminate_on_overpower: bool,
        params: Option<PyRef<'_, TurbineParams>>,
    ) -> PyResult<Self> {
        let base = run(py, Nrel5mw::shared)?;
        let aero_model = match aero {
            "surface" => base.surface_aero(),
            "bem" => base.bem_aero(),
            other => {
                return Err(config_error(format!(
                    "aero must be 'surface' or 'bem', got {other:?}"
                )))
            }
        };
        let integrator_kind: Integrator = parse(integrator)?;
        let load_set: LoadSet = parse(loads)?;
        let tracking = Reward::Tracking(Tracking {
            weight_tsr,
            weight_power,
        });
        if !matches!(case, "A" | "B") {
            return Err(config_error(format!(
                "case must be 'A' or 'B', got {case:?}"
            )));
        }
        let ch = Channels::from_names(&channels).map_err(config_error)?;
        let mut params = params.map_or_else(CoreParams::nrel5mw, |p| p.inner.clone());
        if let Some(v) = trip_speed_rad_s {
            params.max_rotor_speed_rad_s = v;
        }
        let wind = match wind {
            Some(w) => WindSource::Series(Arc::clone(&w.inner)),
            None => EnvConfig::kaimal_wind(
                wind_mean_m_s,
                parse(turbulence_class)?,
                hub_height_m,
                wind_record_s,
                episode_steps,
                dt_s,
            ),
        };
        let mut plant = core(PlantConfig::new(params, aero_model, dt_s))?;
        plant.integrator = integrator_kind;
        plant.terminate_on_overpower = terminate_on_overpower;
        let mut cfg = core(EnvConfig::seed_setup(
            plant,
            wind,
            tracking,
            base.tsr_opt,
            base.cp_max,
        ))?;
        cfg.noise_sigma_m_s = noise_sigma_m_s;
        cfg.episode_steps = episode_steps;
        cfg.channels = ch;
        cfg.speed = SpeedConstraint {
            trip,
            weight_overspeed,
            trip_penalty,
        };
        cfg.initial = parse(initial)?;
        core(cfg.validate())?;
        if case == "B" {
            let reference = if let Some(d) = reference_loads {
                reference_from_dict(&d)?
            } else {
                let key = format!("{aero}|{integrator}");
                let probe = cfg.clone();
                run(py, move || cached_reference(&probe, &key))?
            };
            cfg.reward = Reward::LoadMitigation(LoadMitigation {
                weight_power,
                weight_loads,
                loads: load_set,
                reference,
            });
            core(cfg.validate())?;
        }
        // After the PI's reference: it runs on rates.
        cfg.action =
            ActionForm::from_name(action, residual_pitch_deg.to_radians(), residual_torque_nm)
                .map_err(config_error)?;
        cfg.action_repeat = action_repeat;
        core(cfg.validate())?;
        Ok(Self {
            inner: Arc::new(cfg),
            case: case.to_owned(),
            aero: aero.to_owned(),
            loads: loads.to_owned(),
        })
    }

    /// "surface" or "bem".
    #[getter]
    fn aero(&self) -> &str {
        &self.aero
    }
    /// r2's load set (case B; also reported for case A).
    #[getter]
    fn loads(&self) -> &str {
        &self.loads
    }
    /// Case B's normalisation as a dict (W, N, N/s): `power`, `fx`, `blade_fx`, `blade_fy`,
    /// `blade_fz`, `fx_rate`; None for case A.
    #[getter]
    fn reference_loads(&self) -> Option<HashMap<&'static str, f64>> {
        match &self.inner.reward {
            Reward::LoadMitigation(l) => {
                let r = l.reference;
                let vals = [
                    r.power_w,
                    r.fx_n,
                    r.blade_force_n[0],
                    r.blade_force_n[1],
                    r.blade_force_n[2],
                    r.fx_rate_n_s,
                ];
                Some(REFERENCE_KEYS.into_iter().zip(vals).collect())
            }
            Reward::Tracking(_) => None,
        }
    }
    /// What an action means: "rate" or "pi_residual".
    #[getter]
    fn action(&self) -> &'static str {
        self.inner.action.name()
    }
    /// Plant steps per env step.
    #[getter]
    fn action_repeat(&self) -> usize {
        self.inner.action_repeat
    }
    /// The residual's scales `(pitch deg, torque N m)` for action "pi_residual"; None otherwise.
    #[getter]
    fn residual_scales(&self) -> Option<(f64, f64)> {
        match self.inner.action {
            ActionForm::PiResidual {
                pitch_rad,
                torque_nm,
            } => Some((pitch_rad.to_degrees(), torque_nm)),
            ActionForm::Rate => None,
        }
    }
    /// Rated rotor speed, rad/s.
    #[getter]
    fn rated_rotor_speed_rad_s(&self) -> f64 {
        self.inner.plant.params.rated_rotor_speed_rad_s
    }
    /// Over-speed trip level, rad/s.
    #[getter]
    fn trip_rotor_speed_rad_s(&self) -> f64 {
        self.inner.plant.params.max_rotor_speed_rad_s
    }
    /// Whether an over-speed ends the episode.
    #[getter]
    fn trip(&self) -> bool {
        self.inner.speed.trip
    }
    /// Rated electrical power, W.
    #[getter]
    fn rated_power_w(&self) -> f64 {
        self.inner.plant.params.rated_power_w
    }
    /// The optimal-torque gain `K = rho pi R^5 Cp_max / (2 lambda*^3 N^3)` on the generator side,
    /// N m / (rad/s)^2, from the rotor's own optimum: the seed's PI's torque law.
    #[getter]
    fn region2_k(&self) -> f64 {
        self.inner.region2_k
    }
    /// Observation length: 2 plus the extra `channels`.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }
    /// Env steps per episode.
    #[getter]
    fn episode_steps(&self) -> usize {
        self.inner.episode_steps
    }
    /// Plant step, s.
    #[getter]
    fn dt_s(&self) -> f64 {
        self.inner.plant.dt_s
    }
    /// "A" (reward r1) or "B" (reward r2).
    #[getter]
    fn case(&self) -> &str {
        &self.case
    }
    /// The rotor's pitch-0 optimum `(tsr, cp)` used by the reward and the Cp_max bound.
    #[getter]
    fn optimum(&self) -> (f64, f64) {
        (self.inner.tsr_opt, self.inner.cp_max)
    }
    /// Rate limits `(pitch rad/s, torque N m/s)`: a normalised action of 1 means these.
    #[getter]
    fn max_rates(&self) -> (f64, f64) {
        let p = &self.inner.plant.params;
        (p.max_pitch_rate_rad_s, p.max_generator_torque_rate_nm_s)
    }
    /// Names of the observation columns, in order.
    #[getter]
    fn observation_channels(&self) -> Vec<&'static str> {
        let c = &self.inner.channels;
        let mut v = vec!["wind_filtered", "rotor_speed"];
        for (on, name) in [
            (c.pitch, "pitch"),
            (c.torque, "torque"),
            (c.wind_raw, "wind_raw"),
            (c.tsr, "tsr"),
        ] {
            if on {
                v.push(name);
            }
        }
        v
    }
    /// Rotor radius, m.
    #[getter]
    fn radius_m(&self) -> f64 {
        self.inner.plant.aero.radius_m()
    }
    /// Air density, kg/m^3.
    #[getter]
    fn air_density_kg_m3(&self) -> f64 {
        self.inner.plant.params.air_density_kg_m3
    }
    /// Drivetrain inertia on the low-speed shaft, kg m^2.
    #[getter]
    fn total_inertia_kg_m2(&self) -> f64 {
        self.inner.plant.params.total_inertia_kg_m2()
    }
    /// Generator efficiency.
    #[getter]
    fn generator_efficiency(&self) -> f64 {
        self.inner.plant.params.generator_efficiency
    }
    /// Maximum generator torque, N m (the torque channel's upper bound).
    #[getter]
    fn max_torque_nm(&self) -> f64 {
        self.inner.plant.params.max_generator_torque_nm
    }
    /// The linear law's default scales at this spec's mean wind, as keyword arguments of
    /// `rollout(..., "linear")`: `state_offset` `(u0 m/s, omega0 rad/s)`, `state_scale`,
    /// `setpoint_offset` `(pitch0 rad, torque0 N m)` and `setpoint_scale`.
    fn linear_scales(&self) -> [(&'static str, (f64, f64)); 4] {
        let l = Linear::for_config(&self.inner, [0.0; 4]);
        let t = |v: [f64; 2]| (v[0], v[1]);
        [
            ("state_offset", t(l.state_offset)),
            ("state_scale", t(l.state_scale)),
            ("setpoint_offset", t(l.setpoint_offset)),
            ("setpoint_scale", t(l.setpoint_scale)),
        ]
    }
    /// Names of the info columns `BatchEnv.step` returns.
    #[staticmethod]
    fn info_channels() -> Vec<&'static str> {
        INFO_CHANNELS.to_vec()
    }
    /// Names of the summary columns, in order, of `rollout`'s summaries (after `controller`,
    /// `seed`, `episode`) and `summarise_episode`'s rows.
    #[staticmethod]
    fn summary_columns() -> Vec<&'static str> {
        summary_columns()
    }
    /// The summary columns only `rollout` fills (NaN in a step log's summary): the energies
    /// the plant integrates over its substeps.
    #[staticmethod]
    fn rollout_only_columns() -> Vec<&'static str> {
        ROLLOUT_ONLY_COLUMNS.to_vec()
    }
    /// The step-log columns `summarise_episode` reads: the reward, info channels, and the
    /// episode's start (`initial_rotor_speed`, `initial_pitch`, `initial_torque`).
    #[staticmethod]
    fn summary_inputs() -> Vec<&'static str> {
        SUMMARY_INPUTS
            .iter()
            .chain(&LOG_START_COLUMNS)
            .copied()
            .collect()
    }
}

impl EnvSpec {
    /// The native controller `name` ("baseline", "pi" or "linear") on this spec, with the
    /// linear law's overrides (gains `w`, offsets and scales) that `rollout` and `NativePolicy`
    /// take as keywords.
    pub(crate) fn native_controller(
        &self,
        name: &str,
        w: Option<[f64; 4]>,
        state: (Option<[f64; 2]>, Option<[f64; 2]>),
        setpoint: (Option<[f64; 2]>, Option<[f64; 2]>),
    ) -> PyResult<NativeController> {
        let scales = LinearScales {
            w,
            state_offset: state.0,
            state_scale: state.1,
            setpoint_offset: setpoint.0,
            setpoint_scale: setpoint.1,
        };
        NativeController::new(name, &self.inner, &scales).map_err(config_error)
    }
}
