//! Any turbine in the plant: its rotor and parameters, the lookup surface computed from the
//! rotor on a grid that covers the turbine's operating range, the rotor's optimum, and the NREL
//! baseline controller tuned from them. [`Turbine::nrel5mw`] is the built-in NREL 5-MW
//! ([`crate::nrel5mw::Nrel5mw`], with DISCON's own baseline); [`Turbine::build`] assembles any
//! other.
//!
//! The baseline's tuning follows Jonkman et al. 2009 (NREL/TP-500-38060, ch. 7), the method the
//! NREL 5-MW's DISCON gains come from:
//! - region 2: `K = rho pi R^5 Cp_max / (2 lambda*^3 N^3)` ([`optimal_torque_gain`]);
//! - region 1.5 from the deck's minimum generator speed (ROSCO's `VS_MinOMSpd`) down to 670/871
//!   of it (the 5-MW's proportions), region 2.5 with 10 % slip, region 3 above 99 % of rated
//!   generator speed;
//! - the pitch PI on the generator-speed error, designed on the rigid drivetrain
//!   (ch. 7.2, eqs. 7-9 to 7-11): `Kp = 2 I Omega0 zeta omega_n / (N (-dP/dtheta))` and
//!   `Ki = I Omega0 omega_n^2 / (N (-dP/dtheta))` with `omega_n = 0.6 rad/s`, `zeta = 0.7`, and
//!   the sensitivity `dP/dtheta` taken from the surface at the region-3 trims (rated speed,
//!   rated power) from rated wind to cut-out, fitted linearly in pitch,
//!   `dP/dtheta = dP/dtheta(0) (1 + theta / theta_K)` (least squares; theta_K at least 1 deg,
//!   [`THETA_K_MIN_RAD`]); the gains are scheduled with `1 / (1 + theta / theta_K)`.

use std::sync::{Arc, Mutex, OnceLock, Weak};

use turbo_bem::roots::brentq;
use turbo_bem::{CpSurface, Rotor};

use crate::aero::Aero;
use crate::controller::{optimal_torque_gain, Baseline, SeedPi};
use crate::env::{EnvConfig, InitialState, WindSource};
use crate::error::{Num, PlantError, Result};
use crate::nrel5mw::{self, Nrel5mw};
use crate::plant::PlantConfig;
use crate::reward::Reward;
use crate::wind::MeanWind;
use crate::TurbineParams;

use crate::units::RPM;

/// Cut-in and cut-out wind speed of the NREL 5-MW, m/s (Jonkman et al. 2009, Table 1-1); also
/// those of the IEA 15-MW (Gaertner et al. 2020, NREL/TP-5000-75698, Table 1) and the defaults
/// where a deck does not say.
pub const CUT_IN_WIND_M_S: f64 = 3.0;
pub const CUT_OUT_WIND_M_S: f64 = 25.0;

/// The smallest pitch at which the fitted sensitivity doubles, rad (1 deg; see
/// [`pitch_sensitivity`]).
pub const THETA_K_MIN_RAD: f64 = 0.017_453_292_519_943_295;

/// What the plant needs to know about a turbine beyond its rotor and [`TurbineParams`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurbineFacts {
    /// Hub height, m (the Kaimal length scale).
    pub hub_height_m: f64,
    /// The lowest generator speed of the torque schedule, rad/s (DISCON's `VS_MinOMSpd`);
    /// `None`: the NREL 5-MW's proportion of rated speed (871 of 1173.7 rpm).
    pub min_generator_speed_rad_s: Option<f64>,
    pub cut_in_wind_m_s: f64,
    pub cut_out_wind_m_s: f64,
    /// The pitch below rated, rad (DISCON's `PC_FinePit`); `None`: the minimum pitch.
    pub fine_pitch_rad: Option<f64>,
}

impl TurbineFacts {
    /// The NREL 5-MW's.
    pub fn nrel5mw() -> Self {
        Self {
            hub_height_m: nrel5mw::HUB_HEIGHT_M,
            min_generator_speed_rad_s: Some(871.0 * RPM),
            cut_in_wind_m_s: CUT_IN_WIND_M_S,
            cut_out_wind_m_s: CUT_OUT_WIND_M_S,
            fine_pitch_rad: None,
        }
    }

