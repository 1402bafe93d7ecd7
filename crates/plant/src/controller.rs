//! Native controllers, run inside Rust rollouts with no Python step loop.
//!
//! Each maps a [`Measurement`] to actuator rate commands (rad/s, N m/s); the plant then applies
//! its own rate and range limits.

/// What a native controller measures at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    pub rotor_speed_rad_s: f64,
    pub pitch_rad: f64,
    pub generator_torque_nm: f64,
    /// Filtered wind measurement, m/s.
    pub wind_m_s: f64,
    /// Tower-top fore-aft acceleration (`YawBrTAxp`, DISCON's avrSWAP record 53), m/s^2,
    /// positive downwind; 0 on the rigid plant.
    pub tower_top_fa_acc_m_s2: f64,
    pub dt_s: f64,
}

impl Measurement {
    /// Ok when the plant could have produced this measurement: every value finite, pitch within
    /// the pitch range, generator torque within 0..max, rotor speed within 0..1000 rad/s and
    /// the wind within +-1000 m/s. A native controller's laws assume as much (the baseline's gain
    /// schedule divides by a pitch offset), so measurements from outside the plant
    /// (`NativePolicy`) are checked here first.
    pub fn validate(&self, params: &crate::TurbineParams) -> crate::Result<()> {
        let tol = 1e-9;
        for (name, v, lo, hi, expected) in [
            (
                "observed rotor speed",
                self.rotor_speed_rad_s,
                0.0,
                1000.0,
                "0 to 1000 rad/s",
            ),
            (
                "observed pitch",
                self.pitch_rad,
                params.min_pitch_rad - tol,
                params.max_pitch_rad + tol,
                "within the turbine's pitch range",
            ),
            (
                "observed generator torque",
                self.generator_torque_nm,
                -tol,
                params.max_generator_torque_nm * (1.0 + tol),
                "0 to the turbine's maximum torque",
            ),
            (
                "observed wind",
                self.wind_m_s,
                -1000.0,
                1000.0,
                "-1000 to 1000 m/s",
            ),
            (
                "observed tower-top acceleration",
                self.tower_top_fa_acc_m_s2,
                -1000.0,
                1000.0,
                "-1000 to 1000 m/s^2",
            ),
        ] {
            if !v.is_finite() {
                return Err(crate::PlantError::NonFinite { name, value: v });
            }
            if !(lo..=hi).contains(&v) {
                return Err(crate::PlantError::OutOfRange {
                    name,
                    value: v,
                    expected,
                });
            }
        }
        Ok(())
    }
}

/// The control-law side of a rollout.
pub trait Controller: Send + Sync {
    /// Called at every episode start with the first measurement.
    fn reset(&mut self, m: &Measurement);
    /// Rate commands `(pitch rad/s, generator torque N m/s)`.
    fn act(&mut self, m: &Measurement) -> (f64, f64);
}

use crate::units::RPM;

/// A controller's rate commands as the environments take them: normalised by the turbine's
/// rate limits and clipped to `[-1, 1]` (the plant clips the rates there anyway).
pub fn normalised_action(params: &crate::params::TurbineParams, rates: (f64, f64)) -> [f64; 2] {
    [
        (rates.0 * (1.0 / params.max_pitch_rate_rad_s)).clamp(-1.0, 1.0),
        (rates.1 * (1.0 / params.max_generator_torque_rate_nm_s)).clamp(-1.0, 1.0),
    ]
}

/// The normalised action that drives the actuators from the measured pitch and torque to
/// setpoints in one step: the rates `(x* - x) / dt`, normalised and clipped as
/// [`normalised_action`] does, so that the plant reaches the setpoints wherever its rate limits
/// allow. For controllers that demand positions (ROSCO's DISCON interface) in an env of rate
/// actions.
pub fn setpoint_action(
    params: &crate::params::TurbineParams,
    m: &Measurement,
    pitch_rad: f64,
    generator_torque_nm: f64,
) -> [f64; 2] {
    let inv_dt = 1.0 / m.dt_s;
    normalised_action(
        params,
        (
            (pitch_rad - m.pitch_rad) * inv_dt,
            (generator_torque_nm - m.generator_torque_nm) * inv_dt,
        ),
    )
}

/// The optimal-torque gain `K = rho pi R^5 Cp_max / (2 tsr_opt^3 N^3)` on the generator side,
/// N m / (rad/s)^2: the torque `K (N omega)^2` that holds the rotor at `tsr_opt`.
pub fn optimal_torque_gain(
    params: &crate::params::TurbineParams,
    radius_m: f64,
    tsr_opt: f64,
    cp_max: f64,
) -> f64 {
    0.5 * params.air_density_kg_m3 * std::f64::consts::PI * radius_m.powi(5) * cp_max
        / tsr_opt.powi(3)
        / params.gearbox_ratio.powi(3)
}

