//! The structural plant: drivetrain torsion and the tower's first fore-aft and side-side bending
//! modes, as ElastoDyn builds them (its theory manual; the numbers from a deck's own files).
//!
//! Generalised coordinates `q = [q_fa, q_ss, psi_g, delta]`:
//! - `q_fa`, `q_ss`: tower-top fore-aft (along x, downwind) and side-side (along y, to the left
//!   looking downwind) deflections, m, of the tower's first mode shapes normalised to 1 at the
//!   top. The top turns with the mode's slope `s = phi'(H)`: `theta_y = s_fa q_fa`,
//!   `theta_x = -s_ss q_ss`.
//! - `psi_g`: the generator's azimuth relative to the nacelle, referred to the low-speed shaft,
//!   rad; `delta`: the drivetrain twist (rotor minus generator), rad. The rotor turns at
//!   `psi_g' + delta'` relative to the nacelle, the generator at `N psi_g'`.
//!
//! Frames: the tower-top frame has x downwind, y to the left, z up (OpenFAST's t and p frames,
//! without yaw). The shaft axis `x_a = (cos tilt, 0, sin tilt)` with ElastoDyn's `ShftTilt`
//! (negative for the usual upwind tilt); the hub frame is `(x_a, y, x_a x y)`.
//!
//! The equations are linear in `q`, exact for small deflections: a mass matrix from the tower's
//! distributed mass, the rotor-nacelle assembly (nacelle, hub and blade point masses at their
//! mass centres, and the rotor's and generator's spin inertia), stiffness from the tower's
//! bending stiffness less gravity's softening (the tower's own weight and the assembly's, P-delta
//! of the assembly's height), and damping as ElastoDyn applies it: `TwrFADmp` is a fraction of
//! critical of the isolated tower, `c = 2 zeta k / omega_isolated`. The loads of one plant step
//! (aerodynamic forces and moments at the rotor apex, generator torque, gravity) are held over
//! the step and the motion integrated exactly for that input (zero-order hold through the
//! matrix exponential), so the step is stable at any `dt` and exact for the linear structure;
//! the only discretisation error is the hold of the loads, which sub-steps shrink.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};
use turbo_bem::HubMotion;

use crate::error::{finite, positive, PlantError, Result};
use crate::params::TurbineParams;

/// Generalised coordinates.
pub const N_DOF: usize = 4;
/// State: coordinates then their rates.
pub const N_STATE: usize = 2 * N_DOF;
/// Inputs of one step: `[Fx, Fy, Fz, Mx, My, Mz]` of the aerodynamics on the rotor at its apex
/// in the hub frame (N, N m; `Mx` is the aerodynamic torque), the generator torque referred to
/// the low-speed shaft `N tau_g` (N m), and 1 (gravity).
pub const N_INPUT: usize = 8;

/// Indices into the coordinates.
pub const FA: usize = 0;
pub const SS: usize = 1;
pub const GEN: usize = 2;
pub const TWIST: usize = 3;

type Mat4 = SMatrix<f64, N_DOF, N_DOF>;
type Mat8 = SMatrix<f64, N_STATE, N_STATE>;
type MatIn = SMatrix<f64, N_STATE, N_INPUT>;
type Mat6x4 = SMatrix<f64, 6, N_DOF>;
type Mat6 = SMatrix<f64, 6, 6>;

/// The tower, as ElastoDyn's tower file gives it, with its adjustment factors already applied
/// (`TMassDen * AdjTwMa`, `TwFAStif * AdjFASt * FAStTunr(1)`, ...).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TowerProperties {
    /// Flexible length, `TowerHt - TowerBsHt`, m.
    pub height_m: f64,
    /// Stations as fractions of the height, 0 to 1 (`HtFract`).
    pub station_fraction: Vec<f64>,
    pub mass_density_kg_m: Vec<f64>,
    pub fa_stiffness_n_m2: Vec<f64>,
    pub ss_stiffness_n_m2: Vec<f64>,
    /// First-mode shapes, the coefficients of `x^2 .. x^6` (`TwFAM1Sh`, `TwSSM1Sh`).
    pub fa_mode_shape: [f64; 5],
    pub ss_mode_shape: [f64; 5],
    /// Structural damping, fraction of critical of the isolated tower (`TwrFADmp(1) / 100`).
    pub fa_damping_ratio: f64,
    pub ss_damping_ratio: f64,
}

/// The rotor-nacelle assembly on the tower top (ElastoDyn's names in brackets).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NacelleRotorProperties {
    /// Tower top to the shaft, vertical, m (`Twr2Shft`).
    pub tower_top_to_shaft_m: f64,
    /// Yaw axis to the rotor apex along the shaft, m, negative upwind (`OverHang`).
    pub overhang_m: f64,
    /// Shaft tilt, rad, negative with the upwind end up (`ShftTilt`).
    pub shaft_tilt_rad: f64,
    /// Blade cone, rad, negative upwind (`PreCone`).
    pub precone_rad: f64,
    /// Apex to blade root, m (`HubRad`).
    pub hub_radius_m: f64,
    pub hub_mass_kg: f64,
    /// Apex to the hub's mass centre along the shaft, m, positive downwind (`HubCM`).
    pub hub_cm_m: f64,
    pub nacelle_mass_kg: f64,
    /// Tower top to the nacelle's mass centre `(x, y, z)`, m (`NacCMxn`, `NacCMyn`, `NacCMzn`).
    pub nacelle_cm_m: [f64; 3],
    pub yaw_bearing_mass_kg: f64,
    pub n_blades: usize,
    /// Blade stations, distance from the root along the blade, m, and the mass per length
    /// there, kg/m (`BlFract * (TipRad - HubRad)`, `BMassDen * AdjBlMs`).
    pub blade_station_m: Vec<f64>,
    pub blade_mass_density_kg_m: Vec<f64>,
}

