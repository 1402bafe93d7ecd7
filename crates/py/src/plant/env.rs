//! `EnvSpec`: the environment's settings (`turbo_plant::env`), with the per-process cache of
//! case B's reference loads.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use pyo3::prelude::*;
use turbo_plant::controller::{Linear, LinearScales, NativeController};
use turbo_plant::env::{
    ActionForm, Channels, EnvConfig, GivenState, InitialState, WindSource, INFO_CHANNELS,
    STRUCTURAL_INFO_START,
};
use turbo_plant::plant::{Integrator, PlantConfig};
use turbo_plant::reward::{
    LoadMitigation, LoadReference, LoadSet, Reward, SpeedConstraint, Tracking,
};
use turbo_plant::rollout::{pi_reference, LOG_START_COLUMNS};
use turbo_plant::structure::StructuralProperties;
use turbo_plant::summary::{summary_columns, ROLLOUT_ONLY_COLUMNS, SUMMARY_INPUTS};
use turbo_plant::turbine::{Tuning, Turbine, TurbineFacts, CUT_IN_WIND_M_S, CUT_OUT_WIND_M_S};
use turbo_plant::wind::MeanWind;
use turbo_plant::{PlantError, TurbineParams as CoreParams};

use super::{parse, TurbineParams, WindSeries};
use crate::args::{
    count_usize, flag, instance_opt, real, real_map_opt, real_opt, text, texts, Fixed, Vector,
};
use crate::bem::Rotor;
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
        "{key}|{wind}|{:?}|{:?}|{:?}|{}|{}|{}|{:?}|{}",
        (
            cfg.tsr_opt,
            cfg.cp_max,
            cfg.plant.aero.radius_m(),
            cfg.pi_gains
        ),
        cfg.baseline,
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

const REFERENCE_KEYS: [&str; 7] = [
    "power",
    "fx",
    "blade_fx",
    "blade_fy",
    "blade_fz",
    "fx_rate",
    "tower_my_rate",
];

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
        tower_my_rate_nm_s: get("tower_my_rate"),
    })
}

/// A turbine's `structure` (a mapping in `StructuralProperties`' layout, through JSON), or
/// `None` where it has none.
fn turbine_structure(t: &Bound<'_, PyAny>) -> PyResult<Option<StructuralProperties>> {
    match t.getattr("structure") {
        Ok(v) if !v.is_none() => {
            let json = t.py().import("json")?.call_method1("dumps", (v,))?;
            let text: String = json.extract()?;
            core(StructuralProperties::from_json(&text)).map(Some)
        }
        _ => Ok(None),
    }
}

/// What `EnvSpec(turbine=...)` reads from a turbine: `rotor` (a `Rotor`) and `params` (a
/// `TurbineParams`), and where present `hub_height_m`, `min_generator_speed_rad_s`,
/// `cut_in_wind_m_s`, `cut_out_wind_m_s`, `pitch_natural_frequency_rad_s` and
/// `pitch_damping_ratio` (None or absent: the core's defaults).
fn turbine_parts(
    t: &Bound<'_, PyAny>,
) -> PyResult<(Arc<turbo_bem::Rotor>, CoreParams, TurbineFacts, Tuning)> {
    let need = |name: &str| {
        t.getattr(name).map_err(|_| {
            config_error(format!(
                "turbine must have `rotor` and `params` (a turbo.turbines.Turbine); it has no {name:?}"
            ))
        })
    };
    let rotor = need("rotor")?
        .extract::<PyRef<'_, Rotor>>()
        .map_err(|_| config_error("turbine.rotor must be a turbo.bem.Rotor"))?
        .inner
        .clone();
    let params = need("params")?
        .extract::<PyRef<'_, TurbineParams>>()
        .map_err(|_| config_error("turbine.params must be a turbo.plant.TurbineParams"))?
        .inner
        .clone();
    let optional = |name: &str| -> PyResult<Option<f64>> {
        match t.getattr(name) {
            Ok(v) if !v.is_none() => v
                .extract::<f64>()
                .map(Some)
                .map_err(|_| config_error(format!("turbine.{name} must be a number or None"))),
            _ => Ok(None),
        }
    };
    let facts = TurbineFacts {
        hub_height_m: optional("hub_height_m")?.unwrap_or(turbo_plant::nrel5mw::HUB_HEIGHT_M),
        min_generator_speed_rad_s: optional("min_generator_speed_rad_s")?,
        cut_in_wind_m_s: optional("cut_in_wind_m_s")?.unwrap_or(CUT_IN_WIND_M_S),
        cut_out_wind_m_s: optional("cut_out_wind_m_s")?.unwrap_or(CUT_OUT_WIND_M_S),
        fine_pitch_rad: optional("fine_pitch_rad")?,
    };
    let d = Tuning::default();
    let tuning = Tuning {
        pitch_natural_frequency_rad_s: optional("pitch_natural_frequency_rad_s")?
            .unwrap_or(d.pitch_natural_frequency_rad_s),
        pitch_damping_ratio: optional("pitch_damping_ratio")?.unwrap_or(d.pitch_damping_ratio),
        ..d
    };
    Ok((rotor, params, facts, tuning))
}