/// The NREL 5-MW baseline controller (Jonkman et al. 2009, NREL/TP-500-38060, ch. 7 and its
/// DISCON source): generator-speed low-pass, five-region torque law (capped at rated power),
/// gain-scheduled pitch PI.
#[derive(Clone, Debug, PartialEq)]
pub struct Baseline {
    pub gearbox_ratio: f64,
    /// Corner frequency of the generator-speed filter, rad/s (0.25 Hz).
    pub corner_rad_s: f64,
    pub cut_in_speed_rad_s: f64,
    pub region2_start_rad_s: f64,
    pub rated_speed_rad_s: f64,
    pub rated_power_w: f64,
    /// Region-2 gain on the generator side, N m / (rad/s)^2.
    pub region2_k: f64,
    pub slip_percent: f64,
    pub region3_min_pitch_rad: f64,
    pub max_torque_nm: f64,
    pub pitch_kp_s: f64,
    pub pitch_ki: f64,
    pub pitch_kk_rad: f64,
    pub pitch_ref_speed_rad_s: f64,
    pub min_pitch_rad: f64,
    pub max_pitch_rad: f64,
    filtered_speed: f64,
    integral: f64,
    pitch_cmd: f64,
    derived: Option<Derived>,
}

/// Constants of the torque law and the speed filter, computed once per episode.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    dt_s: f64,
    inv_dt: f64,
    alpha: f64,
    /// `1 / (theta_K K_i)`: the gain schedule's reciprocal is `(theta_K + theta) / (theta_K K_i)`.
    inv_kk_ki: f64,
    sync: f64,
    slope15: f64,
    slope25: f64,
    transition: f64,
}

impl Baseline {
    /// DISCON values of the NREL 5-MW (generator side).
    pub fn nrel5mw() -> Self {
        let p = crate::TurbineParams::nrel5mw();
        Self {
            gearbox_ratio: p.gearbox_ratio,
            corner_rad_s: std::f64::consts::FRAC_PI_2, // 0.25 Hz
            cut_in_speed_rad_s: 670.0 * RPM,
            region2_start_rad_s: 871.0 * RPM,
            rated_speed_rad_s: 1161.963 * RPM,
            rated_power_w: 5_296_610.0,
            region2_k: 2.332_287,
            slip_percent: 10.0,
            region3_min_pitch_rad: 1.0_f64.to_radians(),
            max_torque_nm: p.max_generator_torque_nm,
            pitch_kp_s: 0.018_826_81,
            pitch_ki: 0.008_068_634,
            pitch_kk_rad: 6.302_336_f64.to_radians(),
            pitch_ref_speed_rad_s: 122.9096,
            min_pitch_rad: p.min_pitch_rad,
            max_pitch_rad: p.max_pitch_rad,
            filtered_speed: 0.0,
            integral: 0.0,
            pitch_cmd: 0.0,
            derived: None,
        }
    }

    fn derive(&self, dt_s: f64) -> Derived {
        let sync = self.rated_speed_rad_s / (1.0 + 0.01 * self.slip_percent);
        let slope15 = self.region2_k * self.region2_start_rad_s.powi(2)
            / (self.region2_start_rad_s - self.cut_in_speed_rad_s);
        let slope25 =
            (self.rated_power_w / self.rated_speed_rad_s) / (self.rated_speed_rad_s - sync);
        let transition = if self.region2_k == 0.0 {
            sync
        } else {
            (slope25 - (slope25 * (slope25 - 4.0 * self.region2_k * sync)).sqrt())
                / (2.0 * self.region2_k)
        };
        Derived {
            dt_s,
            inv_dt: 1.0 / dt_s,
            alpha: (-dt_s * self.corner_rad_s).exp(),
            inv_kk_ki: 1.0 / (self.pitch_kk_rad * self.pitch_ki),
            sync,
            slope15,
            slope25,
            transition,
        }
    }

    /// Generator torque of the five-region law at filtered generator speed `w`.
    pub fn torque_law(&self, w: f64, pitch_cmd: f64) -> f64 {
        self.torque_law_with(&self.derive(0.0), w, pitch_cmd)
    }