/// Everything the structural plant needs beyond [`TurbineParams`] (which holds the rotor and
/// generator inertias and the gearbox ratio).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructuralProperties {
    pub tower: TowerProperties,
    pub nacelle_rotor: NacelleRotorProperties,
    /// Drivetrain torsional stiffness and damping, low-speed shaft (`DTTorSpr`, `DTTorDmp`).
    pub drivetrain_stiffness_nm_rad: f64,
    pub drivetrain_damping_nm_s_rad: f64,
    pub gravity_m_s2: f64,
}

/// Which coordinates move; a locked one holds its initial value (ElastoDyn's DOF switches:
/// `TwFADOF1`, `TwSSDOF1`, `GenDOF`, `DrTrDOF`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Dofs {
    pub tower_fa: bool,
    pub tower_ss: bool,
    pub generator: bool,
    pub drivetrain: bool,
}

impl Default for Dofs {
    fn default() -> Self {
        Self {
            tower_fa: true,
            tower_ss: true,
            generator: true,
            drivetrain: true,
        }
    }
}

impl Dofs {
    fn free(self) -> [bool; N_DOF] {
        [
            self.tower_fa,
            self.tower_ss,
            self.generator,
            self.drivetrain,
        ]
    }
}

/// One mode of the structure (no aerodynamics, generator torque held).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damped frequency, Hz.
    pub damped_frequency_hz: f64,
    /// Fraction of critical.
    pub damping_ratio: f64,
}

/// Load and motion channels, OpenFAST's names and signs, SI units (OpenFAST writes kN and kN m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StructuralLoads {
    /// `TwrBsMyt`: tower-base fore-aft (pitch) moment about y, N m, positive for downwind thrust.
    pub tower_base_my_nm: f64,
    /// `TwrBsMxt`: tower-base side-side (roll) moment about x, N m.
    pub tower_base_mx_nm: f64,
    /// `LSShftTq`: low-speed-shaft torque, the spring-damper's, N m (positive driving).
    pub shaft_torque_nm: f64,
    /// `TTDspFA`, `TTDspSS`: tower-top deflections, m.
    pub tower_top_fa_m: f64,
    pub tower_top_ss_m: f64,
    /// `YawBrTAxp`, `YawBrTAyp`: tower-top accelerations, m/s^2 (no gravity).
    pub tower_top_fa_acc_m_s2: f64,
    pub tower_top_ss_acc_m_s2: f64,
    /// Tower-top velocities, m/s.
    pub tower_top_fa_vel_m_s: f64,
    pub tower_top_ss_vel_m_s: f64,
    /// `NcIMURAys`: nacelle angular acceleration about y, rad/s^2.
    pub nacelle_pitch_acc_rad_s2: f64,
    /// `GenSpeed` over N: the generator's speed referred to the low-speed shaft, rad/s.
    pub generator_speed_lss_rad_s: f64,
    /// `Q_DrTr`, `QD_DrTr`: drivetrain twist, rad, and its rate, rad/s.
    pub twist_rad: f64,
    pub twist_rate_rad_s: f64,
    /// `RootMxb1`, `RootMyb1`: blade 1's root edgewise and flapwise moments in the pitched
    /// frame, N m (aerodynamics from BEM only).
    pub root_mxb1_nm: f64,
    pub root_myb1_nm: f64,
    /// `RootMyc1-3`: blades 1-3's root out-of-plane moments in the coned frame, N m.
    pub root_myc_nm: [f64; 3],
}

/// The structure's state: `[q; q']`, and what its sensors read at the end of the last plant
/// step: the accelerations `q''` and the blade-root moments (0 before the first).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StructuralState {
    pub x: [f64; N_STATE],
    pub qdd: [f64; N_DOF],
    /// Blades 1-3's root out-of-plane moments at the end of the last step, N m (what root
    /// strain gauges read; 0 before the first).
    pub root_myc_nm: [f64; 3],
    /// The tower-top fore-aft velocity a controller can make of its accelerometer (avrSWAP 53):
    /// the acceleration's leaky integral, high-passed at [`FA_VELOCITY_CORNER_RAD_S`], m/s
    /// (0 at the start of an episode).
    pub fa_velocity_estimate_m_s: f64,
}

/// The corner of the tower-top velocity estimate's high-pass, rad/s: ROSCO's `FA_HPFCornerFreq`
/// on the NREL 5-MW, well below the first fore-aft mode's 2.05 rad/s.
pub const FA_VELOCITY_CORNER_RAD_S: f64 = 0.1;

impl StructuralState {
    /// At rest relative to the nacelle except for the rotor speed: tower undeflected, no twist
    /// (OpenFAST's initial state with `TTDspFA = TTDspSS = 0`).
    pub fn spinning(rotor_speed_rad_s: f64) -> Self {
        let mut x = [0.0; N_STATE];
        x[N_DOF + GEN] = rotor_speed_rad_s;
        Self {
            x,
            ..Self::default()
        }
    }

    /// Rotor speed relative to the nacelle, rad/s.
    pub fn rotor_speed_rad_s(&self) -> f64 {
        self.x[N_DOF + GEN] + self.x[N_DOF + TWIST]
    }

    /// Rotor azimuth relative to the nacelle, rad (any multiple of 2 pi).
    pub fn rotor_azimuth_rad(&self) -> f64 {
        self.x[GEN] + self.x[TWIST]
    }
}