/// The core's turbine for `EnvSpec(turbine=...)`: the built-in NREL 5-MW without one, else the
/// one built from its parts (`turbine_parts`), which carries its own params.
fn base_turbine(
    py: Python<'_>,
    turbine: Option<&Bound<'_, PyAny>>,
    has_params: bool,
) -> PyResult<Arc<Turbine>> {
    let Some(t) = turbine else {
        return run(py, Turbine::nrel5mw);
    };
    if has_params {
        return Err(config_error(
            "give turbine= or params=, not both (a turbine carries its params)",
        ));
    }
    let (rotor, core_params, facts, tuning) = turbine_parts(t)?;
    let structure = turbine_structure(t)?;
    let shared = run(py, move || {
        Turbine::shared(&rotor, &core_params, &facts, &tuning)
    })?;
    Ok(match structure {
        Some(props) => Arc::new(Turbine {
            structure: Some(props),
            ..(*shared).clone()
        }),
        None => shared,
    })
}

/// `plant` on the plant kind `kind` ("rigid" or "structural").
fn with_plant_kind(
    plant: PlantConfig,
    base: &Turbine,
    kind: &str,
    substeps: usize,
) -> PyResult<PlantConfig> {
    match kind {
        "rigid" => Ok(plant),
        "structural" => {
            let props = base.structural_properties().map_err(config_error)?;
            core(plant.with_structure(&props, substeps))
        }
        other => Err(config_error(format!(
            "plant must be 'rigid' or 'structural', got {other:?}"
        ))),
    }
}

/// Fills `initial`'s given state from `initial_conditions` (which only `"given"` reads).
fn set_initial_conditions(
    initial: &mut InitialState,
    conditions: Option<HashMap<String, f64>>,
) -> PyResult<()> {
    match (initial, conditions) {
        (InitialState::Given(g), Some(d)) => *g = given_state(&d)?,
        (InitialState::Given(_), None) => {
            return Err(config_error(
                "initial='given' needs initial_conditions (a dict of rotor_speed_rad_s, \
                 pitch_deg, generator_torque_nm, tower_top_fa_m, tower_top_ss_m)",
            ))
        }
        (_, Some(_)) => {
            return Err(config_error(
                "initial_conditions is read only with initial='given'",
            ))
        }
        _ => {}
    }
    Ok(())
}