    fn torque_law_with(&self, d: &Derived, w: f64, pitch_cmd: f64) -> f64 {
        let Derived {
            sync,
            slope15,
            slope25,
            transition,
            ..
        } = *d;
        let t = if w >= self.rated_speed_rad_s || pitch_cmd >= self.region3_min_pitch_rad {
            self.rated_power_w / w
        } else if w <= self.cut_in_speed_rad_s {
            0.0
        } else if w < self.region2_start_rad_s {
            slope15 * (w - self.cut_in_speed_rad_s)
        } else if w < transition {
            self.region2_k * w * w
        } else {
            slope25 * (w - sync)
        };
        // Never more than rated power: on a rotor whose optimal-torque parabola reaches rated
        // power below rated speed (the IEA 15-MW, the NREL 2.8-127) the torque holds rated power
        // there. On the NREL 5-MW the cap never binds (`K w^3` reaches it at 131 rad/s, above
        // rated), so DISCON's law is unchanged.
        t.min(self.rated_power_w / w).clamp(0.0, self.max_torque_nm)
    }
}

impl Controller for Baseline {
    fn reset(&mut self, m: &Measurement) {
        self.derived = Some(self.derive(m.dt_s));
        self.filtered_speed = m.rotor_speed_rad_s * self.gearbox_ratio;
        self.pitch_cmd = m.pitch_rad;
        let gk = 1.0 / (1.0 + self.pitch_cmd / self.pitch_kk_rad);
        self.integral = self.pitch_cmd / (gk * self.pitch_ki);
    }

    fn act(&mut self, m: &Measurement) -> (f64, f64) {
        let dt = m.dt_s;
        let d = match self.derived {
            Some(d) if d.dt_s == dt => d,
            _ => {
                let d = self.derive(dt);
                self.derived = Some(d);
                d
            }
        };
        self.filtered_speed = (1.0 - d.alpha) * m.rotor_speed_rad_s * self.gearbox_ratio
            + d.alpha * self.filtered_speed;
        let w = self.filtered_speed;
        let torque = self.torque_law_with(&d, w, self.pitch_cmd);
        // Gain schedule GK = 1 / (1 + theta / theta_K), with one division per step.
        let kk_theta = self.pitch_kk_rad + self.pitch_cmd;
        let gk = self.pitch_kk_rad / kk_theta;
        let err = w - self.pitch_ref_speed_rad_s;
        self.integral += err * dt;
        // The integral's anti-windup bounds: the pitch limits over GK K_i.
        let inv_gk_ki = kk_theta * d.inv_kk_ki;
        // Ordered, so that a negative schedule (a pitch range below -theta_K) cannot panic.
        let (lo, hi) = (
            self.min_pitch_rad * inv_gk_ki,
            self.max_pitch_rad * inv_gk_ki,
        );
        self.integral = self.integral.clamp(lo.min(hi), lo.max(hi));
        let cmd = (gk * (self.pitch_kp_s * err + self.pitch_ki * self.integral))
            .clamp(self.min_pitch_rad, self.max_pitch_rad);
        self.pitch_cmd = cmd;
        (
            (cmd - m.pitch_rad) * d.inv_dt,
            (torque - m.generator_torque_nm) * d.inv_dt,
        )
    }
}

/// The NREL baseline with a tower fore-aft feedback on pitch, the law case C's BO tunes: the
/// tower-top fore-aft acceleration `a` (avrSWAP 53) is integrated into a velocity estimate
/// `v` through a leaky integrator (a high-pass at `corner_rad_s`, so that the static deflection
/// and sensor bias leave no drift), and the baseline's pitch command gains
/// `clamp(k_v v + k_a a, -limit, limit)`. A positive `k_v` pitches to feather while the tower
/// moves downwind, lowering the thrust then: aerodynamic damping added to the first fore-aft
/// mode, as ROSCO's fore-aft damper does (its `FA_KI`). The baseline's own gain schedule and
/// torque law keep its command without the offset.
#[derive(Clone, Debug, PartialEq)]
pub struct TowerFeedback {
    pub base: Baseline,
    /// `[k_v rad/(m/s), k_a rad/(m/s^2), corner rad/s, limit rad]`.
    pub gains: [f64; 4],
    velocity_m_s: f64,
}

impl TowerFeedback {
    /// `gains` as [`TowerFeedback::gains`]: the gains finite, the corner and the limit >= 0.
    pub fn new(base: Baseline, gains: [f64; 4]) -> Result<Self, String> {
        if !gains.iter().all(|v| v.is_finite()) || gains[2] < 0.0 || gains[3] < 0.0 {
            return Err(format!(
                "tower_feedback's w = [k_v, k_a, corner_rad_s, limit_rad] must be finite with the \
                 corner and the limit >= 0, got {gains:?}"
            ));
        }
        Ok(Self {
            base,
            gains,
            velocity_m_s: 0.0,
        })
    }

    /// The pitch offset, rad, after one step of the velocity estimate on `m`.
    fn offset(&mut self, m: &Measurement) -> f64 {
        let [k_v, k_a, corner, limit] = self.gains;
        let a = m.tower_top_fa_acc_m_s2;
        self.velocity_m_s = crate::filter::leaky_integral(self.velocity_m_s, a, corner, m.dt_s);
        (k_v * self.velocity_m_s + k_a * a).clamp(-limit, limit)
    }
}