    /// The pitch below rated, rad: [`Self::fine_pitch_rad`] or the minimum pitch.
    pub fn fine_pitch(&self, params: &TurbineParams) -> f64 {
        self.fine_pitch_rad.unwrap_or(params.min_pitch_rad)
    }

    fn validate(&self, params: &TurbineParams) -> Result<()> {
        let bad = |name: &'static str, value: f64, expected: &'static str| {
            Err(PlantError::OutOfRange {
                name,
                value,
                expected,
            })
        };
        if !(self.hub_height_m.is_finite() && (1.0..=1000.0).contains(&self.hub_height_m)) {
            return bad("hub_height_m", self.hub_height_m, "1 to 1000 m");
        }
        if !(self.cut_in_wind_m_s.is_finite() && (0.5..=50.0).contains(&self.cut_in_wind_m_s)) {
            return bad("cut_in_wind_m_s", self.cut_in_wind_m_s, "0.5 to 50 m/s");
        }
        if !(self.cut_out_wind_m_s.is_finite()
            && self.cut_out_wind_m_s > self.cut_in_wind_m_s
            && self.cut_out_wind_m_s <= 50.0)
        {
            return bad(
                "cut_out_wind_m_s",
                self.cut_out_wind_m_s,
                "above cut-in and at most 50 m/s",
            );
        }
        if let Some(f) = self.fine_pitch_rad {
            if !(f.is_finite() && f >= params.min_pitch_rad && f < params.max_pitch_rad) {
                return bad(
                    "fine_pitch_rad",
                    f,
                    "within the pitch limits (min_pitch_rad <= fine < max_pitch_rad)",
                );
            }
        }
        if let Some(w) = self.min_generator_speed_rad_s {
            let rated = params.gearbox_ratio * params.rated_rotor_speed_rad_s;
            if !(w.is_finite() && w > 0.0 && w < 0.9 * rated) {
                return bad(
                    "min_generator_speed_rad_s",
                    w,
                    "above 0 and below 0.9 x rated generator speed",
                );
            }
        }
        Ok(())
    }
}

/// Knobs of [`tune_baseline`]; the defaults are Jonkman's (NREL/TP-500-38060, ch. 7).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tuning {
    /// Natural frequency of the pitch loop, rad/s.
    pub pitch_natural_frequency_rad_s: f64,
    /// Damping ratio of the pitch loop.
    pub pitch_damping_ratio: f64,
    /// Corner frequency of the generator-speed low-pass, rad/s (0.25 Hz).
    pub speed_filter_rad_s: f64,
}

impl Default for Tuning {
    fn default() -> Self {
        Self {
            pitch_natural_frequency_rad_s: 0.6,
            pitch_damping_ratio: 0.7,
            speed_filter_rad_s: std::f64::consts::FRAC_PI_2,
        }
    }
}

/// The power sensitivity to pitch at the region-3 trims, fitted `dP/dtheta(theta) =
/// dp_dpitch_w_rad (1 + theta / theta_k_rad)`.
#[derive(Clone, Debug, PartialEq)]
pub struct PitchSensitivity {
    /// Extrapolated to pitch 0, W/rad (negative).
    pub dp_dpitch_w_rad: f64,
    /// The pitch at which the sensitivity has doubled, rad.
    pub theta_k_rad: f64,
    /// The trims it was fitted on: `(wind m/s, pitch rad, dP/dtheta W/rad)`.
    pub points: Vec<(f64, f64, f64)>,
}

/// A turbine assembled for the plant.
#[derive(Clone, Debug)]
pub struct Turbine {
    pub rotor: Arc<Rotor>,
    pub params: TurbineParams,
    pub facts: TurbineFacts,
    /// Cp/Ct/Cq on a grid that covers the operating range ([`surface_grid`]).
    pub surface: Arc<CpSurface>,
    /// The rotor's optimum at fine pitch: lambda* and Cp_max.
    pub tsr_opt: f64,
    pub cp_max: f64,
    /// The NREL baseline on this turbine (DISCON's for the built-in 5-MW, else tuned).
    pub baseline: Baseline,
    /// The seed's PI's gains `(Kp s, Ki)` on generator speed: its Table 1 on the 5-MW, else the
    /// tuned baseline's at pitch 0.
    pub pi_gains: (f64, f64),
    /// The fit the pitch gains come from (`None` for the built-in 5-MW, whose gains are DISCON's).
    pub sensitivity: Option<PitchSensitivity>,
    /// Tower, nacelle, hub, blade masses and drivetrain stiffness for the structural plant
    /// (`None`: only the rigid plant).
    pub structure: Option<crate::structure::StructuralProperties>,
}