/// The assembled structure: matrices, the step's transition, and the load recovery.
#[derive(Clone, Debug)]
pub struct Structure {
    props: StructuralProperties,
    dofs: Dofs,
    mass: Mat4,
    stiffness: Mat4,
    damping: Mat4,
    mass_inv: Mat4,
    /// Generalised forces per input.
    forcing: SMatrix<f64, N_DOF, N_INPUT>,
    /// One sub-step: `x <- phi x + gamma u`.
    phi: Mat8,
    gamma: MatIn,
    substep_s: f64,
    /// Tower-top rigid motion per coordinate: `(v; omega)` of the top per `q'`.
    top_partials: Mat6x4,
    /// The assembly's rigid-body mass matrix about the tower top (blades as point masses).
    rna_mass: Mat6,
    rna_mass_kg: f64,
    /// `sum m_i c_i`, kg m: first moment of the assembly about the top.
    rna_first_moment: Vector3<f64>,
    apex_m: Vector3<f64>,
    shaft_axis: Vector3<f64>,
    /// Hub frame to tower-top frame.
    hub_to_top: Matrix3<f64>,
    /// Spin about the shaft per `q'` of the tower coordinates: `x_a . omega_top`.
    spin_per_rate: [f64; N_DOF],
    rotor_inertia_kg_m2: f64,
    generator_inertia_kg_m2: f64,
    gearbox_ratio: f64,
    spin_extra_kg_m2: f64,
    /// `int m phi dh`, `int m h phi dh` per tower mode.
    tower_mass_moment: [(f64, f64); 2],
    slope: [f64; 2],
    /// One blade's `int m s ds` and `int m r s ds` about its root (`s` from the root, `r` from
    /// the apex along the coned axis), kg m and kg m^2.
    blade_moments: (f64, f64),
    /// `(sin, cos)` of blades 1-3's azimuths from blade 1's.
    blade_offsets: [(f64, f64); 3],
}

/// Gauss-Legendre points per tower or blade segment.
const GAUSS: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
    (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_9),
];

/// `(phi, phi', phi'')` of a mode shape `sum c_k (h/H)^k`, `k = 2..6`, at height `h`.
fn shape(c: &[f64; 5], h: f64, height: f64) -> (f64, f64, f64) {
    let x = h / height;
    let (mut p, mut d1, mut d2) = (0.0, 0.0, 0.0);
    for (i, &ck) in c.iter().enumerate() {
        let k = (i + 2) as i32;
        let kf = f64::from(k);
        p += ck * x.powi(k);
        d1 += ck * kf * x.powi(k - 1) / height;
        d2 += ck * kf * (kf - 1.0) * x.powi(k - 2) / (height * height);
    }
    (p, d1, d2)
}

/// Linear interpolation in a table (clamped at its ends).
fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let j = xs.partition_point(|&v| v <= x).clamp(1, n - 1);
    let t = (x - xs[j - 1]) / (xs[j] - xs[j - 1]);
    ys[j - 1] + t * (ys[j] - ys[j - 1])
}

/// Calls `f(position, weight)` at Gauss points over each interval of the table `xs`.
fn integrate_over(xs: &[f64], mut f: impl FnMut(f64, f64)) {
    for w in xs.windows(2) {
        let (a, b) = (w[0], w[1]);
        let half = 0.5 * (b - a);
        for (g, wt) in GAUSS {
            f(0.5 * (a + b) + half * g, wt * half);
        }
    }
}

fn skew(c: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -c.z, c.y, c.z, 0.0, -c.x, -c.y, c.x, 0.0)
}

fn check_table(name: &'static str, xs: &[f64], ys: &[&[f64]]) -> Result<()> {
    if xs.len() < 2 {
        return Err(PlantError::ShapeMismatch {
            what: name,
            expected: 2,
            got: xs.len(),
        });
    }
    for y in ys {
        if y.len() != xs.len() {
            return Err(PlantError::ShapeMismatch {
                what: name,
                expected: xs.len(),
                got: y.len(),
            });
        }
        for &v in *y {
            positive(name, v)?;
        }
    }
    for w in xs.windows(2) {
        finite(name, w[0])?;
        finite(name, w[1])?;
        if !(w[1] > w[0]) {
            return Err(PlantError::Unsupported(format!(
                "{name}: stations must increase, got {} then {}",
                w[0], w[1]
            )));
        }
    }
    Ok(())
}

impl StructuralProperties {
    /// From JSON in this struct's layout (the fields' names), checked.
    pub fn from_json(text: &str) -> Result<Self> {
        let props: Self = serde_json::from_str(text)
            .map_err(|e| PlantError::Unsupported(format!("structural properties: {e}")))?;
        props.validate()?;
        Ok(props)
    }