/// `initial_conditions`' dict as a [`GivenState`] (pitch in degrees at the edge).
fn given_state(d: &HashMap<String, f64>) -> PyResult<GivenState> {
    let mut g = GivenState::default();
    for (k, &v) in d {
        let slot = match k.as_str() {
            "rotor_speed_rad_s" => &mut g.rotor_speed_rad_s,
            "pitch_deg" => {
                g.pitch_rad = v.to_radians();
                continue;
            }
            "generator_torque_nm" => &mut g.generator_torque_nm,
            "tower_top_fa_m" => &mut g.tower_top_fa_m,
            "tower_top_ss_m" => &mut g.tower_top_ss_m,
            other => {
                return Err(config_error(format!(
                    "initial_conditions: unknown key {other:?}; the keys are rotor_speed_rad_s, \
                     pitch_deg, generator_torque_nm, tower_top_fa_m, tower_top_ss_m"
                )))
            }
        };
        *slot = v;
    }
    for (name, v) in [
        ("initial_conditions.rotor_speed_rad_s", g.rotor_speed_rad_s),
        ("initial_conditions.pitch_deg", g.pitch_rad),
        (
            "initial_conditions.generator_torque_nm",
            g.generator_torque_nm,
        ),
        ("initial_conditions.tower_top_fa_m", g.tower_top_fa_m),
        ("initial_conditions.tower_top_ss_m", g.tower_top_ss_m),
    ] {
        if !v.is_finite() {
            return Err(config_error(format!("{name} must be finite, got {v}")));
        }
    }
    Ok(g)
}