/// The wind at which the surfaces are computed, m/s (the seed's; with single-Reynolds polars the
/// surface does not depend on it).
pub const SURFACE_WIND_M_S: f64 = nrel5mw::WIND_MEAN_M_S;

/// The grid a turbine's surface is computed on: tip-speed ratio in steps of 0.05 from 0.5 (a
/// rotor slowed far below its schedule, as with no control) to twice the ratio at cut-in wind and
/// the schedule's lowest speed, at least 30 and at most 40 (past Cp = 0 at fine pitch, so that a
/// rotor in region 1 or a gust that halves the wind there stays on the surface, and above its
/// top the loads' omega^2 scaling holds), and pitch in 0.5-deg steps from 2 deg below the
/// minimum pitch to the maximum pitch or 40 deg, whichever is lower.
pub fn surface_grid(
    radius_m: f64,
    params: &TurbineParams,
    facts: &TurbineFacts,
) -> (Vec<f64>, Vec<f64>) {
    let lowest = lowest_generator_speed(params, facts) / params.gearbox_ratio;
    let tsr_lo = 0.5;
    let tsr_hi = (2.0 * lowest * radius_m / facts.cut_in_wind_m_s).clamp(30.0, 40.0);
    let n_tsr = ((tsr_hi - tsr_lo) / 0.05).ceil() as usize;
    let tsr = (0..=n_tsr).map(|i| tsr_lo + 0.05 * i as f64).collect();
    let lo_deg = params.min_pitch_rad.to_degrees() - 2.0;
    let hi_deg = params.max_pitch_rad.to_degrees().min(40.0);
    let n_pitch = ((hi_deg - lo_deg) / 0.5).ceil().max(1.0) as usize;
    let pitch = (0..=n_pitch)
        .map(|i| (lo_deg + 0.5 * i as f64).to_radians())
        .collect();
    (tsr, pitch)
}

/// Region 1.5's zero-torque generator speed, rad/s: 670/871 of the schedule's lowest speed.
fn lowest_generator_speed(params: &TurbineParams, facts: &TurbineFacts) -> f64 {
    region2_start(params, facts) * (670.0 / 871.0)
}

/// Region 2's lowest generator speed, rad/s.
fn region2_start(params: &TurbineParams, facts: &TurbineFacts) -> f64 {
    facts
        .min_generator_speed_rad_s
        .unwrap_or(params.gearbox_ratio * params.rated_rotor_speed_rad_s * (871.0 / 1173.7))
}