    /// Checks every value once.
    pub fn validate(&self) -> Result<()> {
        let t = &self.tower;
        positive("tower.height_m", t.height_m)?;
        check_table(
            "tower stations",
            &t.station_fraction,
            &[
                &t.mass_density_kg_m,
                &t.fa_stiffness_n_m2,
                &t.ss_stiffness_n_m2,
            ],
        )?;
        for c in t.fa_mode_shape.iter().chain(&t.ss_mode_shape) {
            finite("tower mode shape coefficient", *c)?;
        }
        let top_fa: f64 = t.fa_mode_shape.iter().sum();
        let top_ss: f64 = t.ss_mode_shape.iter().sum();
        for (name, top) in [("fa_mode_shape", top_fa), ("ss_mode_shape", top_ss)] {
            if (top - 1.0).abs() > 1e-3 {
                return Err(PlantError::Unsupported(format!(
                    "tower {name}: coefficients must sum to 1 (the mode is 1 at the top), got {top}"
                )));
            }
        }
        crate::error::within(
            "tower.fa_damping_ratio",
            t.fa_damping_ratio,
            0.0,
            1.0,
            "0 to 1",
        )?;
        crate::error::within(
            "tower.ss_damping_ratio",
            t.ss_damping_ratio,
            0.0,
            1.0,
            "0 to 1",
        )?;
        let n = &self.nacelle_rotor;
        for (name, v) in [
            ("tower_top_to_shaft_m", n.tower_top_to_shaft_m),
            ("overhang_m", n.overhang_m),
            ("hub_cm_m", n.hub_cm_m),
            ("nacelle_cm_m", n.nacelle_cm_m[0]),
            ("nacelle_cm_m", n.nacelle_cm_m[1]),
            ("nacelle_cm_m", n.nacelle_cm_m[2]),
        ] {
            finite(name, v)?;
        }
        crate::error::within(
            "shaft_tilt_rad",
            n.shaft_tilt_rad,
            -0.5,
            0.5,
            "-0.5 to 0.5 rad",
        )?;
        crate::error::within("precone_rad", n.precone_rad, -0.5, 0.5, "-0.5 to 0.5 rad")?;
        positive("hub_radius_m", n.hub_radius_m)?;
        for (name, v) in [
            ("hub_mass_kg", n.hub_mass_kg),
            ("nacelle_mass_kg", n.nacelle_mass_kg),
            ("yaw_bearing_mass_kg", n.yaw_bearing_mass_kg),
        ] {
            if !(finite(name, v)? >= 0.0) {
                return Err(PlantError::OutOfRange {
                    name,
                    value: v,
                    expected: ">= 0",
                });
            }
        }
        if !(1..=10).contains(&n.n_blades) {
            return Err(PlantError::OutOfRange {
                name: "n_blades",
                value: n.n_blades as f64,
                expected: "1 to 10",
            });
        }
        check_table(
            "blade stations",
            &n.blade_station_m,
            &[&n.blade_mass_density_kg_m],
        )?;
        positive(
            "drivetrain_stiffness_nm_rad",
            self.drivetrain_stiffness_nm_rad,
        )?;
        if !(finite(
            "drivetrain_damping_nm_s_rad",
            self.drivetrain_damping_nm_s_rad,
        )? >= 0.0)
        {
            return Err(PlantError::OutOfRange {
                name: "drivetrain_damping_nm_s_rad",
                value: self.drivetrain_damping_nm_s_rad,
                expected: ">= 0",
            });
        }
        positive("gravity_m_s2", self.gravity_m_s2)?;
        Ok(())
    }
}