/// The settings of an environment: a turbine (the NREL 5-MW unless `turbine` is given) in the
/// seed's region-2.5 setup.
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
///     wind_mean_m_s (default 10.5): Kaimal mean wind, m/s (within the turbine's
///         cut-in..cut-out); the mean of `"rayleigh"` and `"weibull"`.
///     turbulence_class (default `"B"`): IEC class `"A"`, `"B"` or `"C"`.
///     hub_height_m (default `None`): m (sets the Kaimal length scale); `None`: the turbine's
///         (90.0 for the NREL 5-MW).
///     wind_record_s (default 600.0): s: each episode is the first `episode_steps` of its own
///         record of this length, scaled to sigma1 exactly; `None`: a periodic record of the
///         episode's length, not scaled.
///     channels (default `[]`): extra observations, in the order `pitch` (rad), `torque` (N m),
///         `wind_raw` (m/s), `tsr`, then the motion channels `generator_speed_lss` (rad/s),
///         `azimuth` (rad, 0 = blade 1 up) and, on the structural plant, `TTDspFA`, `TTDspSS`
///         (m), `YawBrTVxp`, `YawBrTVyp` (m/s), `YawBrTAxp`, `YawBrTAyp` (m/s^2, the last
///         step's), `NcIMURAys` (nacelle pitch acceleration, rad/s^2) and `YawBrTVxp_est` (m/s:
///         the fore-aft velocity estimated from `YawBrTAxp`, its leaky integral high-passed at
///         0.1 rad/s, what a turbine's controller can make of avrSWAP 53).
///     weight_tsr (default 1.0): r1's weight on the tip-speed-ratio error.
///     weight_power (default 1.0): r1's and r2's weight on power.
///     weight_loads (default 1.0): r2's weight on the loads.
///     loads (default `"thrust"`): r2's loads: `"thrust"` (rotor |Fx|), `"blade"` (reference
///         blade |Fx|, |Fy|, |Fz|; BEM only), `"thrust_rate"` (|dFx/dt| against power over the
///         PI's mean power), `"tower_rate"` (|dTwrBsMyt/dt|, the tower base's, against power;
///         plant='structural' only).
///     reference_loads (default `None`): r2's normalisation, a dict with keys `power`, `fx`,
///         `blade_fx`, `blade_fy`, `blade_fz`, `fx_rate`, `tower_my_rate`; `None`: the PI's means
///         on 8 reference winds of the spec (env seeds 0..7), once per process.
///     trip (default `True`): end the episode when the rotor exceeds `trip_speed_rad_s`.
///     trip_speed_rad_s (default `None`): rad/s; `None`: the turbine's, 1.2 x rated = 1.521
///         rad/s.
///     weight_overspeed (default 1.0): the over-speed penalty at the trip (it rises linearly
///         from 0 at rated speed).
///     trip_penalty (default 2.0): penalty per step left when a trip ends the episode.
///     initial (default `"trim"`): `"trim"`: the NREL baseline's steady state at the first wind
///         sample (on the structural plant, the tower and shaft in static equilibrium there);
///         `"optimum"`: at λ*; `"given"`: `initial_conditions`.
///     initial_conditions (default `None`): `initial="given"`: a dict of `rotor_speed_rad_s`,
///         `pitch_deg`, `generator_torque_nm`, `tower_top_fa_m`, `tower_top_ss_m` (missing
///         keys 0), the structure at rest there with no shaft twist (OpenFAST's initial state).
///     action (default `"rate"`): `"rate"`: pitch and torque rates as fractions of the rate
///         limits (the seed's); `"pi_residual"`: offsets to the seed's PI, run inside the env
///         at every plant step (0 is the PI); `"baseline_residual"`: the same offsets to the
///         NREL baseline (0 is the baseline, over the whole wind range).
///     residual_pitch_deg (default 2.0): the residual actions: the pitch offset at an action of ±1,
///         deg.
///     residual_torque_nm (default `None`): the residual actions: the generator-torque offset at an
///         action of ±1, N m; `None`: 4000 N m times the turbine's rated generator torque over
///         the NREL 5-MW's (`size_ratios`), so 4000 N m on the 5-MW.
///     action_repeat (default 1): plant steps per env step, the action held and the rewards
///         summed (a decision interval of `action_repeat * dt_s`); native rollouts need 1.
///     terminate_on_overpower (default `False`): end the episode when electrical power exceeds
///         1.2 x rated.
///     params (default `None`): a `TurbineParams` on the NREL 5-MW's rotor; `None`: the
///         turbine's.
///     turbine (default `None`): a `turbo.turbines.Turbine` (or any object with `rotor` and
///         `params`): the plant, the native controllers and the trim on that turbine, its
///         surface, optimum and baseline computed from it (docs/plant.md, "Any turbine");
///         `None`: the built-in NREL 5-MW.
///     wind_mean_distribution (default `"fixed"`): each episode's Kaimal mean: `"fixed"`
///         (`wind_mean_m_s`), `"uniform"` (over `wind_mean_range_m_s`), `"rayleigh"` (of mean
///         `wind_mean_m_s`, IEC 61400-1's DLC 1.1), `"weibull"` (mean `wind_mean_m_s`, shape
///         `weibull_shape`) or `"bins"`, drawn from the episode's seed.
///     wind_mean_range_m_s (default `None`): `(lo, hi)` m/s of `"uniform"`, `"rayleigh"` and
///         `"weibull"` (truncated there); `None`: the turbine's cut-in..cut-out.
///     weibull_shape (default 2.0): `"weibull"`'s shape k (2 is Rayleigh).
///     wind_mean_bins_m_s (default `None`): `"bins"`: the speeds, m/s, one drawn per episode
///         with equal chance.
///     rotor_effective_wind (default `False`): Kaimal wind averaged over the rotor disc (IEC
///         61400-1's coherence; docs/plant.md, "Rotor-effective wind") instead of the hub
///         point's; `False` keeps the seed's hub-point wind.
///     plant (default `"rigid"`): `"rigid"`: the 1-DOF drivetrain (the seed's); `"structural"`:
///         drivetrain torsion and the tower's first fore-aft and side-side modes, with their
///         loads in the info channels (docs/structure.md; the built-in NREL 5-MW only).
///     structural_substeps (default 1): `"structural"`: aerodynamic evaluations per plant step,
///         the structure integrated exactly between them.
///     wind_episodes_per_record (default 1): consecutive episodes cut from one Kaimal record,
///         each the next `episode_steps` of it (with its own measurement noise), the record
///         seeded and its mean drawn by the first one's seed; 1: each episode the start of its
///         own record. At most `wind_record_s` / the episode's duration.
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
    turbine: Arc<Turbine>,
    /// The object given as `turbine=`, kept for what only Python reads from it (a deck's
    /// DISCON.IN, for ROSCO); `None` for the built-in NREL 5-MW.
    source: Option<Py<PyAny>>,
    case: String,
    aero: String,
    loads: String,
}