/// The pitch sensitivity of aerodynamic power at the region-3 trims of `surface`, from the
/// first wind (in 0.5 m/s steps from cut-in) where fine pitch at rated speed gives rated power,
/// to cut-out.
pub fn pitch_sensitivity(
    surface: &CpSurface,
    radius_m: f64,
    params: &TurbineParams,
    facts: &TurbineFacts,
    fine_pitch_rad: f64,
) -> Result<PitchSensitivity> {
    let omega = params.rated_rotor_speed_rad_s;
    let p_mech = params.rated_power_w / params.generator_efficiency;
    let q = 0.5 * params.air_density_kg_m3 * std::f64::consts::PI * radius_m * radius_m;
    let pitch_axis = surface.pitch_rad();
    let top = pitch_axis.last().copied().unwrap_or(fine_pitch_rad);
    let h = 0.5_f64.to_radians();
    let cp = |tsr: f64, pitch: f64| surface.lookup(tsr, pitch)[0];
    let mut points = Vec::new();
    let steps = ((facts.cut_out_wind_m_s - facts.cut_in_wind_m_s) / 0.5).round() as usize;
    for k in 0..=steps {
        let u = facts.cut_in_wind_m_s + 0.5 * k as f64;
        let tsr = omega * radius_m / u;
        let need = p_mech / (q * u.powi(3));
        let mut g = |pitch: f64| cp(tsr, pitch) - need;
        let (g_lo, g_hi) = (g(fine_pitch_rad), g(top - h));
        if g_lo < 0.0 {
            continue; // below rated wind
        }
        let root = brentq(
            &mut g,
            fine_pitch_rad,
            top - h,
            g_lo,
            g_hi,
            1e-10,
            1e-12,
            200,
        )
        .ok_or(PlantError::OutOfRange {
            name: "cut_out_wind_m_s",
            value: u,
            expected: "a wind whose rated-power pitch lies inside the surface's pitch axis",
        })?;
        let theta = root.x;
        let dp = q * u.powi(3) * (cp(tsr, theta + h) - cp(tsr, theta - h)) / (2.0 * h);
        points.push((u, theta, dp));
    }
    // Least squares of dP/dtheta = c0 + c1 theta.
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.1, b + p.2));
    let (mx, my) = (sx / n, sy / n);
    let (sxx, sxy) = points.iter().fold((0.0, 0.0), |(a, b), p| {
        (a + (p.1 - mx).powi(2), b + (p.1 - mx) * (p.2 - my))
    });
    let c1 = sxy / sxx;
    // On a BEM rotor the sensitivity vanishes at fine pitch near rated (Cp peaks there in
    // pitch), so the line's own zero-pitch intercept may be ~0 or of the wrong sign; theta_K is
    // floored at THETA_K_MIN so that the gains stay finite at fine pitch (ROSCO likewise holds
    // its first scheduled gain below its first region-3 point). Below the floor's pitch the loop
    // is tuned slower than omega_n, never faster.
    let theta_k = ((my - c1 * mx) / c1).max(THETA_K_MIN_RAD);
    let c0 = c1 * theta_k;
    if points.len() < 3 || !(c1 < 0.0 && theta_k.is_finite()) {
        return Err(PlantError::OutOfRange {
            name: "pitch sensitivity (d2P/dpitch2 over region 3)",
            value: c1,
            expected: "negative (power more sensitive to pitch as it pitches), fitted on at least \
                       3 region-3 winds",
        });
    }
    Ok(PitchSensitivity {
        dp_dpitch_w_rad: c0,
        theta_k_rad: theta_k,
        points,
    })
}

/// The NREL baseline tuned for a turbine (the module's notes give the method and its source).
pub fn tune_baseline(
    params: &TurbineParams,
    facts: &TurbineFacts,
    radius_m: f64,
    tsr_opt: f64,
    cp_max: f64,
    sensitivity: &PitchSensitivity,
    tuning: &Tuning,
) -> Baseline {
    let n = params.gearbox_ratio;
    let rated_gen = n * params.rated_rotor_speed_rad_s;
    let inertia = params.total_inertia_kg_m2();
    let (wn, zeta) = (
        tuning.pitch_natural_frequency_rad_s,
        tuning.pitch_damping_ratio,
    );
    let denom = n * -sensitivity.dp_dpitch_w_rad;
    let start = region2_start(params, facts);
    let mut b = Baseline::nrel5mw();
    b.gearbox_ratio = n;
    b.corner_rad_s = tuning.speed_filter_rad_s;
    b.cut_in_speed_rad_s = lowest_generator_speed(params, facts);
    b.region2_start_rad_s = start;
    b.rated_speed_rad_s = 0.99 * rated_gen;
    b.rated_power_w = params.rated_power_w / params.generator_efficiency;
    b.region2_k = optimal_torque_gain(params, radius_m, tsr_opt, cp_max);
    b.slip_percent = 10.0;
    let fine = facts.fine_pitch(params);
    b.region3_min_pitch_rad = fine + 1.0_f64.to_radians();
    b.max_torque_nm = params.max_generator_torque_nm;
    b.pitch_kp_s = 2.0 * inertia * params.rated_rotor_speed_rad_s * zeta * wn / denom;
    b.pitch_ki = inertia * params.rated_rotor_speed_rad_s * wn * wn / denom;
    b.pitch_kk_rad = sensitivity.theta_k_rad;
    b.pitch_ref_speed_rad_s = rated_gen;
    b.min_pitch_rad = fine;
    b.max_pitch_rad = params.max_pitch_rad;
    b
}

