//! Bindings of `turbo-plant`: turbine parameters, wind records, the Butterworth filter, the
//! environment spec, the batched environment and native rollouts.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use turbo_plant::batch::{BatchEnv as CoreBatch, BatchOutputs, InfoLayout};
use turbo_plant::controller::{Linear, LinearScales, NativeController};
use turbo_plant::env::{ActionForm, Channels, EnvConfig, InitialState, WindSource, INFO_CHANNELS};
use turbo_plant::filter::{Sos, SosState};
use turbo_plant::nrel5mw::Nrel5mw;
use turbo_plant::plant::{Integrator, PlantConfig};
use turbo_plant::reward::{
    LoadMitigation, LoadReference, LoadSet, Reward, SpeedConstraint, Tracking,
};
use turbo_plant::rollout::{
    log_columns, pi_reference, rollouts, EpisodeSummary, LOG_START_COLUMNS,
};
use turbo_plant::summary::{
    summarise_log, summary_columns, EpisodeStart, SummaryValue, ROLLOUT_ONLY_COLUMNS,
    SUMMARY_INPUTS,
};
use turbo_plant::wind::{read_turbsim_bts, FieldReduction, Kaimal, WindSeries as CoreWind};
use turbo_plant::{PlantError, TurbineParams as CoreParams};

use crate::boundary::{core, matrix, run};
use crate::errors::{config_error, shape_error};

/// Turbine parameters (drivetrain, generator, actuators, limits), SI units.
#[pyclass(module = "turbo.plant", frozen)]
#[derive(Clone)]
pub struct TurbineParams {
    inner: CoreParams,
}

#[pymethods]
impl TurbineParams {
    /// The NREL 5-MW reference turbine (Jonkman et al. 2009).
    #[staticmethod]
    fn nrel5mw() -> Self {
        Self {
            inner: CoreParams::nrel5mw(),
        }
    }

    /// Loads a `.toml` or `.json` file with every field.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: run(py, || CoreParams::load(&path))?,
        })
    }

    /// The parameters as TOML text (what `load` reads).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// Inertia referred to the low-speed shaft, `J_rotor + N^2 J_gen`, kg m^2.
    #[getter]
    fn total_inertia(&self) -> f64 {
        self.inner.total_inertia_kg_m2()
    }

    #[getter]
    fn gearbox_ratio(&self) -> f64 {
        self.inner.gearbox_ratio
    }

    #[getter]
    fn generator_efficiency(&self) -> f64 {
        self.inner.generator_efficiency
    }

    #[getter]
    fn rated_power(&self) -> f64 {
        self.inner.rated_power_w
    }
}

/// A hub-height wind record (times in s, speeds in m/s).
#[pyclass(module = "turbo.plant", frozen)]
#[derive(Clone)]
pub struct WindSeries {
    inner: Arc<CoreWind>,
}

#[pymethods]
impl WindSeries {
    /// IEC 61400-1 Kaimal turbulence (normal turbulence model), reproducible from `seed`; with
    /// `match_sigma=True` the record's standard deviation is IEC's sigma1 exactly.
    #[staticmethod]
    #[pyo3(signature = (*, mean = 10.5, turbulence_class = "B", hub_height = 90.0, duration = 100.0, dt = 0.025, seed = 0, match_sigma = false))]
    fn kaimal(
        py: Python<'_>,
        mean: f64,
        turbulence_class: &str,
        hub_height: f64,
        duration: f64,
        dt: f64,
        seed: u64,
        match_sigma: bool,
    ) -> PyResult<Self> {
        let k = Kaimal {
            mean_m_s: mean,
            class: parse(turbulence_class)?,
            hub_height_m: hub_height,
            duration_s: duration,
            dt_s: dt,
            match_sigma,
        };
        Ok(Self {
            inner: Arc::new(run(py, || k.generate(seed))?),
        })
    }