impl Controller for TowerFeedback {
    fn reset(&mut self, m: &Measurement) {
        self.base.reset(m);
        self.velocity_m_s = 0.0;
    }

    fn act(&mut self, m: &Measurement) -> (f64, f64) {
        let (_, rate_torque) = self.base.act(m);
        let offset = self.offset(m);
        let target =
            (self.base.pitch_cmd + offset).clamp(self.base.min_pitch_rad, self.base.max_pitch_rad);
        ((target - m.pitch_rad) / m.dt_s, rate_torque)
    }
}

/// The seed's PI (its Table 1): pitch PI on the speed error, torque held by the region-2 law
/// `tau_g = K (N omega)^2`. The gains are the DISCON gains, so the error is taken in generator
/// speed (rad/s), as DISCON does.
#[derive(Clone, Debug, PartialEq)]
pub struct SeedPi {
    pub kp_s: f64,
    pub ki: f64,
    pub gearbox_ratio: f64,
    /// Reference rotor speed, rad/s (rated, 12.1 rpm).
    pub reference_rotor_speed_rad_s: f64,
    /// Generator-side region-2 gain, N m / (rad/s)^2.
    pub region2_k: f64,
    pub max_torque_nm: f64,
    pub min_pitch_rad: f64,
    pub max_pitch_rad: f64,
    integral: f64,
}

impl SeedPi {
    /// The seed's gains (its Table 1) with DISCON's drivetrain and torque law.
    pub fn nrel5mw() -> Self {
        let b = Baseline::nrel5mw();
        Self {
            kp_s: 0.01882,
            ki: 0.0086,
            gearbox_ratio: b.gearbox_ratio,
            reference_rotor_speed_rad_s: 12.1 * RPM,
            region2_k: b.region2_k,
            max_torque_nm: b.max_torque_nm,
            min_pitch_rad: b.min_pitch_rad,
            max_pitch_rad: b.max_pitch_rad,
            integral: 0.0,
        }
    }
}

impl SeedPi {
    /// The seed's gains on `cfg`'s turbine (`cfg.pi_gains`: the seed's Table 1 on the NREL 5-MW,
    /// the tuned baseline's gains at pitch 0 on another turbine), with the torque law on the rotor's own optimum
    /// (`cfg.region2_k`, from `tsr_opt` and `cp_max`) rather than DISCON's gain (tuned for
    /// lambda = 7.55 and Cp = 0.482).
    pub fn for_config(cfg: &crate::env::EnvConfig) -> Self {
        let p = &cfg.plant.params;
        Self {
            gearbox_ratio: p.gearbox_ratio,
            reference_rotor_speed_rad_s: p.rated_rotor_speed_rad_s,
            region2_k: cfg.region2_k,
            max_torque_nm: p.max_generator_torque_nm,
            min_pitch_rad: p.min_pitch_rad,
            max_pitch_rad: p.max_pitch_rad,
            kp_s: cfg.pi_gains.0,
            ki: cfg.pi_gains.1,
            integral: 0.0,
        }
    }
}

impl Controller for SeedPi {
    fn reset(&mut self, m: &Measurement) {
        self.integral = if self.ki > 0.0 {
            m.pitch_rad / self.ki
        } else {
            0.0
        };
    }

    fn act(&mut self, m: &Measurement) -> (f64, f64) {
        let dt = m.dt_s;
        let err = self.gearbox_ratio * (m.rotor_speed_rad_s - self.reference_rotor_speed_rad_s);
        self.integral = (self.integral + err * dt)
            .clamp(self.min_pitch_rad / self.ki, self.max_pitch_rad / self.ki);
        let cmd = (self.kp_s * err + self.ki * self.integral)
            .clamp(self.min_pitch_rad, self.max_pitch_rad);
        let wg = self.gearbox_ratio * m.rotor_speed_rad_s;
        let torque = (self.region2_k * wg * wg).min(self.max_torque_nm);
        (
            (cmd - m.pitch_rad) / dt,
            (torque - m.generator_torque_nm) / dt,
        )
    }
}

/// The optimal-torque law alone: `tau_g = K (N omega)^2`, pitch held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimalTorque {
    pub gearbox_ratio: f64,
    pub region2_k: f64,
    pub max_torque_nm: f64,
}

impl Controller for OptimalTorque {
    fn reset(&mut self, _m: &Measurement) {}

    fn act(&mut self, m: &Measurement) -> (f64, f64) {
        let wg = self.gearbox_ratio * m.rotor_speed_rad_s;
        let torque = (self.region2_k * wg * wg).min(self.max_torque_nm);
        (0.0, (torque - m.generator_torque_nm) / m.dt_s)
    }
}