impl Turbine {
    /// The built-in NREL 5-MW: [`Nrel5mw`]'s rotor, surface and optimum, Jonkman's parameters,
    /// DISCON's baseline and the seed's PI gains. Once per process.
    pub fn nrel5mw() -> Result<Arc<Self>> {
        static CELL: OnceLock<Arc<Turbine>> = OnceLock::new();
        if let Some(t) = CELL.get() {
            return Ok(Arc::clone(t));
        }
        let base = Nrel5mw::shared()?;
        let pi = SeedPi::nrel5mw();
        let built = Arc::new(Self {
            rotor: Arc::clone(&base.rotor),
            params: TurbineParams::nrel5mw(),
            facts: TurbineFacts::nrel5mw(),
            surface: Arc::clone(&base.surface),
            tsr_opt: base.tsr_opt,
            cp_max: base.cp_max,
            baseline: Baseline::nrel5mw(),
            pi_gains: (pi.kp_s, pi.ki),
            sensitivity: None,
            structure: Some(nrel5mw::structural_properties()),
        });
        Ok(Arc::clone(CELL.get_or_init(|| built)))
    }

    /// Assembles `rotor` with `params`: the surface on [`surface_grid`], the optimum at fine
    /// pitch (the surface's best tip-speed ratio, refined by BEM), and the tuned baseline.
    pub fn build(
        rotor: Arc<Rotor>,
        params: TurbineParams,
        facts: TurbineFacts,
        tuning: &Tuning,
    ) -> Result<Self> {
        params.validate()?;
        facts.validate(&params)?;
        let radius = rotor.radius_m();
        let (tsr, pitch) = surface_grid(radius, &params, &facts);
        let surface = Arc::new(CpSurface::compute(&rotor, &tsr, &pitch, SURFACE_WIND_M_S)?);
        let fine = facts.fine_pitch(&params);
        let best = tsr
            .iter()
            .copied()
            .max_by(|a, b| surface.lookup(*a, fine)[0].total_cmp(&surface.lookup(*b, fine)[0]))
            .unwrap_or(7.0);
        let (tsr_opt, cp_max) = rotor.cp_optimum(fine, (best - 0.5).max(0.1), best + 0.5)?;
        let sensitivity = pitch_sensitivity(&surface, radius, &params, &facts, fine)?;
        let baseline = tune_baseline(
            &params,
            &facts,
            radius,
            tsr_opt,
            cp_max,
            &sensitivity,
            tuning,
        );
        Ok(Self {
            pi_gains: (baseline.pitch_kp_s, baseline.pitch_ki),
            rotor,
            params,
            facts,
            surface,
            tsr_opt,
            cp_max,
            baseline,
            sensitivity: Some(sensitivity),
            structure: None,
        })
    }

    /// [`build`](Self::build), once per process for each rotor (while it lives), parameters,
    /// facts and tuning.
    pub fn shared(
        rotor: &Arc<Rotor>,
        params: &TurbineParams,
        facts: &TurbineFacts,
        tuning: &Tuning,
    ) -> Result<Arc<Self>> {
        type Entry = (
            Weak<Rotor>,
            TurbineParams,
            TurbineFacts,
            Tuning,
            Arc<Turbine>,
        );
        static CACHE: OnceLock<Mutex<Vec<Entry>>> = OnceLock::new();
        let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
        let find = |entries: &mut Vec<Entry>| {
            entries.retain(|e| e.0.strong_count() > 0);
            entries
                .iter()
                .find(|e| {
                    e.0.upgrade().is_some_and(|r| Arc::ptr_eq(&r, rotor))
                        && &e.1 == params
                        && &e.2 == facts
                        && &e.3 == tuning
                })
                .map(|e| Arc::clone(&e.4))
        };
        if let Some(t) = cache.lock().ok().and_then(|mut m| find(&mut m)) {
            return Ok(t);
        }
        let built = Arc::new(Self::build(
            Arc::clone(rotor),
            params.clone(),
            *facts,
            tuning,
        )?);
        if let Ok(mut m) = cache.lock() {
            m.push((
                Arc::downgrade(rotor),
                params.clone(),
                *facts,
                *tuning,
                Arc::clone(&built),
            ));
        }
        Ok(built)
    }

    /// Aerodynamics by name: `"surface"` (lookup) or `"bem"` (every blade at its azimuth).
    pub fn aero(&self, name: &str) -> std::result::Result<Aero, String> {
        Aero::by_name(name, &self.rotor, &self.surface)
    }