#[pymethods]
impl EnvSpec {
    /// `case="A"`: tracking reward r1; `case="B"`: power against loads, r2, with the loads of
    /// `loads` ("thrust": the rotor's |Fx|; "blade": the reference blade's hub-frame forces,
    /// BEM only; "thrust_rate": |dFx/dt| against power; "tower_rate": |dTwrBsMyt/dt| against
    /// power, on the structural plant) over the PI's episode means
    /// (`reference_loads`, computed once per process on the spec's own winds when not given).
    /// Every case trips at `trip_speed` (default 1.2 x rated) and penalises speed above rated.
    #[new]
    #[pyo3(signature = (*, case = "A", aero = "surface", integrator = "euler", dt_s = 0.025, episode_steps = 4000,
        noise_sigma_m_s = 0.1, wind = None, wind_mean_m_s = 10.5, turbulence_class = "B", hub_height_m = None,
        wind_record_s = Some(600.0), channels = Vec::new(), weight_tsr = 1.0, weight_power = 1.0, weight_loads = 1.0,
        loads = "thrust", reference_loads = None, trip = true, trip_speed_rad_s = None, weight_overspeed = 1.0,
        trip_penalty = 2.0, initial = "trim", action = "rate", residual_pitch_deg = 2.0,
        residual_torque_nm = None, action_repeat = 1, terminate_on_overpower = false, params = None,
        turbine = None, wind_mean_distribution = "fixed", wind_mean_range_m_s = None, weibull_shape = 2.0,
        wind_mean_bins_m_s = None, rotor_effective_wind = false, wind_episodes_per_record = 1, plant = "rigid",
        structural_substeps = 1, initial_conditions = None))]
    fn new(
        py: Python<'_>,
        #[pyo3(from_py_with = text)] case: &str,
        #[pyo3(from_py_with = text)] aero: &str,
        #[pyo3(from_py_with = text)] integrator: &str,
        #[pyo3(from_py_with = real)] dt_s: f64,
        #[pyo3(from_py_with = count_usize)] episode_steps: usize,
        #[pyo3(from_py_with = real)] noise_sigma_m_s: f64,
        #[pyo3(from_py_with = instance_opt::<WindSeries>)] wind: Option<PyRef<'_, WindSeries>>,
        #[pyo3(from_py_with = real)] wind_mean_m_s: f64,
        #[pyo3(from_py_with = text)] turbulence_class: &str,
        #[pyo3(from_py_with = real_opt)] hub_height_m: Option<f64>,
        #[pyo3(from_py_with = real_opt)] wind_record_s: Option<f64>,
        #[pyo3(from_py_with = texts)] channels: Vec<String>,
        #[pyo3(from_py_with = real)] weight_tsr: f64,
        #[pyo3(from_py_with = real)] weight_power: f64,
        #[pyo3(from_py_with = real)] weight_loads: f64,
        #[pyo3(from_py_with = text)] loads: &str,
        #[pyo3(from_py_with = real_map_opt)] reference_loads: Option<HashMap<String, f64>>,
        #[pyo3(from_py_with = flag)] trip: bool,
        #[pyo3(from_py_with = real_opt)] trip_speed_rad_s: Option<f64>,
        #[pyo3(from_py_with = real)] weight_overspeed: f64,
        #[pyo3(from_py_with = real)] trip_penalty: f64,
        #[pyo3(from_py_with = text)] initial: &str,
        #[pyo3(from_py_with = text)] action: &str,
        #[pyo3(from_py_with = real)] residual_pitch_deg: f64,
        #[pyo3(from_py_with = real_opt)] residual_torque_nm: Option<f64>,
        #[pyo3(from_py_with = count_usize)] action_repeat: usize,
        #[pyo3(from_py_with = flag)] terminate_on_overpower: bool,
        #[pyo3(from_py_with = instance_opt::<TurbineParams>)] params: Option<
            PyRef<'_, TurbineParams>,
        >,
        turbine: Option<Bound<'_, PyAny>>,
        #[pyo3(from_py_with = text)] wind_mean_distribution: &str,
        wind_mean_range_m_s: Option<Fixed<2>>,
        #[pyo3(from_py_with = real)] weibull_shape: f64,
        wind_mean_bins_m_s: Option<Vector<'_>>,
        #[pyo3(from_py_with = flag)] rotor_effective_wind: bool,
        #[pyo3(from_py_with = count_usize)] wind_episodes_per_record: usize,
        #[pyo3(from_py_with = text)] plant: &str,
        #[pyo3(from_py_with = count_usize)] structural_substeps: usize,
        #[pyo3(from_py_with = real_map_opt)] initial_conditions: Option<HashMap<String, f64>>,
    ) -> PyResult<Self> {
        let plant_kind = plant;
        let base = base_turbine(py, turbine.as_ref(), params.is_some())?;
        let aero_model = base.aero(aero).map_err(config_error)?;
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
        let mut params = params.map_or_else(|| base.params.clone(), |p| p.inner.clone());
        if let Some(v) = trip_speed_rad_s {
            params.max_rotor_speed_rad_s = v;
        }
        let bins = match &wind_mean_bins_m_s {
            Some(v) => Some(v.as_slice()?.to_vec()),
            None => None,
        };
        let mean_wind = MeanWind::from_name(
            wind_mean_distribution,
            wind_mean_m_s,
            wind_mean_range_m_s.map_or_else(|| base.operating_range_m_s(), |r| (r.0[0], r.0[1])),
            weibull_shape,
            bins,
        )
        .map_err(config_error)?;
        // Before the Kaimal wind's own checks, so that a mean wind out of range is named as the
        // argument it came from (wind_mean_m_s), with the turbine's range.
        if wind.is_none() {
            core(base.check_mean_wind(wind_mean_m_s, &mean_wind))?;
        }
        let wind = match wind {
            Some(w) => WindSource::Series(Arc::clone(&w.inner)),
            None => EnvConfig::kaimal_wind(
                mean_wind.nominal_m_s(wind_mean_m_s),
                parse(turbulence_class)?,
                hub_height_m.unwrap_or(base.facts.hub_height_m),
                wind_record_s,
                episode_steps,
                dt_s,
            ),
        };
        let wind = core(wind.rotor_effective(rotor_effective_wind.then(|| base.rotor.radius_m())))?;
        let mut plant = core(PlantConfig::new(params, aero_model, dt_s))?;
        plant.integrator = integrator_kind;
        plant = with_plant_kind(plant, &base, plant_kind, structural_substeps)?;
        plant.terminate_on_overpower = terminate_on_overpower;
        let mut cfg = core(base.env_config(plant, wind, tracking))?;
        cfg.mean_wind = mean_wind;
        cfg.episodes_per_record = wind_episodes_per_record;
        cfg.noise_sigma_m_s = noise_sigma_m_s;
        cfg.episode_steps = episode_steps;
        cfg.channels = ch;
        cfg.speed = SpeedConstraint {
            trip,
            weight_overspeed,
            trip_penalty,
        };
        cfg.initial = base.initial_state(initial).map_err(config_error)?;
        set_initial_conditions(&mut cfg.initial, initial_conditions)?;
        core(cfg.validate())?;
        if case == "B" {
            let reference = if let Some(d) = reference_loads {
                reference_from_dict(&d)?
            } else {
                let key = format!("{aero}|{integrator}|{plant_kind}|{structural_substeps}");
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
        let residual_torque_nm = residual_torque_nm
            .unwrap_or_else(|| ActionForm::default_residual_torque_nm(&cfg.plant.params));
        cfg.action =
            ActionForm::from_name(action, residual_pitch_deg.to_radians(), residual_torque_nm)
                .map_err(config_error)?;
        cfg.action_repeat = action_repeat;
        core(cfg.validate())?;
        Ok(Self {
            inner: Arc::new(cfg),
            turbine: base,
            source: turbine.map(Bound::unbind),
            case: case.to_owned(),
            aero: aero.to_owned(),
            loads: loads.to_owned(),
        })
    }

    /// The object given as `turbine=` (a `turbo.turbines.Turbine` or any object like it), as
    /// given; `None` for the built-in NREL 5-MW.
    #[getter]
    fn turbine(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.source.as_ref().map(|t| t.clone_ref(py))
    }

    /// The turbine's cut-in and cut-out wind speeds `(m/s, m/s)`: the range a mean wind must
    /// lie in.
    #[getter]
    fn operating_range_m_s(&self) -> (f64, f64) {
        let f = &self.turbine.facts;
        (f.cut_in_wind_m_s, f.cut_out_wind_m_s)
    }
    /// How each episode's mean wind is chosen: "fixed", "uniform", "rayleigh", "weibull" or
    /// "bins".
    #[getter]
    fn wind_mean_distribution(&self) -> &'static str {
        self.inner.mean_wind.name()
    }
    /// The wind of the turbine's region 2.5, m/s: where the rotor at its optimal tip-speed
    /// ratio reaches rated speed or rated power, whichever first (the reproduction's operating
    /// point on any turbine; docs/plant.md).
    #[getter]
    fn region25_wind_m_s(&self) -> f64 {
        self.turbine.region25_wind_m_s()
    }
    /// This spec's turbine against the NREL 5-MW: `(rated rotor speed, rated generator torque)`
    /// over the 5-MW's, exactly `(1.0, 1.0)` on it; the linear law's scales and the residual's
    /// default torque are the 5-MW's times these.
    #[getter]
    fn size_ratios(&self) -> (f64, f64) {
        self.inner.plant.params.size_ratios()
    }
    /// Consecutive episodes cut from one Kaimal record (1: a record per episode).
    #[getter]
    fn wind_episodes_per_record(&self) -> usize {
        self.inner.episodes_per_record
    }
    /// The turbine's hub height, m (the default of `hub_height_m`).
    #[getter]
    fn turbine_hub_height_m(&self) -> f64 {
        self.turbine.facts.hub_height_m
    }
    /// The NREL baseline on this turbine, by field (generator side, SI units, radians):
    /// DISCON's on the built-in NREL 5-MW, tuned from the turbine otherwise (docs/plant.md).
    fn baseline_gains(&self) -> Vec<(&'static str, f64)> {
        let b = &self.inner.baseline;
        vec![
            ("region2_k", b.region2_k),
            ("cut_in_speed_rad_s", b.cut_in_speed_rad_s),
            ("region2_start_rad_s", b.region2_start_rad_s),
            ("rated_speed_rad_s", b.rated_speed_rad_s),
            ("rated_power_w", b.rated_power_w),
            ("region3_min_pitch_rad", b.region3_min_pitch_rad),
            ("pitch_kp_s", b.pitch_kp_s),
            ("pitch_ki", b.pitch_ki),
            ("pitch_kk_rad", b.pitch_kk_rad),
            ("pitch_ref_speed_rad_s", b.pitch_ref_speed_rad_s),
        ]
    }
    /// "surface" or "bem".
    #[getter]
    fn aero(&self) -> &str {
        &self.aero
    }
    /// "rigid" or "structural".
    #[getter]
    fn plant(&self) -> &'static str {
        if self.inner.plant.structure.is_some() {
            "structural"
        } else {
            "rigid"
        }
    }
    /// Structural sub-steps per plant step (1 on the rigid plant).
    #[getter]
    fn structural_substeps(&self) -> usize {
        self.inner.plant.structural_substeps()
    }
    /// The structural plant's free modes (generator free, no aerodynamics), lowest first: dicts
    /// of `frequency_hz`, `damped_frequency_hz` and `damping_ratio`; `[]` on the rigid plant.
    fn structural_modes(&self) -> Vec<HashMap<&'static str, f64>> {
        self.inner
            .plant
            .structure
            .as_ref()
            .map_or_else(Vec::new, |s| {
                s.modes()
                    .into_iter()
                    .map(|m| {
                        HashMap::from([
                            ("frequency_hz", m.frequency_hz),
                            ("damped_frequency_hz", m.damped_frequency_hz),
                            ("damping_ratio", m.damping_ratio),
                        ])
                    })
                    .collect()
            })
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
                    r.tower_my_rate_nm_s,
                ];
                Some(REFERENCE_KEYS.into_iter().zip(vals).collect())
            }
            Reward::Tracking(_) => None,
        }
    }
    /// What an action means: "rate", "pi_residual" or "baseline_residual".
    #[getter]
    fn action(&self) -> &'static str {
        self.inner.action.name()
    }
    /// Plant steps per env step.
    #[getter]
    fn action_repeat(&self) -> usize {
        self.inner.action_repeat
    }
    /// The residual's scales `(pitch deg, torque N m)` for the residual actions; None otherwise.
    #[getter]
    fn residual_scales(&self) -> Option<(f64, f64)> {
        self.inner
            .action
            .residual_scales()
            .map(|(pitch_rad, torque_nm)| (pitch_rad.to_degrees(), torque_nm))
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
    /// The spec itself: it is immutable, so a copy may share it.
    fn __copy__(slf: Py<Self>) -> Py<Self> {
        slf
    }
    fn __deepcopy__(slf: Py<Self>, _memo: &Bound<'_, PyAny>) -> Py<Self> {
        slf
    }
    /// Refused with a message: the spec holds the assembled turbine, not its keywords.
    fn __reduce__(_slf: &Bound<'_, Self>) -> PyResult<()> {
        Err(pyo3::exceptions::PyTypeError::new_err(
            "an EnvSpec cannot be pickled: send its keywords to the other process and build it \
             there (turbo.plant.EnvSpec(**keywords)); copy.copy and copy.deepcopy share it",
        ))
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
        self.inner.channels.names()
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
    /// The turbine's parameters (`TurbineParams`) the plant runs on.
    #[getter]
    fn params(&self) -> TurbineParams {
        TurbineParams {
            inner: self.inner.plant.params.clone(),
        }
    }
    /// The Cp/Ct/Cq surface the plant looks up (`aero="surface"`); `None` for BEM.
    #[getter]
    fn surface(&self) -> Option<crate::bem::CpSurface> {
        match &self.inner.plant.aero {
            turbo_plant::aero::Aero::Surface { surface, .. } => {
                Some(crate::bem::CpSurface::from_core(surface.as_ref().clone()))
            }
            turbo_plant::aero::Aero::Bem { .. } => None,
        }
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
    /// The info channels of the structural plant (0 on the rigid plant but
    /// `generator_speed_lss`, the rotor speed there): the tail of `info_channels()`.
    #[staticmethod]
    fn structural_info_channels() -> Vec<&'static str> {
        INFO_CHANNELS[STRUCTURAL_INFO_START..].to_vec()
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
        w: Option<Fixed<4>>,
        state: (Option<Fixed<2>>, Option<Fixed<2>>),
        setpoint: (Option<Fixed<2>>, Option<Fixed<2>>),
    ) -> PyResult<NativeController> {
        let scales = LinearScales {
            w: w.map(|f| f.0),
            state_offset: state.0.map(|f| f.0),
            state_scale: state.1.map(|f| f.0),
            setpoint_offset: setpoint.0.map(|f| f.0),
            setpoint_scale: setpoint.1.map(|f| f.0),
        };
        NativeController::new(name, &self.inner, &scales).map_err(config_error)
    }
}