/// The linear law's rotor-speed scale on the NREL 5-MW, rad/s ([`Linear::around_optimum`]).
pub const LINEAR_SPEED_SCALE_RAD_S: f64 = 0.1;
/// The linear law's generator-torque scale on the NREL 5-MW, N m ([`Linear::around_optimum`]).
pub const LINEAR_TORQUE_SCALE_NM: f64 = 5_000.0;

/// The linear law of the seed's Bayesian optimisation, `x* = x0 + D W s_hat`: pitch and
/// generator-torque setpoints from the normalised state
/// `s_hat = ((u - u0) / du, (omega - omega0) / domega)`, with `W` 2x2 and `D = diag(dpitch,
/// dtorque)`. The actuators are driven toward the setpoints: the commanded rate is
/// `(x* - x) / dt`, which the plant's rate limits then clip.
///
/// The seed writes the action both as rates (its eq. 2) and as the next pitch and torque (its
/// Algorithm 1). A linear law on `(u, omega)` that commands rates is pure integral action on
/// torque and cannot settle the rotor well; this law takes the Algorithm's reading, through the
/// same rate-limited actuators. `W = 0` holds the operating point's pitch and torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linear {
    /// Row-major `[[pitch from u, pitch from omega], [torque from u, torque from omega]]`.
    pub w: [f64; 4],
    /// `(u0, omega0)`, m/s and rad/s.
    pub state_offset: [f64; 2],
    /// `(du, domega)`, m/s and rad/s.
    pub state_scale: [f64; 2],
    /// `(pitch0, torque0)`, rad and N m (generator side).
    pub setpoint_offset: [f64; 2],
    /// `(dpitch, dtorque)`, rad and N m.
    pub setpoint_scale: [f64; 2],
}

impl Linear {
    /// Scales around the rotor's optimum at mean wind `u0`: `omega0 = tsr_opt u0 / R`,
    /// `torque0 = K (N omega0)^2` (the optimal-torque law), `pitch0 = 0`; `du = 1 m/s`,
    /// `domega = 0.1 rad/s` and `dtorque = 5 kN m` on the NREL 5-MW, scaled by `size` (the
    /// turbine's rated rotor speed and rated generator torque over the 5-MW's,
    /// [`crate::TurbineParams::size_ratios`]), and `dpitch = 1 deg`.
    pub fn around_optimum(
        w: [f64; 4],
        u0_m_s: f64,
        tsr_opt: f64,
        radius_m: f64,
        region2_k: f64,
        gearbox_ratio: f64,
        size: (f64, f64),
    ) -> Self {
        let omega0 = tsr_opt * u0_m_s / radius_m;
        Self {
            w,
            state_offset: [u0_m_s, omega0],
            state_scale: [1.0, LINEAR_SPEED_SCALE_RAD_S * size.0],
            setpoint_offset: [0.0, region2_k * (gearbox_ratio * omega0).powi(2)],
            setpoint_scale: [1f64.to_radians(), LINEAR_TORQUE_SCALE_NM * size.1],
        }
    }

    /// [`around_optimum`](Self::around_optimum) for `cfg`: at the episodes' mean wind, on the
    /// rotor's own optimum (`cfg.tsr_opt`, `cfg.region2_k`) and `cfg`'s turbine.
    pub fn for_config(cfg: &crate::env::EnvConfig, w: [f64; 4]) -> Self {
        let params = &cfg.plant.params;
        Self::around_optimum(
            w,
            cfg.mean_wind_m_s(),
            cfg.tsr_opt,
            cfg.plant.aero.radius_m(),
            cfg.region2_k,
            params.gearbox_ratio,
            params.size_ratios(),
        )
    }

    /// Pitch (rad) and torque (N m) setpoints at filtered wind `u` and rotor speed `omega`.
    pub fn setpoints(&self, u_m_s: f64, omega_rad_s: f64) -> [f64; 2] {
        let s0 = (u_m_s - self.state_offset[0]) / self.state_scale[0];
        let s1 = (omega_rad_s - self.state_offset[1]) / self.state_scale[1];
        [
            self.setpoint_offset[0] + self.setpoint_scale[0] * (self.w[0] * s0 + self.w[1] * s1),
            self.setpoint_offset[1] + self.setpoint_scale[1] * (self.w[2] * s0 + self.w[3] * s1),
        ]
    }
}

impl Controller for Linear {
    fn reset(&mut self, _m: &Measurement) {}