    /// The structural plant's properties, or why this turbine has none.
    pub fn structural_properties(
        &self,
    ) -> std::result::Result<crate::structure::StructuralProperties, String> {
        self.structure.clone().ok_or_else(|| {
            "plant='structural' needs the turbine's tower, nacelle and drivetrain properties: \
             the built-in NREL 5-MW has them, and a turbine read from an OpenFAST deck with an \
             ElastoDyn tower file and a readable blade (turbo.turbines.Turbine.structure)"
                .to_owned()
        })
    }

    /// The initial state by name, on this turbine's baseline.
    pub fn initial_state(&self, name: &str) -> std::result::Result<InitialState, String> {
        Ok(match name.parse::<InitialState>()? {
            InitialState::Trim(_) => InitialState::Trim(Box::new(self.baseline.clone())),
            other => other,
        })
    }

    /// Errors unless every mean wind an episode may have lies within cut-in..cut-out: `fixed`
    /// (`wind_mean_m_s`) for [`MeanWind::Fixed`], else the distribution's range or bins.
    pub fn check_mean_wind(&self, fixed_m_s: f64, mean: &MeanWind) -> Result<()> {
        if *mean == MeanWind::Fixed {
            return self.check_wind("wind_mean_m_s", fixed_m_s);
        }
        for (name, u) in mean.support() {
            self.check_wind(name, u)?;
        }
        Ok(())
    }

    /// The wind of region 2.5, m/s: where the optimum-tracking schedule of region 2 ends, the
    /// rotor at its optimal tip-speed ratio reaching rated speed (`omega_rated R / tsr_opt`) or
    /// rated power (`eta 1/2 rho pi R^2 Cp_max u^3 = P_rated`), whichever comes first. Above
    /// it the baseline leaves `tsr_opt` (region 2.5) until pitch takes over (region 3). On the
    /// NREL 5-MW the speed binds first (10.36 m/s on the built-in rotor, near the seed's 10.5
    /// m/s); on the NREL 2.8-127 the power does. The reproduction on another turbine runs at
    /// this wind.
    pub fn region25_wind_m_s(&self) -> f64 {
        let p = &self.params;
        let radius = self.rotor.radius_m();
        let at_rated_speed = p.rated_rotor_speed_rad_s * radius / self.tsr_opt;
        let area = std::f64::consts::PI * radius * radius;
        let bound = p.generator_efficiency * 0.5 * p.air_density_kg_m3 * area * self.cp_max;
        let at_rated_power = (p.rated_power_w / bound).cbrt();
        at_rated_speed.min(at_rated_power)
    }

    /// The range of the mean-wind distributions where none is given: cut-in to cut-out, m/s.
    pub fn operating_range_m_s(&self) -> (f64, f64) {
        (self.facts.cut_in_wind_m_s, self.facts.cut_out_wind_m_s)
    }

    /// Errors unless `u` lies within cut-in..cut-out; `name` is the argument it came from.
    pub fn check_wind(&self, name: &str, u_m_s: f64) -> Result<()> {
        let f = &self.facts;
        if u_m_s.is_finite() && (f.cut_in_wind_m_s..=f.cut_out_wind_m_s).contains(&u_m_s) {
            Ok(())
        } else {
            Err(PlantError::Unsupported(format!(
                "{name} = {} m/s is outside the turbine's operating range, cut-in {} to \
                 cut-out {} m/s",
                Num(u_m_s),
                Num(f.cut_in_wind_m_s),
                Num(f.cut_out_wind_m_s)
            )))
        }
    }

    /// The seed's setup ([`EnvConfig::seed_setup`]) on this turbine: its optimum, baseline
    /// (the trim's schedule and the native "baseline") and PI gains.
    pub fn env_config(
        &self,
        plant: PlantConfig,
        wind: WindSource,
        reward: Reward,
    ) -> Result<EnvConfig> {
        let mut cfg = EnvConfig::seed_setup(plant, wind, reward, self.tsr_opt, self.cp_max)?;
        cfg.baseline = self.baseline.clone();
        cfg.initial = InitialState::Trim(Box::new(self.baseline.clone()));
        cfg.pi_gains = self.pi_gains;
        Ok(cfg)
    }
}