impl Structure {
    /// Assembles the structure of `props` on the drivetrain of `params`, for plant steps of
    /// `substep_s` seconds.
    #[allow(clippy::too_many_lines)] // one assembly, read top to bottom
    pub fn new(
        props: &StructuralProperties,
        params: &TurbineParams,
        dofs: Dofs,
        substep_s: f64,
    ) -> Result<Self> {
        props.validate()?;
        params.validate()?;
        positive("substep_s", substep_s)?;
        let g = props.gravity_m_s2;
        let t = &props.tower;
        let nr = &props.nacelle_rotor;
        let h_t = t.height_m;
        let hs: Vec<f64> = t.station_fraction.iter().map(|f| f * h_t).collect();

        // Tower integrals: modal mass and stiffness, first moments, and gravity's softening
        // with the mass above each height.
        let total_tower_mass = {
            let mut m = 0.0;
            integrate_over(&hs, |h, w| m += w * interp(&hs, &t.mass_density_kg_m, h));
            m
        };
        let modes = [
            (&t.fa_mode_shape, &t.fa_stiffness_n_m2),
            (&t.ss_mode_shape, &t.ss_stiffness_n_m2),
        ];
        let mut modal_mass = [0.0; 2];
        let mut modal_stiffness = [0.0; 2];
        let mut slope_sq_self = [0.0; 2];
        let mut slope_sq = [0.0; 2];
        let mut tower_mass_moment = [(0.0, 0.0); 2];
        let mut slope = [0.0; 2];
        for (k, (c, stiff)) in modes.iter().enumerate() {
            // Mass above h: the tower's total less its mass below h, accumulated on the way up.
            let mut below = 0.0;
            integrate_over(&hs, |h, w| {
                let m = interp(&hs, &t.mass_density_kg_m, h);
                let ei = interp(&hs, stiff, h);
                let (p, d1, d2) = shape(c, h, h_t);
                modal_mass[k] += w * m * p * p;
                modal_stiffness[k] += w * ei * d2 * d2;
                slope_sq[k] += w * d1 * d1;
                // Midpoint estimate of the mass above this Gauss point.
                below += 0.5 * w * m;
                slope_sq_self[k] += w * (total_tower_mass - below) * d1 * d1;
                below += 0.5 * w * m;
                tower_mass_moment[k].0 += w * m * p;
                tower_mass_moment[k].1 += w * m * h * p;
            });
            slope[k] = shape(c, h_t, h_t).1;
        }

        // Rotor-nacelle assembly: point masses relative to the tower top.
        let tilt = nr.shaft_tilt_rad;
        let shaft_axis = Vector3::new(tilt.cos(), 0.0, tilt.sin());
        let hub_z = Vector3::new(-tilt.sin(), 0.0, tilt.cos());
        let hub_to_top = Matrix3::from_columns(&[shaft_axis, Vector3::y(), hub_z]);
        let apex = Vector3::new(0.0, 0.0, nr.tower_top_to_shaft_m) + nr.overhang_m * shaft_axis;
        let mut points: Vec<(f64, Vector3<f64>)> = vec![
            (nr.nacelle_mass_kg, Vector3::from(nr.nacelle_cm_m)),
            (nr.hub_mass_kg, apex + nr.hub_cm_m * shaft_axis),
            (nr.yaw_bearing_mass_kg, Vector3::zeros()),
        ];
        let (cone_s, cone_c) = nr.precone_rad.sin_cos();
        let nb = nr.n_blades;
        let mut blade_moments = (0.0, 0.0);
        integrate_over(&nr.blade_station_m, |s, w| {
            let m = interp(&nr.blade_station_m, &nr.blade_mass_density_kg_m, s);
            blade_moments.0 += w * m * s;
            blade_moments.1 += w * m * (nr.hub_radius_m + s) * s;
        });
        // The blades' spin inertia about the shaft, from the same point masses.
        let mut blade_polar = 0.0;
        for b in 0..nb {
            let az = std::f64::consts::TAU * b as f64 / nb as f64;
            // Radial direction at azimuth az (0 = up): rotating z_hub about x_a.
            let radial = hub_z * az.cos() - Vector3::y() * az.sin();
            let dir = cone_c * radial + cone_s * shaft_axis;
            integrate_over(&nr.blade_station_m, |s, w| {
                let m = interp(&nr.blade_station_m, &nr.blade_mass_density_kg_m, s);
                let r = nr.hub_radius_m + s;
                points.push((w * m, apex + r * dir));
                blade_polar += w * m * (r * cone_c).powi(2);
            });
        }
        let mut rna_mass = Mat6::zeros();
        let mut rna_mass_kg = 0.0;
        let mut first = Vector3::zeros();
        let mut height_moment = 0.0;
        for (m, c) in &points {
            let sk = skew(c);
            rna_mass_kg += m;
            first += *m * c;
            height_moment += m * c.z;
            let mut block = Mat6::zeros();
            block
                .fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(Matrix3::identity() * *m));
            block.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-*m * sk));
            block.fixed_view_mut::<3, 3>(3, 0).copy_from(&(*m * sk));
            block
                .fixed_view_mut::<3, 3>(3, 3)
                .copy_from(&(-*m * sk * sk));
            rna_mass += block;
        }

        // Tower-top motion per coordinate rate.
        let mut top = Mat6x4::zeros();
        top[(0, FA)] = 1.0;
        top[(4, FA)] = slope[0];
        top[(1, SS)] = 1.0;
        top[(3, SS)] = -slope[1];
        let mut spin_per_rate = [0.0; N_DOF];
        for i in [FA, SS] {
            let w = Vector3::new(top[(3, i)], top[(4, i)], top[(5, i)]);
            spin_per_rate[i] = w.dot(&shaft_axis);
        }

        let j_r = params.rotor_inertia_kg_m2;
        let n = params.gearbox_ratio;
        let j_g = params.generator_inertia_kg_m2;
        // Spin inertia not carried by the point masses: the hub's and the generator's.
        let spin_extra = (j_r - blade_polar).max(0.0) + j_g;
        let mut mass = Mat4::zeros();
        let tower_block = top.transpose() * rna_mass * top;
        mass += tower_block;
        mass[(FA, FA)] += modal_mass[0];
        mass[(SS, SS)] += modal_mass[1];
        for i in [FA, SS] {
            for k in [FA, SS] {
                mass[(i, k)] += spin_extra * spin_per_rate[i] * spin_per_rate[k];
            }
            mass[(i, GEN)] += (j_r + n * j_g) * spin_per_rate[i];
            mass[(GEN, i)] = mass[(i, GEN)];
            mass[(i, TWIST)] += j_r * spin_per_rate[i];
            mass[(TWIST, i)] = mass[(i, TWIST)];
        }
        mass[(GEN, GEN)] = j_r + n * n * j_g;
        mass[(GEN, TWIST)] = j_r;
        mass[(TWIST, GEN)] = j_r;
        mass[(TWIST, TWIST)] = j_r;

        let mut stiffness = Mat4::zeros();
        let mut damping = Mat4::zeros();
        let damping_ratio = [t.fa_damping_ratio, t.ss_damping_ratio];
        for (k, i) in [FA, SS].into_iter().enumerate() {
            let gravity = g
                * (slope_sq_self[k]
                    + rna_mass_kg * slope_sq[k]
                    + height_moment * slope[k] * slope[k]);
            stiffness[(i, i)] = modal_stiffness[k] - gravity;
            // ElastoDyn: c = 2 zeta k / omega of the isolated tower (no top mass, no gravity).
            let omega_iso = (modal_stiffness[k] / modal_mass[k]).sqrt();
            damping[(i, i)] = 2.0 * damping_ratio[k] * modal_stiffness[k] / omega_iso;
        }
        stiffness[(TWIST, TWIST)] = props.drivetrain_stiffness_nm_rad;
        damping[(TWIST, TWIST)] = props.drivetrain_damping_nm_s_rad;

        // Generalised forces per input.
        let mut forcing = SMatrix::<f64, N_DOF, N_INPUT>::zeros();
        let g_vec = Vector3::new(0.0, 0.0, -g);
        for i in [FA, SS] {
            let v = Vector3::new(top[(0, i)], top[(1, i)], top[(2, i)]);
            let w = Vector3::new(top[(3, i)], top[(4, i)], top[(5, i)]);
            let apex_motion = v + w.cross(&apex);
            for k in 0..3 {
                let e = hub_to_top.column(k).into_owned();
                forcing[(i, k)] = apex_motion.dot(&e);
                forcing[(i, 3 + k)] = w.dot(&e);
            }
            forcing[(i, 7)] = v.dot(&(rna_mass_kg * g_vec)) + w.dot(&first.cross(&g_vec));
        }
        forcing[(GEN, 3)] = 1.0;
        forcing[(GEN, 6)] = -1.0;
        forcing[(TWIST, 3)] = 1.0;

        // Locked coordinates: identity mass, no coupling, no force.
        for (i, free) in dofs.free().into_iter().enumerate() {
            if !free {
                for k in 0..N_DOF {
                    mass[(i, k)] = 0.0;
                    mass[(k, i)] = 0.0;
                    stiffness[(i, k)] = 0.0;
                    stiffness[(k, i)] = 0.0;
                    damping[(i, k)] = 0.0;
                    damping[(k, i)] = 0.0;
                }
                mass[(i, i)] = 1.0;
                for k in 0..N_INPUT {
                    forcing[(i, k)] = 0.0;
                }
            }
        }
        let mass_inv = mass.try_inverse().ok_or_else(|| {
            PlantError::Unsupported("structural mass matrix is singular".to_owned())
        })?;
        let mut s = Self {
            props: props.clone(),
            dofs,
            mass,
            stiffness,
            damping,
            mass_inv,
            forcing,
            phi: Mat8::identity(),
            gamma: MatIn::zeros(),
            substep_s,
            top_partials: top,
            rna_mass,
            rna_mass_kg,
            rna_first_moment: first,
            apex_m: apex,
            shaft_axis,
            hub_to_top,
            spin_per_rate,
            rotor_inertia_kg_m2: j_r,
            generator_inertia_kg_m2: j_g,
            gearbox_ratio: n,
            spin_extra_kg_m2: spin_extra,
            tower_mass_moment,
            slope,
            blade_moments,
            blade_offsets: [0.0, 1.0, 2.0]
                .map(|k| (std::f64::consts::TAU * k / nb.max(1) as f64).sin_cos()),
        };
        s.discretise()?;
        Ok(s)
    }

    /// The state-space matrices `(A, B)`: `x' = A x + B u`.
    pub fn state_space(&self) -> (Mat8, MatIn) {
        let mut a = Mat8::zeros();
        let mut b = MatIn::zeros();
        let mk = -self.mass_inv * self.stiffness;
        let mc = -self.mass_inv * self.damping;
        let me = self.mass_inv * self.forcing;
        for i in 0..N_DOF {
            a[(i, N_DOF + i)] = 1.0;
            for k in 0..N_DOF {
                a[(N_DOF + i, k)] = mk[(i, k)];
                a[(N_DOF + i, N_DOF + k)] = mc[(i, k)];
            }
            for k in 0..N_INPUT {
                b[(N_DOF + i, k)] = me[(i, k)];
            }
        }
        (a, b)
    }

    /// The zero-order-hold transition of one sub-step, from the exponential of the augmented
    /// matrix `[[A, B], [0, 0]] dt`.
    fn discretise(&mut self) -> Result<()> {
        let (a, b) = self.state_space();
        let mut aug = SMatrix::<f64, { N_STATE + N_INPUT }, { N_STATE + N_INPUT }>::zeros();
        aug.fixed_view_mut::<N_STATE, N_STATE>(0, 0)
            .copy_from(&(a * self.substep_s));
        aug.fixed_view_mut::<N_STATE, N_INPUT>(0, N_STATE)
            .copy_from(&(b * self.substep_s));
        let e = aug.exp();
        self.phi = e.fixed_view::<N_STATE, N_STATE>(0, 0).into_owned();
        self.gamma = e.fixed_view::<N_STATE, N_INPUT>(0, N_STATE).into_owned();
        if self
            .phi
            .iter()
            .chain(self.gamma.iter())
            .any(|v| !v.is_finite())
        {
            return Err(PlantError::Unsupported(
                "structural transition is not finite".to_owned(),
            ));
        }
        Ok(())
    }

    pub fn properties(&self) -> &StructuralProperties {
        &self.props
    }

    pub fn dofs(&self) -> Dofs {
        self.dofs
    }

    pub fn substep_s(&self) -> f64 {
        self.substep_s
    }

    /// Generalised mass, stiffness and damping matrices (row-major).
    pub fn matrices(&self) -> [[f64; N_DOF * N_DOF]; 3] {
        let flat = |m: &Mat4| {
            let mut o = [0.0; N_DOF * N_DOF];
            for i in 0..N_DOF {
                for k in 0..N_DOF {
                    o[i * N_DOF + k] = m[(i, k)];
                }
            }
            o
        };
        [flat(&self.mass), flat(&self.stiffness), flat(&self.damping)]
    }

    /// Mass of the rotor-nacelle assembly, kg.
    pub fn nacelle_rotor_mass_kg(&self) -> f64 {
        self.rna_mass_kg
    }

    /// The rotor apex relative to the tower top at rest `(x, y, z)`, m (x downwind).
    pub fn apex_m(&self) -> [f64; 3] {
        [self.apex_m.x, self.apex_m.y, self.apex_m.z]
    }

    /// Hub height above the tower base at rest, m.
    pub fn apex_height_m(&self) -> f64 {
        self.props.tower.height_m + self.apex_m.z
    }

    /// The oscillatory modes of the free structure, lowest first.
    pub fn modes(&self) -> Vec<Mode> {
        let (a, _) = self.state_space();
        let eig = a.complex_eigenvalues();
        let mut modes: Vec<Mode> = eig
            .iter()
            // Oscillatory, and not the free generator's rigid turn (a zero pair, which round-off
            // can split by 1e-5 rad/s).
            .filter(|l| l.im > 1e-6 && l.norm() > 1e-3)
            .map(|l| {
                let wn = l.norm();
                Mode {
                    frequency_hz: wn / std::f64::consts::TAU,
                    damped_frequency_hz: l.im / std::f64::consts::TAU,
                    damping_ratio: -l.re / wn,
                }
            })
            .collect();
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        modes
    }

    /// Rotor speed seen by the aerodynamics: its spin relative to the nacelle plus the
    /// nacelle's about the shaft, rad/s.
    pub fn aero_rotor_speed_rad_s(&self, s: &StructuralState) -> f64 {
        let mut w = s.rotor_speed_rad_s();
        for i in [FA, SS] {
            w += self.spin_per_rate[i] * s.x[N_DOF + i];
        }
        w
    }

    /// The hub frame's motion at state `s`, in the hub frame: the apex's velocity and the
    /// nacelle's angular velocity less its spin about the shaft (see
    /// [`aero_rotor_speed_rad_s`](Self::aero_rotor_speed_rad_s)).
    pub fn hub_motion(&self, s: &StructuralState) -> HubMotion {
        let qd = SVector::<f64, N_DOF>::from_column_slice(&s.x[N_DOF..]);
        let top = self.top_partials * qd;
        let v = Vector3::new(top[0], top[1], top[2]);
        let w = Vector3::new(top[3], top[4], top[5]);
        let to_hub = self.hub_to_top.transpose();
        let v_hub = to_hub * (v + w.cross(&self.apex_m));
        let w_hub = to_hub * w;
        HubMotion {
            velocity_m_s: [v_hub.x, v_hub.y, v_hub.z],
            angular_velocity_rad_s: [0.0, w_hub.y, w_hub.z],
        }
    }

    /// The static state under `inputs` at rotor speed `rotor_speed_rad_s` (tower deflection
    /// and shaft twist in equilibrium with the held loads); the generator coordinate is free,
    /// so its torque balance is the caller's (the trim's).
    pub fn static_state(&self, inputs: &[f64; N_INPUT], rotor_speed_rad_s: f64) -> StructuralState {
        let f = self.forcing * SVector::<f64, N_INPUT>::from_column_slice(inputs);
        let mut x = [0.0; N_STATE];
        for i in [FA, SS, TWIST] {
            let k = self.stiffness[(i, i)];
            if k > 0.0 {
                x[i] = f[i] / k;
            }
        }
        x[N_DOF + GEN] = rotor_speed_rad_s;
        StructuralState {
            x,
            ..StructuralState::default()
        }
    }

    /// Advances `s` by one sub-step with `inputs` held; returns the mean rotor and generator
    /// speeds over it (trapezoidal), rad/s, for the energies.
    #[inline]
    pub fn advance(&self, s: &mut StructuralState, inputs: &[f64; N_INPUT]) -> (f64, f64) {
        let w0 = (s.rotor_speed_rad_s(), s.x[N_DOF + GEN]);
        let x = SVector::<f64, N_STATE>::from_column_slice(&s.x);
        let u = SVector::<f64, N_INPUT>::from_column_slice(inputs);
        let next = self.phi * x + self.gamma * u;
        s.x.copy_from_slice(next.as_slice());
        // The generator's azimuth has no stiffness: keep it within one turn.
        if s.x[GEN] >= std::f64::consts::TAU || s.x[GEN] < 0.0 {
            s.x[GEN] = s.x[GEN].rem_euclid(std::f64::consts::TAU);
        }
        let w1 = (s.rotor_speed_rad_s(), s.x[N_DOF + GEN]);
        (0.5 * (w0.0 + w1.0), 0.5 * (w0.1 + w1.1))
    }

    /// The nacelle's pitch acceleration at the end of the last step (`NcIMURAys`), rad/s^2.
    pub fn nacelle_pitch_acc_rad_s2(&self, s: &StructuralState) -> f64 {
        self.slope[0] * s.qdd[FA]
    }

    /// Coordinate accelerations at state `s` under `inputs`.
    pub fn accelerations(&self, s: &StructuralState, inputs: &[f64; N_INPUT]) -> [f64; N_DOF] {
        let q = SVector::<f64, N_DOF>::from_column_slice(&s.x[..N_DOF]);
        let qd = SVector::<f64, N_DOF>::from_column_slice(&s.x[N_DOF..]);
        let u = SVector::<f64, N_INPUT>::from_column_slice(inputs);
        let a = self.mass_inv * (self.forcing * u - self.stiffness * q - self.damping * qd);
        [a[0], a[1], a[2], a[3]]
    }

    /// Blade-root moments (`RootMxb1`, `RootMyb1`, `RootMyc1-3`) at state `s` (its `qdd` the
    /// step's accelerations): the aerodynamic moments `aero` (`(flap, edge)` per blade, coned
    /// frame) plus gravity, the centrifugal load of the precone and the blades' inertia under
    /// the apex's acceleration and the rotor's, for blade 1 at `azimuth_rad` (0 up) and
    /// collective `pitch_rad`. In the coned frame the flapwise moment is about the in-plane
    /// axis (downwind loads positive), the edgewise about the out-of-plane axis (loads along
    /// the blade's motion positive); the pitched frame turns them by the pitch.
    pub fn blade_root(
        &self,
        s: &StructuralState,
        aero: &[[f64; 2]; 3],
        azimuth_rad: f64,
        pitch_rad: f64,
    ) -> ([f64; 2], [f64; 3]) {
        let nr = &self.props.nacelle_rotor;
        let (cone_s, cone_c) = nr.precone_rad.sin_cos();
        let hub_z = self.hub_to_top.column(2).into_owned();
        let x_a = self.shaft_axis;
        let (first, radial_moment) = self.blade_moments;
        let qdd = SVector::<f64, N_DOF>::from_column_slice(&s.qdd);
        let a6 = self.top_partials * qdd;
        let alpha_top = Vector3::new(a6[3], a6[4], a6[5]);
        let apex_acc = Vector3::new(a6[0], a6[1], a6[2]) + alpha_top.cross(&self.apex_m);
        let spin = self.aero_rotor_speed_rad_s(s);
        let spin_acc = s.qdd[GEN]
            + s.qdd[TWIST]
            + (0..2)
                .map(|i| self.spin_per_rate[i] * s.qdd[i])
                .sum::<f64>();
        // Gravity less the apex's acceleration: the blade's apparent weight per unit mass.
        let g = Vector3::new(0.0, 0.0, -self.props.gravity_m_s2) - apex_acc;
        let (s0, c0) = azimuth_rad.sin_cos();
        let mut coned = [[0.0; 2]; 3];
        // A two-bladed rotor has no third blade: its slot stays 0.
        for ((k, c), (so, co)) in coned
            .iter_mut()
            .enumerate()
            .zip(self.blade_offsets)
            .take(nr.n_blades)
        {
            // The blade's azimuth, blade 1's plus its offset.
            let (sa, ca) = (s0 * co + c0 * so, c0 * co - s0 * so);
            let radial = hub_z * ca - Vector3::y() * sa;
            let motion = -hub_z * sa - Vector3::y() * ca;
            let normal = cone_c * x_a - cone_s * radial;
            let flap =
                aero[k][0] + first * g.dot(&normal) - spin * spin * cone_c * cone_s * radial_moment;
            let edge = aero[k][1] + first * g.dot(&motion) - spin_acc * cone_c * radial_moment;
            *c = [flap, edge];
        }
        let (sp, cp) = pitch_rad.sin_cos();
        let [flap, edge] = coned[0];
        (
            [edge * cp - flap * sp, edge * sp + flap * cp],
            [coned[0][0], coned[1][0], coned[2][0]],
        )
    }

    /// The load and motion channels at state `s` under `inputs`.
    pub fn loads(&self, s: &StructuralState, inputs: &[f64; N_INPUT]) -> StructuralLoads {
        self.loads_at(s, inputs, self.accelerations(s, inputs))
    }

    /// [`loads`](Self::loads) with the coordinate accelerations `acc` there already known
    /// (the step has them: [`accelerations`](Self::accelerations) of the same `s` and `inputs`).
    pub fn loads_at(
        &self,
        s: &StructuralState,
        inputs: &[f64; N_INPUT],
        acc: [f64; N_DOF],
    ) -> StructuralLoads {
        let g = self.props.gravity_m_s2;
        let (q_fa, q_ss) = (s.x[FA], s.x[SS]);
        let qdd = SVector::<f64, N_DOF>::from_column_slice(&acc);
        let a6 = self.top_partials * qdd;
        // Aerodynamic loads moved from the apex to the tower top.
        let f_aero = self.hub_to_top * Vector3::new(inputs[0], inputs[1], inputs[2]);
        let m_aero = self.hub_to_top * Vector3::new(inputs[3], inputs[4], inputs[5]);
        let g_vec = Vector3::new(0.0, 0.0, -g);
        let theta = Vector3::new(-self.slope[1] * q_ss, self.slope[0] * q_fa, 0.0);
        let first = self.rna_first_moment + theta.cross(&self.rna_first_moment);
        let inertial = self.rna_mass * a6;
        // Spin angular momentum not in the point masses, about the shaft.
        let spin_rate_dot: f64 = (0..2).map(|i| self.spin_per_rate[i] * acc[i]).sum();
        let h_dot = self.spin_extra_kg_m2 * spin_rate_dot
            + self.rotor_inertia_kg_m2 * (acc[GEN] + acc[TWIST])
            + self.gearbox_ratio * self.generator_inertia_kg_m2 * acc[GEN];
        let force =
            f_aero + self.rna_mass_kg * g_vec - Vector3::new(inertial[0], inertial[1], inertial[2]);
        let moment = self.apex_m.cross(&f_aero) + m_aero + first.cross(&g_vec)
            - Vector3::new(inertial[3], inertial[4], inertial[5])
            - h_dot * self.shaft_axis;
        let r_top = Vector3::new(q_fa, q_ss, self.props.tower.height_m);
        let base = moment + r_top.cross(&force);
        let (m_fa, mh_fa) = self.tower_mass_moment[0];
        let (m_ss, mh_ss) = self.tower_mass_moment[1];
        let my = base.y - mh_fa * acc[FA] + g * m_fa * q_fa;
        let mx = base.x + mh_ss * acc[SS] - g * m_ss * q_ss;
        let k = self.props.drivetrain_stiffness_nm_rad;
        let c = self.props.drivetrain_damping_nm_s_rad;
        StructuralLoads {
            tower_base_my_nm: my,
            tower_base_mx_nm: mx,
            shaft_torque_nm: k * s.x[TWIST] + c * s.x[N_DOF + TWIST],
            tower_top_fa_m: q_fa,
            tower_top_ss_m: q_ss,
            tower_top_fa_acc_m_s2: acc[FA],
            tower_top_ss_acc_m_s2: acc[SS],
            tower_top_fa_vel_m_s: s.x[N_DOF + FA],
            tower_top_ss_vel_m_s: s.x[N_DOF + SS],
            nacelle_pitch_acc_rad_s2: self.slope[0] * acc[FA],
            generator_speed_lss_rad_s: s.x[N_DOF + GEN],
            twist_rad: s.x[TWIST],
            twist_rate_rad_s: s.x[N_DOF + TWIST],
            // The blades' are `blade_root`'s: they need each blade's aerodynamics.
            ..StructuralLoads::default()
        }
    }
}