    fn act(&mut self, m: &Measurement) -> (f64, f64) {
        let [pitch, torque] = self.setpoints(m.wind_m_s, m.rotor_speed_rad_s);
        (
            (pitch - m.pitch_rad) / m.dt_s,
            (torque - m.generator_torque_nm) / m.dt_s,
        )
    }
}

/// The linear law's overrides of its default scales (those of [`Linear::for_config`]); `w` has
/// no default.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinearScales {
    pub w: Option<[f64; 4]>,
    pub state_offset: Option<[f64; 2]>,
    pub state_scale: Option<[f64; 2]>,
    pub setpoint_offset: Option<[f64; 2]>,
    pub setpoint_scale: Option<[f64; 2]>,
}

/// The controller a residual action acts around: the seed's PI (`"pi_residual"`) or the NREL
/// baseline (`"baseline_residual"`); the PI for rate actions, where it does not run.
#[derive(Clone, Debug, PartialEq)]
pub enum ResidualBase {
    Pi(SeedPi),
    Baseline(Box<Baseline>),
}

impl ResidualBase {
    pub fn for_config(cfg: &crate::env::EnvConfig) -> Self {
        match cfg.action {
            crate::env::ActionForm::BaselineResidual { .. } => {
                Self::Baseline(Box::new(cfg.baseline.clone()))
            }
            _ => Self::Pi(SeedPi::for_config(cfg)),
        }
    }
}

impl Controller for ResidualBase {
    fn reset(&mut self, m: &Measurement) {
        match self {
            Self::Pi(c) => c.reset(m),
            Self::Baseline(c) => c.reset(m),
        }
    }

    fn act(&mut self, m: &Measurement) -> (f64, f64) {
        match self {
            Self::Pi(c) => c.act(m),
            Self::Baseline(c) => c.act(m),
        }
    }
}

/// Where the tower-top fore-aft acceleration sits in [`crate::env::MOTION_CHANNELS`].
pub const TOWER_TOP_FA_ACC: usize = 6;

/// A native controller chosen by name ("baseline", "pi", "linear" or "tower_feedback") for an environment, its
/// name and gains checked once; [`make`](Self::make) gives fresh controllers from it.
#[derive(Clone, Debug, PartialEq)]
pub enum NativeController {
    /// The environment's baseline (`cfg.baseline`: [`Baseline::nrel5mw`] on the NREL 5-MW, the
    /// tuned one on another turbine).
    Baseline(Box<Baseline>),
    /// The seed's PI on the environment's turbine ([`SeedPi::for_config`]).
    Pi(SeedPi),
    /// The linear law around the environment's optimum, with any overrides applied.
    Linear(Linear),
    /// The environment's baseline with the tower fore-aft feedback of gains `w`.
    TowerFeedback(Box<TowerFeedback>),
}