    #[staticmethod]
    fn steady(speed: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(core(CoreWind::steady(speed))?),
        })
    }

    /// `before` until `at`, then `after`.
    #[staticmethod]
    fn step(before: f64, after: f64, at: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(core(CoreWind::step(before, after, at))?),
        })
    }

    /// `start_speed` until `start`, linear to `end_speed` at `end`.
    #[staticmethod]
    fn ramp(start_speed: f64, end_speed: f64, start: f64, end: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(core(CoreWind::ramp(start_speed, end_speed, start, end))?),
        })
    }

    /// Samples `time`, `speed` (1-D arrays of one length).
    #[new]
    fn new(time: PyReadonlyArray1<'_, f64>, speed: PyReadonlyArray1<'_, f64>) -> PyResult<Self> {
        let t = time
            .as_slice()
            .map_err(|_| shape_error("time must be a contiguous 1-D float64 array"))?
            .to_vec();
        let u = speed
            .as_slice()
            .map_err(|_| shape_error("speed must be a contiguous 1-D float64 array"))?
            .to_vec();
        Ok(Self {
            inner: Arc::new(core(CoreWind::new(t, u))?),
        })
    }

    /// CSV with `time_s, wind_speed_m_s` columns.
    #[staticmethod]
    fn from_csv(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(run(py, || CoreWind::read_csv(&path))?),
        })
    }

    /// An OpenFAST/InflowWind uniform-wind file (`.hh`, `.wnd`); time and speed columns.
    #[staticmethod]
    fn from_uniform_wind(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(run(py, || CoreWind::read_uniform_wind(&path))?),
        })
    }

    /// A TurbSim `.bts` full field reduced to the hub point, or (with `disc_radius`) the mean
    /// over the rotor disc.
    #[staticmethod]
    #[pyo3(signature = (path, *, disc_radius = None))]
    fn from_turbsim(py: Python<'_>, path: PathBuf, disc_radius: Option<f64>) -> PyResult<Self> {
        let red = disc_radius.map_or(FieldReduction::HubPoint, |radius_m| {
            FieldReduction::DiscAverage { radius_m }
        });
        Ok(Self {
            inner: Arc::new(run(py, || read_turbsim_bts(&path, red))?),
        })
    }

    #[getter]
    fn time<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.times().to_vec().into_pyarray(py)
    }

    #[getter]
    fn speed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.speeds().to_vec().into_pyarray(py)
    }

    /// Speed at time `t` (linear between samples, held outside).
    fn at(&self, t: f64) -> f64 {
        self.inner.at(t)
    }
}

/// Butterworth low-pass second-order sections in SciPy's array layout `(n, 6)` (SciPy's transfer
/// function; the sections pair poles and zeros in another order):
/// `[b0, b1, b2, 1, a1, a2]`.
#[pyfunction]
#[pyo3(signature = (order = 5, cutoff = 0.25, fs = 40.0))]
pub fn butter_lowpass(
    py: Python<'_>,
    order: usize,
    cutoff: f64,
    fs: f64,
) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let sos = core(Sos::butter_lowpass(order, cutoff, fs))?;
    let flat: Vec<f64> = sos
        .sections()
        .iter()
        .flat_map(|s| [s[0], s[1], s[2], 1.0, s[3], s[4]])
        .collect();
    flat.into_pyarray(py).reshape([sos.sections().len(), 6])
}

/// Filters `x` causally with the Butterworth low-pass; `steady=True` starts from the steady
/// state of the first sample (SciPy's `sosfilt_zi * x[0]`), else from zero.
#[pyfunction]
#[pyo3(signature = (x, *, order = 5, cutoff = 0.25, fs = 40.0, steady = false))]
pub fn lowpass<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    order: usize,
    cutoff: f64,
    fs: f64,
    steady: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let sos = core(Sos::butter_lowpass(order, cutoff, fs))?;
    let x = x
        .as_slice()
        .map_err(|_| shape_error("x must be a contiguous 1-D float64 array"))?;
    let mut st = match (steady, x.first()) {
        (true, Some(&x0)) => SosState::steady(&sos, x0),
        _ => SosState::zeros(&sos),
    };
    Ok(x.iter()
        .map(|&v| st.step(&sos, v))
        .collect::<Vec<_>>()
        .into_pyarray(py))
}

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