impl NativeController {
    /// The controller `name` for `cfg`. "linear" needs `scales.w`; the gains and offsets must be
    /// finite and the scales finite and non-zero. Errors are messages for the caller to raise.
    pub fn new(
        name: &str,
        cfg: &crate::env::EnvConfig,
        scales: &LinearScales,
    ) -> Result<Self, String> {
        // Checked for every controller, so that a bad value is never silently ignored.
        if let Some(w) = scales.w {
            if !w.iter().all(|v| v.is_finite()) {
                return Err(format!("w must be finite, got {w:?}"));
            }
        }
        for (what, v) in [
            ("state_offset", scales.state_offset),
            ("setpoint_offset", scales.setpoint_offset),
        ] {
            if let Some(v) = v {
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(format!("{what} must be finite, got {v:?}"));
                }
            }
        }
        for (what, v) in [
            ("state_scale", scales.state_scale),
            ("setpoint_scale", scales.setpoint_scale),
        ] {
            if let Some(v) = v {
                if !v.iter().all(|x| x.is_finite() && *x != 0.0) {
                    return Err(format!("{what} must be finite and non-zero, got {v:?}"));
                }
            }
        }
        Ok(match name {
            "baseline" => Self::Baseline(Box::new(cfg.baseline.clone())),
            "pi" => Self::Pi(SeedPi::for_config(cfg)),
            "linear" => {
                let w = scales
                    .w
                    .ok_or_else(|| "controller 'linear' needs w (4 gains, row-major)".to_owned())?;
                let mut l = Linear::for_config(cfg, w);
                l.state_offset = scales.state_offset.unwrap_or(l.state_offset);
                l.state_scale = scales.state_scale.unwrap_or(l.state_scale);
                l.setpoint_offset = scales.setpoint_offset.unwrap_or(l.setpoint_offset);
                l.setpoint_scale = scales.setpoint_scale.unwrap_or(l.setpoint_scale);
                if !l.state_offset.iter().all(|x| x.is_finite()) {
                    return Err(format!(
                        "state_offset must be finite, got {:?} (the env's mean wind)",
                        l.state_offset
                    ));
                }
                Self::Linear(l)
            }
            "tower_feedback" => {
                let w = scales.w.ok_or_else(|| {
                    "controller 'tower_feedback' needs w = [k_v, k_a, corner_rad_s, limit_rad]"
                        .to_owned()
                })?;
                if !cfg.channels.motion[TOWER_TOP_FA_ACC] {
                    return Err(
                        "controller 'tower_feedback' reads the tower-top acceleration: make the \
                         EnvSpec with plant=\"structural\" and the channel \"YawBrTAxp\""
                            .to_owned(),
                    );
                }
                Self::TowerFeedback(Box::new(TowerFeedback::new(cfg.baseline.clone(), w)?))
            }
            other => {
                return Err(format!(
                "controller must be 'baseline', 'pi', 'linear' or 'tower_feedback', got {other:?}"
            ))
            }
        })
    }

    /// A fresh controller, at the start of its first episode.
    pub fn make(&self) -> Box<dyn Controller> {
        match self {
            Self::Baseline(b) => Box::new((**b).clone()),
            Self::Pi(pi) => Box::new(pi.clone()),
            Self::Linear(l) => Box::new(*l),
            Self::TowerFeedback(t) => Box::new((**t).clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tower_feedback_with_zero_gains_is_the_baseline_and_feathers_moving_downwind() {
        let m = Measurement {
            rotor_speed_rad_s: 1.25,
            pitch_rad: 0.1,
            generator_torque_nm: 43_000.0,
            wind_m_s: 15.0,
            tower_top_fa_acc_m_s2: 0.4,
            dt_s: 0.025,
        };
        let mut base = Baseline::nrel5mw();
        let mut zero = TowerFeedback::new(Baseline::nrel5mw(), [0.0, 0.0, 0.1, 0.1]).unwrap();
        let mut damped = TowerFeedback::new(Baseline::nrel5mw(), [0.03, 0.0, 0.1, 0.1]).unwrap();
        for c in [&mut base as &mut dyn Controller, &mut zero, &mut damped] {
            c.reset(&m);
        }
        for _ in 0..20 {
            let b = base.act(&m);
            assert_eq!(zero.act(&m), b);
            // Accelerating downwind: the velocity estimate grows, and so does the pitch.
            assert!(damped.act(&m).0 > b.0);
        }
        assert_eq!(
            TowerFeedback::new(Baseline::nrel5mw(), [0.0, 0.0, -1.0, 0.1]).map(|_| ()),
            Err(
                "tower_feedback's w = [k_v, k_a, corner_rad_s, limit_rad] must be finite with the \
                 corner and the limit >= 0, got [0.0, 0.0, -1.0, 0.1]"
                    .to_owned()
            )
        );
        assert_eq!(crate::env::MOTION_CHANNELS[TOWER_TOP_FA_ACC].0, "YawBrTAxp");
    }

    #[test]
    fn baseline_torque_law_regions() {
        let b = Baseline::nrel5mw();
        assert_eq!(b.torque_law(600.0 * RPM, 0.0), 0.0);
        let w2 = 1000.0 * RPM;
        assert!((b.torque_law(w2, 0.0) - 2.332_287 * w2 * w2).abs() < 1e-9);
        let w3 = 1200.0 * RPM;
        assert!((b.torque_law(w3, 0.0) - 5_296_610.0 / w3).abs() < 1e-9);
        // Region 2.5 joins region 2 and region 3 continuously.
        let rated = 1161.963 * RPM;
        assert!((b.torque_law(rated - 1e-9, 0.0) - b.torque_law(rated, 0.0)).abs() < 1.0);
    }

    #[test]
    fn linear_law_drives_toward_its_setpoints() {
        let mut l = Linear {
            w: [1.0, 0.0, 0.0, 10.0],
            state_offset: [10.0, 1.0],
            state_scale: [1.0, 0.5],
            setpoint_offset: [0.0, 1000.0],
            setpoint_scale: [0.5, 100.0],
        };
        // Values exact in binary, so the comparisons can be exact.
        assert_eq!(l.setpoints(10.5, 1.0), [0.25, 1000.0]);
        assert_eq!(l.setpoints(10.0, 1.5), [0.0, 2000.0]);
        let m = Measurement {
            rotor_speed_rad_s: 1.5,
            pitch_rad: 0.1,
            generator_torque_nm: 1500.0,
            wind_m_s: 10.0,
            tower_top_fa_acc_m_s2: 0.0,
            dt_s: 0.5,
        };
        assert_eq!(l.act(&m), (-0.2, 1000.0));
    }

    /// A cheap environment: a flat 2x2 surface on the NREL 5-MW's turbine.
    fn config(wind: crate::env::WindSource) -> crate::env::EnvConfig {
        use std::sync::Arc;
        let surface = turbo_bem::CpSurface::new(
            vec![4.0, 11.0],
            vec![0.0, 0.1],
            10.5,
            vec![0.45; 4],
            vec![0.8; 4],
            vec![0.05; 4],
            vec![],
        )
        .unwrap();
        let aero = crate::aero::Aero::Surface {
            surface: Arc::new(surface),
            radius_m: 63.0,
            moment_arm_sq_m2: 0.0,
        };
        let plant =
            crate::plant::PlantConfig::new(crate::TurbineParams::nrel5mw(), aero, 0.025).unwrap();
        let reward = crate::reward::Reward::Tracking(crate::reward::Tracking {
            weight_tsr: 1.0,
            weight_power: 1.0,
        });
        crate::env::EnvConfig::seed_setup(plant, wind, reward, 7.5, 0.48).unwrap()
    }

    fn kaimal() -> crate::env::WindSource {
        crate::env::EnvConfig::kaimal_wind(
            10.5,
            crate::wind::TurbulenceClass::B,
            90.0,
            Some(600.0),
            400,
            0.025,
        )
    }

    #[test]
    fn linear_for_config_sits_on_the_optimum_at_the_mean_wind() {
        let cfg = config(kaimal());
        let w = [0.5, -1.0, 2.0, 0.25];
        let l = Linear::for_config(&cfg, w);
        let omega0 = 7.5 * 10.5 / 63.0;
        assert_eq!(l.w, w);
        assert_eq!(l.state_offset, [10.5, omega0]);
        assert_eq!(l.state_scale, [1.0, 0.1]);
        assert_eq!(
            l.setpoint_offset,
            [
                0.0,
                cfg.region2_k * (cfg.plant.params.gearbox_ratio * omega0).powi(2)
            ]
        );
        assert_eq!(l.setpoint_scale, [1f64.to_radians(), 5_000.0]);
        // A recorded wind: the offset is the record's sample mean.
        let series = crate::wind::WindSeries::new(vec![0.0, 1.0, 2.0], vec![8.0, 9.0, 13.0]);
        let cfg = config(crate::env::WindSource::Series(std::sync::Arc::new(
            series.unwrap(),
        )));
        assert_eq!(Linear::for_config(&cfg, w).state_offset[0], 10.0);
    }

    #[test]
    fn native_controllers_by_name() {
        let cfg = config(kaimal());
        let none = LinearScales::default();
        assert_eq!(
            NativeController::new("baseline", &cfg, &none),
            Ok(NativeController::Baseline(Box::new(Baseline::nrel5mw())))
        );
        assert_eq!(
            NativeController::new("pi", &cfg, &none),
            Ok(NativeController::Pi(SeedPi::for_config(&cfg)))
        );
        assert_eq!(
            NativeController::new("linear", &cfg, &none),
            Err("controller 'linear' needs w (4 gains, row-major)".to_owned())
        );
        let w = [1.0, 0.0, 0.0, 1.0];
        let scales = LinearScales {
            w: Some(w),
            setpoint_scale: Some([0.5, 100.0]),
            ..LinearScales::default()
        };
        let expected = Linear {
            setpoint_scale: [0.5, 100.0],
            ..Linear::for_config(&cfg, w)
        };
        assert_eq!(
            NativeController::new("linear", &cfg, &scales),
            Ok(NativeController::Linear(expected))
        );
        let zero = LinearScales {
            state_scale: Some([0.0, 1.0]),
            ..scales
        };
        assert_eq!(
            NativeController::new("linear", &cfg, &zero),
            Err("state_scale must be finite and non-zero, got [0.0, 1.0]".to_owned())
        );
        assert_eq!(
            NativeController::new("bo", &cfg, &none),
            Err(
                "controller must be 'baseline', 'pi', 'linear' or 'tower_feedback', got \"bo\""
                    .to_owned()
            )
        );
        assert!(NativeController::new("tower_feedback", &cfg, &scales)
            .unwrap_err()
            .contains("YawBrTAxp"));
        // Each controller made is fresh: the same measurements give the same actions.
        let m = Measurement {
            rotor_speed_rad_s: 1.2,
            pitch_rad: 0.01,
            generator_torque_nm: 30_000.0,
            wind_m_s: 11.0,
            tower_top_fa_acc_m_s2: 0.0,
            dt_s: 0.025,
        };
        let pi = NativeController::new("pi", &cfg, &none).unwrap();
        let (mut a, mut b) = (pi.make(), pi.make());
        a.reset(&m);
        let first = a.act(&m);
        a.act(&m);
        b.reset(&m);
        assert_eq!(b.act(&m), first);
    }
}