fn parse<T: std::str::FromStr<Err = String>>(v: &str) -> PyResult<T> {
    v.parse().map_err(config_error)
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
    #[pyo3(signature = (*, case = "A", aero = "surface", integrator = "euler", dt = 0.025, episode_steps = 4000,
        noise_sigma = 0.1, wind = None, wind_mean = 10.5, turbulence_class = "B", hub_height = 90.0,
        wind_record = Some(600.0), channels = Vec::new(), weight_tsr = 1.0, weight_power = 1.0, weight_loads = 1.0,
        loads = "thrust", reference_loads = None, trip = true, trip_speed = None, weight_overspeed = 1.0,
        trip_penalty = 2.0, initial = "trim", action = "rate", residual_pitch_deg = 2.0,
        residual_torque_nm = 4000.0, action_repeat = 1, terminate_on_overpower = false, params = None))]
    fn new(
        py: Python<'_>,
        case: &str,
        aero: &str,
        integrator: &str,
        dt: f64,
        episode_steps: usize,
        noise_sigma: f64,
        wind: Option<PyRef<'_, WindSeries>>,
        wind_mean: f64,
        turbulence_class: &str,
        hub_height: f64,
        wind_record: Option<f64>,
        channels: Vec<String>,
        weight_tsr: f64,
        weight_power: f64,
        weight_loads: f64,
        loads: &str,
        reference_loads: Option<HashMap<String, f64>>,
        trip: bool,
        trip_speed: Option<f64>,
        weight_overspeed: f64,
        trip_penalty: f64,
        initial: &str,
        action: &str,
        residual_pitch_deg: f64,
        residual_torque_nm: f64,
        action_repeat: usize,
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
        if let Some(v) = trip_speed {
            params.max_rotor_speed_rad_s = v;
        }
        let wind = match wind {
            Some(w) => WindSource::Series(Arc::clone(&w.inner)),
            None => EnvConfig::kaimal_wind(
                wind_mean,
                parse(turbulence_class)?,
                hub_height,
                wind_record,
                episode_steps,
                dt,
            ),
        };
        let mut plant = core(PlantConfig::new(params, aero_model, dt))?;
        plant.integrator = integrator_kind;
        plant.terminate_on_overpower = terminate_on_overpower;
        let mut cfg = core(EnvConfig::seed_setup(
            plant,
            wind,
            tracking,
            base.tsr_opt,
            base.cp_max,
        ))?;
        cfg.noise_sigma_m_s = noise_sigma;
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
    fn rated_rotor_speed(&self) -> f64 {
        self.inner.plant.params.rated_rotor_speed_rad_s
    }
    /// Over-speed trip level, rad/s.
    #[getter]
    fn trip_rotor_speed(&self) -> f64 {
        self.inner.plant.params.max_rotor_speed_rad_s
    }
    /// Whether an over-speed ends the episode.
    #[getter]
    fn trip(&self) -> bool {
        self.inner.speed.trip
    }
    /// Rated electrical power, W.
    #[getter]
    fn rated_power(&self) -> f64 {
        self.inner.plant.params.rated_power_w
    }
    /// The optimal-torque gain `K = rho pi R^5 Cp_max / (2 lambda*^3 N^3)` on the generator side,
    /// N m / (rad/s)^2, from the rotor's own optimum: the seed's PI's torque law.
    #[getter]
    fn region2_k(&self) -> f64 {
        self.inner.region2_k
    }
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }
    #[getter]
    fn episode_steps(&self) -> usize {
        self.inner.episode_steps
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.plant.dt_s
    }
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
    fn radius(&self) -> f64 {
        self.inner.plant.aero.radius_m()
    }
    /// Air density, kg/m^3.
    #[getter]
    fn air_density(&self) -> f64 {
        self.inner.plant.params.air_density_kg_m3
    }
    /// Drivetrain inertia on the low-speed shaft, kg m^2.
    #[getter]
    fn total_inertia(&self) -> f64 {
        self.inner.plant.params.total_inertia_kg_m2()
    }
    /// Generator efficiency.
    #[getter]
    fn generator_efficiency(&self) -> f64 {
        self.inner.plant.params.generator_efficiency
    }
    /// Maximum generator torque, N m (the torque channel's upper bound).
    #[getter]
    fn max_torque(&self) -> f64 {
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

/// `num_envs` turbines stepped in parallel, with NEXT_STEP autoreset.
#[pyclass(module = "turbo.plant")]
pub struct BatchEnv {
    inner: CoreBatch,
    obs_dim: usize,
}

#[pymethods]
impl BatchEnv {
    /// Sub-env `i` is seeded with `seed + i`.
    #[new]
    #[pyo3(signature = (spec, num_envs, *, seed = 0))]
    fn new(py: Python<'_>, spec: PyRef<'_, EnvSpec>, num_envs: usize, seed: u64) -> PyResult<Self> {
        let cfg = Arc::clone(&spec.inner);
        let obs_dim = cfg.obs_dim();
        Ok(Self {
            inner: run(py, move || CoreBatch::new(cfg, num_envs, seed))?,
            obs_dim,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// Resets every sub-env; returns observations `(num_envs, obs_dim)`.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut obs = vec![0.0; self.inner.len() * self.obs_dim];
        let inner = &mut self.inner;
        run(py, || inner.reset(seed, &mut obs))?;
        obs.into_pyarray(py)
            .reshape([self.inner.len(), self.obs_dim])
    }

    /// Starts the next episode of the sub-envs where `mask` `(num_envs,)` is True (what their
    /// autoreset would start) and writes their observations into those rows of `obs`
    /// `(num_envs, obs_dim)`; a sub-env reset so has no autoreset pending. Releases the GIL.
    fn reset_lanes(
        &mut self,
        py: Python<'_>,
        mask: PyReadonlyArray1<'_, bool>,
        obs: &Bound<'_, PyArray2<f64>>,
    ) -> PyResult<()> {
        let n = self.inner.len();
        if obs.shape() != [n, self.obs_dim] {
            return Err(shape_error(format!(
                "obs must have shape ({n}, {}), got {:?}",
                self.obs_dim,
                obs.shape()
            )));
        }
        let mask = mask
            .as_slice()
            .map_err(|_| shape_error("mask must be a C-contiguous bool array"))?;
        if mask.len() != n {
            return Err(shape_error(format!(
                "mask must have shape ({n},), got ({},)",
                mask.len()
            )));
        }
        let mut obs = obs
            .try_readwrite()
            .map_err(|_| shape_error("obs is not writeable"))?;
        let obs = obs
            .as_slice_mut()
            .map_err(|_| shape_error("obs must be a C-contiguous array"))?;
        let inner = &mut self.inner;
        run(py, || inner.reset_lanes(mask, obs))
    }

    /// Steps with normalised actions `(num_envs, 2)` into the given output arrays:
    /// obs `(n, obs_dim)`, rewards `(n,)`, terminated and truncated `(n,)` bool, info
    /// `(n, len(EnvSpec.info_channels()))`, or `(channels, n)` with `info_layout="channel"`.
    /// Releases the GIL.
    #[pyo3(signature = (actions, obs, rewards, terminated, truncated, info, *, info_layout = "env"))]
    #[allow(clippy::too_many_arguments)]
    fn step_into(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        obs: &Bound<'_, PyArray2<f64>>,
        rewards: &Bound<'_, PyArray1<f64>>,
        terminated: &Bound<'_, PyArray1<bool>>,
        truncated: &Bound<'_, PyArray1<bool>>,
        info: &Bound<'_, PyArray2<f64>>,
        info_layout: &str,
    ) -> PyResult<()> {
        let n = self.inner.len();
        let m = INFO_CHANNELS.len();
        let (layout, info_shape) = match info_layout {
            "env" => (InfoLayout::EnvMajor, [n, m]),
            "channel" => (InfoLayout::ChannelMajor, [m, n]),
            other => {
                return Err(config_error(format!(
                    "info_layout must be 'env' or 'channel', got {other:?}"
                )))
            }
        };
        if info.shape() != info_shape {
            return Err(shape_error(format!(
                "info must have shape {info_shape:?} for info_layout={info_layout:?}, got {:?}",
                info.shape()
            )));
        }
        if obs.shape() != [n, self.obs_dim] {
            return Err(shape_error(format!(
                "obs must have shape ({n}, {}), got {:?}",
                self.obs_dim,
                obs.shape()
            )));
        }
        let a = matrix("actions", &actions, n, 2)?;
        let mut obs = obs
            .try_readwrite()
            .map_err(|_| shape_error("obs is not writeable"))?;
        let mut rewards = rewards
            .try_readwrite()
            .map_err(|_| shape_error("rewards is not writeable"))?;
        let mut terminated = terminated
            .try_readwrite()
            .map_err(|_| shape_error("terminated is not writeable"))?;
        let mut truncated = truncated
            .try_readwrite()
            .map_err(|_| shape_error("truncated is not writeable"))?;
        let mut info = info
            .try_readwrite()
            .map_err(|_| shape_error("info is not writeable"))?;
        let contiguous = |what: &str| shape_error(format!("{what} must be a C-contiguous array"));
        let mut out = BatchOutputs {
            obs: obs.as_slice_mut().map_err(|_| contiguous("obs"))?,
            rewards: rewards.as_slice_mut().map_err(|_| contiguous("rewards"))?,
            terminated: terminated
                .as_slice_mut()
                .map_err(|_| contiguous("terminated"))?,
            truncated: truncated
                .as_slice_mut()
                .map_err(|_| contiguous("truncated"))?,
            info: info.as_slice_mut().map_err(|_| contiguous("info"))?,
        };
        let inner = &mut self.inner;
        run(py, || inner.step_with(a, &mut out, layout))
    }
}

fn summary_row<'py>(
    py: Python<'py>,
    controller: &str,
    s: &EpisodeSummary,
    bem: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("controller", controller)?;
    d.set_item("seed", s.seed)?;
    d.set_item("episode", s.episode)?;
    set_summary(&d, s, bem)?;
    Ok(d)
}

/// The summary's columns into `d`, as the core names them.
fn set_summary(d: &Bound<'_, PyDict>, s: &EpisodeSummary, bem: bool) -> PyResult<()> {
    for (name, v) in s.columns(bem) {
        match v {
            SummaryValue::Count(n) => d.set_item(name, n)?,
            SummaryValue::Flag(b) => d.set_item(name, b)?,
            SummaryValue::Real(x) => d.set_item(name, x)?,
        }
    }
    Ok(())
}

/// The summary of one episode's step log (one row per plant step): `columns` maps at least
/// `EnvSpec.summary_inputs()` to float arrays, flags as 1.0 or 0.0 and the start columns
/// constant. Returns the `EnvSpec.summary_columns()` of `rollout`'s summary of the same steps,
/// bit for bit, but for `EnvSpec.rollout_only_columns()` (NaN).
#[pyfunction]
pub fn summarise_episode<'py>(
    py: Python<'py>,
    spec: PyRef<'_, EnvSpec>,
    columns: HashMap<String, PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let column = |name: &str| {
        columns
            .get(name)
            .ok_or_else(|| shape_error(format!("the step log has no column {name:?}")))?
            .as_slice()
            .map_err(|_| shape_error(format!("column {name:?} must be C-contiguous")))
    };
    let inputs = SUMMARY_INPUTS
        .iter()
        .map(|n| column(n))
        .collect::<PyResult<Vec<_>>>()?;
    let first = |name: &str| -> PyResult<f64> {
        column(name)?
            .first()
            .copied()
            .ok_or_else(|| shape_error("the step log has no rows"))
    };
    let [w0, pitch0, torque0] = LOG_START_COLUMNS;
    let start = EpisodeStart {
        rotor_speed_rad_s: first(w0)?,
        pitch_rad: first(pitch0)?,
        torque_nm: first(torque0)?,
    };
    let s = core(summarise_log(&spec.inner, &inputs, start))?;
    let d = PyDict::new(py);
    set_summary(&d, &s, spec.inner.plant.aero.is_bem())?;
    Ok(d)
}

/// Whole episodes of a native controller, one per seed, in parallel and without a Python step
/// loop. `controller`: "baseline" (NREL 5-MW), "pi" (the seed's), or "linear" (with `w`, a
/// row-major 2x2 gain from the normalised state to pitch and torque setpoints; the offsets and
/// scales default to those of `Linear::around_optimum` at the spec's mean wind).
/// `episodes[i]` (default 0) picks the episode of `seeds[i]`'s sequence: what an env seeded with
/// it plays after that many resets. Returns a polars DataFrame of summaries and, with
/// `log=True`, a list of per-episode step-log DataFrames.
#[pyfunction]
#[pyo3(signature = (spec, controller, seeds, *, episodes = None, w = None, state_offset = None, state_scale = None, setpoint_offset = None, setpoint_scale = None, log = false))]
#[allow(clippy::too_many_arguments)]
pub fn rollout<'py>(
    py: Python<'py>,
    spec: PyRef<'_, EnvSpec>,
    controller: &str,
    seeds: Vec<u64>,
    episodes: Option<Vec<u64>>,
    w: Option<[f64; 4]>,
    state_offset: Option<[f64; 2]>,
    state_scale: Option<[f64; 2]>,
    setpoint_offset: Option<[f64; 2]>,
    setpoint_scale: Option<[f64; 2]>,
    log: bool,
) -> PyResult<(Bound<'py, PyAny>, Option<Bound<'py, PyList>>)> {
    let cfg = Arc::clone(&spec.inner);
    let scales = LinearScales {
        w,
        state_offset,
        state_scale,
        setpoint_offset,
        setpoint_scale,
    };
    let native = NativeController::new(controller, &cfg, &scales).map_err(config_error)?;
    let episodes = episodes.unwrap_or_else(|| vec![0; seeds.len()]);
    if episodes.len() != seeds.len() {
        return Err(shape_error(format!(
            "episodes must have one entry per seed ({}), got {}",
            seeds.len(),
            episodes.len()
        )));
    }
    let bem = cfg.plant.aero.is_bem();
    let jobs = seeds
        .iter()
        .zip(&episodes)
        .map(|(&s, &e)| (native.make(), s, e))
        .collect();
    let results = run(py, move || rollouts(&cfg, jobs, log))?;
    let pl = py.import("polars")?;
    let rows = PyList::empty(py);
    for (s, _) in &results {
        rows.append(summary_row(py, controller, s, bem)?)?;
    }
    let summaries = pl.getattr("DataFrame")?.call1((rows,))?;
    let logs = if log {
        let list = PyList::empty(py);
        let names = log_columns();
        for (_, l) in &results {
            let d = PyDict::new(py);
            if let Some(l) = l {
                for (name, col) in names.iter().zip(&l.columns) {
                    d.set_item(*name, col.clone().into_pyarray(py))?;
                }
            }
            list.append(pl.getattr("DataFrame")?.call1((d,))?)?;
        }
        Some(list)
    } else {
        None
    };
    Ok((summaries, logs))
}
